"""Strict reading of one TOML table: typed fields, units, unknown-key errors.

Each component reads its own section through a :class:`Fields` view, which
records which keys were read; :meth:`Fields.finish` then refuses any key
that nobody read (a typo), naming it and the keys that are accepted.

The reads are also the schema: inside :func:`recording` every typed read
(key, kind, dimension, default, bounds, options) is reported to a
recorder, which is how ``docs/config.md`` is generated from the code that
validates (``docs/generate_config.py``), and inside :func:`collecting` the
quantities read are collected with their SI values (for the bare-number
notes and the plausibility warnings of :mod:`rbh.plausibility`).
"""

from __future__ import annotations

import contextlib
import difflib
import math
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from .errors import MISSING, InputError
from .units import _EXAMPLES, parse_quantity

#: how the schema names the entries of a table keyed by configuration keys (rbh.schema.CONFIG_KEY)
CONFIG_KEY = '"<config key>"'

__all__ = ["Fields", "MISSING", "closest", "collecting", "probing", "recording", "uncollected", "unknown_key_error"]

_recorders: list = []  # callables(entry dict) active inside recording()
_collectors: list = []  # dicts field -> (given value, SI value, dimension) active inside collecting()
_probes: list = []  # sets of (table path, key) asked for with ``in`` (accepted_keys: keys read only if present)


@contextlib.contextmanager
def recording(callback):
    """Report every typed read of a :class:`Fields` to ``callback(entry)`` while active.

    ``entry`` is a dict with ``path`` (the table's dotted name), ``key``, ``kind`` (``quantity``,
    ``number``, ``choice``, ``string``, ``boolean``, ``quantity_list``, ``table``, ``file``, ``raw``),
    ``default`` (:data:`MISSING` when required) and, as applicable, ``dimension``, ``options``,
    ``low``/``high`` (with ``low_open``/``high_open``), ``integer``, ``positive``/``nonnegative``
    and ``given`` (the value in the configuration, if any).
    """
    _recorders.append(callback)
    try:
        yield callback
    finally:
        _recorders.remove(callback)


@contextlib.contextmanager
def collecting():
    """Collect ``{field: (given value, SI value, dimension)}`` of every quantity read while active."""
    seen: dict = {}
    _collectors.append(seen)
    try:
        yield seen
    finally:
        _collectors.remove(seen)


