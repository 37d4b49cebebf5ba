"""Model updating: physical parameters fitted to measured FRFs by complex least squares.

For measured FRFs H_m (each mapped onto an output and an input DOF of the
model) the parameters theta (see :mod:`rbh.identify.parameters`) minimise

    chi^2 = sum_m sum_k w_mk^2 |H_model,m(omega_k; theta) - H_m(omega_k)|^2

(real and imaginary parts as separate residuals) over a band, with bounds.
The model FRF is an element of D(s)^-1, D(s) = K(omega) + s C(omega) + s^2 M
at s = i omega (s = i omega + 1/tau for an exponentially windowed
measurement, which is exactly what such a window measures), times the
power of i omega of the measured kind.

Weights: ``coherence`` (default when the FRF carries coherence and a number
of averages) w = 1 / sigma_H with the standard deviation of the H1 estimate
sigma_H / |H| = sqrt(1 - gamma^2) / (|gamma| sqrt(2 n_d)) (Bendat & Piersol
eq. 9.90): chi^2 is then a true chi-square and the standard errors are
statistically meaningful; ``relative`` w = 1 / |H| (a relative, log-like
error, the default without coherence); ``uniform`` w = 1 / max |H| per FRF.

The fit runs in log(theta) (all parameters are positive) with
:func:`scipy.optimize.least_squares` (trust-region reflective, bounds) and an
analytic Jacobian dH/dtheta = -H (dD/dtheta) H (dD by central differences of
the cheap matrix assembly; see :mod:`rbh.identify.fit_model`).  With H1
estimates a gain on the force channel is fitted along (it takes the low bias
of H1 under force noise).  The covariance is the cluster-robust sandwich
over 8-line frequency blocks of all FRFs (:func:`rbh.identify.fit_checks.
sandwich_covariance`: FRFs sharing a force record have correlated errors),
or with ``robust=False`` as in lmfit (J^T J)^-1 scaled by the reduced
chi-square and the window's bin factor; standard errors are
theta x sigma(log theta).

Identifiability: a parameter set that cannot be identified is refused
before fitting (collinear definitions, a parameter that does not change the
measured FRFs, a numerically singular Jacobian), and after fitting each
parameter is flagged when its relative standard error exceeds 10 %, it sits
on a bound, or it correlates with another beyond |rho| = 0.98 — with the
reason, including the mode that the parameter mostly sets (by the
sensitivity of each visible mode's natural frequency and damping) when that
mode lies outside the band.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..analysis.modal import modal
from ..errors import InputError, NumericalWarning, user_stacklevel
from ..frfdata import MEASURABLE_KINDS, FRFData
from ..progress import Progress
from ..results import Result, finish_plot, plot_axes
from .fit_checks import covariance, dominant_modes, parameter_flags, refuse_unidentifiable, sandwich_covariance
from .fit_model import FRFModel
from .fit_model import visible_modes as _visible
from .fit_start import start_from_modes
from .parameters import PARAMETERS, Parameterisation, check_parameter_set

__all__ = ["FitResult", "FittedParameter", "WEIGHTS", "fit_frfs"]

WEIGHTS = ("auto", "coherence", "relative", "uniform")
#: NRMSE above this: the model is no better than zero at that FRF
_NO_FIT_NRMSE = 0.9


@dataclass(frozen=True)
class FittedParameter:
    """One fitted parameter: value and standard error in SI ``unit``."""

    name: str
    value: float
    stderr: float
    unit: str
    initial: float
    lower: float
    upper: float
    at_bound: bool = False
    flags: tuple = ()
    notes: tuple = ()

    @property
    def identified(self) -> bool:
        return not self.flags

    def to_dict(self) -> dict:
        return {
            "value": self.value,
            "stderr": self.stderr,
            "unit": self.unit,
            "initial": self.initial,
            "bounds": [self.lower, self.upper],
            "relative_stderr": self.stderr / abs(self.value) if self.value else None,
            "identified": self.identified,
            "flags": list(self.flags),
            "notes": list(self.notes),
        }


@dataclass(frozen=True)
class FitResult(Result):
    """A fit of physical parameters to measured FRFs (see :func:`fit_frfs`)."""

    params: list
    correlation: np.ndarray
    chi2: float
    redchi: float
    n_data: int
    nfev: int
    success: bool
    message: str
    band_hz: tuple
    weighting: str
    goodness: dict
    modes: object  # ModalResult of the fitted model
    start_modes: object
    measured_modes: object  # ModalFitResult or None
    measured_modes_error: str
    identified: bool
    reasons: list
    frfs: list = field(repr=False, default_factory=list)
    fitted: list = field(repr=False, default_factory=list)
    start: list = field(repr=False, default_factory=list)
    system: object = field(repr=False, default=None)
    elapsed_s: float = 0.0
    start_from: str = "config"
    force_gain: tuple | None = None  # (value, stderr) of the fitted force-channel gain, if fitted
    uncertainty: str = ""  # how the standard errors were obtained (estimator bias included or not)
    notes: list = field(default_factory=list)  # warnings about the fit worth reading with it

    def __getitem__(self, name: str) -> FittedParameter:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    @property
    def names(self) -> list:
        return [p.name for p in self.params]

    def visible_modes(self):
        return _visible(self.modes, self.frfs)

    def to_dict(self) -> dict:
        names = self.names
        corr = {
            a: {b: float(self.correlation[i, j]) for j, b in enumerate(names) if b != a} for i, a in enumerate(names)
        }
        meas = self.measured_modes.to_dict()["modes"] if self.measured_modes is not None else None
        return {
            "analysis": "fit",
            "params": {p.name: p.to_dict() for p in self.params},
            "correlation": corr,
            "goodness_of_fit": {
                "chi2": self.chi2,
                "reduced_chi2": self.redchi,
                "n_data": self.n_data,
                "n_params": len(self.params),
                **self.goodness,
            },
            "band_hz": list(self.band_hz),
            "weighting": self.weighting,
            "success": self.success,
            "message": self.message,
            "nfev": self.nfev,
            "identified": self.identified,
            "reasons": self.reasons,
            "fitted_modes": [{"f_n_hz": m.f_n_hz, "zeta": m.zeta} for m in self.visible_modes()],
            "start_modes": [{"f_n_hz": m.f_n_hz, "zeta": m.zeta} for m in _visible(self.start_modes, self.frfs)],
            "measured_modes": meas,
            "measured_modes_error": self.measured_modes_error or None,
            "start_from": self.start_from,
            "force_gain": None
            if self.force_gain is None
            else {"value": self.force_gain[0], "stderr": self.force_gain[1], "unit": "-"},
            "uncertainty": self.uncertainty,
            "notes": list(self.notes),
            "frfs": [f.label for f in self.frfs],
            "elapsed_s": self.elapsed_s,
        }

    def units(self) -> dict:
        if self.measured_modes is None:
            return {}
        return {"residue_abs": {f.label: f"{f.unit} rad/s" for f in self.measured_modes.frfs}}

    def csv_rows(self):
        return (
            ["name", "value", "stderr", "unit", "initial", "identified"],
            [[p.name, p.value, p.stderr, p.unit, p.initial, p.identified] for p in self.params],
        )

    def fit_report(self) -> str:
        """A report in the spirit of lmfit's ``fit_report``."""
        g = self.goodness
        lines = [
            "[[Fit Statistics]]",
            f"    # data points      = {self.n_data} (real and imaginary parts, {len(self.frfs)} FRF"
            f"{'s' if len(self.frfs) != 1 else ''}, {self.band_hz[0]:g}-{self.band_hz[1]:g} Hz)",
            f"    # variables        = {len(self.params)}",
            f"    # evaluations      = {self.nfev}",
            f"    weighting          = {self.weighting}",
            f"    start              = {_START_TEXT.get(self.start_from, self.start_from)}",
            f"    chi-square         = {self.chi2:.6g}",
            f"    reduced chi-square = {self.redchi:.6g}",
            f"    bin correlation    = x{g['bin_correlation_factor']:.4g} on the covariance (window)",
        ]
        for label, d in g["per_frf"].items():
            lines.append(f"    {label:<18} NRMSE = {d['nrmse']:.4g}, FRAC = {d['frac']:.6f}")
        lines.append(f"    converged          = {self.success} ({self.message})")
        if self.force_gain is not None:
            lines.append(
                f"    force gain         = {self.force_gain[0]:.6g} +/- {self.force_gain[1]:.2g} (fitted: takes "
                "the H1 bias of force-channel noise)"
            )
        if self.uncertainty:
            lines.append(f"    standard errors    : {self.uncertainty}")
        for note in self.notes:
            lines.append(f"    WARNING: {note}")
        lines.append("[[Variables]]")
        for p in self.params:
            rel = f"({100 * p.stderr / abs(p.value):.2f}%)" if p.value else ""
            lines.append(
                f"    {p.name + ':':<10} {p.value:.8g} +/- {p.stderr:.4g} {rel} [{p.unit}] (init = {p.initial:.6g})"
            )
        lines.append("[[Correlations]] (|rho| > 0.1)")
        pairs = []
        for i in range(len(self.params)):
            for j in range(i + 1, len(self.params)):
                r = self.correlation[i, j]
                if abs(r) > 0.1:
                    pairs.append((abs(r), f"    C({self.params[i].name}, {self.params[j].name}) = {r:+.4f}"))
        lines += [t for _, t in sorted(pairs, reverse=True)] or ["    (none)"]
        lines.append("[[Modes of the fitted model]] (visible in the measured FRFs)")
        meas = self.measured_modes.modes if self.measured_modes is not None else []
        for m in self.visible_modes():
            near = min(meas, key=lambda q: abs(q.f_n_hz - m.f_n_hz), default=None)
            cross = ""
            if near is not None and abs(near.f_n_hz - m.f_n_hz) < 0.1 * m.f_n_hz:
                cross = (
                    f"   measured (LSCF): {near.f_n_hz:.4f} Hz, zeta {near.zeta:.5f} "
                    f"(df {100 * (m.f_n_hz / near.f_n_hz - 1):+.2f} %)"
                )
            inband = self.band_hz[0] <= m.f_n_hz <= self.band_hz[1]
            lines.append(
                f"    f_n = {m.f_n_hz:10.4f} Hz  zeta = {m.zeta:.5f}{'' if inband else '  (outside band)'}{cross}"
            )
        if self.measured_modes is None and self.measured_modes_error:
            lines.append(f"    measured modes not identified: {self.measured_modes_error}")
        lines.append("[[Identifiability]]")
        if self.identified:
            lines.append("    all parameters identified (relative stderr <= 10 %, |rho| <= 0.98, not at a bound)")
        for r in self.reasons:
            lines.append(f"    NOT IDENTIFIED: {r}")
        for p in self.params:
            for n in p.notes:
                lines.append(f"    note: {p.name}: {n}")
        return "\n".join(lines)

    def summary(self) -> str:
        return self.fit_report()

    def plot(self, path=None, title: str | None = None, ax=None):
        """Measured and fitted FRFs (magnitude and phase), with the starting model dashed."""
        given = ax
        fig, ax = plot_axes(
            given,
            (2,),
            lambda f: f.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2]}),
            figsize=(8, 6.5),
        )
        for m, hf, h0 in zip(self.frfs, self.fitted, self.start, strict=True):
            (line,) = ax[0].semilogy(m.f_hz, np.abs(m.H), ".", ms=2.5, label=f"measured {m.label}")
            c = line.get_color()
            ax[0].semilogy(m.f_hz, np.abs(hf), "-", color=c, lw=1.5, label=f"fitted {m.label}")
            ax[0].semilogy(m.f_hz, np.abs(h0), "--", color=c, lw=0.8, alpha=0.7, label=f"start {m.label}")
            ax[1].plot(m.f_hz, np.degrees(np.angle(m.H)), ".", ms=2.5, color=c)
            ax[1].plot(m.f_hz, np.degrees(np.angle(hf)), "-", color=c, lw=1.5)
            ax[1].plot(m.f_hz, np.degrees(np.angle(h0)), "--", color=c, lw=0.8, alpha=0.7)
        kind = self.frfs[0].kind
        ax[0].set_ylabel(f"|{kind}| [{self.frfs[0].unit}]")
        ax[1].set_ylabel("phase [deg]")
        ax[1].set_xlabel("frequency [Hz]")
        for a in ax:
            a.grid(True, which="both", alpha=0.3)
        ax[0].legend(fontsize=7, ncol=2)
        txt = ", ".join(f"{p.name} = {p.value:.4g} ± {p.stderr:.2g} {p.unit}" for p in self.params)
        ax[0].set_title(title or f"fit: {txt}", fontsize=8)
        return finish_plot(fig, path, given, ax)


