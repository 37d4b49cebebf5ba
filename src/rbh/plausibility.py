"""What a configuration's numbers mean, said once: bare numbers read as SI, implausible sizes.

A bare number for a dimensional quantity is SI (``support.thickness = 4`` is
4 m).  That is documented, but a user who meant millimetres gets a 1.6 Hz
first mode without a word; so every such field is noted once per process
(:func:`bare_si_notes`, printed by the CLI on stderr), and values outside a
plausible range for what they describe get an :class:`rbh.errors.ValidityWarning`
(:func:`check`).  Neither changes a result.
"""

from __future__ import annotations

import contextlib

import math
import warnings

from .errors import ValidityWarning
from .units import DIMENSIONS

__all__ = [
    "PLAUSIBLE",
    "SPEED_FACTOR_LIMIT",
    "SPEED_LIMIT_RPM",
    "bare_si_notes",
    "check",
    "check_speed",
    "derived_inputs",
    "forget_bare_numbers",
    "remember_bare_numbers",
    "remember_bare_speed",
    "speed_limit",
]

_bare: dict[str, str] = {}  # field -> "field = 4 → 4 m", in the order first seen (bounded by the schema's keys)
_shown: set[str] = set()

#: (last key of the field, dimension) -> (low, high, what the range is) in SI: a value outside is
#: possible but more likely a unit slip.  Ranges are generous on purpose.
PLAUSIBLE = {
    ("thickness", "length"): (1e-4, 0.2, "an elastomer layer of 0.1 mm to 200 mm"),
    ("m_i", "mass"): (1e-2, 1e5, "a shaft mass of 10 g to 100 t"),
    ("m_o", "mass"): (1e-2, 1e5, "a housing mass of 10 g to 100 t"),
    ("E", "pressure"): (1e5, 1e10, "an elastomer modulus of 0.1 MPa to 10 GPa"),
    ("area", "area"): (1e-6, 10.0, "a pad area of 1 mm² to 10 m²"),
    ("clearance", "length"): (-1e-3, 1e-3, "a bearing clearance within ±1 mm"),
}


def _unit_text(unit: str) -> str:
    return unit.replace("**", "^").replace("*", " ")


def remember_bare_numbers(seen: dict) -> None:
    """Note the fields of ``seen`` ({field: (given, SI, dimension)}) given as bare numbers."""
    for field, (given, si, dimension) in seen.items():
        if dimension == "dimensionless" or field in _bare:
            continue
        if dimension == "frequency" and field.rsplit(".", 1)[-1].endswith("_hz"):
            continue  # the key names its unit (a table's f_hz)
        values = given if isinstance(given, list) else [given]
        if not all(_is_bare(v) for v in values):
            continue
        if _is_speed(field, dimension):
            remember_bare_speed(field, f"= {given}", [si])
            continue
        unit = _unit_text(DIMENSIONS[dimension])
        if isinstance(given, list):
            _bare[field] = f"{field} = [{', '.join(map(str, given))}] → [{', '.join(f'{v:g}' for v in si)}] {unit}"
        else:
            _bare[field] = f"{field} = {given} → {si:g} {unit}"


def remember_bare_speed(field: str, given: str, speeds_hz) -> None:
    """Note a shaft speed (or a range ``LOW:HIGH``) given as bare numbers: they are rev/s (= Hz), not rpm.

    ``field`` is the parameter (or, from the command line, the option) that took ``given``; ``speeds_hz``
    its values in rev/s.
    """
    if field in _bare:
        return
    values = [float(v) for v in speeds_hz]
    hz = ":".join(f"{v:g}" for v in values)
    rpm = ":".join(f"{60 * v:g}" for v in values)
    _bare[field] = f"{field} {given} → {hz} rev/s = {hz} Hz ({rpm} rpm)"


@contextlib.contextmanager
def derived_inputs(fields=None):
    """Machines built inside this block come from rbh's own numbers (a study's derived cases), not from the
    user: their bare SI numbers are not noted.

    ``fields``: only these fields' numbers are rbh's (a sweep's values the user gave with units, converted
    to SI); default all.
    """
    before = set(_bare)
    try:
        yield
    finally:
        for field in set(_bare) - before:
            if fields is None or field in fields:
                del _bare[field]


def _is_speed(field: str, dimension: str) -> bool:
    """A shaft speed of the configuration (``nonlinear.speed``, ``unbalance.service_speed``): rev/s."""
    return dimension == "frequency" and field.rsplit(".", 1)[-1].endswith("speed")


def _is_bare(v) -> bool:
    if isinstance(v, bool):
        return False
    if isinstance(v, (int, float)):
        return True
    if isinstance(v, str):
        try:
            float(v.strip())
        except ValueError:
            return False
        return True
    return False


def forget_bare_numbers() -> None:
    """Start afresh: the bare numbers seen so far (by library calls, or an earlier command run in this process)
    are not this command's to report."""
    _bare.clear()
    _shown.clear()


def bare_si_notes() -> str | None:
    """One line for the bare numbers not yet reported in this process (None if there are none)."""
    new = [field for field in _bare if field not in _shown]
    if not new:
        return None
    _shown.update(new)
    return "bare numbers are read in SI units: " + "; ".join(_bare[f] for f in new)


#: a bearing clearance above this share of the rolling element's diameter warns: the ISO 5753 classes of
#: deep-groove ball bearings (up to C5) stay below about 0.7 % of D; the hard bounds of
#: rbh.bearing.rolling (8 % of D for the 6312's grooves, 10 % for a roller) lie above it
CLEARANCE_SHARE = 0.01


