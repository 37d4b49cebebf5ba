"""Frequency grids are the decimal grid the user wrote (0.3 Hz, not 0.30000000000000004), and exit codes are documented."""

from __future__ import annotations

import csv
import json
from decimal import Decimal
from pathlib import Path

import numpy as np
import pytest

from rbh.analysis.frf import frequency_grid

DOCS = Path(__file__).resolve().parents[1] / "docs"


@pytest.mark.parametrize("fmin, fmax, df", [(0.1, 2.0, 0.1), (0.0, 200.0, 0.1), (5.0, 7.0, 0.01), (0.0, 1.0, 0.25)])
def test_grid_is_the_nearest_double_of_each_decimal_frequency(fmin, fmax, df):
    f = frequency_grid(fmin, fmax, df)
    k = np.arange(f.size)
    exact = [float(Decimal(repr(fmin)) + int(j) * Decimal(repr(df))) for j in k]  # decimal arithmetic: no round-off
    assert f.tolist() == exact
    assert np.allclose(f, fmin + k * df, rtol=1e-14, atol=1e-14 * df)  # the same grid to round-off
    assert f[-1] == fmax


def test_a_step_without_a_short_decimal_is_left_as_computed():
    f = frequency_grid(0.0, 1.0, 1 / 3)
    assert np.array_equal(f, [0.0, 1 / 3, 2 / 3, 1.0])


def test_frf_csv_frequency_column_is_short(cli, tmp_path):
    r = cli("frf", "paper", "--fmin", "0.1", "--fmax", "3", "--df", "0.1", "--csv", "h.csv")
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "h.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    f = [row[0] for row in rows if row and not row[0].startswith("#")][1:]
    assert f == [repr(j / 10) for j in range(1, 31)], f[:5]  # 0.1, 0.2, 0.3 ... 3.0: the shortest text of j/10
    assert max(len(v) for v in f) == 3


def test_speed_too_close_exits_0_and_the_docs_say_what_the_exit_codes_mean(cli):
    r = cli("speed", "paper", "--speed", "68 Hz", "--json")  # at the first resonance of the paper's machine
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["ok"] is False
    text = (DOCS / "cli.md").read_text(encoding="utf-8")
    section = text[text.index("## Exit codes") :].split("\n## ", 1)[0]
    for needed in ("`0`", "`2`", "`130`", "`speed`", "TOO CLOSE", '"ok"'):
        assert needed in section, needed
