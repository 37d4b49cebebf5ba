"""Benchmark: the cold FRF (fresh System) of the paper model, this tree against an earlier revision, in one process.

A cold call builds a new ``System`` from the same links and evaluates the
receptance y_o / y_i at 2 000 points: the plan, the poles and residues, the
self-check and the modal sum are all included.  The earlier revision is
extracted with ``git archive`` into a temporary directory and imported under
the name ``rbh_before`` (its absolute ``rbh`` imports rewritten), so that
both run in the same process, alternating, under the same load.  Each
figure is the best CPU time (``time.process_time``) per call over the
rounds; the ratio is the figure that carries over between machines.

    PYTHONPATH=src:bench python bench/frf_cold.py --before f62f44d [--rounds 6] [--calls 300]
    PYTHONPATH=src:bench python bench/frf_cold.py --before f62f44d --model hysteretic   # a complex K
    PYTHONPATH=src:bench python bench/frf_cold.py --stages   # this tree's cold call, stage by stage
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: threads only add overhead
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import rbh  # noqa: E402
from rbh.analysis.frf import receptance  # noqa: E402

_IMPORT = [
    (re.compile(r"\brbh\.([a-z_])"), r"rbh_before.\1"),
    (re.compile(r"^(\s*)import rbh$", re.M), r"\1import rbh_before as rbh"),
    (re.compile(r"^(\s*)from rbh\b", re.M), r"\1from rbh_before"),
]


def import_revision(revision: str, folder: Path):
    """The package of ``revision`` imported as ``rbh_before`` (from a git archive of its src/rbh)."""
    repo = Path(__file__).resolve().parents[1]
    archive = subprocess.run(["git", "-C", str(repo), "archive", revision, "src/rbh"], check=True, capture_output=True)
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive.stdout, check=True)
    (folder / "src" / "rbh").rename(folder / "rbh_before")
    for path in (folder / "rbh_before").rglob("*.py"):
        text = path.read_text()
        for pattern, repl in _IMPORT:
            text = pattern.sub(repl, text)
        path.write_text(text)
    sys.path.insert(0, str(folder))
    import importlib

    return importlib.import_module("rbh_before"), importlib.import_module("rbh_before.analysis.frf").receptance


def hysteretic(system, eta: float = 0.12):
    """The same model with a hysteretic support, k (1 + i eta), and no support dashpot (a complex K)."""
    System = type(system)
    support = system.link("support")
    Coefficient2x2 = type(support.stiffness)
    links = [
        type(link)(link.name, link.a, link.b, link.stiffness.scaled(1 + 1j * eta), Coefficient2x2.zero())
        if link.name == "support"
        else link
        for link in system.links
    ]
    return System(system.masses, links, system.fixed, system.static_load, system.info)


def cold_timer(package, frf, w, model="paper"):
    system = package.load_machine("paper").system()
    if model == "hysteretic":
        system = hysteretic(system)
    System = type(system)

    def run(calls: int) -> float:
        c0 = time.process_time()
        for _ in range(calls):
            frf(System(system.masses, system.links, system.fixed, system.static_load, system.info), w, "y_i", "y_o")
        return (time.process_time() - c0) / calls

    return run, frf(system, w, "y_i", "y_o")[:, 0, 0]


def stages(points: int, calls: int, rounds: int) -> int:
    """Each stage of this tree's cold call timed alone (fresh systems made beforehand, the gc off while timing)."""
    import gc

    from rbh.analysis import block_receptance as bk, modal_expansion as me, undamped

    system = rbh.load_machine("paper").system()
    System = type(system)
    w = 2 * np.pi * np.linspace(0, 200, points)

    def new(*steps):
        def make():
            out = System(system.masses, system.links, system.fixed, system.static_load, system.info)
            for step in steps:
                step(out)
            return out

        return make

    def timed(fn, setup=None) -> float:
        best = float("inf")
        for _ in range(rounds):
            objs = [setup() for _ in range(calls)] if setup else [None] * calls
            gc.disable()
            c0 = time.process_time()
            for o in objs:
                fn(o)
            best = min(best, (time.process_time() - c0) / calls)
            gc.enable()
        return best * 1e6

    m, K, C, groups, real = me._constant_lists(system)
    iy, oy = [system.index("y_i")], [system.index("y_o")]
    plan = bk.block_receptance(m, K, C, groups, iy, oy, real)
    is_constant = lambda o: o.is_constant  # noqa: E731
    lists = lambda o: o.constant_lists  # noqa: E731
    rows = [
        ("new System (validation)", lambda o: new()(), None),
        ("DOF indices of the pair", lambda o: (o.index("y_i", "input"), o.index("y_o", "output")), new()),
        ("is_constant", is_constant, new()),
        ("M, C, K as Python lists (System.constant_lists)", lists, new(is_constant)),
        ("coupled groups and realness (modal_expansion._constant_lists)", me._constant_lists, new(is_constant, lists)),
        ("undamped test (is_undamped)", undamped.is_undamped, new(is_constant, lists)),
        (
            "closed-form coefficients (block_receptance)",
            lambda o: bk.block_receptance(m, K, C, groups, iy, oy, real),
            None,
        ),
        ("check at the two probe frequencies", lambda o: plan.check(1e-9), None),
        (f"the closed form at {points} points", lambda o: plan(w), None),
        ("whole cold call (fresh System + receptance)", lambda o: receptance(new()(), w, "y_i", "y_o"), None),
    ]
    print(
        f"cold FRF y_o / y_i by stage, paper model; numpy {np.__version__}; load average {os.getloadavg()[0]:.1f} on "
        f"{os.cpu_count()} cores; best CPU time of {rounds} rounds of {calls} calls, us per call"
    )
    for name, fn, setup in rows:
        print(f"  {name:<64} {timed(fn, setup):7.1f}")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", help="git revision to compare with")
    parser.add_argument("--stages", action="store_true", help="time the stages of this tree's cold call instead")
    parser.add_argument(
        "--model", choices=("paper", "hysteretic"), default="paper", help="hysteretic: k_pu (1 + 0.12 i), no c_pu"
    )
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--calls", type=int, default=300)
    parser.add_argument("--points", type=int, default=2000)
    args = parser.parse_args(argv)
    if args.stages:
        return stages(args.points, args.calls, args.rounds)
    if not args.before:
        parser.error("give --before REVISION (or --stages)")
    w = 2 * np.pi * np.linspace(0, 200, args.points)
    with tempfile.TemporaryDirectory() as tmp:
        before_pkg, before_frf = import_revision(args.before, Path(tmp))
        runs = {}
        values = {}
        for name, pkg, frf in (("before", before_pkg, before_frf), ("after", rbh, receptance)):
            runs[name], values[name] = cold_timer(pkg, frf, w, args.model)
            runs[name](50)  # imports, caches of the interpreter
        best = {name: float("inf") for name in runs}
        for _ in range(args.rounds):
            for name, run in runs.items():
                best[name] = min(best[name], run(args.calls))
    diff = float(np.max(np.abs(values["after"] - values["before"]) / np.abs(values["before"])))
    print(
        f"cold FRF y_o / y_i, {args.model} model, {args.points} points; numpy {np.__version__}; "
        f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}; load average {os.getloadavg()[0]:.1f} on "
        f"{os.cpu_count()} cores; best CPU time of {args.rounds} alternating rounds of {args.calls} calls"
    )
    for name in ("before", "after"):
        label = args.before if name == "before" else "this tree"
        print(f"  {name:<7} {label:<10} {best[name] * 1e6:8.1f} us/call {args.points / best[name]:11.3e} points/s")
    print(f"  after / before speed {best['before'] / best['after']:.2f}x; max relative difference {diff:.1e}")
    return 0 if diff < 1e-10 else 1


if __name__ == "__main__":
    sys.exit(main())
