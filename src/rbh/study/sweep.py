"""Sweeps: one machine description, many variants, evaluated as stacked arrays.

:func:`sweep` varies dotted config keys (``"support.thickness"``,
``"support.E"`` ...) over a grid or over paired samples and evaluates the
variants' stacked M, C, K (N, n, n) with the batched kernel
:mod:`rbh.analysis.batch`: modes, FRF peaks of chosen DOF pairs, static
deflection and the layers' strain checks, the unbalance response over speed
(:mod:`rbh.study.unbalance`).  The arrays keep the design axis
first; :func:`to_dataset` wraps them as an :class:`xarray.Dataset` at the
edge, with one dimension per varied key (grid) or one ``design`` dimension
(paired), and units in the attributes.

The pieces, one module each:

* :mod:`rbh.study.values` — the values of a varied key (ranges, lists, units);
* :mod:`rbh.study.plan` — :class:`SweepPlan`, everything validated before any work;
* :mod:`rbh.study.variants` — variants built over arrays of designs (component
  laws over arrays, one range check per field) where the keys allow it;
* :mod:`rbh.study.chunk` — :func:`evaluate_chunk`, one chunk of designs (the
  others built one at a time from the configuration, exactly as
  ``rbh.load_machine(...).derive(overrides)`` does);
* :mod:`rbh.study.unbalance` — the ``unbalance`` output (synchronous response at given speeds);
* :mod:`rbh.study.dataset` — the xarray wrapping and atomic writing;
* this module — chunking, the serial or dask run, :func:`sweep`.

Work is done in chunks of designs: the serial run loops over them, a dask
cluster maps the same function over them (:mod:`rbh.study.cluster`).
Designs built one at a time go in batches of about :data:`BATCH_SECONDS`
(small chunks on a cluster), so that progress moves; the warnings of all
chunks are shown once at the end, per kind, with their count.  A
chunk receives only plain data: the raw config dict, its source and base
directory, and the list of overrides.

Frequency-dependent or hysteretic models (material laws K(omega), tables,
bushings; a complex constant K) have no constant real state matrix: their
modes come from the batched per-mode iteration, their FRFs from the
one-design analyses, design by design.  This is exact and slower; see
docs/scale.md.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import InputError
from .chunk import evaluate_chunk
from .dataset import to_dataset, write_dataset
from .plan import MAX_FRF_BYTES, MAX_RESULT_BYTES, OUTPUTS, Description, SweepPlan, plan
from .values import _quantity, _si, parse_values

__all__ = [
    "Description",
    "OUTPUTS",
    "SweepPlan",
    "evaluate_chunk",
    "parse_values",
    "plan",
    "sweep",
    "to_dataset",
    "write_dataset",
]

# re-exported names of the modules this one was split into (rbh.study.uncertainty and others import them here)
_REEXPORTED = (MAX_FRF_BYTES, MAX_RESULT_BYTES, _quantity, _si)

#: Default number of designs per chunk (memory per chunk: see docs/scale.md).
CHUNK = 2000

#: Largest working memory (bytes) of one chunk's frequency arrays; longer grids get fewer designs per chunk.
CHUNK_BYTES = 256 * 2**20

#: Designs built one at a time (:func:`rbh.study.chunk.why_design_by_design`) are evaluated in batches of about
#: this many seconds, so that progress is shown every few seconds: the first batch has :data:`FIRST_BATCH`
#: designs, the next ones are sized from the rate measured so far.  On a cluster their chunks have at most
#: :data:`SLOW_CHUNK` designs.
BATCH_SECONDS = 1.0
FIRST_BATCH = 4
SLOW_CHUNK = 64


def chunk_bytes_per_design(p: SweepPlan) -> int:
    """Estimated working memory of one design in a chunk, bytes (before anything is allocated).

    Per DOF pair and frequency point: |H|^2 or H (8 or 16 bytes), the peak
    search's comparisons (3 bytes) and one more temporary of the grid (8);
    the full FRF output (16 per point and pair) lives in the result.  The
    ``unbalance`` output adds per speed its complex response and force (2 x 16
    per DOF) and the stored amplitudes, orbits and forces.
    """
    nf, npair = p.f_hz.size, max(1, len(p.pairs))
    extra = 0
    if "unbalance" in p.outputs:
        from .unbalance import bytes_per_design

        extra = bytes_per_design(p)  # per speed: Q, F, amplitudes, orbits, forces (the stacked D is bounded apart)
    if not ({"peaks", "frf"} & set(p.outputs)):
        return 64 * p.n_dofs**2 + extra
    per_point = (16 if "frf" in p.outputs else 8) + 3 + 8
    return nf * npair * per_point + extra


def chunks(p: SweepPlan, chunk_size: int = CHUNK) -> list[tuple[int, int]]:
    """(start, stop) of the chunks: at most ``chunk_size`` designs, and at most :data:`CHUNK_BYTES` of work each."""
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise InputError("chunk_size", chunk_size, "an integer >= 1")
    size = int(max(1, min(chunk_size, CHUNK_BYTES // chunk_bytes_per_design(p))))
    return [(a, min(p.size, a + size)) for a in range(0, p.size, size)]


def merge(p: SweepPlan, parts: Sequence[dict]) -> dict[str, np.ndarray]:
    """Concatenate chunk results along the design axis."""
    if len(parts) == 1:
        return dict(parts[0])
    return {k: np.concatenate([part[k] for part in parts], axis=0) for k in parts[0]}


def sweep(
    machine_or_config,
    vary: Mapping[str, Any],
    outputs: Sequence[str] = ("modes", "peaks", "static"),
    mode: str = "grid",
    pairs: Sequence[tuple[str, str]] | None = None,
    f_hz=None,
    overrides=(),
    chunk_size: int = CHUNK,
    client=None,
    progress: bool | None = None,
    speeds_hz=None,
    operating=None,
):
    """Evaluate many variants of a machine; results as an :class:`xarray.Dataset`.

    Parameters
    ----------
    machine_or_config : Machine, str, Path or dict
        The base machine (a Machine, a config file or example name, or a raw config dict).
    vary : dict
        Dotted config key -> values (see :func:`parse_values`), e.g.
        ``{"support.thickness": "1 mm:10 mm:100", "support.E": ["50 MPa", "60 MPa"]}``.
    outputs : sequence of str
        Some of :data:`OUTPUTS`: ``modes`` (f_n, f_d, zeta per mode),
        ``peaks`` (refined receptance peaks per DOF pair), ``static``
        (deflection per DOF, deflection and strain checks per link),
        ``frf`` (the full complex receptance per pair; memory-bounded),
        ``unbalance`` (the response to the config's ``[unbalance]`` at
        ``speeds_hz``: amplitude per DOF, orbits, forces, worst orbit, critical speeds).
    mode : {"grid", "paired"}
        ``grid``: every combination (one dimension per key); ``paired``:
        the k-th values of all keys form design k (one ``design`` dimension).
    pairs : sequence of (output, input), optional
        DOF pairs of the FRF (default: the config's ``[frf]`` output, input).
    f_hz : array_like, optional
        FRF frequencies (default: the config's ``[frf]`` grid).
    overrides : dotted key -> value, optional
        Applied to the base before the sweep (as ``--set``).
    chunk_size : int
        Designs per chunk (memory per chunk grows with it; see docs/scale.md).
    client : dask.distributed.Client, optional
        Map the chunks over this cluster instead of running them here.
    progress : bool, optional
        Progress lines on stderr (default: on unless ``RBH_PROGRESS=0``).
    speeds_hz : array_like, optional
        Shaft speeds of the ``unbalance`` output, rev/s (at least 3, increasing, >= 0).
    operating : (float, float), optional
        Operating band (min, max), rev/s, of the ``unbalance`` output: the service speed of a
        grade, and the separation margins of the critical speeds (as ``rbh unbalance --operating``).

    Returns
    -------
    xarray.Dataset
    """
    p = plan(machine_or_config, vary, outputs, mode, pairs, f_hz, overrides, speeds_hz, operating)
    return to_dataset(p, run(p, chunk_size, client, progress))


def batch_size(done: int, seconds: float, target: float = BATCH_SECONDS, cap: int = CHUNK) -> int:
    """Designs in the next batch of a design-by-design sweep: ``done`` designs took ``seconds``; about ``target`` s."""
    if done <= 0:
        return max(1, min(cap, FIRST_BATCH))
    rate = done / max(seconds, 1e-9)
    return int(max(1, min(cap, rate * target)))


def _batches(a: int, b: int):
    """(start, stop) of batches covering designs a..b-1, each sized from the time the ones before took."""
    import time

    start, done, seconds = a, 0, 0.0
    while start < b:
        stop = min(b, start + batch_size(done, seconds, cap=b - a))
        t0 = time.perf_counter()
        yield start, stop
        seconds += time.perf_counter() - t0
        done += stop - start
        start = stop


def run(p: SweepPlan, chunk_size: int = CHUNK, client=None, progress: bool | None = None, label: str = "sweep") -> dict:
    """Evaluate every chunk of a plan (here, or on a dask client) and merge them in order.

    Designs built one at a time go in small batches (progress every :data:`BATCH_SECONDS` or so); the
    warnings of all chunks are shown once at the end, per kind, with their count over the whole sweep.
    """
    from ..progress import Progress
    from .chunk import WarningTally, evaluate_chunk_tallied, why_design_by_design

    parts_idx = chunks(p, chunk_size)
    one_by_one = why_design_by_design(p) is not None
    bar = Progress(p.size, label, progress)
    tally = WarningTally()
    if client is None:
        from .chunk import allocate

        # serial: the chunks write into the whole result (no copy of every chunk at the end); the static
        # checks, whose keys only the first chunk knows, are concatenated
        whole = allocate(p, p.size)
        parts = []
        from ..plausibility import derived_inputs

        # the varied keys' numbers are rbh's here; the user's bare ones were noted by the plan's first variant
        with derived_inputs(p.keys):
            for a, b in parts_idx:
                for a2, b2 in _batches(a, b) if one_by_one else [(a, b)]:
                    parts.append(evaluate_chunk(p, a2, b2, into=whole, tally=tally))
                    bar.update(b2 - a2, "designs")
        from .variants import forget

        forget()
        rest = merge(p, [{k: v for k, v in part.items() if k not in whole} for part in parts])
        result = {**whole, **rest}
    else:
        from .cluster import map_chunks

        if one_by_one:  # each task a few seconds, so that progress moves
            parts_idx = [(c, min(b, c + SLOW_CHUNK)) for a, b in parts_idx for c in range(a, b, SLOW_CHUNK)]
        done = map_chunks(client, evaluate_chunk_tallied, p, parts_idx, bar)
        for _, part_tally in done:
            tally.merge(part_tally)
        result = merge(p, [part for part, _ in done])
    bar.done(f"{p.size} designs")
    tally.emit(p.size)
    return result
