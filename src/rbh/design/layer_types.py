"""The base machine of each category of designs: a layer type converted, a material named.

Changing ``support.type`` keeps the layer's material, thickness and
temperature and its projected area A (a shear pad's ``area``): a
compression pad becomes one square pad of side sqrt(A) compressed along the
load (``pads_y = 1``), a bushing a sleeve of inner radius ``bushing_radius``
(default 70 mm, the examples' assumption) and length A / (2 a).
"""

from __future__ import annotations

import copy
import math

from ..config import machine_from_dict, parse_override
from ..errors import InputError
from ..units import parse_quantity
from .space import LAYER_TYPES

_COMMON_KEYS = ("material", "E", "nu", "eta", "bulk_modulus", "temperature", "allowable_strain", "damping", "omega_n")


def _convert_type(raw_support: dict, target: str, bushing_radius: float) -> dict:
    """The [support] table of ``target`` type with the same material, thickness and projected area."""
    src_type = raw_support.get("type", "shear-pad")
    out = {k: v for k, v in raw_support.items() if k in _COMMON_KEYS}
    out["type"] = target
    out["thickness"] = raw_support["thickness"]
    if src_type == target:
        return copy.deepcopy(raw_support)
    if src_type == "shear-pad":
        A = parse_quantity(raw_support["area"], "support.area", "area", positive=True)
    elif src_type == "bushing":
        a = parse_quantity(raw_support.get("inner_radius", bushing_radius), "support.inner_radius", "length")
        A = 2 * a * parse_quantity(raw_support["length"], "support.length", "length")
    elif src_type == "compression-pad":
        w = parse_quantity(raw_support["width"], "support.width", "length")
        A = w * parse_quantity(raw_support.get("length", raw_support["width"]), "support.length", "length")
    else:
        raise InputError("support.type", src_type, "a layer type (" + ", ".join(LAYER_TYPES) + ") to convert")
    if target == "shear-pad":
        out["area"] = A
    elif target == "compression-pad":
        out.update({"width": math.sqrt(A), "length": math.sqrt(A), "pads_y": 1, "pads_x": 0, "law": "thin-layer"})
    else:
        out.update({"inner_radius": bushing_radius, "length": A / (2 * bushing_radius), "law": "thin-layer"})
    if target != "shear-pad" and out.get("damping") in ("paper", "equivalent-viscous"):
        out["damping"] = "hysteretic"  # the bonded layers' laws are written for the complex modulus
    return out


def _category_machine(base_raw: dict, assignment: dict, bushing_radius: float, source, base_dir):
    """The base machine of one combination of categorical values (validated like a config file)."""
    raw = copy.deepcopy(dict(base_raw))
    support = dict(raw.get("support", {}))
    if "support.type" in assignment:
        support = _convert_type(support, assignment["support.type"], bushing_radius)
    if "support.material" in assignment:
        for k in ("E", "nu", "eta", "bulk_modulus"):
            support.pop(k, None)
        support["material"] = assignment["support.material"]
        support["damping"] = "hysteretic"  # a named material acts through its complex modulus
    raw["support"] = support
    other = [
        (k, parse_override(f"{k}={v}")[1])
        for k, v in assignment.items()
        if k not in ("support.type", "support.material")
    ]
    return machine_from_dict(raw, overrides=other, source=source, base_dir=base_dir)
