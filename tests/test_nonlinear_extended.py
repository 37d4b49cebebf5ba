"""The nonlinear model on the extended model (ball set r and cage c as their own DOFs).

The Hertzian contacts replace the stiffness of the extended model's
``inner-contact`` (i-r) and ``outer-contact`` (r-o) links, each its share of
the bearing's compliance.  Checked against: the 4-DOF nonlinear model (static
state, tangent stiffness, the limit of small extra masses with its rate), the
bearing package's raceway Hertz constants, the linear FRF of the linearised
extended system (a second method), time integration of the same model (rbh's
own DOP853 loop on the transient equations, tests/orbit_reference.py, and
``simulate`` with the rotating cage) and the variational equations (Floquet
multipliers).
"""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import rbh
from orbit_reference import integrate_orbit
from rbh.analysis.frf import frf
from rbh.errors import InputError
from rbh.machine import MODEL_BUILDERS
from rbh.nonlinear.model import build_model
from rbh.nonlinear.response import frequency_response, harmonic_balance_problem
from rbh.nonlinear.shooting import shoot
from rbh.nonlinear.stability import monodromy
from rbh.nonlinear.transient import equations, monodromy_time_domain, simulate, speed_profile
from rbh.system import Coefficient2x2, Link, System

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
BASE = {"nonlinear.Z": 8, "nonlinear.K_n": "from-k_b", "nonlinear.clearance": "15 um", "nonlinear.mode": "frozen"}
RING_DOFS = ("x_i", "y_i", "x_o", "y_o")


def pair(over=None, name="paper"):
    """The same machine as a 4-DOF and as an extended nonlinear model."""
    o = dict(BASE)
    o.update(over or {})
    m4 = build_model(rbh.load_machine(name, o))
    me = build_model(rbh.load_machine(name, {**o, "model.dofs": "extended"}))
    return m4, me


def inner_share(model):
    return model.info["extended"]["inner_share"]


@pytest.mark.parametrize("mode", ["frozen", "cage-averaged"])
def test_static_state_and_tangent_stiffness_are_the_4dof_ones(mode):
    """With the clearance split like the compliance the ball set sits at the split point; the rings as in 4 DOF."""
    m4, me = pair({"nonlinear.mode": mode})
    assert me.dofs == ("x_i", "y_i", "x_o", "y_o", "x_r", "y_r", "x_c", "y_c")
    assert [link.name for link in me.links] == ["inner-contact", "outer-contact"]
    q4, qe = m4.static_equilibrium(), me.static_equilibrium()
    scale = np.max(np.abs(q4))
    assert np.max(np.abs(qe[:4] - q4)) < 1e-9 * scale
    s = inner_share(me)
    yi, yo, yr, yc = (qe[me.index(d)] for d in ("y_i", "y_o", "y_r", "y_c"))
    assert yr == pytest.approx(yo + (1 - s) * (yi - yo), rel=1e-9)  # deflections s d and (1 - s) d
    assert yc == pytest.approx(yr, rel=1e-9)  # the cage link carries no static force
    # the force balance of the whole model, and the series tangent stiffness equals the 4-DOF K_t = K_b along Q
    f, _ = me.bearing(qe)
    assert np.max(np.abs(me.K @ qe + f - me.static_force)) < 1e-9 * 9000
    Kt4, Kte = m4.tangent_stiffness(), me.tangent_stiffness()
    assert np.max(np.abs(Kte - Kt4)) < 1e-8 * np.max(np.abs(Kt4))
    assert Kte[1, 1] == pytest.approx(1.0833e8, rel=1e-9)  # from-k_b matched in the extended model too
    # each link's tangent is K_t / share (the linear extended model's K_b / s and K_b / (1 - s))
    kt = me.link_tangents(qe)
    assert np.max(np.abs(kt["inner-contact"] * s - Kt4)) < 1e-8 * np.max(np.abs(Kt4))
    assert np.max(np.abs(kt["outer-contact"] * (1 - s) - Kt4)) < 1e-8 * np.max(np.abs(Kt4))
    # the model's n x n tangent is the derivative of its contact force (central differences)
    h = 1e-10
    J = np.column_stack([(me.bearing(qe + h * e)[0] - me.bearing(qe - h * e)[0]) / (2 * h) for e in np.eye(me.n)])
    assert np.max(np.abs(J - me.bearing(qe)[1])) < 1e-5 * np.max(np.abs(J))


