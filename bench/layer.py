"""Benchmark: frequency-dependent support layers, vectorised over frequency.

Compares, in one run:

* the complex stiffness k*(f) of each layer geometry on a frequency-dependent
  material (fractional Zener with a WLF shift), evaluated for all
  frequencies in one call against a Python loop calling it once per
  frequency;
* the FRF y_o/y_i of the paper model on a frequency-dependent bushing
  (rbh's batched direct solve) against a naive loop that assembles K(f)
  and solves once per frequency;
* the modal analysis of that model (each mode iterated at its own
  frequency), against the constant-material model's plain state-space solution.

Prints evaluations per second and the ratios.

    python bench/layer.py
"""

from __future__ import annotations

import copy
import os
import sys
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: threads only add overhead
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from rbh.analysis.frf import frf  # noqa: E402
from rbh.analysis.modal import modal  # noqa: E402
from rbh.config import machine_from_dict, read_config  # noqa: E402
from rbh.materials import load_material  # noqa: E402
from rbh.support import Bushing, CompressionPad, ShearPad  # noqa: E402
from timing import best_of  # noqa: E402


def layers():
    mat = load_material("pu-shore-90a-typical").at_temperature(313.15)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return [
            ("shear pad", ShearPad(thickness=0.002, area=5.408e-3, material=mat, damping_law="hysteretic")),
            (
                "compression pad, thin-layer (series)",
                CompressionPad(mat, thickness=0.002, width=0.07354, law="thin-layer"),
            ),
            (
                "compression pad, disc, thin-layer",
                CompressionPad(mat, thickness=0.002, width=0.083, shape="disc", law="thin-layer"),
            ),
            ("bushing, thin-layer", Bushing(mat, inner_radius=0.07, thickness=0.002, length=0.03863)),
            ("bushing, long", Bushing(mat, inner_radius=0.07, thickness=0.002, length=0.03863, law="long")),
        ]


def main(n_points=2001):
    f = np.linspace(0, 200, n_points)
    w = 2 * np.pi * f
    print(f"layer stiffness k*(f), {n_points} frequencies; best of repeated runs; numpy {np.__version__}")
    print(f"  {'layer':<38} {'vectorised /s':>14} {'loop /s':>12} {'speed-up':>9} {'max rel diff':>13}")
    for name, layer in layers():
        tv, _, kv = best_of(lambda layer=layer: layer.directional_stiffness(w), 20)
        tl, _, kl = best_of(lambda layer=layer: np.array([layer.directional_stiffness(np.array([x]))[0] for x in w]), 3)
        diff = np.max(np.abs(kv - kl) / np.abs(kl))
        print(f"  {name:<38} {n_points / tv:>14.3e} {n_points / tl:>12.3e} {tl / tv:>8.1f}x {diff:>13.2e}")

    raw, _ = read_config("paper")
    raw = copy.deepcopy(raw)
    raw["support"] = {
        "type": "bushing",
        "material": "pu-shore-90a-typical",
        "temperature": "40 degC",
        "inner_radius": "70 mm",
        "thickness": "2 mm",
        "length": "38.63 mm",
    }
    system = machine_from_dict(raw).system()
    i_in, i_out = system.index("y_i"), system.index("y_o")

    def naive():
        out = np.empty(f.size, dtype=complex)
        M = system.M
        for j, wj in enumerate(w):
            D = system.K(wj)[0] + 1j * wj * system.C(wj)[0] - wj**2 * M
            rhs = np.zeros(system.n)
            rhs[i_in] = 1.0
            out[j] = np.linalg.solve(D, rhs)[i_out]
        return out

    tr, _, res = best_of(lambda: frf(system, "y_i", "y_o", f), 10)
    tn, _, ref = best_of(naive, 3)
    diff = np.max(np.abs(res["y_o", "y_i"] - ref) / np.abs(ref))
    print(f"\nFRF y_o/y_i, paper model on a frequency-dependent bushing, {n_points} points")
    print(f"  rbh frf (batched direct solve)               {n_points / tr:>12.3e} points/s   1.0x")
    print(
        f"  naive loop: assemble K(f), solve            {n_points / tn:>12.3e} points/s {tr / tn:>6.3f}x "
        f"(rbh {tn / tr:.1f}x faster), max rel diff {diff:.2e}"
    )

    const = copy.deepcopy(raw)
    const["support"] = {
        "type": "bushing",
        "E": "60 MPa",
        "nu": 0.49,
        "eta": 0.12,
        "damping": "hysteretic",
        "inner_radius": "70 mm",
        "thickness": "2 mm",
        "length": "38.63 mm",
    }
    const_visc = copy.deepcopy(raw)
    const_visc["support"] = dict(const["support"], damping="equivalent-viscous")  # no iteration needed
    visc_system = machine_from_dict(const_visc).system()
    tm, _, mres = best_of(lambda: modal(system), 10)
    tc, _, _ = best_of(lambda: modal(visc_system), 10)
    print(
        f"\nmodal analysis, 4 DOFs: frequency-dependent bushing {1e3 * tm:.2f} ms "
        f"({sum(m.iterations for m in mres.modes)} iterations over {len(mres.modes)} modes); "
        f"constant viscous bushing {1e3 * tc:.2f} ms -> ratio {tm / tc:.1f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
