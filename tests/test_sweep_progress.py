"""A sweep built design by design shows progress in small batches, says once why, and counts warnings once."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import rbh
from conftest import EXAMPLES
from rbh.study import sweep as sweep_module
from rbh.study.chunk import allocate, evaluate_chunk, why_design_by_design
from rbh.study.sweep import FIRST_BATCH, batch_size, plan, run, sweep

RUNNING = EXAMPLES / "paper_running.toml"  # a frequency-dependent layer (fractional Zener): design by design


def test_batch_size_follows_the_measured_rate():
    assert batch_size(0, 0.0) == FIRST_BATCH
    assert batch_size(10, 2.0, target=1.0) == 5  # 5 designs/s: one second's worth
    assert batch_size(10, 0.0, target=1.0, cap=64) == 64  # never more than the chunk
    assert batch_size(1, 30.0, target=1.0) == 1  # a design slower than the target: one at a time
    assert batch_size(0, 0.0, cap=2) == 2


def test_why_design_by_design_names_the_reason():
    slow = plan(RUNNING, {"support.thickness": ["2 mm", "3 mm"]})
    assert "depends on frequency" in why_design_by_design(slow)
    assert why_design_by_design(plan("paper", {"support.thickness": ["2 mm", "3 mm"]})) is None


def _steps(monkeypatch) -> list[int]:
    from rbh.progress import Progress

    steps: list[int] = []
    real = Progress.update

    def update(self, step=1, message="", force=False):
        steps.append(step)
        real(self, step, message, force)

    monkeypatch.setattr(Progress, "update", update)
    return steps


def test_design_by_design_progress_comes_in_small_batches_with_the_same_numbers(monkeypatch):
    p = plan(RUNNING, {"support.thickness": "1.5 mm:4 mm:11"}, outputs=["modes", "peaks", "static"])
    steps = _steps(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        got = run(p, progress=False)  # one chunk of 2 000 designs at most: batches within it
        whole = allocate(p, p.size)
        evaluate_chunk(p, 0, p.size, into=whole)  # the same designs as one chunk
    assert steps[0] == FIRST_BATCH and len(steps) >= 2 and sum(steps) == p.size, steps
    for k, v in whole.items():  # the batched per-mode iteration converges per batch: equal to round-off
        np.testing.assert_allclose(got[k], v, rtol=1e-10, atol=0, equal_nan=True, err_msg=k)
    # and a design of it against the one-design analysis
    m = rbh.modal(rbh.load_machine(RUNNING, {"support.thickness": "1.5 mm"}).system())
    assert np.allclose(got["f_n_hz"][0], m.f_n_hz[: got["f_n_hz"].shape[1]], rtol=1e-8)


def test_vectorised_sweeps_still_go_chunk_by_chunk(monkeypatch):
    p = plan("paper", {"support.thickness": "1.5 mm:4 mm:11"})
    steps = _steps(monkeypatch)
    run(p, chunk_size=5, progress=False)
    assert steps == [5, 5, 1]


@pytest.mark.parametrize(
    "config, vary, exceeding",
    [
        ("paper", {"support.E": "30 MPa:70 MPa:9"}, None),  # vectorised: counted per chunk by the array builder
        (RUNNING, {"support.thickness": "1.5 mm:4 mm:9"}, 9),  # design by design: each design warns
    ],
    ids=["vectorised", "design-by-design"],
)
def test_a_warning_of_every_chunk_is_shown_once_with_the_total(config, vary, exceeding):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = sweep(config, vary, chunk_size=3, progress=False)
    strain = ds["support_strain"].values.ravel()
    allowable = ds["support_allowable_strain"].values.ravel()
    n_over = int(np.count_nonzero(strain > allowable))  # the designs that exceed, from the results themselves
    assert exceeding is None or n_over == exceeding
    assert n_over > 3, "more designs warn than one chunk holds"
    about = [str(w.message) for w in caught if "exceeds the allowable strain" in str(w.message)]
    assert len(about) == 1, about
    assert about[0].startswith(f"{n_over} warnings like this one in {strain.size} designs: "), about[0]


def test_cli_says_once_why_the_sweep_is_design_by_design(cli):
    r = cli("sweep", RUNNING, "--vary", "support.thickness=2 mm:3 mm:5", "--json")
    assert r.returncode == 0, r.stderr[-2000:]
    notes = [ln for ln in r.stderr.splitlines() if ln.startswith("rbh: note: sweep:")]
    assert len(notes) == 1 and "one at a time" in notes[0] and "depends on frequency" in notes[0], r.stderr
    r = cli("sweep", "paper", "--vary", "support.thickness=2 mm:3 mm:5", "--json")
    assert r.returncode == 0 and "rbh: note: sweep:" not in r.stderr, r.stderr


def test_a_cluster_run_counts_the_warnings_of_all_its_chunks_once():
    """The workers return their chunks' warnings; the sweep shows them once (no cluster needed: the task itself)."""
    from rbh.study.chunk import WarningTally, evaluate_chunk_tallied

    p = plan(RUNNING, {"support.thickness": "1.5 mm:4 mm:6"}, outputs=["static"])
    total = WarningTally()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for a in (0, 3):
            _, tally = evaluate_chunk_tallied(p, a, a + 3)
            total.merge(tally)
    assert not caught, "a task shows nothing itself"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        total.emit(p.size)
    texts = [str(w.message) for w in caught if "allowable strain" in str(w.message)]
    assert texts and texts[0].startswith("6 warnings like this one in 6 designs: ")
    assert sweep_module.SLOW_CHUNK < sweep_module.CHUNK
