"""Benchmark: harmonic-balance continuation of the 4-DOF bearing model, and HBM against time integration.

    python bench/hbm.py            (from the repository root; PYTHONPATH=src if rbh is not installed)

1. A 200-point continuation (H = 7) of ``examples/hbm_forced_clearance.toml``
   (4 DOF, Z = 8 contacts with 15 um clearance, 2.5 kN shaker force), with
   the Floquet stability of every point and the convergence check in H,
   in the frozen and the cage-averaged contact mode, with the stability of
   issue 14 (HBM monodromy, Hill's check, shooting on the true orbit where
   contacts change and the label is not clear-cut, refined folds, labels in
   the H-check).  Target: < 2 s.
2. The same steady states by time integration (DOP853, from the static
   equilibrium, as long as the slowest mode needs to decay to the accuracy
   the harmonic balance has), in the same run: the ratio of the cost per
   steady state, and the error of each against a reference (H = 14).
   Target ratio >= 50.

"Equal accuracy": both are scored against the harmonic balance with H = 14
(peak of y_i at 8 frequencies, one of them on a branch of the multivalued
range); the time integration's tolerance on the transient, eps, is lowered
(1e-3, 3e-4, 1e-4 ...) until its largest error is no larger than the
harmonic balance's (H = 7), and the cost of that run is the one compared.

Times are CPU seconds of this process (``time.process_time``) next to wall
seconds: on a shared, loaded machine the wall time of the same run varies
several-fold with the load; the CPU time much less.

``python bench/hbm.py --against COMMIT --interleave RUNS`` keeps one warm
child per code and alternates single runs (RUNS pairs): on a host whose
speed changes from one run to the next, the pairs' ratios and the best of
each code are the figures that hold.

``python bench/hbm.py --parts [--against COMMIT]`` splits the CPU time of
that run into the continuation's corrector, the HBM monodromy, Hill's
estimate and the shooting (each function's cumulative CPU time, in a child
process per code).

``python bench/hbm.py --against 2ec0ba2`` times only the cage-averaged run
with the new stability, with that commit's ``src`` (``git archive``) and with
this one in alternating child processes: on a loaded machine the ratio of the
two is the figure that holds still.

BLAS threads are pinned to one (the matrices are small; threads only add
overhead and noise), through the environment, before numpy is imported.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

import rbh  # noqa: E402
from rbh.analysis.modal import modal  # noqa: E402
from rbh.nonlinear.model import build_model  # noqa: E402
from rbh.nonlinear.response import frequency_response, harmonic_balance_problem  # noqa: E402
from rbh.nonlinear.transient import simulate  # noqa: E402

CONFIG = ROOT / "examples" / "hbm_forced_clearance.toml"


def continuation_timing(mode: str, repeat: int, shooting: bool = True):
    """Best of ``repeat`` runs: (model, result, wall s, CPU s, CPU s per part)."""
    import warnings

    model = build_model(rbh.load_machine(CONFIG), mode=mode)
    # 20-300 Hz with a step that takes about 200 points to 200 Hz; stop at exactly 200 points (the warning that
    # the curve stops short of 300 Hz is expected)
    best = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(max(1, repeat)):
            c0, w0 = time.process_time(), time.perf_counter()
            r = frequency_response(
                model, 20, 300, 7, max_points=200, step=0.025, progress=False, shooting=shooting, refine=shooting
            )
            cpu, wall = time.process_time() - c0, time.perf_counter() - w0
            if best is None or cpu < best[1]:
                best = (wall, cpu, r)
    wall, cpu, r = best
    return model, r, wall, cpu


# one timed child: the cage-averaged 200-point run with the new stability, with a given ``src`` on the path
_CHILD = r"""
import os, sys, json, time, warnings
for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[v] = "1"
sys.path.insert(0, sys.argv[1])
import rbh
from rbh.nonlinear.model import build_model
from rbh.nonlinear.response import frequency_response
warnings.simplefilter("ignore")
model = build_model(rbh.load_machine(sys.argv[2]), mode="cage-averaged")
def run():
    return frequency_response(model, 20, 300, 7, max_points=200, step=0.025, progress=False, shooting=True, refine=True)
run()  # warm: caches, imports
best = None
for _ in range(int(sys.argv[3])):
    c0, w0 = time.process_time(), time.perf_counter()
    r = run()
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    if best is None or cpu < best[0]:
        best = (cpu, wall, len(r), int(sum(m == "shooting" for m in r.stability_method)))
