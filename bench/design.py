"""Speed of the running-machine analyses: unbalance points per second, designs per second.

Run from the repository root: ``PYTHONPATH=src python bench/design.py [--quick] [--before REV]``.
Every rate is measured in this process against a baseline run in the same
process (a Python loop over speeds solving D(Omega) q = F one speed at a time).

``--batched`` (alone, or with the rest) compares the design evaluation before and
after it moved onto :mod:`rbh.analysis.batch`: "before" is
``src/rbh/design/batch.py`` as it was at git revision ``REV`` (default: the commit
before that change) with the critical-speed search of ``src/rbh/analysis/unbalance.py``
of that revision, loaded from git into this process next to the current modules;
both evaluate the same designs of the same categories.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
os.environ.setdefault("RBH_PROGRESS", "0")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: threads only add overhead
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from timing import best_of  # noqa: E402

import rbh  # noqa: E402
from rbh.analysis.unbalance import (
    orbit_axes,
    solve_synchronous,
    system_arrays,
    unbalance_force,  # noqa: E402
    unbalance_response,
)
from rbh.design import parse_constraint, parse_vary, run_design  # noqa: E402


def per_speed_loop(system, spec, U, speeds):
    """Baseline: one assembly and one solve per speed, in Python."""
    ix, iy = system.dofs.index("x_i"), system.dofs.index("y_i")
    out = np.empty(speeds.size)
    for k, s in enumerate(speeds):
        w = 2 * np.pi * s
        D = system.dynamic_stiffness(w)[0]
        F = unbalance_force(system, spec.node, U, spec.phase, np.array([w]))[0]
        q = np.linalg.solve(D, F)
        out[k] = orbit_axes(q[ix], q[iy])[0]
    return out


def batched(system, spec, U, speeds):
    w = 2 * np.pi * speeds
    a = system_arrays(system, w)
    Q = solve_synchronous(system.M, a["K"], a["C"], w, unbalance_force(system, spec.node, U, spec.phase, w))
    ix, iy = system.dofs.index("x_i"), system.dofs.index("y_i")
    return orbit_axes(Q[:, ix], Q[:, iy])[0]


#: the last commit whose design/batch.py evaluated every design by the batched direct solve alone
BEFORE = "95e01da"


def _module_at(rev: str, path: str, name: str, package: str):
    """The module ``path`` as it was at git revision ``rev``, imported under ``name``; None without git."""
    root = Path(__file__).resolve().parents[1]
    try:
        text = subprocess.run(
            ["git", "show", f"{rev}:{path}"], cwd=root, capture_output=True, text=True, check=True
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    mod = importlib.util.module_from_spec(importlib.util.spec_from_loader(name, loader=None))
    mod.__package__ = package
    sys.modules[name] = mod  # dataclasses look their module up there
    exec(compile(text, f"{rev}:{path}", "exec"), mod.__dict__)
    return mod


def _before_module(rev: str):
    """``rbh.design.batch`` as it was at ``rev``, with the critical-speed search of that revision too."""
    mod = _module_at(rev, "src/rbh/design/batch.py", "rbh.design._batch_before", "rbh.design")
    # the search lives in analysis/criticals.py since the split of unbalance.py, in unbalance.py before it
    old = _module_at(rev, "src/rbh/analysis/criticals.py", "rbh.analysis._criticals_before", "rbh.analysis")
    old = old or _module_at(rev, "src/rbh/analysis/unbalance.py", "rbh.analysis._unbalance_before", "rbh.analysis")
    if mod is None or old is None:
        return None
    mod.batch_criticals = old.batch_criticals
    return mod


def constant_layer(machine):
    """The machine with the paper's own layer law: constant E = 60 MPa, eta = 0.12, hysteretic."""
    raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in machine.raw.items()}
    support = {k: v for k, v in raw["support"].items() if k not in ("material", "temperature")}
    support.update({"E": "60 MPa", "nu": 0.49, "eta": 0.12, "damping": "hysteretic"})
    raw["support"] = support
    return rbh.machine_from_dict(raw)


