"""Which configuration keys are built over arrays, the rules their values must meet, and which bases allow it.

:data:`VECTOR_FIELDS` lists the vectorised keys per (section, component type)
with their range rules (the configuration reader's: a positive thickness, a
Poisson's ratio in (-1, 0.5), finite values ...); :func:`_breaks` finds the
designs that break a rule and :func:`_rule_text` says the rule in words;
:func:`why_not_vectorised` says in one line why a base and its varied keys
are not vectorised (or None when they are).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ["VECTOR_FIELDS", "why_not_vectorised"]


# range rules: (low, high, low_open, high_open, what); None = unbounded
_POSITIVE = (0.0, None, True, False)
_NONNEGATIVE = (0.0, None, False, False)
_ANY = (None, None, False, False)
_NU = (-1.0, 0.5, True, True)  # the inline nu of a layer: 0.5 excluded (config.read_layer_common)

_MATRIX_KEYS = {
    "k": _POSITIVE,
    "kx": _POSITIVE,
    "ky": _POSITIVE,
    "kxy": _ANY,
    "kyx": _ANY,
    "c": _NONNEGATIVE,
    "cx": _NONNEGATIVE,
    "cy": _NONNEGATIVE,
    "cxy": _ANY,
    "cyx": _ANY,
}

#: the inline constant material of a layer (rbh.support.layer.read_layer_common)
_MATERIAL_KEYS = {"E": _POSITIVE, "nu": _NU, "eta": _NONNEGATIVE, "bulk_modulus": _POSITIVE}
#: layers whose stiffness law is evaluated over arrays by their module's ``stiffness_array``
_LAYERS = ("compression-pad", "bushing")

#: the static checks (rbh.support.*.strains) of the layers above, evaluated by their module's ``strains_array``
_LAYER_CHECKS = {
    "compression-pad": (
        "strain",
        "compressive_strain",
        "shear_strain",
        "bond_edge_shear_strain",
        "compressive_stress_pa",
        "shear_stress_pa",
    ),
    "bushing": ("strain", "nominal_strain", "bond_shear_strain", "projected_stress_pa", "peak_pressure_pa"),
}

#: the static checks of a Hertz bearing (rbh.bearing.hertz.HertzBearing._static_report)
_HERTZ_CHECKS = (
    "hertz_dx_m",
    "hertz_dy_m",
    "tangent_deflection_m",
    "q_max_n",
    "p_max_pa",
    "static_safety_s0",
    "static_load_rating_c0_n",
    "static_equivalent_load_p0_n",
    "contact_stress_safety",
)

#: Vectorised fields: (section, component type) -> {key: range rule}.  ``masses`` has no type.
VECTOR_FIELDS: dict[tuple[str, str | None], dict[str, tuple]] = {
    ("masses", None): {"m_i": _POSITIVE, "m_o": _POSITIVE},
    ("support", "shear-pad"): {
        "thickness": _POSITIVE,
        "area": _POSITIVE,
        "E": _POSITIVE,
        "nu": _NU,
        "eta": _NONNEGATIVE,
    },
    ("support", "explicit"): {**_MATRIX_KEYS, "thickness": _POSITIVE},
    ("support", "compression-pad"): {
        "thickness": _POSITIVE,
        "width": _POSITIVE,
        "length": _POSITIVE,
        "diameter": _POSITIVE,
        **_MATERIAL_KEYS,
    },
    ("support", "bushing"): {
        "thickness": _POSITIVE,
        "length": _POSITIVE,
        "inner_radius": _POSITIVE,
        "inner_diameter": _POSITIVE,
        **_MATERIAL_KEYS,
    },
    ("bearing", "linear"): dict(_MATRIX_KEYS),
    ("bearing", "hertz"): {
        "clearance": _ANY,
        "Z": (3.0, None, False, False),
        "ball_diameter": _POSITIVE,
        "roller_diameter": _POSITIVE,
        "pitch_diameter": _POSITIVE,
        "f_inner": (0.5, None, True, False),
        "f_outer": (0.5, None, True, False),
        **{k: v for k, v in _MATRIX_KEYS.items() if k[0] == "c"},
    },
    ("load", None): {"Q": _NONNEGATIVE, "angle": _ANY},
}

#: keys that may be varied without being in the base configuration (the reader has a default or a table)
_DEFAULTED = {
    "support.eta",
    "load.Q",
    "load.angle",
    "bearing.clearance",
    "bearing.Z",
    "bearing.ball_diameter",
    "bearing.roller_diameter",
    "bearing.pitch_diameter",
    "bearing.f_inner",
    "bearing.f_outer",
}
#: a Hertz bearing's fields that change its contact constant K_n (computed once per distinct combination)
_CONTACT_KEYS = ("pitch_diameter", "f_inner", "f_outer")

#: 2x2 entries a matrix key sets.
_ENTRY = {"": ((0, 0), (1, 1)), "x": ((0, 0),), "y": ((1, 1),), "xy": ((0, 1),), "yx": ((1, 0),)}


def _rule_text(rule) -> str:
    low, high, lo_open, hi_open = rule
    parts = []
    if low is not None:
        parts.append(f"{'>' if lo_open else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if hi_open else '<='} {high:g}")
    return "a finite value" + (" " + " and ".join(parts) if parts else "")


def _breaks(values: np.ndarray, rule) -> np.ndarray:
    low, high, lo_open, hi_open = rule
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(values)
        if low is not None:
            bad |= (values <= low) if lo_open else (values < low)
        if high is not None:
            bad |= (values >= high) if hi_open else (values > high)
    return bad


def why_not_vectorised(machine, keys: Sequence[str]) -> str | None:
    """None when every key is vectorised for this machine, else why not (one line)."""
    if machine.dofs != 4:
        return f"[model] dofs = {machine.dofs!r} (only the 4-DOF model is vectorised)"
    kinds = _kinds(machine)
    if kinds["bearing"] not in ("linear", "hertz"):
        return f"bearing.model = {kinds['bearing']!r} (K_b from its own law: built design by design)"
    if kinds["bearing"] == "hertz":
        element_key = f"{machine.bearing.rolling.element}_diameter"
        wrong = [
            k
            for k in keys
            if str(k) in ("bearing.ball_diameter", "bearing.roller_diameter") and str(k) != f"bearing.{element_key}"
        ]
        if wrong:
            return f"{wrong[0]} (a {machine.bearing.rolling.element} bearing: bearing.{element_key})"
        grooves = [k for k in keys if str(k) in ("bearing.f_inner", "bearing.f_outer")]
        if grooves and machine.bearing.rolling.element != "ball":
            return f"{grooves[0]} (a groove curvature factor: ball bearings only)"
    if kinds["support"] not in ("shear-pad", "explicit", "rigid") + _LAYERS:
        return f"support.type = {kinds['support']!r} (its law is evaluated design by design)"
    s = machine.raw.get("support", {})
    for key in keys:
        section, _, name = str(key).partition(".")
        kind = kinds.get(section, "?")
        rules = VECTOR_FIELDS.get((section, kind))
        if rules is None or name not in rules:
            return f"{key} ({section} {kind!r}: vectorised keys " + _listing(section, kind) + ")"
        if kind in _LAYERS and name in _MATERIAL_KEYS and any(k in s for k in ("material", "temperature")):
            return f"{key}: the layer's material is not inline E, nu (or bulk_modulus), eta"
        value = _entry(machine.raw, key)
        if key in _DEFAULTED and value is None and not (key == "support.eta" and "material" in s):
            continue  # a default (the loss factor 0, no load, ...) or the bearing table's value: may be added
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            return f"{key} is not a single value in the base configuration"
    if kinds.get("support") == "shear-pad" and not _inline_shear_pad(machine):
        # another constant material (a table, a shipped name, inline bulk_modulus): k = G*(0) A / t
        if not machine.support.material.is_constant:
            return "the layer's material depends on frequency (solved design by design)"
        if any(str(k) in ("support.E", "support.nu", "support.eta") for k in keys):
            return "the layer's material is not inline E, nu, eta"
    if kinds.get("support") in _LAYERS:
        if not machine.support.material.is_constant:
            return "the layer's material depends on frequency (solved design by design)"
    from ...system import Coefficient2x2

    for section in ("bearing", "support"):
        comp = getattr(machine, section)
        for coef in ("stiffness", "damping"):
            c = getattr(comp, coef, None)
            if not isinstance(c, Coefficient2x2):
                continue
            if not c.is_constant:
                return f"{section}.{coef[0]} is tabulated over frequency"
            if c is not None and np.iscomplexobj(c.constant):
                return f"{section}.{coef[0]} is complex"
    return None


def _kinds(machine) -> dict[str, str | None]:
    raw = machine.raw
    return {
        "masses": None,
        "support": str(raw.get("support", {}).get("type", "shear-pad")),
        "bearing": str(raw.get("bearing", {}).get("model", "linear")),
        "load": None,
    }


def _listing(section: str, kind) -> str:
    rules = VECTOR_FIELDS.get((section, kind))
    return ", ".join(rules) if rules else "none"


def _entry(raw: Mapping[str, Any], key: str):
    node: Any = raw
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    if isinstance(node, str):
        from ...units import quantity

        try:
            return float(quantity(node, key).to_base_units().magnitude)
        except Exception:  # noqa: BLE001 - not a plain quantity: the caller treats it as not vectorisable
            return None
    return node


def _inline_shear_pad(machine) -> bool:
    """True when the shear pad's material is the paper's inline E, nu (and eta) (not a table, a name, a
    bulk modulus or a temperature)."""
    s = machine.raw.get("support", {})
    return not any(k in s for k in ("material", "temperature", "bulk_modulus")) and "nu" in s
