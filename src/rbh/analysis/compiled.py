"""Optional compiled (numba) kernels for the FRF sums, and when to use them (issue 12).

The numpy kernels of :mod:`rbh.analysis.modal_expansion` and
:mod:`rbh.analysis.batch` spend most of their time making and reading
temporary arrays; the same arithmetic as one loop over the frequencies runs
several times faster.  numba is an optional extra (``pip install rbh[fast]``):
without it, or with ``RBH_COMPILED=0``, everything runs on the numpy path and
gives the same answers (tests/test_compiled.py compares the two to 1e-12).

numba is never imported by ``import rbh`` or a small one-design command: its
import and the loading of the cached machine code cost one to two
seconds, more than the numpy kernel needs for ~1e8 points.
:func:`kernels` hands out the compiled kernels only

* when ``RBH_COMPILED=1`` (always, if numba is installed),
* or when the work (frequency points x pole rows x designs) reaches
  :data:`THRESHOLD`.

The choice depends on the evaluation alone, never on what else the process
did before (e.g. imported numba): the two paths agree to round-off, not bit
for bit, and the same command must write the same bytes whatever ran before
it in the process.

The kernels are compiled ahead of their first call (explicit signatures)
with ``cache=True``: numba keeps the machine code beside this file, or in a
user cache directory when the install location is read-only.  Should
compiling or caching fail anyway, a warning says so once and the numpy path
is used from then on.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import warnings

from ..errors import NumericalWarning

__all__ = ["THRESHOLD", "available", "kernels", "law_kernels", "load_error"]

#: Work (points x pole rows x designs) from which importing numba pays for itself in a process that has
#: not imported it yet: ~2 s of import and cache loading on the loaded 2-core machine against a saving of
#: ~2e-9 s per unit of work (a one-pair FRF of the paper model is 8 units per point; docs/benchmarks.md,
#: ## frf, ### compiled kernels).
THRESHOLD = 1_000_000_000

_STATE: dict = {}

# os.environ.get costs ~3 us when the variable is unset (a KeyError raised and caught inside the Mapping),
# as much as a quarter of a warm 2 000-point FRF; CPython's os.environ keeps the environment in a plain
# dict (``_data``, encoded keys and values) that is read here directly, so that a change of RBH_COMPILED
# at run time (tests, benchmarks) still takes effect at the next call.
_ENV = getattr(os.environ, "_data", None)
_KEY = os.environ.encodekey("RBH_COMPILED") if _ENV is not None and hasattr(os.environ, "encodekey") else None


def _mode() -> str:
    """RBH_COMPILED, stripped ('' when unset)."""
    if _KEY is None:
        return os.environ.get("RBH_COMPILED", "").strip()
    raw = _ENV.get(_KEY)
    return "" if raw is None else os.environ.decodevalue(raw).strip()


def available() -> bool:
    """numba can be imported here and ``RBH_COMPILED`` is not ``0`` (numba itself is not imported)."""
    if _mode() == "0":
        return False
    if "error" in _STATE:
        return False
    return "numba" in sys.modules or importlib.util.find_spec("numba") is not None


def load_error() -> str | None:
    """Why the compiled kernels could not be loaded in this process (None: they could, or were not tried)."""
    return _STATE.get("error")


def kernels(work: float):
    """The compiled kernel module for ``work`` (points x pole rows x designs), or None for the numpy path.

    Parameters
    ----------
    work : float
        Size of the evaluation about to be made; below :data:`THRESHOLD` the
        compiled kernels are used only with ``RBH_COMPILED=1``.
    """
    mode = _mode()
    if mode == "0":
        return None
    if "error" in _STATE or (mode != "1" and work < THRESHOLD):
        return None
    found = _STATE.get("module")
    if found is not None:  # loaded: the common case, before the (slower) look for numba
        return found
    if importlib.util.find_spec("numba") is None:
        return None
    return _load("module", "_numba_kernels", "kernels", "the numpy kernels")


def law_kernels(work: float):
    """The compiled kernel of a layer's law with the 2x2 solve (:mod:`rbh.analysis._numba_laws`), or None.

    The same rule as :func:`kernels` (``RBH_COMPILED``, :data:`THRESHOLD`; a
    failure to compile or cache warns once and gives the numpy path).
    """
    if kernels(work) is None:
        return None
    return _load("laws", "_numba_laws", "law kernel", "the numpy path")


def _load(key: str, module: str, what: str, instead: str):
    """The compiled module ``module`` of this package, imported once; None (said once) if it cannot be.

    Any failure to compile or cache sets the error that turns every compiled path off in this process.
    """
    found = _STATE.get(key)
    if found is not None:
        return found
    try:
        found = importlib.import_module(f"{__package__}.{module}")
    except Exception as exc:  # noqa: BLE001 - any failure to compile or cache: say so, use numpy
        _STATE["error"] = f"{type(exc).__name__}: {exc}"
        warnings.warn(
            f"the compiled (numba) {what} could not be loaded ({_STATE['error']}); using {instead}",
            NumericalWarning,
            stacklevel=3,  # the caller of kernels() / law_kernels()
        )
        return None
    _STATE[key] = found
    return found