def test_rigid_support_fixes_the_outer_ring_and_keeps_the_4dof_static_state():
    """support.type = 'rigid': node o is fixed, the outer contacts join the ball set to the ground."""
    m4, me = pair({"support.type": "rigid"})
    assert me.dofs == ("x_i", "y_i", "x_r", "y_r", "x_c", "y_c")
    q4, qe = m4.static_equilibrium(), me.static_equilibrium()
    assert np.max(np.abs(qe[:2] - q4)) < 1e-9 * np.max(np.abs(q4))
    assert qe[me.index("y_r")] == pytest.approx((1 - inner_share(me)) * q4[1], rel=1e-9)
    assert np.max(np.abs(me.tangent_stiffness() - m4.tangent_stiffness())) < 1e-8 * 1.0833e8


def test_a_hertz_bearing_splits_into_its_raceway_constants():
    """The links' K_n are the inner and outer raceway constants the bearing package computes from the geometry."""
    machine = rbh.load_machine("bearing_6312", {"model.dofs": "extended", "bearing.clearance": "20 um"})
    model = build_model(machine)
    inner, outer = machine.bearing.rolling.contacts
    c_in, c_out = (c for _, c in model.link_contacts)
    assert c_in.K_n == pytest.approx(inner.constant, rel=1e-9)
    assert c_out.K_n == pytest.approx(outer.constant, rel=1e-9)
    # the clearances add up to the bearing's radial clearance, split like the compliance
    s = inner_share(model)
    assert c_in.radial_clearance + c_out.radial_clearance == pytest.approx(model.contact.radial_clearance, rel=1e-12)
    assert c_in.radial_clearance == pytest.approx(s * model.contact.radial_clearance, rel=1e-12)
    d = model.describe()
    assert [x["link"] for x in d["contact_links"]] == ["inner-contact", "outer-contact"]
    assert d["dofs"][-4:] == ["x_r", "y_r", "x_c", "y_c"]


@pytest.mark.parametrize("mode", ["frozen", "cage-averaged"])
def test_small_forcing_equals_the_linear_frf_of_the_linearised_extended_system(mode):
    """(a) 1 N about the loaded state, no clearance: HBM amplitude = |H| of the linearised System (rbh.frf)."""
    m = rbh.load_machine(
        "paper_extended",
        {
            **BASE,
            "nonlinear.mode": mode,
            "nonlinear.clearance": "0 um",
            "forcing": [{"dof": "y_i", "amplitude": "1 N"}],
        },
    )
    model = build_model(m)
    res = frequency_response(model, 20, 200, 3, h_check=0, progress=False)
    lin = model.linearized_system()
    assert {link.name for link in lin.links} >= {"inner-contact", "outer-contact", "cage"}
    outs = ["y_i", "y_o", "y_r", "y_c"]
    H = frf(lin, "y_i", outs, res.f_hz)
    for j, d in enumerate(outs):
        ref = np.abs(H.H[:, j, 0])
        assert np.max(np.abs(res.amplitude_of(d) - ref) / ref) < 2e-4, d
    # the linearised contacts are the tangents, not the linear model's K_b / s (anisotropic under load)
    s = inner_share(model)
    assert lin.link("inner-contact").stiffness.constant[0, 0] < 0.9e8 / s
    assert res.stable.all()


@pytest.fixture(scope="module")
def example():
    """examples/hbm_forced_clearance_extended.toml: 15 um clearance, 2.5 kN shaker force, frozen cage, 8 DOFs."""
    model = build_model(rbh.load_machine(EXAMPLES / "hbm_forced_clearance_extended.toml"))
    return model, frequency_response(model, 40, 110, 7, h_check=0, progress=False)


def solutions_at(result, f):
    return np.flatnonzero(np.diff(np.sign(result.f_hz - f)) != 0)


def hbm_at(model, result, i, f, H=7):
    hb = harmonic_balance_problem(model, H)
    X, _ = hb.solve(result.X[i], 2 * np.pi * f, result.continuation["x_ref_m"], result.continuation["f_ref_n"])
    return hb, X


