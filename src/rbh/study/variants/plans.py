"""The array builder of a sweep plan, kept for the plan's chunks, and the varied values of a range of its designs."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .builder import ArrayBuilder

__all__ = ["builder_for", "design_values", "forget"]


#: The last plan and its builder: the chunks of one serial sweep share the base's validation (a plan is immutable).
_LAST: list = [None, None]


def forget() -> None:
    """Drop the cached builder of the last plan (a large sweep's override lists are not kept alive)."""
    _LAST[:] = [None, None]


def builder_for(plan) -> "ArrayBuilder | None":
    """The array builder of a sweep plan, or None when its varied keys are not all vectorised."""
    if _LAST[0] is plan:
        return _LAST[1]
    builder = _builder_for(plan)
    _LAST[:] = [plan, builder]
    return builder


def _builder_for(plan) -> "ArrayBuilder | None":
    from ...config import machine_and_system

    d = plan.description
    base_dir = None if d.base_dir is None else Path(d.base_dir)
    machine, system = d.machine_and_system()
    if ArrayBuilder.reason(machine, plan.keys) is not None:
        return None

    def rebuild(overrides):
        return machine_and_system(d.raw, overrides, d.source, base_dir)

    return ArrayBuilder(machine, system, plan.keys, rebuild)


def design_values(plan, start: int, stop: int) -> dict[str, np.ndarray]:
    """SI values (stop - start,) of every varied key for designs start..stop-1 (row-major grid)."""
    idx = np.arange(start, stop)
    if plan.mode == "grid":
        sub = np.unravel_index(idx, plan.shape)
        return {k: np.asarray(c, dtype=float)[s] for k, c, s in zip(plan.keys, plan.coords, sub, strict=True)}
    return {k: np.asarray(c, dtype=float)[idx] for k, c in zip(plan.keys, plan.coords, strict=True)}
