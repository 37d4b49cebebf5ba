"""docs/design.md's worked example is what docs/generate_design.py computes (numbers to a tolerance)."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _module():
    spec = importlib.util.spec_from_file_location("generate_design", ROOT / "docs" / "generate_design.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.filterwarnings("ignore::rbh.errors.RbhWarning")
def test_worked_example_numbers_are_current():
    mod = _module()
    n = mod.compute()
    fresh = mod.markdown(n)
    doc = (ROOT / "docs" / "design.md").read_text(encoding="utf-8")
    block = doc.split(mod.START, 1)[1].split(mod.END, 1)[0].strip()
    a, b = mod.numbers_in(block), mod.numbers_in(fresh)
    assert len(a) == len(b), "docs/design.md is stale: run PYTHONPATH=src python docs/generate_design.py --write"
    for x, y in zip(a, b, strict=True):
        # 3-4 significant digits are printed: a last-digit change is round-off of a refined boundary
        assert x == pytest.approx(y, rel=5e-3, abs=1e-3), ("docs/design.md is stale", x, y)
    assert [w for w in block.split() if not w[0].isdigit()] == [w for w in fresh.split() if not w[0].isdigit()]
    for png in ("unbalance.png", "design_space.png", "layer_types.png"):
        assert (ROOT / "docs" / "design" / png).stat().st_size > 1000
    # claims of the prose
    assert n["ok"] and n["margin"] > n["required"]
    assert n["binding"] == "static_deflection<=1 mm"
    assert n["force_n"] > 2 * n["best"]["force_n"]  # the paper's 2 mm insert amplifies twofold
    U_omega2 = n["U_g_mm"] * 1e-6 * (2 * math.pi * 50) ** 2
    assert U_omega2 == pytest.approx(277, abs=0.5)
    assert n["types"]["bushing"]["crit_rpm"] is None and n["runaway_poor"]
    assert n["types"]["shear-pad"]["force_n"] < n["types"]["compression-pad"]["force_n"]