def test_example_is_multivalued_near_the_resonance_like_the_4dof_one(example):
    model, r = example
    folds = [r.f_hz[p] for p, k in enumerate(r.bifurcation) if k == "fold"]
    assert len(folds) == 2 and 61.0 < min(folds) < max(folds) < 62.0
    assert len(solutions_at(r, 61.4)) == 3
    # contacts are lost over part of the period near the peak: elements of both raceways open
    hb = harmonic_balance_problem(model, 7)
    p = int(np.argmax(r.amplitude_of("y_i")))
    gaps = model.periodic_switching()(hb.to_time(r.X[p].reshape(hb.nc, hb.n)), hb.tau)
    assert gaps.shape[1] == 2 * model.contact.Z
    assert np.all(np.any(gaps > 0, axis=0) | np.all(gaps < 0, axis=0))
    assert np.any(np.all(gaps < 0, axis=1))  # instants with every contact of the rings open


@pytest.mark.parametrize("f,branch,periods", [(61.4, 0, 12), (61.4, 2, 12), (45.0, 0, 8), (100.0, 0, 15)])
def test_harmonic_balance_equals_time_integration(example, f, branch, periods):
    """(b) The same extended model integrated in time from the HBM state perturbed by 1 % lands on it again."""
    model, r = example
    i = solutions_at(r, f)[branch]
    hb, X = hbm_at(model, r, i, f)
    q0, v0 = hb.state_at(X, 2 * np.pi * f)
    ti = integrate_orbit(model, f, q0 + 0.01 * (q0 - X[: hb.n]), 1.01 * v0, periods, rtol=1e-9)
    a_hbm, a_ti = hb.peak_amplitudes(X), ti.amplitude()
    for d in ("y_i", "y_o", "y_r"):
        j = model.index(d)
        assert abs(a_ti[d] - a_hbm[j]) / a_hbm[j] < 0.01, (d, f, a_ti[d], a_hbm[j])
    if f == 61.4:  # near the resonance elements are loaded and unloaded along the (last period of the) orbit
        loaded = model.loaded_elements(ti.q)
        assert loaded.min() < loaded.max()


def test_floquet_multipliers_match_the_variational_equations(example):
    """Stability of the HBM orbit (Hill / monodromy on the harmonic balance) vs the variational equations."""
    model, r = example
    f = 61.4
    hb, X = hbm_at(model, r, solutions_at(r, f)[0], f)
    w = 2 * np.pi * f
    _, _, phi = speed_profile(0.0)
    restoring, stiffness, external = equations(model, "frozen", phi, f)
    y0 = np.concatenate(hb.state_at(X, w))
    ref = np.linalg.eigvals(monodromy_time_domain(model.M, model.C, model.K, restoring, stiffness, external, y0, 1 / f))
    mu = np.linalg.eigvals(monodromy(hb, X, w)[0])
    ref, mu = ref[np.argsort(-np.abs(ref))], mu[np.argsort(-np.abs(mu))]
    assert np.max(np.abs(np.abs(mu) - np.abs(ref))) < 2e-3
    assert np.abs(ref[0]) < 1  # the lower branch is stable
    # shooting on the true orbit, with the contact changes of both raceways (2 Z gaps) as events
    sh = shoot(hb, X, w)
    assert sh.converged and sh.events > 0
    assert np.max(np.abs(np.abs(sh.multipliers) - np.abs(ref))) < 2e-3


def _extended_guess(X4, model4, model_e, hb_e):
    """An extended HBM vector from a 4-DOF one: the ball set and the cage at the static split point."""
    s = inner_share(model_e)
    nc = X4.size // model4.n
    X = np.zeros((nc, model_e.n))
    Y = X4.reshape(nc, model4.n)
    for d in RING_DOFS:
        X[:, model_e.index(d)] = Y[:, model4.index(d)]
    for ax in "xy":
        qi, qo = Y[:, model4.index(f"{ax}_i")], Y[:, model4.index(f"{ax}_o")]
        X[:, model_e.index(f"{ax}_r")] = X[:, model_e.index(f"{ax}_c")] = qo + (1 - s) * (qi - qo)
    return X.reshape(-1)


