"""Benchmark: the sweep's unbalance output against a loop over the one-design unbalance_response, one process.

Paper model with a G6.3 unbalance (service speed 3000 rpm), ``--points`` speeds from 0 to 6000 rpm,
thickness varied from 1.5 to 4 mm:

* loop: :func:`rbh.analysis.unbalance.unbalance_response` per variant on prebuilt systems (the build
  excluded), orbits, forces and refined critical speeds;
* kernel: :func:`rbh.analysis.batch.synchronous_response` alone on the stacked (N, 4, 4) matrices, and
  a batched ``numpy.linalg.solve`` of the whole D (:func:`rbh.analysis.synchronous.solve_synchronous`);
* end to end: :func:`rbh.study.sweep.sweep` with ``outputs=["unbalance"]`` (variants built over
  arrays, batched solve, batched critical speeds, dataset);
* the frequency-dependent layer of ``paper_running`` (design by design in both).

Prints wall-clock and CPU (``time.process_time``) time per variant and the ratios to the loop.

    python bench/sweep_unbalance.py [--variants 2000] [--loop 100] [--points 601]
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: threads only add overhead
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("RBH_PROGRESS", "0")

import numpy as np  # noqa: E402

import rbh  # noqa: E402
from rbh.analysis import batch  # noqa: E402
from rbh.analysis.unbalance import unbalance_response  # noqa: E402
from rbh.study.sweep import sweep  # noqa: E402

GRADE = {"unbalance.grade": "G6.3", "unbalance.service_speed": "3000 rpm"}


def timed(fn, repeat):
    """(best wall s, best CPU s, result)."""
    best_w = best_c = float("inf")
    out = None
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best_w = min(best_w, time.perf_counter() - w0)
        best_c = min(best_c, time.process_time() - c0)
    return best_w, best_c, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--variants", type=int, default=2000)
    ap.add_argument("--loop", type=int, default=100)
    ap.add_argument("--points", type=int, default=601)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    warnings.simplefilter("ignore")  # the thin layers' strain warnings
    speeds = np.linspace(0, 100.0, a.points)
    thick = np.linspace(1.5e-3, 4e-3, a.variants)
    loop_t = thick[:: max(1, a.variants // a.loop)][: a.loop]
    rows = []

    def per(label, seconds, n):
        rows.append((label, seconds[0] / n * 1e6, seconds[1] / n * 1e6))

    for name, over in (("paper", GRADE), ("paper_running", {})):
        base = rbh.load_machine(name, over)
        machines = [base.derive({"support.thickness": t}) for t in loop_t]
        systems = [m.system() for m in machines]

        def loop(machines=machines, systems=systems):
            return [
                unbalance_response(s, m.extras["unbalance"], speeds, masses=m.masses)
                for m, s in zip(machines, systems, strict=True)
            ]

        w, c, ref = timed(loop, a.repeat)
        per(f"{name}: loop unbalance_response ({len(systems)}), build excluded", (w, c), len(systems))
        loop_row = rows[-1]
        n_end = a.variants if name == "paper" else len(loop_t)
        vals = thick if name == "paper" else loop_t
        w, c, ds = timed(
            lambda name=name, vals=vals, over=over: sweep(
                name, {"support.thickness": vals}, outputs=["unbalance"], overrides=over, speeds_hz=speeds
            ),
            a.repeat,
        )
        per(f"{name}: sweep() end to end ({n_end})", (w, c), n_end)
        # agreement with the loop on the loop's designs
        idx = [int(np.argmin(np.abs(vals - t))) for t in loop_t]
        got = ds.unbalance_major_m.sel(node="i").values[idx]
        want = np.stack([r.orbit("i")[0] for r in ref])
        ok = want > 0
        rows.append(
            (f"{name}: max relative difference to the loop", float(np.max(np.abs(got - want)[ok] / want[ok])), None)
        )
        if name == "paper":
            M, C, K = (np.stack([s.constant_matrices()[j] for s in systems]) for j in range(3))
            reps = -(-a.variants // len(systems))
            M, C, K = (np.tile(X, (reps, 1, 1))[: a.variants] for X in (M, C, K))
            F = np.zeros((a.variants, speeds.size, 4), dtype=complex)
            F[:, :, 0], F[:, :, 1] = 1.0, -1j
            w, c, _ = timed(
                lambda M=M, C=C, K=K, F=F: batch.synchronous_response(M, C, K, 2 * np.pi * speeds, F), a.repeat
            )
            per(f"{name}: kernel batch.synchronous_response ({a.variants})", (w, c), a.variants)
            from rbh.analysis.synchronous import solve_synchronous

            w, c, _ = timed(
                lambda M=M, C=C, K=K, F=F: solve_synchronous(M[:, None], K[:, None], C[:, None], 2 * np.pi * speeds, F),
                a.repeat,
            )
            per(f"{name}: batched numpy.linalg.solve of the whole 4x4 D ({a.variants})", (w, c), a.variants)
        end_row = rows[rows.index(loop_row) + 1]
        rows.append(
            (f"{name}: loop / sweep() per variant (wall, CPU)", loop_row[1] / end_row[1], loop_row[2] / end_row[2])
        )
    print(
        f"unbalance output; {a.points} speeds 0-6000 rpm; OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']};"
        f" load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; best of {a.repeat}"
    )
    print(f"  {'what':<66} {'wall us/variant':>16} {'CPU us/variant':>15}")
    for label, wall, cpu in rows:
        if cpu is None:
            print(f"  {label:<66} {wall:>16.3g}")
        elif "/" in label:
            print(f"  {label:<66} {wall:>15.1f}x {cpu:>14.1f}x")
        else:
            print(f"  {label:<66} {wall:>16.1f} {cpu:>15.1f}")


if __name__ == "__main__":
    main()
