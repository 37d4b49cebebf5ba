"""What every polyurethane support layer shares: material, damping law, link, static checks.

A layer geometry (shear pad, compression pad, bushing) turns the complex
moduli of its material (:mod:`rbh.materials`) into complex stiffnesses
k*_x(omega), k*_y(omega) of the link from node ``o`` to the foundation
(:meth:`Layer.directional_stiffness`).  How the loss becomes damping is a
named choice (:data:`DAMPING_LAWS`):

``hysteretic``
    the complex stiffness k*(omega) = k'(omega) (1 + i eta(omega)) itself,
    frequency dependent when the material is.  The only law for a
    frequency-dependent material.
``paper``
    (constant materials) k = Re k*, c = 2 Im k* / omega_n, eq. (6) of the
    paper (for the shear pad Im k* = eta G A / t): twice the energy per
    cycle of the loss factor at omega_n.
``equivalent-viscous``
    (constant materials) k = Re k*, c = Im k* / omega_n: the dashpot with
    the same energy per cycle as the loss factor at omega_n.

omega_n is per direction: ``"outer"`` sqrt(k_d / m_o), ``"assembly"``
sqrt(k_d / (m_i + m_o)), or a frequency.

Static checks (:meth:`Layer.static_report`, fed to ``rbh static``): the
deflection and force of the layer under the static load give its strains and
stresses; the largest strain (``strain``, the design strain; which strains enter is
geometry-specific) is compared
with ``allowable_strain`` (default :data:`DEFAULT_ALLOWABLE_STRAIN`) and an
:class:`~rbh.errors.RbhWarning` is emitted above it: polyurethane under a
sustained strain creeps, and under vibration heats.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import replace
from typing import Mapping

import numpy as np

from ..errors import InputError, ValidityWarning
from ..components import OperatingPoint, operating_point
from ..fields import Fields
from ..materials import ConstantMaterial, Material, read_material
from ..system import Coefficient2x2, Link

__all__ = [
    "DAMPING_LAWS",
    "DEFAULT_ALLOWABLE_STRAIN",
    "OMEGA_N_CHOICES",
    "VISCOUS_FACTOR",
    "Layer",
    "read_layer_common",
    "viscous_damping_array",
]

DAMPING_LAWS = ("paper", "equivalent-viscous", "hysteretic")
OMEGA_N_CHOICES = ("outer", "assembly")

#: c = factor * Im k* / omega_n of the viscous laws: the paper's eq. (6) doubles the dashpot of equal
#: energy per cycle (see the module notes).
VISCOUS_FACTOR = {"paper": 2.0, "equivalent-viscous": 1.0}

#: Default allowable static strain of the layer (-).  A conservative design
#: figure of rbh, not a standard: sustained strains of polyurethane are
#: commonly kept to ~10-15 % in compression to limit creep and heat build-up.
DEFAULT_ALLOWABLE_STRAIN = 0.10


class _LayerStiffness:
    """K*(omega) of a layer with a frequency-dependent material: diag(k*_x, k*_y) (picklable, unlike a closure)."""

    def __init__(self, layer):
        self.layer = layer

    def __call__(self, omega):
        k = self.layer.directional_stiffness(omega)
        out = np.zeros((k.shape[0], 2, 2), dtype=complex)
        out[:, 0, 0], out[:, 1, 1] = k[:, 0], k[:, 1]
        return out

    def diagonal(self, omega):
        """(k*_x, k*_y), each (nf,) complex: the law evaluated once per frequency, no 2x2 arrays."""
        return self.layer.diagonal_stiffness(omega)

    def law_kernel(self):
        """(geometry code, geometry values, material) for the compiled law kernel
        (:mod:`rbh.analysis._numba_laws`), or None where it has no formula for this layer."""
        return self.layer.law_kernel()


class Layer:
    """Mixin of the layer supports (each a frozen dataclass).

    A subclass has the attributes ``material`` (:class:`~rbh.materials.Material`),
    ``damping_law``, ``omega_n``, ``allowable_strain`` and implements
    :meth:`stiffness_from_moduli`, :meth:`geometry`, :meth:`strains` and
    optionally :meth:`validity`.
    """

    fixed = False
    kind = "layer"

    def law_kernel(self):
        """(geometry code, geometry values, material) of the compiled law kernel, or None: this layer has none.

        The analyses ask for it through the link's stiffness (they do not know the components); a layer
        whose isotropic stiffness the kernel evaluates overrides it.
        """
        return None

    # -- to implement ------------------------------------------------------
    def stiffness_from_moduli(self, moduli) -> np.ndarray:  # pragma: no cover - abstract
        """Complex (k*_x, k*_y) in N/m from :class:`~rbh.materials.Moduli`: ndarray (nf, 2)."""
        raise NotImplementedError

    def geometry(self) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError

    def strains(self, deflection: np.ndarray, force: np.ndarray, moduli) -> dict:  # pragma: no cover
        """Static strains and stresses (a flat dict of floats); ``strain`` is the design strain."""
        raise NotImplementedError

    def validity(self) -> list[str]:
        """Messages for use outside the validity of the geometry's law."""
        return []

    # -- common ------------------------------------------------------------
    def _check_common(self):
        if not isinstance(self.material, Material):
            raise InputError("support.material", self.material, "a material (rbh.materials)")
        if self.damping_law not in DAMPING_LAWS:
            raise InputError("support.damping", self.damping_law, "one of " + ", ".join(map(repr, DAMPING_LAWS)))
        if self.damping_law != "hysteretic" and not self.material.is_constant:
            raise InputError(
                "support.damping",
                self.damping_law,
                f"'hysteretic' for the frequency-dependent material {self.material.name!r} "
                "(a viscous law needs one loss factor; the complex stiffness k'(f)(1 + i eta(f)) "
                "is used directly)",
            )
        if not (isinstance(self.omega_n, str) and self.omega_n in OMEGA_N_CHOICES):
            if not (isinstance(self.omega_n, (int, float)) and math.isfinite(self.omega_n) and self.omega_n > 0):
                raise InputError("support.omega_n", self.omega_n, "'outer', 'assembly' or a frequency > 0 Hz")
        a = self.allowable_strain
        if not (isinstance(a, (int, float)) and math.isfinite(a) and a > 0):
            raise InputError("support.allowable_strain", a, "a strain > 0 (e.g. 0.1)")

    def _emit_validity(self):
        for message in self.validity() + self.material.temperature_warnings():
            warnings.warn(message, ValidityWarning, stacklevel=4)

    def directional_stiffness(self, omega) -> np.ndarray:
        """Complex stiffness (k*_x, k*_y) in N/m at ``omega`` (rad/s): ndarray (nf, 2)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        return self.stiffness_from_moduli(self.material.moduli(omega))

    def diagonal_stiffness(self, omega) -> tuple[np.ndarray, np.ndarray]:
        """(k*_x, k*_y) in N/m at ``omega`` (rad/s), each a contiguous (nf,) complex array.

        The values of :meth:`directional_stiffness`; a layer whose stiffness is the same in x and y
        overrides it to evaluate its law once and return the same array twice.
        """
        k = self.directional_stiffness(omega)
        return np.ascontiguousarray(k[:, 0], dtype=complex), np.ascontiguousarray(k[:, 1], dtype=complex)

    def _k0(self) -> np.ndarray:
        """(k*_x, k*_y) at 0 Hz, computed once per layer (read-only).

        Assembling a system asks for it about ten times (link, damping law,
        omega_n, descriptions); the layer is immutable, so the value is kept
        on the instance (left out of its pickled state: :meth:`__getstate__`).
        """
        k0 = self.__dict__.get("_k0_value")
        if k0 is None:
            k0 = self.directional_stiffness(0.0)[0]
            k0.flags.writeable = False
            object.__setattr__(self, "_k0_value", k0)  # frozen dataclass: a cache, not a field
        return k0

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_k0_value", None)
        return state

    @property
    def static_stiffness(self) -> np.ndarray:
        """Storage stiffness (k_x, k_y) at 0 Hz, N/m."""
        return self._k0().real

    def omega_n_rad_s(self, masses) -> np.ndarray:
        """omega_n of the viscous laws per direction (x, y), rad/s."""
        return self._omega_n_xy(masses)

    def _omega_n_xy(self, masses) -> np.ndarray:
        k = self.static_stiffness
        if self.omega_n == "outer":
            return np.sqrt(k / masses["o"])
        if self.omega_n == "assembly":
            return np.sqrt(k / (masses["i"] + masses["o"]))
        return np.full(2, 2 * math.pi * float(self.omega_n))

    def link_coefficients(self, masses) -> tuple[Coefficient2x2, Coefficient2x2]:
        """(K, C) of the link: complex K*(omega) (hysteretic) or Re K* with a viscous C."""
        what = f"{self.kind} ({self.material.name})"
        if self.damping_law == "hysteretic":
            if self.material.is_constant:
                k = self._k0()
                return (
                    Coefficient2x2.diagonal(k[0], k[1], description=f"K_pu* = k'(1 + i eta), {what}"),
                    Coefficient2x2.zero(),
                )

            return (
                Coefficient2x2(function=_LayerStiffness(self), description=f"K_pu*(f) = k'(f)(1 + i eta(f)), {what}"),
                Coefficient2x2.zero(),
            )
        k = self._k0()
        c = self.viscous_damping(masses)
        return (
            Coefficient2x2.diagonal(k.real[0], k.real[1], description=f"K_pu, {what}"),
            Coefficient2x2.diagonal(c[0], c[1], description=f"C_pu ({self.damping_law})"),
        )

    def viscous_damping(self, masses) -> np.ndarray:
        """(c_x, c_y) in N s/m of a viscous law: ``VISCOUS_FACTOR[law] * Im k* / omega_n`` per direction."""
        if self.damping_law not in VISCOUS_FACTOR:
            raise ValueError(f"the {self.damping_law!r} law has no viscous damping")
        k = self._k0()
        return VISCOUS_FACTOR[self.damping_law] * k.imag / self._omega_n_xy(masses)

    def at_point(self, point: OperatingPoint):
        """This layer at the point's temperature (itself when the point names none)."""
        if point.temperature_k is None:
            return self
        return self.with_material(self.material.at_temperature(point.temperature_k))

    def with_material(self, material):
        """This layer with another material (same geometry and damping law)."""
        return replace(self, material=material)

    #: :meth:`link` at a point without temperature carries ``describe(point)`` as its info
    link_info_is_description = True

    def link(self, point) -> Link:
        """The support link o-foundation at ``point`` (an :class:`~rbh.components.OperatingPoint`; a machine
        is accepted and reduced to one).  The viscous laws tune to the point's masses."""
        point = operating_point(point, "support")
        layer = self.at_point(point)
        K, C = layer.link_coefficients(point.masses)
        return Link("support", "o", None, K, C, info=layer.describe(point), report=layer.static_report)

    def static_law(self, point: OperatingPoint | None = None) -> None:
        """None: the layer is linear in the static load (its strain is checked by :meth:`static_report`)."""
        return None

    def describe(self, point: OperatingPoint | Mapping | None = None) -> dict:
        """Type, damping law, geometry, material and 0 Hz stiffness; with the masses of ``point`` (or a mapping
        of masses) also the viscous law's omega_n and damping."""
        masses = point.masses if isinstance(point, OperatingPoint) else point
        if masses is not None and not masses:
            masses = None
        k0 = self._k0()
        d = {
            "type": self.kind,
            "damping law": self.damping_law,
            **self.geometry(),
            "material": self.material.describe(),
            "k_x_n_per_m_0hz": float(k0.real[0]),
            "k_y_n_per_m_0hz": float(k0.real[1]),
            "allowable_strain": self.allowable_strain,
        }
        if self.damping_law != "hysteretic":
            d["omega_n"] = self.omega_n if isinstance(self.omega_n, str) else f"{self.omega_n} Hz"
            if masses is not None:
                d["omega_n_hz"] = (self._omega_n_xy(masses) / (2 * math.pi)).tolist()
                d["c_x_n_s_per_m"], d["c_y_n_s_per_m"] = self.viscous_damping(masses).tolist()
        messages = self.validity() + self.material.temperature_warnings()
        if messages:
            d["validity warnings"] = messages
        return d

    def static_report(self, deflection, force) -> dict:
        """Strains and stresses of the layer under the static load (a flat dict of floats).

        Emits an :class:`~rbh.errors.RbhWarning` when the design strain
        exceeds ``allowable_strain``.
        """
        deflection = np.asarray(deflection, dtype=float)
        force = np.asarray(force, dtype=float)
        moduli = self.material.moduli(0.0)
        checks = self.strains(deflection, force, moduli)
        checks["allowable_strain"] = float(self.allowable_strain)
        if checks["strain"] > self.allowable_strain:
            warnings.warn(
                f"support ({self.kind}): static design strain {checks['strain']:.4g} exceeds the "
                f"allowable strain {self.allowable_strain:g} (polyurethane creeps under sustained strain "
                "and heats under vibration; set support.allowable_strain to change the limit)",
                ValidityWarning,
                stacklevel=2,
            )
        return checks


