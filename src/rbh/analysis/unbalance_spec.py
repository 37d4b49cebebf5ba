"""The residual unbalance of a rotor: an ISO 21940-11 grade, an eccentricity or a moment.

``[unbalance]`` in a config becomes an :class:`UnbalanceSpec`; the response
to it is :func:`rbh.analysis.unbalance.unbalance_response`.  A grade G (mm/s)
gives the permissible residual specific unbalance e_per = G / Omega_max at the
maximum service speed, and the rotor carries that one U = m e_per at every speed.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from ..errors import MISSING, InputError
from ..fields import Fields

__all__ = ["ISO_GRADES", "UnbalanceSpec", "from_config", "parse_grade"]

#: Balance quality grades of ISO 21940-11 (G in mm/s).
ISO_GRADES = (0.4, 1.0, 2.5, 6.3, 16.0, 40.0, 100.0, 250.0, 630.0, 1600.0, 4000.0)


# --------------------------------------------------------------------------- the unbalance
@dataclass(frozen=True)
class UnbalanceSpec:
    """The residual unbalance: one of a grade, an eccentricity or a moment.

    Parameters
    ----------
    grade : float, optional
        ISO 21940-11 grade G in m/s (G6.3 -> 6.3e-3).
    eccentricity : float, optional
        Specific unbalance e in m.
    moment : float, optional
        Unbalance U = m e in kg m.
    mass : float, optional
        Rotor mass the eccentricity refers to, kg (default m of ``node``).
    node : str
        Node carrying the unbalance (default ``"i"``, the shaft).
    phase : float
        Angle of the unbalance at t = 0, rad.
    service_speed : float, optional
        Maximum service speed for a grade, Hz (default: top of the operating band).
    label : str, optional
        The grade as written (e.g. ``"G6.3"``).
    """

    grade: float | None = None
    eccentricity: float | None = None
    moment: float | None = None
    mass: float | None = None
    node: str = "i"
    phase: float = 0.0
    service_speed: float | None = None
    label: str | None = None

    def __post_init__(self):
        given = [k for k in ("grade", "eccentricity", "moment") if getattr(self, k) is not None]
        if len(given) != 1:
            raise InputError("unbalance", given or None, "exactly one of grade, eccentricity, moment")
        for k in ("grade", "eccentricity", "moment", "mass", "service_speed"):
            v = getattr(self, k)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise InputError(f"unbalance.{k}", v, "a value > 0")
        if not math.isfinite(self.phase):
            raise InputError("unbalance.phase", self.phase, "a finite angle")

    def rotor_mass(self, masses) -> float:
        if self.mass is not None:
            return self.mass
        if self.node not in masses:
            raise InputError("unbalance.node", self.node, "a node of the model, one of " + ", ".join(masses))
        return float(masses[self.node])

    def moment_kg_m(self, masses, service_speed_hz: float | None = None) -> float:
        """U = m e in kg m (a grade needs the maximum service speed, Hz)."""
        if self.moment is not None:
            return self.moment
        m = self.rotor_mass(masses)
        if self.eccentricity is not None:
            return m * self.eccentricity
        speed = self.service_speed if self.service_speed is not None else service_speed_hz
        if speed is None:
            raise InputError(
                "unbalance.service_speed",
                MISSING,
                f"the maximum service speed for grade {self.label} (service_speed in [unbalance], or an operating speed range)",
            )
        return m * self.grade / (2 * math.pi * speed)

    def describe(self) -> str:
        if self.label:
            return self.label
        if self.eccentricity is not None:
            return f"e = {self.eccentricity * 1e6:.4g} um"
        return f"U = {self.moment * 1e6:.4g} g mm"


def parse_grade(value, field_name: str = "unbalance.grade") -> tuple[float, str]:
    """``"G6.3"`` (or 6.3) -> (6.3e-3 m/s, "G6.3"), a grade of ISO 21940-11."""
    expected = "an ISO 21940-11 grade, one of " + ", ".join(f"G{g:g}" for g in ISO_GRADES)
    if isinstance(value, bool):
        raise InputError(field_name, value, expected)
    if isinstance(value, (int, float)):
        g = float(value)
    elif isinstance(value, str):
        m = re.fullmatch(r"\s*[Gg]?\s*([0-9]*\.?[0-9]+)\s*(mm/s)?\s*", value)
        if not m:
            raise InputError(field_name, value, expected)
        g = float(m.group(1))
    else:
        raise InputError(field_name, value, expected)
    if not any(abs(g - iso) < 1e-9 for iso in ISO_GRADES):
        raise InputError(field_name, value, expected)
    return g * 1e-3, f"G{g:g}"


def from_config(fields: Fields) -> UnbalanceSpec:
    """``[unbalance]``: grade | eccentricity | moment, mass, node, phase, service_speed."""
    grade = label = None
    if "grade" in fields:
        grade, label = parse_grade(fields.raw("grade"), fields.name("grade"))
    ecc = fields.quantity("eccentricity", "length", None, positive=True)
    moment = fields.quantity("moment", "mass_length", None, positive=True)
    given = [k for k, v in (("grade", grade), ("eccentricity", ecc), ("moment", moment)) if v is not None]
    if len(given) != 1:
        raise InputError(
            fields.path,
            ", ".join(given) or None,
            "exactly one of grade (e.g. 'G6.3'), eccentricity (e.g. '20 um'), moment (e.g. '500 g*mm')",
        )
    mass = fields.quantity("mass", "mass", None, positive=True)
    node = fields.string("node", "i")
    phase = fields.quantity("phase", "angle", 0.0)
    service = fields.speed("service_speed") if "service_speed" in fields else None
    return UnbalanceSpec(grade, ecc, moment, mass, node, phase, service, label)
