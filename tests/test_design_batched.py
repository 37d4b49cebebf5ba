"""rbh design on the batched kernel (rbh.analysis.batch) against a loop over the one-design analyses.

The loop builds every design from its configuration (``Machine.derive``) and
evaluates it with ``rbh.analysis.unbalance.unbalance_response`` (band forces,
orbit, grid of the critical-speed search) and ``rbh.analysis.static.static``
(deflection, strain).  Its critical speeds and half-power points are then
located to round-off by Brent's method on the direct solve of that one system:
the slope of the orbit amplitude, d|Q|/dOmega from dQ = D^-1 (dF - dD Q), for a
peak; the amplitude minus peak / sqrt 2 for a half-power point.  (The golden
section of ``unbalance_response`` compares nearly equal amplitudes near the top
and so stops at about sqrt(eps) of the peak's width, ~5e-10 relative here.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import rbh
import rbh.analysis.batch as akernel
from rbh.errors import InputError
from rbh.analysis.static import static
from rbh.analysis.unbalance import orbit_axes, required_margin, separation_margin, unbalance_response
from rbh.design import parse_constraint, parse_vary, run_design

OPERATING = (2900 / 60, 3000 / 60)
SPEEDS = np.linspace(0.02 * OPERATING[1], 2.5 * OPERATING[1], 300)  # run_design's default search grid
BAND = np.linspace(*OPERATING, 5)
RTOL = 1e-10
CONSTRAINTS = ("margin>=0.2", "strain<=0.15", "static_deflection<=0.6 mm")


def machine(damping="hysteretic", bearing=None):
    raw = {
        "masses": {"m_i": 140.0, "m_o": 115.0},
        "bearing": bearing or {"model": "linear", "k": 1.0833e8, "c": 2000.0},
        "support": {
            "type": "shear-pad",
            "E": 60e6,
            "nu": 0.49,
            "eta": 0.12,
            "damping": damping,
            "thickness": 2e-3,
            "area": 5.408e-3,
        },
        "load": {"Q": 9000.0},
        "unbalance": {"eccentricity": "10 um"},
    }
    return rbh.machine_from_dict(raw)


def _direct(system, U):
    """Orbit amplitude at the shaft and its speed derivative, by solves of D(Omega) of one design."""
    M, C, K = system.constant_matrices()
    ix = system.dofs.index("x_i")

    def q_dq(s):
        w = 2 * np.pi * s
        D = K + 1j * w * C - w**2 * M
        F = np.zeros(system.n, dtype=complex)
        F[ix], F[ix + 1] = U * w**2, -1j * U * w**2
        q = np.linalg.solve(D, F)
        dq = np.linalg.solve(D, 2 * F / w - (1j * C - 2 * w * M) @ q)
        return q[ix : ix + 2], dq[ix : ix + 2]

    def amp(s):
        q, _ = q_dq(s)
        return orbit_axes(q[0], q[1])[0]

    def slope(s):
        q, dq = q_dq(s)
        total = 0.0
        for sign in (1, -1):
            z, dz = q[0] + sign * 1j * q[1], dq[0] + sign * 1j * dq[1]
            if abs(z) > 0:
                total += (np.conj(z) * dz).real / abs(z)
        return total

    return amp, slope


def reference(m, t):
    """Metrics of one design by the one-design analyses (see the module notes)."""
    d = m.derive({"support.thickness": float(t)})
    system, spec = d.system(), d.extras["unbalance"]
    U = spec.moment_kg_m(d.masses, OPERATING[1])
    rb = unbalance_response(system, spec, BAND, OPERATING)
    st = static(system).links["support"]
    r = unbalance_response(system, spec, SPEEDS, OPERATING)
    amp, slope = _direct(system, U)
    h = SPEEDS[1] - SPEEDS[0]
    crit, margins, over = [], [], []
    for c in r.criticals:
        nc = brentq(slope, c["speed_hz"] - h, c["speed_hz"] + h, xtol=1e-15, rtol=1e-15)
        half = amp(nc) / math.sqrt(2)
        af = None  # no half-power point on one side inside the sweep (e.g. two close criticals): no AF
        if c["n1_hz"] is not None and c["n2_hz"] is not None:
            n1 = brentq(lambda s, half=half: amp(s) - half, c["n1_hz"] - h, nc, xtol=1e-15, rtol=1e-15)
            n2 = brentq(lambda s, half=half: amp(s) - half, nc, c["n2_hz"] + h, xtol=1e-15, rtol=1e-15)
            af = nc / (n2 - n1)
        sm = float(separation_margin(nc, *OPERATING))
        crit.append(60 * nc)
        margins.append(sm)
        over.append(sm - required_margin(af, nc < OPERATING[0]))
    return {
        "foundation_force": rb.force_foundation_n.max(),
        "amplitude": rb.orbit("i")[0].max(),
        "static_deflection": float(np.hypot(*st.deflection)),
        "strain": st.checks["strain"],
        "critical_rpm": crit,
        "margin": min(margins),
        "api_margin": min(over),
    }


def _run(m, method="auto", n=17):
    return run_design(
        m,
        OPERATING,
        [parse_vary("support.thickness=1.2 mm:9 mm")],
        [parse_constraint(c) for c in CONSTRAINTS],
        ["foundation_force"],
        grid=n,
        refine=0,
        progress=False,
        method=method,
    )


@pytest.mark.parametrize(
    "case",
    [
        "hysteretic",
        "paper",  # viscous: c = 2 eta k / omega_n (real K, C)
        "coupled",  # bearing with cross terms: x and y in one block, one expansion
    ],
)
def test_batched_study_equals_one_design_loop(case):
    bearing = None
    if case == "coupled":
        bearing = {"model": "linear", "kx": 3e7, "ky": 1.2e7, "kxy": 4e6, "kyx": 4e6, "c": 2000.0}
    m = machine("paper" if case == "paper" else "hysteretic", bearing)
    res = _run(m)
    assert res.info["designs_by_modal_expansion"] == res.cat_index.size  # every design on the batched kernel
    ts = res.values["support.thickness"]
    refs = [reference(m, t) for t in ts]
    for key in ("foundation_force", "amplitude", "static_deflection", "strain"):
        want = np.array([r[key] for r in refs])
        np.testing.assert_allclose(res.metrics[key], want, rtol=RTOL, err_msg=key)
    two = 0
    for j, r in enumerate(refs):
        assert len(res.criticals[j]) == len(r["critical_rpm"])
        np.testing.assert_allclose(res.criticals[j], r["critical_rpm"], rtol=RTOL)
        two += len(r["critical_rpm"]) >= 2
        # margins are differences of speeds over a speed: O(1) quantities compared absolutely
        assert res.metrics["margin"][j] == pytest.approx(r["margin"], abs=RTOL)
        assert res.metrics["api_margin"][j] == pytest.approx(r["api_margin"], abs=RTOL)
    if case == "coupled":
        assert two >= len(refs) // 2  # anisotropic: x-like and y-like criticals, elliptic orbits
    # the same ranking: feasibility by the same constraints, order of the objective, the same best design
    ref_metrics = {k: np.array([r[k] for r in refs]) for k in ("margin", "strain", "static_deflection")}
    feas = np.all(
        [parse_constraint(c).violation(ref_metrics[parse_constraint(c).metric]) <= 0 for c in CONSTRAINTS], axis=0
    )
    np.testing.assert_array_equal(res.feasible, feas)
    assert 0 < feas.sum() < feas.size  # the constraints cut the range: the ranking is not trivial
    force = np.array([r["foundation_force"] for r in refs])
    np.testing.assert_array_equal(np.argsort(res.metrics["foundation_force"]), np.argsort(force))
    fi = np.flatnonzero(feas)
    assert res.best == fi[np.argmin(force[fi])]


def test_direct_path_agrees_with_the_modal_path():
    """method="direct" (the batched direct solve of D_rest + Z, the path of frequency-dependent layers)
    gives the same designs: forces to 1e-10, criticals to the golden section's ~sqrt(eps) of a peak width."""
    m = machine()
    a, b = _run(m), _run(m, "direct")
    assert b.info["designs_by_direct_solve"] == b.cat_index.size
    for key in ("foundation_force", "amplitude", "static_deflection", "strain"):
        np.testing.assert_allclose(a.metrics[key], b.metrics[key], rtol=RTOL, err_msg=key)
    for x, y in zip(a.criticals, b.criticals, strict=True):
        np.testing.assert_allclose(x, y, rtol=1e-8)
    np.testing.assert_array_equal(a.feasible, b.feasible)
    assert a.best == b.best


