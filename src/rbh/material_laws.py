"""Material laws of the support layer: complex moduli E*(omega), G*(omega), 1/K* at a service temperature.

:class:`ConstantMaterial` (E, eta: the paper's material), :class:`FractionalZener`
(four-parameter fractional derivative model) and :class:`TabulatedMaterial`
(a DMA isotherm, interpolated), all subclasses of :class:`Material`, which
applies the temperature shift (:mod:`rbh.temperature_shift`) and gives G* and
the bulk compliance from nu or a bulk modulus.  :mod:`rbh.materials` reads
them from configurations and ships a library of typical polyurethanes; its
module notes give the laws' equations and references.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InputError, ValidityWarning
from .temperature_shift import NoShift, _check_positive

__all__ = ["ConstantMaterial", "FractionalZener", "Material", "Moduli", "TabulatedMaterial", "USER_STATUS"]

#: status of a material given by the user (shipped data say "typical, not measured")
USER_STATUS = "given by the user"


@dataclass(frozen=True)
class Moduli:
    """Complex moduli over frequency, each an ndarray (nf,).

    Attributes
    ----------
    E : Young's modulus E*, Pa.
    G : shear modulus G*, Pa.
    bulk_compliance : 1/K*, 1/Pa (0 for an incompressible material).
    """

    E: np.ndarray
    G: np.ndarray
    bulk_compliance: np.ndarray

    @property
    def K(self) -> np.ndarray:
        """Bulk modulus K*, Pa (inf where incompressible)."""
        with np.errstate(divide="ignore"):
            return np.where(
                self.bulk_compliance == 0, np.inf, 1.0 / np.where(self.bulk_compliance == 0, 1.0, self.bulk_compliance)
            )


# --------------------------------------------------------------------------- temperature shifts


class Material:
    """Base of the elastomer laws (a frozen dataclass in each subclass).

    Every subclass has the fields ``nu`` or ``bulk_modulus`` (exactly one),
    ``shift`` (a temperature shift), ``temperature`` (service temperature in
    K, None for T_ref), ``name``, ``source`` and ``status``, and implements
    :meth:`_reduced_modulus` (E* at the reference temperature).
    """

    law = "?"

    # -- to implement
    def _reduced_modulus(self, omega_reduced: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def _parameters(self) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError

    # -- common behaviour
    def _check_elastic(self):
        if (self.nu is None) == (self.bulk_modulus is None):
            raise InputError("material.nu", self.nu, "exactly one of nu (Poisson's ratio) and bulk_modulus")
        if self.nu is not None and not (-1.0 < self.nu <= 0.5):
            raise InputError("material.nu", self.nu, "a Poisson's ratio > -1 and <= 0.5 (0.5: incompressible)")
        if self.bulk_modulus is not None:
            _check_positive("material.bulk_modulus", self.bulk_modulus, "a pressure > 0 in Pa (e.g. '2.5 GPa')")
            self._check_bulk_modulus()
        elif self.nu < 0:
            warnings.warn(
                f"material {self.name!r}: a negative Poisson's ratio nu = {self.nu:g} (auxetic) is "
                "unusual for an elastomer (polyurethane: nu ~ 0.49-0.4999)",
                ValidityWarning,
                stacklevel=4,
            )
        if self.temperature is not None:
            _check_positive("temperature", self.temperature, "a temperature > 0 K (e.g. '40 degC')")
            if isinstance(self.shift, NoShift):
                raise InputError(
                    "temperature",
                    self.temperature,
                    f"no temperature: material {self.name!r} has no temperature shift "
                    "(give shift = 'wlf' or 'arrhenius' in the material)",
                )
            self.shift.log10_factor(self.temperature)  # refuses temperatures where the shift diverges

    def _check_bulk_modulus(self) -> None:
        """K > |E*|^2 / (9 E') at every frequency, so that G' > 0 (see the module notes)."""
        K = self.bulk_modulus
        bound = self._sup_modulus_ratio()  # sup over frequency of |E*|^2 / E' = E' (1 + eta^2), Pa
        if not 9.0 * K > bound:
            raise InputError(
                "material.bulk_modulus",
                K,
                f"a bulk modulus > {bound / 9:.6g} Pa, the largest E'(1 + eta^2)/9 of the material "
                "over frequency (below it the shear modulus G = 3KE/(9K - E) has a negative storage "
                "part; K <= E/9 means nu <= -1)",
            )
        if 3.0 * K < self._sup_modulus_ratio(storage_only=True):
            warnings.warn(
                f"material {self.name!r}: bulk modulus {K:g} Pa < E'/3 gives a negative Poisson's "
                "ratio (auxetic), unusual for an elastomer (polyurethane: K ~ 2-3 GPa)",
                ValidityWarning,
                stacklevel=5,
            )

    def _sup_modulus_ratio(self, storage_only: bool = False) -> float:
        """Supremum over frequency of E'(1 + eta^2) (or of E' with ``storage_only``), Pa."""
        raise NotImplementedError  # pragma: no cover - each law gives it in closed form or from its table

    @property
    def is_constant(self) -> bool:
        """True when E* does not depend on frequency."""
        return False

    @property
    def service_temperature(self) -> float | None:
        """The temperature the moduli are given at, K (T_ref unless set)."""
        return self.temperature if self.temperature is not None else self.shift.T_ref

    def at_temperature(self, T: float | None) -> "Material":
        """The same material at service temperature ``T`` (K); ``None`` keeps it."""
        if T is None:
            return self
        return dataclasses.replace(self, temperature=float(T))

    def log10_shift(self) -> float:
        """log10 a_T at the service temperature (0 at T_ref or without a shift)."""
        if self.temperature is None:
            return 0.0
        return self.shift.log10_factor(self.temperature)

    def youngs(self, omega) -> np.ndarray:
        """Complex Young's modulus E*(omega) (Pa) at the service temperature; ``omega`` in rad/s."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        return self._reduced_modulus(omega * 10.0 ** self.log10_shift())

    def moduli(self, omega) -> Moduli:
        """E*, G* and 1/K* at ``omega`` (rad/s), each ndarray (nf,) complex."""
        E = self.youngs(omega).astype(complex, copy=False)
        if self.nu is not None:
            G = E * (0.5 / (1.0 + self.nu))
            # incompressible: 1/K* = 0 exactly, without a division per point
            Kc = np.zeros(E.shape, dtype=complex) if self.nu == 0.5 else 3.0 * (1.0 - 2.0 * self.nu) / E
        else:
            K = self.bulk_modulus
            G = 3.0 * K * E / (9.0 * K - E)
            Kc = np.full(E.shape, 1.0 / K, dtype=complex)
        return Moduli(E, G, Kc)

    def shear_modulus(self, omega, scale: float = 1.0) -> np.ndarray:
        """``scale`` times G*(omega) (Pa times ``scale``), ndarray (nf,) complex: :meth:`moduli`' G* alone.

        The shear pad's k* = G* A / t needs neither 1/K* nor a separate scaling pass: the scale is folded
        into the formula's constant (one pass over E* with nu, three with a bulk modulus).
        """
        E = self.youngs(omega)
        if self.nu is not None:
            return np.multiply(E, 0.5 / (1.0 + self.nu) * scale, dtype=complex)
        K = self.bulk_modulus
        G = np.multiply(E, 3.0 * K * scale, dtype=complex)
        G /= np.subtract(9.0 * K, E)
        return G

    def storage_and_loss(self, f_hz) -> tuple[np.ndarray, np.ndarray]:
        """(E' in Pa, eta) at frequencies ``f_hz`` (Hz)."""
        E = self.youngs(2 * np.pi * np.atleast_1d(np.asarray(f_hz, dtype=float)))
        return E.real, E.imag / E.real

    def temperature_warnings(self) -> list[str]:
        """Messages when the service temperature is outside the shift's range of validity."""
        rng = self.shift.valid_range
        T = self.service_temperature
        if rng is None or T is None or rng[0] <= T <= rng[1]:
            return []
        return [
            f"material {self.name!r}: service temperature {T - 273.15:.1f} degC is outside the range "
            f"{rng[0] - 273.15:.1f}..{rng[1] - 273.15:.1f} degC of its temperature shift"
        ]

    def describe(self) -> dict:
        d = {"name": self.name, "law": self.law, **self._parameters()}
        if self.nu is not None:
            d["nu"] = self.nu
        else:
            d["bulk_modulus_pa"] = self.bulk_modulus
        d["temperature_shift"] = self.shift.describe()
        if self.service_temperature is not None:
            d["service_temperature_k"] = self.service_temperature
            d["log10_shift_factor"] = self.log10_shift()
        d["status"] = self.status
        d["source"] = self.source
        return d


