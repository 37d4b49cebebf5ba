"""Shared helpers of the ``--compiled`` runs of bench/frf.py and bench/sweep.py (rbh.analysis.compiled).

The numpy and compiled kernels are timed alternately in one process (RBH_COMPILED=0 / 1 around each run),
so that the load of the shared machine affects both alike; the JIT cost is measured in fresh processes.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager


@contextmanager
def path(mode: str):
    """RBH_COMPILED=mode inside the block."""
    old = os.environ.get("RBH_COMPILED")
    os.environ["RBH_COMPILED"] = mode
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("RBH_COMPILED", None)
        else:
            os.environ["RBH_COMPILED"] = old


def alternate(fn, repeat: int, rounds: int = 3):
    """Best CPU seconds of ``fn`` on the numpy path and on the compiled path, alternating: (t_numpy, t_fast)."""
    best = {"0": float("inf"), "1": float("inf")}
    for _ in range(rounds):
        for mode in ("0", "1"):
            with path(mode):
                fn()  # first call of this round (caches of the system are the same on both paths)
                for _ in range(repeat):
                    c0 = time.process_time()
                    fn()
                    best[mode] = min(best[mode], time.process_time() - c0)
    return max(best["0"], 1e-9), max(best["1"], 1e-9)


def jit_costs() -> dict:
    """Wall seconds, in fresh processes: ``import numba``; the kernels compiled (empty cache); loaded from cache."""
    src = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src")
    env = dict(os.environ, PYTHONPATH=src + os.pathsep + os.environ.get("PYTHONPATH", ""))

    def run(code, extra):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], env=dict(env, **extra), check=True)
        return time.perf_counter() - t0

    base = run("pass", {})
    rbh_base = run("import rbh.analysis.batch", {})  # rbh.analysis itself (numpy, scipy): paid on both paths
    out = {"python start-up": base, "import numba": run("import numba", {}) - base}
    with tempfile.TemporaryDirectory() as cache:
        code = "import rbh.analysis.batch, rbh.analysis._numba_kernels"
        out["import numba + compile the kernels (empty cache)"] = run(code, {"NUMBA_CACHE_DIR": cache}) - rbh_base
        out["import numba + load the cached kernels"] = run(code, {"NUMBA_CACHE_DIR": cache}) - rbh_base
    return out
