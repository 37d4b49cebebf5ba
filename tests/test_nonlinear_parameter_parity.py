"""Parameter continuation with the frequency mode's checks: AFT aliasing, the H-check of multipliers and labels.

Independent references: the frequency-mode stability of the solution at
the same (f, p) with the check's harmonics, from a model built directly at
p (no interpolation), and a harmonic balance with many more AFT samples.
"""

import math
import warnings
from itertools import pairwise

import numpy as np
import pytest

from rbh.config import load_machine
from rbh.nonlinear.continuation import continue_branch
from rbh.nonlinear.hbm import default_time_samples
from rbh.nonlinear.model import build_model
from rbh.nonlinear.parameter import ParameterResult, parameter_response
from rbh.nonlinear.response import ALIASING_TOLERANCE, aliasing, harmonic_balance_problem
from rbh.nonlinear.stability import stability

CONFIG = "examples/hbm_forced_clearance.toml"


@pytest.fixture(scope="module")
def machine():
    return load_machine(CONFIG)


@pytest.fixture(scope="module")
def amplitude_branch(machine):
    return parameter_response(
        machine, "forcing.0.amplitude", 1000.0, 2500.0, "N", 50.0, H=3, progress=False, shooting=False, step=0.1
    )


def test_h_check_covers_multipliers_and_labels(machine, amplitude_branch):
    r = amplitude_branch
    hc = r.continuation["h_convergence"]
    assert hc["H_check"] == 6 and hc["points_checked"] >= 3 and hc["labels_agree"]
    assert 0 <= hc["max_multiplier_change"] < 1e-2
    # the multiplier of a checked point at H = 6 equals the frequency mode's at the same (f, p): the model built
    # directly at p, the solution reached by frequency continuation, the stability of the frequency mode
    rec = hc["per_point"][-1]
    model = build_model(machine.derive({"forcing.0.amplitude": f"{rec['value']!r} N"}))
    hb6 = harmonic_balance_problem(model, 6)
    q0 = model.static_equilibrium(model.mode)
    Kt0 = model.bearing(q0, mode=model.mode)[1]
    w = 2 * math.pi * 50.0
    x_ref, f_ref = r.continuation["x_ref_m"], r.continuation["f_ref_n"]
    br = continue_branch(hb6, hb6.linear_guess(0.4 * w, q0, Kt0), 0.4 * w, w, x_ref=x_ref, f_ref=f_ref)
    assert br.omega[-1] == w
    mu = abs(stability(hb6, br.X[-1:], np.array([w]), shooting=False).multipliers[0, 0])
    assert rec["max_multiplier_check"] == pytest.approx(mu, abs=1e-6)
    # and at H = 3 the branch's own multiplier is the frequency mode's too
    i = int(np.argmin(np.abs(r.values - rec["value"])))
    assert rec["max_multiplier"] == pytest.approx(abs(r.multipliers[i, 0]), abs=1e-12)


def test_result_with_the_checks_round_trips_through_json(amplitude_branch, tmp_path):
    r = amplitude_branch
    text = r.to_json(tmp_path / "state.json", state=True)
    back = ParameterResult.from_json(tmp_path / "state.json")
    assert np.array_equal(back.X, r.X) and np.array_equal(back.multipliers, r.multipliers)
    assert back.continuation["h_convergence"] == r.continuation["h_convergence"]
    assert back.continuation["aliasing"] == r.continuation["aliasing"]
    assert back.to_json() == r.to_json() and ParameterResult.from_json(text).summary() == r.summary()


def test_time_samples_adapt_to_the_roller_exponent(machine):
    """Rollers (n = 10/9): the start count is the frequency mode's (4 x for n < 3/2), raised until the AFT
    aliasing check passes; the solution then agrees with a balance with 8 x the samples."""
    m = machine.derive({"nonlinear.exponent": 10 / 9})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the H-check's 'not converged' at H = 3 is not the subject
        r = parameter_response(
            m,
            "forcing.0.amplitude",
            2000.0,
            2400.0,
            "N",
            66.0,
            H=3,
            progress=False,
            shooting=False,
            step=0.2,
            h_check=0,
        )
    checks = r.continuation["aliasing"]
    assert checks[0]["time_samples"] == default_time_samples(3, 10 / 9)
    N = checks[-1]["time_samples"]
    assert r.info["time_samples"] == N and checks[-1]["relative_change"] <= ALIASING_TOLERANCE
    assert [c["time_samples"] for c in checks] == [checks[0]["time_samples"] * 2**k for k in range(len(checks))]
    # independent: the aliasing of the last point, recomputed on a directly built model
    model = build_model(m.derive({"forcing.0.amplitude": f"{float(r.values[-1])!r} N", **_fixed_kn(r)}))
    hb = harmonic_balance_problem(model, 3, n_time=N)
    assert aliasing(hb, r.X[-1:]) <= ALIASING_TOLERANCE
    hb8 = harmonic_balance_problem(model, 3, n_time=8 * N)
    w = 2 * math.pi * 66.0
    X8, _ = hb8.solve(r.X[-1], w, r.continuation["x_ref_m"], r.continuation["f_ref_n"])
    a, a8 = hb.peak_amplitudes(r.X[-1]), hb8.peak_amplitudes(X8)
    assert np.max(np.abs(a - a8)) < 1e-3 * np.max(a8)


