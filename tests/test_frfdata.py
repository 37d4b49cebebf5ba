"""One FRF data type at the bottom (issue 16): model FRFs, measured FRFs and estimates are FRFData."""

import ast
from pathlib import Path

import numpy as np
import pytest

import rbh
from rbh.analysis.frf import KINDS as FRF_KINDS
from rbh.analysis.frf import FRFResult, frf
from rbh.errors import InputError
from rbh.frfdata import KINDS, FRFData, FRFSet, as_frfs
from rbh.identify.estimate import FRFEstimate, estimate_frf
from rbh.identify.measured import MeasuredFRF
from rbh.io.frf_csv import read_frf_csv, write_frf_csv
from rbh.io.uff import read_uff, write_frf_uff

SRC = Path(rbh.__file__).parent


def _imports(path: Path) -> set:
    """Modules imported by a file (relative imports resolved against the rbh package)."""
    rel = path.relative_to(SRC.parent).with_suffix("").parts
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = (
                    list(rel[: -node.level]) if path.name != "__init__.py" else list(rel[: len(rel) - node.level + 1])
                )
                out.add(".".join(base + ([node.module] if node.module else [])))
            else:
                out.add(node.module)
    return out


def test_frfdata_sits_at_the_bottom_and_io_below_identify():
    low = _imports(SRC / "frfdata.py")
    assert all(not m.startswith(("rbh.analysis", "rbh.identify", "rbh.io")) for m in low), low
    for path in (SRC / "io").glob("*.py"):
        assert not any(m.startswith("rbh.identify") for m in _imports(path)), path
    for path in [SRC / "config.py", *(SRC / "identify").glob("*.py")]:
        assert "rbh.analysis.frf" not in _imports(path) or path.name not in (
            "config.py",
            "measured.py",
            "estimate.py",
        ), path
    assert FRF_KINDS is KINDS  # re-exported, one vocabulary


def test_model_measured_and_estimated_frfs_are_one_type(tmp_path):
    assert MeasuredFRF is FRFData
    machine = rbh.load_machine("paper")
    f = np.arange(5.0, 300.0, 0.5)
    model = frf(machine.system(), "y_i", ["y_o", "y_i"], f, "receptance")
    assert isinstance(model, FRFResult) and isinstance(model, FRFSet)
    pairs = model.pairs()
    assert [p.label for p in pairs] == ["y_o/y_i", "y_i/y_i"] and all(isinstance(p, FRFData) for p in pairs)
    np.testing.assert_array_equal(pairs[0].H, model["y_o", "y_i"])
    assert pairs[0].unit == model.unit == "m/N"
    # readers and writers take the model FRF itself and give FRFData back
    back = read_frf_csv(write_frf_csv(tmp_path / "m.csv", model))
    np.testing.assert_allclose(back[1].H, model["y_i", "y_i"], rtol=1e-9)  # CSV: 12 digits
    back = read_uff(write_frf_uff(tmp_path / "m.uff", model))[0]
    np.testing.assert_allclose(back[0].H, model["y_o", "y_i"], rtol=1e-9)  # ASCII UFF: 12 digits
    rng = np.random.default_rng(0)
    x = rng.standard_normal(8192)
    est = estimate_frf(x, {"a": np.convolve(x, [0.5, 0.3], "same")}, 1024.0, df=4.0)
    assert isinstance(est, FRFEstimate) and isinstance(est, FRFSet)
    assert all(a is b for a, b in zip(as_frfs(est), est.frfs, strict=True)) and est.kind == "receptance"
    both = as_frfs([model, est])
    assert [m.label for m in both] == [m.label for m in pairs + est.frfs] and both[-1] is est.frfs[-1]
    with pytest.raises(InputError, match="kind"):
        FRFData(f, np.ones(f.size), "nonsense")
