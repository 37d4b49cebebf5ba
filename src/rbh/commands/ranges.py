"""Ranges on the command line: ``"1450:1550 rpm"``, ``"1 mm:10 mm"``, ``"0:6000 rpm"``.

A unit written only after the last value applies to every value (``"0:6000
rpm"`` is 0 rpm to 6000 rpm).
"""

from __future__ import annotations

import re

from ..errors import InputError
from ..units import parse_quantity, parse_speed

__all__ = ["note_speed", "parse_range", "parse_speed_range", "speed_option"]

_NUMBER = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*$")


def _split(text, option: str, expected: str) -> list[str]:
    if not isinstance(text, str) or ":" not in text:
        raise InputError(option, text, expected)
    parts = [p.strip() for p in text.split(":")]
    if len(parts) != 2 or not all(parts):
        raise InputError(option, text, expected)
    unit = re.sub(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?", "", parts[-1]).strip()
    if unit and _NUMBER.match(parts[0]):
        parts[0] = f"{parts[0]} {unit}"
    return parts


def parse_range(text, option: str, dimension: str, *, positive=False, nonnegative=False) -> tuple[float, float]:
    """``"1 mm:10 mm"`` -> (0.001, 0.01) in SI; low < high is required."""
    expected = f"a range LOW:HIGH of {dimension.replace('_', ' ')} values, e.g. '1 mm:10 mm'"
    lo_t, hi_t = _split(text, option, expected)
    lo = parse_quantity(lo_t, option, dimension, positive=positive, nonnegative=nonnegative)
    hi = parse_quantity(hi_t, option, dimension, positive=positive, nonnegative=nonnegative)
    if not hi > lo:
        raise InputError(option, text, f"LOW < HIGH ({expected})")
    return lo, hi


#: Speeds of an unbalance response from low to high, by default (rbh unbalance, rbh sweep --outputs unbalance).
SPEED_POINTS = 601


def parse_speed_range(text, option: str, *, allow_zero: bool = False, allow_equal: bool = False) -> tuple[float, float]:
    """``"1450:1550 rpm"`` -> (24.1667, 25.8333) rev/s; bare numbers (rev/s) are noted (:func:`note_speed`)."""
    expected = "a speed range LOW:HIGH, e.g. '1450:1550 rpm'"
    lo_t, hi_t = _split(text, option, expected)
    lo = parse_speed(lo_t, option, allow_zero=allow_zero)
    hi = parse_speed(hi_t, option, allow_zero=False)
    if hi < lo or (hi == lo and not allow_equal):
        raise InputError(option, text, f"LOW {'<=' if allow_equal else '<'} HIGH ({expected})")
    note_speed(option, text, (lo, hi))
    return lo, hi


def speed_option(text, option: str, *, allow_zero: bool = False) -> float:
    """A shaft speed option (``"1500 rpm"``, ``"25 Hz"``) in rev/s; a bare number is rev/s and is noted."""
    speed = parse_speed(text, option, allow_zero=allow_zero)
    note_speed(option, text, (speed,))
    return speed


def note_speed(option: str, text, speeds_hz) -> None:
    """The bare-number note of a speed option (``--speed 3000`` is 3000 rev/s, 180 000 rpm), printed with the
    configuration's notes (:func:`rbh.plausibility.bare_si_notes`), when any of its values has no unit."""
    from ..plausibility import remember_bare_speed

    # a unit after the last value applies to all (``0:6000 rpm``): the values are bare when the last one is
    last = str(text).replace(",", ":").rsplit(":", 1)[-1]
    if _NUMBER.match(last):
        remember_bare_speed(option, str(text).strip(), speeds_hz)
