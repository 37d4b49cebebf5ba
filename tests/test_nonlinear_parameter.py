"""Continuation of the harmonic-balance response in a configuration value at a fixed frequency."""

import json
from pathlib import Path

import numpy as np
import pytest

from rbh.config import load_machine
from rbh.errors import InputError
from rbh.nonlinear.continuation import continue_branch
from rbh.nonlinear.model import build_model
from rbh.nonlinear.parameter import parameter_response, parse_parameter_range
from rbh.nonlinear.response import harmonic_balance_problem

CONFIG = str(Path(__file__).resolve().parents[1] / "examples" / "hbm_forced_clearance.toml")  # any cwd


@pytest.fixture(scope="module")
def machine():
    return load_machine(CONFIG)


def _frequency_solution(machine, overrides, f_hz, H, x_ref, f_ref):
    """Independent: the HB solution at f_hz reached by frequency continuation from f_hz / 2, model built directly."""
    model = build_model(machine.derive(overrides))
    hb = harmonic_balance_problem(model, H)
    q0 = model.static_equilibrium(model.mode)
    Kt0 = model.bearing(q0, mode=model.mode)[1]
    w = 2 * np.pi * f_hz
    br = continue_branch(hb, hb.linear_guess(0.4 * w, q0, Kt0), 0.4 * w, w, x_ref=x_ref, f_ref=f_ref)
    assert br.omega[-1] == w
    return br.X[-1], hb


@pytest.fixture(scope="module")
def amplitude_branch(machine):
    return parameter_response(
        machine, "forcing.0.amplitude", 1000.0, 2500.0, "N", 50.0, H=3, progress=False, shooting=False, step=0.1
    )


def test_force_amplitude_matches_frequency_continuation(machine, amplitude_branch):
    r = amplitude_branch
    assert r.reached_end and r.values[0] == 1000.0 and r.values[-1] == 2500.0
    x_ref, f_ref = r.continuation["x_ref_m"], r.continuation["f_ref_n"]
    for i, amp in ((0, "1000 N"), (-1, "2500 N")):
        X, _ = _frequency_solution(machine, {"forcing.0.amplitude": amp}, 50.0, 3, x_ref, f_ref)
        assert np.max(np.abs(r.X[i] - X)) < 1e-6 * np.max(np.abs(X))
    # an interior point solves the equations of the model built directly at its value (the interpolation is exact)
    i = len(r) // 2
    model = build_model(machine.derive({"forcing.0.amplitude": f"{float(r.values[i])!r} N"}))
    hb = harmonic_balance_problem(model, 3)
    assert np.linalg.norm(hb.residual(r.X[i], 2 * np.pi * 50.0)) < 1e-8 * f_ref
    assert r.continuation["model_arrays_depending_on_parameter"] == ["forcing"]
    # the convergence check in H re-solved points with 6 harmonics: below resonance H = 3 is within 1 %
    hc = r.continuation["h_convergence"]
    assert hc["H_check"] == 6 and hc["points_checked"] >= 3 and 0 < hc["max_relative_change"] < 0.01
    # the response grows with the force below resonance
    assert np.all(np.diff(r.amplitude[:, 1]) > 0)


@pytest.fixture(scope="module")
def s_curve(machine):
    """The force-amplitude continuation through both folds at 62 Hz, and every value at which it built equations."""
    from rbh.nonlinear.parameter import ParameterProblem

    seen = []
    hb_at = ParameterProblem.hb_at

    def spy(self, p):
        seen.append((self, float(p)))
        return hb_at(self, p)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(ParameterProblem, "hb_at", spy)
        r = parameter_response(
            machine, "forcing.0.amplitude", 2200.0, 2500.0, "N", 62.0, H=5, progress=False, shooting=False, step=0.1
        )
    return r, seen


