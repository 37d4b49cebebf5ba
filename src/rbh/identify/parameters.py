"""Physical parameters that a fit can vary, and how each one enters the model.

A parameter set maps values onto the machine *without re-reading the
configuration*: component dataclasses are replaced (masses, the
polyurethane pad's E, A, t, eta — so that the pad's own damping law follows
its stiffness) and link coefficients are scaled or replaced on the assembled
system (bearing K_b, C_b; the support's K_pu, C_pu for other support types).

=========  =======  =========================================================
name       unit     meaning
=========  =======  =========================================================
k_pu       N/m      support (layer) stiffness; shear pad: sets the area A = k t / G
E          Pa       layer Young's modulus (shear pad)
area       m^2      layer support area A (shear pad)
thickness  m        layer thickness t (shear pad)
eta        -        layer loss factor (shear pad; enters through its damping law)
c_pu       N s/m    support viscous damping, replacing the layer's law (isotropic)
k_b        N/m      bearing stiffness K_b (scales the whole 2x2, at 0 Hz)
k_bx, k_by N/m      bearing stiffness in x or y only
c_b        N s/m    bearing viscous damping C_b
m_i, m_o   kg       shaft + inner ring, outer ring + housing masses
=========  =======  =========================================================

Coefficients that depend on frequency are scaled as a whole; the value
reported is the mean diagonal at 0 Hz.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from typing import Mapping, Sequence

import numpy as np

from ..errors import InputError, RbhWarning
from ..machine import Machine
from ..materials import ConstantMaterial
from ..components import LayerSupport, ScaledLaw
from ..system import Coefficient2x2, System, _EntryScaled

__all__ = ["PARAMETERS", "ParameterSpec", "Parameterisation", "check_parameter_set"]


@dataclass(frozen=True)
class ParameterSpec:
    name: str
    unit: str
    description: str
    positive: bool = True


PARAMETERS: dict[str, ParameterSpec] = {
    p.name: p
    for p in (
        ParameterSpec("k_pu", "N/m", "support (layer) stiffness K_pu"),
        ParameterSpec("E", "Pa", "layer Young's modulus"),
        ParameterSpec("area", "m^2", "layer support area A"),
        ParameterSpec("thickness", "m", "layer thickness t"),
        ParameterSpec("eta", "-", "layer loss factor"),
        ParameterSpec("c_pu", "N*s/m", "support viscous damping C_pu"),
        ParameterSpec("k_b", "N/m", "bearing stiffness K_b"),
        ParameterSpec("k_bx", "N/m", "bearing stiffness K_b in x"),
        ParameterSpec("k_by", "N/m", "bearing stiffness K_b in y"),
        ParameterSpec("c_b", "N*s/m", "bearing viscous damping C_b"),
        ParameterSpec("m_i", "kg", "shaft + inner ring mass"),
        ParameterSpec("m_o", "kg", "outer ring + housing mass"),
    )
}

#: Parameters that enter the model only through one combination: at most one of each group can be fitted.
#: (A shear pad adds k_pu, E, area, thickness: it enters only through G A / t.)
COLLINEAR_GROUPS = (
    (("k_pu", "E"), "both scale the layer's stiffness"),
    (("eta", "c_pu"), "both set the support damping"),
    (("k_b", "k_bx"), "k_b scales K_b including its x entry"),
    (("k_b", "k_by"), "k_b scales K_b including its y entry"),
)


PAD_GROUP = ("k_pu", "E", "area", "thickness")


def check_parameter_set(names: Sequence[str]) -> None:
    """Refuse unknown, repeated or structurally unidentifiable parameter sets."""
    if not names:
        raise InputError("params", "", "at least one parameter (" + ", ".join(PARAMETERS) + ")")
    for n in names:
        if n not in PARAMETERS:
            raise InputError("params", n, "one of " + ", ".join(PARAMETERS))
    if len(set(names)) != len(names):
        raise InputError("params", ",".join(names), "each parameter once")
    for group, why in COLLINEAR_GROUPS:
        both = [n for n in names if n in group]
        if len(both) > 1:
            raise InputError(
                "params",
                ",".join(names),
                f"at most one of {', '.join(both)}: they cannot be identified together ({why})",
            )


def _is_pad(support) -> bool:
    """The paper's shear pad (k_pu = G A / t: its area and thickness are parameters)."""
    return _is_layer(support) and support.kind == "shear-pad"


def _is_layer(support) -> bool:
    return isinstance(support, LayerSupport)


def _constant_material(support) -> bool:
    return _is_layer(support) and isinstance(getattr(support, "material", None), ConstantMaterial)


#: links that carry K_b, C_b: the 4-DOF model's bearing, or the extended model's two contacts in series
#: (scaling both by one factor scales K_b by it)
BEARING_LINKS = ("bearing", "inner-contact", "outer-contact")


def _mean_diag(coef: Coefficient2x2) -> float:
    v = coef(np.array([0.0]))[0]
    return float(np.real(v[0, 0] + v[1, 1]) / 2)


