"""Benchmark: the single-design FRF of the paper model for one input/output pair (issue 12 section 2).

In one process, at 2 000 and 200 000 points, FRF y_o / y_i:

* constant model (the paper's): ``receptance`` warm (the system's modal
  expansion kept from an earlier call), cold cache (the system's cache
  emptied: eigen-decomposition and self-check included), fresh System (a new
  System object from the same links: also the assembly of M, C, K and the DOF
  names), against a batched ``numpy.linalg.solve`` of D(omega) and a naive
  per-frequency solve loop (timed on at most 20 000 points);
* frequency-dependent supports (fractional Zener bushing, DMA-table shear
  pad, tabulated K(f)): warm (the same grid again: the link values kept) and
  fresh System (the law evaluated), against the batched solve.

Each rate is points per second, the best of repeated runs in wall-clock time
and in this process's CPU time (``time.process_time``: steadier on a shared
machine).  The ratios to the batched solve of the same run are the figures
that carry over between machines.

    PYTHONPATH=src:bench python bench/frf.py
    PYTHONPATH=src:bench python bench/frf.py --compiled   # numpy vs numba kernels (rbh.analysis.compiled)
    PYTHONPATH=src:bench python bench/frf.py --fd         # the frequency-dependent rows alone
"""

from __future__ import annotations

import copy
import os
import sys
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: threads only add overhead
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import rbh  # noqa: E402
from rbh.analysis import modal_expansion  # noqa: E402
from rbh.analysis.frf import receptance  # noqa: E402
from rbh.config import machine_from_dict, read_config  # noqa: E402
from rbh.system import Coefficient2x2, Link, System  # noqa: E402


def best(fn, repeat: int):
    """(best wall s, best CPU s, last result) of ``repeat`` runs."""
    wall, cpu, out = [], [], None
    for _ in range(max(1, int(repeat))):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - t0)
    return min(wall), max(min(cpu), 1e-9), out


def fresh(system: System) -> System:
    """A new System of the same links (nothing derived or cached)."""
    return System(system.masses, system.links, system.fixed, system.static_load, system.info)


def frequency_dependent_systems():
    raw, _ = read_config("paper")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = {}
        for name, support in (
            (
                "Zener bushing",
                {
                    "type": "bushing",
                    "material": "pu-shore-90a-typical",
                    "temperature": "40 degC",
                    "inner_radius": "70 mm",
                    "thickness": "2 mm",
                    "length": "38.63 mm",
                },
            ),
            (
                "DMA-table pad",
                {"type": "shear-pad", "material": "pu-shore-90a-dma-typical", "thickness": "2 mm", "area": "5408 mm^2"},
            ),
        ):
            r = copy.deepcopy(raw)
            r["support"] = support
            out[name] = machine_from_dict(r).system()
    f_t = np.array([0.0, 50.0, 120.0, 400.0])
    values = np.zeros((4, 2, 2), dtype=complex)
    values[:, 0, 0] = values[:, 1, 1] = [5.0e7, 5.5e7 * (1 + 0.1j), 6.5e7 * (1 + 0.15j), 8e7 * (1 + 0.2j)]
    out["tabulated K(f)"] = System(
        {"i": 140.0, "o": 115.0},
        [
            Link("bearing", "i", "o", Coefficient2x2.diagonal(1.0833e8), Coefficient2x2.diagonal(4926.0)),
            Link("support", "o", None, Coefficient2x2.table(f_t, values)),
        ],
    )
    return out


def batched_solve(system, w, i_in, i_out):
    D = system.dynamic_stiffness(w)
    rhs = np.zeros((w.size, system.n, 1), complex)
    rhs[:, i_in, 0] = 1.0
    return np.linalg.solve(D, rhs)[:, i_out, 0]