class Fields:
    """A read-tracking view of one table of the configuration.

    Parameters
    ----------
    table : dict
        The raw TOML table.
    path : str
        Its dotted name, e.g. ``"support"`` (``""`` for the top level).
    """

    def __init__(self, table: dict, path: str = "", base_dir: "Path | None" = None, accepted=None):
        if not isinstance(table, dict):
            raise InputError(path or "config", table, "a table")
        self.table = table
        self.path = path
        #: ``accepted(path) -> set of keys | None``: every key some reader accepts in the table at ``path``,
        #: consulted when a required key is absent (None: no such knowledge, the absence alone is reported)
        self.accepted = accepted
        #: directory that relative file names in this table are resolved against
        self.base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
        self._read: set[str] = set()
        self._known: set[str] = set()

    def name(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def _note(self, key: str, kind: str, default: Any, **info) -> None:
        if _recorders:
            entry = {"path": self.path, "key": key, "kind": kind, "default": default, **info}
            if key in self.table:
                entry["given"] = self.table[key]
            for callback in list(_recorders):
                callback(entry)

    def declare(self, key: str, kind: str, default: Any = None, **info) -> None:
        """Describe a key that is read in a way the typed methods do not show (for ``docs/config.md`` only).

        ``info`` as for :func:`recording` (``dimension``, ``positive`` …), plus ``note``: a short
        text on how the key combines with others.  Nothing is read or checked.
        """
        self._note(key, kind, default, **info)

    def __contains__(self, key: str) -> bool:
        self._known.add(key)
        for probed in _probes:
            probed.add((self.path, key))
        return key in self.table

    def raw(self, key: str, default: Any = MISSING, *, _kind: str = "raw", **_info) -> Any:
        """The raw value of ``key`` (marks it read)."""
        self._note(key, _kind, default, **_info)
        self._known.add(key)
        if key in self.table:
            self._read.add(key)
            return self.table[key]
        if default is MISSING:
            raise self.missing(key, _required(self.name(key), _kind, _info))
        return default

    def missing(self, key: str, expected: str) -> InputError:
        """The error for a required ``key`` that is absent (``field: missing, expected ...``); raises instead
        the error for a key of the table that no reader accepts, when there is one (most likely the typo that
        made ``key`` absent)."""
        self._refuse_unknown_before_missing(key)
        return InputError(self.name(key), MISSING, expected)

    def _refuse_unknown_before_missing(self, key: str) -> None:
        """A required ``key`` is absent: if the table holds a key that no reader of this table accepts
        (a typo of ``key``, most likely), that is the error to report, not the absence it causes."""
        unread = [k for k in self.table if k not in self._read and k not in self._known]
        if not unread or self.accepted is None:
            return
        accepted = self.accepted(self.path)
        if accepted is None:  # a table the schema does not cover: only the absence is certain
            return
        unknown = [k for k in unread if not _accepted(k, accepted)]
        if not unknown:
            return
        near = difflib.get_close_matches(key, unknown, n=1, cutoff=0.6)
        bad = near[0] if near else unknown[0]
        raise unknown_key_error(
            self.name(bad),
            self.table[bad],
            sorted(k for k in accepted if k != CONFIG_KEY),
            f"{self.name(key)} is required and missing",
            label="keys read here under some type or model",
        )

    def quantity(self, key: str, dimension: str, default: Any = MISSING, *, positive=False, nonnegative=False) -> float:
        """A number or a string with units, converted to SI (a default is returned as given)."""
        self._known.add(key)
        info = dict(dimension=dimension, positive=positive, nonnegative=nonnegative)
        if key not in self.table and default is not MISSING:
            self._note(key, "quantity", default, **info)
            return default
        value = self.raw(key, default, _kind="quantity", **info)
        si = parse_quantity(value, self.name(key), dimension, positive=positive, nonnegative=nonnegative)
        for seen in _collectors:
            seen[self.name(key)] = (value, si, dimension)
        return si

    def speed(self, key: str, default: Any = MISSING, *, allow_zero: bool = False) -> float:
        """A shaft speed in rev/s (:func:`rbh.units.parse_speed`: ``"1500 rpm"``, ``"25 Hz"``; a bare number is
        rev/s), collected like a quantity (the bare-number note, the plausible-speed warning)."""
        from .units import parse_speed

        value = self.raw(key, default)
        if key not in self.table:
            return value
        si = parse_speed(value, self.name(key), allow_zero=allow_zero)
        for seen in _collectors:
            seen[self.name(key)] = (value, si, "frequency")
        return si

    def number(
        self, key: str, default: Any = MISSING, *, low=None, high=None, low_open=False, high_open=False, integer=False
    ) -> float:
        """A plain number within optional bounds."""
        value = self.raw(
            key, default, _kind="number", low=low, high=high, low_open=low_open, high_open=high_open, integer=integer
        )
        if value is None:
            return value
        expected = "an integer" if integer else "a number"
        bounds = []
        if low is not None:
            bounds.append(f"{'>' if low_open else '>='} {low}")
        if high is not None:
            bounds.append(f"{'<' if high_open else '<='} {high}")
        if bounds:
            expected += " " + " and ".join(bounds)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            if isinstance(value, str):
                try:
                    value = float(value)
                except ValueError:
                    raise InputError(self.name(key), value, expected) from None
            else:
                raise InputError(self.name(key), value, expected)
        if not math.isfinite(value):
            raise InputError(self.name(key), value, expected)
        if integer and value != int(value):
            raise InputError(self.name(key), value, expected)
        if low is not None and (value < low or (low_open and value == low)):
            raise InputError(self.name(key), value, expected)
        if high is not None and (value > high or (high_open and value == high)):
            raise InputError(self.name(key), value, expected)
        return int(value) if integer else float(value)

    def choice(self, key: str, options: Iterable[str], default: Any = MISSING) -> str:
        options = list(options)
        value = self.raw(key, default, _kind="choice", options=options)
        if value not in options:
            raise InputError(self.name(key), value, "one of " + ", ".join(repr(o) for o in options))
        return value

    def string(self, key: str, default: Any = MISSING, *, _kind: str = "string") -> str:
        value = self.raw(key, default, _kind=_kind)
        if value is not None and not isinstance(value, str):
            raise InputError(self.name(key), value, "a string")
        return value

    def boolean(self, key: str, default: Any = MISSING) -> bool:
        value = self.raw(key, default, _kind="boolean")
        if not isinstance(value, bool):
            raise InputError(self.name(key), value, "true or false")
        return value

    def quantity_list(
        self, key: str, dimension: str, default: Any = MISSING, *, positive=False, nonnegative=False
    ) -> np.ndarray:
        value = self.raw(
            key, default, _kind="quantity_list", dimension=dimension, positive=positive, nonnegative=nonnegative
        )
        if not isinstance(value, list) or not value:
            raise InputError(self.name(key), value, f"a non-empty list of {dimension} values")
        si = np.array(
            [
                parse_quantity(v, f"{self.name(key)}[{j}]", dimension, positive=positive, nonnegative=nonnegative)
                for j, v in enumerate(value)
            ]
        )
        for seen in _collectors:
            seen[self.name(key)] = (value, si, dimension)
        return si

    def sub(self, key: str, default: Any = MISSING) -> "Fields | None":
        """A nested table as its own :class:`Fields` (None if absent and default None)."""
        value = self.raw(key, default, _kind="table")
        if value is None:
            return None
        return Fields(value, self.name(key), self.base_dir, self.accepted)

    def path_value(self, key: str, default: Any = MISSING) -> "Path | None":
        """A file name, resolved against the configuration file's directory."""
        value = self.string(key, default, _kind="file")
        if value is None:
            return None
        path = Path(value)
        if not path.is_absolute():
            # relative names stay inside the configuration's folder: a config handed on to someone must not
            # reach their other files with ../..; a file elsewhere is named by its absolute path
            path = self.base_dir / path
            try:
                path.resolve().relative_to(self.base_dir.resolve())
            except ValueError:
                raise InputError(
                    self.name(key),
                    value,
                    "a file inside the configuration's folder (a relative "
                    "name may not leave it; give an absolute path for a file "
                    "elsewhere)",
                ) from None
        if not path.is_file():
            raise InputError(self.name(key), value, f"an existing file (looked for {path})")
        return path

    def refuse_unknown(self, accepted: Iterable[str]) -> None:
        """Refuse, before anything is read, keys outside ``accepted`` (a table whose keys are known up front:
        the top level's sections), so that a misspelt section is reported, not the absence it causes."""
        accepted = sorted(accepted)
        for k in self.table:
            if k not in accepted:
                raise unknown_key_error(self.name(k), self.table[k], accepted)

    def finish(self) -> None:
        """Refuse keys that were never read (typos, misplaced entries)."""
        unknown = [k for k in self.table if k not in self._read]
        if unknown:
            raise unknown_key_error(self.name(unknown[0]), self.table[unknown[0]], sorted(self._known | self._read))


def closest(name: str, accepted: Iterable[str]) -> str | None:
    """The accepted name nearest to a misspelt ``name`` (difflib; case-insensitive), or None."""
    by_lower: dict[str, str] = {}
    for a in accepted:
        by_lower.setdefault(str(a).lower(), str(a))
    near = difflib.get_close_matches(str(name).lower(), list(by_lower), n=1, cutoff=0.6)
    return by_lower[near[0]] if near else None


def unknown_key_error(
    field: str, value: Any, accepted: Iterable[str], why: str | None = None, label: str = "accepted keys"
) -> InputError:
    """The error for ``field``, a key its table does not accept: the closest accepted name, then all of them."""
    accepted = sorted(accepted)
    near = closest(field.rsplit(".", 1)[-1], accepted)
    hints = [why] if why else []
    hints.append(f"{label}: {', '.join(accepted)}" if accepted else "no keys are accepted here")
    hint = (f"did you mean {near!r}? " if near is not None else "") + "; ".join(hints)
    if isinstance(value, dict):  # a misplaced table: its name is the news, not its contents
        value = _Table(value)
    return InputError(field, value, f"no such key: unknown key {field!r} ({hint})")


class _Table(dict):
    """A table echoed in an error by its size only."""

    def __repr__(self):
        return f"a table of {len(self)} key{'s' if len(self) != 1 else ''}"


def _required(name: str, kind: str, info: dict) -> str:
    """What a required field that is absent should hold, said the way a user writes it."""
    dimension = info.get("dimension")
    if kind == "table":
        what = f"a table [{name}]"
    elif kind in ("quantity", "quantity_list") and dimension:
        if dimension == "dimensionless":
            what = "a number"
        else:
            example = _EXAMPLES.get(dimension, "").strip("'")
            noun = dimension.replace("_", " ")
            what = f"{'an' if noun[0] in 'aeiou' else 'a'} {noun}" + (f' such as "{example}"' if example else "")
        if kind == "quantity_list":
            what = "a list of values, each " + what
    elif kind == "choice" and info.get("options"):
        what = "one of " + ", ".join(repr(o) for o in info["options"])
    elif kind == "number":
        what = "an integer" if info.get("integer") else "a number"
    elif kind == "boolean":
        what = "true or false"
    elif kind == "file":
        what = "a file name"
    elif kind == "string":
        what = "a string"
    else:
        what = "a value"
    return f"{what} (the {'section' if kind == 'table' else 'field'} is required)"


def _accepted(key: str, accepted: frozenset) -> bool:
    # a table of entries keyed by configuration keys ([uncertainty] "support.E" = {...}) accepts any dotted key
    return key in accepted or ("." in key and CONFIG_KEY in accepted)


@contextlib.contextmanager
def probing():
    """Collect the ``(table path, key)`` pairs asked for with ``key in fields`` while active (keys a reader
    reads only when present, which :func:`recording` does not see)."""
    probed: set = set()
    _probes.append(probed)
    try:
        yield probed
    finally:
        _probes.remove(probed)


@contextlib.contextmanager
def uncollected():
    """Suspend :func:`collecting` (the reads inside are not the fields of the configuration being read)."""
    outer = list(_collectors)
    _collectors.clear()
    try:
        yield
    finally:
        _collectors[:] = outer
