"""Progress counters never pass their total; ``rbh paper`` counts its steps right and prints no warning."""

from __future__ import annotations

import io
import re

import pytest

from conftest import EXAMPLES
from rbh.progress import Progress

COUNT = re.compile(r": (\d+)/(\d+) \((\d+) %\)")


def _counts(text: str) -> list[tuple[int, int, int]]:
    return [tuple(map(int, m.groups())) for m in COUNT.finditer(text)]


def test_a_counter_shows_at_most_its_total(monkeypatch):
    monkeypatch.delenv("RBH_PROGRESS_STRICT", raising=False)
    out = io.StringIO()
    bar = Progress(3, "work", enabled=True, interval=0.0, stream=out)
    for _ in range(5):
        bar.update()
    counts = _counts(out.getvalue())
    assert counts == [(1, 3, 33), (2, 3, 67), (3, 3, 100)]  # the steps beyond the total print nothing more
    assert bar.count == 3 and bar.overrun == 2
    bar2 = Progress(4, "work", enabled=True, interval=0.0, stream=io.StringIO())
    bar2.update(3)
    bar2.update(3)  # one step too many in one update
    assert bar2.count == 4 and bar2.overrun == 2


def test_a_wrong_total_raises_when_strict(monkeypatch):
    monkeypatch.setenv("RBH_PROGRESS_STRICT", "1")
    bar = Progress(2, "work", enabled=False)
    bar.update(2)
    with pytest.raises(RuntimeError, match="counted 3 of 2"):
        bar.update()


def test_paper_counts_its_steps_and_prints_no_warning(cli, tmp_path, monkeypatch):
    """The README's first command: progress up to n/n exactly, and no warning about rbh's own trial cases."""
    monkeypatch.setenv("RBH_PROGRESS", "1")
    monkeypatch.setenv("RBH_PROGRESS_STRICT", "1")  # a step beyond the total raises instead of being clipped
    r = cli("paper", "--out", "p")
    assert r.returncode == 0, r.stderr[-3000:]
    assert "warning" not in r.stderr.lower(), r.stderr
    counts = _counts(r.stderr)
    assert counts and all(k <= n and pct <= 100 for k, n, pct in counts), counts
    assert counts[-1][0] == counts[-1][1], "the last step is the total"
    assert (tmp_path / "p" / "report.md").is_file()


@pytest.mark.parametrize(
    "args",
    [
        ["nonlinear-modes", EXAMPLES / "hbm_forced_clearance.toml", "--points", "6"],
        ["sweep", "paper", "--vary", "support.thickness=1 mm:3 mm:7", "--chunk", "3"],
        ["sweep", EXAMPLES / "paper_running.toml", "--vary", "support.thickness=2 mm:3 mm:9"],  # design by design
    ],
    ids=["nonlinear-modes", "sweep-vectorised", "sweep-design-by-design"],
)
def test_commands_with_a_total_never_pass_it(cli, monkeypatch, args):
    monkeypatch.setenv("RBH_PROGRESS", "1")
    monkeypatch.setenv("RBH_PROGRESS_STRICT", "1")
    r = cli(*args)
    assert r.returncode == 0, r.stderr[-3000:]
    counts = _counts(r.stderr)
    assert counts and all(k <= n for k, n, _ in counts) and counts[-1][0] == counts[-1][1], counts
