"""Quantities with units, converted to SI once, at the edge.

Inputs may be bare numbers (taken as SI) or strings with units such as
``"2 mm"``, ``"60 MPa"`` or ``"9 kN"``; everything inside rbh is SI floats.
"""

from __future__ import annotations

import math
import os
import re
import sys
import warnings
from functools import lru_cache
from pathlib import Path

from .errors import InputError, NumericalWarning

__all__ = [
    "CACHE_ENV",
    "DIMENSIONS",
    "MAX_TEXT",
    "cache_folder",
    "parse_quantity",
    "parse_speed",
    "parse_value",
    "quantity",
    "registry",
    "si_magnitude",
    "unit_factor",
]

#: Longest unit string read (pint's parser takes time growing with the square of the length).
MAX_TEXT = 200
#: Deepest bracket nesting read in a unit string (``m/(s*(N))``: 2).
MAX_NESTING = 4

#: "<number> <unit>": the magnitude is a plain number, never an expression such as ``2**10000``.
_NUMBER_UNIT = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")
#: Characters of a unit expression ("kN*s/m", "N/m^1.5", "µm", "degC", "m/(s^2 N)", "%").
_UNIT_CHARS = re.compile(r"^[\w .*/^()+\-°%µμΩ]*$")
#: standard gravity, as accelerometer data sheets and test software write it (not the gram)
_GRAVITY = re.compile(r"(?<![A-Za-z_])(?:g|gn|g0|g_n|g_0)(?![A-Za-z_0-9])")

#: Named dimensions accepted by :func:`parse_quantity`, with the SI unit the
#: value is converted to.
DIMENSIONS: dict[str, str] = {
    "dimensionless": "dimensionless",
    "length": "m",
    "area": "m**2",
    "mass": "kg",
    "force": "N",
    "pressure": "Pa",
    "stiffness": "N/m",
    "damping": "N*s/m",
    "frequency": "Hz",
    "angle": "rad",
    "time": "s",
    "temperature": "K",
    "temperature_difference": "delta_degC",
    "molar_energy": "J/mol",
    "density": "kg/m**3",
    "angular_velocity": "rad/s",
    "acceleration": "m/s**2",
    "mass_length": "kg*m",
    "thermal_conductivity": "W/(m*K)",
    "heat_transfer_coefficient": "W/(m**2*K)",
}

_EXAMPLES = {
    "length": "'2 mm'",
    "area": "'0.01 m^2'",
    "mass": "'140 kg'",
    "force": "'9 kN'",
    "pressure": "'60 MPa'",
    "stiffness": "'1e8 N/m'",
    "damping": "'2 kN*s/m'",
    "frequency": "'140 Hz'",
    "angle": "'90 deg'",
    "time": "'2 s'",
    "temperature": "'20 degC'",
    "temperature_difference": "'51.6 K'",
    "molar_energy": "'120 kJ/mol'",
    "density": "'7850 kg/m^3'",
    "angular_velocity": "'1500 rpm'",
    "acceleration": "'9.81 m/s^2'",
    "mass_length": "'1e-4 kg*m'",
    "thermal_conductivity": "'0.2 W/(m*K)'",
    "heat_transfer_coefficient": "'50 W/(m^2*K)'",
}


#: Environment variable: the directory of the unit registry's disk cache, or ``off`` (also ``0``, ``no``,
#: ``false``, empty) for none.  Unset: ``rbh/pint`` in the user's cache directory (platformdirs).
CACHE_ENV = "RBH_UNIT_CACHE"
#: written last into a cache directory before it is renamed into place: its presence means "complete"
_COMPLETE = "complete"
#: pint's optional interop that rbh never uses and whose import costs more than pint's own (see _import_pint)
_PINT_OPTIONAL = ("dask",)


