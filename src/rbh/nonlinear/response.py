"""Nonlinear frequency response: harmonic balance + continuation + stability + convergence in H.

:func:`frequency_response` ties the pieces together for a
:class:`rbh.nonlinear.model.NonlinearModel`: static equilibrium, a start
from the response linearised about it, pseudo-arclength continuation in the
excitation frequency, Floquet multipliers of every point with bifurcation
flags, and a re-solution of some points with more harmonics (the change is
recorded, and warned about above 1 %).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, NumericalWarning, user_stacklevel
from ..progress import Progress
from ..results import Result, finish_plot, plot_axes
from .continuation import continue_branch, refine_fold
from .convergence import (
    ALIASING_TOLERANCE,
    H_TOLERANCE,
    MAX_STABILITY_STEPS,
    MAX_TIME_SAMPLES,
    aliasing,
    check_indices,
    extended_det_signs,
    h_convergence,
)
from .hbm import HarmonicBalance, NewtonFailure, check_size, default_time_samples
from .model import NonlinearModel
from .stability import bifurcations, stability

# the convergence checks (rbh.nonlinear.convergence) are imported above and re-exported; the branch switching
# (rbh.nonlinear.branch_switching), which builds on this module, is importable from here too (see __getattr__)
__all__ = [
    "ALIASING_TOLERANCE",
    "H_TOLERANCE",
    "HBMResult",
    "MAX_STABILITY_STEPS",
    "MAX_TIME_SAMPLES",
    "aliasing",
    "extended_det_signs",
    "frequency_response",
    "h_convergence",
    "harmonic_balance_problem",
]

#: the names of rbh.nonlinear.branch_switching importable from this module
_BRANCH_SWITCHING = ("branch_point_branch", "follow_branch_points", "follow_period_doublings", "period_doubling_branch")


def harmonic_balance_problem(
    model: NonlinearModel, H: int, subharmonic: int = 1, mode: str | None = None, n_time: int | None = None
) -> HarmonicBalance:
    """The :class:`HarmonicBalance` equations of ``model`` in its (or the given) contact mode."""
    mode = mode or model.mode
    model.check_periodic(mode)
    P0, P2 = model.forcing, model.unbalance
    if mode == "rotating-cage":
        P0 = P2 = None
    if n_time is None:
        n_time = default_time_samples(H, model.contact.exponent)
        check_size(H, model.n, n_time, field_n=None)  # derived from H: H is what to lower
    return HarmonicBalance(
        model.M,
        model.C,
        model.K,
        model.periodic_nonlinearity(mode, subharmonic),
        H,
        subharmonic,
        model.static_force,
        P0,
        P2,
        n_time,
        model.periodic_switching(mode, subharmonic),
        model.pointwise_nonlinearity(mode, subharmonic),
        model.pointwise_force(mode, subharmonic),
        model.periodic_force(mode, subharmonic),
    )


@dataclass(frozen=True)
class HBMResult(Result):
    """Periodic solutions along a continued branch, in continuation order.

    Attributes
    ----------
    f_hz : ndarray (P,)
        Excitation frequency (forced modes) or ball-pass frequency
        (rotating-cage mode), Hz.
    speed_hz : ndarray (P,) or None
        Shaft speed, rev/s, when the sweep sets it (unbalance, rotating cage).
    amplitude : ndarray (P, n)
        Peak displacement max_t |q(t) - mean| per DOF, m.
    mean : ndarray (P, n)
        Mean displacement (harmonic 0), m.
    harmonics : ndarray (P, H+1, n)
        Amplitude of each harmonic k omega/nu (k = 0: the mean), m.
    stable : ndarray (P,) of bool
    multipliers : ndarray (P, 2n) complex
        Floquet multipliers, by decreasing modulus.
    bifurcation : list of (str or None)
    """

    f_hz: np.ndarray
    speed_hz: np.ndarray
    X: np.ndarray = field(repr=False)
    dofs: tuple = ()
    H: int = 7
    subharmonic: int = 1
    mode: str = ""
    amplitude: np.ndarray = field(default=None, repr=False)
    mean: np.ndarray = field(default=None, repr=False)
    harmonics: np.ndarray = field(default=None, repr=False)
    stable: np.ndarray = field(default=None, repr=False)
    multipliers: np.ndarray = field(default=None, repr=False)
    bifurcation: list = field(default_factory=list)
    iterations: np.ndarray = field(default=None, repr=False)
    h_check: dict = field(default_factory=dict)
    continuation: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    #: period-2T branches followed from the period doublings of this branch (:func:`period_doubling_branch`)
    branches: list = field(default_factory=list)
    #: per point: the method that gave its stability label ("hb-monodromy" or "shooting")
    stability_method: list = field(default_factory=list)
    #: refined bifurcation points: dicts with index, kind, f_hz (refined for folds)
    bifurcation_points: list = field(default_factory=list)
    #: branches followed from the branch points of this one (:func:`branch_point_branch`)
    crossing_branches: list = field(default_factory=list)
    #: unit tangents of the continuation (P, m + 1), scaled variables (for branch switching)
    tangent: np.ndarray = field(default=None, repr=False)

    @property
    def reached_end(self) -> bool:
        """Whether the continuation covered the requested range."""
        return self.continuation.get("reached_end", True)

    def __len__(self) -> int:
        return int(self.f_hz.size)

    def amplitude_of(self, dof: str) -> np.ndarray:
        return self.amplitude[:, self.dofs.index(dof)]

    def points(self) -> list[dict]:
        out = []
        for p in range(len(self)):
            out.append(
                {
                    "f_hz": float(self.f_hz[p]),
                    **({"speed_hz": float(self.speed_hz[p])} if self.speed_hz is not None else {}),
                    "amplitude": {d: float(self.amplitude[p, j]) for j, d in enumerate(self.dofs)},
                    "mean": {d: float(self.mean[p, j]) for j, d in enumerate(self.dofs)},
                    "harmonics": {d: self.harmonics[p, 1:, j].tolist() for j, d in enumerate(self.dofs)},
                    "stable": bool(self.stable[p]),
                    "max_multiplier": float(np.abs(self.multipliers[p, 0])),
                    "stability_method": self.stability_method[p] if self.stability_method else "hb-monodromy",
                    "bifurcation": self.bifurcation[p],
                }
            )
        return out

    def to_dict(self) -> dict:
        return {
            "analysis": "hbm",
            "mode": self.mode,
            "harmonics": self.H,
            "subharmonic": self.subharmonic,
            "frequency": (
                "ball-pass frequency Z r Omega (rotating cage)"
                if self.mode == "rotating-cage"
                else "excitation frequency"
            ),
            "units": {
                "f_hz": "Hz",
                "speed_hz": "rev/s",
                "amplitude": "m (peak of q - mean)",
                "mean": "m",
                "harmonics": "m (amplitude of harmonic k f_hz / subharmonic, k = 1..H)",
                "max_multiplier": "- (largest |Floquet multiplier|)",
            },
            "dofs": list(self.dofs),
            "points": self.points(),
            "bifurcations": self.bifurcation_points
            or [{"index": p, "f_hz": float(self.f_hz[p]), "kind": k} for p, k in enumerate(self.bifurcation) if k],
            "h_convergence": self.h_check,
            "continuation": self.continuation,
            "branch_point_branches": [
                {
                    "born_at_f_hz": b.continuation.get("born_at_f_hz"),
                    "harmonics": b.H,
                    "points": b.points(),
                    "continuation": b.continuation,
                }
                for b in self.crossing_branches
            ],
            "period_doubled_branches": [
                {
                    "born_at_f_hz": b.continuation.get("born_at_f_hz"),
                    "subharmonic": b.subharmonic,
                    "harmonics": b.H,
                    "points": b.points(),
                    "h_convergence": b.h_check,
                    "continuation": b.continuation,
                }
                for b in self.branches
            ],
            "model": self.info,
        }

    def csv_rows(self):
        header = ["f_hz", "speed_hz", "stable", "max_multiplier", "stability_method", "bifurcation"]
        speed = self.speed_hz if self.speed_hz is not None else np.full(len(self), np.nan)
        header += [f"amplitude {d} [m]" for d in self.dofs] + [f"mean {d} [m]" for d in self.dofs]
        for d in self.dofs:
            header += [f"|{d}| h{k} [m]" for k in range(1, self.H + 1)]
        rows = []
        for p in range(len(self)):
            row = [
                float(self.f_hz[p]),
                "" if np.isnan(speed[p]) else float(speed[p]),
                int(bool(self.stable[p])),
                float(np.abs(self.multipliers[p, 0])),
                self.stability_method[p] if self.stability_method else "hb-monodromy",
                self.bifurcation[p] or "",
            ]
            row += self.amplitude[p].tolist() + self.mean[p].tolist()
            for j in range(len(self.dofs)):
                row += self.harmonics[p, 1:, j].tolist()
            rows.append(row)
        return header, rows

    def summary(self) -> str:
        lines = [
            f"harmonic balance ({self.mode}), H = {self.H}"
            + (f", subharmonic 1/{self.subharmonic}" if self.subharmonic > 1 else "")
            + f": {len(self)} points, {self.f_hz.min():g}-{self.f_hz.max():g} Hz, "
            f"{int(np.sum(~self.stable))} unstable"
        ]
        lines.append(f"{'dof':<6} {'max peak [m]':>14} {'at f [Hz]':>11}")
        for j, d in enumerate(self.dofs):
            p = int(np.argmax(self.amplitude[:, j]))
            lines.append(f"{d:<6} {self.amplitude[p, j]:>14.6e} {self.f_hz[p]:>11.4f}")
        for b in self.bifurcation_points or [
            {"index": p, "f_hz": float(self.f_hz[p]), "kind": k} for p, k in enumerate(self.bifurcation) if k
        ]:
            extra = " (refined)" if b.get("refined") else ""
            lines.append(f"{b['kind']} at {b['f_hz']:.4f} Hz{extra} (point {b['index']})")
        if self.stability_method:
            ns = sum(m == "shooting" for m in self.stability_method)
            lines.append(
                f"stability: {len(self) - ns} points from the monodromy on the HBM orbit, {ns} by shooting "
                "on the true orbit (contacts changing, label not clear-cut)"
            )
        if self.h_check:
            hc = self.h_check
            lines.append(
                f"convergence in H: H = {hc['H']} -> {hc['H_check']}: max relative change of the peak "
                f"amplitudes {hc['max_relative_change']:.3g} at {hc['at_f_hz']:.4g} Hz "
                f"({hc['points_checked']} points)"
            )
            if "max_multiplier_change" in hc:
                lines.append(
                    f"  largest |multiplier| changes by {hc['max_multiplier_change']:.3g}; labels "
                    + (
                        "agree"
                        if hc["labels_agree"]
                        else "DIFFER at " + ", ".join(f"{f:.4g}" for f in hc["label_differences_hz"]) + " Hz"
                    )
                )
        lines.append(f"continuation: {self.continuation.get('stopped', '')}")
        for b in self.branches:
            j = int(np.argmax(b.harmonics[:, 1, :].max(axis=0)))
            lines.append(
                f"period-2T branch from {b.continuation.get('born_at_f_hz', 0):.4f} Hz: {len(b)} points, "
                f"{b.f_hz.min():.4f}-{b.f_hz.max():.4f} Hz, largest half-harmonic "
                f"{b.harmonics[:, 1, :].max():.4e} m ({b.dofs[j]}), {int(np.sum(b.stable))} stable"
            )
        return "\n".join(lines)

    def plot(self, path=None, dof: str | None = None, title: str | None = None, max_harmonics: int = 5, ax=None):
        """Peak amplitude per DOF (stable solid, unstable dashed) and the harmonics of one DOF."""
        given = ax
        fig, ax = plot_axes(given, (2,), lambda f: f.subplots(2, 1, sharex=True), figsize=(8, 7))
        st = self.stable
        top = float(np.max(self.amplitude)) if self.amplitude.size else 0.0
        for j, d in enumerate(self.dofs):
            a = self.amplitude[:, j]
            if not np.max(a) > 1e-6 * top:  # a DOF that does not move (symmetry): nothing to show on a log axis
                continue
            (line,) = ax[0].semilogy(self.f_hz, np.where(st, a, np.nan), "-", lw=1.2, label=d)
            ax[0].semilogy(self.f_hz, np.where(_unstable_segments(st), a, np.nan), "--", lw=1.0, color=line.get_color())
        for b in self.branches:
            j = int(np.argmax(b.harmonics[:, 1, :].max(axis=0)))  # the DOF that carries the half harmonic
            a = b.amplitude[:, j]
            ax[0].semilogy(
                b.f_hz,
                np.where(b.stable, a, np.nan),
                ":",
                color="k",
                lw=1.4,
                label=f"{b.dofs[j]}, period 2T (from {b.continuation.get('born_at_f_hz', 0):.4g} Hz)",
            )
            ax[0].semilogy(b.f_hz, np.where(_unstable_segments(b.stable), a, np.nan), ":", color="0.6", lw=1.0)
        marks = {
            "fold": ("kx", "fold"),
            "period-doubling": ("r^", "period doubling"),
            "neimark-sacker": ("bs", "Neimark-Sacker"),
            "branch-point": ("mo", "branch point"),
        }
        shown = set()
        for p, k in enumerate(self.bifurcation):
            if k:
                style, name = marks[k]
                ax[0].plot(
                    self.f_hz[p], self.amplitude[p].max(), style, ms=6, mfc="none", label=None if k in shown else name
                )
                shown.add(k)
        ax[0].set_ylabel("peak |q - mean| [m]")
        ax[0].legend(title="solid: stable, dashed: unstable", fontsize=8, title_fontsize=8)
        ax[0].grid(alpha=0.3, which="both")
        j = self.dofs.index(dof) if dof else int(np.argmax(self.amplitude.max(axis=0)))
        for k in range(1, min(self.H, max_harmonics) + 1):
            h = self.harmonics[:, k, j]
            label = f"{k}/{self.subharmonic}" if self.subharmonic > 1 else f"{k}"
            ax[1].semilogy(self.f_hz, np.maximum(h, 1e-16), lw=1.0, label=f"harmonic {label}")
        ax[1].set_ylabel(f"harmonic amplitude of {self.dofs[j]} [m]")
        ax[1].set_xlabel("ball-pass frequency [Hz]" if self.mode == "rotating-cage" else "excitation frequency [Hz]")
        ax[1].legend(fontsize=8, ncol=2)
        ax[1].grid(alpha=0.3, which="both")
        ax[0].set_title(title or f"harmonic balance, H = {self.H}, {self.mode} contact")
        return finish_plot(fig, path, given, ax)


def _unstable_segments(stable: np.ndarray) -> np.ndarray:
    """Unstable points plus their stable neighbours, so that dashed segments join the solid ones."""
    u = ~np.asarray(stable, dtype=bool)
    out = u.copy()
    out[1:] |= u[:-1]
    out[:-1] |= u[1:]
    return out


def _scales(model: NonlinearModel, hb: HarmonicBalance, q0, Kt0, w0, w1, mode):
    """Displacement and force scales: the peak of the response linearised about q0 over the range."""
    w = np.linspace(min(w0, w1), max(w0, w1), 400)
    D = (model.K + Kt0)[None] - w[:, None, None] ** 2 * model.M + 1j * w[:, None, None] * model.C
    if mode == "rotating-cage":
        # the varying-compliance excitation: harmonic 1 (over a ball pass) of the contact force at q0
        c = model.contact
        theta = model.cage_angle + 2 * np.pi * np.arange(64) / (64 * c.Z)
        d0 = model.B @ q0
        F = c.force(d0[0], d0[1], theta)
        F1 = 2 * np.mean(F * np.exp(-1j * c.Z * (theta - model.cage_angle))[:, None], axis=0)
        P = np.broadcast_to(model.B.T @ F1, (w.size, model.n))
    else:
        P = model.forcing[None] + w[:, None] ** 2 * model.unbalance[None]
    Q = np.linalg.solve(D, P[..., None])[..., 0]
    x_ref = float(np.max(np.abs(Q)))
    f_ref = float(max(np.max(np.abs(P)), np.linalg.norm(model.static_force), 1e-300))
    if not x_ref > 0:
        x_ref = max(float(np.max(np.abs(q0))), 1e-9) * 1e-3
    return x_ref, f_ref


def one_blas_thread(func):
    """Run ``func`` with BLAS on one thread: threads on (m, m) matrices with m ~ 100 only add overhead (and on a
    loaded machine a great deal of it)."""
    import functools

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1, user_api="blas"):
            return func(*args, **kwargs)

    return wrapper


@one_blas_thread
def frequency_response(
    model: NonlinearModel,
    fmin: float,
    fmax: float,
    H: int = 7,
    *,
    mode: str | None = None,
    subharmonic: int = 1,
    n_time: int | None = None,
    h_check: int | None = None,
    n_checks: int = 12,
    max_points: int = 5000,
    step: float | None = None,
    stability_steps: int | None = None,
    progress: bool | None = None,
    max_angle_deg: float = 20.0,
    min_step: float | None = None,
    kinks: bool = True,
    shooting: bool = True,
    refine: bool = True,
) -> HBMResult:
    """Continue the periodic response of ``model`` from ``fmin`` to ``fmax`` (Hz).

    Parameters
    ----------
    model : NonlinearModel
    fmin, fmax : float
        Range of the excitation frequency (rotating-cage mode: of the
        ball-pass frequency), Hz; the continuation starts at ``fmin`` (which
        may exceed ``fmax`` for a downward sweep).
    H : int
        Harmonics of the fundamental (excitation / subharmonic).
    mode : str, optional
        Contact mode (default: the model's).
    subharmonic : int
        nu: the fundamental is the excitation frequency / nu.
    n_time : int, optional
        AFT samples per period.
    h_check : int or None
        H of the convergence check (default ``2 H``; 0 skips it).
    n_checks : int
        Points re-solved for the convergence check (evenly spread, plus the
        largest response).
    max_points : int
        Largest number of continuation points.
    step : float, optional
        Largest continuation step in scaled arclength (default 1/50 of the
        range; the range of frequency and the peak of the linearised
        response are each one unit; default 1/50).
    stability_steps : int, optional
        Sub-intervals of the monodromy matrix (default 2 n_time, at most
        2048).
    max_angle_deg : float
        Largest turn of the continuation tangent per step, degrees (except
        at detected kinks).
    min_step : float, optional
        Smallest continuation step in scaled arclength (default 1e-6).
    kinks : bool
        Accept corners of the branch (contact onset) once the corrector
        converges on both sides.
    shooting : bool
        Decide unclear stability labels on orbits with contact changes by
        shooting on the true orbit (:func:`rbh.nonlinear.stability.stability`).
    refine : bool
        Refine fold frequencies (secant on the tangent's frequency component).

    The AFT sample count is raised (doubled, up to 4096) until the retained
    harmonics of the nonlinear force change by less than 1e-3 from N to 2N
    on the points of the convergence check, unless ``n_time`` is given.
    """
    for name, v in (("fmin", fmin), ("fmax", fmax)):
        if not (math.isfinite(v) and v > 0):
            raise InputError(name, v, "a frequency > 0 Hz")
    if fmin == fmax:
        raise InputError("fmax", fmax, "a frequency different from fmin")
    if not (math.isfinite(max_angle_deg) and 0 < max_angle_deg < 90):
        raise InputError("max_angle_deg", max_angle_deg, "an angle in (0, 90) degrees")
    if min_step is not None and not (math.isfinite(min_step) and 0 < min_step):
        raise InputError("min_step", min_step, "a step > 0 in scaled arclength")
    H2 = 2 * H if h_check is None else h_check
    if H2 and H2 <= H:
        raise InputError("h_check", H2, f"a number of harmonics > H = {H} (or 0 to skip the check)")
    mode = mode or model.mode
    model = model.with_mode(mode)
    hb = harmonic_balance_problem(model, H, subharmonic, mode, n_time)
    if H2:  # bound the check's problem before the continuation spends its time
        check_size(H2, model.n, max(hb.n_time, default_time_samples(H2)), field_h="h_check", field_n=None)
    t_start = time.perf_counter()
    q0 = model.static_equilibrium(mode)
    Kt0 = model.bearing(q0, mode="cage-averaged" if mode == "rotating-cage" else mode)[1]
    w0, w1 = 2 * np.pi * fmin, 2 * np.pi * fmax
    x_ref, f_ref = _scales(model, hb, q0, Kt0, w0, w1, mode)
    bar = Progress(None, "hbm", enabled=progress)
    alias_checks = []
    while True:
        X0 = hb.linear_guess(w0, q0, Kt0)
        try:
            branch = continue_branch(
                hb,
                X0,
                w0,
                w1,
                x_ref=x_ref,
                f_ref=f_ref,
                h_max=step,
                h_min=min_step,
                max_points=max_points,
                progress=bar,
                max_angle=math.radians(max_angle_deg),
                kinks=kinks,
            )
        except NewtonFailure as exc:
            raise InputError("fmin", fmin, f"a start frequency where the harmonic balance converges ({exc})") from None
        idx = check_indices(hb, branch, n_checks)
        a = aliasing(hb, branch.X[idx])
        alias_checks.append({"time_samples": hb.n_time, "relative_change": a})
        if n_time is not None or a <= ALIASING_TOLERANCE or 2 * hb.n_time > MAX_TIME_SAMPLES:
            break
        hb = harmonic_balance_problem(model, H, subharmonic, mode, 2 * hb.n_time)
    if alias_checks[-1]["relative_change"] > ALIASING_TOLERANCE:
        warnings.warn(
            f"AFT aliasing: the nonlinear force's harmonics change by "
            f"{alias_checks[-1]['relative_change']:.2g} (relative) from {hb.n_time} to "
            f"{2 * hb.n_time} time samples; raise [nonlinear] time_samples",
            NumericalWarning,
            stacklevel=user_stacklevel(),
        )
    branch.extra["aliasing"] = alias_checks
    reached = branch.stopped == "reached the end frequency"
    branch.extra["reached_end"] = reached
    if not reached:
        warnings.warn(
            f"harmonic-balance continuation did not reach {fmax:g} Hz: {branch.stopped}",
            NumericalWarning,
            stacklevel=user_stacklevel(),
        )
    return _assemble(
        model, hb, branch, mode, t_start, H2, n_checks, stability_steps, bar, shooting=shooting, refine=refine
    )


def _assemble(
    model, hb, branch, mode, t_start, h_check, n_checks, stability_steps, bar, *, shooting=True, refine=True
) -> HBMResult:
    """Stability, flags, refined folds, amplitudes and the convergence check of a continued branch."""
    H, subharmonic = hb.H, hb.nu
    t_cont = time.perf_counter() - t_start
    steps = stability_steps or min(2 * hb.n_time, MAX_STABILITY_STEPS)
    st = stability(hb, branch.X, branch.omega, steps=steps, shooting=shooting, progress=bar)
    mu = st.multipliers
    stable = st.stable
    det_sign = extended_det_signs(hb, branch)
    flags = bifurcations(mu, branch.tangent[:, -1], det_sign)
    points = []
    for p, k in enumerate(flags):
        if not k:
            continue
        rec = {"index": p, "f_hz": float(branch.omega[p] / 2 / np.pi), "kind": k}
        if k == "fold" and refine and branch.tangent[p - 1, -1] * branch.tangent[p, -1] < 0:
            got = refine_fold(hb, branch, p)
            if got is not None:
                rec.update(
                    {
                        "f_hz": got[1] / 2 / np.pi,
                        "refined": True,
                        "nearest_point_f_hz": float(branch.omega[p] / 2 / np.pi),
                    }
                )
        points.append(rec)
    t_stab = time.perf_counter() - t_start - t_cont
    A = hb.peak_amplitudes(branch.X)
    harm = hb.harmonic_amplitudes(branch.X)
    check = {}
    H2 = h_check
    if H2:
        idx = check_indices(hb, branch, n_checks)
        check = h_convergence(hb, branch, H2, idx, multipliers=mu, shooting=shooting)
        if check["max_relative_change"] > H_TOLERANCE:
            warnings.warn(
                f"harmonic balance not converged in H: the peak amplitudes change by "
                f"{100 * check['max_relative_change']:.2g} % from H = {H} to {H2} near "
                f"{check['at_f_hz']:.4g} Hz; raise the number of harmonics",
                NumericalWarning,
                stacklevel=user_stacklevel(),
            )
        if not check.get("labels_agree", True):
            warnings.warn(
                "harmonic balance not converged in H: stability labels differ from H = "
                f"{H} to {H2} at "
                + ", ".join(f"{f:.4g}" for f in check["label_differences_hz"])
                + " Hz; raise the number of harmonics",
                NumericalWarning,
                stacklevel=user_stacklevel(),
            )
    t_total = time.perf_counter() - t_start
    bar.done(f"{len(branch.omega)} points")
    omega = branch.omega
    # the shaft speed follows the sweep only with unbalance or a rotating cage
    speed = None
    if mode == "rotating-cage" or np.any(model.unbalance != 0):
        speed = np.array([model.speed_for(w, mode) for w in omega]) / (2 * np.pi)
    info = model.describe()
    n_shoot = sum(m_ == "shooting" for m_ in st.method)
    info.update(
        {
            "time_samples": hb.n_time,
            "stability": f"monodromy from the HBM orbit, Magnus-4 with {steps} steps; {n_shoot} points "
            "(contacts changing along the orbit, label within 0.05 of |mu| = 1 or Hill's "
            "estimate disagreeing) by shooting on the true orbit with events at contact changes",
        }
    )
    cont = {
        "n_points": int(omega.size),
        "stopped": branch.stopped,
        "steps_rejected": int(branch.steps_rejected),
        "x_ref_m": branch.x_ref,
        "f_ref_n": branch.f_ref,
        "omega_ref_rad_s": branch.omega_ref,
        "seconds": {"continuation": t_cont, "stability": t_stab, "total": t_total},
    }
    cont.update(branch.extra)
    return HBMResult(
        omega / (2 * np.pi),
        speed,
        branch.X,
        tuple(model.dofs),
        H,
        subharmonic,
        mode,
        A,
        harm[:, 0, :],
        harm,
        stable,
        mu,
        flags,
        branch.iterations,
        check,
        cont,
        info,
        stability_method=list(st.method),
        bifurcation_points=points,
        tangent=branch.tangent,
    )


def __getattr__(name: str):
    """The branch switching of :mod:`rbh.nonlinear.branch_switching`, which builds on this module (imported when
    asked for)."""
    if name in _BRANCH_SWITCHING:
        from . import branch_switching

        return getattr(branch_switching, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