print(json.dumps(dict(zip(("cpu_s", "wall_s", "points", "shot"), best))))
"""


# one timed child: the same run, CPU seconds per part (cumulative CPU of the functions that do the work)
_PARTS = r"""
import os, sys, json, time, warnings, collections
for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[v] = "1"
sys.path.insert(0, sys.argv[1])
import rbh
from rbh.nonlinear.model import build_model
from rbh.nonlinear.response import frequency_response
import rbh.nonlinear.stability as st, rbh.nonlinear.shooting as sh, rbh.nonlinear.continuation as co
import rbh.nonlinear.response as re
warnings.simplefilter("ignore")
acc = collections.defaultdict(float)
def timed(mod, name, label):
    f = getattr(mod, name)
    def w(*a, **k):
        c0 = time.process_time()
        try:
            return f(*a, **k)
        finally:
            acc[label] += time.process_time() - c0
    setattr(mod, name, w)
# where they are looked up: the corrector from continuation and response, the rest from stability
timed(co, "corrector", "corrector (continuation, H-check)")
re.corrector = co.corrector
timed(st, "floquet_multipliers", "HBM monodromy (all points)")
timed(st, "hill_multipliers", "Hill's estimate")
timed(sh, "shoot", "shooting")
model = build_model(rbh.load_machine(sys.argv[2]), mode="cage-averaged")
def run():
    return frequency_response(model, 20, 300, 7, max_points=200, step=0.025, progress=False, shooting=True, refine=True)
run()
best = None
for _ in range(int(sys.argv[3])):
    acc.clear()
    c0 = time.process_time()
    r = run()
    cpu = time.process_time() - c0
    if best is None or cpu < best[0]:
        best = (cpu, dict(acc))
