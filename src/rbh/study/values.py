"""Values of a varied key: ranges and lists with units -> SI coordinates and config overrides."""

from __future__ import annotations

import math
import re
from typing import Mapping

import numpy as np

from ..errors import InputError

__all__ = ["has_bare_numbers", "parse_values", "unit_of_existing"]

_ANGLE_WORDS = ("rad", "deg", "rev", "rpm", "rps", "turn", "cycle", "Hz", "hertz", "arcmin", "arcsec")

#: SI symbol of common pint dimensionalities (for the units attribute of a coordinate).
#: SI symbols by dimension (base dimension -> exponent), whatever order pint prints the dimensions in.
_SI_SYMBOL = {
    frozenset(): "1",
    frozenset({("[length]", 1)}): "m",
    frozenset({("[length]", 2)}): "m^2",
    frozenset({("[mass]", 1)}): "kg",
    frozenset({("[temperature]", 1)}): "K",
    frozenset({("[time]", 1)}): "s",
    frozenset({("[mass]", 1), ("[length]", -1), ("[time]", -2)}): "Pa",
    frozenset({("[mass]", 1), ("[length]", 1), ("[time]", -2)}): "N",
    frozenset({("[mass]", 1), ("[time]", -2)}): "N/m",
    frozenset({("[mass]", 1), ("[time]", -1)}): "N*s/m",
    frozenset({("[mass]", 1), ("[length]", -3)}): "kg/m^3",
}


_RANGE = re.compile(r"^\s*(?P<a>[^:]+):(?P<b>[^:]+):(?P<n>[^:]+?)(?::(?P<spacing>lin|log))?\s*$")


def _quantity(text: str, key: str):
    from ..units import quantity

    q = quantity(text, key)
    if not math.isfinite(float(q.magnitude)):
        raise InputError(key, text, "a finite value")
    return q


def _si(q) -> tuple[float, str]:
    """SI value and SI unit symbol of a pint quantity (offset temperatures to K)."""
    base = q.to_base_units()
    dim = frozenset((k, v) for k, v in dict(base.dimensionality).items() if v)
    return float(base.magnitude), _SI_SYMBOL.get(dim, f"{base.units:~}")


def _bare_text(text: str) -> bool:
    try:
        float(text.strip())
    except ValueError:
        return False
    return True


def has_bare_numbers(values) -> bool:
    """Whether some of a varied key's values (as :func:`parse_values` takes them) are bare numbers, read as SI.

    Values given with units are converted to SI numbers for the configuration;
    those numbers are rbh's, not bare numbers of the user's (see
    :func:`rbh.plausibility.derived_inputs`).
    """
    if isinstance(values, str):
        m = _RANGE.match(values)
        items = [m["a"], m["b"]] if m is not None else [v for v in re.split(r"[,;]", values) if v.strip()]
        return any(_bare_text(v) for v in items)
    if isinstance(values, np.ndarray) and values.dtype.kind in "iuf":
        return True
    return any(not isinstance(v, str) or _bare_text(v) for v in np.asarray(values, dtype=object).ravel())


