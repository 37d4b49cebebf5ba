"""Many variants of one machine built at once: component laws over arrays, stacked M, C, K.

Building a variant through the configuration (:func:`rbh.config.machine_and_system`)
parses, validates and assembles one design at a time (milliseconds each).
For the fields listed in :data:`VECTOR_FIELDS` this module does the same work
over arrays of designs:

* one range check per varied field over all designs (the rules of the
  configuration reader: a positive thickness, a Poisson's ratio in (-1, 0.5),
  finite values ...); a design that breaks one is rebuilt by the one-design
  path, which raises its usual one-line :class:`~rbh.errors.InputError`
  naming the field and the value;
* the component laws evaluated over arrays: the shear pad's eq. (6)
  (:func:`rbh.support.shear_pad.stiffness_array`), the compression pad's and
  the bushing's laws (``stiffness_array`` and ``strains_array`` of
  :mod:`rbh.support.compression_pad` and :mod:`rbh.support.bushing`), the
  viscous damping laws (:func:`rbh.support.layer.viscous_damping_array`), the
  Hertz bearing's K_b from the ring equilibrium under each design's load
  (:func:`rbh.bearing.arrays.pass_stiffness`), given 2x2 bearing and support
  coefficients, node masses, the static load;
* the stacked (N, n, n) M, C, K assembled from the links' 2x2 blocks on the
  base system's DOFs, checked together (:func:`rbh.checks.constant_systems_ok`);
* the plausibility and validity warnings of the one-design path, once per
  kind with the number of designs concerned.

Anything else (frequency-dependent layers, a material key of a
material table, a temperature, a key that is not in the base configuration,
the extended model) is not vectorised: :meth:`ArrayBuilder.reason` says why,
and the sweep builds those variants one at a time.  tests/test_variants.py
and tests/test_variants_arrays2.py check every vectorised field against the
one-design path to 1e-10 relative.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..errors import InputError, ValidityWarning

__all__ = ["ArrayBuilder", "VECTOR_FIELDS"]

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


class ArrayBuilder:
    """Stacked (M, C, K) of variants of one machine whose varied keys are all in :data:`VECTOR_FIELDS`.

    Parameters
    ----------
    machine : rbh.machine.Machine
        The validated base (its ``raw`` carries any base overrides).
    system : rbh.system.System
        The base's assembled system (its DOFs, links and static load are the variants').
    keys : sequence of str
        The varied dotted keys.
    rebuild : callable
        ``rebuild(overrides) -> (machine, system)``: the one-design path, used for a design
        that breaks a rule (it raises the user's error) or that warns (its warnings are shown).

    Use :meth:`reason` first: the builder refuses keys it cannot vectorise.
    """

    def __init__(self, machine, system, keys: Sequence[str], rebuild: Callable):
        why = self.reason(machine, keys)
        if why is not None:
            raise ValueError(f"not vectorised: {why}")
        self.machine, self.system, self.keys, self.rebuild = machine, system, tuple(keys), rebuild
        self._base = self._base_values(machine)

    # ------------------------------------------------------------------ which sweeps
    @staticmethod
    def reason(machine, keys: Sequence[str]) -> str | None:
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
        from ..system import Coefficient2x2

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

    @staticmethod
    def _base_values(machine) -> dict[str, float]:
        """The validated base values (SI) the array laws read where a key is not varied."""
        out = {"masses.m_i": float(machine.masses["i"]), "masses.m_o": float(machine.masses["o"])}
        support = machine.support
        if _kinds(machine).get("support") == "shear-pad":
            out.update({"support.thickness": float(support.thickness), "support.area": float(support.area)})
            if _inline_shear_pad(machine):
                out.update({"support.E": float(support.material.E), "support.nu": float(support.material.nu)})
        if _kinds(machine).get("support") == "explicit" and support.thickness is not None:
            out["support.thickness"] = float(support.thickness)
        if _kinds(machine)["bearing"] == "hertz":
            rolling = machine.bearing.rolling
            out.update(
                {
                    "bearing.clearance": float(rolling.clearance),
                    "bearing.Z": float(rolling.Z),
                    f"bearing.{rolling.element}_diameter": float(rolling.element_diameter),
                    "bearing.pitch_diameter": float(rolling.pitch_diameter),
                    "bearing.f_inner": float(rolling.f_inner),
                    "bearing.f_outer": float(rolling.f_outer),
                }
            )
        out["load.Q"] = float(machine.load.magnitude)
        out["load.angle"] = float(machine.load.angle)
        kind = _kinds(machine).get("support")
        if kind in _LAYERS:
            out["support.thickness"] = float(support.thickness)
            if kind == "compression-pad":
                out["support.width"] = float(support.width)
                if support.length is not None:
                    out["support.length"] = float(support.length)
            else:
                out["support.inner_radius"] = float(support.inner_radius)
                out["support.length"] = float(support.length)
            mat = support.material
            for name in ("E", "eta", "nu", "bulk_modulus"):
                v = getattr(mat, name, None)
                if v is not None:
                    out[f"support.{name}"] = float(v)
        return out

    def _layer(self, vals, N: int) -> dict:
        """The compression pad's or bushing's sizes (m) and 0 Hz moduli (E*, G*, 1/K*) of every design."""
        kind = _kinds(self.machine)["support"]
        support = self.machine.support
        base = self._base

        def get(name):
            return vals.get(f"support.{name}", base.get(f"support.{name}"))

        raw = self.machine.raw.get("support", {})
        if any(f"support.{k}" in vals for k in _MATERIAL_KEYS):
            # the inline material's moduli as rbh.material_laws.Material.moduli computes them
            E = get("E") * (1 + 1j * np.asarray(get("eta"), dtype=float))
            if "support.bulk_modulus" in base:
                K = np.asarray(get("bulk_modulus"), dtype=float)
                G = 3.0 * K * E / (9.0 * K - E)
                Kc = (1.0 / K) * np.ones_like(E)
            else:
                nu = np.asarray(get("nu"), dtype=float)
                G = E * (0.5 / (1.0 + nu))
                Kc = 3.0 * (1.0 - 2.0 * nu) / E
        else:
            m0 = support.material.moduli(0.0)
            E, G, Kc = m0.E[0], m0.G[0], m0.bulk_compliance[0]
        out = {"E": E, "G": G, "Kc": Kc, "thickness": get("thickness")}
        if kind == "compression-pad":
            width = vals.get("support.diameter", vals.get("support.width", base["support.width"]))
            if support.shape == "disc":
                length = None
            elif "support.length" in vals:
                length = vals["support.length"]
            elif "length" in raw:
                length = base["support.length"]
            else:
                length = width  # the reader's default: a square of side width
            out.update(width=width, length=length)
        else:
            a = vals["support.inner_diameter"] / 2 if "support.inner_diameter" in vals else get("inner_radius")
            out.update(inner_radius=a, length=get("length"))
        return {k: (v if v is None else np.broadcast_to(v, (N,))) for k, v in out.items()}

    def _layer_arguments(self, layer) -> dict:
        """Keyword arguments of the layer module's array laws (``stiffness_array``, ``strains_array``) after
        the moduli: the designs' geometry and the support's fixed settings."""
        support = self.machine.support
        if _kinds(self.machine)["support"] == "compression-pad":
            return dict(
                shape=support.shape,
                law=support.law,
                width=layer["width"],
                length=layer["length"],
                thickness=layer["thickness"],
                pads_x=support.pads_x,
                pads_y=support.pads_y,
            )
        return dict(
            law=support.law, inner_radius=layer["inner_radius"], thickness=layer["thickness"], length=layer["length"]
        )

    def _layer_stiffness(self, layer) -> np.ndarray:
        """Complex (k*_x, k*_y) (N, 2) of the designs' layers (their module's ``stiffness_array``)."""
        if _kinds(self.machine)["support"] == "compression-pad":
            from ..support.compression_pad import stiffness_array

            return stiffness_array(layer["E"], layer["G"], layer["Kc"], **self._layer_arguments(layer))
        from ..support.bushing import stiffness_array

        return stiffness_array(layer["G"], layer["Kc"], **self._layer_arguments(layer))

    # ------------------------------------------------------------------ the build
    def matrices(self, values: Mapping[str, np.ndarray], overrides_of: Callable[[int], list]):
        """(M, C, K), each (N, n, n), of the designs whose varied values are ``values`` (SI, (N,)): real, except K
        complex (K* = k'(1 + i eta), C = 0) for a hysteretic layer (modes then by :meth:`iterated_modes`).

        ``overrides_of(j)`` gives design j's overrides (for the one-design path).  Emits the
        plausibility and validity warnings of the one-design path (one per kind, with a count).
        """
        return self.build(values, overrides_of)[:3]

    def build(self, values: Mapping[str, np.ndarray], overrides_of: Callable[[int], list]):
        """(M, C, K, links): :meth:`matrices` and the links' 2x2 blocks with the varied values, for
        :meth:`link_checks` of the same designs (no state is kept: a builder may serve several threads)."""
        N = len(next(iter(values.values())))
        vals = {k: np.asarray(values[k], dtype=float) for k in self.keys}
        # the first design that breaks any rule (a field's range, or a rule between fields) is the one reported
        first = None  # (design, key, rule)
        for key in self.keys:
            section, _, name = key.partition(".")
            rule = VECTOR_FIELDS[(section, _kinds(self.machine).get(section))][name]
            bad = _breaks(vals[key], rule)
            if key == "bearing.Z":
                with np.errstate(invalid="ignore"):
                    bad |= vals[key] != np.round(vals[key])
            if np.any(bad) and (first is None or int(np.flatnonzero(bad)[0]) < first[0]):
                first = (int(np.flatnonzero(bad)[0]), key, rule)
        cross = self._cross_rules(vals, N)
        if np.any(cross) and (first is None or int(np.flatnonzero(cross)[0]) < first[0]):
            first = (int(np.flatnonzero(cross)[0]), None, None)
        if first is not None:
            j, key, rule = first
            if key is not None:
                self._refuse(j, key, vals[key], rule, overrides_of)
            self.rebuild(overrides_of(j))  # the one-design path raises the user's error for this design
            raise InputError("vary", dict(overrides_of(j)), "a variant the configuration reader accepts")

        def get(key):
            return vals[key] if key in vals else self._base[key]

        m_i, m_o = get("masses.m_i"), get("masses.m_o")
        blocks = {}
        warn_also = []  # (mask, text) of warnings found while building (the bearing's contact pressure)
        for link in self.system.links:
            k = link.stiffness.constant  # complex only for a hysteretic layer: K* = k'(1 + i eta), C = 0
            blocks[link.name] = (k if np.iscomplexobj(k) and np.any(k.imag) else k.real, link.damping.constant.real)
        kinds = _kinds(self.machine)
        if kinds["bearing"] == "hertz":
            if any(k.startswith(("bearing.", "load.")) for k in self.keys):
                K_b, C_b, pressure, blocks["hertz"] = self._hertz_blocks(vals, N, overrides_of)
                blocks["bearing"] = (K_b, C_b)
                warn_also.append((pressure, "the ISO 76 static limit"))
        elif any(k.startswith("bearing.") for k in self.keys):
            blocks["bearing"] = self._matrix_blocks("bearing", vals, N)
        support = self.machine.support
        if kinds.get("support") == "shear-pad" and any(k.startswith(("support.", "masses.")) for k in self.keys):
            # the viscous laws tune to the masses (omega_n = sqrt(k / m)): a mass changes C_pu too
            from ..support.shear_pad import stiffness_array

            if _inline_shear_pad(self.machine):
                eta = vals.get("support.eta", float(support.material.eta))
                k0 = stiffness_array(
                    get("support.E"), get("support.nu"), eta, get("support.thickness"), get("support.area")
                )
            else:  # ShearPad.stiffness_from_moduli with the material's 0 Hz G*
                k = support.material.moduli(0.0).G[0] * (np.asarray(get("support.area")) / get("support.thickness"))
                k0 = np.stack([k, k], axis=-1)
            k0 = np.broadcast_to(k0, (N, 2))
            blocks["support"] = _layer_blocks(k0, support, m_i, m_o)
        elif kinds.get("support") == "explicit" and any(k.startswith("support.") for k in self.keys):
            blocks["support"] = self._matrix_blocks("support", vals, N)
        elif kinds.get("support") in _LAYERS and any(k.startswith(("support.", "masses.")) for k in self.keys):
            layer = self._layer(vals, N)
            k0 = self._layer_stiffness(layer)
            blocks["support"] = _layer_blocks(k0, support, m_i, m_o)
            blocks["layer"] = layer
        M, C, K = self._assemble(blocks, {"i": m_i, "o": m_o}, N)
        from ..checks import constant_systems_ok

        bad = np.flatnonzero(~constant_systems_ok(M, C, K))
        if bad.size:
            self.rebuild(overrides_of(int(bad[0])))  # raises the InputError naming the field
            raise InputError("vary", dict(overrides_of(int(bad[0]))), "a variant with finite, representable matrices")
        self._warn(vals, N, overrides_of, warn_also)
        return M, C, K, {"blocks": blocks, "values": vals}

    def _hertz_blocks(self, vals, N: int, overrides_of):
        """(K_b, C_b, pressure, state) of a Hertz bearing's designs: K_b, C_b (N, 2, 2) (the pass-mean tangent
        stiffness under each design's load, or at the cage angle), the designs (N,) above the ISO 76 contact
        pressure, and the static state (load, deflection by the bearing's law, Q_max, p_max, C0) for
        :meth:`static_displacements` and :meth:`link_checks`."""
        from dataclasses import replace

        from ..bearing.arrays import pass_stiffness

        bearing = self.machine.bearing
        rolling = bearing.rolling
        dkey = f"bearing.{rolling.element}_diameter"

        varied = ("load.Q", "load.angle", "bearing.Z", dkey, "bearing.clearance") + tuple(
            f"bearing.{k}" for k in _CONTACT_KEYS
        )
        if N > 1 and not any(k in vals for k in varied):
            # only C_b (or other sections) varied: the base bearing's state for every design
            K1, _, p1, st1 = self._hertz_blocks({}, 1, overrides_of)
            state = {k: (v if np.isscalar(v) else np.broadcast_to(v, (N,) + np.shape(v)[1:])) for k, v in st1.items()}
            return np.broadcast_to(K1, (N, 2, 2)), self._hertz_damping(vals, N), np.broadcast_to(p1, (N,)), state

        def get(key):
            return np.broadcast_to(vals.get(key, self._base[key]), (N,))

        Z, D, clearance = get("bearing.Z"), get(dkey), get("bearing.clearance")
        load = self.carried_loads(vals, N)
        dm, fi, fo = (get(f"bearing.{k}") for k in _CONTACT_KEYS)  # the rules between them: checked in build
        # K_n depends on the element diameter, pitch diameter and groove factors among the varied fields:
        # computed once per distinct combination (the contact constants' elliptic integrals)
        geometry = np.stack([D, dm, fi, fo], axis=-1)
        uniq, inverse = np.unique(geometry, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        base_geometry = (rolling.element_diameter, rolling.pitch_diameter, rolling.f_inner, rolling.f_outer)
        bearings = [
            rolling
            if tuple(g) == base_geometry
            else replace(
                rolling,
                element_diameter=float(g[0]),
                pitch_diameter=float(g[1]),
                f_inner=float(g[2]),
                f_outer=float(g[3]),
            )
            for g in uniq
        ]
        K_n = np.array([b.K_n for b in bearings])[inverse]
        res = pass_stiffness(
            load,
            Z.astype(np.int64),
            K_n,
            rolling.exponent,
            0.5 * clearance,
            rolling.contact_angle,
            D,
            cage_angle=bearing.cage_angle,
            samples=bearing.cage_samples,
            basis="mean" if bearing.cage_angle is None else "cage_angle",
        )
        if not res["converged"].all():
            j = int(np.flatnonzero(~res["converged"])[0])
            ov = dict(overrides_of(j))
            field = next((k for k in self.keys if k.startswith(("load.", "bearing."))), "load.Q")
            raise InputError(
                field,
                ov.get(field, float(get(field)[j]) if field in self._base else None),
                f"a value at which the Hertz contact equilibrium converges (design {j} of the chunk, {ov}, "
                f"did not in 200 Newton steps: a load far below or above the bearing's range)",
            )
        # the contact-pressure check of the one-design link: a mask of the designs above the ISO 76 limit
        q_max = res["q_max"].max(axis=1)
        p_max = np.empty(N)
        q_limit = np.empty(N)  # the element load at the ISO 76 pressure (RollingBearing.static_load_rating)
        power = 3.0 if rolling.element == "ball" else 2.0
        for g, b in enumerate(bearings):
            sel = inverse == g
            p_max[sel] = b.max_pressure(q_max[sel])
            q_limit[sel] = (b.pressure_limit / float(b.max_pressure(1.0))) ** power
        from ..bearing.distribution import drop_round_off
        from ..bearing.rolling import ISO76_LOAD_FACTOR

        d = res["displacement"]
        state = {
            "load": load,
            "K_b": res["K_b"],
            # the static law (HertzBearing.static_deflection): the pass mean, or the equilibrium at the cage angle
            "deflection": drop_round_off(d.mean(axis=1)) if bearing.cage_angle is None else d[:, 0],
            "reference": d[:, 0],
            "q_max": q_max,
            "p_max": p_max,
            "C0": Z * math.cos(rolling.contact_angle) * q_limit / ISO76_LOAD_FACTOR,
            "power": power,
        }
        return res["K_b"], self._hertz_damping(vals, N), p_max > rolling.pressure_limit, state

    def _hertz_damping(self, vals, N: int) -> np.ndarray:
        """C_b (N, 2, 2) of a Hertz bearing: the given damping with the designs' c keys."""
        C = np.broadcast_to(self.machine.bearing.damping.constant.real, (N, 2, 2)).copy()
        for key, v in vals.items():
            sec, _, name = key.partition(".")
            if sec == "bearing" and name in _MATRIX_KEYS:
                for i, j in _ENTRY[name[1:]]:
                    C[:, i, j] = v
        return C

    def carried_loads(self, vals, N: int) -> np.ndarray:
        """The static load each design's bearing carries, (N, 2) N (:meth:`rbh.machine.Machine.point`)."""
        Q = np.broadcast_to(vals.get("load.Q", self._base["load.Q"]), (N,))
        angle = np.broadcast_to(vals.get("load.angle", self._base["load.angle"]), (N,))
        if self.machine.load.node != "i":
            return np.zeros((N, 2))
        return self._load_vectors(Q, angle)

    @staticmethod
    def _load_vectors(Q, angle) -> np.ndarray:
        fx, fy = Q * np.cos(angle), Q * np.sin(angle)
        # rbh.machine.StaticLoad.vector: round-off of cos(pi/2) is not a load
        fx = np.where(np.abs(fx) < 1e-12 * Q, 0.0, fx)
        fy = np.where(np.abs(fy) < 1e-12 * Q, 0.0, fy)
        return np.stack([fx, fy], axis=-1)

    def iterated_modes(self, M, C, K, overrides_of) -> dict:
        """Modes (``f_n_hz``, ``f_d_hz``, ``zeta`` (N, n)) of designs with a hysteretic layer (a constant complex K).

        The batched per-mode iteration of the one-at-a-time path (:func:`rbh.analysis.batch.iterated_modes`:
        storage stiffness Re K, damping C + Im K / omega_r at each mode's own frequency), on the stacked
        matrices; a design it does not settle goes through :func:`rbh.modal` (rebuilt by the one-design path),
        as there.
        """
        from ..analysis import batch
        from ..analysis.modal import modal

        N, n = M.shape[:2]

        def evaluate(omega):
            shape = (N, omega.shape[1], n, n)
            return np.broadcast_to(K[:, None], shape), np.broadcast_to(C[:, None], shape)

        res = batch.iterated_modes(M, evaluate)
        out = {k: np.array(res[k]) for k in ("f_n_hz", "f_d_hz", "zeta")}
        for j in np.flatnonzero(~res["ok"]):
            r = modal(self.rebuild(overrides_of(int(j)))[1])
            k = min(len(r.modes), n)
            for name in out:
                out[name][j] = np.nan
                out[name][j, :k] = getattr(r, name)[:k]
        return out

    def _hertz_state(self, links, N: int) -> dict:
        """The Hertz bearing's static state of a :meth:`build`'s designs (the base's, broadcast, when neither
        the bearing nor the load is varied)."""
        state = links["blocks"].get("hertz")
        if state is None:
            state = self._hertz_blocks({}, 1, lambda j: [])[3]
            state = {k: (v if np.isscalar(v) else np.broadcast_to(v, (N,) + np.shape(v)[1:])) for k, v in state.items()}
        return state

    def static_displacements(self, K, links) -> np.ndarray:
        """Static displacements (N, n) of the designs of a :meth:`build`, m: K(0) q = f, or with a Hertz bearing
        the chain i -> bearing -> o -> support carrying the load by the bearing's own law (its secant, as
        :func:`rbh.analysis.static.static` solves it: the first step of its Newton iteration is exact there)."""
        from ..analysis import batch

        f = self.static_forces(links)
        if _kinds(self.machine)["bearing"] != "hertz":
            return batch.static_deflection(np.real(K), f)  # a hysteretic layer: its storage stiffness at 0 Hz
        N = K.shape[0]
        s = self.system
        st = self._hertz_state(links, N)
        Ks = np.broadcast_to(np.real(links["blocks"]["support"][0]), (N, 2, 2))
        Q = st["load"]
        q = np.zeros((N, s.n))
        q_o = np.linalg.solve(Ks, Q[:, :, None])[:, :, 0]
        io = s.dofs.index("x_i"), s.dofs.index("x_o")
        q[:, io[1] : io[1] + 2] = q_o
        q[:, io[0] : io[0] + 2] = q_o + st["deflection"]
        return q

    def _hertz_checks(self, links, N: int) -> dict:
        """:meth:`rbh.bearing.hertz.HertzBearing._static_report` of every design (NaN where it has no value)."""
        st = self._hertz_state(links, N)
        rolling = self.machine.bearing.rolling
        Q = st["load"]
        W = np.hypot(Q[:, 0], Q[:, 1])
        tangent = np.linalg.solve(st["K_b"], Q[:, :, None])[:, :, 0]
        loaded = W != 0
        with np.errstate(divide="ignore", invalid="ignore"):
            out = {
                "hertz_dx_m": st["reference"][:, 0],
                "hertz_dy_m": st["reference"][:, 1],
                "tangent_deflection_m": np.hypot(tangent[:, 0], tangent[:, 1]),
                "q_max_n": st["q_max"],
                "p_max_pa": st["p_max"],
                "static_safety_s0": np.where(loaded, st["C0"] / W, np.nan),
                "static_load_rating_c0_n": np.where(loaded, st["C0"], np.nan),
                "static_equivalent_load_p0_n": np.where(loaded, W, np.nan),
                "contact_stress_safety": np.where(
                    loaded & (st["p_max"] != 0), (rolling.pressure_limit / st["p_max"]) ** st["power"], np.nan
                ),
            }
        return {k: np.broadcast_to(v, (N,)).astype(float) for k, v in out.items()}

    def static_forces(self, links) -> np.ndarray:
        """Static load vectors (N, n) of the designs of a :meth:`build` on the system's DOFs, N."""
        vals = links["values"]
        s = self.system
        f = s.static_force()
        if not any(k.startswith("load.") for k in vals):
            return f
        N = len(next(iter(vals.values())))
        Q = np.broadcast_to(vals.get("load.Q", self._base["load.Q"]), (N,))
        angle = np.broadcast_to(vals.get("load.angle", self._base["load.angle"]), (N,))
        out = np.zeros((N, s.n))
        node = self.machine.load.node
        xy = self._load_vectors(Q, angle)
        for c, axis in enumerate("xy"):
            dof = f"{axis}_{node}"
            if dof in s.dofs:
                out[:, s.dofs.index(dof)] += xy[:, c]
        return out

    def _layer_warnings(self, vals, N: int) -> list:
        return _layer_warning_masks(self, vals, N)

    def _cross_rules(self, vals, N: int) -> np.ndarray:
        """Designs (N,) that break a rule between fields: a layer's inline 9 K > E (1 + eta^2) (a positive G'),
        a Hertz bearing's geometry (:meth:`_hertz_rules`)."""
        bad = np.zeros(N, dtype=bool)
        if "support.bulk_modulus" in self._base and any(f"support.{k}" in vals for k in _MATERIAL_KEYS):

            def get(name):
                return np.broadcast_to(vals.get(f"support.{name}", self._base.get(f"support.{name}", 0.0)), (N,))

            E, eta, K = get("E"), get("eta"), get("bulk_modulus")
            with np.errstate(invalid="ignore"):
                bad |= ~(9.0 * K > E * (1.0 + eta**2))
        if _kinds(self.machine)["bearing"] == "hertz" and any(k.startswith(("bearing.", "load.")) for k in vals):
            bad |= self._hertz_rules(vals, N)
        return bad

    def _hertz_rules(self, vals, N: int) -> np.ndarray:
        """The reader's rules between a Hertz bearing's fields (rbh.bearing.rolling.RollingBearing._validate, and
        no load without a preload): designs (N,) that break one."""
        rolling = self.machine.bearing.rolling

        def get(key):
            return np.broadcast_to(vals.get(key, self._base[key]), (N,))

        Z, D, clearance = get("bearing.Z"), get(f"bearing.{rolling.element}_diameter"), get("bearing.clearance")
        dm, fi, fo = (get(f"bearing.{k}") for k in _CONTACT_KEYS)
        load = self.carried_loads(vals, N)
        with np.errstate(invalid="ignore"):
            bad = (D >= dm) | (D >= dm * np.sin(np.pi / Z))
            if rolling.element == "ball":
                bad |= np.abs(clearance) >= 2 * (fi + fo - 1) * D
            else:
                bad |= np.abs(clearance) >= 0.1 * D
            bad |= (np.hypot(load[:, 0], load[:, 1]) == 0) & (clearance >= 0)  # no loaded element: K_b undefined
        return bad

    def _matrix_blocks(self, section: str, vals, N: int):
        base = getattr(self.machine, section)
        K = np.broadcast_to(base.stiffness.constant.real, (N, 2, 2)).copy()
        C = np.broadcast_to(base.damping.constant.real, (N, 2, 2)).copy()
        for key, v in vals.items():
            sec, _, name = key.partition(".")
            if sec != section or name not in _MATRIX_KEYS:
                continue
            target = K if name[0] == "k" else C
            for i, j in _ENTRY[name[1:]]:
                target[:, i, j] = v
        return K, C

    def _assemble(self, blocks, masses, N: int):
        s = self.system
        n = s.n
        M = np.zeros((N, n, n))
        for j, dof in enumerate(s.dofs):
            M[:, j, j] = masses[dof.split("_", 1)[1]]
        C = np.zeros((N, n, n))
        K = np.zeros((N, n, n), dtype=complex if any(np.iscomplexobj(blocks[lk.name][0]) for lk in s.links) else float)
        for link in s.links:
            sa, sb = s._node_slice(link.a), s._node_slice(link.b)
            for out, blk in zip((K, C), blocks[link.name]):
                if sa is not None:
                    out[:, sa, sa] += blk
                if sb is not None:
                    out[:, sb, sb] += blk
                if sa is not None and sb is not None:
                    out[:, sa, sb] -= blk
                    out[:, sb, sa] -= blk
        return M, C, K

    def _refuse(self, j: int, key: str, values: np.ndarray, rule, overrides_of) -> None:
        self.rebuild(overrides_of(j))  # the one-design path raises the user's error for this design
        raise InputError(key, float(values[j]), _rule_text(rule))  # the same rule, should the reader not refuse

    # ------------------------------------------------------------------ static checks
    def covers(self, link_checks) -> bool:
        """True when :meth:`link_checks` evaluates every (link, check) of ``link_checks``."""
        if _kinds(self.machine)["bearing"] == "hertz" and not self._hertz_chain():
            return False  # the static deflection of a Hertz bearing is its nonlinear law (rbh.static)
        return all(c in self._check_names() for c in link_checks)

    def _hertz_chain(self) -> bool:
        """True for the 4-DOF chain i -(bearing)- o -(support)- foundation with the load on i (statically determinate)."""
        s = self.system
        ends = {link.name: (link.a, link.b) for link in s.links}
        return (
            ends == {"bearing": ("i", "o"), "support": ("o", None)}
            and self.machine.load.node == "i"
            and not s.fixed
            and set(s.dofs) == {"x_i", "y_i", "x_o", "y_o"}
        )

    def _check_names(self) -> set:
        hertz = set()
        if _kinds(self.machine)["bearing"] == "hertz":
            hertz = {("bearing", k) for k in _HERTZ_CHECKS}
        return hertz | self._support_check_names()

    def _support_check_names(self) -> set:
        kind = _kinds(self.machine).get("support")
        if kind == "shear-pad":
            return {("support", "strain"), ("support", "stress_pa"), ("support", "allowable_strain")}
        if kind == "explicit" and self.machine.support.thickness is not None:
            return {("support", "strain")}
        if kind in _LAYERS:
            return {("support", name) for name in _LAYER_CHECKS[kind] + ("allowable_strain",)}
        return set()

    def link_checks(self, deflection: Mapping[str, np.ndarray], links: Mapping) -> dict:
        """The static checks of the links (:meth:`rbh.support.layer.Layer.static_report`) of the designs of a
        :meth:`build` (``links``, its fourth value), from each link's deflection (N, 2) in m; warns (once, with a
        count) where the design strain exceeds the allowable strain."""
        kind = _kinds(self.machine).get("support")
        out = {}
        if _kinds(self.machine)["bearing"] == "hertz" and "bearing" in deflection:
            N = deflection["bearing"].shape[0]
            out.update({("bearing", k): v for k, v in self._hertz_checks(links, N).items()})
        if "support" not in deflection:
            return out
        d = deflection["support"]
        mag = np.hypot(d[:, 0], d[:, 1])
        N = d.shape[0]

        def get(key):
            return np.broadcast_to(links["values"].get(key, self._base.get(key, np.nan)), (N,))

        if kind == "shear-pad":
            Kb = np.broadcast_to(np.real(links["blocks"]["support"][0]), (N, 2, 2))
            F = np.einsum("nij,nj->ni", Kb, d)
            strain = mag / get("support.thickness")
            allowable = float(self.machine.support.allowable_strain)
            out[("support", "strain")] = strain
            out[("support", "stress_pa")] = np.hypot(F[:, 0], F[:, 1]) / get("support.area")
            out[("support", "allowable_strain")] = np.full(N, allowable)
            over = strain > allowable
            if np.any(over):
                j = int(np.flatnonzero(over)[0])
                count = int(over.sum())
                warnings.warn(
                    (f"{count} warnings like this one in {N} designs: " if count > 1 else "")
                    + f"support ({kind}): static design strain {strain[j]:.4g} exceeds the allowable strain "
                    f"{allowable:g} (polyurethane creeps under sustained strain and heats under vibration; set "
                    "support.allowable_strain to change the limit)",
                    ValidityWarning,
                    stacklevel=3,
                )
        elif kind == "explicit" and self.machine.support.thickness is not None:
            out[("support", "strain")] = mag / get("support.thickness")
        elif kind in _LAYERS:
            support = self.machine.support
            layer = links["blocks"].get("layer") or self._layer({}, N)
            Kb = np.broadcast_to(np.real(links["blocks"]["support"][0]), (N, 2, 2))
            if kind == "compression-pad":
                from ..support.compression_pad import strains_array

                checks = strains_array(d, layer["E"], layer["G"], layer["Kc"], **self._layer_arguments(layer))
            else:
                from ..support.bushing import strains_array

                F = np.einsum("nij,nj->ni", Kb, d)
                checks = strains_array(d, F, layer["G"], layer["Kc"], **self._layer_arguments(layer))
            allowable = float(support.allowable_strain)
            out.update({("support", k): v for k, v in checks.items()})
            out[("support", "allowable_strain")] = np.full(N, allowable)
            self._warn_strain(checks["strain"], allowable, kind, N)
        return out

    def _warn_strain(self, strain, allowable: float, kind: str, N: int) -> None:
        over = strain > allowable
        if np.any(over):
            j = int(np.flatnonzero(over)[0])
            count = int(over.sum())
            warnings.warn(
                (f"{count} warnings like this one in {N} designs: " if count > 1 else "")
                + f"support ({kind}): static design strain {strain[j]:.4g} exceeds the allowable strain "
                f"{allowable:g} (polyurethane creeps under sustained strain and heats under vibration; set "
                "support.allowable_strain to change the limit)",
                ValidityWarning,
                stacklevel=4,
            )

    # ------------------------------------------------------------------ warnings
    def _warn(self, vals, N: int, overrides_of, more=()) -> None:
        """The one-design path's warnings, shown once per kind: its text for the first design, and a count."""
        from ..plausibility import PLAUSIBLE

        dims = {"thickness": "length", "m_i": "mass", "m_o": "mass", "E": "pressure", "area": "area"}
        masks = []
        for key, v in vals.items():
            name = key.rsplit(".", 1)[-1]
            rule = PLAUSIBLE.get((name, dims.get(name, "")))
            if rule is not None and (key.startswith("support.") or key.startswith("masses.")):
                if (
                    key.startswith("support.")
                    and _kinds(self.machine).get("support") == "explicit"
                    and name != "thickness"
                ):
                    continue
                masks.append(~((rule[0] <= v) & (v <= rule[1])))
            if key == "support.nu":
                masks.append(v < 0)  # ConstantMaterial: an auxetic layer warns
        if _kinds(self.machine).get("support") == "shear-pad" and (
            "support.thickness" in vals or "support.area" in vals
        ):
            t = vals.get("support.thickness", self._base["support.thickness"])
            a = vals.get("support.area", self._base["support.area"])
            masks.append(np.broadcast_to(t > np.sqrt(a), (N,)))
        # (mask, text): a design of the mask is rebuilt and only its warnings containing the text are shown
        masks = [(m, None) for m in masks] + list(more)
        if "bearing.clearance" in vals or ("bearing.ball_diameter" in vals or "bearing.roller_diameter" in vals):
            from ..plausibility import CLEARANCE_SHARE

            rolling = self.machine.bearing.rolling
            c = np.broadcast_to(vals.get("bearing.clearance", self._base["bearing.clearance"]), (N,))
            D = vals.get(f"bearing.{rolling.element}_diameter", rolling.element_diameter)
            low, high, _ = PLAUSIBLE[("clearance", "length")]
            if "bearing.clearance" in vals:
                masks.append((~((low <= c) & (c <= high)), "outside the plausible range"))
            masks.append((np.abs(c) > CLEARANCE_SHARE * D, "of the rolling element's diameter"))
        if _kinds(self.machine).get("support") in _LAYERS and any(k.startswith("support.") for k in vals):
            masks += self._layer_warnings(vals, N)
        for mask, match in masks:
            mask = np.broadcast_to(mask, (N,))
            count = int(np.count_nonzero(mask))
            if not count:
                continue
            j = int(np.flatnonzero(mask)[0])
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                self.rebuild(overrides_of(j))
            for w in caught:
                text = str(w.message)
                if match is not None and match not in text:
                    continue
                if count > 1:
                    text = f"{count} warnings like this one in {N} designs: {text}"
                warnings.warn(text, w.category, stacklevel=3)


def _layer_warning_masks(builder, vals, N: int) -> list:
    """(mask, text) of the warnings a compression pad or bushing design gives (plausibility and validity)."""
    support = builder.machine.support
    kind = _kinds(builder.machine)["support"]
    raw = builder.machine.raw.get("support", {})
    layer = builder._layer(vals, N)
    t = layer["thickness"]
    out = []
    if "support.thickness" in vals or any(
        f"support.{k}" in vals for k in ("width", "length", "diameter", "inner_radius")
    ):
        # rbh.plausibility: a layer thicker than a size the configuration gives
        sizes = [
            layer[k]
            for k in ("width", "length", "inner_radius")
            if k in layer and layer[k] is not None and (k in raw or (k == "width" and "diameter" in raw))
        ]
        if kind == "bushing" and "inner_radius" not in raw:
            sizes = [layer["length"]] if "length" in raw else []
        if sizes:
            out.append((np.any([t > z for z in sizes], axis=0), "a layer thicker than its own size"))
    if "support.bulk_modulus" in vals or ("support.bulk_modulus" in builder._base and "support.E" in vals):
        K = np.broadcast_to(vals.get("support.bulk_modulus", builder._base["support.bulk_modulus"]), (N,))
        out.append((3.0 * K < np.real(layer["E"]), "negative Poisson's ratio"))
    if kind == "compression-pad":
        from ..support.compression_pad import LAW_TOLERANCE, apparent_modulus_array

        w, L = layer["width"], layer["length"]
        S = w / (4 * t) if support.shape == "disc" else w * L / (2 * (w + L) * t)
        args = (layer["E"], layer["G"], layer["Kc"], support.shape, w, L, t)
        gl = apparent_modulus_array("gent-lindley", *args).real
        tl = apparent_modulus_array("thin-layer", *args).real
        out.append((S < 1, "shape factor S"))
        out.append((np.abs(gl / tl - 1) > LAW_TOLERANCE, "Gent-Lindley modulus differs"))
    else:
        from ..support import bushing as bu

        a, L = layer["inner_radius"], layer["length"]
        if support.law == "long":
            fin = bu.thin_layer_bush_stiffness(layer["G"], layer["Kc"], a, t, L).real
            inf = bu.thin_layer_bush_stiffness(layer["G"], layer["Kc"], a, t, L, infinite=True).real
            out.append((1 - fin / inf > bu.END_TOLERANCE, "ignores the free ends"))
        else:
            out.append((t / a > bu.THIN_RADIUS_LIMIT, "not a thin layer"))
            out.append((t / L > bu.THIN_LENGTH_LIMIT, "too short for thin-layer theory"))
    return out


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
        from ..units import quantity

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


def _layer_blocks(k0, support, m_i, m_o):
    """(K, C) (N, 2, 2) of a layer from its complex (k*_x, k*_y) (N, 2): k* itself with C = 0 (``hysteretic``),
    or Re k* with the viscous law's C (:func:`rbh.support.layer.viscous_damping_array`)."""
    if support.damping_law == "hysteretic":
        return _diag(k0), np.zeros(k0.shape[:-1] + (2, 2))
    from ..support.layer import viscous_damping_array

    return _diag(k0.real), _diag(viscous_damping_array(k0, support.damping_law, support.omega_n, m_i, m_o))


def _diag(k: np.ndarray) -> np.ndarray:
    """(N, 2) -> (N, 2, 2) diagonal."""
    out = np.zeros(k.shape[:-1] + (2, 2), dtype=k.dtype)
    out[..., 0, 0], out[..., 1, 1] = k[..., 0], k[..., 1]
    return out


#: The last plan and its builder: the chunks of one serial sweep share the base's validation (a plan is immutable).
_LAST: list = [None, None]


def forget() -> None:
    """Drop the cached builder of the last plan (a large sweep's override lists are not kept alive)."""
    _LAST[:] = [None, None]


def builder_for(plan) -> "ArrayBuilder | None":
    """The array builder of a sweep plan, or None when its varied keys are not all vectorised."""
    if _LAST[0] is plan:
        return _LAST[1]
    builder = _builder_for(plan)
    _LAST[:] = [plan, builder]
    return builder


def _builder_for(plan) -> "ArrayBuilder | None":
    from ..config import machine_and_system

    d = plan.description
    base_dir = None if d.base_dir is None else Path(d.base_dir)
    machine, system = d.machine_and_system()
    if ArrayBuilder.reason(machine, plan.keys) is not None:
        return None

    def rebuild(overrides):
        return machine_and_system(d.raw, overrides, d.source, base_dir)

    return ArrayBuilder(machine, system, plan.keys, rebuild)


def design_values(plan, start: int, stop: int) -> dict[str, np.ndarray]:
    """SI values (stop - start,) of every varied key for designs start..stop-1 (row-major grid)."""
    idx = np.arange(start, stop)
    if plan.mode == "grid":
        sub = np.unravel_index(idx, plan.shape)
        return {k: np.asarray(c, dtype=float)[s] for k, c, s in zip(plan.keys, plan.coords, sub)}
    return {k: np.asarray(c, dtype=float)[idx] for k, c in zip(plan.keys, plan.coords)}
