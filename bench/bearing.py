"""Benchmark: load distribution and tangent stiffness of a rolling bearing.

In one run:

* one bearing and one load: building a 6312 from its geometry (Hertz
  contacts solved, the ellipticity cache emptied) and its load distribution
  and ball-pass-averaged stiffness under 9 kN (32 cage angles) — target < 5 ms;
* a sweep over 1 000 loads: rbh's vectorised ``sweep_stiffness`` (32 000
  equilibria in one Newton iteration over arrays) against a per-load loop of
  the same analysis, and against a naive loop of ``scipy.optimize.root`` over
  every load and cage angle (on 50 loads, scaled per load), with the largest
  difference between them.

    python bench/bearing.py
"""

from __future__ import annotations

import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.optimize import root  # noqa: E402

from rbh.bearing.contact import ellipticity  # noqa: E402
from rbh.bearing.distribution import analyse, sweep_stiffness  # noqa: E402
from rbh.bearing.rolling import RollingBearing  # noqa: E402
from timing import best_of  # noqa: E402

SAMPLES = 32


def make_bearing():
    return RollingBearing("ball", 9, 21e-3, 95e-3, clearance=10e-6)  # the 6312 estimate, 10 um clearance


def one():
    ellipticity.cache_clear()
    b = make_bearing()
    return analyse(b, [0.0, 9000.0], samples=SAMPLES).mean_stiffness


def scipy_root_stiffness(b, load):
    """Naive baseline: scipy root per cage angle, stiffness by the closed-form Jacobian."""
    start = np.arctan2(load[1], load[0])
    Ks = []
    for s in range(SAMPLES):
        cage = start + 2 * np.pi / b.Z * s / SAMPLES
        guess = [0.0, 0.0]
        e = load / np.hypot(*load)
        guess = (b.radial_clearance + (5 * np.hypot(*load) / (b.Z * b.K_n)) ** (2 / 3)) * e
        sol = root(
            lambda d, cage=cage: np.array(b.force(d[0], d[1], cage)) + load,
            guess,
            method="hybr",
            jac=lambda d, cage=cage: -b.stiffness(d[0], d[1], cage),
            options={"xtol": 1e-12},
        )
        Ks.append(b.stiffness(sol.x[0], sol.x[1], cage))
    return np.mean(Ks, axis=0)


def main(n_loads=1000):
    print(
        f"rolling bearing 6312 (estimate, 9 balls, 10 um clearance), {SAMPLES} cage angles per ball pass; "
        f"numpy {np.__version__}"
    )
    t_best, t_med, _ = best_of(one, 200)
    print(
        f"one bearing + load (geometry, Hertz contacts, load distribution, K_b): best {t_best * 1e3:.3f} ms, "
        f"median {t_med * 1e3:.3f} ms (target < 5 ms)"
    )

    b = make_bearing()
    rng = np.random.default_rng(0)
    mag = rng.uniform(200.0, 30e3, n_loads)
    ang = rng.uniform(0.0, 2 * np.pi, n_loads)
    loads = np.stack([mag * np.cos(ang), mag * np.sin(ang)], axis=1)

    t_vec, _, K_vec = best_of(lambda: sweep_stiffness(b, loads, SAMPLES), 5)
    t_loop, _, K_loop = best_of(lambda: np.array([analyse(b, w, samples=SAMPLES).mean_stiffness for w in loads]), 1)
    n_root = 50
    t_root, _, K_root = best_of(lambda: np.array([scipy_root_stiffness(b, w) for w in loads[:n_root]]), 1)
    t_root_per_load = t_root / n_root

    scale = np.abs(K_vec).max(axis=(1, 2))
    d_loop = np.max(np.abs(K_vec - K_loop).max(axis=(1, 2)) / scale)
    d_root = np.max(np.abs(K_vec[:n_root] - K_root).max(axis=(1, 2)) / scale[:n_root])
    print(f"sweep of {n_loads} loads ({n_loads * SAMPLES} equilibria):")
    print(f"  {'method':<34} {'loads/s':>12} {'rbh speed-up':>13}")
    print(f"  {'rbh sweep_stiffness (vectorised)':<34} {n_loads / t_vec:>12.4g} {1.0:>12.1f}x")
    print(f"  {'per-load loop of analyse()':<34} {n_loads / t_loop:>12.4g} {t_loop / t_vec:>12.1f}x")
    print(
        f"  {'scipy root per load and cage angle':<34} {1 / t_root_per_load:>12.4g} "
        f"{t_root_per_load * n_loads / t_vec:>12.1f}x   (on {n_root} loads)"
    )
    print(f"  max relative difference: loop {d_loop:.2e}, scipy root {d_root:.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