def _scaled(coef: Coefficient2x2, factor: float) -> Coefficient2x2:
    return coef.scaled(factor)


def _set_or_scale(coef: Coefficient2x2, value: float, base: float) -> Coefficient2x2:
    """``coef`` scaled by value / base; an isotropic ``value`` when the base is zero."""
    if base == 0:
        return coef + Coefficient2x2.diagonal(value)
    return _scaled(coef, value / base)


def _entry_scaled(coef: Coefficient2x2, ij: tuple[int, int], value: float, base: float) -> Coefficient2x2:
    """``coef`` with its (i, j) entry scaled by value / base (set to ``value`` when the base is zero)."""
    if base == 0:
        delta = np.zeros((2, 2))
        delta[ij] = value
        return coef + Coefficient2x2(constant=delta)
    factor = value / base
    if coef.is_constant:
        c = np.array(coef.constant, dtype=complex)
        c[ij] *= factor
        return Coefficient2x2(constant=c, description=coef.description)
    return Coefficient2x2(function=_EntryScaled(coef, ij, factor), description=coef.description)


class Parameterisation:
    """Maps a vector of parameter values onto systems of one machine.

    Parameters
    ----------
    machine : Machine
        The starting model (from the configuration).
    names : sequence of str
        Parameters to vary (see :data:`PARAMETERS`).

    Notes
    -----
    The layer's E and eta need a constant material (a frequency-dependent law
    has no single E or eta: fit ``k_pu``, which scales it); ``area`` needs a
    shear pad; ``k_pu`` sets a shear pad's area (its damping law follows) and
    scales the support link's stiffness for other supports.  Component
    validity warnings are not repeated for every trial system of a fit.
    """

    def __init__(self, machine: Machine, names: Sequence[str]):
        names = list(names)
        if names:  # an empty set only describes the machine (truth.json)
            check_parameter_set(names)
        self.machine = machine
        self.names = names
        self.base_system = machine.system()
        support = machine.support
        rigid = getattr(support, "fixed", False)
        kind = getattr(support, "kind", type(support).__name__)
        if _is_pad(support):
            both = [n for n in names if n in PAD_GROUP]
            if len(both) > 1:
                raise InputError(
                    "params",
                    ",".join(names),
                    f"at most one of {', '.join(both)}: they cannot be "
                    "identified together (a shear pad enters only through k_pu = G A / t)",
                )
        for n in names:
            if n in ("k_pu", "c_pu", "E", "area", "thickness", "eta") and rigid:
                raise InputError("params", n, "a parameter of this machine: the support is rigid (no layer)")
            if n in ("E", "eta") and not _constant_material(support):
                raise InputError(
                    "params",
                    n,
                    "a parameter of this machine: it needs a layer of constant material "
                    f"(E, nu, eta); this support ({kind}) has none — fit k_pu / c_pu",
                )
            if n == "area" and not _is_pad(support):
                raise InputError(
                    "params",
                    n,
                    "a parameter of this machine: it needs [support] type = "
                    f"'shear-pad' (this one is {kind}; fit k_pu)",
                )
            if n == "thickness" and not (_is_layer(support) and hasattr(support, "thickness")):
                raise InputError(
                    "params", n, f"a parameter of this machine: the support ({kind}) has no layer thickness"
                )
            if n == "c_pu" and getattr(support, "damping_law", None) == "hysteretic":
                raise InputError(
                    "params", n, "eta (or k_pu) for a hysteretic layer (a viscous c_pu would add to its loss factor)"
                )
            if n in ("m_i", "m_o") and n[2:] not in machine.masses:
                raise InputError("params", n, f"a mass of this machine ({', '.join(machine.masses)})")
            if n in ("k_b", "k_bx", "k_by", "c_b") and not any(
                link.name in BEARING_LINKS for link in self.base_system.links
            ):
                raise InputError("params", n, "a parameter of this machine (no bearing link)")
        self.units = [PARAMETERS[n].unit for n in names]
        self.initial = np.array([self.value(n) for n in names])

    # ----- values of the starting model ----------------------------------------------------
    def value(self, name: str) -> float:
        """The starting model's value of a parameter (SI)."""
        m, s = self.machine, self.base_system
        if name in ("m_i", "m_o"):
            return float(m.masses[name[2:]])
        if name in ("E", "eta"):
            return float(getattr(m.support.material, name))
        if name in ("area", "thickness"):
            return float(getattr(m.support, name))
        if name == "k_pu":
            return float(m.support.k) if _is_pad(m.support) else _mean_diag(s.link("support").stiffness)
        if name == "c_pu":
            return _mean_diag(s.link("support").damping)
        bearing = m.bearing.link(m.point("bearing"))
        if name == "k_b":
            return _mean_diag(bearing.stiffness)
        if name in ("k_bx", "k_by"):
            j = 0 if name == "k_bx" else 1
            return float(np.real(bearing.stiffness(np.array([0.0]))[0][j, j]))
        if name == "c_b":
            return _mean_diag(bearing.damping)
        raise KeyError(name)

    # ----- building systems --------------------------------------------------------------------
    def _support(self, values) -> object:
        support = self.machine.support
        changes = {}
        if "E" in values or "eta" in values:
            material = replace(support.material, **{k: float(values[k]) for k in ("E", "eta") if k in values})
            changes["material"] = material
        for k in ("area", "thickness"):
            if k in values:
                changes[k] = float(values[k])
        if "k_pu" in values and _is_pad(support):
            t = changes.get("thickness", support.thickness)
            G = self._replace(support, changes).G if changes else support.G
            changes["area"] = float(values["k_pu"]) * t / G
        if not changes:
            return support
        return self._replace(support, changes)

    @staticmethod
    def _replace(support, changes):
        if _is_pad(support):
            # a pad mirrors its constant material in E, nu, eta: give the material alone and let it rebuild them
            changes = {"E": None, "nu": None, "eta": None, **changes}
        return replace(support, **changes)

    def _by_name(self, values: Sequence[float] | Mapping[str, float]) -> Mapping[str, float]:
        if isinstance(values, Mapping):
            return values
        if len(values) != len(self.names):  # a short vector would leave parameters at the machine's values
            raise InputError(
                "values", f"{len(values)} values", f"one value per parameter ({', '.join(self.names) or 'none'})"
            )
        return dict(zip(self.names, values, strict=True))

    def check(self, values: Sequence[float] | Mapping[str, float]) -> None:
        """Build the components at ``values`` once with their validity warnings (e.g. for the fitted values)."""
        self._support(self._by_name(values))

    def system(self, values: Sequence[float] | Mapping[str, float]) -> System:
        """The system with the parameters set to ``values`` (SI; a sequence in :attr:`names` order)."""
        values = self._by_name(values)
        m = self.machine
        masses = dict(m.masses)
        for node in list(masses):
            if f"m_{node}" in values:
                masses[node] = float(values[f"m_{node}"])
        with warnings.catch_warnings():
            # validity notes of the component (e.g. a strain limit) were shown for the configuration and are
            # checked again on the fitted system; not once per trial
            warnings.simplefilter("ignore", RbhWarning)
            machine = replace(m, masses=masses, support=self._support(values))
            system = machine.system()
        edits = {
            k: float(v)
            for k, v in values.items()
            if k in ("k_b", "k_bx", "k_by", "c_b", "c_pu") or (k == "k_pu" and not _is_pad(m.support))
        }
        if not edits:
            return system
        links = []
        for link in system.links:
            k, c = link.stiffness, link.damping
            law = link.static_deflection
            if link.name in BEARING_LINKS:
                # the static law of the component follows its fitted tangent stiffness: K' = K F with
                # F = diag(f_x, f_y), the law's deflection and compliance times F^-1 (rbh.components.ScaledLaw)
                f = np.ones(2)
                if "k_b" in edits:
                    base = self._base("k_b")
                    k = _set_or_scale(k, edits["k_b"], base)
                    f *= edits["k_b"] / base if base else np.nan
                for name, ij in (("k_bx", (0, 0)), ("k_by", (1, 1))):
                    if name in edits:
                        base = self._base(name)
                        k = _entry_scaled(k, ij, edits[name], base)
                        f[ij[0]] *= edits[name] / base if base else np.nan
                if law is not None and not np.all(f == 1):
                    # a zero base has no scaled law: the coefficient was set, the model is linear there
                    law = ScaledLaw(law, np.diag(1 / f)) if np.all(np.isfinite(f) & (f > 0)) else None
                if "c_b" in edits:
                    c = _set_or_scale(c, edits["c_b"], self._base("c_b"))
            elif link.name == "support":
                if "k_pu" in edits:
                    k = _set_or_scale(k, edits["k_pu"], self._base("k_pu"))
                if "c_pu" in edits:
                    c = Coefficient2x2.diagonal(edits["c_pu"], description="C_pu (fitted, viscous)")
            changed = k is not link.stiffness or c is not link.damping or law is not link.static_deflection
            # replace(), not Link(...): every other field of the component's link (report, static law) is kept
            links.append(replace(link, stiffness=k, damping=c, static_deflection=law) if changed else link)
        return System(system.masses, links, system.fixed, system.static_load, system.info)

    def _base(self, name: str) -> float:
        return float(self.initial[self.names.index(name)])

    def all_values(self) -> dict[str, dict]:
        """Every parameter that applies to this machine with its value and unit (for truth.json)."""
        out = {}
        for name, spec in PARAMETERS.items():
            try:
                Parameterisation.__init__(object.__new__(Parameterisation), self.machine, [name])
            except InputError:
                continue
            out[name] = {"value": self.value(name), "unit": spec.unit, "description": spec.description}
        return out