def _cpu(fn, repeat):
    """(best CPU s, best wall s, result) over ``repeat`` runs: CPU time is this process's own."""
    best_c = best_w = float("inf")
    out = None
    for _ in range(max(1, repeat)):
        c0, w0 = time.process_time(), time.perf_counter()
        out = fn()
        best_c = min(best_c, time.process_time() - c0)
        best_w = min(best_w, time.perf_counter() - w0)
    return best_c, best_w, out


def batched_designs(args):
    """Designs per CPU second before/after the design study moved onto rbh.analysis.batch, one process."""
    from rbh.design import batch as after

    before = _before_module(args.before)
    if before is None:
        print(f"(git revision {args.before} not available: no 'before' rows)")
    op = (2900 / 60, 3000 / 60)
    speeds = np.linspace(0.02 * op[1], 2.5 * op[1], 300)  # run_design's default search grid
    band = np.linspace(*op, 5)
    n = 500 if args.quick else 2000
    ts = [{"thickness": float(t)} for t in np.linspace(1e-3, 1e-2, n)]
    repeat = 1 if args.quick else 3
    base = rbh.load_machine("paper_running")
    print(f"\n{n} designs (support.thickness 1-10 mm, 300 search speeds, 5 band speeds), best of {repeat}; CPU s")
    print(f"{'config':<34} {'evaluation':<40} {'CPU s':>7} {'wall s':>7} {'designs/CPU s':>13} {'vs before':>9}")
    for name, m in (
        ("paper_running (PU law, K(omega))", base),
        ("paper_running, constant E, eta", constant_layer(base)),
    ):
        U = m.extras["unbalance"].moment_kg_m(m.masses, op[1])
        rows = []
        if before is not None:
            cat_b = before.Category(m, speeds, band, U)
            rows.append(
                (
                    "before: dense batched direct solve",
                    lambda cat_b=cat_b: before.evaluate_designs(cat_b, ts, op, False),
                )
            )
        cat = after.Category(m, speeds, band, U)
        rows.append(("after, method='direct'", lambda cat=cat: after.evaluate_designs(cat, ts, op, False, "direct")))
        label = "after: rbh.analysis.batch expansion" if cat.modal else "after: 2x2-block direct solve (auto)"
        rows.append((label, lambda cat=cat: after.evaluate_designs(cat, ts, op, False, "auto")))
        ref = None
        for label, fn in rows:
            c, w, out = _cpu(fn, repeat)
            ref = c if ref is None else ref
            print(f"{name:<34} {label:<40} {c:>7.2f} {w:>7.2f} {n / c:>13.4g} {ref / c:>8.2f}x")
    # the CLI's defaults (41-point grid, 12 refinement rounds) with the docs' constraints, whole run_design
    cons = [parse_constraint(c) for c in ("margin>=0.2", "strain<=0.15", "static_deflection<=1 mm")]
    var = [parse_vary("support.thickness=1 mm:10 mm")]
    print(f"\nrun_design, 41-point grid + 12 refinement rounds (the CLI defaults), best of {repeat}; CPU s")
    from rbh.design import study

    def run_before(m):
        # today's run_design (grid, refinement, ranking) on the 'before' evaluation of the designs
        def evaluate(cat, values, operating, need_T, method):
            res = before.evaluate_designs(cat, values, operating, need_T)
            return {**res, "path": np.full(len(values), "direct", dtype=object)}

        saved = study.Category, study.evaluate_designs
        study.Category, study.evaluate_designs = before.Category, evaluate
        try:
            return run_design(m, op, var, cons, ["foundation_force"], progress=False)
        finally:
            study.Category, study.evaluate_designs = saved

    for name, m in (("paper_running", base), ("paper_running, constant E, eta", constant_layer(base))):
        rows = [("before", lambda m=m: run_before(m))] if before is not None else []
        rows += [
            (
                f"method={meth}",
                lambda meth=meth, m=m: run_design(m, op, var, cons, ["foundation_force"], progress=False, method=meth),
            )
            for meth in ("direct", "auto")
        ]
        ref = None
        for label, fn in rows:
            c, w, res = _cpu(fn, repeat)
            ref = c if ref is None else ref
            best = res.values["support.thickness"][res.best] * 1e3
            print(
                f"{name:<34} {label:<14} {res.cat_index.size:>5} designs {c:>7.2f} CPU s {w:>7.2f} wall s "
                f"{ref / c:>6.2f}x  best t = {best:.6g} mm"
            )


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--quick", action="store_true", help="fewer repeats and designs")
    p.add_argument("--batched", action="store_true", help="only the before/after of the batched design evaluation")
    p.add_argument("--before", default=BEFORE, help=f"git revision of the 'before' design/batch.py (default {BEFORE})")
    args = p.parse_args(argv)
    if args.batched:
        return batched_designs(args)
    repeat = 2 if args.quick else 5
    machine = rbh.load_machine("paper_running")  # viscoelastic layer: K(omega) evaluated at every speed
    system = machine.system()
    spec = machine.extras["unbalance"]
    U = spec.moment_kg_m(machine.masses, 50.0)
    print(f"numpy {np.__version__}; paper_running (frequency-dependent PU layer), best of {repeat}")
    print(f"{'speeds':>8} {'method':<34} {'points/s':>11} {'speed-up':>9}")
    for n in (200, 2000, 20000):
        speeds = np.linspace(0, 150, n)
        t_loop, _, ref = best_of(
            lambda speeds=speeds: per_speed_loop(system, spec, U, speeds), 1 if n > 2000 else repeat
        )
        t_b, _, got = best_of(lambda speeds=speeds: batched(system, spec, U, speeds), repeat)
        t_full, _, _ = best_of(
            lambda speeds=speeds: unbalance_response(system, spec, speeds, (2900 / 60, 3000 / 60)), repeat
        )
        err = np.max(np.abs(got - ref) / np.maximum(np.abs(ref), 1e-30))
        print(f"{n:>8} {'per-speed Python loop':<34} {n / t_loop:>11.4g} {1.0:>8.1f}x")
        print(f"{n:>8} {'batched kernel':<34} {n / t_b:>11.4g} {t_loop / t_b:>8.1f}x")
        print(f"{n:>8} {'rbh unbalance (+ criticals, AF)':<34} {n / t_full:>11.4g} {t_loop / t_full:>8.1f}x")
        print(f"{n:>8} max relative difference batched vs loop: {err:.2e}")
    cons = [parse_constraint(c) for c in ("margin>=0.2", "strain<=0.15", "static_deflection<=1 mm")]
    cons_t = cons + [parse_constraint("temperature<=80 degC")]
    var = [parse_vary("support.thickness=1 mm:10 mm")]
    op = (2900 / 60, 3000 / 60)
    print(f"\n{'designs':>8} {'design run':<46} {'designs/s':>10} {'total s':>8} {'CPU s':>7}")
    for grid, refine, c, label in (
        (2000, 0, cons, "grid only"),
        (10000 if not args.quick else 3000, 0, cons, "grid only"),
        (2000, 0, cons_t, "grid, with the temperature fixed point"),
        (41, 12, cons, "41-point grid + 12 refinement rounds"),
    ):
        cpu = time.process_time()
        t, _, res = best_of(
            lambda c=c, grid=grid, refine=refine: run_design(
                machine, op, var, c, ["foundation_force"], grid=grid, refine=refine, progress=False
            ),
            1,
        )
        cpu = time.process_time() - cpu
        n = res.cat_index.size
        print(f"{n:>8} {label:<46} {n / t:>10.4g} {t:>8.2f} {cpu:>7.2f}")
    # the designs the per-design path would cost: derive + rbh unbalance per thickness
    ts = np.linspace(1e-3, 1e-2, 20)
    speeds = np.linspace(0.02 * op[1], 2.5 * op[1], 300)

    def per_design():
        for t in ts:
            m = machine.derive({"support.thickness": float(t)})
            unbalance_response(m.system(), m.extras["unbalance"], speeds, op)

    cpu = time.process_time()
    t_pd, _, _ = best_of(per_design, 1)
    cpu = time.process_time() - cpu
    print(
        f"{ts.size:>8} {'per design: derive + rbh unbalance (baseline)':<46} {ts.size / t_pd:>10.4g} {t_pd:>8.2f} "
        f"{cpu:>7.2f}"
    )


if __name__ == "__main__":
    main()
