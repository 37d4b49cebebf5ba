"""The paper's polyurethane layer, eq. (6): k_pu = G A / t with a loss factor eta.

G = E / (2 (1 + nu)) and k_pu = G A / t is the stiffness of a pad of area A
and thickness t loaded in *shear*; the same k_pu acts in x and y.  Simple
shear does not change volume, so the bulk modulus does not enter.  How the
loss factor eta becomes damping is a named choice (:data:`DAMPING_LAWS`):

``paper``
    c_pu = 2 eta k_pu / omega_n, as printed in eq. (6).  At omega_n it
    dissipates 2 pi eta k X^2 per cycle, *twice* the energy pi eta k X^2 of
    a loss factor eta (it is a loss factor 2 eta, i.e. zeta = eta).
``equivalent-viscous``
    c_pu = eta k_pu / omega_n: the dashpot that dissipates the same energy
    per cycle as the loss factor eta at omega_n.
``hysteretic``
    complex stiffness k_pu (1 + i eta), the same loss factor at every
    frequency; no omega_n needed.  With a frequency-dependent material
    (:mod:`rbh.materials`) the stiffness is G*(omega) A / t, and this is the
    only law.

omega_n, "the characteristic natural frequency of the outer ring-foundation"
in the paper, is by default ``"outer"``: sqrt(k_pu / m_o), the outer ring and
housing on the layer with the shaft held still — the literal subsystem the
paper names and one that needs no unknown bearing stiffness.  ``"assembly"``
takes sqrt(k_pu / (m_i + m_o)), the whole assembly rigid on the layer (close
to the first mode when K_b >> k_pu); a frequency (e.g. ``"65 Hz"``) is taken
as given.

Validity: a thin layer, t small against the pad's lateral size, so that the
pad shears without bending (bending adds a compliance of order
(t / width)^2).  The section gives only the area A, not the pad's shape, so
this is not checked (a compression pad, which has dimensions, is).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import InputError
from ..fields import Fields
from ..materials import ConstantMaterial
from .layer import DAMPING_LAWS, DEFAULT_ALLOWABLE_STRAIN, OMEGA_N_CHOICES, Layer, read_layer_common

__all__ = ["DAMPING_LAWS", "OMEGA_N_CHOICES", "ShearPad", "from_config", "shear_modulus", "stiffness_array"]


def shear_modulus(E: float, nu: float) -> float:
    """G = E / (2 (1 + nu)) (eq. 6)."""
    return E / (2.0 * (1.0 + nu))


def stiffness_array(E, nu, eta, thickness, area) -> np.ndarray:
    """Complex (k*_x, k*_y) = G (1 + i eta) A / t of N shear pads on constant materials: (N, 2) in N/m.

    The array form of eq. (6) for sweeps (:mod:`rbh.study.variants`); every
    argument is an array (N,) or a float, SI units.  It evaluates what
    :class:`ShearPad` does for one pad (E* = E (1 + i eta), G* = E* / (2 (1 + nu)),
    k* = G* A / t).
    """
    Ec = np.asarray(E, dtype=float) * (1 + 1j * np.asarray(eta, dtype=float))
    G = Ec / (2.0 * (1.0 + np.asarray(nu, dtype=float)))
    k = G * (np.asarray(area, dtype=float) / np.asarray(thickness, dtype=float))
    return np.stack([k, k], axis=-1)


@dataclass(frozen=True)
class ShearPad(Layer):
    """Polyurethane layer in shear (eq. 6).

    Parameters
    ----------
    E : float, optional
        Young's modulus, Pa (a constant material; or give ``material``).
    nu : float, optional
        Poisson's ratio, in (-1, 0.5].
    eta : float, optional
        Loss factor (-), default 0.
    thickness : float
        Layer thickness t, m.
    area : float
        Support area A, m^2.
    damping_law : str
        One of :data:`DAMPING_LAWS`.
    omega_n : str or float
        ``"outer"``, ``"assembly"`` or a frequency in Hz (see module notes).
    material : rbh.materials.Material, optional
        Instead of E, nu, eta: any material law (frequency and temperature
        dependent ones need ``damping_law="hysteretic"``).
    allowable_strain : float
        Static shear strain above which a warning is emitted.
    """

    E: float | None = None
    nu: float | None = None
    eta: float | None = None
    thickness: float | None = None
    area: float | None = None
    damping_law: str = "paper"
    omega_n: str | float = "outer"
    material: Any = None
    allowable_strain: float = DEFAULT_ALLOWABLE_STRAIN
    kind = "shear-pad"

    def law_kernel(self):
        """Geometry code 0 and A / t: k* = G*(omega) A / t (:mod:`rbh.analysis._numba_laws`)."""
        return 0, [self.area / self.thickness], self.material

    def __post_init__(self):
        if self.material is None:
            if self.E is None or self.nu is None:
                raise InputError("support.E", self.E, "E and nu (or a material)")
            object.__setattr__(self, "material", ConstantMaterial(self.E, self.eta or 0.0, nu=self.nu))
            object.__setattr__(self, "eta", self.eta or 0.0)
        elif any(v is not None for v in (self.E, self.nu, self.eta)):
            raise InputError("support.E", self.E, "either E, nu, eta or a material, not both")
        elif isinstance(self.material, ConstantMaterial) and self.material.nu is not None:
            # the paper's scalars, for code that reads them
            object.__setattr__(self, "E", self.material.E)
            object.__setattr__(self, "nu", self.material.nu)
            object.__setattr__(self, "eta", self.material.eta)
        for name in ("thickness", "area"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"support.{name}", v, f"a {'length' if name == 'thickness' else 'area'} > 0")
        self._check_common()
        self._emit_validity()

    # -- the paper's scalar view (constant materials) -----------------------
    @property
    def G(self) -> float:
        """Storage shear modulus at 0 Hz, Pa (E / (2 (1 + nu)) for the paper's material)."""
        return float(self.material.moduli(0.0).G[0].real)

    @property
    def k(self) -> float:
        """k_pu = G A / t in N/m (storage, 0 Hz)."""
        return self.G * self.area / self.thickness

    def omega_n_rad_s(self, masses) -> float:
        """The omega_n of the damping law, rad/s (the same in x and y)."""
        return float(self._omega_n_xy(masses)[0])

    def coefficients(self, masses) -> tuple[complex, float]:
        """(k', c) of the law: k' complex for ``hysteretic``; c in N s/m (x direction, = y)."""
        K, C = self.link_coefficients(masses)
        k = K(0.0)[0, 0, 0]
        return (complex(k) if self.damping_law == "hysteretic" else float(k.real)), float(C(0.0)[0, 0, 0].real)

    # -- Layer -------------------------------------------------------------
    def stiffness_from_moduli(self, moduli) -> np.ndarray:
        k = moduli.G * (self.area / self.thickness)
        return np.stack([k, k], axis=-1)

    def diagonal_stiffness(self, omega) -> tuple[np.ndarray, np.ndarray]:
        # simple shear: the same in x and y, the law evaluated once
        k = self.material.shear_modulus(np.atleast_1d(np.asarray(omega, float)), self.area / self.thickness)
        return k, k

    def geometry(self) -> dict:
        return {"law": "k_pu = G A / t (eq. 6)", "thickness_m": self.thickness, "area_m2": self.area}

    def with_material(self, material) -> "ShearPad":
        # the paper's scalars E, nu, eta mirror a constant material: let __post_init__ rebuild them
        return replace(self, material=material, E=None, nu=None, eta=None)

    def describe(self, point=None) -> dict:
        d = super().describe(point)
        d["G_pa"] = self.G
        d["k_pu_n_per_m"] = self.k
        if isinstance(self.material, ConstantMaterial):
            d.update({"E_pa": self.material.E, "nu": self.material.nu, "eta": self.material.eta})
        if "c_x_n_s_per_m" in d:
            d["c_pu_n_s_per_m"] = d["c_x_n_s_per_m"]
            d["omega_n_hz"] = d["omega_n_hz"][0]
        return d

    def strains(self, deflection, force, moduli) -> dict:
        """Shear strain |delta| / t and shear stress |F| / A of the layer."""
        return {
            "strain": float(np.hypot(*deflection) / self.thickness),
            "stress_pa": float(np.hypot(*force) / self.area),
        }


def from_config(fields: Fields) -> ShearPad:
    """``[support] type = "shear-pad"``: E, nu, eta (or material), thickness, area, damping, omega_n,
    temperature, allowable_strain."""
    common = read_layer_common(fields, default_damping="paper")
    t = fields.quantity("thickness", "length", positive=True)
    A = fields.quantity("area", "area", positive=True)
    return ShearPad(thickness=t, area=A, **common)
