"""Running sweeps and samplings on dask.distributed: chunks of designs, not designs.

The serial run and the cluster run call the same chunk function
(:func:`rbh.study.sweep.evaluate_chunk`) with the same plain arguments (the
raw config dict, overrides and settings; no closures), so their results are
identical.  A :class:`dask.distributed.LocalCluster` on 127.0.0.1 is started
for ``workers=N``; ``scheduler="tcp://host:8786"`` connects to a cluster the
user already runs (its workers need rbh installed, and files the config
names must be readable there; see docs/scale.md).
"""

from __future__ import annotations

import contextlib
from typing import Callable, Iterator, Sequence

from ..errors import InputError

__all__ = ["client_for", "map_chunks"]


@contextlib.contextmanager
def client_for(workers: int | None = None, scheduler: str | None = None, timeout: str = "20s") -> Iterator:
    """A dask client: a new LocalCluster of ``workers`` processes, or one connected to ``scheduler``.

    Yields None when neither is given (run here, serially).  ``timeout`` bounds the
    wait for ``scheduler`` (dask retries a refused connection until then).
    """
    if workers is not None and scheduler is not None:
        raise InputError("workers", workers, "either `workers` or `scheduler`, not both")
    if workers is None and scheduler is None:
        yield None
        return
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - the [sweep] extra installs it
        raise InputError("workers", workers, "dask[distributed] installed (pip install 'rbh[sweep]')") from None
    if scheduler is not None:
        if not isinstance(scheduler, str) or "://" not in scheduler:
            raise InputError("scheduler", scheduler, "an address such as tcp://127.0.0.1:8786")
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            raise InputError("scheduler", scheduler, f"a reachable dask scheduler ({exc})") from None
        try:
            yield client
        finally:
            client.close()
        return
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError("workers", workers, "an integer >= 1")
    # one thread per worker: the chunk's numerics already use BLAS, and the GIL would serialise the rest
    with (
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            # the scheduler binds a free port itself: a port chosen here and released could be taken first
            scheduler_port=0,
            dashboard_address=None,
            # and so does its HTTP server (health routes, no dashboard), which would otherwise try 8787 and
            # warn "Port 8787 is already in use" whenever another cluster runs here
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
            silence_logs=40,
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def map_chunks(client, function: Callable, plan, parts: Sequence[tuple[int, int]], bar=None) -> list:
    """``function(plan, start, stop)`` for every chunk on the cluster; results in chunk order.

    The plan is sent to the workers once (scattered); progress is counted
    as chunks finish.
    """
    from dask.distributed import as_completed

    shared = client.scatter(plan, broadcast=True)
    futures = [client.submit(function, shared, a, b, pure=False) for a, b in parts]
    index = {f.key: j for j, f in enumerate(futures)}
    results: list = [None] * len(futures)
    try:
        for fut in as_completed(futures):
            j = index[fut.key]
            results[j] = fut.result()  # re-raises a worker's InputError here, as the serial run would
            if bar is not None:
                a, b = parts[j]
                bar.update(b - a, "designs")
    finally:
        for f in futures:
            f.cancel()
    return results