@lru_cache(maxsize=1)
def registry():
    """The pint unit registry, created on first use (importing pint and parsing its definitions is slow).

    The parsed definitions are read from pint's disk cache (``cache_folder`` of
    :class:`pint.UnitRegistry`) in :func:`cache_folder`, which the first run
    fills: building the registry then costs a few hundredths of a second
    instead of half a second.  A cache that cannot be read or written is left
    alone with a warning, and the definitions are parsed as without one.
    """
    pint = _import_pint()
    folder = cache_folder()
    if folder is None:
        return _new_registry(pint, None)
    try:
        return _cached_registry(pint, folder)
    except Exception as exc:  # an unwritable directory, a damaged pickle (any of pickle's many error types)
        warnings.warn(
            f"the unit cache in {folder} is not usable ({type(exc).__name__}: {exc}); units are read without it "
            f"(set {CACHE_ENV} to another directory, or to 'off')",
            NumericalWarning,
            stacklevel=2,
        )
        return _new_registry(pint, None)


def cache_folder() -> Path | None:
    """The directory of the unit registry's disk cache (:data:`CACHE_ENV`), or None for no cache.

    The cache holds pickles of pint's parsed definition files, named by a hash
    of their content, pint's and Python's versions; it is loaded with
    :mod:`pickle`, so it must be a directory only its user writes (the
    default, in the user's own cache directory, is).
    """
    value = os.environ.get(CACHE_ENV)
    if value is None:
        import platformdirs

        return platformdirs.user_cache_path("rbh", appauthor=False) / "pint"
    if value.strip().lower() in ("", "0", "off", "no", "false"):
        return None
    return Path(value).expanduser()


def _new_registry(pint, folder: Path | None):
    return pint.UnitRegistry(autoconvert_offset_to_baseunit=True, cache_folder=folder)


def _cached_registry(pint, folder: Path):
    """The registry from the complete cache in ``folder``, which is made first if there is none.

    pint writes its cache files in place, so that a process killed while
    writing, or one reading while another writes, would leave or see half a
    pickle.  The cache is therefore written into a new temporary directory and
    renamed into place whole, once complete; of processes racing to make it,
    the first rename wins and the others discard theirs.
    """
    slot = _cache_slot(pint, folder)
    if not (slot / _COMPLETE).is_file():
        import shutil
        import tempfile

        folder.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{slot.name}-", dir=folder))
        try:
            _new_registry(pint, tmp)
            (tmp / _COMPLETE).write_text(f"pint {pint.__version__}, python {sys.version.split()[0]}\n")
            try:
                tmp.rename(slot)
            except OSError:
                if not (slot / _COMPLETE).is_file():  # not another process's cache in place: a real failure
                    raise
        finally:
            if tmp.exists():
                shutil.rmtree(tmp)
    return _new_registry(pint, slot)


def _cache_slot(pint, folder: Path) -> Path:
    """The cache directory of this pint and this Python in ``folder``.

    pint names its cache files by its version and Python's (implementation,
    version, system) too: a directory per combination, so that no process ever
    adds files to a complete one (pint would write them in place).
    """
    import platform

    return folder / f"pint-{pint.__version__}-{platform.python_implementation()}-{platform.python_version()}"