def test_designs_failing_the_expansion_check_take_the_direct_path(monkeypatch):
    """A design whose modal expansion fails its self-check is solved directly, with the same numbers."""
    m = machine()
    ref = _run(m, "direct", n=9)
    real = akernel.expansion

    def flaky(*args, **kwargs):
        exp = real(*args, **kwargs)
        exp.ok[::2] = False
        return exp

    monkeypatch.setattr(akernel, "expansion", flaky)
    got = _run(m, n=9)
    assert got.info["designs_by_direct_solve"] == 5 and got.info["designs_by_modal_expansion"] == 4
    for key in ("foundation_force", "amplitude"):
        np.testing.assert_allclose(got.metrics[key], ref.metrics[key], rtol=RTOL, err_msg=key)
    np.testing.assert_allclose(got.metrics["margin"], ref.metrics["margin"], rtol=0, atol=1e-8)


def test_bad_method_is_refused():
    with pytest.raises(InputError, match="method"):
        _run(machine(), "loop", n=3)


@pytest.mark.filterwarnings("ignore::rbh.errors.RbhWarning")
def test_block_solve_equals_the_dense_solve():
    """The direct path's closed-form 2x2 blocks (x and y decouple) and its LAPACK path for larger blocks
    give the dense solve's numbers, on the frequency-dependent layer of paper_running."""
    from rbh.design.batch import Category, evaluate_designs

    m = rbh.load_machine("paper_running")
    U = m.extras["unbalance"].moment_kg_m(m.masses, OPERATING[1])
    designs = [{"thickness": t} for t in (1.5e-3, 3.3e-3, 7e-3)]
    out = {}
    for blocks in ("2x2", None, "one 4x4"):
        cat = Category(m, SPEEDS, BAND, U)
        assert not cat.modal and cat.blocks == [[0, 2], [1, 3]]  # K(omega) of the PU law: the direct path
        if blocks != "2x2":
            cat.blocks = None if blocks is None else [[0, 1, 2, 3]]
        out[blocks] = evaluate_designs(cat, designs, OPERATING, False)
    for blocks in (None, "one 4x4"):
        for key in ("foundation_force", "amplitude", "static_deflection", "strain"):
            np.testing.assert_allclose(out["2x2"][key], out[blocks][key], rtol=RTOL, err_msg=key)
        for x, y in zip(out["2x2"]["critical_rpm"], out[blocks]["critical_rpm"], strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-8)  # golden section: ~sqrt(eps) of a peak width