def test_small_extra_masses_approach_the_4dof_model_at_first_order():
    """(c) m_r, m_c -> eps m_r, eps m_c: the rings' harmonics approach the 4-DOF ones as eps (measured rate)."""
    path = EXAMPLES / "hbm_forced_clearance_extended.toml"
    m4 = build_model(rbh.load_machine(path, {"model.dofs": 4}))
    r4 = frequency_response(m4, 40, 110, 7, h_check=0, progress=False)
    hb4 = harmonic_balance_problem(m4, 7)
    ref = {}
    for f, branch in ((45.0, 0), (61.4, 0), (61.4, 2), (100.0, 0)):
        i = solutions_at(r4, f)[branch]
        X4, _ = hb4.solve(r4.X[i], 2 * np.pi * f, r4.continuation["x_ref_m"], r4.continuation["f_ref_n"])
        ref[f, branch] = X4
    errors = {}
    for eps in (0.1, 0.01):
        over = {"extended.m_r": f"{0.361 * eps} kg", "extended.m_c": f"{0.0773 * eps} kg"}
        me = build_model(rbh.load_machine(path, over))
        hbe = harmonic_balance_problem(me, 7)
        err = 0.0
        for (f, _branch), X4 in ref.items():
            Xe, _ = hbe.solve(
                _extended_guess(X4, m4, me, hbe), 2 * np.pi * f, r4.continuation["x_ref_m"], r4.continuation["f_ref_n"]
            )
            Ye = Xe.reshape(hbe.nc, me.n)[:, [me.index(d) for d in RING_DOFS]]
            Y4 = X4.reshape(hb4.nc, m4.n)
            Y4 = Y4[:, [m4.index(d) for d in RING_DOFS]]
            err = max(err, float(np.max(np.abs(Ye - Y4)) / np.max(np.abs(Y4[1:]))))
        errors[eps] = err
    rate = math.log10(errors[0.1] / errors[0.01])
    assert 0.8 < rate < 1.2, errors  # first order in the extra masses
    assert errors[0.01] < 5e-4, errors  # measured 2.0e-4 (2.0e-3 at eps = 0.1)


def test_a_split_share_that_contradicts_the_hertz_constants_is_refused(run_cli, tmp_path):
    """(d) [extended] inner_share with a Hertz bearing: its raceway constants fix the split."""
    over = {"model.dofs": "extended", "extended.inner_share": 0.4}
    with pytest.raises(InputError) as err:
        build_model(rbh.load_machine("bearing_6312", over))
    assert err.value.field == "extended.inner_share"
    out = tmp_path / "frc.png"
    r = run_cli(
        "hbm", "bearing_6312", "--set", "model.dofs=extended", "--set", "extended.inner_share=0.4", "--plot", out
    )
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "extended.inner_share" in lines[0]
    assert not out.exists()


def test_a_model_whose_bearing_the_contacts_cannot_replace_is_refused(monkeypatch):
    """(d) A registered [model] without a bearing link (nor the extended split): refused naming model.dofs."""

    def lumped(machine):
        pad = Link("pad", "i", None, Coefficient2x2.diagonal(1e8), Coefficient2x2.diagonal(1e3))
        return System({"i": machine.masses["i"]}, [pad], (), machine.load.by_dof(), {"model": "lumped (test)"})

    monkeypatch.setitem(MODEL_BUILDERS, "lumped", lumped)
    m = rbh.load_machine("paper", {**BASE, "model.dofs": "lumped", "frf.output": "y_i"})
    with pytest.raises(InputError) as err:
        build_model(m)
    assert err.value.field == "model.dofs"


def test_clearance_refusals_name_their_field_in_the_extended_model_too():
    m = rbh.load_machine("paper_extended", {**BASE, "load.Q": "0 N", "nonlinear.K_n": "8e9 N/m^1.5"})
    with pytest.raises(InputError) as err:
        build_model(m).static_equilibrium()
    assert err.value.field == "load.Q"
    # a frozen cage with a large clearance: one loaded element, no lateral stiffness
    m = rbh.load_machine("paper_extended", {**BASE, "nonlinear.clearance": "500 um", "nonlinear.K_n": "8e9 N/m^1.5"})
    with pytest.raises(InputError) as err:
        build_model(m).static_equilibrium()
    assert err.value.field == "nonlinear.clearance"


