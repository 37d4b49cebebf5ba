"""Rolling-element contact forces with clearance: the nonlinear bearing.

Element ``j`` of ``Z`` sits at the angle ``theta_j = theta_c + 2 pi j / Z``
(from +x towards +y), where ``theta_c`` is the cage angle.  For the relative
displacement ``d = q_i - q_o`` of the inner ring in the outer ring, its
radial approach is ``u_j = d_x cos theta_j + d_y sin theta_j`` and its
contact deflection (along the contact line, contact angle ``alpha``)

.. math::

    \\delta_j = (u_j - c_r) \\cos\\alpha ,

with ``c_r`` the radial clearance (the radial gap per element with
concentric rings; negative for a preload).  The element pushes only while
``delta_j > 0`` (Hertz: ``Q_j = K_n delta_j^n``, n = 3/2 for point contact
of balls, n = 10/9 for line contact of rollers, ``K_n`` the inner and outer
contacts in series) and its radial component ``Q_j cos(alpha)`` acts along
``theta_j``.  The bearing force that *resists* ``d`` (pushes the inner ring
back, and the outer ring forward) is

.. math::

    F(d, \\theta_c) = \\sum_j K_n \\cos\\alpha\\, \\max(\\delta_j, 0)^n
    \\,(\\cos\\theta_j, \\sin\\theta_j)^T ,

and its tangent stiffness ``dF/dd = sum_j n K_n cos^2(alpha) delta_j^(n-1)
e_j e_j^T`` over the loaded elements (analytic; checked against finite
differences in the tests).

References
----------
T. A. Harris, M. N. Kotzalas, *Rolling Bearing Analysis*, 5th ed., CRC 2006
(load-deflection of a radially loaded bearing with clearance);
S. Fukata et al., "On the radial vibration of ball bearings", Bull. JSME 28
(1985) 899-904 (the clearance model with an orbiting cage).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..bearing.hertz_kernel import element_forces
from ..errors import InputError

__all__ = ["HertzContact"]


@lru_cache(maxsize=64)
def _jacobi(m: int, a: float):
    """Gauss-Jacobi nodes and weights for the weight (1 - x)^a (1 + x)^a on [-1, 1]."""
    from scipy.special import roots_jacobi

    x, w = roots_jacobi(m, a, a)
    return x, w


@lru_cache(maxsize=64)
def _averaging_nodes(m: int, n: float):
    """Gauss-Jacobi nodes and weights of the cage average (weights (1 - x^2)^n and ^(n - 1)) with 1 / (1 - x^2)."""
    x, w = _jacobi(m, n)
    xk, wk = _jacobi(m, n - 1.0)
    return x, w, 1.0 / (1.0 - x * x), xk, wk, 1.0 / (1.0 - xk * xk)


@lru_cache(maxsize=64)
def _stacked_nodes(m: int, n: float):
    """The two node sets of :func:`_averaging_nodes` in one array, their 1 / (1 - x^2), and m."""
    x, _, gx, xk, _, gk = _averaging_nodes(m, n)
    return np.concatenate([x, xk]), np.concatenate([gx, gk]), m


@lru_cache(maxsize=64)
def _average_constant(Z: int, K_n: float, n: float, alpha: float) -> float:
    """Z K_n cos^(n+1)(alpha) / (2 pi) of the cage average, cached for the one-state force of integrators."""
    return Z * K_n * math.cos(alpha) ** (n + 1) / (2 * np.pi)


@lru_cache(maxsize=64)
def _force_nodes(m: int, n: float):
    """The force node set of :func:`_averaging_nodes`: nodes, weights and 1 / (1 - x^2)."""
    x, w, gx = _averaging_nodes(m, n)[:3]
    return x, w, gx


def _power_pair(g, gk, n: float):
    """(g^n, gk^(n - 1)); square roots for balls (much cheaper than a power)."""
    if n == 1.5:
        return g * np.sqrt(g), np.sqrt(gk)
    if n == 1.0:
        return g, np.ones_like(gk)
    return g**n, gk ** (n - 1.0)


@dataclass(frozen=True)
class HertzContact:
    """Z rolling elements with a Hertzian load-deflection law and radial clearance.

    Parameters
    ----------
    Z : int
        Number of rolling elements (>= 3).
    K_n : float
        Load-deflection constant of one element, inner and outer contact in
        series, N/m^exponent.
    exponent : float
        Hertz exponent n (1.5 balls, 10/9 rollers); must be >= 1 so that the
        force is continuously differentiable.
    radial_clearance : float
        Radial gap per element with concentric rings, m (negative: preload).
    contact_angle : float
        Contact angle alpha, rad, in [0, pi/2).
    cage_speed_ratio : float or None
        Cage angular speed over shaft speed (outer ring fixed:
        (1 - d/D cos alpha)/2); needed only for a rotating cage.
    source : str
        Where the constants come from (shown in outputs).
    """

    Z: int
    K_n: float
    exponent: float = 1.5
    radial_clearance: float = 0.0
    contact_angle: float = 0.0
    cage_speed_ratio: float | None = None
    source: str = "given"

    def __post_init__(self):
        if not (isinstance(self.Z, (int, np.integer)) and self.Z >= 3):
            raise InputError("nonlinear.Z", self.Z, "an integer number of rolling elements >= 3")
        if not (math.isfinite(self.K_n) and self.K_n > 0):
            raise InputError("nonlinear.K_n", self.K_n, "a load-deflection constant > 0 in N/m^n")
        if not (math.isfinite(self.exponent) and self.exponent >= 1.0):
            raise InputError("nonlinear.exponent", self.exponent, "a Hertz exponent >= 1 (1.5 balls, 10/9 rollers)")
        if not math.isfinite(self.radial_clearance):
            raise InputError("nonlinear.clearance", self.radial_clearance, "a finite length in m")
        if not (0.0 <= self.contact_angle < math.pi / 2):
            raise InputError("nonlinear.contact_angle", self.contact_angle, "an angle in [0, 90) deg")
        if self.cage_speed_ratio is not None and not (0.0 < self.cage_speed_ratio < 1.0):
            raise InputError("nonlinear.cage_speed_ratio", self.cage_speed_ratio, "a ratio in (0, 1)")

    @property
    def element_offsets(self) -> np.ndarray:
        """Angles 2 pi j / Z of the elements relative to the cage (rad), shape (Z,)."""
        return 2 * np.pi * np.arange(self.Z) / self.Z

    def _angles(self, cage_angle) -> np.ndarray:
        return np.asarray(cage_angle, dtype=float)[..., None] + self.element_offsets

    def _contact(self, dx, dy, theta, stiffness: bool, weight: float = 1.0):
        """Force (and stiffness) of elements at angles ``theta`` (fixed vector (k,) or (..., k)): the one
        Hertz kernel, :func:`rbh.bearing.hertz_kernel.element_forces`."""
        return element_forces(
            dx,
            dy,
            theta,
            self.K_n,
            self.exponent,
            self.radial_clearance,
            self.contact_angle,
            stiffness=stiffness,
            weight=weight,
        )

    def force(self, dx, dy, cage_angle=0.0) -> np.ndarray:
        """Restoring bearing force (N) for relative displacements ``d = q_i - q_o``.

        Parameters
        ----------
        dx, dy : array_like
            Relative displacement components, m (broadcast together with
            ``cage_angle``).
        cage_angle : array_like
            Cage angle theta_c, rad.

        Returns
        -------
        ndarray (..., 2)
            (F_x, F_y): the force on the outer ring; the inner ring gets its
            negative.
        """
        return self._contact(dx, dy, self._angles(cage_angle), stiffness=False)[0]

    def force_and_stiffness(self, dx, dy, cage_angle=0.0) -> tuple[np.ndarray, np.ndarray]:
        """Force (..., 2) in N and tangent stiffness dF/dd (..., 2, 2) in N/m."""
        return self._contact(dx, dy, self._angles(cage_angle), stiffness=True)

    def stiffness(self, dx, dy, cage_angle=0.0) -> np.ndarray:
        """Tangent stiffness dF/dd (..., 2, 2) in N/m."""
        return self.force_and_stiffness(dx, dy, cage_angle)[1]

    def averaged_force_and_stiffness(self, dx, dy, nodes: int = 16):
        r"""Force and stiffness averaged over the cage angle (one ball pass), exactly.

        Over one ball pass (2 pi / Z) the Z elements sweep the whole circle
        once, so the average is the continuous, isotropic bearing

        .. math::

            \bar F(d) = f(r)\, d / r, \quad f(r) = \frac{Z K_n \cos^{n+1}\alpha}{2\pi}
            \int_{-\varphi_0}^{\varphi_0} (r\cos\varphi - c_r)^n \cos\varphi \, d\varphi,

        with r = |d| and phi_0 = arccos(c_r / r), and its tangent stiffness
        ``f'(r) e e^T + f(r)/r (I - e e^T)`` (radial and tangential).  The
        integrals are evaluated by Gauss-Jacobi quadrature with the weight
        (1 - x^2)^n (resp. ^(n-1)) that carries the contact-edge behaviour
        (phi_0 - phi)^n, so that the rest of the integrand is analytic and
        ``nodes`` points give near machine precision; when every element is
        in contact (preload, r <= -c_r) the integrand is smooth and periodic
        and the trapezoidal rule on the full circle is used.
        """
        if np.ndim(dx) == 0 and np.ndim(dy) == 0:
            # one state (integrators call this thousands of times): scalar maths, no masks
            return self._averaged_one(float(dx), float(dy), nodes)
        dx, dy = np.broadcast_arrays(np.asarray(dx, dtype=float), np.asarray(dy, dtype=float))
        r = np.hypot(dx, dy)
        f, k = self._radial_law(r, nodes)
        pos = r > 0
        inv = 1.0 / np.where(pos, r, 1.0)
        ex = np.where(pos, dx * inv, 1.0)
        ey = dy * inv  # dy = 0 where r = 0
        # tangential stiffness f / r -> f'(0) at r = 0 (only reachable with preload)
        kt = np.where(pos, f * inv, k)
        dk = k - kt
        F = np.empty(r.shape + (2,))
        F[..., 0] = f * ex
        F[..., 1] = f * ey
        K = np.empty(r.shape + (2, 2))
        K[..., 0, 0] = kt + dk * ex * ex
        K[..., 0, 1] = K[..., 1, 0] = dk * ex * ey
        K[..., 1, 1] = kt + dk * ey * ey
        return F, K

    def averaged_force(self, dx, dy, nodes: int = 16) -> np.ndarray:
        """The force (..., 2) in N of :meth:`averaged_force_and_stiffness` alone (its force node set only)."""
        dx, dy = np.broadcast_arrays(np.asarray(dx, dtype=float), np.asarray(dy, dtype=float))
        r = np.hypot(dx, dy)
        f = self._radial_law(r, nodes, stiffness=False)
        pos = r > 0
        inv = np.where(pos, f / np.where(pos, r, 1.0), 0.0)  # f(0) = 0: no force at the centre
        F = np.empty(r.shape + (2,))
        F[..., 0] = dx * inv
        F[..., 1] = dy * inv
        return F

    def _radial_law(self, r: np.ndarray, nodes: int, stiffness: bool = True):
        """f(r) (N) and f'(r) (N/m) of the cage-averaged bearing."""
        n, c = self.exponent, self.radial_clearance
        A = self._average_constant()
        w, wk = _averaging_nodes(nodes, n)[1], _averaging_nodes(nodes, n)[4]
        # elements partly in contact: |phi| < phi_0 < pi (r = c = 0: the half circle phi_0 = pi / 2)
        part = (r > c) | ((r == 0) & (c == 0))
        if c < 0:
            full = r < -c  # preload: every element in contact
            part &= ~full
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(r > 0, c / r, 0.0)
        phi0 = np.where(part, np.arccos(np.clip(ratio, -1.0, 1.0)), 0.0)
        rp = r[..., None]
        # (r cos phi - c) / (1 - x^2) is analytic on [-1, 1]; outside the load zone phi0 = 0 and the clamp keeps
        # the (zero-weighted) power real.  Both node sets in one array: half the numpy calls, the same values
        if not stiffness:
            x, _, gx = _force_nodes(nodes, n)
            cphi = np.cos(phi0[..., None] * x)
            g = np.maximum((rp * cphi - c) * gx, 0.0)
            gn = g * np.sqrt(g) if n == 1.5 else (g if n == 1.0 else g**n)
            f = (A * phi0) * ((gn * cphi) @ w)
            if c < 0 and np.any(full):
                rf = r[full][..., None]
                phi = 2 * np.pi * (np.arange(4 * nodes) + 0.5) / (4 * nodes)
                f[full] = A * 2 * np.pi * np.mean((rf * np.cos(phi) - c) ** n * np.cos(phi), axis=-1)
            return f
        xx, gxx, m = _stacked_nodes(nodes, n)
        call = np.cos(phi0[..., None] * xx)
        gall = np.maximum((rp * call - c) * gxx, 0.0)
        cphi, cphik = call[..., :m], call[..., m:]
        gn, gk1 = _power_pair(gall[..., :m], gall[..., m:], n)
        f = (A * phi0) * ((gn * cphi) @ w)
        k = (A * n * phi0) * ((gk1 * cphik * cphik) @ wk)
        if c < 0 and np.any(full):
            rf = r[full][..., None]
            phi = 2 * np.pi * (np.arange(4 * nodes) + 0.5) / (4 * nodes)
            u = rf * np.cos(phi) - c
            f[full] = A * 2 * np.pi * np.mean(u**n * np.cos(phi), axis=-1)
            k[full] = A * 2 * np.pi * n * np.mean(u ** (n - 1.0) * np.cos(phi) ** 2, axis=-1)
        return f, k

    def _average_constant(self) -> float:
        n = self.exponent
        return self.Z * self.K_n * math.cos(self.contact_angle) ** (n + 1) / (2 * np.pi)

    def _averaged_one(self, dx: float, dy: float, nodes: int):
        """:meth:`averaged_force_and_stiffness` of one displacement (floats in, (2,) and (2, 2) out)."""
        n, c = self.exponent, self.radial_clearance
        r = math.hypot(dx, dy)
        if c < 0 and r < -c:
            f, k = self._radial_law(np.array([r]), nodes)
            f, k = float(f[0]), float(k[0])
        elif r > c or (r == 0 and c == 0):
            A = self._average_constant()
            xx, gxx, m = _stacked_nodes(nodes, n)
            phi0 = math.acos(max(-1.0, min(1.0, c / r))) if r > 0 else 0.5 * math.pi
            # both node sets in one array: half the (per-call dominated) numpy operations
            cphi = np.cos(phi0 * xx)
            g = np.maximum((r * cphi - c) * gxx, 0.0)
            gn, gk1 = _power_pair(g[:m], g[m:], n)
            cs = cphi[m:]
            w, wk = _averaging_nodes(nodes, n)[1], _averaging_nodes(nodes, n)[4]
            f = A * phi0 * float((gn * cphi[:m]) @ w)
            k = A * n * phi0 * float((gk1 * cs * cs) @ wk)
        else:
            f = k = 0.0
        if r > 0:
            ex, ey = dx / r, dy / r
            kt = f / r
        else:
            ex, ey, kt = 1.0, 0.0, k
        dk = k - kt
        kxy = dk * ex * ey
        return np.array([f * ex, f * ey]), np.array([[kt + dk * ex * ex, kxy], [kxy, kt + dk * ey * ey]])

    def averaged_force_one(self, dx: float, dy: float, nodes: int = 16) -> tuple[float, float]:
        """The cage-averaged force (N) of one displacement, without the stiffness: (F_x, F_y) floats.

        The same quadrature as :meth:`averaged_force_and_stiffness` on its
        force node set only: an integrator's right-hand side needs the force
        alone, and the stiffness node set is half of the work.
        """
        c = self.radial_clearance
        r = math.hypot(dx, dy)
        if c < 0 and r < -c:
            f = float(self._radial_law(np.array([r]), nodes)[0][0])
        elif r > c or (r == 0 and c == 0):
            x, w, gx = _force_nodes(nodes, self.exponent)
            phi0 = math.acos(max(-1.0, min(1.0, c / r))) if r > 0 else 0.5 * math.pi
            cphi = np.cos(phi0 * x)
            g = np.maximum((r * cphi - c) * gx, 0.0)
            n = self.exponent
            gn = g * np.sqrt(g) if n == 1.5 else (g if n == 1.0 else g**n)
            f = _average_constant(self.Z, self.K_n, n, self.contact_angle) * phi0 * float((gn * cphi) @ w)
        else:
            return 0.0, 0.0
        if r == 0:
            return 0.0, 0.0
        return f * dx / r, f * dy / r

    def averaged_force_sampled(self, dx, dy, samples: int, phase: float = 0.0):
        """The cage average by brute force: ``samples`` cage positions per ball pass (for checks)."""
        theta = float(phase) + 2 * np.pi * np.arange(self.Z * samples) / (self.Z * samples)
        return self._contact(dx, dy, theta, stiffness=True, weight=1.0 / samples)

    def loaded_elements(self, dx, dy, cage_angle=0.0) -> np.ndarray:
        """Number of elements in contact (...,)."""
        theta = self._angles(cage_angle)
        u = np.asarray(dx, dtype=float)[..., None] * np.cos(theta) + np.asarray(dy, dtype=float)[..., None] * np.sin(
            theta
        )
        return np.sum(u > self.radial_clearance, axis=-1)

    def describe(self) -> dict:
        d = {
            "Z": int(self.Z),
            "K_n": self.K_n,
            "K_n_unit": f"N/m^{self.exponent:g}",
            "exponent": self.exponent,
            "radial_clearance_m": self.radial_clearance,
            "contact_angle_deg": math.degrees(self.contact_angle),
            "source": self.source,
        }
        if self.cage_speed_ratio is not None:
            d["cage_speed_ratio"] = self.cage_speed_ratio
        return d