def _fixed_kn(r):
    c = r.info.get("contact") or {}
    kn = c.get("K_n")
    return {} if kn is None else {"nonlinear.K_n": f"{kn!r} N/m^{c['exponent']:.12g}"}


def test_time_samples_are_doubled_until_the_aliasing_check_holds(machine, monkeypatch):
    """The loop of the frequency mode: with a tolerance the start count misses, N doubles until it holds."""
    import rbh.nonlinear.response as response

    monkeypatch.setattr(response, "ALIASING_TOLERANCE", 1e-5)
    m = machine.derive({"nonlinear.exponent": 10 / 9})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = parameter_response(
            m,
            "forcing.0.amplitude",
            2000.0,
            2400.0,
            "N",
            66.0,
            H=3,
            progress=False,
            shooting=False,
            step=0.2,
            h_check=0,
        )
    checks = r.continuation["aliasing"]
    assert len(checks) >= 2 and checks[0]["relative_change"] > 1e-5 >= checks[-1]["relative_change"]
    assert [c["time_samples"] for c in checks] == [checks[0]["time_samples"] * 2**k for k in range(len(checks))]
    assert all(a["relative_change"] > b["relative_change"] for a, b in pairwise(checks))
    assert r.info["time_samples"] == checks[-1]["time_samples"]


def test_branch_switching_at_a_symmetry_breaking_branch_point():
    """Rigid support at 72.95 Hz, force amplitude 17-20 kN: the symmetric (vertical) solution passes a branch
    point; the crossing branch (lateral x_i motion) continued to 20 kN solves the harmonic balance of the model
    built directly at 20 kN, is stable where the symmetric one is not, and travels with the result."""
    m = load_machine(CONFIG, [("support.type", "rigid")])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = parameter_response(
            m,
            "forcing.0.amplitude",
            17000.0,
            20000.0,
            "N",
            72.95,
            H=7,
            progress=False,
            shooting=False,
            h_check=0,
            branch_points=True,
        )
    assert any(b["kind"] == "branch-point" for b in r.bifurcation_points)
    assert len(r.crossing_branches) == 1
    b = r.crossing_branches[0]
    ix = r.dofs.index("x_i")
    assert r.amplitude[:, ix].max() < 1e-12 and b.amplitude[-1, ix] > 1e-5
    assert b.values[-1] == pytest.approx(20000.0, rel=1e-12)
    assert b.stable[-1] and not r.stable[-1]
    model = build_model(m.derive({"forcing.0.amplitude": "20 kN", **_fixed_kn(r)}))
    hb = harmonic_balance_problem(model, 7, n_time=r.info["time_samples"])
    f_ref = r.continuation["f_ref_n"]
    assert np.linalg.norm(hb.residual(b.X[-1], 2 * math.pi * 72.95)) < 1e-8 * f_ref
    back = ParameterResult.from_json(r.to_json(state=True))
    assert back.to_json() == r.to_json() and np.array_equal(back.crossing_branches[0].X, b.X)
    doc = r.report()
    assert doc["branch_point_branches"][0]["born_at_n"] == b.continuation["born_at"]


def test_cli_branch_points_with_a_parameter(run_cli, tmp_path):
    import json
    from pathlib import Path

    config = Path(__file__).resolve().parents[1] / CONFIG
    p = run_cli(
        "hbm", config, "--set", "support.type=rigid", "--parameter", "forcing.0.amplitude=17 kN:20 kN",
        "--frequency", "72.95 Hz", "--branch-points", "--no-shooting", "--h-check", "0", "--json",
        "--plot", tmp_path / "p.png",
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert len(doc["branch_point_branches"]) == 1 and (tmp_path / "p.png").stat().st_size > 0
    b = doc["branch_point_branches"][0]
    assert 17000 < b["born_at_n"] < 20000 and b["points"][-1]["amplitude"]["x_i"] > 1e-5
