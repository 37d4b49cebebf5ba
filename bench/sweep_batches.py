"""Benchmark: a design-by-design sweep in progress batches against the same designs as one chunk.

A frequency-dependent layer (examples/paper_running.toml, fractional Zener
law) is not vectorised: its designs are built and solved one at a time.
``rbh.study.sweep.run`` evaluates them in batches of about one second so that
progress moves; this measures, in one process, the time to the first progress
update and the total time of the batched run against one evaluation of all
designs as a single chunk (the former behaviour), and their ratio.

    python bench/sweep_batches.py [N]
"""

from __future__ import annotations

import os
import sys
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

from rbh.errors import RbhWarning  # noqa: E402
from rbh.progress import Progress  # noqa: E402
from rbh.study.chunk import allocate, evaluate_chunk  # noqa: E402
from rbh.study.sweep import plan, run  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "examples" / "paper_running.toml"


def main(n: int = 200) -> None:
    p = plan(CONFIG, {"support.thickness": f"1.5 mm:4 mm:{n}"}, outputs=["modes", "peaks", "static"])
    warnings.simplefilter("ignore", RbhWarning)
    first: list[float] = []
    real = Progress.update

    def update(self, step=1, message="", force=False):
        if not first:
            first.append(time.perf_counter())
        real(self, step, message, force)

    evaluate_chunk(p, 0, 8, into=allocate(p, p.size))  # warm-up: imports, the material's caches
    Progress.update = update
    t0 = time.perf_counter()
    run(p, progress=False)
    batched = time.perf_counter() - t0
    to_first = first[0] - t0
    Progress.update = real
    t0 = time.perf_counter()
    evaluate_chunk(p, 0, p.size, into=allocate(p, p.size))
    single = time.perf_counter() - t0
    print(f"{p.size} designs, design by design ({CONFIG.name}, support.thickness varied)")
    print(f"  one chunk (former): {single:.2f} s, first progress after it all")
    print(f"  batched (now)     : {batched:.2f} s, first progress after {to_first:.2f} s")
    print(f"  total time ratio batched / one chunk: {batched / single:.2f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