def _import_pint():
    """``import pint``, without the dask interop pint imports whenever dask is installed.

    ``pint.compat`` imports ``dask.base`` (pint 0.23: ``dask.array`` too) as soon
    as dask is installed (rbh[sweep]), which costs about as much CPU as pint
    itself (0.2-0.3 s); rbh never puts a dask array into a pint Quantity.
    (Newer pint defers only ``dask.array``; 0.25.3, the newest release at the
    time of writing, still imports ``dask.base`` eagerly.)  Unless dask is already
    imported, it is therefore hidden while pint is imported, by the import
    system's own marker for a missing module (``sys.modules[name] = None``:
    ``import`` raises ImportError, ``importlib.util.find_spec`` returns None),
    and the marker is removed at once: dask imports normally afterwards (only
    a thread importing dask during those tenths of a second would find it
    missing; rbh reads its configuration before it starts a dask client).
    pint's dask facet (``Quantity.compute`` etc., and ``__dask_graph__``,
    which dask asks of every task argument) then gets stand-ins that import
    dask on first use, as pint's own stand-in for ``dask.array`` does, so that
    Quantities still behave in dask as with an eager import (checked in
    tests/test_units_startup.py against a process that imported dask first).
    """
    if "pint" in sys.modules:
        return sys.modules["pint"]
    hidden = [name for name in _PINT_OPTIONAL if name not in sys.modules]
    for name in hidden:
        sys.modules[name] = None
    try:
        import pint
    finally:
        for name in hidden:
            if name in sys.modules and sys.modules[name] is None:
                del sys.modules[name]
    if hidden:
        from importlib.util import find_spec

        if find_spec("dask") is not None:
            _lazy_dask_facet(pint)
    return pint


class _LazyModule:
    """Stands for a module in pint's dask facet; imports it on first attribute access."""

    def __init__(self, name: str):
        self._name = name

    def __getattr__(self, attr):
        import importlib

        return getattr(importlib.import_module(self._name), attr)


def _lazy_function(module: str, name: str):
    def call(*args, **kwargs):
        import importlib

        return getattr(importlib.import_module(module), name)(*args, **kwargs)

    call.__name__ = call.__qualname__ = name
    return call


def _lazy_dask_facet(pint) -> None:
    """Give pint's dask facet what an import with dask present gives it, imported on first use."""
    import importlib

    stand_ins = {
        "dask_array": _LazyModule("dask.array"),
        **{name: _lazy_function("dask.base", name) for name in ("compute", "persist", "visualize")},
    }
    for module_name in ("pint.compat", "pint.facets.dask"):
        module = importlib.import_module(module_name)
        for attr, value in stand_ins.items():
            if getattr(module, attr, value) is None:  # only what the hidden import left unset
                setattr(module, attr, value)
    if getattr(pint.compat, "HAS_DASK", None) is False:
        pint.compat.HAS_DASK = True


def _parse_cached(text: str, field: str, dimension: str, expected: str) -> float:
    """:func:`_parse_with_units`, cached by (text, dimension): pint's parser dominates re-reading a config.

    A sweep derives thousands of variants that repeat the same strings.
    Failures are not cached: the error is raised again naming ``field``.
    """
    try:
        return _si_cached(text, dimension)
    except InputError:
        return _parse_with_units(text, field, dimension, expected)


@lru_cache(maxsize=4096)
def _si_cached(text: str, dimension: str) -> float:
    return _parse_with_units(text, "", dimension, "")


def parse_quantity(
    value: object,
    field: str,
    dimension: str,
    *,
    positive: bool = False,
    nonnegative: bool = False,
) -> float:
    """Convert a number or a string with units to an SI float.

    Parameters
    ----------
    value : float, int or str
        A bare number (taken as SI) or a string such as ``"2 mm"``.
    field : str
        Dotted field name, used in error messages.
    dimension : str
        One of :data:`DIMENSIONS`.
    positive, nonnegative : bool
        Require ``> 0`` or ``>= 0``.

    Returns
    -------
    float
        The value in the SI unit of ``dimension``.

    Raises
    ------
    InputError
        For a value that is not a finite number, has the wrong dimension or
        the wrong sign.
    """
    unit = DIMENSIONS[dimension]
    example = _EXAMPLES.get(dimension, "a number")
    expected = f"a {dimension.replace('_', ' ')} in {unit} or with units (e.g. {example})"
    if dimension == "dimensionless":
        expected = "a number"
    if isinstance(value, bool):
        raise InputError(field, value, expected)
    if isinstance(value, (int, float)):
        si = float(value)
    elif isinstance(value, str):
        text = value.strip()
        if not text:
            raise InputError(field, value, expected)
        try:
            si = float(text)
        except ValueError:
            si = _parse_cached(text, field, dimension, expected)
    else:
        raise InputError(field, value, expected)
    if not math.isfinite(si):
        raise InputError(field, value, f"a finite value ({expected})")
    if positive and not si > 0:
        raise InputError(field, value, f"a value > 0 ({expected})")
    if nonnegative and not si >= 0:
        raise InputError(field, value, f"a value >= 0 ({expected})")
    return si