def _warn(text: str) -> None:
    warnings.warn(f"implausible value: {text}", ValidityWarning, stacklevel=3)


#: the largest speed factor n·d_m (shaft speed in rpm times the bearing's pitch diameter in mm) of rolling
#: bearings in service: oil-jet-lubricated high-speed ball bearings (machine-tool spindles, aero-engine main
#: shafts) reach about 2-3 million; grease-lubricated catalogue bearings stay below about 0.5 million
SPEED_FACTOR_LIMIT = 3e6
#: the bound of a shaft speed when the bearing's size is not known (a linear bearing): few machines on rolling
#: bearings and elastomer supports turn faster than 100 000 rpm
SPEED_LIMIT_RPM = 1e5


def speed_limit(machine=None) -> tuple[float, str]:
    """The highest plausible shaft speed (rev/s) of ``machine``'s bearing and why.

    From the pitch diameter d_m of a bearing with rolling geometry: n·d_m = :data:`SPEED_FACTOR_LIMIT`
    rpm·mm; else :data:`SPEED_LIMIT_RPM`.
    """
    rolling = getattr(getattr(machine, "bearing", None), "rolling", None)
    dm = getattr(rolling, "pitch_diameter", None)
    if dm is not None and dm > 0:
        rpm = SPEED_FACTOR_LIMIT / (dm * 1e3)
        return rpm / 60.0, (
            f"a speed factor n·d_m of {SPEED_FACTOR_LIMIT:.0e} rpm·mm on the bearing's pitch diameter "
            f"{dm * 1e3:g} mm, the top of oil-jet-lubricated high-speed rolling bearings"
        ).replace("e+0", "e")
    return SPEED_LIMIT_RPM / 60.0, (
        "few machines on rolling bearings and elastomer supports turn faster; the bearing's size, which would "
        "give its own bound, is not known"
    )


def check_speed(field: str, speed_hz, machine=None) -> None:
    """Warn (:class:`rbh.errors.ValidityWarning`) if a shaft speed ``field`` (rev/s; a number or several) lies
    above :func:`speed_limit` of ``machine``: more likely a unit slip (rpm read as rev/s) than a design."""
    values = [float(v) for v in (speed_hz if isinstance(speed_hz, (list, tuple)) else [speed_hz])]
    top = max(values, default=0.0)
    limit, why = speed_limit(machine)
    if top > limit:
        warnings.warn(
            f"implausible value: {field} reaches {top:g} rev/s = {60 * top:g} rpm, above {60 * limit:.0f} rpm "
            f"({why}); a unit slip? a bare number is rev/s (Hz), not rpm",
            ValidityWarning,
            stacklevel=2,
        )


def check(seen: dict, machine) -> None:
    """Warn about values of ``seen`` outside :data:`PLAUSIBLE` and sizes that contradict each other.

    A layer thicker than its own size (pad width, length or diameter, the side of a shear pad's area, a
    bushing's length or inner radius) and a bearing clearance above 1 % of its rolling element's diameter
    (:data:`CLEARANCE_SHARE`) are implausible; a clearance the geometry cannot hold is refused by
    :mod:`rbh.bearing.rolling` before this check.
    """
    si = {field: value for field, (_, value, _) in seen.items()}
    for field, (_, value, dimension) in seen.items():
        rule = PLAUSIBLE.get((field.rsplit(".", 1)[-1], dimension))
        if rule is None or isinstance(value, (list, tuple)) or hasattr(value, "shape"):
            continue
        low, high, what = rule
        if not low <= value <= high:
            _warn(
                f"{field} = {value:g} {_unit_text(DIMENSIONS[dimension])} is outside the plausible range "
                f"({what}; a unit slip? bare numbers are SI)"
            )
    for field, (given, value, dimension) in seen.items():
        # a bare angle is radians: 90 is 90 rad (14 turns), not 90 degrees
        if dimension == "angle" and _is_bare(given) and abs(value) > 2 * math.pi:
            _warn(
                f"{field} = {given} is read in radians ({value:g} rad = {math.degrees(value):g} deg, more than "
                f"a turn); write '{given} deg' for degrees"
            )
    for field, value in si.items():
        if _is_speed(field, seen[field][2]):
            check_speed(field, value, machine)
    t = si.get("support.thickness")
    if t is not None:
        sizes = {
            k: si[k] for k in ("support.width", "support.length", "support.diameter", "support.inner_radius") if k in si
        }
        if "support.area" in si:
            sizes["√support.area"] = math.sqrt(si["support.area"])
        for name, size in sizes.items():
            if t > size:
                _warn(
                    f"support.thickness = {t:g} m is larger than {name} = {size:g} m: a layer thicker than its own size"
                )
                break
    rolling = getattr(getattr(machine, "bearing", None), "rolling", None)
    diameter = getattr(rolling, "element_diameter", None)
    if diameter is not None:
        # a play beyond the geometric bound (2 (f_i + f_o - 1) D for a ball, 0.1 D for a roller) is refused by
        # rbh.bearing.rolling; below it, one over CLEARANCE_SHARE D is still above every catalogue class
        for field in ("bearing.clearance", "nonlinear.clearance"):
            c = si.get(field)
            if c is not None and abs(c) > CLEARANCE_SHARE * diameter:
                _warn(
                    f"{field} = {c:g} m is larger than {100 * CLEARANCE_SHARE:g} % of the rolling element's "
                    f"diameter {diameter:g} m (catalogue clearances are tens of um, well below it)"
                )
