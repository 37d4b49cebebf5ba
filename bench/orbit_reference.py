"""Benchmark: the tests' time-integration reference (rbh's DOP853 loop) against ``simulate`` (solve_ivp), same process.

    python bench/orbit_reference.py [--repeat N]   (from the repository root)

The harmonic balance of the nonlinear model is checked in the tests against
time integration from the HBM state perturbed by 1 %.  The same orbit is
integrated here both ways:

* ``simulate`` (:mod:`rbh.nonlinear.transient`): scipy's ``solve_ivp``
  (DOP853), its step bounded to an eighth of the shortest period of the
  model (the ball set's mode in the extended model);
* ``integrate_orbit`` (tests/orbit_reference.py): the same equations of
  motion as one matrix product, integrated by
  :func:`rbh.nonlinear.integrator.integrate_piecewise` with the steps its
  error control needs.

Cases: the 4-DOF example on its upper branch at 61.4 Hz (30 periods, rtol
1e-10: contacts open and close along the orbit) and the extended example
at 100 Hz (15 periods, rtol 1e-9).  Printed: seconds (best of N), the
ratio, right-hand-side evaluations, and the largest relative difference of
the peak amplitudes the tests compare (y_i, y_o, y_r).  Last, the cost of
the extended model's lean contact law per call with its stiffness
(``pointwise_nonlinearity``, what ``simulate`` evaluated for its force
before) and without (``pointwise_force``, what it evaluates now).  The
ratios, not the seconds, are the result: the machine is shared.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import timeit  # noqa: E402
import warnings  # noqa: E402
from functools import partial  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "tests"))

import rbh  # noqa: E402
from orbit_reference import integrate_orbit  # noqa: E402
from rbh.nonlinear.model import build_model  # noqa: E402
from rbh.nonlinear.response import frequency_response, harmonic_balance_problem  # noqa: E402
from rbh.nonlinear.transient import simulate  # noqa: E402
from timing import best_of  # noqa: E402

EXAMPLES = ROOT / "examples"
#: (example, sweep fmin, fmax, frequency Hz, solution index along the branch, periods, rtol)
CASES = (
    ("hbm_forced_clearance.toml", 20.0, 200.0, 61.4, 2, 30, 1e-10),
    ("hbm_forced_clearance_extended.toml", 90.0, 110.0, 100.0, 0, 15, 1e-9),
)
COMPARED = ("y_i", "y_o", "y_r")


def start_state(path, fmin, fmax, f, index):
    """The model and the HBM solution at ``f`` (the ``index``-th crossing of the branch), as the tests take it."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = build_model(rbh.load_machine(path))
        r = frequency_response(model, fmin, fmax, 7, h_check=0, progress=False)
    i = np.flatnonzero(np.diff(np.sign(r.f_hz - f)) != 0)[index]
    hb = harmonic_balance_problem(model, 7)
    X, _ = hb.solve(r.X[i], 2 * np.pi * f, r.continuation["x_ref_m"], r.continuation["f_ref_n"])
    q0, v0 = hb.state_at(X, 2 * np.pi * f)
    return model, q0 + 0.01 * (q0 - X[: hb.n]), 1.01 * v0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    for name, fmin, fmax, f, index, periods, rtol in CASES:
        model, q0, v0 = start_state(EXAMPLES / name, fmin, fmax, f, index)
        # partial binds this case's values now (best_of runs them before the next case anyway)
        by_simulate = partial(simulate, model, periods / f, 0.0, forcing_frequency_hz=f, initial=(q0, v0), rtol=rtol)
        by_own = partial(integrate_orbit, model, f, q0, v0, periods, rtol=rtol)
        t_sim, _, sim = best_of(by_simulate, args.repeat)
        t_own, _, own = best_of(by_own, args.repeat)
        a, b = sim.amplitude(), own.amplitude()
        diff = max(abs(b[d] - a[d]) / a[d] for d in COMPARED if d in a)
        print(
            f"{name} at {f:g} Hz, {periods} periods, rtol {rtol:g}: simulate {t_sim:.2f} s "
            f"({sim.info['n_rhs']} right-hand sides), own loop {t_own:.2f} s ({own.nfev}); "
            f"ratio {t_sim / t_own:.1f}; peak amplitudes agree to {diff:.1e}"
        )
    me = build_model(rbh.load_machine(EXAMPLES / "hbm_forced_clearance_extended.toml"))
    q = me.static_equilibrium() * 1.01
    g1, f1 = me.pointwise_nonlinearity(), me.pointwise_force()
    calls = 2000
    t_full = min(timeit.repeat(lambda: g1(q, 0.0)[0], number=calls, repeat=3)) / calls
    t_force = min(timeit.repeat(lambda: f1(q, 0.0), number=calls, repeat=3)) / calls
    print(
        f"extended contact law per call: with stiffness {1e6 * t_full:.1f} us, force only {1e6 * t_force:.1f} us "
        f"(ratio {t_full / t_force:.2f})"
    )


if __name__ == "__main__":
    main()
