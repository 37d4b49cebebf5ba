"""What UFF dataset 58 codes mean: data types, unit labels and the FRF kinds they imply.

The specification's ordinate data types (8 displacement, 11 velocity, 12
acceleration, 13 force, 17 time, 18 frequency), the FRF kind each response
quantity gives (receptance, mobility, accelerance), the SI unit labels rbh
writes, and the SI factor or FRF kind read from a file's axis unit labels
(``m/s2``, ``g``, ``mm``, ``(m/s2)/N`` ...).
"""

from __future__ import annotations

import re

from ...errors import InputError
from ..signals import signal_unit

__all__ = ["DEFAULT_NODES"]


#: Default UFF node numbers of the model's nodes (x -> direction 1, y -> direction 2).
DEFAULT_NODES = {"i": 1, "o": 2, "r": 3, "c": 4}


_SPEC = {"displacement": 8, "velocity": 11, "acceleration": 12, "force": 13, "time": 17, "frequency": 18}
_SPEC_QUANTITY = {8: "displacement", 11: "velocity", 12: "acceleration", 13: "force"}
_KIND_QUANTITY = {"receptance": "displacement", "mobility": "velocity", "accelerance": "acceleration"}
_QUANTITY_KIND = {v: k for k, v in _KIND_QUANTITY.items()}
_UNIT_LABEL = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2", "force": "N"}
_LENGTH_EXP = {"displacement": 1, "velocity": 1, "acceleration": 1, "force": 0}


def _label(text) -> str | None:
    text = (text or "").strip()
    if not text or text.upper() == "NONE":
        return None
    return re.sub(r"([A-Za-z])(\d)\b", r"\1^\2", text)  # m/s2 -> m/s^2


def _unit_factor(label, quantity: str, field_name: str) -> float | None:
    """SI factor from an axis units label, or None when the label says nothing (NONE / blank)."""
    text = _label(label)
    if text is None:
        return None
    return signal_unit(text, field_name, (quantity,))[1]


def _frf_unit_factor(ds, kind: str, field_name: str) -> float | None:
    """SI factor of an FRF from its unit labels, or None if unlabelled.

    The numerator label is a response unit (``m/s2``) with the denominator
    label a force unit (``N``); some systems put the whole FRF unit in the
    numerator label (``(m/s2)/N``) instead: both are read.
    """
    from ...units import unit_factor

    quantity = _KIND_QUANTITY[kind]
    num, den = _label(ds.get("ordinate_axis_units_lab")), _label(ds.get("orddenom_axis_units_lab"))
    if num is None and den is None:
        return None
    try:
        n = _unit_factor(num, quantity, field_name) if num is not None else 1.0
    except InputError:
        if den is not None:
            raise
        si = {"displacement": "m/N", "velocity": "m/s/N", "acceleration": "m/s**2/N"}[quantity]
        return unit_factor(num, {quantity: si}, field_name, f"an FRF unit of {quantity} per force (e.g. {si})")[1]
    d = _unit_factor(den, "force", field_name) if den is not None else 1.0
    return n / d


def _kind_from_labels(ds) -> str | None:
    """The kind an FRF's unit labels imply (``m/s2`` over ``N`` -> accelerance), or None."""
    from ...units import unit_factor

    num, den = _label(ds.get("ordinate_axis_units_lab")), _label(ds.get("orddenom_axis_units_lab"))
    if num is None:
        return None
    text = num if den is None else f"({num})/({den})"
    try:
        kind, _ = unit_factor(
            text,
            {"receptance": "m/N", "mobility": "m/s/N", "accelerance": "m/s**2/N"},
            "ordinate_axis_units_lab",
            "an FRF unit",
        )
    except InputError:  # garbage or another dimension: the labels then do not tell
        return None
    return kind
