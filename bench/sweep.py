"""Benchmark: batched sweeps against a loop over the one-design analyses, side by side in one run.

Measures, in one process (paper model, FRF y_o / y_i, 2 000 points):

* loop: ``rbh.modal`` + ``rbh.frf`` (+ peaks) per variant on freshly built
  systems (the build itself excluded), and the same with the build
  (``machine.derive(...).system()``) included;
* kernel: :mod:`rbh.analysis.batch` on stacked (N, 4, 4) matrices: modes
  alone, modes + 2 000-point FRF, and modes + refined FRF peaks;
* end to end: :func:`rbh.study.sweep.sweep` (build + kernel), serial, with the
  variants built over arrays (:mod:`rbh.study.variants`) and, for
  comparison, one at a time from the configuration;
* 1e6 variants x peaks: the end-to-end sweep run on ``--scaled`` variants
  (``--million``: on 1e6) with its peak RSS;
* with ``--dask``: the end-to-end sweep on a LocalCluster of 1 and 2 workers.

Prints a table; figures go to docs/benchmarks.md.

    python bench/sweep.py [--variants 10000] [--scaled 200000 | --million] [--dask]
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: threads only add overhead
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("RBH_PROGRESS", "0")

import numpy as np  # noqa: E402

import rbh  # noqa: E402
from rbh.analysis import batch  # noqa: E402
from rbh.analysis.batch.poles import _modes_from  # noqa: E402
from rbh.study.sweep import sweep  # noqa: E402
from timing import best_of  # noqa: E402

F_HZ = np.linspace(0.0, 200.0, 2000)


def stacked(n_variants: int, distinct: int = 200):
    """Matrices of real variants (``distinct`` thicknesses from 1.5 to 4 mm, repeated to n_variants)."""
    base = rbh.load_machine("paper")
    mats = [
        base.derive({"support.thickness": t}).system().constant_matrices() for t in np.linspace(1.5e-3, 4e-3, distinct)
    ]
    reps = -(-n_variants // distinct)
    M, C, K = (np.tile(np.stack([m[j] for m in mats]), (reps, 1, 1))[:n_variants] for j in range(3))
    return np.ascontiguousarray(M), np.ascontiguousarray(C), np.ascontiguousarray(K)


def kernel_modes_frf(M, C, K, peaks: bool):
    """Modes, then the y_o/y_i receptance (or its refined peaks) per chunk of designs, as a sweep runs them."""
    m = batch.modes(M, C, K)
    out = [m["f_n_hz"]]
    w = 2 * np.pi * F_HZ
    for a in range(0, M.shape[0], 2000):
        sl = slice(a, a + 2000)
        exact = batch.block_inverse(M[sl], C[sl], K[sl], 1, 3)  # the closed-form inverse of the y block
        if peaks:
            out.append(batch.peaks(exact, F_HZ, None, 4, squared=exact.squared(w))["amplitude"])
        else:
            out.append(exact(w))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--variants", type=int, default=10_000)
    ap.add_argument("--loop", type=int, default=100, help="variants timed in the one-design loop")
    ap.add_argument("--end-to-end", type=int, default=400, help="variants of the one-at-a-time sweep and of dask")
    ap.add_argument("--scaled", type=int, default=200_000, help="variants run for the 1e6 extrapolation")
    ap.add_argument("--million", action="store_true", help="run the 1e6-variant sweep itself (minutes)")
    ap.add_argument("--dask", action="store_true")
    ap.add_argument("--compiled", action="store_true", help="only the numpy vs compiled (numba) kernel comparison")
    args = ap.parse_args(argv)
    if args.compiled:
        return compiled_main(args)
    N = args.variants
    load = os.getloadavg()[0]
    print(
        f"paper model, FRF y_o/y_i at {F_HZ.size} points; numpy {np.__version__}; "
        f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}; load average {load:.1f} on "
        f"{os.cpu_count()} cores; one process, warm (imports and first calls done)"
    )
    base = rbh.load_machine("paper")
    thick = np.linspace(1.5e-3, 4e-3, args.loop)
    systems = [base.derive({"support.thickness": t}).system() for t in thick]
    rbh.frf(systems[0], "y_i", "y_o", F_HZ)  # warm imports

    def loop():
        for s in systems:
            # fresh system each time: the FRF's modal expansion is computed (cold), as for a new design
            fresh = rbh.System(s.masses, s.links, s.fixed, s.static_load, s.info)
            rbh.modal(fresh)
            rbh.frf(fresh, "y_i", "y_o", F_HZ).peaks()

    t_loop, _, _ = best_of(loop, 3)
    t_loop /= args.loop

    def loop_build():
        for t in thick[:20]:
            s = base.derive({"support.thickness": t}).system()
            rbh.modal(s)
            rbh.frf(s, "y_i", "y_o", F_HZ).peaks()

    t_loop_build, _, _ = best_of(loop_build, 2)
    t_loop_build /= 20

    # the unit-string cache of rbh.units: derive per variant with and without it (same process)
    from rbh import units

    def derive_some():
        for t in thick[:30]:
            base.derive({"support.thickness": t})

    t_cached, _, _ = best_of(derive_some, 3)
    real = units._parse_cached
    units._parse_cached = lambda text, field, dimension, expected: units._parse_with_units(
        text, field, dimension, expected
    )
    try:
        t_uncached, _, _ = best_of(derive_some, 3)
    finally:
        units._parse_cached = real
    print(
        f"machine.derive per variant: {t_uncached / 30 * 1e3:.2f} ms uncached unit parsing, "
        f"{t_cached / 30 * 1e3:.2f} ms cached ({t_uncached / t_cached:.1f}x)"
    )

    M, C, K = stacked(N)
    t_modes, _, _ = best_of(lambda: batch.modes(M, C, K), 3)
    t_frf, _, _ = best_of(lambda: kernel_modes_frf(M, C, K, peaks=False), 2)
    t_peaks, _, _ = best_of(lambda: kernel_modes_frf(M, C, K, peaks=True), 2)
    t_modes, t_frf, t_peaks = t_modes / N, t_frf / N, t_peaks / N

    def modes_by_eig():  # the previous kernel: numpy.linalg.eig of each block's 4x4 state matrix
        lam = [
            np.linalg.eig(batch.state_matrices(*(X[np.ix_(range(N), b, b)] for X in (M, C, K))))[0]
            for b in batch.blocks(M, C, K)
        ]
        return _modes_from(np.concatenate(lam, axis=1), M.shape[1])

    t_eig = best_of(modes_by_eig, 3)[0] / N

    vary = {"support.thickness": np.linspace(1.5e-3, 4e-3, N)}

    def e2e(outputs, v=vary):
        return best_of(lambda: sweep(base, v, outputs=outputs, progress=False), 2)[0] / v["support.thickness"].size

    t_e2e_modes = e2e(["modes"])
    t_e2e_frf = e2e(["modes", "frf"])
    t_e2e = e2e(["modes", "peaks"])
    # the same sweep with every variant built one at a time from the configuration (the path before
    # rbh.study.variants: VariantBuilder, one section re-read per design)
    from rbh.study import variants

    array_builder = variants.builder_for
    variants.builder_for = lambda p: None
    try:
        small = {"support.thickness": np.linspace(1.5e-3, 4e-3, args.end_to_end)}
        t_e2e_one = e2e(["modes", "peaks"], small)
    finally:
        variants.builder_for = array_builder

    n_big = 1_000_000 if args.million else args.scaled
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    sweep(base, {"support.thickness": np.linspace(1.5e-3, 4e-3, n_big)}, outputs=["peaks"], progress=args.million)
    t_big = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB -> GiB

    rows = [
        ("loop rbh.modal + rbh.frf + peaks (fresh system, build excluded)", t_loop, 1.0),
        ("loop incl. build (derive + system + modal + frf + peaks)", t_loop_build, t_loop / t_loop_build),
        (f"kernel: modes by numpy.linalg.eig of the 4x4 blocks (before), {N} variants", t_eig, t_loop / t_eig),
        (f"kernel: modes alone, {N} variants", t_modes, t_loop / t_modes),
        (f"kernel: modes + 2000-point FRF, {N} variants", t_frf, t_loop / t_frf),
        (f"kernel: modes + FRF peaks (refined), {N} variants", t_peaks, t_loop / t_peaks),
        (f"sweep() end to end: modes, {N} variants", t_e2e_modes, t_loop / t_e2e_modes),
        (f"sweep() end to end: modes + 2000-point FRF, {N} variants", t_e2e_frf, t_loop / t_e2e_frf),
        (f"sweep() end to end: modes + peaks, {N} variants", t_e2e, t_loop / t_e2e),
        (f"  same, variants built one at a time, {args.end_to_end} variants", t_e2e_one, t_loop / t_e2e_one),
    ]
    print(f"{'what':<70} {'us/variant':>11} {'vs loop':>8}")
    for what, t, r in rows:
        print(f"{what:<70} {t * 1e6:>11.1f} {r:>7.1f}x")
    scale = 1e6 / n_big
    print(
        f"1e6 x peaks of a 2000-point FRF, sweep() end to end on one core: {n_big} variants in {t_big:.1f} s "
        f"({t_big / n_big * 1e6:.1f} us/variant)"
        + ("" if args.million else f" -> {t_big * scale / 60:.1f} min for 1e6")
        + f"; peak RSS {rss:.2f} GiB (before {rss0 / 2**20:.2f} GiB)"
    )
    if args.dask:
        from rbh.study.cluster import client_for

        nd = N
        for workers in (1, 2):
            with client_for(workers=workers) as client:
                sweep(base, {"support.thickness": [2e-3, 3e-3]}, outputs=["modes"], client=client, progress=False)
                t0 = time.perf_counter()
                sweep(base, vary, outputs=["modes", "peaks"], client=client, chunk_size=max(1, nd // 8), progress=False)
                t = time.perf_counter() - t0
            print(
                f"dask LocalCluster, {workers} worker(s): {nd} variants end to end in {t:.2f} s = "
                f"{nd / t:.0f} variants/s (serial: {1 / t_e2e:.0f} variants/s)"
            )
    return 0


def compiled_main(args) -> int:
    """The same sweep kernels on the numpy and on the compiled (numba) path, alternating in one process."""
    from compiled_timing import alternate, path

    from rbh.analysis import compiled

    with path("1"):
        if compiled.kernels(0) is None:
            print(f"no compiled kernels here ({compiled.load_error() or 'numba not installed'})")
            return 1
    import numba

    N = args.variants
    print(
        f"paper model, FRF y_o/y_i at {F_HZ.size} points; numpy {np.__version__}, numba {numba.__version__}; "
        f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}; load average {os.getloadavg()[0]:.1f} on "
        f"{os.cpu_count()} cores; warm process (numba imported, kernels loaded); best CPU time"
    )
    base = rbh.load_machine("paper")
    thick = np.linspace(1.5e-3, 4e-3, args.loop)
    systems = [base.derive({"support.thickness": t}).system() for t in thick]
    rbh.frf(systems[0], "y_i", "y_o", F_HZ)

    def loop():
        for s in systems:
            fresh = rbh.System(s.masses, s.links, s.fixed, s.static_load, s.info)
            rbh.modal(fresh)
            rbh.frf(fresh, "y_i", "y_o", F_HZ).peaks()

    t_loop = min(alternate(loop, 1, rounds=2)) / args.loop
    M, C, K = stacked(N)
    omega = 2 * np.pi * F_HZ
    exact = batch.block_inverse(M, C, K, 1, 3)

    def block_frf():
        batch.modes(M, C, K)
        return exact(omega)

    def block_peaks():
        batch.modes(M, C, K)
        return batch.peaks(exact, F_HZ, None, 4, squared=exact.peak_input(omega))

    vary = {"support.thickness": np.linspace(1.5e-3, 4e-3, args.end_to_end)}
    rows = [
        (f"kernel: modes alone, {N} variants", lambda: batch.modes(M, C, K), N),
        (f"kernel: modes + 2000-point FRF (closed-form block), {N}", block_frf, N),
        (f"kernel: modes + FRF peaks (closed-form block), {N}", block_peaks, N),
        (f"kernel: modes + 2000-point FRF (pole pairs), {N}", lambda: kernel_modes_frf(M, C, K, peaks=False), N),
        (
            f"sweep() modes + peaks end to end, {args.end_to_end} variants",
            lambda: sweep(base, vary, outputs=["modes", "peaks"], progress=False),
            args.end_to_end,
        ),
        (
            f"sweep() modes + frf end to end, {args.end_to_end} variants",
            lambda: sweep(base, vary, outputs=["modes", "frf"], f_hz=F_HZ, progress=False),
            args.end_to_end,
        ),
    ]
    print(f"loop rbh.modal + rbh.frf + peaks (fresh system): {t_loop * 1e6:.1f} us/variant")
    print(f"{'what':<62} {'numpy us/var':>12} {'numba us/var':>12} {'numba/numpy':>11} {'numba vs loop':>13}")
    for what, fn, n in rows:
        t0, t1 = alternate(fn, 1, rounds=2)
        t0, t1 = t0 / n, t1 / n
        print(f"{what:<62} {t0 * 1e6:>12.2f} {t1 * 1e6:>12.2f} {t0 / t1:>10.1f}x {t_loop / t1:>12.1f}x")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(__file__))
    sys.exit(main())