def read_layer_common(fields: Fields, default_damping: str = "hysteretic") -> dict:
    """The keys every layer type reads: material (or inline E, nu, eta), damping, omega_n, temperature,
    allowable_strain.  Returns keyword arguments for the layer class."""
    inline = [k for k in ("E", "nu", "eta", "bulk_modulus") if k in fields]
    if "material" in fields:
        if inline:
            raise InputError(
                fields.name(inline[0]),
                fields.raw(inline[0]),
                "no inline material key when 'material' is given (put it in the material table)",
            )
        material = read_material(fields, "material")
    else:
        if "E" not in fields:
            raise fields.missing(
                "material",
                "a material: a shipped name, a TOML file, a "
                "[support.material] table, or inline E, nu (or bulk_modulus), eta",
            )
        E = fields.quantity("E", "pressure", positive=True)
        eta = fields.number("eta", 0.0, low=0)
        if "bulk_modulus" in fields and "nu" in fields:
            raise InputError(fields.name("bulk_modulus"), fields.raw("bulk_modulus"), "either nu or bulk_modulus")
        if "bulk_modulus" in fields:
            K = fields.quantity("bulk_modulus", "pressure", positive=True)
            try:
                material = ConstantMaterial(E, eta, bulk_modulus=K)
            except InputError as exc:  # name the inline key where the user wrote it
                raise InputError(fields.name(exc.field.split(".", 1)[1]), exc.value, exc.expected) from None
        else:
            # the paper's inline keys keep their validation: 0.5 excluded (incompressible materials are given
            # as a material table, nu = 0.5, or with bulk_modulus)
            material = ConstantMaterial(E, eta, nu=fields.number("nu", low=-1, high=0.5, low_open=True, high_open=True))
    if "temperature" in fields:
        T = fields.quantity("temperature", "temperature", positive=True)
        try:
            material = material.at_temperature(T)
        except InputError as exc:
            raise InputError(fields.name("temperature"), fields.raw("temperature"), exc.expected) from None
    law = fields.choice("damping", DAMPING_LAWS, default_damping if material.is_constant else "hysteretic")
    wn = fields.raw("omega_n", "outer")
    if isinstance(wn, str) and wn in OMEGA_N_CHOICES:
        omega_n: str | float = wn
    else:
        try:
            omega_n = fields.quantity("omega_n", "frequency", positive=True)
        except InputError:
            raise InputError(
                fields.name("omega_n"), wn, "'outer', 'assembly' or a frequency > 0 (e.g. '65 Hz')"
            ) from None
    allowable = fields.number("allowable_strain", DEFAULT_ALLOWABLE_STRAIN, low=0, low_open=True)
    return {"material": material, "damping_law": law, "omega_n": omega_n, "allowable_strain": allowable}


def viscous_damping_array(k0, law: str, omega_n, m_i, m_o) -> np.ndarray:
    """(c_x, c_y) in N s/m of a viscous law for N designs at once (the array form of
    :meth:`Layer.viscous_damping`).

    Parameters
    ----------
    k0 : ndarray (N, 2) complex
        (k*_x, k*_y) at 0 Hz of every design, N/m.
    law : str
        ``paper`` or ``equivalent-viscous``.
    omega_n : str or float
        ``"outer"``, ``"assembly"`` or a frequency in Hz (as the layer's ``omega_n``).
    m_i, m_o : ndarray (N,) or float
        Node masses, kg.
    """
    k0 = np.asarray(k0)
    if law not in VISCOUS_FACTOR:
        raise ValueError(f"the {law!r} law has no viscous damping")
    k = k0.real
    if omega_n == "outer":
        wn = np.sqrt(k / np.asarray(m_o, dtype=float)[..., None])
    elif omega_n == "assembly":
        wn = np.sqrt(k / (np.asarray(m_i, dtype=float) + np.asarray(m_o, dtype=float))[..., None])
    else:
        wn = np.full(k.shape, 2 * math.pi * float(omega_n))
    return VISCOUS_FACTOR[law] * k0.imag / wn