def _unit_text(text: str, field: str, expected: str, shown: object = None) -> str:
    """A unit expression checked for length, characters and nesting before pint sees it."""
    shown = text if shown is None else shown
    if len(text) > MAX_TEXT or not _UNIT_CHARS.match(text):
        raise InputError(field, shown, expected)
    depth = 0
    for ch in text:
        depth += (ch == "(") - (ch == ")")
        if depth > MAX_NESTING or depth < 0:
            raise InputError(field, shown, expected)
    if depth:
        raise InputError(field, shown, expected)
    return text.replace("^", "**")


def _quantity(magnitude: float, unit: str, field: str, text: str, expected: str):
    """pint Quantity of ``magnitude`` in ``unit``; any parser failure is an InputError."""
    ureg = registry()
    try:
        return ureg.Quantity(magnitude, unit)
    except Exception:  # pint's parser raises many unrelated types (TokenError, AttributeError ...) on garbage
        raise InputError(field, text, expected) from None


def _convert(q, unit: str, field: str, text: str, expected: str) -> float:
    try:
        value = float(q.to(unit).magnitude)
    except (ArithmeticError, ValueError, TypeError):  # DimensionalityError is a TypeError; overflow
        raise InputError(field, text, expected) from None
    except Exception as exc:  # pint's other conversion errors (e.g. offset units in products)
        if type(exc).__module__.startswith("pint"):
            raise InputError(field, text, expected) from None
        raise
    if not math.isfinite(value):
        raise InputError(field, text, f"a finite value ({expected})")
    return value


def quantity(text: object, field: str, expected: str = "a number or a quantity with units, e.g. '2 mm'"):
    """The pint Quantity of ``"<number> [unit]"`` text whose dimension the caller does not fix beforehand.

    For keys of any dimension (a swept or varied model key); a bare number is
    dimensionless.  The magnitude is a plain number, never an expression, and
    the unit is checked as everywhere else before pint parses it.
    """
    t = str(text).strip()
    m = _NUMBER_UNIT.match(t) if len(t) <= MAX_TEXT else None
    if not m:
        raise InputError(field, text, expected)
    unit = _unit_text(m.group(2), field, expected, text) if m.group(2) else "dimensionless"
    return _quantity(float(m.group(1)), unit, field, t, expected)


def _is_offset(q) -> bool:
    """True for a unit with an offset (degC, degF): 0 of it is not 0 of its base unit."""
    try:
        return float(q.__class__(0.0, q.units).to_base_units().magnitude) != 0.0
    except Exception:
        return False


def _parse_with_units(text: str, field: str, dimension: str, expected: str) -> float:
    unit = DIMENSIONS[dimension]
    m = _NUMBER_UNIT.match(text) if len(text) <= MAX_TEXT else None
    if not m or not m.group(2):  # a unit needs its number: "kg" alone is not 1 kg
        raise InputError(field, text, expected)
    q = _quantity(float(m.group(1)), _unit_text(m.group(2), field, expected, text), field, text, expected)
    if dimension == "temperature_difference" and _is_offset(q):
        # pint < 0.24 converts "100 degC" to 373.15 K and then calls it a difference
        raise InputError(field, text, f"{expected}; degC and degF are temperatures, a difference is K or delta_degC")
    if dimension in ("frequency", "angular_velocity"):
        try:
            return _rate(q, dimension)
        except (ArithmeticError, ValueError, TypeError):
            raise InputError(field, text, expected) from None
    return _convert(q, unit, field, text, expected)


