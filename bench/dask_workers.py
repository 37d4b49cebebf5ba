"""Benchmark: one end-to-end sweep serial in-process and on dask LocalClusters of 1 and 2 workers.

The same :func:`rbh.study.sweep.sweep` (paper model, ``support.thickness``
over ``--variants`` values, modes + FRF peaks, the same chunks) runs here,
then on a :class:`dask.distributed.LocalCluster` of 1 and of 2 worker
processes (one thread each, as ``rbh sweep --workers N`` starts them), in
alternating rounds so that the three see the same load; the best round of
each is reported as variants per second, with its ratio to the serial run.
The clusters are started (and their workers warmed by a small sweep) before
any timing: the figures are the steady throughput, not the start-up.  The
cluster results are checked against the serial ones.

Load average is printed before and after: on a machine shared with other
work the ratios are the figures to read, and even they move with the load.

    PYTHONPATH=src python bench/dask_workers.py [--variants 16000] [--chunk 1000] [--rounds 2]

About 30-60 s with the defaults on 2 cores.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: threads only add overhead
os.environ.setdefault("OMP_NUM_THREADS", "1")  # (the workers inherit both)
os.environ.setdefault("RBH_PROGRESS", "0")

import numpy as np  # noqa: E402


def _load() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.1f} (1 min), {five:.1f} (5 min) on {os.cpu_count()} cores"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--variants", type=int, default=16_000, help="designs of the sweep (default 16000)")
    ap.add_argument("--chunk", type=int, default=1_000, help="designs per chunk, the same for every run")
    ap.add_argument("--rounds", type=int, default=2, help="alternating rounds; the best of each is reported")
    ap.add_argument("--workers", default="1,2", help="cluster sizes, comma-separated (default 1,2)")
    args = ap.parse_args(argv)
    sizes = [int(w) for w in args.workers.split(",") if w.strip()]
    if args.variants < 1 or args.chunk < 1 or args.rounds < 1 or not sizes or min(sizes) < 1:
        ap.error("--variants, --chunk, --rounds and every --workers size must be >= 1")

    import rbh
    from rbh.study.cluster import client_for
    from rbh.study.sweep import sweep

    base = rbh.load_machine("paper")
    vary = {"support.thickness": np.linspace(2e-3, 4e-3, args.variants)}  # strain within the allowable
    outputs = ["modes", "peaks"]
    n_chunks = -(-args.variants // args.chunk)
    print(
        f"paper model, sweep() end to end: {args.variants} variants of support.thickness, modes + FRF peaks, "
        f"{n_chunks} chunks of {args.chunk}; numpy {np.__version__}, "
        f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}; LocalCluster threads_per_worker=1"
    )
    print(f"before: {_load()}")

    def run(client):
        return sweep(base, vary, outputs=outputs, chunk_size=args.chunk, client=client, progress=False)

    warm = {"support.thickness": [2e-3, 3e-3]}
    sweep(base, warm, outputs=outputs, progress=False)  # imports and first calls, here
    with contextlib.ExitStack() as stack:
        # every cluster up (and its workers warmed) before any timing; closed together at the end
        clients = {n: stack.enter_context(client_for(workers=n)) for n in sizes}
        for client in clients.values():
            sweep(base, warm, outputs=outputs, client=client, progress=False)  # and in every worker
        names = ["serial"] + [f"{n} worker{'s' if n > 1 else ''}" for n in sizes]
        runners = [None] + [clients[n] for n in sizes]
        best = dict.fromkeys(names, float("inf"))
        reference = None
        for _ in range(args.rounds):
            for name, client in zip(names, runners, strict=True):
                t0 = time.perf_counter()
                ds = run(client)
                best[name] = min(best[name], time.perf_counter() - t0)
                if reference is None:
                    reference = ds
                else:
                    _check_same(ds, reference, name)
    print(f"after:  {_load()}")
    serial = best["serial"]
    print(f"{'run':<12} {'time s':>8} {'variants/s':>11} {'vs serial':>10}")
    for name in names:
        t = best[name]
        print(f"{name:<12} {t:>8.2f} {args.variants / t:>11.0f} {serial / t:>9.2f}x")
    if len(sizes) > 1:
        one, two = (best[names[1 + sizes.index(n)]] for n in (sizes[0], sizes[-1]))
        print(f"{sizes[-1]} workers vs {sizes[0]}: {one / two:.2f}x")
    return 0


def _check_same(ds, ref, name: str) -> None:
    """A cluster run gives the serial numbers (the same chunk function on the same plain arguments)."""
    for var in ("f_n_hz", "peak_amplitude_m_per_n"):
        a, b = np.asarray(ds[var].values, float), np.asarray(ref[var].values, float)
        if not (np.array_equal(np.isnan(a), np.isnan(b)) and np.allclose(a, b, rtol=1e-12, atol=0, equal_nan=True)):
            raise SystemExit(f"{name}: {var} differs from the serial run")


if __name__ == "__main__":
    sys.exit(main())