_START_TEXT = {
    "config": "the configuration",
    "modes": "scaled to the LSCF modes of the data",
    "config (no modes found)": "the configuration (LSCF found no modes in the band)",
}


def _parse_band(band, frfs):
    if band is None:
        lo = max(float(f.f_hz[f.f_hz > 0][0]) for f in frfs)
        hi = min(float(f.f_hz[-1]) for f in frfs)
        return lo, hi
    lo, hi = float(band[0]), float(band[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
        raise InputError("band", f"{lo}:{hi}", "FMIN:FMAX in Hz with 0 <= FMIN < FMAX")
    return lo, hi


def fit_frfs(
    machine,
    measured,
    params,
    *,
    band=None,
    weight: str = "auto",
    bounds: dict | None = None,
    start: dict | None = None,
    max_nfev: int = 200,
    show_progress: bool | None = None,
    measured_modes: bool = True,
    start_from: str = "config",
    force_gain: bool | None = None,
    robust: bool = True,
) -> FitResult:
    """Fit physical parameters of ``machine`` to measured FRFs.

    Parameters
    ----------
    machine : Machine
        The starting model (its values are the starting point).
    measured : FRFData or list of FRFData
        Each with ``output`` and ``input`` model DOF names.
    params : sequence of str
        Names from :data:`rbh.identify.parameters.PARAMETERS`.
    band : (float, float), optional
        Band in Hz (default: the common range of the data, above 0 Hz).
    weight : {"auto", "coherence", "relative", "uniform"}
    bounds : dict, optional
        name -> (lower, upper) in SI (default: start / 100 to start x 100).
    start : dict, optional
        name -> starting value in SI (default: the machine's value).
    max_nfev : int
        Largest number of model evaluations.
    show_progress : bool, optional
        Progress on stderr (default: the ``RBH_PROGRESS`` setting).
    measured_modes : bool
        Also identify the modes of the measured FRFs (LSCF) as a cross-check.
    start_from : {"config", "modes"}
        ``modes``: before fitting, scale the stiffness-like parameters (and
        then the damping ones) so that the starting model's visible modes in
        the band match the natural frequencies (and damping ratios)
        identified from the data by LSCF — a start for data far from the
        configuration.  When LSCF finds no mode the fit starts from the
        configuration and says so (``start_from`` of the result is then
        ``"config (no modes found)"``).
    force_gain : bool, optional
        Fit a gain on the force channel along with the parameters, so that the
        low bias of H1 under force-channel noise does not move the physical
        parameters, and its uncertainty enters their standard errors (see
        :mod:`rbh.identify.fit_model`).  Default: on for H1 estimates with
        coherence (the case the bias concerns), off otherwise.

    Returns
    -------
    FitResult
    """
    import time

    t_start = time.perf_counter()
    names = list(params)
    check_parameter_set(names)
    if weight not in WEIGHTS:
        raise InputError("weight", weight, "one of " + ", ".join(WEIGHTS))
    if start_from not in ("config", "modes"):
        raise InputError("start_from", start_from, "config or modes")
    frfs = _checked_frfs(measured, Parameterisation(machine, names).base_system)
    param = Parameterisation(machine, names)
    lo_band, hi_band = _parse_band(band, frfs)
    frfs = [f.band(lo_band, hi_band) for f in frfs]
    frfs = [f.band(f.f_hz[f.f_hz > 0][0], hi_band) if f.f_hz[0] <= 0 else f for f in frfs]
    if weight == "auto":
        weight = "coherence" if all(f.relative_sigma() is not None for f in frfs) else "relative"
    if weight == "coherence" and any(f.relative_sigma() is None for f in frfs):
        raise InputError("weight", "coherence", "FRFs with coherence and a number of averages (or use relative)")
    if force_gain is None:
        force_gain = weight == "coherence" and all(f.estimator == "H1" for f in frfs)
    x0, lower, upper = _start_and_bounds(param, names, start, bounds)

    bar = Progress(None, "fit", enabled=show_progress)
    fm = FRFModel(param, frfs, weight, gain=force_gain, progress=bar)
    if fm.n_data <= len(names) + int(force_gain):
        raise InputError("band", f"{lo_band:g}:{hi_band:g} Hz", "more measured values than parameters")
    notes = []
    if start_from == "modes":
        x0, note = start_from_modes(param, names, x0, lower, upper, frfs, (lo_band, hi_band))
        if note:
            notes.append(note)
            start_from = "config (no modes found)"
    u0 = np.log(x0)
    lo_u, hi_u = np.log(lower), np.log(upper)
    if force_gain:  # the gain starts at 1 and may move by a factor 2 (a calibration error beyond that is a blunder)
        u0, lo_u, hi_u = np.append(u0, 0.0), np.append(lo_u, -np.log(2)), np.append(hi_u, np.log(2))
    # refuse what the data cannot identify, before fitting
    refuse_unidentifiable(fm.jacobian(u0), names, frfs)

    from scipy.optimize import least_squares

    sol = least_squares(
        fm.residual,
        u0,
        jac=fm.jacobian,
        bounds=(lo_u, hi_u),
        method="trf",
        x_scale=1.0,
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=max_nfev,
    )
    bar.done(f"done in {sol.nfev} evaluations, cost {sol.cost:.6g}")
    u_all = sol.x
    J = fm.jacobian(u_all)
    r = fm.residual(u_all)
    chi2 = float(r @ r)
    n_data = fm.n_data
    dof = max(n_data - u_all.size, 1)
    redchi = chi2 / dof
    # errors of neighbouring bins are correlated through the window (Hann: rho_1 = 4/9): for sensitivities
    # smooth over a few bins the information is 1 / (1 + 2 sum rho) of what independent points would give
    corr_factor = max(f.bin_factor for f in frfs)
    if robust:
        cov_all, std_all, corr_all = covariance(J, 1.0, sandwich_covariance(J, r, fm.clusters()))
    else:
        cov_all, std_all, corr_all = covariance(J, redchi * corr_factor)
    n = len(names)
    u, std_u, corr = u_all[:n], std_all[:n], corr_all[:n, :n]
    theta = np.exp(u)
    stderr = theta * std_u  # first order in sigma(log theta)
    gain = (float(np.exp(u_all[n])), float(np.exp(u_all[n]) * std_all[n])) if force_gain else None
    system_fit = param.system(theta)
    param.check(theta)  # validity warnings of the fitted components, once
    fitted = fm.model(u_all)
    start_h = fm.model(u0)
    frf_list = fm.frfs

    modes_fit = modal(system_fit)
    modes_start = modal(param.system(x0))
    dominant = dominant_modes(param, u, names, frf_list, modes_fit)
    reasons = []
    out_params = []
    Jp = J[:, :n]
    cond = float(np.linalg.cond(Jp / np.maximum(np.linalg.norm(Jp, axis=0), 1e-300)))
    flags = parameter_flags(names, u, theta, stderr, corr, lower, upper, dominant, (lo_band, hi_band))
    for j, (nm, (fl, nt, at_bound)) in enumerate(zip(names, flags, strict=True)):
        out_params.append(
            FittedParameter(
                nm,
                float(theta[j]),
                float(stderr[j]),
                PARAMETERS[nm].unit,
                float(x0[j]),
                float(lower[j]),
                float(upper[j]),
                at_bound,
                tuple(fl),
                tuple(nt),
            )
        )
        reasons += [f"{nm}: {x}" for x in fl]
    if gain is not None and abs(abs(u_all[n]) - np.log(2)) < 1e-6:
        reasons.append(
            f"the force-channel gain is at its bound ({gain[0]:.3g}; allowed 0.5..2): a calibration "
            "error, a wrong unit or a reversed sensor, not noise"
        )
    if cond > 1e8:
        reasons.append(f"the scaled Jacobian is near-singular (condition number {cond:.3g})")
    if not sol.success:
        reasons.append(f"the optimiser did not converge: {sol.message}")

    per_frf = _goodness(frf_list, fitted, fm.weights)
    new_notes = _fit_notes(per_frf, redchi, weight, frf_list)
    for note in new_notes:
        warnings.warn(note, NumericalWarning, stacklevel=user_stacklevel())
    notes += new_notes
    uncertainty = _uncertainty_text(weight, gain, frfs, robust)
    mm, mm_err = None, ""
    if measured_modes:
        try:
            from .modal_fit import modal_fit

            same_grid = all(np.array_equal(f.f_hz, frf_list[0].f_hz) for f in frf_list)
            mm = modal_fit(frf_list if same_grid else frf_list[:1], (lo_band, hi_band))
        except InputError as exc:
            mm_err = str(exc)
    else:
        mm_err = "skipped (--no-modal-check)"
    return FitResult(
        out_params,
        corr,
        chi2,
        redchi,
        n_data,
        int(sol.nfev),
        bool(sol.success),
        str(sol.message),
        (lo_band, hi_band),
        weight,
        {"per_frf": per_frf, "jacobian_condition": cond, "bin_correlation_factor": corr_factor},
        modes_fit,
        modes_start,
        mm,
        mm_err,
        not reasons,
        reasons,
        frf_list,
        fitted,
        start_h,
        system_fit,
        time.perf_counter() - t_start,
        start_from,
        gain,
        uncertainty,
        notes,
    )


def _checked_frfs(measured, system0) -> list:
    frfs = [measured] if isinstance(measured, FRFData) else list(measured)
    if not frfs:
        raise InputError("MEASURED", "none", "at least one measured FRF")
    for f in frfs:
        if f.output is None or f.input is None:
            if str(f.source).lower().endswith(".csv"):
                # a generic CSV FRF has no node/direction to map: its DOFs are named when it is read
                how = "give the DOFs of a CSV FRF as `output` and `input`, e.g. y_o and y_i"
            else:
                how = "give `mapping`, e.g. 2+Y=y_o and 1+Y=y_i"
            shown = f.described
            if f.source and Path(f.source).name not in shown:
                shown += f" ({f.source})"
            raise InputError("MEASURED", shown, f"an FRF mapped onto model DOFs ({how})")
        if f.kind not in MEASURABLE_KINDS:
            raise InputError("MEASURED", f.kind, "a receptance, mobility or accelerance")
        system0.index(f.output, f"output of {f.label}")
        system0.index(f.input, f"input of {f.label}")
    return frfs


def _start_and_bounds(param, names, start, bounds):
    """Starting values and bounds in SI (checked: positive, the start inside the bounds)."""
    x0 = param.initial.copy()
    for n, v in (start or {}).items():
        if n not in names:
            raise InputError("start", n, "one of the fitted parameters (" + ", ".join(names) + ")")
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"start[{n}]", v, "a value > 0")
        x0[names.index(n)] = v
    for j, n in enumerate(names):
        if not x0[j] > 0:
            raise InputError(
                f"params[{n}]",
                x0[j],
                "a parameter whose starting value is > 0 (the fit works in "
                f"log scale; give one with `start` {n}=VALUE)",
            )
    lower, upper = x0 / 100.0, x0 * 100.0
    for n, (a, b) in (bounds or {}).items():
        if n not in names:
            raise InputError("bounds", n, "one of the fitted parameters (" + ", ".join(names) + ")")
        if not (math.isfinite(a) and math.isfinite(b) and 0 < a < b):
            raise InputError(f"bounds[{n}]", f"{a}:{b}", "LOW:HIGH with 0 < LOW < HIGH")
        j = names.index(n)
        lower[j], upper[j] = a, b
    if np.any(x0 < lower) or np.any(x0 > upper):
        j = int(np.flatnonzero((x0 < lower) | (x0 > upper))[0])
        raise InputError(
            f"bounds[{names[j]}]", f"{lower[j]:g}:{upper[j]:g}", f"bounds that hold the starting value {x0[j]:g}"
        )
    return x0, lower, upper


def _goodness(frfs, fitted, weights) -> dict:
    """NRMSE and FRAC per FRF, and the NRMSE in the fit's weights (what the fit saw)."""
    per_frf = {}
    for f, h, w in zip(frfs, fitted, weights, strict=True):
        nrmse = float(np.sqrt(np.sum(np.abs(h - f.H) ** 2) / np.sum(np.abs(f.H) ** 2)))
        wnrmse = float(np.sqrt(np.sum(np.abs(w * (h - f.H)) ** 2) / np.sum(np.abs(w * f.H) ** 2)))
        frac = float(abs(np.vdot(f.H, h)) ** 2 / (np.vdot(f.H, f.H).real * np.vdot(h, h).real))
        per_frf[f.label] = {"nrmse": nrmse, "nrmse_weighted": wnrmse, "frac": frac}
    return per_frf


def _fit_notes(per_frf, redchi, weight, frfs) -> list:
    """What a reader must know about this fit: a model that does not fit, a chi-square far from 1."""
    notes = []
    for label, d in per_frf.items():
        if d["nrmse_weighted"] > _NO_FIT_NRMSE:
            notes.append(
                f"the model does not fit {label} (weighted NRMSE {d['nrmse_weighted']:.3g}: no better than "
                f"zero; FRAC {d['frac']:.3g}): check the polarity of the sensors (a mapping COL=-DOF or "
                "-DOF flips one) and the DOF mapping (e.g. 2+Y=y_o)"
            )
    if weight == "coherence" and (redchi > 3 or redchi < 1 / 3):
        # with 1/sigma weights chi^2/dof ~ 1 +/- sqrt(2/dof); far outside, the weights misstate the noise
        single = [f.label for f in frfs if f.n_averages == 1]
        why = (
            "one average: its coherence is 1 by construction and says nothing about the noise"
            if single
            else "the model misses systematic features of the data (or the data are not the model's kind, band or DOFs)"
            if redchi > 1
            else "the data are less noisy than their coherence says"
        )
        notes.append(
            f"reduced chi-square {redchi:.3g} is far from 1: {why}; the coherence-based weights do not "
            "describe the residuals, so standard errors scaled by them are a rough guide only (the "
            "frequency-block sandwich errors reported do not assume them, but a systematic misfit is "
            "not noise either)"
        )
    return notes


def _uncertainty_text(weight, gain, frfs, robust) -> str:
    est = sorted({f.estimator or "unknown" for f in frfs})
    base = (
        "sandwich (cluster-robust) covariance over 8-line frequency blocks (holds for FRFs sharing a noisy "
        "force channel and window-correlated bins)"
        if robust
        else "(J^T J)^-1 x reduced chi-square x bin correlation"
    ) + f", weights {weight}"
    if gain is not None:
        return (
            base + f"; {'/'.join(est)} fitted with a force-channel gain (the bias of force noise on H1 taken by "
            "the gain, its uncertainty included)"
        )
    if est == ["H1"]:
        return base + "; H1 not corrected for force-channel noise (its low bias is not in the standard errors)"
    return base + f"; estimator {'/'.join(est)}"
