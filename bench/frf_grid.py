"""Benchmark: the one-design FRF on large grids, evaluated in frequency blocks or all at once.

Warm receptance y_o / y_i at 2e3, 2e5 and 2e6 points, in one process:

* the paper model (modal expansion kept on the system) with the block size
  of ``rbh.analysis.modal_expansion.ModalExpansion.BLOCK`` and with one block
  for the whole grid;
* the paper model on a frequency-dependent (fractional Zener) bushing, direct
  solve: grids up to ``rbh.analysis.direct_frf.CACHE_POINTS`` keep their link
  values (warm = the same grid again), longer ones are evaluated in blocks of
  ``direct_frf.BLOCK`` with the law evaluated each time.

Rates in points per second, best of a few runs, wall clock and this process's CPU time.

    PYTHONPATH=src:bench python bench/frf_grid.py
"""

from __future__ import annotations

import copy
import os
import sys
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import rbh  # noqa: E402
from rbh.analysis import direct_frf  # noqa: E402
from rbh.analysis.frf import receptance  # noqa: E402
from rbh.analysis.modal_expansion import ModalExpansion  # noqa: E402
from rbh.config import machine_from_dict, read_config  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))
from frf import best  # noqa: E402


def main(sizes=(2_000, 200_000, 2_000_000)):
    system = rbh.load_machine("paper").system()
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
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bushing = machine_from_dict(raw).system()
    receptance(system, np.array([1.0]), "y_i", "y_o")  # the expansion is kept on the system
    block = ModalExpansion.BLOCK
    print(
        f"warm receptance y_o/y_i; numpy {np.__version__}; OPENBLAS_NUM_THREADS="
        f"{os.environ['OPENBLAS_NUM_THREADS']}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    )
    print(f"{'points':>9} {'model / evaluation':<44} {'wall pts/s':>11} {'CPU pts/s':>11}")
    for n in sizes:
        w = 2 * np.pi * np.linspace(0, 200, n)
        repeat = 20 if n <= 10_000 else 3
        tw, tc, H1 = best(lambda w=w: receptance(system, w, "y_i", "y_o"), repeat)
        ModalExpansion.BLOCK = 10**9
        try:
            ow, oc, H2 = best(lambda w=w: receptance(system, w, "y_i", "y_o"), repeat)
        finally:
            ModalExpansion.BLOCK = block
        assert np.array_equal(H1, H2)
        print(f"{n:>9} {'paper, expansion in blocks of ' + str(block):<44} {n / tw:>11.3e} {n / tc:>11.3e}")
        print(f"{n:>9} {'paper, expansion in one block':<44} {n / ow:>11.3e} {n / oc:>11.3e}")
        receptance(bushing, w, "y_i", "y_o")
        bw, bc, _ = best(lambda w=w: receptance(bushing, w, "y_i", "y_o"), repeat)
        kept = direct_frf.CACHE_POINTS[0] <= n <= direct_frf.CACHE_POINTS[1]
        what = "grid kept" if kept else f"blocks of {direct_frf.BLOCK}, law evaluated"
        print(f"{n:>9} {'Zener bushing, direct (' + what + ')':<44} {n / bw:>11.3e} {n / bc:>11.3e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