def test_folds_in_force_amplitude(machine, s_curve):
    """Inside the multivalued range (62 Hz) the amplitude-force curve has an S: two folds, unstable between."""
    r, _ = s_curve
    folds = [b for b in r.bifurcation_points if b["kind"] == "fold"]
    assert len(folds) == 2
    hi, lo = folds[0]["value"], folds[1]["value"]
    assert 2200 < lo < hi < 2500
    f_ref = r.continuation["f_ref_n"]
    for b in folds:
        i = b["index"]
        assert b["refined"]
        # the curve turns: the parameter increases then decreases (or the reverse) around the fold
        dp = np.diff(r.values[i - 2 : i + 2])
        assert dp[0] * dp[-1] < 0
        # det dR/dX (of the model built directly at each value) changes sign across the fold
        signs = []
        for j in (i - 1, i):
            m_j = build_model(machine.derive({"forcing.0.amplitude": f"{float(r.values[j])!r} N"}))
            hb = harmonic_balance_problem(m_j, 5)
            _, JX, _ = hb.residual_and_jacobians(r.X[j], 2 * np.pi * 62.0)
            signs.append(np.linalg.slogdet(JX)[0])
        assert signs[0] * signs[1] < 0
        # refined value beyond both neighbouring points
        near = r.values[i - 1 : i + 1]
        if b is folds[0]:
            assert b["value"] >= near.max() - 1e-9 * f_ref
        else:
            assert b["value"] <= near.min() + 1e-9 * f_ref
    # the middle branch (between the folds, in continuation order) is unstable, the outer ones stable
    i0, i1 = folds[0]["index"], folds[1]["index"]
    assert not np.any(r.stable[i0 + 1 : i1 - 1])
    assert np.all(r.stable[: i0 - 1]) and np.all(r.stable[i1 + 1 :])


def test_clearance_first_point_is_direct_solve(machine):
    # H = 3 is not converged at 61 Hz (the check warns of 17 %); the comparison is at equal H, so it is skipped
    r = parameter_response(
        machine, "nonlinear.clearance", 0.0, 40e-6, "m", 61.0, H=3, progress=False, shooting=False, step=0.1, h_check=0
    )
    assert r.reached_end and r.values[0] == 0.0 and r.values[-1] == pytest.approx(40e-6, abs=1e-18)
    assert r.continuation["model_arrays_depending_on_parameter"] == ["clearance"]
    x_ref, f_ref = r.continuation["x_ref_m"], r.continuation["f_ref_n"]
    # direct Newton at zero clearance from the linearised response (no continuation)
    model = build_model(machine.derive({"nonlinear.clearance": "0 um"}))
    hb = harmonic_balance_problem(model, 3)
    q0 = model.static_equilibrium(model.mode)
    w = 2 * np.pi * 61.0
    X, _ = hb.solve(hb.linear_guess(w, q0, model.bearing(q0, mode=model.mode)[1]), w, x_ref, f_ref)
    assert np.max(np.abs(r.X[0] - X)) < 1e-6 * np.max(np.abs(X))
    # at 40 um, with K_n held at its value matched at the start, the last point solves the directly built model
    kn = model.contact.K_n
    m40 = build_model(machine.derive({"nonlinear.clearance": "40 um", "nonlinear.K_n": f"{kn!r} N/m^1.5"}))
    hb40 = harmonic_balance_problem(m40, 3)
    assert np.linalg.norm(hb40.residual(r.X[-1], w)) < 1e-8 * f_ref


def test_parse_range():
    key, lo, hi, unit = parse_parameter_range("nonlinear.clearance=0 um:40 um")
    assert (key, lo, unit) == ("nonlinear.clearance", 0.0, "m") and hi == pytest.approx(4e-5, rel=1e-12)
    key, lo, hi, unit = parse_parameter_range("load.Q='1 kN:20 kN'")
    assert (key, lo, hi, unit) == ("load.Q", 1000.0, 20000.0, "N")
    assert parse_parameter_range("support.thickness=0.002:0.004")[3] == "SI"
    for bad in ("load.Q", "load.Q=1 kN", "load.Q=1 kN:2 mm", "load.Q=a:b", "load.Q=1 kN:1 kN", "=1:2"):
        with pytest.raises(InputError):
            parse_parameter_range(bad)


