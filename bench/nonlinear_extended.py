"""Benchmark: the nonlinear model on the extended model (8 DOFs) against the 4-DOF one, same process.

    python bench/nonlinear_extended.py [--repeat N]   (from the repository root)

``examples/hbm_forced_clearance_extended.toml`` and its 4-DOF original
``examples/hbm_forced_clearance.toml`` (Z = 8 contacts, 15 um clearance,
2.5 kN shaker force, frozen cage):

1. the lean contact law of one state (what the shooting and the time
   integration call): the extended model's two raceway sets evaluated
   together vs one after the other, and vs the 4-DOF law;
2. a continuation 40-110 Hz (H = 7, no H-check) with the stability of every
   point (shooting where contacts change and the label is not clear-cut);
3. time integration of 0.1 s at 61.4 Hz from the static state.

Printed: seconds (best of N) and the ratio extended / 4-DOF.  The ratios,
not the seconds, are the result: the machine is shared.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import timeit  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

import rbh  # noqa: E402
from rbh.nonlinear.model import build_model  # noqa: E402
from rbh.nonlinear.response import frequency_response  # noqa: E402
from rbh.nonlinear.transient import simulate  # noqa: E402
from timing import best_of  # noqa: E402

EXTENDED = ROOT / "examples" / "hbm_forced_clearance_extended.toml"
FOUR = ROOT / "examples" / "hbm_forced_clearance.toml"


def law_cost(model, calls: int = 2000) -> float:
    """Seconds per call of the model's lean contact law at its static state."""
    q0 = model.static_equilibrium()
    g1 = model.pointwise_nonlinearity()
    return min(timeit.repeat(lambda: g1(q0, 0.3), number=calls, repeat=3)) / calls


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    m4, me = build_model(rbh.load_machine(FOUR)), build_model(rbh.load_machine(EXTENDED))

    t4, te = law_cost(m4), law_cost(me)
    parts = [me._pointwise_link(B, c, me.mode, 1) for B, c in me.link_contacts]
    q0 = me.static_equilibrium()

    def separate():
        f, K = parts[0](q0, 0.3)
        f2, K2 = parts[1](q0, 0.3)
        return f + f2, K + K2

    ts = min(timeit.repeat(separate, number=2000, repeat=3)) / 2000
    print(
        f"contact law per call: 4-DOF {t4 * 1e6:.1f} us, extended together {te * 1e6:.1f} us, "
        f"one link after the other {ts * 1e6:.1f} us (together / separate = {te / ts:.2f})"
    )

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c4, _, r4 = best_of(lambda: frequency_response(m4, 40, 110, 7, h_check=0, progress=False), args.repeat)
        ce, _, re_ = best_of(lambda: frequency_response(me, 40, 110, 7, h_check=0, progress=False), args.repeat)
    print(
        f"continuation 40-110 Hz, H = 7, with stability: 4-DOF {c4:.2f} s ({r4.f_hz.size} points), "
        f"extended {ce:.2f} s ({re_.f_hz.size} points); ratio {ce / c4:.1f}"
    )

    s4, _, ti4 = best_of(lambda: simulate(m4, 0.1, 0.0, forcing_frequency_hz=61.4), args.repeat)
    se, _, tie = best_of(lambda: simulate(me, 0.1, 0.0, forcing_frequency_hz=61.4), args.repeat)
    print(
        f"time integration 0.1 s at 61.4 Hz: 4-DOF {s4:.2f} s ({ti4.info['n_rhs']} right-hand sides), "
        f"extended {se:.2f} s ({tie.info['n_rhs']}); ratio {se / s4:.1f}"
    )


if __name__ == "__main__":
    main()
