"""A radial rolling bearing: geometry, contact constants, bearing force and tangent stiffness.

Element ``j`` of ``Z`` sits at the angle ``psi_j = cage_angle + 2 pi j / Z``
(from +x towards +y).  For the relative displacement ``d = (dx, dy)`` of the
inner ring with respect to the outer ring (inner minus outer), its radial
approach is ``d . e_j - c_r`` with ``e_j = (cos psi_j, sin psi_j)`` and the
radial clearance per element ``c_r`` (half the diametral clearance; negative
is a preload).  Along the contact normal, inclined at the contact angle
alpha, the elastic deflection and the normal load are

.. math::

    \\delta_j = \\cos\\alpha \\, \\langle d \\cdot e_j - c_r \\rangle_+,
    \\qquad Q_j = K_n \\delta_j^{\\,n}

(n = 3/2 for balls, 10/9 for rollers; ``K_n`` the inner and outer contacts
in series).  The force of the elements on the inner ring and the tangent
stiffness are

.. math::

    F = -\\sum_j Q_j \\cos\\alpha \\, e_j, \\qquad
    K = -\\frac{\\partial F}{\\partial d} = \\sum_j n K_n \\delta_j^{\\,n-1} \\cos^2\\alpha \\, e_j e_j^T,

the paper's ``k_b = sum k_c(phi_j) cos^2 phi_j`` made exact.  The model is
planar: the rings do not tilt and, for alpha > 0, the axial position is held
(the bearing is axially located), so the projection ``cos alpha`` of the
radial approach onto the normal is the small-displacement one of Harris &
Kotzalas (2007, ch. 7).  Centrifugal and gyroscopic element loads are
neglected (quasi-static, moderate speed).

The static equilibrium ``F(d) + W = 0`` under the applied load W minimises
the convex potential ``sum_j K_n delta_j^(n+1)/(n+1) - W . d``; it is solved
by a damped Newton method vectorised over any number of loads and cage
angles, whose step lengths come from the backtracking line search of
:func:`rbh.newton.backtrack` (the one that static equilibria share).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .. import newton
from ..errors import InputError
from .hertz_kernel import element_forces, powers, snapped_approach
from .contact import BALL_EXPONENT, ROLLER_EXPONENT, LineContact, PointContact, effective_modulus, series_constant

__all__ = [
    "RollingBearing",
    "STEEL_E",
    "STEEL_NU",
    "PRESSURE_LIMIT",
    "ELEMENT_TYPES",
    "ISO76_FACTORS",
    "ISO76_LOAD_FACTOR",
]

#: Bearing steel (AISI 52100): Young's modulus, Pa, and Poisson's ratio (Harris & Kotzalas).
STEEL_E = 2.08e11
STEEL_NU = 0.3

#: ISO 76 static-rating contact pressures: beyond them the permanent deformation
#: exceeds 1e-4 of the element diameter and elastic (Hertz) theory no longer holds.
PRESSURE_LIMIT = {"ball": 4.2e9, "roller": 4.0e9}
#: ISO 76's normal load distribution behind its static load rating: Q_max = 5 F_r / (i Z cos alpha)
#: (Stribeck's factor; ISO/TR 10657).  With it ISO 76's roller formula C0 = 44 (1 - D cos a / d_m) i Z L D cos a
#: (N, mm) is the 4000 MPa line contact, as rbh's Hertz solution gives (tests/test_iso76.py).
ISO76_LOAD_FACTOR = 5.0
#: ISO 76 static radial load factors (X0, Y0): single-row deep-groove ball bearings; radial roller
#: bearings with alpha = 0 carry no axial load (P0 = F_r)
ISO76_FACTORS = {"ball": (0.6, 0.5), "roller": (1.0, 0.0)}

ELEMENT_TYPES = ("ball", "roller")


@dataclass(frozen=True)
class RollingBearing:
    """Geometry and materials of a single-row radial ball or cylindrical roller bearing.

    Parameters
    ----------
    element : {"ball", "roller"}
        Deep-groove/angular-contact ball bearing or cylindrical roller bearing.
    Z : int
        Number of rolling elements (>= 3).
    element_diameter : float
        Ball or roller diameter D, m.
    pitch_diameter : float
        Pitch diameter d_m (diameter of the circle through the element centres), m.
    clearance : float
        Diametral internal clearance P_d, m (the catalogue "radial internal
        clearance", ISO 5753: the total radial play of one ring relative to
        the other).  Negative values are a diametral preload (interference).
        Each element sees the radial gap ``radial_clearance = P_d / 2``.
    contact_angle : float
        Nominal contact angle alpha, rad (0 for deep-groove and roller bearings).
    f_inner, f_outer : float
        Groove curvature factors r/D of the inner and outer raceway (> 0.5; balls only).
    roller_length : float, optional
        Effective roller-raceway contact length, m (rollers only).
    E_ring, nu_ring, E_element, nu_element : float
        Elastic constants of the rings and of the elements (steel by default).
    field_prefix : str
        Prefix of the field names in error messages (``"bearing"``).
    """

    element: str
    Z: int
    element_diameter: float
    pitch_diameter: float
    clearance: float = 0.0
    contact_angle: float = 0.0
    f_inner: float = 0.52
    f_outer: float = 0.52
    roller_length: float | None = None
    E_ring: float = STEEL_E
    nu_ring: float = STEEL_NU
    E_element: float = STEEL_E
    nu_element: float = STEEL_NU
    field_prefix: str = "bearing"

    def __post_init__(self):
        self._validate()

    # ----- validation ----------------------------------------------------
    def _name(self, key: str) -> str:
        return f"{self.field_prefix}.{key}" if self.field_prefix else key

    def _validate(self) -> None:
        if self.element not in ELEMENT_TYPES:
            raise InputError(self._name("type"), self.element, "'ball' or 'roller'")
        dkey = "ball_diameter" if self.element == "ball" else "roller_diameter"
        if isinstance(self.Z, bool) or not isinstance(self.Z, (int, np.integer)) or self.Z < 3:
            raise InputError(
                self._name("Z"),
                self.Z,
                "an integer >= 3 (fewer elements cannot carry a radial load in every direction)",
            )
        for key, value in ((dkey, self.element_diameter), ("pitch_diameter", self.pitch_diameter)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(self._name(key), value, "a length > 0 (e.g. '22.225 mm')")
        for key, value in (("E_ring", self.E_ring), ("E_element", self.E_element)):
            if not (math.isfinite(value) and value > 0):
                raise InputError(self._name(key), value, "a Young's modulus > 0 (e.g. '208 GPa')")
        for key, value in (("nu_ring", self.nu_ring), ("nu_element", self.nu_element)):
            if not (math.isfinite(value) and -1 < value < 0.5):
                raise InputError(self._name(key), value, "a Poisson's ratio in (-1, 0.5)")
        if not math.isfinite(self.clearance):
            raise InputError(self._name("clearance"), self.clearance, "a finite length")
        if not (math.isfinite(self.contact_angle) and 0 <= self.contact_angle < math.radians(90)):
            raise InputError(
                self._name("contact_angle"), self.contact_angle, "an angle in [0, 90) deg (a radial bearing)"
            )
        D, dm, Z = self.element_diameter, self.pitch_diameter, self.Z
        if D >= dm:
            raise InputError(
                self._name(dkey),
                D,
                f"a diameter < the pitch diameter {dm * 1e3:.4g} mm (the inner raceway would have a negative diameter)",
            )
        fit = dm * math.sin(math.pi / Z)
        if D >= fit:
            raise InputError(
                self._name(dkey),
                D,
                f"a diameter < d_m sin(pi/Z) = {fit * 1e3:.4g} mm: {Z} elements of "
                f"{D * 1e3:.4g} mm do not fit on a {dm * 1e3:.4g} mm pitch circle",
            )
        if self.element == "ball":
            for key, f in (("f_inner", self.f_inner), ("f_outer", self.f_outer)):
                if not (math.isfinite(f) and f > 0.5):
                    raise InputError(
                        self._name(key),
                        f,
                        "a groove curvature factor r/D > 0.5 (the groove radius must exceed the ball radius)",
                    )
            # the free contact angle, cos a0 = 1 - P_d / (2 (f_i + f_o - 1) D), exists only below this play:
            # beyond it the ball no longer sits in both grooves (ISO 5753 classes stay far below it)
            limit = 2 * (self.f_inner + self.f_outer - 1) * D
            if abs(self.clearance) >= limit:
                raise InputError(
                    self._name("clearance"),
                    self.clearance,
                    f"a diametral clearance of magnitude < 2 (f_i + f_o - 1) D = {limit * 1e6:.4g} um "
                    "(catalogue clearances are tens of um)",
                )
        else:
            if self.contact_angle != 0:
                raise InputError(self._name("contact_angle"), self.contact_angle, "0 for a cylindrical roller bearing")
            L = self.roller_length
            if L is None or not (math.isfinite(L) and L > 0):
                raise InputError(self._name("roller_length"), L, "an effective roller length > 0 (e.g. '14 mm')")
            if abs(self.clearance) >= 0.1 * D:  # catalogue clearances are below 1 % of the roller diameter
                raise InputError(
                    self._name("clearance"),
                    self.clearance,
                    f"a diametral clearance of magnitude < 0.1 D = {0.1 * D * 1e6:.4g} um",
                )
            steel = (
                abs(self.E_ring / STEEL_E - 1) < 0.1
                and abs(self.E_element / STEEL_E - 1) < 0.1
                and abs(self.nu_ring - STEEL_NU) < 0.03
                and abs(self.nu_element - STEEL_NU) < 0.03
            )
            if not steel:
                raise InputError(
                    self._name("E_element"),
                    self.E_element,
                    "steel rings and rollers (E about 208 GPa, nu about 0.3): Palmgren's "
                    "line-contact law is an empirical law for steel",
                )

    # ----- geometry ------------------------------------------------------
    @property
    def exponent(self) -> float:
        """Load-deflection exponent n of Q = K_n delta^n: 1.5 (balls, Hertz), 10/9 (rollers, Palmgren)."""
        return BALL_EXPONENT if self.element == "ball" else ROLLER_EXPONENT

    @property
    def gamma(self) -> float:
        """gamma = D cos(alpha) / d_m."""
        return self.element_diameter * math.cos(self.contact_angle) / self.pitch_diameter

    @property
    def radial_clearance(self) -> float:
        """Radial gap per element with the rings concentric, m: half the diametral clearance (< 0: preload)."""
        return 0.5 * self.clearance

    @property
    def cage_speed_ratio(self) -> float:
        """Cage angular speed over shaft speed, inner ring rotating, outer fixed: (1 - gamma)/2."""
        return 0.5 * (1.0 - self.gamma)

    @property
    def E_prime(self) -> float:
        """Effective modulus E' of the element-raceway contacts, Pa."""
        return effective_modulus(self.E_element, self.nu_element, self.E_ring, self.nu_ring)

    @cached_property
    def contacts(self) -> tuple:
        """(inner, outer) contact: :class:`PointContact` or :class:`LineContact`."""
        D, dm, ca = self.element_diameter, self.pitch_diameter, math.cos(self.contact_angle)
        # rolling-direction radii of the raceways at the contact, measured along the normal
        r_inner = (dm - D * ca) / (2 * ca)
        r_outer = (dm + D * ca) / (2 * ca)
        Rx_i = 1.0 / (2.0 / D + 1.0 / r_inner)
        Rx_o = 1.0 / (2.0 / D - 1.0 / r_outer)
        if self.element == "ball":
            Ry_i = self.f_inner * D / (2 * self.f_inner - 1)
            Ry_o = self.f_outer * D / (2 * self.f_outer - 1)
            return (PointContact(Rx_i, Ry_i, self.E_prime), PointContact(Rx_o, Ry_o, self.E_prime))
        return (
            LineContact(self.roller_length, Rx_i, self.E_prime),
            LineContact(self.roller_length, Rx_o, self.E_prime),
        )

    @cached_property
    def K_n(self) -> float:
        """Load-deflection constant of one element, inner and outer contact in series, N/m^n."""
        inner, outer = self.contacts
        return series_constant(inner.constant, outer.constant, self.exponent)

    @property
    def pressure_limit(self) -> float:
        """ISO 76 contact-pressure limit (Pa) of the static load rating for this element type."""
        return PRESSURE_LIMIT[self.element]

    @cached_property
    def static_load_rating(self) -> float:
        """Basic static radial load rating C0 (N) by its ISO 76 definition, from rbh's Hertz contacts.

        The radial load at which the most heavily loaded contact reaches the
        ISO 76 pressure (4200 MPa balls, 4000 MPa rollers) under the
        standard's load distribution Q_max = 5 F_r / (Z cos alpha).  Computed
        from this geometry (not a catalogue value; makers' C0 also depend on
        their groove radii and rounding).
        """
        # p_max grows as Q^(1/3) (point contact) or Q^(1/2) (line contact): invert exactly
        power = 3.0 if self.element == "ball" else 2.0
        p1 = float(self.max_pressure(1.0))
        q_limit = (self.pressure_limit / p1) ** power
        return self.Z * math.cos(self.contact_angle) * q_limit / ISO76_LOAD_FACTOR

    def static_equivalent_load(self, radial: float, axial: float = 0.0) -> float:
        """ISO 76 static equivalent radial load P0 = max(X0 F_r + Y0 F_a, F_r), N."""
        x0, y0 = ISO76_FACTORS[self.element]
        return max(x0 * abs(radial) + y0 * abs(axial), abs(radial))

    # ----- element kinematics -------------------------------------------
    def _power(self, delta):
        """(delta^n, delta^(n-1)) of the kernel (:func:`rbh.bearing.hertz_kernel.powers`)."""
        return powers(delta, self.exponent)

    def _approach(self, dx, dy, c, s) -> np.ndarray:
        """d . e_j - c_r with round-off snapped to 0.

        An element on the boundary of the load zone (e.g. at 90 deg from a
        load along an element) has an approach of zero up to round-off
        (1e-16 of d); for rollers the contact stiffness ~ delta^(1/9) would
        turn that round-off into a few per cent of an element's stiffness.
        """
        return snapped_approach(dx, dy, c, s, self.radial_clearance)

    def element_angles(self, cage_angle=0.0) -> np.ndarray:
        """Angles psi_j (rad) of the elements, shape ``cage_angle.shape + (Z,)``."""
        cage = np.asarray(cage_angle, dtype=float)
        return cage[..., None] + (2.0 * math.pi / self.Z) * np.arange(self.Z)

    def radial_approach(self, dx, dy, cage_angle=0.0) -> np.ndarray:
        """d . e_j - c_r for every element (m; negative: a gap), shape ``broadcast + (Z,)``."""
        dx, dy, cage = np.broadcast_arrays(np.asarray(dx, float), np.asarray(dy, float), np.asarray(cage_angle, float))
        psi = self.element_angles(cage)
        return self._approach(dx, dy, np.cos(psi), np.sin(psi))

    def deflections(self, dx, dy, cage_angle=0.0) -> np.ndarray:
        """Elastic normal deflections delta_j >= 0 (m), shape ``broadcast + (Z,)``."""
        return np.maximum(self.radial_approach(dx, dy, cage_angle), 0.0) * math.cos(self.contact_angle)

    def element_loads(self, dx, dy, cage_angle=0.0) -> np.ndarray:
        """Normal contact loads Q_j = K_n delta_j^n (N), shape ``broadcast + (Z,)``."""
        return self.K_n * self._power(self.deflections(dx, dy, cage_angle))[0]

    def force(self, dx, dy, cage_angle=0.0) -> tuple[np.ndarray, np.ndarray]:
        """Force of the rolling elements on the inner ring, N.

        Parameters
        ----------
        dx, dy : array_like
            Displacement of the inner ring relative to the outer ring (inner
            minus outer), m.
        cage_angle : array_like
            Angle of element 0 from +x, rad (broadcast with dx, dy).

        Returns
        -------
        Fx, Fy : ndarray
            Arrays of the broadcast shape; the force on the outer ring is the
            opposite.  Vectorised: one call for a whole time history.
        """
        dx, dy, cage = np.broadcast_arrays(np.asarray(dx, float), np.asarray(dy, float), np.asarray(cage_angle, float))
        F, _ = element_forces(
            dx,
            dy,
            self.element_angles(cage),
            self.K_n,
            self.exponent,
            self.radial_clearance,
            self.contact_angle,
            stiffness=False,
        )
        return -F[..., 0], -F[..., 1]

    def stiffness(self, dx, dy, cage_angle=0.0) -> np.ndarray:
        """Tangent stiffness K = -dF/dd of :meth:`force`, N/m, shape ``broadcast + (2, 2)``.

        The Jacobian of the force with respect to (dx, dy) is ``-K``; K is
        symmetric positive semi-definite (zero where no element is loaded).
        """
        dx, dy, cage = np.broadcast_arrays(np.asarray(dx, float), np.asarray(dy, float), np.asarray(cage_angle, float))
        return element_forces(
            dx, dy, self.element_angles(cage), self.K_n, self.exponent, self.radial_clearance, self.contact_angle
        )[1]

    def max_pressure(self, Q) -> np.ndarray:
        """Largest Hertz contact pressure (inner or outer raceway) under the normal element load Q, Pa."""
        inner, outer = self.contacts
        return np.maximum(inner.max_pressure(Q), outer.max_pressure(Q))

    # ----- static equilibrium -------------------------------------------
    def equilibrium(self, load, cage_angle=0.0, *, rtol: float = 1e-11, max_iter: int = 200):
        """Relative ring displacement at which the elements carry the load.

        Solves ``F(d, cage_angle) + load = 0``: the load on the inner ring
        (N, ``[..., 2]`` = ``[F_x, F_y]``) is carried by the elements to the
        outer ring.

        Parameters
        ----------
        load : array_like (..., 2)
            Load vectors on the inner ring, N.
        cage_angle : array_like
            Cage angles (angle of element 0 from +x), rad; broadcast with
            ``load[..., 0]``.

        Returns
        -------
        dx, dy : ndarray
            Displacements of the broadcast shape, m.

        Raises
        ------
        InputError
            For a zero load with a clearance >= 0 (the equilibrium is not
            unique and the stiffness is zero).
        """
        load = np.asarray(load, dtype=float)
        if load.shape[-1:] != (2,):
            raise ValueError(f"load needs shape (..., 2), got {load.shape}")
        cage = np.asarray(cage_angle, dtype=float)
        shape = np.broadcast_shapes(load.shape[:-1], cage.shape)
        Wx = np.broadcast_to(load[..., 0], shape).ravel()
        Wy = np.broadcast_to(load[..., 1], shape).ravel()
        cage = np.broadcast_to(cage, shape).ravel()
        W = np.hypot(Wx, Wy)
        cr = self.radial_clearance
        if cr >= 0 and np.any(W == 0):
            raise InputError(
                "load.Q",
                0.0,
                "a load > 0: with a bearing clearance >= 0 no element is "
                "loaded at zero load, so the equilibrium and the tangent "
                "stiffness K_b are undefined (give a load or a preload, "
                "i.e. a negative bearing.clearance)",
            )
        n, Kn, Z = self.exponent, self.K_n, self.Z
        ca = math.cos(self.contact_angle)
        psi = self.element_angles(cage)
        c, s = np.cos(psi), np.sin(psi)

        # start along the load at Stribeck's estimate of the most loaded element
        with np.errstate(invalid="ignore", divide="ignore"):
            ux = np.where(W > 0, Wx / np.where(W > 0, W, 1), 0.0)
            uy = np.where(W > 0, Wy / np.where(W > 0, W, 1), 0.0)
        r0 = max(cr, 0.0) + (5.0 * W / (Z * ca * Kn)) ** (1.0 / n) / ca
        dx, dy = r0 * ux, r0 * uy
        scale = W + Z * Kn * (abs(cr) * ca) ** n  # force scale of the problem, N
        tol = rtol * scale

        def evaluate(dx, dy, rows):
            delta = np.maximum(self._approach(dx, dy, c[rows], s[rows]), 0.0) * ca
            dn, dn1 = self._power(delta)
            energy = Kn * (dn * delta).sum(axis=1) / (n + 1) - Wx[rows] * dx - Wy[rows] * dy
            q = Kn * dn * ca
            gx = (q * c[rows]).sum(axis=1) - Wx[rows]
            gy = (q * s[rows]).sum(axis=1) - Wy[rows]
            return energy, gx, gy, dn1

        active = np.arange(dx.size)
        for _ in range(max_iter):
            if active.size == 0:
                break
            x, y = dx[active], dy[active]
            energy, gx, gy, dn1 = evaluate(x, y, active)
            done = np.hypot(gx, gy) <= tol[active]
            if np.all(done):
                active = active[~done]
                break
            keep = ~done
            active, x, y, energy, gx, gy, dn1 = (
                active[keep],
                x[keep],
                y[keep],
                energy[keep],
                gx[keep],
                gy[keep],
                dn1[keep],
            )
            w = n * Kn * dn1 * ca * ca
            cc, ss = c[active], s[active]
            hxx = (w * cc * cc).sum(axis=1)
            hxy = (w * cc * ss).sum(axis=1)
            hyy = (w * ss * ss).sum(axis=1)
            # a tiny regularisation keeps the step finite where only one element is loaded
            reg = 1e-12 * (hxx + hyy) + 1e-300
            hxx, hyy = hxx + reg, hyy + reg
            det = hxx * hyy - hxy * hxy
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # det = 0: no contact yet
                px = -(hyy * gx - hxy * gy) / det
                py = -(hxx * gy - hxy * gx) / det
            with np.errstate(invalid="ignore", over="ignore"):
                slope = gx * px + gy * py
            # no curvature yet (no element in contact): move along the load by the clearance scale
            flat = ~(slope < 0)
            if np.any(flat):
                step = max(abs(cr), 1e-6 * self.element_diameter)
                gnorm = np.hypot(gx[flat], gy[flat])
                px[flat] = -gx[flat] / gnorm * step
                py[flat] = -gy[flat] / gnorm * step
                slope[flat] = -gnorm * step
            gnorm0 = np.hypot(gx, gy)

            # Armijo on the convex potential; backtrack() calls accept() within this iteration only, so
            # the loop's current arrays are the ones meant (the B023 late binding cannot happen)
            def accept(tp, rows):
                trial, tgx, tgy, _ = evaluate(x[rows] + tp * px[rows], y[rows] + tp * py[rows], active[rows])  # noqa: B023
                ok = trial <= energy[rows] + 1e-4 * tp * slope[rows]  # noqa: B023
                # near the solution the energy change drowns in round-off: then a smaller residual decides
                return ok | (np.hypot(tgx, tgy) <= (1 - 1e-4 * tp) * gnorm0[rows])  # noqa: B023

            t = newton.backtrack(accept, x.size, 60)
            dx[active] = x + t * px
            dy[active] = y + t * py
        if active.size:
            raise InputError(
                "load",
                f"{W[active].min():.3g} N",
                f"a bearing load at which the contact equilibrium "
                f"converges (it did not in {max_iter} steps for {active.size} of {dx.size} cases: "
                f"a load far below or above the bearing's range)",
            )
        return dx.reshape(shape), dy.reshape(shape)

    # ----- description ----------------------------------------------------
    def describe(self) -> dict:
        inner, outer = self.contacts
        d = {
            "element": self.element,
            "Z": self.Z,
            "element_diameter_m": self.element_diameter,
            "pitch_diameter_m": self.pitch_diameter,
            "contact_angle_deg": math.degrees(self.contact_angle),
            "clearance_m": self.clearance,
            "radial_clearance_m": self.radial_clearance,
            "exponent": self.exponent,
            "K_n": self.K_n,
            "K_n_unit": "N/m^1.5" if self.element == "ball" else "N/m^(10/9)",
            "cage_speed_ratio": self.cage_speed_ratio,
            "E_ring_pa": self.E_ring,
            "nu_ring": self.nu_ring,
            "E_element_pa": self.E_element,
            "nu_element": self.nu_element,
            "inner_contact": inner.describe(),
            "outer_contact": outer.describe(),
        }
        if self.element == "ball":
            d.update(f_inner=self.f_inner, f_outer=self.f_outer)
        else:
            d.update(roller_length_m=self.roller_length)
        return d