def test_rotating_cage_runs_on_the_extended_model():
    """Varying compliance of a balanced rotor: both raceways' contacts turn with the cage; HBM vs time integration."""
    over = {**BASE, "nonlinear.mode": "rotating-cage", "nonlinear.cage_speed_ratio": 0.4, "nonlinear.clearance": "5 um"}
    me = build_model(rbh.load_machine("paper_extended", over))
    res = frequency_response(me, 150, 160, 5, h_check=0, progress=False)
    f = float(res.f_hz[len(res.f_hz) // 2])
    hb = harmonic_balance_problem(me, 5)
    X, _ = hb.solve(res.X[len(res.f_hz) // 2], 2 * np.pi * f, res.continuation["x_ref_m"], res.continuation["f_ref_n"])
    speed = me.speed_for(2 * np.pi * f) / (2 * np.pi)
    q0, v0 = hb.state_at(X, 2 * np.pi * f)
    ti = simulate(me, 10 / f, speed, initial=(q0, v0), rtol=1e-9)
    a_hbm, a_ti = hb.peak_amplitudes(X), ti.amplitude()
    j = me.index("y_i")
    assert abs(a_ti["y_i"] - a_hbm[j]) / a_hbm[j] < 0.01  # measured 3.1e-5
    assert dataclasses.is_dataclass(me) and me.describe()["mode"] == "rotating-cage"


def test_cli_hbm_simulate_and_nonlinear_modes_on_the_extended_model(cli, tmp_path):
    """The commands a user runs on the extended example: every DOF in the output, units in the keys."""
    from test_travel import _unitless_numbers

    p = cli(
        "hbm",
        EXAMPLES / "hbm_forced_clearance_extended.toml",
        "--fmin",
        "90",
        "--fmax",
        "110",
        "--harmonics",
        "3",
        "--h-check",
        "0",
        "--json",
        "--plot",
        tmp_path / "frc.png",
        "--plot-dof",
        "y_r",
    )
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert set(out["points"][0]["amplitude"]) == {"x_i", "y_i", "x_o", "y_o", "x_r", "y_r", "x_c", "y_c"}
    assert not _unitless_numbers(out)
    assert (tmp_path / "frc.png").stat().st_size > 10_000
    p = cli("simulate", "hbm_forced_clearance_extended", "--t-end", "0.02", "--forcing-frequency", "100 Hz", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["amplitude_m"]["y_r"] > 0 and out["period_s"] == 0.01
    assert [x["link"] for x in out["model"]["contact_links"]] == ["inner-contact", "outer-contact"]
    assert not _unitless_numbers(out)
    # (a few amplitudes: the output's DOFs are the subject, the backbone is tests/test_nonlinear_modes.py's)
    p = cli("nonlinear-modes", "hbm_forced_clearance_extended", "--mode", "1", "--points", "4", "--json")
    assert p.returncode == 0, p.stderr
    assert "y_r" in json.loads(p.stdout)["dofs"]


def test_parameter_continuation_in_the_clearance_moves_both_raceways():
    """`--parameter nonlinear.clearance` on the extended model: the end point is the direct solve at that clearance.

    The links' contact laws derive from the bearing's, so a continuation that replaces the bearing's
    clearance moves the clearance of both raceway sets (a stale copy would solve another model).
    """
    from rbh.nonlinear.parameter import parameter_response

    path = EXAMPLES / "hbm_forced_clearance_extended.toml"
    machine = rbh.load_machine(path)
    res = parameter_response(machine, "nonlinear.clearance", 10e-6, 20e-6, "SI", 100.0, 3, h_check=0, progress=False)
    assert res.reached_end and res.values[-1] == pytest.approx(20e-6, rel=1e-12)
    K_n = build_model(machine.derive({"nonlinear.clearance": 10e-6})).contact.K_n
    direct = build_model(machine.derive({"nonlinear.clearance": 20e-6, "nonlinear.K_n": f"{K_n!r} N/m^1.5"}))
    assert [c.radial_clearance for _, c in direct.link_contacts] == pytest.approx(
        [inner_share(direct) * 20e-6, (1 - inner_share(direct)) * 20e-6], rel=1e-12
    )
    hb = harmonic_balance_problem(direct, 3)
    X, _ = hb.solve(res.X[-1], 2 * np.pi * 100.0, res.continuation["x_ref_m"], res.continuation["f_ref_n"])
    a = hb.peak_amplitudes(X)
    for d in ("y_i", "y_r"):
        j = direct.index(d)
        assert res.amplitude[-1, j] == pytest.approx(a[j], rel=1e-6)
