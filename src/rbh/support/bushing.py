"""A bonded cylindrical polyurethane bushing (sleeve) loaded radially.

The layer fills the annulus between a rigid inner cylinder of radius a (the
outer ring / housing seat, node ``o``) and a rigid outer bore of radius
b = a + t (the foundation), over an axial length L.  A radial displacement
delta of the inner cylinder compresses the layer near theta = 0 and shears it
near theta = 90 deg; the compressed, nearly incompressible polymer must flow
circumferentially and axially, and the pressure this takes makes the bush far
stiffer than the shear pad of the same area.  The stiffness is the same in
every radial direction (k_x = k_y).

Two laws (``law = ...``):

``long`` — the plane-strain solution (end effects ignored, L >> a)
    The exact linear-elastic solution for a bonded annulus (rigid inner and
    outer cylinders, compressible material, Lame constants lambda, G)::

        k = 4 pi G L (1 + 2 r)(1 + 3 r)(a^2 + b^2)
            / [(1 + 3 r)^2 D + 4 r (1 + 2 r)(b^2 - a^2)],
        D = (a^2 + b^2) ln(b / a) - (b^2 - a^2),   r = G / lambda

    derived here from the Navier equations with u_r = U(r) cos theta,
    u_theta = V(r) sin theta (checked in the tests against a numerical
    solution).  Incompressible (r = 0): k = 4 pi G L (a^2 + b^2) / D, the
    result of Adkins & Gent (1954); thin (t << a): 12 pi G L a^3 / t^3
    (1 + 3 t / (2 a)) incompressible, pi a L (lambda + 3 G) / t compressible.
``thin-layer`` — finite length, thin-layer theory (t << a, t << L)
    The lubrication theory of bonded layers (Gent & Lindley 1959) on the
    cylinder of mean radius R = a + t / 2: with p = P(z) cos theta,
    P'' - mu^2 P = -12 G delta / t^3, mu^2 = 1 / R^2 + 12 G / (K t^2), and
    P = 0 at the free ends z = +-L / 2::

        k = pi R L [(1 - 2 G / (3 K)) 12 G / (t^3 mu^2) (1 - tanh(mu L / 2) / (mu L / 2)) + 3 G / t]

    (pressure + the confined deviatoric stress 2 G + shear G).  For
    L -> inf it tends to the plane-strain solution above with an error
    O((t / a)^2), compressible or not (tested); a short bush (mu L << 1)
    loses its pressure term and is a shear bush.

Static checks: the nominal strain delta / t (compressive at theta = 0,
shear at 90 deg), the projected-area stress F / (2 a L), the peak pressure,
and the shear strain at the bond that the pressure flow causes:
circumferentially (t / (2 G)) P / R (both laws) and, for ``thin-layer``, at
the free ends (t / (2 G)) |P'(L/2)| = 6 delta tanh(mu L / 2) / (t^2 mu).  The
design strain is the largest of delta / t + the larger bond shear strain.

Validity (flagged with a warning): ``long`` when the thin-layer end factor
says the ends soften the bush by more than 10 %; ``thin-layer`` when
t / a > 0.1 or t / L > 0.2.

References
----------
A. E. Adkins, A. N. Gent, "Load-deflexion relations of rubber bush
mountings", Br. J. Appl. Phys. 5 (1954) 354-358.
A. N. Gent, P. B. Lindley, "The compression of bonded rubber blocks",
Proc. Inst. Mech. Eng. 173 (1959) 111-122.
J. M. Horton, M. J. C. Gover, G. E. Tupholme, "Stiffness of rubber bush
mountings subjected to radial loading", Rubber Chem. Technol. 73 (2000)
253-264 (closed-form finite-length radial stiffness; not used here, cited
for comparison).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ..fields import Fields
from .compression_pad import _h, _tanh
from .layer import DEFAULT_ALLOWABLE_STRAIN, Layer, read_layer_common

__all__ = ["Bushing", "LAWS", "end_factor", "from_config", "long_bush_stiffness", "thin_layer_bush_stiffness"]

LAWS = ("thin-layer", "long")
#: end-effect softening above which the long-bush law is flagged
END_TOLERANCE = 0.10
#: t / a and t / L above which the thin-layer law is flagged
THIN_RADIUS_LIMIT = 0.1
THIN_LENGTH_LIMIT = 0.2


def _log_term(a: float, b: float) -> float:
    """D = (a^2 + b^2) ln(b/a) - (b^2 - a^2), without cancellation for thin layers."""
    e = b / a - 1
    if e < 1e-2:
        coeffs = (2 / 3, -1 / 3, 7 / 30, -11 / 60, 16 / 105, -11 / 84, 29 / 252)
        return a**2 * sum(c * e ** (j + 3) for j, c in enumerate(coeffs))
    return (a**2 + b**2) * math.log1p(e) - (b**2 - a**2)


def long_bush_stiffness(G, bulk_compliance, inner_radius: float, thickness: float, length: float) -> np.ndarray:
    """Plane-strain radial stiffness of a bonded bush, N/m (complex moduli allowed).

    See the module notes; ``bulk_compliance`` = 1/K (0: incompressible).
    """
    G = np.atleast_1d(np.asarray(G, dtype=complex))
    Kc = np.asarray(bulk_compliance, dtype=complex)
    a, b = inner_radius, inner_radius + thickness
    # r = G / lambda with lambda = K - 2 G / 3, written with 1/K so that K = inf is r = 0
    r = G * Kc / (1 - 2 * G * Kc / 3)
    D = _log_term(a, b)
    return (
        4
        * np.pi
        * G
        * length
        * (1 + 2 * r)
        * (1 + 3 * r)
        * (a**2 + b**2)
        / ((1 + 3 * r) ** 2 * D + 4 * r * (1 + 2 * r) * (b**2 - a**2))
    )


def _mu(G, Kc, R, t):
    return np.sqrt(1 / R**2 + 12 * G * Kc / t**2)


def _sqrt_right(z):
    """Principal square root of complex ``z``; in real arithmetic when every Re z > 0 (the bushing's mu^2).

    With a = Re z > 0: Re sqrt = sqrt((|z| + a) / 2) (no cancellation) and Im sqrt = Im z / (2 Re sqrt),
    ~3x cheaper than numpy's complex square root.  Any other argument (Re z <= 1e-150 somewhere, or a
    part beyond 1e150, where |z|^2 would leave the double range) goes to ``np.sqrt``.
    """
    a, b = z.real, z.imag
    if not (z.size and z.dtype == complex and z.flags.c_contiguous and a.min() > 1e-150):
        return np.sqrt(z)
    if not np.abs(z.view(np.float64)).max() < 1e150:  # |z|^2 stays finite (and, by Re z > 1e-150, normal)
        return np.sqrt(z)
    r2 = a * a
    r2 += b * b
    out = np.empty(z.shape, dtype=complex)
    re = out.real
    np.sqrt(r2, out=re)
    re += a
    re *= 0.5
    np.sqrt(re, out=re)
    np.divide(b, re, out=out.imag)
    out.imag *= 0.5
    return out


def _ends(y):
    """1 - tanh(y) / y = y^2 h(y) / 3, -> y^2 / 3 for y -> 0 (complex, vectorised)."""
    p, q = y.real, y.imag
    r2 = p * p
    r2 += q * q
    if y.size and p.min() >= 0 and r2.min() >= 0.25:
        # the usual case over a frequency grid (|y| >= 1/2, Re y >= 0): tanh y = (1 - e) / (1 + e) with
        # e = exp(-2 y), |e| <= 1 (compression_pad._tanh's fast path), and 1 - tanh(y) / y as
        # 1 - (1 - e) / ((1 + e) y): one complex division, not two
        e = np.multiply(y, -2.0)
        np.exp(e, out=e)
        num = 1 - e
        e += 1
        e *= y
        np.divide(num, e, out=num)
        np.subtract(1, num, out=num)
        return num
    small = np.abs(y) < 0.05  # as in compression_pad._h: its series there, no cancellation
    if not small.any():
        return 1 - _tanh(y) / y
    return y * y * _h(y) / 3


def end_factor(G, bulk_compliance, inner_radius, thickness, length) -> np.ndarray:
    """1 - tanh(mu L/2) / (mu L/2): the fraction of the long-bush pressure a finite bush keeps."""
    R = inner_radius + thickness / 2
    return _ends(
        _mu(np.atleast_1d(np.asarray(G, complex)), np.asarray(bulk_compliance, complex), R, thickness) * length / 2
    )


def _tanh_times_y(mu2, length):
    """(n, d) with tanh(y) / y = n / d for y = mu L / 2 from mu^2 (complex, C-contiguous), or None outside the
    fast formulas.

    The fast formulas hold where Re mu^2 > 1e-150 (the square root in real arithmetic: Re y = sqrt((|mu^2| +
    Re mu^2) L^2 / 8), Im y = Im mu^2 L^2 / (8 Re y), no cancellation), |mu^2|^2 is finite and |y| >= 1/2
    (|mu^2| >= 1 / L^2; below, 1 - tanh(y) / y needs its series).  There Re y >= |Im y| (arg mu^2 within
    +-90 deg) and Re y >= 1 / sqrt(8), and tanh y comes from two real functions by the addition theorem

        tanh(p + i q) = (tanh p + i tan q) / (1 + i tanh p tan q),   tanh p = (1 - e) / (1 + e), e = exp(-2 p)

    (e <= exp(-1 / sqrt 2): no cancellation): an exponential and a tangent of real arrays, ~2/3 of the cost of
    the complex exponential exp(-2 y); n = tanh p + i tan q and d = (1 + i tanh p tan q) y.
    """
    A, B = mu2.real, mu2.imag
    if not (A.size and A.min() > 1e-150 and np.abs(mu2.view(np.float64)).max() < 1e150):
        return None  # (|mu^2|^2 stays finite, and by Re mu^2 > 1e-150 normal)
    r2 = A * A
    r2 += B * B
    L2 = length * length
    if not r2.min() * (L2 * L2) >= 1.0:
        return None
    p = np.sqrt(r2)  # |mu^2|
    p += A
    p *= L2 / 8
    np.sqrt(p, out=p)  # Re y
    q = np.multiply(B, L2 / 8)
    q /= p  # Im y
    e = np.multiply(p, -2.0)
    np.exp(e, out=e)
    T = np.subtract(1.0, e)
    e += 1.0
    T /= e  # tanh(Re y)
    tq = np.tan(q)
    # (1 - tanh(y) / y) = 1 - (T + i tq) / ((1 + i T tq) y), (1 + i u)(p + i q) = (p - u q) + i (q + u p)
    u = np.multiply(T, tq, out=e)
    den = np.empty(p.shape, dtype=complex)
    np.multiply(u, q, out=den.real)
    np.subtract(p, den.real, out=den.real)
    np.multiply(u, p, out=den.imag)
    den.imag += q
    out = np.empty(p.shape, dtype=complex)
    out.real = T
    out.imag = tq
    return out, den


def _end_factor_of_mu2(mu2, length):
    """1 - tanh(y) / y for y = mu L / 2 from mu^2 (complex, C-contiguous), or None outside the fast formulas
    (:func:`_tanh_times_y`)."""
    found = _tanh_times_y(mu2, length)
    if found is None:
        return None
    num, den = found
    num /= den
    return np.subtract(1.0, num, out=num)


def thin_layer_bush_stiffness(
    G, bulk_compliance, inner_radius: float, thickness: float, length: float, infinite: bool = False
) -> np.ndarray:
    """Finite-length thin-layer radial stiffness of a bonded bush, N/m (see module notes).

    ``infinite=True`` gives its L -> inf limit per the same length (the
    pressure term without end loss).
    """
    G = np.atleast_1d(np.asarray(G, dtype=complex))
    Kc = np.asarray(bulk_compliance, dtype=complex)
    R = inner_radius + thickness / 2
    t = thickness
    mu2 = G * (Kc * (12 / t**2))  # 1/R^2 + 12 G / (K t^2)
    mu2 += 1 / R**2
    if infinite:
        ends = np.reciprocal(mu2)  # no end loss: ends / mu^2 = 1 / mu^2
    else:
        # Re mu^2 >= 1/R^2 > 0 whenever Re(G/K) >= 0: tanh(y) / y = n / d from mu^2 in real arithmetic
        # (_tanh_times_y), and ends / mu^2 = (d - n) / (d mu^2): one complex division; elsewhere mu once
        # (end_factor would take the square root again) and _ends
        found = _tanh_times_y(mu2, float(length)) if mu2.ndim == 1 and np.ndim(length) == 0 else None
        if found is None:
            y = _sqrt_right(mu2)
            y *= length / 2
            ends = _ends(y)
            ends /= mu2
        else:
            num, den = found
            np.subtract(den, num, out=num)
            den *= mu2
            ends = np.divide(num, den, out=num)
    # k = pi R L G [(12 / t^3)(1 - 2 G / (3 K)) ends / mu^2 + 3 / t], the constants folded: one array, each
    # pass a sweep; 1 - 2 G / (3 K) = 1 + t^2 / (18 R^2) - (t^2 / 18) mu^2 (G / K not kept: the same absolute
    # round-off, ~1 ulp of 1 + t^2 / (18 R^2))
    c1, c3 = np.pi * R * length * 12 / t**3, np.pi * R * length * 3 / t
    k = np.multiply(mu2, -c1 * t**2 / 18)
    k += c1 * (1 + t**2 / (18 * R**2))
    k *= ends  # ends / mu^2
    k += c3
    k *= G
    return k


@dataclass(frozen=True)
class Bushing(Layer):
    """Bonded cylindrical bushing of inner radius a, thickness t and length L, loaded radially.

    Parameters
    ----------
    material : rbh.materials.Material
    inner_radius : float
        a, m (the radius of the cylinder the layer is bonded to).
    thickness : float
        t = b - a, m.
    length : float
        Axial length L, m.
    law : str
        ``"thin-layer"`` (finite length) or ``"long"`` (plane strain).
    damping_law, omega_n, allowable_strain
        As for every layer (:mod:`rbh.support.layer`).
    """

    material: Any
    inner_radius: float
    thickness: float
    length: float
    law: str = "thin-layer"
    damping_law: str = "hysteretic"
    omega_n: str | float = "outer"
    allowable_strain: float = DEFAULT_ALLOWABLE_STRAIN
    kind = "bushing"

    def law_kernel(self):
        """Geometry code 1 and (mean radius, thickness, length) for the thin-layer law; None for the others."""
        if self.law != "thin-layer":
            return None
        return 1, [self.inner_radius + self.thickness / 2, self.thickness, self.length], self.material

    def __post_init__(self):
        if self.law not in LAWS:
            raise InputError("support.law", self.law, "one of " + ", ".join(map(repr, LAWS)))
        for name in ("inner_radius", "thickness", "length"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"support.{name}", v, "a length > 0 in m")
        self._check_common()
        self._emit_validity()

    def radial_stiffness(self, moduli, law: str | None = None) -> np.ndarray:
        """Complex radial stiffness (nf,), N/m, of ``law`` (default: the bush's)."""
        args = (moduli.G, moduli.bulk_compliance, self.inner_radius, self.thickness, self.length)
        if (law or self.law) == "long":
            return long_bush_stiffness(*args)
        return thin_layer_bush_stiffness(*args)

    def stiffness_from_moduli(self, moduli) -> np.ndarray:
        k = self.radial_stiffness(moduli)
        return np.stack([k, k], axis=-1)

    def diagonal_stiffness(self, omega) -> tuple[np.ndarray, np.ndarray]:
        # radial: the same in x and y, the law evaluated once
        omega = np.atleast_1d(np.asarray(omega, float))
        m = self.material
        if m.bulk_modulus is not None:
            # a real bulk modulus: 1/K* is the number 1/K (no array of it), G* alone
            G, Kc = m.shear_modulus(omega), 1.0 / m.bulk_modulus
        else:
            md = m.moduli(omega)
            G, Kc = md.G, md.bulk_compliance
        args = (G, Kc, self.inner_radius, self.thickness, self.length)
        k = long_bush_stiffness(*args) if self.law == "long" else thin_layer_bush_stiffness(*args)
        k = np.asarray(k, complex)
        return k, k

    def geometry(self) -> dict:
        m0 = self.material.moduli(0.0)
        ef = end_factor(m0.G, m0.bulk_compliance, self.inner_radius, self.thickness, self.length)[0].real
        return {
            "law": self.law,
            "inner_radius_m": self.inner_radius,
            "thickness_m": self.thickness,
            "length_m": self.length,
            "projected_area_m2": 2 * self.inner_radius * self.length,
            "end_factor_0hz": float(ef),
            "k_long_n_per_m_0hz": float(self.radial_stiffness(m0, "long")[0].real),
            "k_thin_layer_n_per_m_0hz": float(self.radial_stiffness(m0, "thin-layer")[0].real),
        }

    def validity(self) -> list[str]:
        out = []
        a, t, L = self.inner_radius, self.thickness, self.length
        m0 = self.material.moduli(0.0)
        if self.law == "long":
            k_long = self.radial_stiffness(m0, "long")[0].real
            k_fin = thin_layer_bush_stiffness(m0.G, m0.bulk_compliance, a, t, L)[0].real
            k_inf = thin_layer_bush_stiffness(m0.G, m0.bulk_compliance, a, t, L, infinite=True)[0].real
            soften = 1 - k_fin / k_inf
            if soften > END_TOLERANCE:
                out.append(
                    f"bushing: the long-bush (plane-strain) law ignores the free ends; for L = {L:g} m "
                    f"thin-layer theory says they soften the bush by {100 * soften:.0f} % "
                    f"(k_long = {k_long:.4g} N/m): consider law = 'thin-layer'"
                )
        else:
            if t / a > THIN_RADIUS_LIMIT:
                out.append(
                    f"bushing: t / a = {t / a:.3g} > {THIN_RADIUS_LIMIT}: not a thin layer; the thin-layer "
                    "law is approximate (law = 'long' is exact for any t / a, without end effects)"
                )
            if t / L > THIN_LENGTH_LIMIT:
                out.append(
                    f"bushing: t / L = {t / L:.3g} > {THIN_LENGTH_LIMIT}: the bush is too short for thin-layer theory"
                )
        return out

    def _pressure_amplitude(self, moduli):
        """P(z = 0) per unit radial deflection (Pa/m), the peak of the pressure cos(theta) distribution."""
        G, Kc = moduli.G[0], moduli.bulk_compliance[0]
        R, t, L = self.inner_radius + self.thickness / 2, self.thickness, self.length
        mu = _mu(G, Kc, R, t)
        amp = (1 - 2 * G * Kc / 3) * 12 * G / (t**3 * mu**2)
        if self.law == "thin-layer":
            y = mu * L / 2
            amp = amp * (1 - (1 / np.cosh(y) if abs(y.real) < 700 else 0.0))
        return amp, mu

    def strains(self, deflection, force, moduli) -> dict:
        """Nominal, bond shear and design strains; projected-area stress and peak pressure."""
        d = float(np.hypot(*deflection))
        G = moduli.G[0].real
        t, L = self.thickness, self.length
        amp, mu = self._pressure_amplitude(moduli)
        R = self.inner_radius + t / 2
        circ = t / (2 * G) * amp.real / R * d
        ends = 0.0
        if self.law == "thin-layer":
            y = mu * L / 2
            tanh = np.tanh(y) if abs(y.real) < 20 else 1.0
            ends = float((6 * d * tanh / (t**2 * mu)).real)
        nominal = d / t
        return {
            "strain": float(nominal + max(circ, ends)),
            "nominal_strain": float(nominal),
            "bond_shear_strain": float(max(circ, ends)),
            "projected_stress_pa": float(np.hypot(*force) / (2 * self.inner_radius * L)),
            "peak_pressure_pa": float(amp.real * d),
        }


def from_config(fields: Fields) -> Bushing:
    """``[support] type = "bushing"``: material, inner_radius (or inner_diameter), thickness, length, law,
    damping, omega_n, temperature, allowable_strain."""
    common = read_layer_common(fields, default_damping="hysteretic")
    if "inner_radius" in fields and "inner_diameter" in fields:
        raise InputError(
            fields.name("inner_diameter"), fields.raw("inner_diameter"), "either inner_radius or inner_diameter"
        )
    if "inner_diameter" in fields:
        a = fields.quantity("inner_diameter", "length", positive=True) / 2
    else:
        a = fields.quantity("inner_radius", "length", positive=True)
    t = fields.quantity("thickness", "length", positive=True)
    L = fields.quantity("length", "length", positive=True)
    law = fields.choice("law", LAWS, "thin-layer")
    return Bushing(inner_radius=a, thickness=t, length=L, law=law, **common)


# --------------------------------------------------------------------------- many bushes at once (sweeps)
def _log_term_array(a, b) -> np.ndarray:
    """:func:`_log_term` over arrays (the same series below b / a - 1 = 1e-2)."""
    a, b = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    e = b / a - 1
    coeffs = (2 / 3, -1 / 3, 7 / 30, -11 / 60, 16 / 105, -11 / 84, 29 / 252)
    series = a**2 * sum(c * e ** (j + 3) for j, c in enumerate(coeffs))
    return np.where(e < 1e-2, series, (a**2 + b**2) * np.log1p(e) - (b**2 - a**2))


def stiffness_array(G, bulk_compliance, *, law, inner_radius, thickness, length) -> np.ndarray:
    """Complex (k*_x, k*_y) (N, 2), N/m, of N bushes on constant materials (0 Hz moduli).

    The array form of :meth:`Bushing.radial_stiffness` for sweeps
    (:mod:`rbh.study.variants`): G, bulk_compliance and the sizes are arrays
    (N,) or scalars.  :func:`thin_layer_bush_stiffness` is elementwise already;
    the long law's D uses :func:`_log_term_array`.
    """
    a = np.asarray(inner_radius, dtype=float)
    t = np.asarray(thickness, dtype=float)
    L = np.asarray(length, dtype=float)
    G = np.atleast_1d(np.asarray(G, dtype=complex))
    Kc = np.asarray(bulk_compliance, dtype=complex)
    if law == "long":
        b = a + t
        r = G * Kc / (1 - 2 * G * Kc / 3)
        D = _log_term_array(a, b)
        k = (
            4
            * np.pi
            * G
            * L
            * (1 + 2 * r)
            * (1 + 3 * r)
            * (a**2 + b**2)
            / ((1 + 3 * r) ** 2 * D + 4 * r * (1 + 2 * r) * (b**2 - a**2))
        )
    else:
        k = thin_layer_bush_stiffness(G, Kc, a, t, L)
    k = np.atleast_1d(k)
    return np.stack([k, k], axis=-1)


def strains_array(deflection, force, G, bulk_compliance, *, law, inner_radius, thickness, length) -> dict:
    """:meth:`Bushing.strains` of N bushes: each value (N,), from deflections and forces (N, 2) and 0 Hz moduli."""
    G = np.atleast_1d(np.asarray(G, dtype=complex))
    Kc = np.asarray(bulk_compliance, dtype=complex)
    a = np.asarray(inner_radius, dtype=float)
    t = np.asarray(thickness, dtype=float)
    L = np.asarray(length, dtype=float)
    d = np.hypot(deflection[:, 0], deflection[:, 1])
    R = a + t / 2
    mu = _mu(G, Kc, R, t)
    amp = (1 - 2 * G * Kc / 3) * 12 * G / (t**3 * mu**2)
    ends = np.zeros(d.shape)
    if law == "thin-layer":
        y = mu * L / 2
        far = np.abs(y.real) >= 700
        amp = amp * (1 - np.where(far, 0.0, 1 / np.cosh(np.where(far, 0.0, y))))
        big = np.abs(y.real) >= 20
        tanh = np.where(big, 1.0, np.tanh(np.where(big, 0.0, y)))
        ends = (6 * d * tanh / (t**2 * mu)).real
    circ = t / (2 * G.real) * amp.real / R * d
    nominal = d / t
    bond = np.maximum(circ, ends)
    N = d.shape[0]
    out = {
        "strain": nominal + bond,
        "nominal_strain": nominal,
        "bond_shear_strain": bond,
        "projected_stress_pa": np.hypot(force[:, 0], force[:, 1]) / (2 * a * L),
        "peak_pressure_pa": amp.real * d,
    }
    return {k: np.broadcast_to(v, (N,)).astype(float) for k, v in out.items()}
