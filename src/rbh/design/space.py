"""The design space: varied configuration keys (variables), constraints on the metrics, and their units.

``--vary support.thickness="1 mm:10 mm"`` is a continuous :class:`Variable`
(low, high in SI), ``--vary support.material=A,B`` a categorical one;
``--constraint "margin>=0.2"`` a :class:`Constraint` with its limit in SI
(temperatures in K).  The metrics themselves are defined in
:mod:`rbh.design.batch`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..units import parse_quantity, quantity
from .batch import METRICS

__all__ = [
    "Constraint",
    "FIELD_DIMENSION",
    "LAYER_TYPES",
    "METRIC_DIMENSION",
    "METRIC_KEY",
    "Variable",
    "parse_constraint",
    "parse_vary",
]

#: dimension of each metric (for the units of a constraint's limit)
METRIC_DIMENSION = {
    "margin": "dimensionless",
    "api_margin": "dimensionless",
    "foundation_force": "force",
    "amplitude": "length",
    "static_deflection": "length",
    "strain": "dimensionless",
    "temperature": "temperature",
}
#: JSON key of each metric (its unit in the name)
METRIC_KEY = {
    "margin": "margin",
    "api_margin": "api_margin",
    "foundation_force": "foundation_force_n",
    "amplitude": "amplitude_m",
    "static_deflection": "static_deflection_m",
    "strain": "strain",
    "temperature": "temperature_c",
}

LAYER_TYPES = ("shear-pad", "compression-pad", "bushing")


@dataclass(frozen=True)
class Variable:
    """A varied configuration key: continuous (low, high in SI) or categorical (values)."""

    key: str
    low: float | None = None
    high: float | None = None
    values: tuple = ()
    unit: str = ""

    @property
    def continuous(self) -> bool:
        return self.low is not None

    @property
    def field_name(self) -> str:
        return self.key.split(".", 1)[1]


@dataclass(frozen=True)
class Constraint:
    """``metric op limit`` with the limit in SI (temperature in K)."""

    metric: str
    op: str
    limit: float
    text: str

    def violation(self, values: np.ndarray) -> np.ndarray:
        """Normalised violation (> 0 infeasible) of the metric values."""
        scale = abs(self.limit) if self.limit != 0 else 1.0
        if self.metric == "temperature":
            scale = 100.0  # K: violations of temperature limits compare on a 100 K scale
        v = np.asarray(values, dtype=float)
        with np.errstate(invalid="ignore"):
            d = (v - self.limit) if self.op == "<=" else (self.limit - v)
        return np.where(np.isnan(d), np.inf, d / scale)


#: dimension of the continuous layer fields rbh knows (others: any consistent unit, taken in SI base units)
FIELD_DIMENSION = {
    "thickness": "length",
    "length": "length",
    "width": "length",
    "inner_radius": "length",
    "area": "area",
}


def _si(text: str, option: str, field_name: str | None = None) -> tuple[float, str]:
    """A quantity in SI base units, dimension from its unit (bare numbers are SI)."""
    text = text.strip()
    dimension = FIELD_DIMENSION.get(field_name or "")
    try:
        return float(text), ""
    except ValueError:
        pass
    if dimension is not None:
        return parse_quantity(text, option, dimension), dimension
    base = quantity(text, option).to_base_units()
    return float(base.magnitude), str(base.units)


def parse_vary(text: str) -> Variable:
    """``support.thickness="1 mm:10 mm"`` (continuous) or ``support.material=A,B`` (categorical)."""
    if "=" not in text:
        raise InputError("vary", text, 'KEY=LOW:HIGH or KEY=A,B,... e.g. support.thickness="1 mm:10 mm"')
    key, value = text.split("=", 1)
    key = key.strip()
    value = value.strip().strip('"').strip("'")
    if not re.fullmatch(r"[A-Za-z_][\w]*(\.[\w-]+)+", key):
        raise InputError("vary", text, "a dotted configuration key, e.g. support.thickness")
    if ":" in value:
        lo_t, hi_t = [p.strip() for p in value.split(":", 1)]
        field_name = key.split(".", 1)[1]
        unit_written = re.sub(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?", "", hi_t).strip()
        if re.fullmatch(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?", lo_t) and unit_written:
            lo_t = f"{lo_t} {unit_written}"
        hi, unit = _si(hi_t, "vary", field_name)
        lo, unit_lo = _si(lo_t, "vary", field_name)
        if unit and unit_lo and unit != unit_lo:
            raise InputError("vary", text, "LOW and HIGH in the same dimension")
        if not key.startswith("support."):
            raise InputError(
                "vary",
                text,
                "a continuous layer key support.<field> (e.g. support.thickness); "
                "other keys take a list of values A,B,...",
            )
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
            raise InputError("vary", text, "a range 0 < LOW < HIGH")
        return Variable(key, lo, hi, unit=unit or unit_lo)
    values = tuple(v.strip() for v in value.split(",") if v.strip())
    if not values:
        raise InputError("vary", text, "KEY=A,B,... with at least one value")
    if key == "support.type":
        bad = [v for v in values if v not in LAYER_TYPES]
        if bad:
            raise InputError("vary", bad[0], "layer types among " + ", ".join(LAYER_TYPES))
    return Variable(key, values=values)


def parse_constraint(text: str) -> Constraint:
    """``"margin>=0.2"``, ``"temperature<=80 degC"``, ``"static_deflection<=0.5 mm"``."""
    m = re.fullmatch(r"\s*([a-z_]+)\s*(<=|>=)\s*(.+?)\s*", text)
    expected = (
        "METRIC<=LIMIT or METRIC>=LIMIT with METRIC one of "
        + ", ".join(METRICS)
        + ", e.g. 'margin>=0.2', 'temperature<=80 degC'"
    )
    if not m or m.group(1) not in METRICS:
        raise InputError("constraint", text, expected)
    metric, op, limit = m.groups()
    value = parse_quantity(limit, "constraint", METRIC_DIMENSION[metric])
    return Constraint(metric, op, value, text.strip())
