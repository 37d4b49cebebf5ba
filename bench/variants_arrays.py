"""Benchmark: sweeps of compression pads, bushings and Hertz bearings built over arrays vs one at a time.

For each variant kind that :mod:`rbh.study.variants` now builds over arrays,
in one process: the whole serial sweep (build + modes + peaks + static, the
default outputs) with the variants built over arrays, and the same sweep with
the array builder switched off (every variant read from the configuration and
analysed one at a time, as before).  The ratio is the figure to read; the
absolute times depend on the machine and its load.

    python bench/variants_arrays.py [--designs 400] [--repeat 3]
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("RBH_PROGRESS", "0")

import numpy as np  # noqa: E402

import rbh  # noqa: E402
from rbh.config import read_config  # noqa: E402
from rbh.study import variants  # noqa: E402
from rbh.study.sweep import sweep  # noqa: E402
from timing import best_of  # noqa: E402


def _viscous(name: str) -> dict:
    raw, _ = read_config(name)
    s = raw["support"]
    s.pop("material", None)
    s.pop("temperature", None)
    s.update({"E": "60 MPa", "nu": 0.49, "eta": 0.12, "damping": "paper"})
    return raw


def cases(n: int) -> list[tuple[str, dict, dict]]:
    pad = _viscous("compression_pad")
    bush = _viscous("bushing")
    hertz, _ = read_config("bearing_6312")
    half = max(2, int(round(n**0.5)))
    shipped, _ = read_config("compression_pad")  # damping = "hysteretic": a constant complex K
    return [
        (
            "compression pad as shipped (hysteretic): thickness x width",
            shipped,
            {"support.thickness": np.linspace(1e-3, 4e-3, half), "support.width": np.linspace(0.05, 0.1, n // half)},
        ),
        (
            "compression pad (thin-layer rectangle): thickness x width",
            pad,
            {"support.thickness": np.linspace(1e-3, 4e-3, half), "support.width": np.linspace(0.05, 0.1, n // half)},
        ),
        (
            "bushing (thin-layer): thickness x E",
            bush,
            {"support.thickness": np.linspace(1e-3, 4e-3, half), "support.E": np.linspace(30e6, 90e6, n // half)},
        ),
        ("Hertz 6312: load.Q", copy.deepcopy(hertz), {"load.Q": np.linspace(500.0, 30000.0, n)}),
        (
            "Hertz 6312: clearance x Z",
            copy.deepcopy(hertz),
            {"bearing.clearance": np.linspace(-10e-6, 30e-6, half), "bearing.Z": np.arange(5, 5 + n // half) % 4 + 6},
        ),
        (
            "Hertz 6312: ball diameter x load.Q",
            copy.deepcopy(hertz),
            {"bearing.ball_diameter": np.linspace(0.018, 0.024, half), "load.Q": np.linspace(1e3, 2e4, n // half)},
        ),
    ]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=400)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    real = variants.builder_for
    print(f"{'case':<60} {'designs':>7} {'arrays s':>9} {'one by one s':>13} {'ratio':>7}")
    for label, raw, vary in cases(args.designs):
        if "bearing.Z" in vary:
            vary["bearing.Z"] = np.unique(vary["bearing.Z"]).astype(float)
        N = int(np.prod([len(v) for v in vary.values()]))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", rbh.errors.RbhWarning)
            machine = rbh.config.machine_and_system(raw)[0]
            assert variants.ArrayBuilder.reason(machine, list(vary)) is None, label

            def run(raw=raw, vary=vary):
                return sweep(raw, vary, progress=False)

            run()  # warm-up (imports, compiled kernels), not timed
            variants.builder_for = real
            run()
            t_arr, _, fast = best_of(run, args.repeat)
            variants.builder_for = lambda p: None
            run()
            t_one, _, slow = best_of(run, max(1, args.repeat - 2))
            variants.builder_for = real
        ok = ~np.isnan(slow.f_n_hz.values)
        err = np.max(np.abs(fast.f_n_hz.values[ok] - slow.f_n_hz.values[ok]) / np.abs(slow.f_n_hz.values[ok]))
        assert err < 1e-10, (label, err)
        print(f"{label:<60} {N:>7d} {t_arr:>9.3f} {t_one:>13.3f} {t_one / t_arr:>7.1f}")
        variants.forget()
    return 0


if __name__ == "__main__":
    sys.exit(main())
