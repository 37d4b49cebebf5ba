"""Benchmark: start-up of ``import rbh`` and of the ``rbh`` command line, each in a fresh process.

Every case is a new interpreter (``python -c ...`` or ``python -m rbh ...``), timed from the
parent around ``subprocess.run``; the baseline is ``python -c pass`` measured the same way, so
that the ratios say what rbh adds to starting Python.  The cases are run round-robin (one run
of each, N times) so that a change in the machine's load shifts them all alike; the best of N is
the figure to compare, the median shows the spread.

    python bench/startup.py [--repeat N] [--before DIR]

``--before DIR`` times the same cases on another source tree (e.g. ``git archive`` of an older
commit unpacked in DIR; its ``src`` is put on PYTHONPATH) interleaved with this one.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

#: (label, interpreter arguments); the first is the baseline
CASES = [
    ("python -c pass", ["-c", "pass"]),
    ("python -c 'import numpy' (reference)", ["-c", "import numpy"]),
    ("import rbh", ["-c", "import rbh"]),
    ("rbh --help", ["-m", "rbh", "--help"]),
    ("rbh --version", ["-m", "rbh", "--version"]),
    ("rbh modal --help", ["-m", "rbh", "modal", "--help"]),
    ("rbh modal paper", ["-m", "rbh", "modal", "paper"]),
]


def _run_once(argv: list[str], src: Path) -> float:
    env = dict(os.environ, PYTHONPATH=str(src), MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1")
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, *argv], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    elapsed = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"bench/startup.py: {' '.join(argv)} failed ({done.returncode}): {done.stderr[-500:]}")
    return elapsed


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7, help="fresh processes per case (default 7)")
    ap.add_argument("--before", type=Path, help="another source tree to time alongside (its src/ directory)")
    args = ap.parse_args()
    trees = [("after", SRC)]
    if args.before is not None:
        before = args.before / "src"
        if not (before / "rbh" / "__init__.py").is_file():
            raise SystemExit(f"bench/startup.py: --before {args.before}: no src/rbh in it")
        trees.append(("before", before))
    times: dict[tuple[str, str], list[float]] = {(t, label): [] for t, _ in trees for label, _ in CASES}
    load_start = os.getloadavg()
    for _ in range(max(1, args.repeat)):
        for tree, src in trees:
            for label, argv in CASES:
                times[tree, label].append(_run_once(argv, src))
    load_end = os.getloadavg()

    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, best / median of {args.repeat} fresh processes")
    print(
        f"load average (1, 5, 15 min): start {load_start[0]:.2f} {load_start[1]:.2f} {load_start[2]:.2f}, "
        f"end {load_end[0]:.2f} {load_end[1]:.2f} {load_end[2]:.2f}"
    )
    header = "| case | " + " | ".join(f"{t} best s | {t} median s | {t} / baseline" for t, _ in trees) + " |"
    print(header)
    print("| --- |" + " ---: |" * (3 * len(trees)))
    for label, _ in CASES:
        cells = []
        for tree, _ in trees:
            best = min(times[tree, label])
            base = min(times[tree, CASES[0][0]])
            cells += [f"{best:.3f}", f"{statistics.median(times[tree, label]):.3f}", f"{best / base:.1f}x"]
        print(f"| {label} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