def parse_values(key: str, values) -> tuple[np.ndarray, list, str]:
    """Values of one varied key: (SI coordinate values, override values, SI unit).

    Parameters
    ----------
    key : str
        The dotted config key (for messages).
    values : str, sequence of numbers or strings with units, or ndarray
        ``"1 mm:10 mm:1000"`` (linear, end included) or
        ``"1 mm:10 mm:50:log"`` (geometric); a list such as
        ``["2 mm", "3 mm"]``; bare numbers are SI.

    Notes
    -----
    Rates and angles (Hz, rpm, deg ...) are passed to the configuration as
    strings, so that its own rules (rev/s against rad/s) apply; other
    quantities as SI numbers (the configuration takes bare numbers as SI).
    """
    if isinstance(values, str):
        m = _RANGE.match(values)
        if m is None:
            items = [v for v in re.split(r"[,;]", values) if v.strip()]
            if not items:
                raise InputError(key, values, "'START:STOP:COUNT' (e.g. '1 mm:10 mm:100') or a list of values")
            return parse_values(key, items)
        qa, qb = _quantity(m["a"], key), _quantity(m["b"], key)
        try:
            count = int(m["n"])
        except ValueError:
            raise InputError(key, values, "'START:STOP:COUNT' with an integer COUNT >= 1") from None
        if count < 1:
            raise InputError(key, values, "'START:STOP:COUNT' with an integer COUNT >= 1")
        try:
            qb = qb.to(qa.units)
        except Exception:
            raise InputError(key, values, f"START and STOP of one dimension ({qa.units} and {qb.units})") from None
        a, b = float(qa.magnitude), float(qb.magnitude)
        if m["spacing"] == "log":
            if not (a > 0 and b > 0):
                raise InputError(key, values, "START and STOP > 0 for a logarithmic range")
            mags = np.geomspace(a, b, count)
        else:
            mags = np.linspace(a, b, count)
        unit = f"{qa.units}"
        if unit == "dimensionless":
            return parse_values(key, [float(v) for v in mags])
        if any(w in unit for w in _ANGLE_WORDS) or "deg" in unit:
            # rates, angles and offset temperatures: the configuration's own parser converts them
            items = [f"{float(v)!r} {unit}" for v in mags]
            coords, _, si_unit = parse_values(key, items)
            return coords, items, si_unit
        one, si_unit = _si(1.0 * qa.units)
        coords = mags * one
        return coords, coords.tolist(), si_unit
    if isinstance(values, np.ndarray) and values.dtype.kind in "iuf" and values.size:
        # bare SI numbers in an array (the usual Python call): one vectorised finiteness check
        coords = values.astype(float).ravel()
        bad = ~np.isfinite(coords)
        if np.any(bad):
            raise InputError(key, float(coords[np.flatnonzero(bad)[0]]), "a finite value")
        return coords, coords.tolist(), ""
    arr = np.asarray(values, dtype=object).ravel()
    if arr.size == 0:
        raise InputError(key, values, "at least one value")
    coords, overrides, units = [], [], set()
    for v in arr:
        if isinstance(v, (bool, np.bool_)):
            raise InputError(key, v, "a number or a quantity with units")
        if isinstance(v, (int, float, np.integer, np.floating)):
            x = float(v)
            if not math.isfinite(x):
                raise InputError(key, v, "a finite value")
            coords.append(x)
            overrides.append(x)
            units.add(None)
            continue
        if not isinstance(v, str):
            raise InputError(key, v, "a number or a quantity with units")
        if _bare_text(v):
            # "0.002" on the command line is the bare number 0.002 (SI), not a dimensionless quantity
            x = float(v)
            if not math.isfinite(x):
                raise InputError(key, v, "a finite value")
            coords.append(x)
            overrides.append(x)
            units.add(None)
            continue
        q = _quantity(v, key)
        si, unit = _si(q)
        units.add(unit)
        coords.append(si)
        text = f"{q.units}"
        overrides.append(v if any(w in text for w in _ANGLE_WORDS) or "degC" in v or "degF" in v else si)
    named = {u for u in units if u is not None}
    if len(named) > 1:
        raise InputError(key, values, f"values of one dimension (got {', '.join(sorted(named))})")
    return np.asarray(coords, dtype=float), overrides, (named.pop() if named else "")


def unit_of_existing(raw, key) -> str:
    """The SI unit of a key's value in the base configuration (\"\" when it has none or is not there)."""
    node = raw
    for part in key.split("."):
        if isinstance(node, Mapping) and part in node:
            node = node[part]
        else:
            return ""
    if isinstance(node, str):
        try:
            return _si(_quantity(node, key))[1]
        except InputError:
            return ""
    return ""
