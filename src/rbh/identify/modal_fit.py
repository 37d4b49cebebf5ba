"""Modal parameters (natural frequency, damping ratio) from measured FRFs alone: LSCF + LSFD.

Poles come from the least-squares complex-frequency-domain (LSCF) estimator
(Guillaume, Verboven, Vanlanduit, Van der Auweraer, Peeters, "A poly-
reference implementation of the least-squares complex frequency-domain
estimator", IMAC XXI, 2003): every FRF H_o is modelled with a *common*
denominator as a rational fraction in z = exp(i omega dt),
dt = pi / omega_max,

    H_o(omega_k) ~ B_o(z_k) / A(z_k),   A(z) = sum_j alpha_j z^j,  B_o(z) = sum_j beta_oj z^j,

with real coefficients.  The linearised equation error
W_ok (B_o(z_k) - H_ok A(z_k)) is minimised in least squares; the numerator
coefficients are eliminated from the normal equations (reduced normal
matrix M = sum_o (T_o - S_o^T R_o^-1 S_o)) and alpha_n = 1 fixes the scale.
The poles are lambda = ln(z_r) / dt for the roots z_r of A.  Weights are
1/sigma_H from the coherence (or 1/|H| without it).

Pole selection is automatic (no stabilisation diagram to click): models of
orders 2, 4, ..., n_max are fitted; a physical pole (0 < zeta < zeta_max, in
band) is *stable* at order n when order n - 2 has one within 1 % in
frequency and 5 % in damping; stable poles are clustered by frequency and a
cluster found at ``min_fraction`` of the orders or more is a mode, taken as
the median of the cluster.  Modal constants then follow from a linear
least-squares fit (LSFD) of

    H_o(omega) = (i omega)^p [ sum_r R_or/(i omega - lambda_r) + conj(R_or)/(i omega - conj(lambda_r))
                               + U_o - L_o / omega^2 ]

(p: 0 receptance, 1 mobility, 2 accelerance; U, L the upper and lower
residuals); a mode whose peak contribution |R_r| / (zeta_r omega_r) is below
``min_contribution`` of the largest |H| is dropped as computational.

With an exponential window (time constant tau) the measured poles are
lambda - 1/tau; the added decay rate 1/tau is removed from each pole.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..results import Result, finish_plot, plot_axes
from .measured import MeasuredFRF, kind_power

__all__ = ["ModalFitResult", "IdentifiedMode", "modal_fit", "lscf_poles"]


@dataclass(frozen=True)
class IdentifiedMode:
    """A mode identified from FRFs: f_n (Hz), zeta, the pole (rad/s) and residues by FRF label."""

    f_n_hz: float
    zeta: float
    pole: complex
    residues: dict
    n_stable: int
    contribution: float

    @property
    def f_d_hz(self) -> float:
        return float(self.pole.imag / (2 * np.pi))

    def to_dict(self) -> dict:
        return {
            "f_n_hz": self.f_n_hz,
            "f_d_hz": self.f_d_hz,
            "zeta": self.zeta,
            "pole_rad_s": self.pole,
            "stable_orders": self.n_stable,
            "peak_contribution_fraction": self.contribution,
            "residues": self.residues,
        }


@dataclass(frozen=True)
class ModalFitResult(Result):
    """Modes identified by LSCF/LSFD, with the stabilisation data behind them."""

    modes: list
    band_hz: tuple
    orders: list
    stabilisation: list = field(repr=False, default_factory=list)  # (order, f_hz, zeta, stable)
    frfs: list = field(repr=False, default_factory=list)
    settings: dict = field(default_factory=dict)
    nrmse: float = float("nan")

    @property
    def f_n_hz(self) -> np.ndarray:
        return np.array([m.f_n_hz for m in self.modes])

    @property
    def zeta(self) -> np.ndarray:
        return np.array([m.zeta for m in self.modes])

    def synthesise(self, frf: MeasuredFRF, f_hz=None) -> np.ndarray:
        """The LSFD model of one of the fitted FRFs at ``f_hz`` (default its own frequencies)."""
        f_hz = frf.f_hz if f_hz is None else np.asarray(f_hz, dtype=float)
        coef = self.settings["lsfd"][frf.label]
        return _lsfd_basis(2 * np.pi * f_hz, self.settings["lsfd_poles"], kind_power(frf.kind)) @ coef

    def to_dict(self) -> dict:
        units = {
            "f_hz": "Hz",
            "f_n_hz": "Hz",
            "f_d_hz": "Hz",
            "zeta": "-",
            "pole_rad_s": "rad/s",
            "residue_abs": {f.label: f"{f.unit} rad/s" for f in self.frfs},
            "band": "Hz",
            "band_hz": "Hz",
        }
        modes = []
        for m in self.modes:
            d = m.to_dict()
            modes.append(
                {"f_hz": m.f_n_hz, "zeta": m.zeta, "residue_abs": {k: abs(v) for k, v in m.residues.items()}, **d}
            )
        return {
            "analysis": "modal-fit",
            "method": "LSCF poles (automatic selection) + LSFD residues",
            "band": list(self.band_hz),
            "band_hz": list(self.band_hz),
            "orders": self.orders,
            "nrmse": self.nrmse,
            "units": units,
            "modes": modes,
            "settings": {k: v for k, v in self.settings.items() if k not in ("lsfd", "lsfd_poles")},
        }

    def csv_rows(self):
        return (
            ["mode", "f_n_hz", "f_d_hz", "zeta", "stable_orders"],
            [[j + 1, m.f_n_hz, m.f_d_hz, m.zeta, m.n_stable] for j, m in enumerate(self.modes)],
        )

    def summary(self) -> str:
        lines = [
            f"modes identified from the measured FRFs (LSCF orders {self.orders[0]}-{self.orders[-1]}, "
            f"{self.band_hz[0]:g}-{self.band_hz[1]:g} Hz; weighted LSFD misfit {self.nrmse:.3g})"
        ]
        if self.settings.get("exp_tau_s"):
            lines.append(f"exponential-window decay 1/tau = {1 / self.settings['exp_tau_s']:.4g} 1/s removed")
        lines.append(f"{'mode':>4} {'f_n [Hz]':>10} {'zeta [-]':>10} {'stable in':>10}")
        for j, m in enumerate(self.modes, 1):
            lines.append(f"{j:>4} {m.f_n_hz:>10.4f} {m.zeta:>10.5f} {m.n_stable:>6} orders")
        if not self.modes:
            lines.append("  (no stable mode in the band)")
        return "\n".join(lines)

    def plot(self, path=None, ax=None):
        """Stabilisation diagram over the measured magnitudes, selected modes marked."""
        given = ax
        fig, ax = plot_axes(given, (), lambda f: f.subplots(), figsize=(8, 5))
        ax2 = ax.twinx()
        for m in self.frfs:
            ax2.semilogy(m.f_hz, np.abs(m.H), color="0.6", lw=1)
        st = (
            np.array([(o, f, s) for o, f, z, s in self.stabilisation], dtype=float)
            if self.stabilisation
            else np.zeros((0, 3))
        )
        if st.size:
            ax.plot(st[st[:, 2] == 0, 1], st[st[:, 2] == 0, 0], "x", color="tab:red", ms=3, label="pole")
            ax.plot(
                st[st[:, 2] == 1, 1],
                st[st[:, 2] == 1, 0],
                "o",
                color="tab:green",
                ms=3,
                mfc="none",
                label="stable (f 1 %, zeta 5 %)",
            )
        for m in self.modes:
            ax.axvline(m.f_n_hz, color="tab:blue", lw=1)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("model order")
        ax2.set_ylabel(f"|H| [{self.frfs[0].unit}]" if self.frfs else "|H|")
        ax.set_xlim(*self.band_hz)
        ax.legend(loc="upper left", fontsize=8)
        ax.set_title("LSCF stabilisation diagram (selected modes: vertical lines)")
        return finish_plot(fig, path, given, ax)


def _weights(frf: MeasuredFRF, mode: str = "uniform") -> np.ndarray:
    """LSCF/LSFD weights of one FRF.

    ``uniform`` (the default for the poles): 1 / max|H|, the same for every
    line.  The linearised LSCF error W (B - H A) with W = 1/|H| (or
    1/sigma_H, which is about 1/|H| times a smooth factor) weights the lines
    *off* resonance as much as the few lines at a lightly damped peak: in a
    wide band the poles then fit the noise floor and the mode is lost
    (zeta < 0.1 % in a band +-30 % or wider).  Uniform weights keep the
    peak dominant.  ``sigma``: 1/sigma_H from the coherence (or 1/|H|),
    used for the LSFD residues and the misfit.
    """
    mag = np.maximum(np.abs(frf.H), 1e-300)
    if mode == "uniform":
        return np.full(mag.shape, 1.0 / mag.max())
    rel = frf.relative_sigma()
    if rel is None:
        return 1.0 / mag
    return 1.0 / (mag * np.maximum(rel, 1e-6))


def _normal_blocks(frfs: list[MeasuredFRF], max_order: int, dt: float, weights: list[np.ndarray]) -> list:
    """R_o, S_o, T_o of the LSCF normal equations at ``max_order``, one triple per FRF.

    The blocks of a lower order n are their leading (n+1) x (n+1) sub-matrices,
    so one set of products serves the whole stabilisation sweep.
    """
    omega = frfs[0].omega
    z = np.exp(1j * omega[:, None] * dt * np.arange(max_order + 1)[None, :])  # (nf, n+1)
    blocks = []
    for frf, w in zip(frfs, weights, strict=True):
        X = w[:, None] * z
        Y = -(w * frf.H)[:, None] * z
        blocks.append((np.real(X.conj().T @ X), np.real(X.conj().T @ Y), np.real(Y.conj().T @ Y)))
    return blocks


def _poles(blocks: list, order: int, dt: float) -> np.ndarray:
    n1 = order + 1
    M = np.zeros((n1, n1))
    for R, S, T in blocks:
        R, S, T = R[:n1, :n1], S[:n1, :n1], T[:n1, :n1]
        M += T - S.T @ np.linalg.solve(R, S)
    alpha = np.ones(n1)
    alpha[:order] = np.linalg.lstsq(M[:order, :order], -M[:order, order], rcond=None)[0]
    roots = np.roots(alpha[::-1])
    roots = roots[np.abs(roots) > 0]
    return np.log(roots.astype(complex)) / dt


def lscf_poles(frfs: list[MeasuredFRF], order: int, dt: float, weights: list[np.ndarray]) -> np.ndarray:
    """Continuous-time poles (rad/s) of the common-denominator LSCF model of one ``order``."""
    return _poles(_normal_blocks(frfs, order, dt, weights), order, dt)


def _lsfd_basis(omega, poles, power):
    s = 1j * omega
    cols = []
    for lam in poles:
        a = 1.0 / (s - lam)
        b = 1.0 / (s - np.conj(lam))
        cols += [a + b, 1j * (a - b)]  # R = x + i y: R a + conj(R) b = x (a + b) + y i (a - b)
    cols += [np.ones_like(s), -1.0 / np.maximum(omega, 1e-300) ** 2 + 0j]
    return (s**power)[:, None] * np.column_stack(cols)


def _lsfd(frf, poles, w):
    A = _lsfd_basis(frf.omega, poles, kind_power(frf.kind))
    Aw = A * w[:, None]
    bw = frf.H * w
    coef = np.linalg.lstsq(np.vstack([Aw.real, Aw.imag]), np.concatenate([bw.real, bw.imag]), rcond=None)[0]
    return coef, A @ coef


def modal_fit(
    frfs,
    band=None,
    *,
    max_order: int = 40,
    min_order: int = 2,
    zeta_max: float = 0.3,
    min_fraction: float = 0.3,
    min_contribution: float = 0.01,
    tol_f: float = 0.01,
    tol_zeta: float = 0.05,
) -> ModalFitResult:
    """Natural frequencies and damping ratios of the modes in ``band`` from measured FRFs.

    Parameters
    ----------
    frfs : MeasuredFRF or list of MeasuredFRF
        On one frequency grid (after the band is applied), any kinds.
    band : (float, float), optional
        Frequency band, Hz (default: all points above 0 Hz).
    max_order, min_order : int
        Highest and lowest LSCF denominator orders (even; the stabilisation
        sweep runs min_order, min_order + 2, ..., max_order).
    zeta_max : float
        Largest damping ratio taken as physical.
    min_fraction : float
        Fraction of the orders in which a mode must be stable.
    min_contribution : float
        Smallest peak contribution of a mode relative to the largest |H|.
    tol_f, tol_zeta : float
        Stability tolerances (relative) between consecutive orders.

    Returns
    -------
    ModalFitResult
    """
    frfs = [frfs] if isinstance(frfs, MeasuredFRF) else list(frfs)
    if not frfs:
        raise InputError("frfs", "none", "at least one measured FRF")
    if band is None:
        band = (max(frfs[0].f_hz[frfs[0].f_hz > 0][0], 0.0), float(frfs[0].f_hz[-1]))
    frfs = [m.band(*band) for m in frfs]
    f0 = frfs[0].f_hz
    for m in frfs[1:]:
        if m.f_hz.shape != f0.shape or not np.allclose(m.f_hz, f0, rtol=1e-9):
            raise InputError("frfs", m.label, "FRFs on one frequency grid (the common-denominator fit needs it)")
    if f0[0] <= 0:
        frfs = [m.band(f0[f0 > 0][0], band[1]) for m in frfs]
        f0 = frfs[0].f_hz
    max_order = int(max_order)
    if max_order < 4 or max_order % 2:
        raise InputError("max_order", max_order, "an even order >= 4")
    if f0.size < max_order + 2:
        raise InputError(
            "band", f"{band[0]:g}:{band[1]:g} Hz", f"more frequency points ({f0.size}) than the model order {max_order}"
        )
    taus = {m.exp_tau_s for m in frfs}
    if len(taus) > 1:
        raise InputError("frfs", "exponential windows", "FRFs measured with one exponential window (or none)")
    tau = taus.pop()
    weights = [_weights(m, "uniform") for m in frfs]
    lsfd_weights = [_weights(m, "sigma") for m in frfs]
    dt = np.pi / (2 * np.pi * f0[-1])
    min_order = int(min_order)
    if min_order < 2 or min_order % 2 or min_order > max_order - 4:
        raise InputError("min_order", min_order, f"an even order >= 2, at most {max_order - 4} (three orders at least)")
    orders = list(range(min_order, max_order + 1, 2))
    prev = []
    stab = []
    stable_poles = []
    blocks = _normal_blocks(frfs, max_order, dt, weights)
    for order in orders:
        lam = _poles(blocks, order, dt)
        lam = lam[lam.imag > 0]
        wn = np.abs(lam)
        zeta = -lam.real / wn
        fn = wn / (2 * np.pi)
        ok = (zeta > 0) & (zeta < zeta_max) & (fn >= f0[0]) & (fn <= f0[-1])
        current = list(zip(fn[ok], zeta[ok], lam[ok], strict=True))
        for f, z, l in current:
            s = any(abs(f - fp) <= tol_f * f and abs(z - zp) <= tol_zeta * z for fp, zp, _ in prev)
            stab.append((order, float(f), float(z), bool(s)))
            if s:
                stable_poles.append((order, f, z, l))
        prev = current
    # cluster stable poles by frequency
    stable_poles.sort(key=lambda p: p[1])
    clusters: list[list] = []
    for p in stable_poles:
        if clusters and p[1] <= clusters[-1][-1][1] * (1 + tol_f):
            clusters[-1].append(p)
        else:
            clusters.append([p])
    need = max(2, int(np.ceil(min_fraction * (len(orders) - 1))))
    candidates = []
    for c in clusters:
        n_orders = len({p[0] for p in c})
        if n_orders >= need:
            f = float(np.median([p[1] for p in c]))
            z = float(np.median([p[2] for p in c]))
            candidates.append((f, z, n_orders))
    # LSFD; drop computational modes with a negligible contribution, refit
    hmax = max(float(np.max(np.abs(m.H))) for m in frfs)
    while True:
        poles = [complex(-z * 2 * np.pi * f, 2 * np.pi * f * np.sqrt(1 - z * z)) for f, z, _ in candidates]
        coefs = {}
        model = {}
        for m, w in zip(frfs, lsfd_weights, strict=True):
            coefs[m.label], model[m.label] = _lsfd(m, poles, w)
        contrib = []
        for r, (f, z, _) in enumerate(candidates):
            wr = 2 * np.pi * f
            peak = max(
                abs(complex(coefs[m.label][2 * r], coefs[m.label][2 * r + 1]))
                / (z * wr)
                * wr ** kind_power(m.kind)
                / hmax
                for m in frfs
            )
            contrib.append(peak)
        weak = [r for r, c in enumerate(contrib) if c < min_contribution]
        if not weak:
            break
        # drop the weak ones (all of them when they are many: noise-free data stabilise spurious poles too)
        drop = set(weak) if len(weak) > 3 else {min(weak, key=lambda r: contrib[r])}
        candidates = [c for r, c in enumerate(candidates) if r not in drop]
    # weighted (1/sigma or 1/|H|) relative misfit: noise far from resonance does not swamp it
    num = sum(float(np.sum(np.abs(w * (model[m.label] - m.H)) ** 2)) for m, w in zip(frfs, lsfd_weights, strict=True))
    den = sum(float(np.sum(np.abs(w * m.H) ** 2)) for m, w in zip(frfs, lsfd_weights, strict=True))
    modes = []
    for r, (_f, _z, n_st) in enumerate(candidates):
        lam = poles[r]
        if tau:
            lam = complex(lam.real + 1.0 / tau, lam.imag)  # remove the window's added decay
        wn = abs(lam)
        res = {m.label: complex(coefs[m.label][2 * r], coefs[m.label][2 * r + 1]) for m in frfs}
        modes.append(IdentifiedMode(float(wn / (2 * np.pi)), float(-lam.real / wn), lam, res, n_st, contrib[r]))
    settings = {
        "max_order": max_order,
        "zeta_max": zeta_max,
        "min_fraction": min_fraction,
        "min_contribution": min_contribution,
        "lsfd_poles": poles,
        "tol_f": tol_f,
        "tol_zeta": tol_zeta,
        "dt_s": dt,
        "exp_tau_s": tau,
        "pole_weights": "uniform (1/max|H| per FRF)",
        "weights": "1/sigma from coherence" if frfs[0].relative_sigma() is not None else "1/|H|",
        "lsfd": coefs,
    }
    return ModalFitResult(modes, (float(f0[0]), float(f0[-1])), orders, stab, frfs, settings, float(np.sqrt(num / den)))