@dataclass(frozen=True)
class ConstantMaterial(Material):
    """E* = E (1 + i eta), the same at every frequency (the paper's law).

    Parameters
    ----------
    E : float
        Young's modulus, Pa.
    eta : float
        Loss factor (-), >= 0.
    nu, bulk_modulus : float
        Exactly one: Poisson's ratio or bulk modulus (Pa).
    """

    E: float
    eta: float = 0.0
    nu: float | None = None
    bulk_modulus: float | None = None
    shift: Any = field(default_factory=NoShift)
    temperature: float | None = None
    name: str = "inline"
    source: str = "given in the configuration"
    status: str = USER_STATUS
    law = "constant"

    def __post_init__(self):
        _check_positive("material.E", self.E, "a pressure > 0 in Pa (e.g. '60 MPa')")
        if not (math.isfinite(self.eta) and self.eta >= 0):
            raise InputError("material.eta", self.eta, "a loss factor >= 0")
        if not isinstance(self.shift, NoShift):
            raise InputError(
                "material.shift",
                self.shift.law,
                "'none' for a constant material (E and eta do not "
                "depend on frequency, so a temperature shift does nothing)",
            )
        self._check_elastic()

    @property
    def is_constant(self) -> bool:
        return True

    def _reduced_modulus(self, omega_reduced):
        return np.full(omega_reduced.shape, self.E * (1 + 1j * self.eta), dtype=complex)

    def _sup_modulus_ratio(self, storage_only: bool = False) -> float:
        return self.E * (1.0 if storage_only else 1.0 + self.eta**2)

    def _parameters(self) -> dict:
        return {"E_pa": self.E, "eta": self.eta}


