"""Progress of long work (sweeps, fits, continuation), on standard error.

Progress goes to stderr so that ``--json`` output on stdout stays clean.
Set ``RBH_PROGRESS=0`` (or pass ``enabled=False``) to silence it.

A counter never shows more than its total: steps beyond it (a caller that
counted its work wrong) are shown as ``n/n (100 %)`` and counted in
:attr:`Progress.overrun`; with ``RBH_PROGRESS_STRICT=1`` (the tests) they
raise instead, so that a wrong total is found rather than printed.
"""

from __future__ import annotations

import os
import sys
import time
from typing import Iterable, Iterator, TypeVar

__all__ = ["Progress", "progress"]

T = TypeVar("T")


def _enabled_default() -> bool:
    return os.environ.get("RBH_PROGRESS", "1") not in ("0", "false", "no")


def _strict() -> bool:
    return os.environ.get("RBH_PROGRESS_STRICT", "0") not in ("0", "false", "no", "")


class Progress:
    """A counter that prints ``label: k/n (pct) message`` lines at most every ``interval`` s."""

    def __init__(self, total: int | None, label: str, enabled: bool | None = None, interval: float = 0.5, stream=None):
        self.total = total
        self.label = label
        self.enabled = _enabled_default() if enabled is None else enabled
        self.interval = interval
        self.stream = stream if stream is not None else sys.stderr
        self.count = 0
        #: steps reported beyond ``total`` (shown as the total; a wrong total in the caller)
        self.overrun = 0
        self._last = -float("inf")
        self._t0 = time.perf_counter()

    def update(self, step: int = 1, message: str = "", force: bool = False) -> None:
        """Count ``step`` more done; print a line if ``interval`` s have passed (or ``force``, or at the total)."""
        before = self.count
        self.count += step
        if self.total is not None and self.count > self.total:
            self.overrun += self.count - max(before, self.total)
            self.count = self.total
            if _strict():
                raise RuntimeError(f"progress {self.label!r} counted {self.total + self.overrun} of {self.total} steps")
            if before >= self.total:
                return  # the total was already shown
        now = time.perf_counter()
        if not self.enabled or (not force and now - self._last < self.interval and self.count != self.total):
            return
        self._last = now
        if self.total:
            head = f"{self.label}: {self.count}/{self.total} ({100 * self.count / self.total:.0f} %)"
        else:
            head = f"{self.label}: {self.count}"
        tail = f" {message}" if message else ""
        print(f"{head}{tail} [{now - self._t0:.1f} s]", file=self.stream, flush=True)

    def done(self, message: str = "done") -> None:
        if self.enabled:
            print(f"{self.label}: {message} [{time.perf_counter() - self._t0:.1f} s]", file=self.stream, flush=True)


def progress(items: Iterable[T], label: str, total: int | None = None, enabled: bool | None = None) -> Iterator[T]:
    """Iterate over ``items`` reporting progress on stderr."""
    items = list(items) if total is None and not hasattr(items, "__len__") else items
    total = total if total is not None else len(items)  # type: ignore[arg-type]
    bar = Progress(total, label, enabled)
    for item in items:
        yield item
        bar.update(message=str(item) if isinstance(item, str) else "")