def main(sizes=(2_000, 200_000), constant=True):
    system = rbh.load_machine("paper").system()
    M, C, K = system.constant_matrices()
    i_in, i_out = system.index("y_i"), system.index("y_o")
    n = system.n
    print(
        f"FRF y_o / y_i; numpy {np.__version__}; OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}; "
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; best of repeated runs"
    )
    print(f"{'points':>8} {'model / method':<40} {'wall pts/s':>11} {'CPU pts/s':>11} {'vs batched':>10}")
    status = 0

    def row(npts, name, tw, tc, t_ref):
        print(f"{npts:>8} {name:<40} {npts / tw:>11.3e} {npts / tc:>11.3e} {t_ref / tc:>9.1f}x")

    for npts in sizes:
        w = 2 * np.pi * np.linspace(0, 200, npts)
        repeat = 50 if npts <= 10_000 else 5

        def batched():
            D = K[None] + 1j * w[:, None, None] * C[None] - (w**2)[:, None, None] * M[None]
            rhs = np.zeros((w.size, n, 1), complex)
            rhs[:, i_in, 0] = 1.0
            return np.linalg.solve(D, rhs)[:, i_out, 0]

        nl = min(npts, 20_000)
        w_naive = w[:nl]

        def naive():
            out = np.empty(nl, complex)
            e = np.zeros(n)
            e[i_in] = 1.0
            for k, wk in enumerate(w_naive):
                out[k] = np.linalg.solve(K + 1j * wk * C - wk**2 * M, e)[i_out]
            return out

        if constant:
            status |= _constant_rows(system, w, npts, repeat, batched, naive, nl, row)

        for name, fd in frequency_dependent_systems().items():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the DMA table is held outside its frequency range
                receptance(fd, w, "y_i", "y_o")
                tw, tc, H = best(lambda: receptance(fd, w, "y_i", "y_o")[:, 0, 0], repeat)
                fw, fc, _ = best(lambda: receptance(fresh(fd), w, "y_i", "y_o")[:, 0, 0], max(3, repeat // 5))
                bw, bc, Hb = best(lambda: batched_solve(fd, w, fd.index("y_i"), fd.index("y_o")), max(3, repeat // 5))
            row(npts, f"{name}: rbh warm (grid kept)", tw, tc, bc)
            row(npts, f"{name}: rbh fresh System", fw, fc, bc)
            row(npts, f"{name}: batched numpy.linalg.solve", bw, bc, bc)
            err = np.max(np.abs(H - Hb) / np.abs(Hb))
            status |= err > 1e-10
            print(f"{npts:>8} {name}: max relative difference {err:.1e}")
    if status:
        print("ERROR: methods disagree", file=sys.stderr)
    return int(status)


def _constant_rows(system, w, npts, repeat, batched, naive, nl, row):
    """The paper model's rows (constant coefficients); True when the methods disagree."""
    receptance(system, w, "y_i", "y_o")
    tw, tc, H = best(lambda: receptance(system, w, "y_i", "y_o")[:, 0, 0], repeat)

    def cold():
        system.cache.clear()
        return receptance(system, w, "y_i", "y_o")[:, 0, 0]

    cw, cc, _ = best(cold, repeat)
    fw, fc, _ = best(lambda: receptance(fresh(system), w, "y_i", "y_o")[:, 0, 0], repeat)
    bw, bc, Hb = best(batched, max(3, repeat // 5))
    nw, nc, Hn = best(naive, 1 if npts > 10_000 else 3)
    row(npts, "paper: rbh warm", tw, tc, bc)
    row(npts, "paper: rbh cold cache", cw, cc, bc)
    row(npts, "paper: rbh fresh System", fw, fc, bc)
    row(npts, "paper: batched numpy.linalg.solve", bw, bc, bc)
    print(f"{npts:>8} {'paper: naive solve loop':<40} {nl / nw:>11.3e} {nl / nc:>11.3e} {bc / npts * nl / nc:>9.2f}x")
    err = max(np.max(np.abs(H[:nl] - Hn) / np.abs(Hn)), np.max(np.abs(H - Hb) / np.abs(Hb)))
    print(f"{npts:>8} paper: max relative difference to the solves {err:.1e}")
    return bool(err > 1e-10)


def compiled_main(sizes=(2_000, 20_000, 200_000)):
    """The numpy and the compiled (numba) kernels of the same FRFs, alternating in one process, and the JIT cost."""
    from compiled_timing import alternate, jit_costs, path

    from rbh.analysis import compiled

    system = rbh.load_machine("paper").system()
    M, C, K = system.constant_matrices()
    i_in, i_out = system.index("y_i"), system.index("y_o")
    with path("1"):
        with_numba = compiled.kernels(0)
    if with_numba is None:
        print(f"no compiled kernels here ({compiled.load_error() or 'numba not installed or RBH_COMPILED=0'})")
        return 1
    import numba

    print(
        f"FRF y_o / y_i; numpy {np.__version__}, numba {numba.__version__}; "
        f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}; load average {os.getloadavg()[0]:.1f} on "
        f"{os.cpu_count()} cores; numba imported and kernels loaded before timing (warm process); best CPU time"
    )
    print(f"{'points':>8} {'what':<44} {'numpy pts/s':>12} {'numba pts/s':>12} {'numba/numpy':>11} {'vs batched':>10}")
    status = 0
    for npts in sizes:
        w = 2 * np.pi * np.linspace(0, 200, npts)
        repeat = 20 if npts <= 20_000 else 3
        _, t_b, Hb = best(lambda: batched_solve(system, w, i_in, i_out), 3)  # CPU time, as the others
        receptance(system, w, "y_i", "y_o")
        # the modal expansion (the kernel the compiled sum replaces; a numpy-path FRF uses the closed form
        # of rbh.analysis.block_receptance and does not make it)
        exp = modal_expansion.cached_expansion(system, [i_in], [i_out])

        def cold():
            system.cache.clear()
            return receptance(system, w, "y_i", "y_o")

        for name, fn in (
            ("kernel: ModalExpansion(omega) alone", lambda: exp(w)),
            ("rbh receptance warm", lambda: receptance(system, w, "y_i", "y_o")),
            ("rbh receptance cold cache", cold),
        ):
            t0, t1 = alternate(fn, repeat)
            print(f"{npts:>8} {name:<44} {npts / t0:>12.3e} {npts / t1:>12.3e} {t0 / t1:>10.1f}x {t_b / t1:>9.1f}x")
        H = receptance(system, w, "y_i", "y_o")[:, 0, 0]
        err = float(np.max(np.abs(H - Hb) / np.abs(Hb)))
        print(f"{npts:>8} compiled: max relative difference to the batched solve {err:.1e}")
        status |= err > 1e-10
    for what, t in jit_costs().items():
        print(f"JIT: {what:<52} {t:7.2f} s wall")
    return int(status)


if __name__ == "__main__":
    if "--compiled" in sys.argv[1:]:
        sys.exit(compiled_main())
    sys.exit(main(constant="--fd" not in sys.argv[1:]))
