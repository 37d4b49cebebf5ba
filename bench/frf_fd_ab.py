"""Benchmark: the frequency-dependent FRF on a fresh System, this checkout against another one, interleaved.

The rows "<law>: rbh fresh System" of ``bench/frf.py`` (a new System from the
same links: the layer law evaluated, then the two-node solve) at 2 000 and
200 000 points, timed in child processes that alternate between this
checkout's ``src`` and a baseline's ``src`` (e.g. ``git worktree add
/tmp/rbh-base 690814f``), so that the load of a shared machine falls on
both alike; best CPU time (``time.process_time``) over the rounds.  The
ratio is the figure that carries over between machines.

    PYTHONPATH=src:bench python bench/frf_fd_ab.py /tmp/rbh-base/src [ROUNDS]
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

SIZES = (2_000, 200_000)
HERE = Path(__file__).resolve().parent


def child() -> None:
    """One round in this process: {"<law> <points>": best CPU seconds}."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    import numpy as np

    import frf as bench
    from rbh.analysis.frf import receptance

    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the DMA table is held outside its frequency range
        systems = bench.frequency_dependent_systems()
        for npts in SIZES:
            w = 2 * np.pi * np.linspace(0, 200, npts)
            for name, fd in systems.items():
                receptance(bench.fresh(fd), w, "y_i", "y_o")
                best = float("inf")
                for _ in range(200 if npts <= 10_000 else 8):
                    c0 = time.process_time()
                    receptance(bench.fresh(fd), w, "y_i", "y_o")
                    best = min(best, time.process_time() - c0)
                out[f"{name} {npts}"] = max(best, 1e-9)
    print(json.dumps(out))


def main(baseline: str, rounds: int = 3) -> int:
    here = str(HERE.parent / "src")
    best: dict[str, dict[str, float]] = {"baseline": {}, "this": {}}
    for _ in range(rounds):
        for which, src in (("baseline", baseline), ("this", here)):
            env = dict(os.environ, PYTHONPATH=os.pathsep.join([src, str(HERE)]))
            done = subprocess.run(
                [sys.executable, __file__, "--child"], env=env, capture_output=True, text=True, check=True
            )
            for key, t in json.loads(done.stdout).items():
                best[which][key] = min(best[which].get(key, float("inf")), t)
    print(
        f"fresh System, FRF y_o / y_i; {rounds} interleaved rounds; load average {os.getloadavg()[0]:.1f} on "
        f"{os.cpu_count()} cores; best CPU time; baseline {baseline}"
    )
    print(f"{'points':>8} {'law':<16} {'baseline pts/s':>15} {'this pts/s':>12} {'ratio':>6}")
    for key, t in best["this"].items():
        name, npts = key.rsplit(" ", 1)
        tb = best["baseline"][key]
        print(f"{npts:>8} {name:<16} {int(npts) / tb:>15.3e} {int(npts) / t:>12.3e} {tb / t:>5.2f}x")
    return 0


if __name__ == "__main__":
    if "--child" in sys.argv[1:]:
        child()
        sys.exit(0)
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 3))