def parse_value(value: object, field: str, unit: str, expected: str) -> float:
    """A number (in ``unit``) or a string "<number> <unit>" converted to ``unit`` (e.g. ``"N/m**1.5"``).

    For quantities outside :data:`DIMENSIONS` (a Hertz constant in N/m^1.5).
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise InputError(field, value, expected)
    if isinstance(value, str):
        text = value.strip()
        try:
            return float(text)
        except ValueError:
            pass
        m = _NUMBER_UNIT.match(text) if len(text) <= MAX_TEXT else None
        if not m or not m.group(2):
            raise InputError(field, value, expected)
        q = _quantity(float(m.group(1)), _unit_text(m.group(2), field, expected, value), field, value, expected)
        return _convert(q, unit, field, value, expected)
    return float(value)


def si_magnitude(value: object) -> float | None:
    """|value| in SI base units for a number or a "<number> <unit>" string; None if it is neither.

    Never raises: for ranking entries (which one made a model overflow), not for reading them.
    """
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return abs(float(value))
    if not isinstance(value, str) or len(value) > MAX_TEXT:
        return None
    m = _NUMBER_UNIT.match(value)
    if not m:
        return None
    if not m.group(2):
        return abs(float(m.group(1)))
    try:
        q = registry().Quantity(float(m.group(1)), _unit_text(m.group(2), "", ""))
        return abs(float(q.to_base_units().magnitude))
    except Exception:  # not a quantity: it cannot be the culprit
        return None


def unit_factor(
    text: str, targets: dict[str, str], field: str, expected: str, gravity: bool = True
) -> tuple[str, float]:
    """(name, factor to SI) of a unit label such as ``"m/s^2"``, ``"g"``, ``"mm/(s N)"``.

    ``targets`` maps a name (e.g. ``"acceleration"``) to its SI unit
    (``"m/s**2"``); the first the label converts to is returned.  With
    ``gravity``, ``g`` (also ``gn``, ``g0``) is standard gravity, as on
    accelerometer data sheets, not the gram.
    """
    t = str(text).strip()
    unit = _unit_text(t, field, expected)
    if gravity:
        unit = _GRAVITY.sub("standard_gravity", unit)
    q = _quantity(1.0, unit, field, t, expected)
    for name, si in targets.items():
        try:
            return name, float(q.to(si).magnitude)
        except Exception:  # not this dimension: try the next
            continue
    raise InputError(field, text, expected)


def _rate(q, dimension: str) -> float:
    """Hz (cycles/s) or rad/s from a rate in any of Hz, 1/s, rpm, rev/s, rad/s, deg/s.

    pint counts a radian as dimensionless and a revolution as 2 pi radians,
    so that ``"400 rad/s"`` would become 400 Hz and ``"1 Hz"`` 1 rad/s.  The
    unit is therefore inspected: revolutions and rpm count cycles; radians and
    degrees count angle (2 pi rad per cycle); Hz and 1/s count cycles.
    """
    units = str(q.units)
    if any(name in units for name in ("revolution", "rpm", "rps", "turn", "cycle")):
        cycles = float(q.to("revolution/second").magnitude)
    elif "radian" in units or "degree" in units:
        cycles = float(q.to("radian/second").magnitude) / (2 * math.pi)
    else:
        cycles = float(q.to("1/second").magnitude)
    return cycles if dimension == "frequency" else 2 * math.pi * cycles


def parse_speed(value: object, field: str, *, allow_zero: bool = False) -> float:
    """A shaft speed in revolutions per second (Hz).

    ``"1500 rpm"`` -> 25.0, ``"25 Hz"`` -> 25.0, ``"157.08 rad/s"`` -> 25.0;
    a bare number (or a string of one) is rev/s.  See :func:`_rate` for why
    the unit is inspected rather than converted by pint alone.
    """
    return parse_quantity(value, field, "frequency", positive=not allow_zero, nonnegative=allow_zero)
