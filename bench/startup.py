"""Benchmark: start-up of ``import rbh`` and of the ``rbh`` command line, each in a fresh process.

Every case is a new interpreter (``python -c ...`` or ``python -m rbh ...``), timed from the
parent around ``subprocess.run``; the baseline is ``python -c pass`` measured the same way, so
that the ratios say what rbh adds to starting Python.  Beside the wall time, the CPU time the
process used (user + system, from the parent's ``RUSAGE_CHILDREN``) is reported: on a loaded
machine it is the steadier figure.  The cases are run round-robin (one run of each, N times) so
that a change in the machine's load shifts them all alike; the best of N is the figure to
compare, the median shows the spread.

    python bench/startup.py [--repeat N] [--before DIR] [--only TEXT ...]

``--before DIR`` times the same cases on another source tree (e.g. ``git archive`` of an older
commit unpacked in DIR; its ``src`` is put on PYTHONPATH) interleaved with this one.  ``--only``
keeps the cases whose label contains one of the texts (and the baseline).  The unit registry's
disk cache (``RBH_UNIT_CACHE``) is a temporary directory, filled before the timing starts, except
in the cases marked "no unit cache".
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

#: (label, interpreter arguments, environment); the first is the baseline.  ``CACHE`` stands for the unit cache
#: directory of the run.
CACHE = "<cache>"
_NO_CACHE = {"RBH_UNIT_CACHE": "off"}
_REGISTRY = "from rbh.units import registry; registry()"
#: pint as rbh imports it (an older tree without _import_pint: plain ``import pint``)
_IMPORT_PINT = "import rbh.units as u; getattr(u, '_import_pint', lambda: __import__('pint'))()"
CASES = [
    ("python -c pass", ["-c", "pass"], {}),
    ("python -c 'import numpy' (reference)", ["-c", "import numpy"], {}),
    ("python -c 'import numpy, scipy.linalg' (reference)", ["-c", "import numpy, scipy.linalg"], {}),
    ("python -c 'import pint' (reference)", ["-c", "import pint"], {}),
    ("rbh.units._import_pint()", ["-c", _IMPORT_PINT], {}),
    ("python -c 'import pint; pint.UnitRegistry()' (reference)", ["-c", "import pint; pint.UnitRegistry()"], {}),
    ("rbh.units.registry(), no unit cache", ["-c", _REGISTRY], _NO_CACHE),
    ("rbh.units.registry()", ["-c", _REGISTRY], {}),
    ("import rbh", ["-c", "import rbh"], {}),
    ("rbh --help", ["-m", "rbh", "--help"], {}),
    ("rbh --version", ["-m", "rbh", "--version"], {}),
    ("rbh modal --help", ["-m", "rbh", "modal", "--help"], {}),
    ("rbh modal paper", ["-m", "rbh", "modal", "paper"], {}),
    ("rbh modal paper, no unit cache", ["-m", "rbh", "modal", "paper"], _NO_CACHE),
    ("rbh static paper", ["-m", "rbh", "static", "paper"], {}),
    ("rbh frf paper", ["-m", "rbh", "frf", "paper"], {}),
    ("rbh layer paper", ["-m", "rbh", "layer", "paper"], {}),
    ("rbh bearing bearing_6312", ["-m", "rbh", "bearing", "bearing_6312"], {}),
]


def _run_once(argv: list[str], src: Path, extra: dict[str, str], cache: str) -> tuple[float, float]:
    """(wall s, CPU s) of one fresh process."""
    env = dict(os.environ, PYTHONPATH=str(src), MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1", RBH_UNIT_CACHE=cache)
    env.update(extra)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, *argv], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    elapsed = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"bench/startup.py: {' '.join(argv)} failed ({done.returncode}): {done.stderr[-500:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return elapsed, cpu


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7, help="fresh processes per case (default 7)")
    ap.add_argument("--before", type=Path, help="another source tree to time alongside (its src/ directory)")
    ap.add_argument("--only", nargs="+", metavar="TEXT", help="only the cases whose label contains one of these")
    args = ap.parse_args()
    trees = [("after", SRC)]
    if args.before is not None:
        before = args.before / "src"
        if not (before / "rbh" / "__init__.py").is_file():
            raise SystemExit(f"bench/startup.py: --before {args.before}: no src/rbh in it")
        trees.append(("before", before))
    cases = [c for i, c in enumerate(CASES) if i == 0 or not args.only or any(t in c[0] for t in args.only)]
    times: dict[tuple[str, str], list[tuple[float, float]]] = {(t, c[0]): [] for t, _ in trees for c in cases}
    with tempfile.TemporaryDirectory(prefix="rbh-bench-unit-cache-") as cache:
        for _, src in trees:  # fill the unit cache (a tree without one ignores it)
            _run_once(["-c", _REGISTRY], src, {}, cache)
        load_start = os.getloadavg()
        for _ in range(max(1, args.repeat)):
            for tree, src in trees:
                for label, argv, extra in cases:
                    times[tree, label].append(_run_once(argv, src, extra, cache))
        load_end = os.getloadavg()

    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, best / median of {args.repeat} fresh processes")
    print(
        f"load average (1, 5, 15 min): start {load_start[0]:.2f} {load_start[1]:.2f} {load_start[2]:.2f}, "
        f"end {load_end[0]:.2f} {load_end[1]:.2f} {load_end[2]:.2f}"
    )
    columns = "best s | median s | CPU s | / baseline"
    header = "| case | " + " | ".join(" | ".join(f"{t} {c}" for c in columns.split(" | ")) for t, _ in trees)
    if len(trees) == 2:
        header += " | CPU after / before"
    print(header + " |")
    print("| --- |" + " ---: |" * (4 * len(trees) + (len(trees) == 2)))
    for label, _, _ in cases:
        cells = []
        for tree, _ in trees:
            wall = [w for w, _ in times[tree, label]]
            cpu = min(c for _, c in times[tree, label])
            base = min(w for w, _ in times[tree, cases[0][0]])
            cells += [f"{min(wall):.3f}", f"{statistics.median(wall):.3f}", f"{cpu:.2f}", f"{min(wall) / base:.1f}x"]
        if len(trees) == 2:
            cpu_after, cpu_before = (min(c for _, c in times[t, label]) for t, _ in trees)
            cells.append(f"{cpu_after / cpu_before:.2f}" if cpu_before > 0.005 else "-")
        print(f"| {label} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
