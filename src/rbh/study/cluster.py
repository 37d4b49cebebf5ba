"""Running sweeps and samplings on dask.distributed: chunks of designs, not designs.

The serial run and the cluster run call the same chunk function
(:func:`rbh.study.sweep.evaluate_chunk`) with the same plain arguments (the
raw config dict, overrides and settings; no closures), so their results are
identical.  A :class:`dask.distributed.LocalCluster` on 127.0.0.1 is started
for ``workers=N``; ``scheduler="tcp://host:8786"`` connects to a cluster the
user already runs, and ``scheduler_file="scheduler.json"`` to one whose
scheduler wrote its address there (``dask scheduler --scheduler-file``, as
batch-queue set-ups do).  Its workers need rbh installed, and files the
config names must be readable there; see docs/scale.md.
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path
from typing import Callable, Iterator, Sequence

from ..errors import InputError

__all__ = ["client_for", "map_chunks", "scheduler_address"]


def scheduler_address(scheduler_file) -> str:
    """The address a dask scheduler wrote to its scheduler file (JSON with an ``address``).

    Raises
    ------
    InputError
        The file cannot be read, is not JSON, or names no address.
    """
    expected = "a dask scheduler file (JSON with the address the scheduler bound)"
    path = Path(scheduler_file)
    try:
        if path.stat().st_size > 1 << 20:  # a scheduler file is a few hundred bytes
            raise InputError("scheduler_file", str(path), f"{expected}, not a file of {path.stat().st_size} bytes")
        found = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError("scheduler_file", str(path), f"{expected} ({exc.strerror or exc})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError("scheduler_file", str(path), f"{expected}; it is not JSON ({exc})") from None
    address = found.get("address") if isinstance(found, dict) else None
    if not isinstance(address, str) or "://" not in address:
        raise InputError("scheduler_file", str(path), f"{expected} with an address such as tcp://host:8786")
    return address


@contextlib.contextmanager
def client_for(
    workers: int | None = None, scheduler: str | None = None, timeout: str = "20s", scheduler_file=None
) -> Iterator:
    """A dask client: a new LocalCluster of ``workers`` processes, or one connected to a running scheduler.

    Parameters
    ----------
    workers : int, optional
        Worker processes of a LocalCluster started on 127.0.0.1.
    scheduler : str, optional
        Address of a running scheduler, e.g. ``tcp://host:8786``.
    timeout : str
        Bound of the wait for a running scheduler (dask retries a refused
        connection until then).
    scheduler_file : str or Path, optional
        The scheduler file of a running scheduler (its address is read there).

    Yields None when none is given (run here, serially).
    """
    asked = {"workers": workers, "scheduler": scheduler, "scheduler_file": scheduler_file}
    given = [(name, v) for name, v in asked.items() if v is not None]
    if len(given) > 1:
        raise InputError(*given[0], f"one of `workers`, `scheduler` and `scheduler_file`, not {len(given)}")
    if not given:
        yield None
        return
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - the [sweep] extra installs it
        raise InputError(*given[0], "dask[distributed] installed (pip install 'rbh[sweep]')") from None
    if scheduler_file is not None:
        scheduler = scheduler_address(scheduler_file)
        field, value = "scheduler_file", str(scheduler_file)
    else:
        field, value = "scheduler", scheduler
    if scheduler is not None:
        if not isinstance(scheduler, str) or "://" not in scheduler:
            raise InputError("scheduler", scheduler, "an address such as tcp://127.0.0.1:8786")
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            raise InputError(field, value, f"a reachable dask scheduler at {scheduler} ({exc})") from None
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
