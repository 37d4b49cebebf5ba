"""Benchmark: evaluating the frequency-dependent laws over a frequency array, previous vs current code.

In one process, at 2 000 and 200 000 points, each law is timed with the
implementation rbh had before issue 12 section 2 (the reference functions of
tests/test_law_speed.py) and with the current one, alternating the two in
rounds so that a change of machine load hits both; best CPU time
(``time.process_time``) per point.  The ratio is the figure that carries over
between machines.  Also prints the largest relative difference of the two.

    PYTHONPATH=src:bench python bench/law_speed.py
    PYTHONPATH=src:bench python bench/law_speed.py --frf   # FRF on a new System: numpy vs compiled law kernel

``--frf``: the FRF y_o / y_i of the frequency-dependent supports of
``bench/frf.py`` on a new System of the same links (the law evaluated each
time), at 2 000 and 200 000 points, with ``RBH_COMPILED=0`` (the numpy
path, what a one-design command uses) and ``RBH_COMPILED=1`` (the compiled
law kernel of :mod:`rbh.analysis._numba_laws` where it applies: the
fractional Zener bushing; the others stay on numpy), alternating in rounds
in one process after the kernels are loaded; best CPU time.
"""

from __future__ import annotations

import os
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import test_law_speed as ref  # noqa: E402  (the previous implementations)

from rbh.materials import load_material  # noqa: E402
from rbh.support.bushing import thin_layer_bush_stiffness  # noqa: E402
from rbh.support.compression_pad import _tanh, pressure_rectangle  # noqa: E402


def cpu_best(fn, repeat):
    best = np.inf
    for _ in range(repeat):
        c0 = time.process_time()
        fn()
        best = min(best, time.process_time() - c0)
    return max(best, 1e-9)


def alternate(old, new, repeat, rounds=3):
    t_old, t_new = np.inf, np.inf
    for _ in range(rounds):
        t_old = min(t_old, cpu_best(old, repeat))
        t_new = min(t_new, cpu_best(new, repeat))
    return t_old, t_new


def cases(w):
    zener = load_material("pu-shore-90a-typical").at_temperature(313.15)
    dma = load_material("pu-shore-90a-dma-typical")
    w_z = w * 10.0 ** zener.log10_shift()
    f_t, E_t, eta_t = dma.f_hz, dma.storage_modulus, dma.loss_factor
    md = zener.moduli(w)
    G, Kc = md.G, md.bulk_compliance
    y = np.sqrt(1 / 0.071**2 + 12 * G * Kc / 0.002**2) * 0.03863 / 2
    rect_cut = slice(0, min(w.size, 20_000))  # the previous series makes (nf, 76) complex temporaries
    yield (
        "fractional Zener E*(omega), WLF shift",
        lambda: ref._ref_zener(zener.E_0, zener.E_inf, zener.tau, zener.alpha, w_z),
        lambda: zener.youngs(w),
        w.size,
    )
    yield ("DMA table E*(omega)", lambda: ref._ref_table(f_t, E_t, eta_t, w), lambda: dma.youngs(w), w.size)
    yield ("tanh(mu L / 2) of the bushing", lambda: ref._ref_tanh(y), lambda: _tanh(y), w.size)
    yield (
        "bushing thin-layer k*(G*, 1/K*)",
        lambda: ref._ref_bush(G, Kc, 0.07, 0.002, 0.03863),
        lambda: thin_layer_bush_stiffness(G, Kc, 0.07, 0.002, 0.03863),
        w.size,
    )
    g, k = G[rect_cut], Kc[rect_cut]
    yield (
        "rectangular pad pressure (series)",
        lambda: _ref_rectangle_grid(g, k, 0.07354, 0.07354, 0.002),
        lambda: pressure_rectangle(g, k, 0.07354, 0.07354, 0.002),
        g.size,
    )


