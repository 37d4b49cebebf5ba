"""The ``[nonlinear]`` section: contact mode, excitation, harmonic balance settings.

::

    [nonlinear]
    mode = "cage-averaged"      # "frozen" | "cage-averaged" | "rotating-cage"
    harmonics = 7               # H of the harmonic balance
    unbalance = "2e-4 kg*m"     # m_u e, rotating at the shaft speed (forced modes, simulate)
    speed = "25 Hz"             # shaft speed for `rbh simulate` ("1500 rpm" accepted)
    # contact constants when [bearing] does not provide them (model = "linear"):
    Z = 8
    K_n = "from-k_b"            # or "8e9 N/m^1.5": match the linear K_b at the static load
    exponent = 1.5
    clearance = "10 um"         # radial clearance per element (negative: preload)

Every key is described in ``docs/nonlinear.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InputError
from ..fields import Fields
from ..units import parse_value
from ..units import parse_speed as _parse_speed

__all__ = ["MODES", "NonlinearSettings", "from_config", "parse_speed", "parse_contact_constant"]

#: contact modes: how the cage angle enters the periodic problem.
MODES = ("frozen", "cage-averaged", "rotating-cage")


def parse_speed(value, field: str) -> float:
    """A shaft speed in revolutions per second (Hz), 0 allowed: :func:`rbh.units.parse_speed`."""
    return _parse_speed(value, field, allow_zero=True)


def parse_contact_constant(value, field: str, exponent: float) -> float:
    """K_n in N/m^exponent from a number (SI) or a string with units (``"8e9 N/m^1.5"``)."""
    unit = f"N/m**{exponent:.12g}"
    expected = f"a load-deflection constant > 0 in {unit} (e.g. '8e9 N/m^1.5') or 'from-k_b'"
    v = parse_value(value, field, unit, expected)
    if not (math.isfinite(v) and v > 0):
        raise InputError(field, value, expected)
    return v


@dataclass(frozen=True)
class NonlinearSettings:
    """What ``[nonlinear]`` says (SI).  Contact constants are None when not given."""

    mode: str = "cage-averaged"
    harmonics: int = 7
    subharmonic: int = 1
    time_samples: int | None = None
    cage_angle: float | None = None
    unbalance: float = 0.0
    unbalance_node: str = "i"
    unbalance_phase: float = 0.0
    speed_hz: float | None = None
    forcing_frequency_hz: float | None = None
    linearize_at_hz: float | None = None
    Z: int | None = None
    K_n: float | str | None = None
    exponent: float | None = None
    clearance: float | None = None
    contact_angle: float | None = None
    cage_speed_ratio: float | None = None

    def contact_keys_given(self) -> list[str]:
        keys = ("Z", "K_n", "exponent", "clearance", "contact_angle", "cage_speed_ratio")
        return [k for k in keys if getattr(self, k) is not None]


def from_config(fields: Fields) -> NonlinearSettings:
    """Read ``[nonlinear]`` (see the module docstring)."""
    d = NonlinearSettings()
    mode = fields.choice("mode", MODES, d.mode)
    H = fields.number("harmonics", d.harmonics, low=1, high=200, integer=True)
    nu = fields.number("subharmonic", d.subharmonic, low=1, high=8, integer=True)
    nt = fields.number("time_samples", None, low=4, high=65536, integer=True)
    if nt is not None and nt < 2 * H * nu + 1:
        raise InputError(fields.name("time_samples"), nt, f"at least 2 H + 1 = {2 * H * nu + 1} samples")
    cage_angle = fields.quantity("cage_angle", "angle", None)
    unbalance = fields.quantity("unbalance", "mass_length", 0.0, nonnegative=True)
    unbalance_node = fields.choice("unbalance_node", ("i", "o"), "i")
    unbalance_phase = fields.quantity("unbalance_phase", "angle", 0.0)
    speed_hz = fields.speed("speed", None, allow_zero=True)
    ff = fields.quantity("forcing_frequency", "frequency", None, positive=True)
    lin = fields.quantity("linearize_at", "frequency", None, positive=True)
    Z = fields.number("Z", None, low=3, high=1000, integer=True)
    exponent = fields.number("exponent", None, low=1.0)
    kn_raw = fields.raw("K_n", None)
    if kn_raw is None or kn_raw == "from-k_b":
        K_n = kn_raw
    else:
        K_n = parse_contact_constant(kn_raw, fields.name("K_n"), exponent if exponent is not None else 1.5)
    clearance = fields.quantity("clearance", "length", None)
    alpha = fields.quantity("contact_angle", "angle", None)
    if alpha is not None and not (0 <= alpha < math.pi / 2):
        raise InputError(fields.name("contact_angle"), fields.table["contact_angle"], "an angle in [0, 90) deg")
    ratio = fields.number("cage_speed_ratio", None, low=0, high=1, low_open=True, high_open=True)
    return NonlinearSettings(
        mode,
        H,
        nu,
        nt,
        cage_angle,
        unbalance,
        unbalance_node,
        unbalance_phase,
        speed_hz,
        ff,
        lin,
        Z,
        K_n,
        exponent,
        clearance,
        alpha,
        ratio,
    )