def test_cli_json_and_plot(tmp_path, cli):
    plot = tmp_path / "p.png"
    out = cli(
        "hbm",
        CONFIG,
        "--parameter",
        "forcing.0.amplitude=1 kN:1.5 kN",
        "--frequency",
        "50 Hz",
        "--harmonics",
        "3",
        "--no-shooting",
        "--step",
        "0.2",
        "--json",
        "--plot",
        str(plot),
    )
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["parameter"] == "forcing.0.amplitude" and d["f_hz"] == 50.0
    assert d["units"]["parameter_values_n"] == "N"
    v = d["parameter_values_n"]
    assert v[0] == 1000.0 and v[-1] == 1500.0 and len(d["points"]) == len(v)
    assert d["points"][0]["value_n"] == 1000.0 and "y_i" in d["points"][0]["amplitude"]
    assert d["continuation"]["reached_end"] and d["bifurcations"] == []
    assert plot.stat().st_size > 0


@pytest.mark.parametrize(
    "args",
    [
        ("--parameter", "nosuch.key=1 mm:2 mm", "--frequency", "61 Hz"),
        ("--parameter", "nonlinear.clearance=1 kN:2 kN", "--frequency", "61 Hz"),
        ("--parameter", "nonlinear.clearance=x:y", "--frequency", "61 Hz"),
        ("--parameter", "nonlinear.clearance=0 um:40 um"),
        ("--parameter", "load.Q=1 kN:2 kN", "--frequency", "61 Hz", "--fmin", "20"),
    ],
)
def test_cli_bad_input(args, cli):
    out = cli("hbm", CONFIG, *args, "--harmonics", "3")
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "error" in out.stderr and "Traceback" not in out.stderr


def test_layer_thickness_interpolated_model_solves_direct_model(machine):
    """A thickness enters K and C nonlinearly (k = G A / t): the interpolated points solve the directly built model."""
    r = parameter_response(
        machine, "support.thickness", 2e-3, 3e-3, "m", 50.0, H=3, progress=False, shooting=False, step=0.1
    )
    assert r.reached_end
    assert set(r.continuation["model_arrays_depending_on_parameter"]) == {"C", "K"}
    assert r.continuation["interpolation_error"] < 1e-6
    f_ref = r.continuation["f_ref_n"]
    for i in (len(r) // 3, -1):
        m_i = build_model(machine.derive({"support.thickness": f"{float(r.values[i])!r} m"}))
        hb = harmonic_balance_problem(m_i, 3)
        X, _ = hb.solve(r.X[i], 2 * np.pi * 50.0, r.continuation["x_ref_m"], f_ref)
        assert np.max(np.abs(X - r.X[i])) < 1e-5 * np.max(np.abs(X))


def test_equations_are_built_only_where_the_interpolated_model_is_the_model(machine, s_curve):
    """Every force amplitude at which the continuation built equations gives the directly built model's force.

    Regression: near the folds the corrector's line search tried -470 N and 24 kN, where the polynomial
    interpolation of the model (nodes on 2.2-2.5 kN) gave 256 N and 2.6 kN -- or exactly 0 N, which the
    harmonic balance refuses as "no excitation" (an InputError out of a valid run, seen under pytest-xdist).
    """
    r, seen = s_curve
    probs = {id(prob): prob for prob, _ in seen}
    assert len(probs) == 1
    prob = next(iter(probs.values()))
    ps = sorted(p for _, p in seen)
    assert ps[0] > 0, ps[0]  # a force amplitude the configuration accepts at all
    for p in (ps[0], ps[len(ps) // 2], ps[-1]):
        direct = build_model(machine.derive({"forcing.0.amplitude": f"{p!r} N"})).forcing
        np.testing.assert_allclose(prob.model_at(p).forcing, direct, rtol=1e-9, atol=0)
    # and the folds are found as before (the same S as without the spy)
    assert [b["kind"] for b in r.bifurcation_points].count("fold") == 2


@pytest.mark.slow
def test_fold_in_force_is_fold_in_frequency(machine, s_curve):
    """A fold in the force amplitude at 62 Hz, A* is a fold of the frequency response at A* at 62 Hz."""
    from rbh.nonlinear.response import frequency_response

    r, _ = s_curve
    a_star = r.bifurcation_points[0]["value"]
    model = build_model(machine.derive({"forcing.0.amplitude": f"{a_star!r} N"}))
    fr = frequency_response(model, 55.0, 66.0, 5, h_check=0, shooting=False, progress=False, step=0.02)
    folds = [b["f_hz"] for b in fr.bifurcation_points if b["kind"] == "fold"]
    assert min(abs(f - 62.0) for f in folds) < 1e-3
