"""Bonded polyurethane pads loaded in compression (normal) and shear (tangential).

A thin pad bonded between rigid plates and compressed cannot bulge freely:
the nearly incompressible polymer must flow sideways against the bonds,
which builds up a pressure and makes the pad many times stiffer than E A / t.
The stiffening is governed by the *shape factor* S, loaded area over
force-free (bulge) area: S = D / (4 t) for a disc of diameter D, S = w l /
(2 (w + l) t) for a w x l rectangle.  The apparent compression modulus E_c
gives k_n = E_c A / t normal to the pad; tangentially the pad shears,
k_s = G A / t (simple shear is isochoric).

Two laws (``law = ...``; ``thin-layer`` is the default):

``gent-lindley`` (Gent & Lindley 1959)
    E_a = E (1 + beta S^2) with beta = 2 (circular, square and moderately
    rectangular pads), corrected for the finite bulk modulus K by adding the
    compliances: 1 / E_c = 1 / E_a + 1 / K.  For S -> 0, E_c -> E K / (E + K)
    (E for an incompressible material).
``thin-layer`` (pressure solution of thin-layer theory)
    The lubrication approximation of the layer (Gent & Lindley 1959; Gent,
    Engineering with Rubber, ch. "Elasticity"; Gent 1994): the pressure p
    obeys nabla^2 p - beta^2 p = -12 G eps / t^2 with beta^2 = 12 G / (K t^2)
    and p = 0 on the free edge.  Solved in closed form for the disc,
    p_mean = K eps I2(x) / I0(x) with x = beta D / 2 (-> 6 G S^2 eps for
    K -> inf), and for the rectangle by a single Fourier series (exact for
    any aspect ratio; -> 4 G S^2 eps for a long strip and 6.75 G S^2 eps for a
    square when K -> inf).  The normal stress of the thin layer is the
    pressure plus the deviatoric 2 G eps of the uniform compression
    (sigma_zz = -p + 2 G dw/dz, dw/dz = -eps), so

        E_c = 2 G + (1 - 2 G / (3 K)) p_mean / eps,

    the same non-pressure term as the bushing's thin-layer law.  For
    S -> inf it is exactly the confined (P-wave) modulus K + 4 G / 3.  (With
    E in place of 2 G, as rbh had before, E_c tends to E for S -> 0 but is
    about G too stiff for thin pads: 2 % at S = 5 for an incompressible
    disc; thin-layer theory itself is only meant for S >= 1, and S < 1 is
    flagged.)

Per direction: ``pads_y`` pads with their normal along y (compressed by a y
motion, sheared by x) and ``pads_x`` pads with their normal along x::

    k_y = (pads_y E_c + pads_x G) A / t,    k_x = (pads_x E_c + pads_y G) A / t

Static checks: mean compressive strain delta_n / t and stress, shear strain
delta_s / t, and the shear strain at the bonded edge that the pressure flow
causes, gamma_edge = (t / (2 G)) |grad p| at the edge (6 S eps for an
incompressible disc or strip; for a rectangle that of the strip across its
short side, an upper estimate).  The design strain is the largest of the
compressive strain and gamma_edge + the shear strain.

Validity: small strains (linear elasticity), rigid bonded plates, a thin
layer (S >= 1: below, the pad bends in shear and thin-layer theory is
approximate; flagged).  Whatever the law chosen, a warning says when the two
laws differ by more than 5 % (:data:`LAW_TOLERANCE`): Gent-Lindley's
beta = 2 and its series bulk correction are approximations (10-12 % stiffer
than the thin-layer solution at S = 5-10 for the shipped PU, up to ~18 %
where E_a ~ K), so there the choice of law matters.

References
----------
A. N. Gent, P. B. Lindley, "The compression of bonded rubber blocks",
Proc. Inst. Mech. Eng. 173 (1959) 111-122.
A. N. Gent, E. A. Meinecke, "Compression, bending, and shear of bonded
rubber blocks", Polym. Eng. Sci. 10 (1970) 48-53.
A. N. Gent, "Compression of rubber blocks", Rubber Chem. Technol. 67 (1994) 549-558.
A. N. Gent (ed.), Engineering with Rubber: How to Design Rubber Components,
3rd ed., Hanser, 2012, ch. 3 (Elasticity).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ..fields import Fields
from .layer import DEFAULT_ALLOWABLE_STRAIN, Layer, read_layer_common

__all__ = [
    "CompressionPad",
    "DEFAULT_LAW",
    "LAWS",
    "SHAPES",
    "apparent_modulus",
    "from_config",
    "gent_lindley_modulus",
    "pressure_disc",
    "pressure_rectangle",
    "rectangle_series_bound",
    "shape_factor",
    "thin_layer_modulus",
]

LAWS = ("gent-lindley", "thin-layer")
SHAPES = ("rectangle", "disc")

#: Gent & Lindley's shape constant beta in E (1 + beta S^2)
GENT_LINDLEY_BETA = 2.0
#: relative difference between the two laws above which a pad is flagged
LAW_TOLERANCE = 0.05
#: the default law (the closer to exact elasticity for thin pads)
DEFAULT_LAW = "thin-layer"


# --------------------------------------------------------------------------- stable special functions
def _h(z):
    """3 (1 - tanh z / z) / z^2, -> 1 for z -> 0 (complex, vectorised)."""
    z = np.asarray(z, dtype=complex)
    small = np.abs(z) < 0.05
    if not small.any():  # the usual case over a frequency grid: no masked copies
        return 3 * (1 - _tanh(z) / z) / (z * z)
    out = np.empty(z.shape, dtype=complex)
    zs = z[small] ** 2
    out[small] = 1 - 2 * zs / 5 + 17 * zs**2 / 105 - 62 * zs**3 / 945
    zl = z[~small]
    out[~small] = 3 * (1 - _tanh(zl) / zl) / zl**2
    return out


def _tanh(z):
    """tanh of complex z without overflow for large |Re z|."""
    z = np.asarray(z, dtype=complex)
    if z.size and z.real.min() >= 0 and (z.real**2 + z.imag**2).min() >= 0.25:
        # (1 - e) / (1 + e), e = exp(-2 z): about half the cost of numpy's complex tanh, |e| <= 1 (no overflow),
        # and 1 - e keeps its relative accuracy for |z| >= 1/2 (within a few 1e-16 of np.tanh)
        e = np.exp(-2 * z)
        return (1 - e) / (1 + e)
    big = np.abs(z.real) > 20
    if not big.any():
        return np.tanh(z)
    out = np.empty(z.shape, dtype=complex)
    out[big] = np.sign(z.real[big])
    out[~big] = np.tanh(z[~big])
    return out


def _g_disc(x):
    """8 I2(x) / (x^2 I0(x)), -> 1 for x -> 0 (complex, vectorised)."""
    x = np.asarray(x, dtype=complex)
    out = np.empty(x.shape, dtype=complex)
    small = np.abs(x) < 1e-4
    out[small] = 1 - x[small] ** 2 / 6
    xl = x[~small]
    from scipy import special

    out[~small] = 8 * special.ive(2, xl) / (xl**2 * special.ive(0, xl))
    return out


def _q_disc(x):
    """I1(x) / (x I0(x)), -> 1/2 for x -> 0."""
    x = np.asarray(x, dtype=complex)
    out = np.empty(x.shape, dtype=complex)
    small = np.abs(x) < 1e-4
    out[small] = 0.5 - x[small] ** 2 / 16
    xl = x[~small]
    from scipy import special

    out[~small] = special.ive(1, xl) / (xl * special.ive(0, xl))
    return out


# --------------------------------------------------------------------------- thin-layer pressure
def shape_factor(shape: str, width: float, length: float | None, thickness: float) -> float:
    """S = loaded area / force-free area: D / (4 t) (disc), w l / (2 (w + l) t) (rectangle)."""
    if shape == "disc":
        return width / (4 * thickness)
    return width * length / (2 * (width + length) * thickness)


def pressure_disc(G, bulk_compliance, diameter: float, thickness: float) -> np.ndarray:
    """Mean thin-layer pressure per unit compressive strain of a bonded disc, Pa.

    K I2(x) / I0(x), x = beta D / 2, beta^2 = 12 G / (K t^2); = 6 G S^2 g(x)
    with g -> 1 when K -> inf.  Complex moduli allowed.
    """
    G = np.atleast_1d(np.asarray(G, dtype=complex))
    S = diameter / (4 * thickness)
    x = np.sqrt(48 * G * S**2 * np.asarray(bulk_compliance, dtype=complex))
    return 6 * G * S**2 * _g_disc(x)


#: terms of the rectangle's end series always summed (m = 1, 3, ..., 2 N0 - 1)
RECT_MIN_TERMS = 64


def _rect_terms(beta_abs_a: np.ndarray) -> np.ndarray:
    """Per-point length N of the rectangle's end series: 64 + 4 ceil(|beta| a / pi), at most 20 000.

    The rule of each point alone, so that a value does not depend on the
    frequencies it is evaluated with (see :func:`pressure_rectangle`).
    """
    if not np.all(np.isfinite(beta_abs_a)):
        raise InputError("support.material", "non-finite moduli", "finite complex moduli G*, 1/K* at every frequency")
    return np.minimum(20000, RECT_MIN_TERMS + 4 * np.ceil(beta_abs_a / math.pi)).astype(np.int64)


def rectangle_series_bound(width: float, length: float, n_terms) -> np.ndarray:
    """Upper bound of the neglected tail of the end series after ``n_terms`` terms, m^2.

    With a <= b the sides and Re beta^2 >= 0 (G/K with a non-negative real
    part): |gamma_m| >= Re gamma_m >= m pi / a and |tanh z| <= coth(Re z), so
    each neglected term is at most 16 a^3 coth(pi b / (2 a)) / (b (m pi)^5),
    and the odd m >= M = 2 N + 1 sum to at most
    16 a^3 coth(pi b / (2 a)) / (b pi^5) (M^-5 + M^-4 / 8).  Compare with
    p_mean / eps / (12 G / t^2), the bracket of :func:`pressure_rectangle`
    (a^2 / 12 at most).
    """
    a, b = min(width, length), max(width, length)
    M = 2.0 * np.asarray(n_terms, dtype=float) + 1.0
    coth = 1.0 / math.tanh(math.pi * b / (2 * a))
    return 16 * a**3 * coth / (b * math.pi**5) * (M**-5 + M**-4 / 8)


def _end_terms(beta2: np.ndarray, a: float, b: float, m: np.ndarray) -> np.ndarray:
    """Sum over the odd ``m`` of 16 tanh(gamma_m b / 2) / ((m pi)^2 b gamma_m^3) for each beta2 (nf,)."""
    c2 = (m * math.pi / a) ** 2
    g2 = beta2[:, None] + c2[None, :]
    gam = np.sqrt(g2)
    # gamma^3 as gamma^2 * gamma: a complex power costs an exp and a log per term
    inv = (16 / ((m * math.pi) ** 2 * b))[None, :] / (g2 * gam)
    n_tanh = m.size
    if np.all(beta2.real >= 0):
        # Re gamma_m >= m pi / a: where (m pi / a) b / 2 > 20 tanh is 1 in double precision (as _tanh gives)
        n_tanh = int(np.searchsorted(m * math.pi / a * b / 2, 20.0, side="right"))
    if n_tanh:
        inv[:, :n_tanh] *= _tanh(gam[:, :n_tanh] * (b / 2))
    return inv.sum(axis=1)


#: binomial coefficients of (1 + u)^(-3/2), for the expansion of the series' far terms
_RECT_K = 18
_RECT_BINOM = np.cumprod(np.concatenate([[1.0], [-(k + 1.5) / (k + 1) for k in range(_RECT_K - 1)]]))
#: up to this many frequencies the series is summed term by term (cheaper than the expansion's set-up)
_RECT_SMALL = 8
#: largest |beta a / (pi m)|^2 at which the far terms are expanded (error ~ 4 * 0.1^18 of them)
_RECT_U_MAX = 0.1


@functools.lru_cache(maxsize=64)
def _far_sums(m0: int, n_max: int) -> np.ndarray:
    """Partial sums of m^-(5 + 2k) over odd m from 2 n_max - 1 down to m0: (K, terms), read-only.

    Column j sums the m from the largest down to the j-th (descending, for
    round-off); kept because a modal iteration asks for one frequency at a
    time with the same (m0, n).
    """
    m = np.arange(2.0 * n_max - 1, m0 - 1, -2.0)  # descending
    inv_m2 = 1.0 / m**2
    powers = m**-5.0 * np.cumprod(np.concatenate([np.ones((1, m.size)), np.repeat(inv_m2[None, :], _RECT_K - 1, 0)]), 0)
    csum = np.cumsum(powers, axis=1)
    csum.flags.writeable = False
    return csum


def _end_series(beta2: np.ndarray, a: float, b: float, n: np.ndarray) -> np.ndarray:
    """The end series of :func:`pressure_rectangle` up to m = 2 n - 1 for each beta2 (nf,), n (nf,).

    Near terms are summed as they are; the far ones, where tanh = 1 and
    u = (beta a / (m pi))^2 is small, are
    16 a^3 / (pi^5 b) m^-5 (1 + u)^(-3/2), expanded in u so that their sum
    over m is a polynomial in (beta a / pi)^2 whose coefficients are sums of
    m^-(5 + 2k) (the same for every frequency of equal n).  The value is the
    truncated series of today to round-off (~1e-16 of it): only the
    evaluation is faster (about 10 explicit terms instead of 64+).
    """
    if beta2.size == 0:
        return np.zeros(0, dtype=complex)
    n_min, n_max = int(n.min()), int(n.max())
    if beta2.size <= _RECT_SMALL and n_min == n_max:
        # a few frequencies (a modal iteration): the expansion's fixed cost exceeds its gain
        return _end_terms(beta2, a, b, 2 * np.arange(n_min) + 1.0)
    U = beta2 * (a / math.pi) ** 2
    u_max = float(np.max(np.abs(U)))
    # first expanded m: tanh exactly 1 there and u <= _RECT_U_MAX
    m0 = max(40 * a / (math.pi * b), math.sqrt(u_max / _RECT_U_MAX), 1.0)
    m0 = 2 * math.ceil((m0 - 1) / 2) + 1  # odd
    if beta2.size <= _RECT_SMALL or m0 > 2 * n_min - 1 or np.any(beta2.real < 0):
        # a few frequencies, nothing to expand, or Re beta^2 < 0 (outside the expansion's
        # assumptions): every term summed
        out = np.empty(beta2.shape, dtype=complex)
        for nt in np.unique(n):
            sel = n == nt
            out[sel] = _end_terms(beta2[sel], a, b, 2 * np.arange(int(nt)) + 1.0)
        return out
    near = _end_terms(beta2, a, b, np.arange(1.0, m0, 2.0))
    if n_min == n_max:  # the usual case: one series length, no unique/inverse needed
        uniq, inverse = n[:1], None
    else:
        uniq, inverse = np.unique(n, return_inverse=True)
    csum = _far_sums(m0, int(uniq[-1]))
    # for n < n_max the terms above 2 n - 1 are left out: subtract the partial sum of those
    top = (2 * int(uniq[-1]) - 1 - (2 * uniq - 1)) // 2  # number of leading entries of m above 2 n - 1
    coef = csum[:, -1][None, :] - np.where(top[:, None] > 0, csum[:, np.maximum(top - 1, 0)].T, 0.0)
    coef = coef * _RECT_BINOM[None, :]  # (n unique, K)
    c = coef[inverse] if inverse is not None else np.broadcast_to(coef[0], (U.size, _RECT_K))
    far = c[:, -1].astype(complex)
    for k in range(_RECT_K - 2, -1, -1):  # Horner in U
        far = far * U + c[:, k]
    return near + 16 * a**3 / (math.pi**5 * b) * far


def pressure_rectangle(G, bulk_compliance, width: float, length: float, thickness: float) -> np.ndarray:
    """Mean thin-layer pressure per unit compressive strain of a bonded w x l rectangle, Pa.

    With a <= b the sides, beta^2 = 12 G / (K t^2), gamma_m^2 = beta^2 + (m pi / a)^2::

        p_mean / eps = 12 G / t^2 [a^2 / 12 h(beta a / 2)
                                   - sum_{m odd} 8 / (m pi)^2 * 2 tanh(gamma_m b / 2) / (gamma_m^3 b)]

    h(z) = 3 (1 - tanh z / z) / z^2.  The first term is the long strip of
    width a; the series (terms ~ m^-5) is the effect of the short ends.

    Notes
    -----
    The series is cut after N = 64 + 4 ceil(|beta| a / pi) terms, chosen for
    each frequency from its own beta (at most 20 000), so that a value is the
    same whichever frequencies it is evaluated with (to round-off: the far
    terms are summed by an expansion, see :func:`_end_series`).  The neglected tail is at most
    :func:`rectangle_series_bound` (2e-10 a^2 for a square at N = 64, i.e.
    ~6e-9 of the bracket; less for longer sides or larger beta).
    """
    G = np.atleast_1d(np.asarray(G, dtype=complex))
    Kc = np.broadcast_to(np.asarray(bulk_compliance, dtype=complex), G.shape)
    a, b = min(width, length), max(width, length)
    beta2 = 12 * G * Kc / thickness**2
    beta = np.sqrt(beta2)
    strip = a**2 / 12 * _h(beta * a / 2)
    flat2 = beta2.reshape(-1)
    ends = _end_series(flat2, a, b, _rect_terms(np.abs(beta.reshape(-1)) * a))
    return 12 * G / thickness**2 * (strip - ends.reshape(G.shape))


def _edge_gradient(shape, G, Kc, width, length, thickness):
    """|grad p| at the free edge per unit compressive strain (Pa/m): disc exact, rectangle via its short strip."""
    beta = np.sqrt(12 * G * Kc / thickness**2)
    if shape == "disc":
        R = width / 2
        return 12 * G / thickness**2 * R * _q_disc(beta * R)
    a = min(width, length)
    z = beta * a / 2
    ratio = np.where(np.abs(z) < 1e-8, 1.0 + 0j, _tanh(z) / np.where(np.abs(z) < 1e-8, 1.0, z))
    return 12 * G / thickness**2 * (a / 2) * ratio


def gent_lindley_modulus(E, bulk_compliance, S: float, beta: float = GENT_LINDLEY_BETA) -> np.ndarray:
    """Gent & Lindley (1959): 1 / E_c = 1 / (E (1 + beta S^2)) + 1 / K."""
    Ea = np.atleast_1d(np.asarray(E, dtype=complex)) * (1 + beta * S**2)
    return Ea / (1 + Ea * np.asarray(bulk_compliance, dtype=complex))


def thin_layer_modulus(E, G, bulk_compliance, shape, width, length, thickness) -> np.ndarray:
    """E_c = 2 G + (1 - 2 G / (3 K)) p_mean / eps from the thin-layer pressure solution.

    ``E`` is not used (the argument is kept so that both laws take the same moduli).
    """
    G = np.atleast_1d(np.asarray(G, dtype=complex))
    Kc = np.asarray(bulk_compliance, dtype=complex)
    if shape == "disc":
        p = pressure_disc(G, Kc, width, thickness)
    else:
        p = pressure_rectangle(G, Kc, width, length, thickness)
    return 2 * G + (1 - 2 * G * Kc / 3) * p


def apparent_modulus(law, moduli, shape, width, length, thickness) -> np.ndarray:
    """E_c of ``law`` (one of :data:`LAWS`) for :class:`~rbh.materials.Moduli`, Pa (nf,)."""
    if law == "gent-lindley":
        return gent_lindley_modulus(moduli.E, moduli.bulk_compliance, shape_factor(shape, width, length, thickness))
    return thin_layer_modulus(moduli.E, moduli.G, moduli.bulk_compliance, shape, width, length, thickness)


# --------------------------------------------------------------------------- the support
@dataclass(frozen=True)
class CompressionPad(Layer):
    """Bonded pads, compressed along their normal and sheared across it.

    Parameters
    ----------
    material : rbh.materials.Material
    thickness : float
        Pad thickness t, m.
    shape : str
        ``"rectangle"`` (``width`` x ``length``) or ``"disc"`` (diameter ``width``).
    width : float
        Rectangle side or disc diameter, m.
    length : float, optional
        Other rectangle side, m (default: ``width``, a square).
    pads_x, pads_y : int
        Number of pads with their normal along x / along y (all in parallel).
    law : str
        ``"thin-layer"`` (default) or ``"gent-lindley"`` (see module notes).
    damping_law, omega_n, allowable_strain
        As for every layer (:mod:`rbh.support.layer`).
    """

    material: Any
    thickness: float
    width: float
    shape: str = "rectangle"
    length: float | None = None
    pads_x: int = 0
    pads_y: int = 1
    law: str = DEFAULT_LAW
    damping_law: str = "hysteretic"
    omega_n: str | float = "outer"
    allowable_strain: float = DEFAULT_ALLOWABLE_STRAIN
    kind = "compression-pad"

    def __post_init__(self):
        if self.shape not in SHAPES:
            raise InputError("support.shape", self.shape, "one of " + ", ".join(map(repr, SHAPES)))
        if self.law not in LAWS:
            raise InputError("support.law", self.law, "one of " + ", ".join(map(repr, LAWS)))
        if self.shape == "disc":
            if self.length is not None:
                raise InputError("support.length", self.length, "no length for a disc (give its diameter)")
        elif self.length is None:
            object.__setattr__(self, "length", self.width)
        for name in ("thickness", "width") + (("length",) if self.shape == "rectangle" else ()):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"support.{name}", v, "a length > 0 in m")
        for name in ("pads_x", "pads_y"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise InputError(f"support.{name}", v, "a number of pads >= 0")
        if self.pads_x + self.pads_y == 0:
            raise InputError("support.pads_y", self.pads_y, "at least one pad (pads_x + pads_y >= 1)")
        self._check_common()
        self._emit_validity()

    @property
    def area(self) -> float:
        """Loaded area of one pad, m^2."""
        if self.shape == "disc":
            return math.pi * self.width**2 / 4
        return self.width * self.length

    @property
    def S(self) -> float:
        """Shape factor (-)."""
        return shape_factor(self.shape, self.width, self.length, self.thickness)

    def apparent_modulus(self, omega, law: str | None = None) -> np.ndarray:
        """E_c*(omega), Pa (nf,), of ``law`` (default: the pad's)."""
        m = self.material.moduli(np.atleast_1d(np.asarray(omega, dtype=float)))
        return apparent_modulus(law or self.law, m, self.shape, self.width, self.length, self.thickness)

    def stiffness_from_moduli(self, moduli) -> np.ndarray:
        Ec = apparent_modulus(self.law, moduli, self.shape, self.width, self.length, self.thickness)
        a_t = self.area / self.thickness
        kx = (self.pads_x * Ec + self.pads_y * moduli.G) * a_t
        ky = (self.pads_y * Ec + self.pads_x * moduli.G) * a_t
        return np.stack([kx, ky], axis=-1)

    def geometry(self) -> dict:
        d = {"law": self.law, "shape": self.shape, "thickness_m": self.thickness}
        if self.shape == "disc":
            d["diameter_m"] = self.width
        else:
            d["width_m"], d["length_m"] = self.width, self.length
        m0 = self.material.moduli(0.0)
        d.update(
            {
                "pads_x": self.pads_x,
                "pads_y": self.pads_y,
                "area_per_pad_m2": self.area,
                "shape_factor": self.S,
                "apparent_modulus_pa_0hz": float(self.apparent_modulus(0.0)[0].real),
                "shear_modulus_pa_0hz": float(m0.G[0].real),
            }
        )
        return d

    def validity(self) -> list[str]:
        out = []
        if self.S < 1:
            out.append(
                f"compression-pad: shape factor S = {self.S:.3g} < 1: not a thin layer (the shear "
                "stiffness G A / t neglects bending; the thin-layer pressure solution is approximate)"
            )
        gl = self.apparent_modulus(0.0, "gent-lindley")[0].real
        tl = self.apparent_modulus(0.0, "thin-layer")[0].real
        diff = gl / tl - 1
        if abs(diff) > LAW_TOLERANCE:
            if self.S < 1:
                advice = "neither law is reliable below S = 1"
            elif self.law == "gent-lindley":
                advice = "consider law = 'thin-layer'"
            else:
                advice = "the thin-layer law used here is the closer to exact elasticity"
            out.append(
                f"compression-pad: the Gent-Lindley modulus differs by {100 * diff:+.0f} % from the "
                f"thin-layer pressure solution here (S = {self.S:.3g}, E_a/K = "
                f"{self._ea_over_k():.3g}); its beta = 2 and bulk correction are approximations: {advice}"
            )
        return out

    def _ea_over_k(self) -> float:
        m = self.material.moduli(0.0)
        return float((m.E[0] * (1 + GENT_LINDLEY_BETA * self.S**2) * m.bulk_compliance[0]).real)

    def strains(self, deflection, force, moduli) -> dict:
        """Compressive, shear and bond-edge shear strains; mean stresses (see module notes)."""
        G = moduli.G[0].real
        Ec = apparent_modulus(self.law, moduli, self.shape, self.width, self.length, self.thickness)[0].real
        grad = _edge_gradient(self.shape, moduli.G, moduli.bulk_compliance, self.width, self.length, self.thickness)[
            0
        ].real
        edge_per_strain = self.thickness / (2 * G) * grad
        dx, dy = abs(deflection[0]), abs(deflection[1])
        groups = []  # (compressive, shear) strain of each pad orientation present
        if self.pads_y:
            groups.append((dy / self.thickness, dx / self.thickness))
        if self.pads_x:
            groups.append((dx / self.thickness, dy / self.thickness))
        comp = max(g[0] for g in groups)
        shear = max(g[1] for g in groups)
        edge = max(edge_per_strain * g[0] for g in groups)
        design = max(max(g[0], edge_per_strain * g[0] + g[1]) for g in groups)
        return {
            "strain": float(design),
            "compressive_strain": float(comp),
            "shear_strain": float(shear),
            "bond_edge_shear_strain": float(edge),
            "compressive_stress_pa": float(Ec * comp),
            "shear_stress_pa": float(G * shear),
        }


def from_config(fields: Fields) -> CompressionPad:
    """``[support] type = "compression-pad"``: material, thickness, shape, width (or diameter), length,
    pads_x, pads_y, law, damping, omega_n, temperature, allowable_strain."""
    common = read_layer_common(fields, default_damping="hysteretic")
    shape = fields.choice("shape", SHAPES, "rectangle")
    t = fields.quantity("thickness", "length", positive=True)
    if shape == "disc":
        if "width" in fields:
            raise InputError(fields.name("width"), fields.raw("width"), "'diameter' for a disc")
        width = fields.quantity("diameter", "length", positive=True)
        length = None
        if "length" in fields:
            raise InputError(fields.name("length"), fields.raw("length"), "no length for a disc")
    else:
        if "diameter" in fields:
            raise InputError(
                fields.name("diameter"),
                fields.raw("diameter"),
                "'width' and 'length' for a rectangle (or shape = 'disc')",
            )
        width = fields.quantity("width", "length", positive=True)
        length = fields.quantity("length", "length", width, positive=True)
    pads_x = fields.number("pads_x", 0, low=0, integer=True)
    pads_y = fields.number("pads_y", 1 if pads_x == 0 else 0, low=0, integer=True)
    law = fields.choice("law", LAWS, DEFAULT_LAW)
    try:
        return CompressionPad(
            thickness=t, width=width, shape=shape, length=length, pads_x=pads_x, pads_y=pads_y, law=law, **common
        )
    except InputError as exc:
        if exc.field.startswith("support.") and fields.path != "support":
            raise InputError(fields.path + exc.field[len("support") :], exc.value, exc.expected) from None
        raise


# --------------------------------------------------------------------------- many pads at once (sweeps)
#: complex terms of the rectangle's end series evaluated at once by :func:`pressure_rectangle_array`
_ARRAY_BLOCK = 1 << 20


def pressure_rectangle_array(G, bulk_compliance, width, length, thickness) -> np.ndarray:
    """:func:`pressure_rectangle` at 0 Hz for N rectangles of their own sides and thickness: (N,) complex, Pa.

    Every argument is an array (N,) or a scalar.  Each design's end series
    is cut where :func:`pressure_rectangle` cuts it (64 + 4 ceil(|beta| a / pi)
    terms, from its own beta and short side a) and summed term by term, so a
    value equals the one-pad law's to round-off (the one-pad law sums the far
    terms by an expansion that equals the same truncated series to ~1e-16).
    The terms are evaluated in blocks of at most ``_ARRAY_BLOCK`` (memory is
    bounded whatever N and series length).
    """
    G, Kc, w, l, t = np.broadcast_arrays(
        *(
            np.atleast_1d(np.asarray(v, dtype=c))
            for v, c in ((G, complex), (bulk_compliance, complex), (width, float), (length, float), (thickness, float))
        )
    )
    a, b = np.minimum(w, l), np.maximum(w, l)
    beta2 = 12 * G * Kc / t**2
    beta = np.sqrt(beta2)
    strip = a**2 / 12 * _h(beta * a / 2)
    n = _rect_terms(np.abs(beta) * a)
    ends = np.zeros(G.shape, dtype=complex)
    order = np.argsort(n, kind="stable")  # designs of similar series length share a block
    start = 0
    while start < order.size:
        stop = start + 1
        while stop < order.size and (stop + 1 - start) * n[order[stop]] <= _ARRAY_BLOCK:
            stop += 1
        rows = order[start:stop]
        nt = int(n[rows].max())
        m = 2 * np.arange(nt) + 1.0
        ar, br = a[rows, None], b[rows, None]
        g2 = beta2[rows, None] + (m[None, :] * math.pi / ar) ** 2
        gam = np.sqrt(g2)
        term = 16 / ((m[None, :] * math.pi) ** 2 * br) / (g2 * gam) * _tanh(gam * (br / 2))
        term[m[None, :] > 2 * n[rows, None] - 1] = 0.0  # each design's own series length
        ends[rows] = term.sum(axis=1)
        start = stop
    return 12 * G / t**2 * (strip - ends)


def apparent_modulus_array(law, E, G, bulk_compliance, shape, width, length, thickness) -> np.ndarray:
    """E_c (N,) complex, Pa, of ``law`` for N pads: :func:`apparent_modulus` over arrays of moduli and sizes.

    ``length`` is ignored for a disc (``width`` is its diameter).  The disc's
    closed form and Gent-Lindley's are elementwise already; the rectangle's
    series is :func:`pressure_rectangle_array`.
    """
    G = np.atleast_1d(np.asarray(G, dtype=complex))
    Kc = np.asarray(bulk_compliance, dtype=complex)
    width, thickness = np.asarray(width, dtype=float), np.asarray(thickness, dtype=float)
    if law == "gent-lindley":
        L = None if shape == "disc" else np.asarray(length, dtype=float)
        S = width / (4 * thickness) if shape == "disc" else width * L / (2 * (width + L) * thickness)
        return gent_lindley_modulus(E, Kc, S)
    if shape == "disc":
        p = pressure_disc(G, Kc, width, thickness)
    else:
        p = pressure_rectangle_array(G, Kc, width, length, thickness)
    return 2 * G + (1 - 2 * G * Kc / 3) * p


def stiffness_array(E, G, bulk_compliance, *, shape, law, width, length, thickness, pads_x, pads_y) -> np.ndarray:
    """Complex (k*_x, k*_y) (N, 2), N/m, of N compression pads on constant materials (0 Hz moduli).

    The array form of :meth:`CompressionPad.stiffness_from_moduli` for sweeps
    (:mod:`rbh.study.variants`): E, G, bulk_compliance (complex, Pa, 1/Pa) and
    the sizes (m) are arrays (N,) or scalars; ``pads_x``, ``pads_y``,
    ``shape``, ``law`` are one value for all designs.
    """
    Ec = apparent_modulus_array(law, E, G, bulk_compliance, shape, width, length, thickness)
    width, thickness = np.asarray(width, dtype=float), np.asarray(thickness, dtype=float)
    area = math.pi * width**2 / 4 if shape == "disc" else width * np.asarray(length, dtype=float)
    a_t = area / thickness
    G = np.asarray(G, dtype=complex)
    kx = (pads_x * Ec + pads_y * G) * a_t
    ky = (pads_y * Ec + pads_x * G) * a_t
    return np.stack(np.broadcast_arrays(kx, ky), axis=-1)


def strains_array(deflection, E, G, bulk_compliance, *, shape, law, width, length, thickness, pads_x, pads_y) -> dict:
    """:meth:`CompressionPad.strains` of N pads: each value (N,), from deflections (N, 2) in m and 0 Hz moduli."""
    G = np.asarray(G, dtype=complex)
    Kc = np.asarray(bulk_compliance, dtype=complex)
    t = np.asarray(thickness, dtype=float)
    w = np.asarray(width, dtype=float)
    Ec = apparent_modulus_array(law, E, G, Kc, shape, w, length, t).real
    beta = np.sqrt(12 * G * Kc / t**2)
    if shape == "disc":
        grad = (12 * G / t**2 * (w / 2) * _q_disc(np.atleast_1d(beta * (w / 2)))).real
    else:
        a = np.minimum(w, np.asarray(length, dtype=float))
        z = np.atleast_1d(beta * a / 2)
        tiny = np.abs(z) < 1e-8
        ratio = np.where(tiny, 1.0 + 0j, _tanh(np.where(tiny, 1.0, z)) / np.where(tiny, 1.0, z))
        grad = (12 * G / t**2 * (a / 2) * ratio).real
    Gr = G.real
    edge_per_strain = t / (2 * Gr) * grad
    d = np.asarray(deflection, dtype=float)
    dx, dy = np.abs(d[:, 0]), np.abs(d[:, 1])
    groups = []
    if pads_y:
        groups.append((dy / t, dx / t))
    if pads_x:
        groups.append((dx / t, dy / t))
    comp = np.max([g[0] for g in groups], axis=0)
    shear = np.max([g[1] for g in groups], axis=0)
    edge = np.max([edge_per_strain * g[0] for g in groups], axis=0)
    design = np.max([np.maximum(g[0], edge_per_strain * g[0] + g[1]) for g in groups], axis=0)
    N = d.shape[0]
    out = {
        "strain": design,
        "compressive_strain": comp,
        "shear_strain": shear,
        "bond_edge_shear_strain": edge,
        "compressive_stress_pa": Ec * comp,
        "shear_stress_pa": Gr * shear,
    }
    return {k: np.broadcast_to(v, (N,)).astype(float) for k, v in out.items()}