@dataclass(frozen=True)
class FractionalZener(Material):
    """Fractional-derivative standard linear solid (four parameters, Pritz 1996).

    Parameters
    ----------
    E_0 : float
        Relaxed (static) modulus, Pa.
    E_inf : float
        Unrelaxed (high-frequency) modulus, Pa, > E_0.
    tau : float
        Relaxation time at T_ref, s.
    alpha : float
        Fractional order, 0 < alpha <= 1 (1: the classical Zener solid).
    """

    E_0: float
    E_inf: float
    tau: float
    alpha: float
    nu: float | None = None
    bulk_modulus: float | None = None
    shift: Any = field(default_factory=NoShift)
    temperature: float | None = None
    name: str = "inline"
    source: str = "given in the configuration"
    status: str = USER_STATUS
    law = "fractional-zener"

    def __post_init__(self):
        _check_positive("material.E_0", self.E_0, "a pressure > 0 in Pa (e.g. '40 MPa')")
        _check_positive("material.E_inf", self.E_inf, "a pressure > 0 in Pa")
        if not self.E_inf > self.E_0:
            raise InputError("material.E_inf", self.E_inf, f"a modulus > E_0 = {self.E_0:g} Pa")
        _check_positive("material.tau", self.tau, "a time > 0 in s (e.g. '1e-9 s')")
        if not (isinstance(self.alpha, (int, float)) and 0 < self.alpha <= 1):
            raise InputError("material.alpha", self.alpha, "a fractional order > 0 and <= 1")
        self._check_elastic()

    def _reduced_modulus(self, omega_reduced):
        return self._modulus(np.abs(omega_reduced) * self.tau)

    def youngs(self, omega) -> np.ndarray:
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        # the shift factor folded into tau: one multiplication per point instead of two
        wt = np.abs(omega)
        wt *= self.tau * 10.0 ** self.log10_shift()
        return self._modulus(wt)

    def _modulus(self, wt: np.ndarray) -> np.ndarray:
        """E* at reduced omega tau = ``wt`` >= 0: E_inf - (E_inf - E_0) / (1 + x), x = (i wt)^alpha.

        ``wt`` (float ndarray) is overwritten: callers pass a temporary of their own.

        Written in real arithmetic (x = r (c + i s), r = wt^alpha = exp(alpha
        ln wt), real, so that wt = 0 gives 0, not NaN): no complex power or
        division.
        """
        c, s = math.cos(0.5 * math.pi * self.alpha), math.sin(0.5 * math.pi * self.alpha)
        r = wt  # the caller's temporary, worked on in place (each pass is a memory sweep)
        if self.alpha != 1:
            with np.errstate(divide="ignore"):  # ln 0 = -inf gives r = 0 at rest, as 0**alpha
                np.log(r, out=r)
            r *= self.alpha
            np.exp(r, out=r)  # cheaper than a power
        # |1 + x|^2 = 1 + 2 c r + r^2 (c >= 0 for alpha <= 1: no cancellation)
        scale = r + 2 * c
        scale *= r
        scale += 1
        np.divide(self.E_inf - self.E_0, scale, out=scale)
        out = np.empty(r.shape, dtype=complex)
        np.multiply(r, c, out=out.real)
        out.real += 1
        out.real *= scale
        np.subtract(self.E_inf, out.real, out=out.real)
        np.multiply(r, s, out=out.imag)
        out.imag *= scale
        return out

    def shear_modulus(self, omega, scale: float = 1.0) -> np.ndarray:
        """``scale`` times G*(omega), Pa times ``scale`` (see :meth:`Material.shear_modulus`), in closed form.

        With x = (i omega tau)^alpha = r (c + i s), E* = (E_0 + E_inf x) / (1 + x), and G* (from nu, or from a
        real bulk modulus K: 3 K E* / (9 K - E*)) is of the same form: G* = A (x + a) / (x + b), with
        a = E_0 / E_inf and A, b = E_inf / (2 (1 + nu)), 1 or 3 K E_inf / (9 K - E_inf),
        (9 K - E_0) / (9 K - E_inf) (9 K > E_inf: :meth:`Material._check_bulk_modulus`).  Hence

            Re G* = A (r^2 + (a + b) c r + a b) / D,  Im G* = A (b - a) s r / D,  D = r^2 + 2 b c r + b^2,

        every term positive (no cancellation, unlike E* - E_inf + ... at low frequency): a few real passes
        instead of E* and a complex division (checked against mpmath in tests/test_fd_direct.py).
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        r = np.abs(omega)
        r *= self.tau * 10.0 ** self.log10_shift()
        r = _fractional_power(r, self.alpha)
        E_0, E_inf = self.E_0, self.E_inf
        a = E_0 / E_inf
        if self.nu is not None:
            A, b = scale * E_inf * (0.5 / (1.0 + self.nu)), 1.0
        else:
            K9 = 9.0 * self.bulk_modulus
            A, b = scale * 3.0 * self.bulk_modulus * E_inf / (K9 - E_inf), (K9 - E_0) / (K9 - E_inf)
        c, s = math.cos(0.5 * math.pi * self.alpha), math.sin(0.5 * math.pi * self.alpha)
        if r.size and not r.max() < 1e150:
            # r^2 would overflow: above r = 1 the same fractions divided by r^2 (in rho = 1 / r)
            out = np.empty(r.shape, dtype=complex)
            big = r > 1.0
            out[~big] = _zener_fraction(r[~big], A, a, b, c, s)
            rho = np.reciprocal(r[big])
            D = (b * b * rho + 2.0 * b * c) * rho + 1.0
            out[big] = A * (((a * b * rho + (a + b) * c) * rho + 1.0) + 1j * ((b - a) * s) * rho) / D
            return out
        return _zener_fraction(r, A, a, b, c, s)

    def _sup_modulus_ratio(self, storage_only: bool = False) -> float:
        # |E*|^2 / E' = 1 / J' (J* = 1/E*, itself a fractional Zener law whose storage part falls
        # monotonically from 1/E_0 to 1/E_inf); E' rises to E_inf: both suprema are E_inf, not attained
        return self.E_inf

    def loss_peak(self) -> tuple[float, float]:
        """(f_hz at T_ref, eta_max) of the single loss peak (Pritz 1996, closed form)."""
        c, s = math.cos(math.pi * self.alpha / 2), math.sin(math.pi * self.alpha / 2)
        w = (self.E_0 / self.E_inf) ** (1 / (2 * self.alpha)) / self.tau
        eta = (self.E_inf - self.E_0) * s / (2 * math.sqrt(self.E_0 * self.E_inf) + (self.E_0 + self.E_inf) * c)
        return w / (2 * math.pi), eta

    def _parameters(self) -> dict:
        f_peak, eta_peak = self.loss_peak()
        return {
            "E_0_pa": self.E_0,
            "E_inf_pa": self.E_inf,
            "tau_s": self.tau,
            "alpha": self.alpha,
            "loss_peak_f_hz_at_T_ref": f_peak,
            "loss_peak_eta": eta_peak,
        }


#: alpha = j / 8 (0 < j < 8): x^alpha as products of sqrt(x), x^(1/4), x^(1/8)
_DYADIC = {j / 8: tuple(k for k in (1, 2, 3) if (j >> (3 - k)) & 1) for j in range(1, 8)}


def _fractional_power(x: np.ndarray, alpha: float) -> np.ndarray:
    """x^alpha of x >= 0 (float ndarray, overwritten), 0 <= alpha <= 1.

    For alpha = j / 8 by repeated square roots (x^(1/2), x^(1/4), x^(1/8): each correctly rounded, ~4x
    cheaper than a logarithm and an exponential, exact at x = 0 and more accurate); else exp(alpha ln x)
    (ln 0 = -inf gives 0 at rest, as 0**alpha).
    """
    if alpha == 1:
        return x
    roots = _DYADIC.get(alpha)
    if roots is None:
        with np.errstate(divide="ignore"):
            np.log(x, out=x)
        x *= alpha
        np.exp(x, out=x)
        return x
    out = None
    for k in range(1, roots[-1] + 1):
        np.sqrt(x, out=x)  # x^(1 / 2^k)
        if k in roots:
            if out is None:
                out = x.copy() if k != roots[-1] else x
            else:
                out *= x
    return out


def _zener_fraction(r, A, a, b, c, s):
    """A (x + a) / (x + b) at x = r (c + i s), r >= 0 (r^2 finite) real ndarray (overwritten): complex ndarray.

    Re = A (r^2 + (a + b) c r + a b) / D and Im = A (b - a) s r / D with D = r^2 + 2 b c r + b^2
    (:meth:`FractionalZener.shear_modulus`).
    """
    D = r + 2.0 * b * c
    D *= r
    D += b * b
    np.divide(A, D, out=D)  # A / D
    N = np.add(r, (a + b) * c)
    N *= r
    N += a * b
    r *= (b - a) * s
    # the passes on contiguous arrays, one write into each (strided) part of the result
    out = np.empty(r.shape, dtype=complex)
    np.multiply(N, D, out=out.real)
    np.multiply(r, D, out=out.imag)
    return out


@dataclass(frozen=True)
class TabulatedMaterial(Material):
    """E' and eta tabulated against frequency (a DMA isotherm at T_ref).

    Parameters
    ----------
    f_hz : ndarray
        Strictly increasing frequencies > 0, Hz (at least two).
    storage_modulus : ndarray
        E' > 0, Pa.
    loss_factor : ndarray
        eta >= 0.

    Notes
    -----
    Interpolated linearly in log10 f: log10 E' and eta.  Outside the table
    the end values are held, with an :class:`~rbh.errors.RbhWarning` for any
    frequency > 0 evaluated there (0 Hz, the static case, takes the lowest
    tabulated value without a warning).
    """

    f_hz: Any
    storage_modulus: Any
    loss_factor: Any
    nu: float | None = None
    bulk_modulus: float | None = None
    shift: Any = field(default_factory=NoShift)
    temperature: float | None = None
    name: str = "inline"
    source: str = "given in the configuration"
    status: str = USER_STATUS
    law = "table"

    def __post_init__(self):
        f = np.asarray(self.f_hz, dtype=float)
        E = np.asarray(self.storage_modulus, dtype=float)
        eta = np.asarray(self.loss_factor, dtype=float)
        if f.ndim != 1 or f.size < 2 or not np.all(np.isfinite(f)) or np.any(f <= 0) or np.any(np.diff(f) <= 0):
            raise InputError("material.f_hz", f.tolist(), "at least two strictly increasing frequencies > 0 Hz")
        if E.shape != f.shape or not np.all(np.isfinite(E)) or np.any(E <= 0):
            raise InputError("material.storage_modulus", E.tolist(), f"{f.size} storage moduli > 0 Pa")
        if eta.shape != f.shape or not np.all(np.isfinite(eta)) or np.any(eta < 0):
            raise InputError("material.loss_factor", eta.tolist(), f"{f.size} loss factors >= 0")
        object.__setattr__(self, "f_hz", f)
        object.__setattr__(self, "storage_modulus", E)
        object.__setattr__(self, "loss_factor", eta)
        self._check_elastic()

    def _reduced_modulus(self, omega_reduced):
        return self._modulus(np.log(np.abs(omega_reduced)) - math.log(2 * math.pi))

    def youngs(self, omega) -> np.ndarray:
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        with np.errstate(divide="ignore"):  # ln 0 = -inf: statics, the lowest tabulated value
            # the shift and 1/(2 pi) as one addition in ln f
            return self._modulus(np.log(np.abs(omega)) + (self.log10_shift() * math.log(10) - math.log(2 * math.pi)))

    def _modulus(self, ln_f: np.ndarray) -> np.ndarray:
        """E* at ln(reduced f / Hz) = ``ln_f`` (-inf: 0 Hz)."""
        ln_t, ln_E = self._ln_table
        lo, hi = ln_t[0] + math.log1p(-1e-9), ln_t[-1] + math.log1p(1e-9)
        # one reduction each for the usual grid inside the table (the mask only when something is below)
        outside = ln_f.size and (ln_f.max() > hi or (ln_f.min() < lo and np.isfinite(ln_f[ln_f < lo]).any()))
        if outside:
            # 0 Hz (statics) takes the lowest tabulated value by definition; other frequencies are flagged
            # (one message per material, so that repeated evaluations warn once)
            warnings.warn(
                f"material {self.name!r}: evaluated at (reduced) frequencies outside its table "
                f"{self.f_hz[0]:g}-{self.f_hz[-1]:g} Hz; the end values are held there",
                ValidityWarning,
                stacklevel=3,
            )
        # linear in log f; np.interp holds the end values outside the table (-inf included): ln E' and eta
        # as the real and imaginary parts of one complex column (one search of the table for both)
        out = np.interp(ln_f, ln_t, self._ln_modulus_and_loss)
        E = out.real
        np.exp(E, out=E)
        out.imag *= E
        return out

    @property
    def _ln_modulus_and_loss(self) -> np.ndarray:
        """ln E' + i eta of the table, made once (the material is immutable)."""
        t = self.__dict__.get("_ln_modulus_and_loss_value")
        if t is None:
            t = self._ln_table[1] + 1j * self.loss_factor
            object.__setattr__(self, "_ln_modulus_and_loss_value", t)  # frozen dataclass: a cache, not a field
        return t

    @property
    def _ln_table(self) -> tuple[np.ndarray, np.ndarray]:
        """(ln f_hz, ln E') of the table, computed once (the material is immutable)."""
        t = self.__dict__.get("_ln_table_value")
        if t is None:
            t = (np.log(self.f_hz), np.log(self.storage_modulus))
            object.__setattr__(self, "_ln_table_value", t)  # frozen dataclass: a cache, not a field
        return t

    def __getstate__(self):
        # the cache is derived: pickles and saved states stay the same whether or not it was filled
        state = dict(self.__dict__)
        state.pop("_ln_table_value", None)
        state.pop("_ln_modulus_and_loss_value", None)
        return state

    def _sup_modulus_ratio(self, storage_only: bool = False) -> float:
        E = self.storage_modulus
        if storage_only:
            return float(E.max())  # log10 E' is interpolated linearly: its maximum is a table value
        # E'(1 + eta^2) between two table points is not linear in log f: sample each interval finely
        t = np.linspace(0.0, 1.0, 33)[None, :]
        logE = np.log10(E)
        le = logE[:-1, None] + t * np.diff(logE)[:, None]
        eta = self.loss_factor[:-1, None] + t * np.diff(self.loss_factor)[:, None]
        return float((10.0**le * (1.0 + eta**2)).max())

    def _parameters(self) -> dict:
        return {
            "f_hz": self.f_hz.tolist(),
            "storage_modulus_pa": self.storage_modulus.tolist(),
            "loss_factor": self.loss_factor.tolist(),
            "interpolation": "linear in log10 f (log10 E', eta); end values held outside",
        }


# --------------------------------------------------------------------------- reading