print(json.dumps({"cpu_s": best[0], "parts": best[1]}))
"""


def parts(commit: str | None, repeat: int):
    """CPU seconds per part of the cage-averaged run (new stability), this tree and optionally ``commit``'s."""
    import json
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        srcs = [("this", str(ROOT / "src"))]
        if commit:
            archive = subprocess.run(
                ["git", "-C", str(ROOT), "archive", commit, "src"], check=True, capture_output=True
            ).stdout
            subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
            srcs.insert(0, (commit, os.path.join(tmp, "src")))
        rows = {}
        for name, src in srcs:
            out = subprocess.run(
                [sys.executable, "-c", _PARTS, src, str(CONFIG), str(repeat)],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
            rows[name] = json.loads(out.strip().splitlines()[-1])
    names = [n for n, _ in srcs]
    print(f"{'CPU [s], best of ' + str(repeat):<36}" + "".join(f"{n:>10}" for n in names))
    print(f"{'whole run':<36}" + "".join(f"{rows[n]['cpu_s']:>10.3f}" for n in names))
    for label in rows["this"]["parts"]:
        print(f"{'  ' + label:<36}" + "".join(f"{rows[n]['parts'].get(label, 0.0):>10.3f}" for n in names))


def against(commit: str, rounds: int, repeat: int):
    """CPU seconds of the cage-averaged run (new stability) with ``commit``'s src and with this one, alternated.

    The two codes cannot share one interpreter (both are ``rbh``), so each
    round runs one child per code back to back, old first; the load of a
    shared machine then weighs on both alike, and the ratio is the stable
    figure.
    """
    import json
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", commit, "src"], check=True, capture_output=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        rows = []
        for k in range(rounds):
            row = {}
            for name, src in ((commit, os.path.join(tmp, "src")), ("this", str(ROOT / "src"))):
                out = subprocess.run(
                    [sys.executable, "-c", _CHILD, src, str(CONFIG), str(repeat)],
                    check=True,
                    capture_output=True,
                    text=True,
                ).stdout
                row[name] = json.loads(out.strip().splitlines()[-1])
            row["load"] = os.getloadavg()[0]
            rows.append(row)
            print(
                f"round {k + 1}: {commit} CPU {row[commit]['cpu_s']:.3f} s (wall {row[commit]['wall_s']:.3f}, "
                f"{row[commit]['shot']} shot), this CPU {row['this']['cpu_s']:.3f} s (wall {row['this']['wall_s']:.3f}, "
                f"{row['this']['shot']} shot), ratio {row[commit]['cpu_s'] / row['this']['cpu_s']:.2f}, "
                f"load {row['load']:.1f}"
            )
    best_old = min(r[commit]["cpu_s"] for r in rows)
    best_new = min(r["this"]["cpu_s"] for r in rows)
    print(f"best CPU: {commit} {best_old:.3f} s, this {best_new:.3f} s: {best_old / best_new:.2f}x")


# a persistent child: one timed run per line on stdin ("run"), its CPU and wall seconds on stdout
_SERVER = r"""
import os, sys, json, time, warnings
for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[v] = "1"
sys.path.insert(0, sys.argv[1])
import rbh
from rbh.nonlinear.model import build_model
from rbh.nonlinear.response import frequency_response
warnings.simplefilter("ignore")
model = build_model(rbh.load_machine(sys.argv[2]), mode="cage-averaged")
def run():
    return frequency_response(model, 20, 300, 7, max_points=200, step=0.025, progress=False, shooting=True, refine=True)
run()  # warm
print("ready", flush=True)
for line in sys.stdin:
    c0, w0 = time.process_time(), time.perf_counter()
    r = run()
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    print(json.dumps({"cpu_s": cpu, "wall_s": wall, "shot": int(sum(m == "shooting" for m in r.stability_method))}),
          flush=True)
"""


def interleaved(commit: str, runs: int):
    """The cage-averaged run (new stability), ``commit``'s code and this one, alternated run by run.

    Two warm child processes (one per code) take turns, one run each, so
    that a change of the machine's speed (a shared host: the same run's CPU
    time varied 2x at load 1) weighs on neighbouring runs alike: the ratio
    of each pair, and the best of each code, are the figures.
    """
    import json
    import statistics
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", commit, "src"], check=True, capture_output=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        procs = {}
        for name, src in ((commit, os.path.join(tmp, "src")), ("this", str(ROOT / "src"))):
            procs[name] = subprocess.Popen(
                [sys.executable, "-c", _SERVER, src, str(CONFIG)],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
            )
        try:
            for pr in procs.values():
                if pr.stdout.readline().strip() != "ready":
                    raise RuntimeError("a benchmark child did not start")
            rows = []
            for k in range(runs):
                row = {}
                for name in (commit, "this") if k % 2 == 0 else ("this", commit):
                    procs[name].stdin.write("run\n")
                    procs[name].stdin.flush()
                    row[name] = json.loads(procs[name].stdout.readline())
                rows.append(row)
                print(
                    f"pair {k + 1}: {commit} CPU {row[commit]['cpu_s']:.3f} s, this {row['this']['cpu_s']:.3f} s "
                    f"({row['this']['shot']} shot), ratio {row[commit]['cpu_s'] / row['this']['cpu_s']:.2f}, "
                    f"load {os.getloadavg()[0]:.1f}"
                )
        finally:
            for pr in procs.values():
                pr.stdin.close()
                pr.wait()
    ratios = [r[commit]["cpu_s"] / r["this"]["cpu_s"] for r in rows]
    best_old = min(r[commit]["cpu_s"] for r in rows)
    best_new = min(r["this"]["cpu_s"] for r in rows)
    best_wall = min(r["this"]["wall_s"] for r in rows)
    print(
        f"best CPU: {commit} {best_old:.3f} s, this {best_new:.3f} s (wall {best_wall:.3f} s): "
        f"{best_old / best_new:.2f}x; median of the pair ratios {statistics.median(ratios):.2f}x"
    )


def time_integration(model, r, frequencies, eps_target, x14):
    """CPU s per steady state and the errors vs H = 14 of integrations from the static state (transient to eps)."""
    modes = modal(model.linearized_system())
    sigma = min(m.zeta * 2 * math.pi * m.f_n_hz for m in modes.modes)
    t_decay = math.log(1.0 / eps_target) / sigma
    errs, cpu = [], 0.0
    for f, a14 in zip(frequencies, x14, strict=True):
        c0 = time.process_time()
        res = simulate(model, max(t_decay, 10 / f), 0.0, forcing_frequency_hz=f, rtol=1e-8)
        cpu += time.process_time() - c0
        errs.append(abs(res.amplitude()["y_i"] - a14) / a14)
    return cpu / len(frequencies), errs, t_decay, sigma


def reference(model, r, frequencies):
    """Peak y_i of H = 7 and H = 14 at ``frequencies`` (from the nearest point of the curve)."""
    hb = harmonic_balance_problem(model, 7)
    hb14 = harmonic_balance_problem(model, 14)
    x_ref, f_ref = r.continuation["x_ref_m"], r.continuation["f_ref_n"]
    a7s, a14s = [], []
    for f in frequencies:
        w = 2 * math.pi * f
        i = int(np.argmin(np.abs(r.f_hz - f)))
        X7, _ = hb.solve(r.X[i], w, x_ref, f_ref)
        X14, _ = hb14.solve(hb.padded(X7, 14), w, x_ref, f_ref)
        a7s.append(hb.peak_amplitudes(X7)[model.index("y_i")])
        a14s.append(hb14.peak_amplitudes(X14)[model.index("y_i")])
    return a7s, a14s


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3, help="best of this many continuations (by CPU time)")
    p.add_argument(
        "--against",
        metavar="COMMIT",
        help="only time the cage-averaged run with the new stability against COMMIT's code (e.g. 2ec0ba2), "
        "alternating child processes",
    )
    p.add_argument("--rounds", type=int, default=2, help="alternations of --against")
    p.add_argument(
        "--parts",
        action="store_true",
        help="CPU seconds per part (continuation, HBM monodromy, Hill, shooting) of the cage-averaged run with the "
        "new stability, in a child process (with --against: that commit's too)",
    )
    p.add_argument(
        "--interleave",
        type=int,
        metavar="RUNS",
        help="with --against: two warm child processes alternate run by run, RUNS pairs (robust to a machine whose "
        "speed changes)",
    )
    args = p.parse_args(argv)
    if args.interleave and args.against:
        print(f"load average at start {os.getloadavg()[0]:.1f} (2 cores)")
        interleaved(args.against, args.interleave)
        print(f"load average at the end {os.getloadavg()[0]:.1f}")
        return
    if args.parts:
        print(f"load average at start {os.getloadavg()[0]:.1f} (2 cores)")
        parts(args.against, args.repeat)
        print(f"load average at the end {os.getloadavg()[0]:.1f}")
        return
    if args.against:
        print(f"load average at start {os.getloadavg()[0]:.1f} (2 cores); best of {args.repeat} per child")
        against(args.against, args.rounds, args.repeat)
        print(f"load average at the end {os.getloadavg()[0]:.1f}")
        return

    print(f"rbh {rbh.__version__}, numpy {np.__version__}, BLAS threads pinned to 1")
    print(f"config: {CONFIG.relative_to(ROOT)}; load average at start {os.getloadavg()[0]:.1f} (2 cores)")
    print("\n[200-point continuation, H = 7 (4 DOF, 64 AFT samples, stability + H-check on every run)]")
    print(
        f"{'mode':<14} {'stability':<10} {'points':>6} {'f range [Hz]':>16} {'wall [s]':>9} {'CPU [s]':>8} "
        f"{'contin.':>8} {'stab.':>7} {'H-check':>8} {'shot':>5}  (parts: wall s)"
    )
    results = {}
    for mode in ("frozen", "cage-averaged"):
        base = None
        for shooting in (False, True):
            model, r, wall, cpu = continuation_timing(mode, args.repeat, shooting)
            s = r.continuation["seconds"]
            hc = s["total"] - s["continuation"] - s["stability"]
            shot = sum(m == "shooting" for m in r.stability_method)
            print(
                f"{mode:<14} {'new' if shooting else 'HBM only':<10} {len(r):>6} "
                f"{r.f_hz.min():>7.1f}-{r.f_hz.max():<8.1f} {wall:>9.3f} {cpu:>8.3f} "
                f"{s['continuation']:>8.3f} {s['stability']:>7.3f} {hc:>8.3f} {shot:>5}"
            )
            if shooting:
                results[mode] = (model, r, cpu)
                print(f"{'':<14} CPU ratio new / HBM only: {cpu / base:.2f}")
            else:
                base = cpu
            assert len(r) == 200

    print("\n[HBM vs time integration at equal accuracy, the same steady states (frozen mode, y_i)]")
    model, r, cpu_curve = results["frozen"]
    freqs = [25.0, 40.0, 55.0, 61.4, 75.0, 100.0, 140.0, 180.0]
    freqs = [f for f in freqs if r.f_hz.min() <= f <= r.f_hz.max()]
    a7, a14 = reference(model, r, freqs)
    e7 = [abs(a - b) / b for a, b in zip(a7, a14, strict=True)]
    target = max(e7)
    for eps in (1e-3, 3e-4, 1e-4, 3e-5, 1e-5):
        t_ti, eti, t_decay, sigma = time_integration(model, r, freqs, eps, a14)
        print(
            f"time integration: DOP853 rtol 1e-8 from the static state for ln(1/{eps:g}) / sigma_min = "
            f"{t_decay:.3f} s: max error {max(eti):.2e} (HBM H=7: {target:.2e}), {1e3 * t_ti:.0f} ms CPU per steady state"
        )
        if max(eti) <= target:
            break
    print(f"{'f [Hz]':>7} {'peak y_i (H=14) [m]':>20} {'err HBM H=7':>12} {'err time int.':>14}")
    for f, a, x, y in zip(freqs, a14, e7, eti, strict=True):
        print(f"{f:>7.1f} {a:>20.6e} {x:>12.2e} {y:>14.2e}")
    t_hbm = cpu_curve / len(r)
    print(
        f"HBM: {1e3 * t_hbm:.2f} ms CPU per steady state (whole 200-point run / 200: continuation, stability, "
        f"H-check), max error {target:.1e}"
    )
    print(
        f"time integration: {1e3 * t_ti:.0f} ms CPU per steady state, max error {max(eti):.1e} (sigma_min = "
        f"{sigma:.2f} 1/s, slowest linearised mode)"
    )
    equal = "equal accuracy" if max(eti) <= target else "time integration still LESS accurate"
    print(f"ratio time integration / HBM ({equal}): {t_ti / t_hbm:.0f}x")
    print(f"load average at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