def _ref_rectangle_grid(G, Kc, a, b, t):
    """The previous series over a whole grid (one length for all, from the largest |beta|)."""
    import math

    beta2 = 12 * G * Kc / t**2
    beta = np.sqrt(beta2)
    strip = a**2 / 12 * ref._ref_h(beta * a / 2)
    n_terms = int(min(20000, 64 + 4 * math.ceil(float(np.max(np.abs(beta))) * a / math.pi)))
    m = 2 * np.arange(n_terms) + 1.0
    gam = np.sqrt(beta2[:, None] + (m[None, :] * math.pi / a) ** 2)
    ends = np.sum(8 / (m * math.pi) ** 2 * 2 * ref._ref_tanh(gam * b / 2) / (gam**3 * b), axis=1)
    return 12 * G / t**2 * (strip - ends)


def main(sizes=(2_000, 200_000)):
    print(
        f"law evaluation over frequency; numpy {np.__version__}; load average {os.getloadavg()[0]:.1f} on "
        f"{os.cpu_count()} cores; best CPU time, previous and current code alternating in one process"
    )
    print(
        f"{'points':>8} {'law':<40} {'previous ns/pt':>15} {'current ns/pt':>14} {'speed-up':>9} {'max rel diff':>13}"
    )
    status = 0
    for npts in sizes:
        w = 2 * np.pi * np.linspace(0, 200, npts)
        repeat = 30 if npts <= 10_000 else 3
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the DMA table is held outside its frequency range
            for name, old, new, n in cases(w):
                t_old, t_new = alternate(old, new, repeat)
                a, b = np.asarray(old()), np.asarray(new())
                diff = float(np.max(np.abs(a - b) / np.abs(a)))
                status |= diff > 1e-8  # the rectangle: the previous grid-wide series length differs by ~1e-9
                print(
                    f"{n:>8} {name:<40} {t_old / n * 1e9:>15.1f} {t_new / n * 1e9:>14.1f} {t_old / t_new:>8.1f}x {diff:>13.1e}"
                )
    return int(status)


def frf_main(sizes=(2_000, 200_000)):
    """Fresh-System FRF rates, numpy path and compiled law kernel alternating in one process."""
    from frf import fresh, frequency_dependent_systems

    from rbh.analysis import compiled
    from rbh.analysis.frf import receptance

    os.environ["RBH_COMPILED"] = "1"
    loaded = compiled.law_kernels(0) is not None
    print(
        f"FRF y_o / y_i on a new System (law evaluated); numpy {np.__version__}; "
        f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}; load average {os.getloadavg()[0]:.1f} on "
        f"{os.cpu_count()} cores; compiled kernels {'loaded before timing' if loaded else 'NOT available'}; "
        "best CPU time, RBH_COMPILED=0 and =1 alternating"
    )
    print(f"{'points':>8} {'support':<16} {'numpy pts/s':>12} {'compiled pts/s':>15} {'ratio':>6} {'max rel diff':>13}")
    status = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the DMA table is held outside its frequency range
        systems = frequency_dependent_systems()
        for npts in sizes:
            w = 2 * np.pi * np.linspace(0, 200, npts)
            repeat = 30 if npts <= 10_000 else 3
            for name, system in systems.items():
                times, results = {}, {}
                for _ in range(3):
                    for mode in ("0", "1"):
                        os.environ["RBH_COMPILED"] = mode

                        def run():
                            results[mode] = receptance(fresh(system), w, "y_i", "y_o")[:, 0, 0]

                        times[mode] = min(times.get(mode, np.inf), cpu_best(run, repeat))
                a, b = results["0"], results["1"]
                diff = float(np.max(np.abs(a - b) / np.abs(a)))
                status |= diff > 1e-12
                print(
                    f"{npts:>8} {name:<16} {npts / times['0']:>12.3e} {npts / times['1']:>15.3e} "
                    f"{times['0'] / times['1']:>5.2f}x {diff:>13.1e}"
                )
    os.environ.pop("RBH_COMPILED", None)
    return int(status)


if __name__ == "__main__":
    if "--frf" in sys.argv[1:]:
        sys.exit(frf_main())
    sys.exit(main())
