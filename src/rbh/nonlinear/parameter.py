"""Continuation of the periodic (harmonic-balance) response in a model parameter at a fixed frequency.

The harmonic-balance residual R(X; p) at a fixed excitation frequency omega
is continued in any scalar configuration value p (``nonlinear.clearance``,
``load.Q``, ``forcing.0.amplitude``, ``support.thickness`` ...), reached
through ``machine.derive({key: p})``.  Rebuilding the model in every
corrector evaluation would cost ~60 ms each, so the model is built at a few
Chebyshev nodes of the range and its numeric arrays (M, C, K, static load,
forcing, unbalance, contact clearance) are interpolated in p (barycentric
polynomial).  Values that enter linearly — clearance, load, force amplitude
— are reproduced exactly; smooth ones such as a layer thickness (k = G A /
t) to the interpolation error, which is measured at the midpoints between
nodes against directly built models and reported (``interpolation_error``).

With K_n = 'from-k_b' the contact constant is matched once, at the start
value, and then held: continuing in the load or the clearance changes the
load on fixed contacts, it does not re-match them.

The continuation itself is :func:`rbh.nonlinear.continuation.continue_branch`
with p in place of omega (dR/dp by central differences of the interpolated
residual); stability is the Floquet analysis of
:func:`rbh.nonlinear.stability.stability` on the problem at each point's p,
and turning points in p are flagged ``fold`` and refined
(:func:`rbh.nonlinear.continuation.refine_fold`).

The frequency mode's checks apply: the AFT sample count starts from the
contact exponent's default and is doubled until the nonlinear force's
retained harmonics change by less than 1e-3 from N to 2N samples
(``continuation.aliasing``), and the convergence check in H compares the
largest |Floquet multiplier| and the stability labels of the re-solved
points as well as their amplitudes (``continuation.h_convergence``).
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
from ..units import DIMENSIONS, parse_quantity
from .continuation import continue_branch
from .hbm import NewtonFailure
from .parameter_branch import (
    PointProgress,
    branch_amplitudes,
    branch_labels,
    continued_with_aliasing_check,
    h_convergence_at_values,
)
from .parameter_problem import ParameterProblem

__all__ = ["ParameterProblem", "ParameterResult", "parameter_response", "parse_parameter_range"]

#: dimensions tried, in order, to read the unit of a parameter range
_TRY = (
    "length",
    "force",
    "pressure",
    "stiffness",
    "damping",
    "mass",
    "area",
    "angle",
    "frequency",
    "time",
    "dimensionless",
)


def _suffix(unit: str) -> str:
    s = unit.replace("**2", "2").replace("**3", "3").replace("*", "_").replace("/", "_per_")
    if unit == "SI":
        return "_si"
    return "" if unit == "dimensionless" else "_" + s.lower().replace("(", "").replace(")", "")


def parse_parameter_range(text: str, option: str = "--parameter") -> tuple[str, float, float, str]:
    """``KEY=LO:HI`` (values with units) -> (key, lo, hi, SI unit; "SI" for bare numbers).

    Raises
    ------
    InputError
        Not of that form, a non-numeric end, ends of different dimensions or
        equal ends.
    """
    if not isinstance(text, str) or "=" not in text:
        raise InputError(option, text, "KEY=START:END, e.g. nonlinear.clearance='0 um:40 um'")
    key, _, rng = text.partition("=")
    key = key.strip()
    parts = rng.strip().strip("'\"").split(":")
    if not key or len(parts) != 2 or not all(p.strip() for p in parts):
        raise InputError(option, text, "KEY=START:END, e.g. nonlinear.clearance='0 um:40 um'")
    try:  # bare numbers: SI, as the configuration reads them (the key decides the unit)
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        pass
    else:
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise InputError(option, text, "finite numbers")
        if lo == hi:
            raise InputError(option, text, "two different ends of the range")
        return key, lo, hi, "SI"
    for dim in _TRY:
        try:
            lo = parse_quantity(parts[0].strip(), option, dim)
            hi = parse_quantity(parts[1].strip(), option, dim)
        except InputError:
            continue
        if not (math.isfinite(lo) and math.isfinite(hi)):
            break
        if lo == hi:
            raise InputError(option, text, "two different ends of the range")
        return key, lo, hi, DIMENSIONS[dim]
    raise InputError(option, text, "two numbers with the same kind of unit, e.g. '1 kN:20 kN'")


@dataclass(frozen=True)
class ParameterResult(Result):
    """Periodic solutions at one excitation frequency along a branch continued in a parameter.

    Attributes
    ----------
    parameter : str
        The configuration key continued.
    unit : str
        SI unit of the parameter values.
    values : ndarray (P,)
        Parameter values, SI.
    f_hz : float
        The fixed excitation frequency, Hz.
    amplitude : ndarray (P, n)
        Peak of q - mean per DOF, m.
    """

    parameter: str
    unit: str
    values: np.ndarray
    f_hz: float
    X: np.ndarray = field(repr=False)
    dofs: tuple = ()
    H: int = 7
    mode: str = ""
    amplitude: np.ndarray = field(default=None, repr=False)
    mean: np.ndarray = field(default=None, repr=False)
    stable: np.ndarray = field(default=None, repr=False)
    multipliers: np.ndarray = field(default=None, repr=False)
    stability_method: list = field(default_factory=list)
    bifurcation: list = field(default_factory=list)
    bifurcation_points: list = field(default_factory=list)
    tangent: np.ndarray = field(default=None, repr=False)
    det_sign: np.ndarray = field(default=None, repr=False)
    continuation: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    #: branches crossing this one at its branch points (``parameter_response(..., branch_points=True)``)
    crossing_branches: list = field(default_factory=list)

    def __len__(self):
        return int(self.values.size)

    @property
    def reached_end(self) -> bool:
        return self.continuation.get("reached_end", True)

    @property
    def key(self) -> str:
        return "parameter_values" + _suffix(self.unit)

    def to_dict(self) -> dict:
        k = "value" + _suffix(self.unit)
        pts = [
            {
                k: float(self.values[p]),
                "amplitude": {d: float(self.amplitude[p, j]) for j, d in enumerate(self.dofs)},
                "mean": {d: float(self.mean[p, j]) for j, d in enumerate(self.dofs)},
                "stable": bool(self.stable[p]),
                "max_multiplier": float(np.abs(self.multipliers[p, 0])),
                "stability_method": self.stability_method[p],
                "bifurcation": self.bifurcation[p],
            }
            for p in range(len(self))
        ]
        return {
            "analysis": "hbm-parameter",
            "parameter": self.parameter,
            "f_hz": self.f_hz,
            "mode": self.mode,
            "harmonics": self.H,
            "dofs": list(self.dofs),
            "units": {
                k: self.unit,
                self.key: self.unit,
                "f_hz": "Hz",
                "amplitude": "m (peak of q - mean)",
                "mean": "m",
                "max_multiplier": "- (largest |Floquet multiplier|)",
            },
            self.key: self.values.tolist(),
            "points": pts,
            "bifurcations": [
                {
                    (f + _suffix(self.unit) if f in ("value", "nearest_point_value", "at_value") else f): v
                    for f, v in b.items()
                }
                for b in self.bifurcation_points
            ],
            "continuation": self._continuation_report(),
            "branch_point_branches": [
                {
                    "born_at" + _suffix(self.unit): b.continuation.get("born_at"),
                    self.key: b.values.tolist(),
                    "points": b.to_dict()["points"],
                    "continuation": b._continuation_report(),
                }
                for b in self.crossing_branches
            ],
            "model": self.info,
        }

    def _continuation_report(self) -> dict:
        """:attr:`continuation` with the parameter values of the H-check named by their unit."""
        cont = dict(self.continuation)
        hc = cont.get("h_convergence")
        if hc:
            u = _suffix(self.unit)

            def named(d):
                return {
                    (k + u if k in ("value", "at_value", "label_differences_at_value") else k): v for k, v in d.items()
                }

            hc = named(hc)
            if "per_point" in hc:
                hc["per_point"] = [named(r) for r in hc["per_point"]]
            cont["h_convergence"] = hc
        return cont

    def csv_rows(self):
        header = [f"{self.parameter} [{self.unit}]", "stable", "max_multiplier", "bifurcation"]
        header += [f"amplitude {d} [m]" for d in self.dofs]
        rows = [
            [
                float(self.values[p]),
                int(bool(self.stable[p])),
                float(np.abs(self.multipliers[p, 0])),
                self.bifurcation[p] or "",
            ]
            + self.amplitude[p].tolist()
            for p in range(len(self))
        ]
        return header, rows

    def summary(self) -> str:
        u = self.unit
        lines = [
            f"harmonic balance ({self.mode}), H = {self.H}, at {self.f_hz:g} Hz, continued in "
            f"{self.parameter}: {len(self)} points, {self.values.min():.6g}-{self.values.max():.6g} {u}, "
            f"{int(np.sum(~self.stable))} unstable"
        ]
        lines.append(f"{'dof':<6} {'max peak [m]':>14} {'at [' + u + ']':>14}")
        for j, d in enumerate(self.dofs):
            p = int(np.argmax(self.amplitude[:, j]))
            lines.append(f"{d:<6} {self.amplitude[p, j]:>14.6e} {self.values[p]:>14.6g}")
        for b in self.bifurcation_points:
            extra = " (refined)" if b.get("refined") else ""
            lines.append(f"{b['kind']} at {self.parameter} = {b['value']:.6g} {u}{extra} (point {b['index']})")
        hc = self.continuation.get("h_convergence") or {}
        if hc.get("points_checked"):
            lines.append(
                f"convergence in H: H = {hc['H']} -> {hc['H_check']}: max relative change of the peak "
                f"amplitudes {hc['max_relative_change']:.3g} at {hc['at_value']:.6g} {u} "
                f"({hc['points_checked']} points)"
            )
            if "max_multiplier_change" in hc:
                lines.append(
                    f"  largest |multiplier| changes by {hc['max_multiplier_change']:.3g}; labels "
                    + (
                        "agree"
                        if hc["labels_agree"]
                        else "DIFFER at " + ", ".join(f"{v:.6g}" for v in hc["label_differences_at_value"]) + f" {u}"
                    )
                )
        lines.append(f"continuation: {self.continuation.get('stopped', '')}")
        for b in self.crossing_branches:
            j = int(np.argmax(b.amplitude.max(axis=0)))
            lines.append(
                f"branch from the branch point at {b.continuation.get('born_at', float('nan')):.6g} {u}: {len(b)} "
                f"points, {b.values.min():.6g}-{b.values.max():.6g} {u}, largest peak {b.amplitude[:, j].max():.4e} m "
                f"({b.dofs[j]}), {int(np.sum(b.stable))} stable"
            )
        return "\n".join(lines)

    def plot(self, path=None, dof: str | None = None, title: str | None = None, ax=None):
        """Peak amplitude per DOF against the parameter (stable solid, unstable dashed)."""
        from .response import _unstable_segments

        given = ax
        fig, ax = plot_axes(given, (), lambda f: f.subplots(1, 1), figsize=(8, 5))
        top = float(np.max(self.amplitude)) if self.amplitude.size else 0.0
        for j, d in enumerate(self.dofs):
            a = self.amplitude[:, j]
            if dof is not None and d != dof or not np.max(a) > 1e-6 * top:
                continue
            (line,) = ax.semilogy(self.values, np.where(self.stable, a, np.nan), "-", lw=1.2, label=d)
            ax.semilogy(
                self.values, np.where(_unstable_segments(self.stable), a, np.nan), "--", lw=1.0, color=line.get_color()
            )
        marks = {
            "fold": ("kx", "fold"),
            "period-doubling": ("r^", "period doubling"),
            "neimark-sacker": ("bs", "Neimark-Sacker"),
            "branch-point": ("mo", "branch point"),
        }
        shown = set()
        for b in self.bifurcation_points:
            style, name = marks[b["kind"]]
            ax.plot(
                b["value"],
                self.amplitude[b["index"]].max(),
                style,
                ms=6,
                mfc="none",
                label=None if name in shown else name,
            )
            shown.add(name)
        for b in self.crossing_branches:
            for j, d in enumerate(b.dofs):
                a = b.amplitude[:, j]
                if dof is not None and d != dof or not np.max(a) > 1e-6 * top:
                    continue
                ax.semilogy(
                    b.values, np.where(b.stable, a, np.nan), ":", color="k", lw=1.4, label=f"{d}, crossing branch"
                )
                ax.semilogy(b.values, np.where(_unstable_segments(b.stable), a, np.nan), ":", color="0.6", lw=1.0)
        ax.set_xlabel(f"{self.parameter} [{self.unit}]")
        ax.set_ylabel("peak |q - mean| [m]")
        ax.legend(title="solid: stable, dashed: unstable", fontsize=8, title_fontsize=8)
        ax.grid(alpha=0.3, which="both")
        ax.set_title(title or f"harmonic balance at {self.f_hz:g} Hz, H = {self.H}, continued in {self.parameter}")
        return finish_plot(fig, path, given, ax)


def _start(prob: ParameterProblem, p0: float, model, x_ref, f_ref):
    """The solution at p0 and omega: continued in frequency from omega / 2 (the branch reached from below)."""
    hb = prob.hb_at(p0)
    q0 = model.static_equilibrium(model.mode)
    Kt0 = model.bearing(q0, mode=model.mode)[1]
    w = prob.omega
    failure = None
    # the linearised guess may be too far from the solution at half the frequency (contacts lost under a
    # force larger than the load): lower start frequencies, nearer the quasi-static response, next
    for a in (0.5, 0.25, 0.1, 0.02):
        try:
            X0 = hb.linear_guess(a * w, q0, Kt0)
            with warnings.catch_warnings():
                warnings.filterwarnings(
                    "ignore", message="harmonic-balance continuation stopped", category=NumericalWarning
                )
                br = continue_branch(hb, X0, a * w, w, x_ref=x_ref, f_ref=f_ref, max_points=2000)
            if br.omega[-1] == w:
                return br.X[-1]
            return hb.solve(br.X[-1], w, x_ref, f_ref)[0]
        except NewtonFailure as exc:
            failure = exc
    raise failure


def parameter_response(
    machine,
    key: str,
    lo: float,
    hi: float,
    unit: str,
    f_hz: float,
    H: int = 7,
    *,
    mode: str | None = None,
    n_time: int | None = None,
    max_points: int = 2000,
    step: float | None = None,
    nodes: int = 11,
    shooting: bool = True,
    h_check: int | None = None,
    progress: bool | None = None,
    branch_points: bool = False,
) -> ParameterResult:
    """Continue the periodic response at ``f_hz`` in the configuration value ``key`` from ``lo`` to ``hi`` (SI).

    ``h_check`` (default 2 H; 0 skips it): harmonics with which a few points
    are re-solved at their parameter value (``continuation.h_convergence``;
    warned above 1 %).  ``branch_points``: follow the branch crossing this one
    at each point flagged ``branch-point`` (e.g. the asymmetric solution after
    a symmetry-breaking point) within [lo, hi] (``crossing_branches``).

    Raises
    ------
    InputError
        Unknown key, a value the configuration refuses, or no harmonic-balance
        solution at the start.
    """
    from .model import build_model
    from .response import H_TOLERANCE, _scales, one_blas_thread

    if not (math.isfinite(f_hz) and f_hz > 0):
        raise InputError("frequency", f_hz, "a frequency > 0 Hz")
    h_check = 2 * H if h_check is None else h_check
    if h_check and h_check <= H:
        raise InputError("h_check", h_check, f"a number of harmonics > H = {H} (or 0 to skip the check)")
    field_ = "parameter"

    def text(p):
        return float(p) if unit == "SI" else f"{float(p)!r} {unit}"

    base = build_model(machine.derive({key: text(lo)}), mode=mode)
    fixed = {}
    settings = machine.extras.get("nonlinear")
    if settings is not None and settings.K_n == "from-k_b":
        # the exponent as settings.parse_contact_constant writes the unit (12 digits): with all 17 of 10/9 the
        # unit would be a different power of m and the value refused
        fixed["nonlinear.K_n"] = f"{base.contact.K_n!r} N/m^{base.contact.exponent:.12g}"

    def models(p):
        try:
            return build_model(machine.derive({key: text(p), **fixed}), mode=mode)
        except InputError as exc:
            raise InputError(field_, f"{key}={p:g} {unit}", f"a value the model accepts ({exc})") from None

    models(hi)
    t0 = time.perf_counter()
    prob = ParameterProblem(models, lo, hi, 2 * np.pi * f_hz, H, n_time, nodes)
    if prob.interpolation_error > 1e-6:
        warnings.warn(
            f"the model's dependence on {key} is interpolated with a relative error {prob.interpolation_error:.2g}",
            NumericalWarning,
            stacklevel=user_stacklevel(),
        )
    m0 = prob.model_at(lo)
    q0 = m0.static_equilibrium(m0.mode)
    Kt0 = m0.bearing(q0, mode=m0.mode)[1]
    w = prob.omega
    x_ref, f_ref = _scales(m0, prob.hb_at(lo), q0, Kt0, 0.5 * w, w, m0.mode)
    bar = Progress(None, "hbm", enabled=progress)

    @one_blas_thread
    def run():
        try:
            X0 = _start(prob, lo, m0, x_ref, f_ref)
        except NewtonFailure as exc:
            raise InputError("frequency", f_hz, f"a frequency where the harmonic balance converges ({exc})") from None
        with warnings.catch_warnings():  # its messages speak of Hz; the stop is reported below in the parameter
            warnings.filterwarnings(
                "ignore", message="harmonic-balance continuation stopped", category=NumericalWarning
            )
            return continue_branch(
                prob,
                X0,
                lo,
                hi,
                x_ref=x_ref,
                f_ref=f_ref,
                h_max=step,
                max_points=max_points,
                progress=PointProgress(bar, key),
            )

    branch, alias_checks = continued_with_aliasing_check(prob, run, n_time)
    t_cont = time.perf_counter() - t0
    P = len(branch.omega)
    mu, methods, stable, det, flags, points = branch_labels(prob, branch, shooting)
    A, mean = branch_amplitudes(prob, branch)
    reached = branch.stopped == "reached the end frequency"
    if reached:
        stopped = "reached the end value"
    elif "h_min" in branch.stopped:
        stopped = (
            f"step below h_min at {key} = {branch.omega[-1]:.6g} {unit}: the corrector fails even with the "
            "smallest step"
        )
    elif "turned back" in branch.stopped:
        stopped = "the branch turned back beyond the start value"
    else:
        stopped = branch.stopped
    cont = {
        "n_points": P,
        "stopped": stopped,
        "reached_end": reached,
        "steps_rejected": int(branch.steps_rejected),
        "x_ref_m": x_ref,
        "f_ref_n": f_ref,
        "interpolation_nodes": nodes,
        "interpolation_error": prob.interpolation_error,
        "model_arrays_depending_on_parameter": list(prob.varying),
        "seconds": {"continuation": t_cont, "total": time.perf_counter() - t0},
    }
    cont["aliasing"] = alias_checks
    cont["h_convergence"] = h_convergence_at_values(
        prob, branch, A, flags, h_check, x_ref, f_ref, mu=mu, shooting=shooting
    )
    hc = cont["h_convergence"]
    if hc.get("points_checked") and hc["max_relative_change"] > H_TOLERANCE:
        warnings.warn(
            f"harmonic balance not converged in H: the peak amplitudes change by "
            f"{100 * hc['max_relative_change']:.2g} % from H = {H} to {hc['H_check']}; raise the number of harmonics",
            NumericalWarning,
            stacklevel=user_stacklevel(),
        )
    if not hc.get("labels_agree", True):
        warnings.warn(
            f"harmonic balance not converged in H: stability labels differ from H = {H} to {hc['H_check']} at "
            f"{key} = " + ", ".join(f"{v:.6g}" for v in hc["label_differences_at_value"]) + f" {unit}; "
            "raise the number of harmonics",
            NumericalWarning,
            stacklevel=user_stacklevel(),
        )
    if not reached:
        warnings.warn(
            f"parameter continuation did not reach {key} = {hi:g} {unit}: {cont['stopped']}",
            NumericalWarning,
            stacklevel=user_stacklevel(),
        )
    crossing = []
    if branch_points:
        crossing = _crossing_branches(prob, branch, flags, key, unit, f_hz, H, m0, shooting, max_points, step, lo, hi)
    bar.done(f"{P} points")
    info = m0.describe()
    info["time_samples"] = prob.n_time
    return ParameterResult(
        key,
        unit,
        branch.omega.copy(),
        float(f_hz),
        branch.X,
        tuple(m0.dofs),
        H,
        m0.mode,
        A,
        mean,
        stable,
        mu,
        methods,
        flags,
        points,
        branch.tangent,
        det,
        cont,
        info,
        crossing,
    )


def _crossing_branches(prob, branch, flags, key, unit, f_hz, H, m0, shooting, max_points, step, lo, hi) -> list:
    """The branches crossing ``branch`` at its branch points (:func:`rbh.nonlinear.continuation.switch_branch`
    with p in place of omega), each as a :class:`ParameterResult` with its own labels."""
    from .continuation import switch_branch

    out = []
    for i, k in enumerate(flags):
        if k != "branch-point":
            continue
        try:
            with warnings.catch_warnings():
                warnings.filterwarnings(
                    "ignore", message="harmonic-balance continuation stopped", category=NumericalWarning
                )
                b = switch_branch(prob, branch, i, min(lo, hi), max(lo, hi), max_points=max_points, h_max=step)
        except NewtonFailure as exc:
            warnings.warn(
                f"no branch followed from the branch point at {key} = {branch.omega[i]:.6g} {unit}: {exc}",
                NumericalWarning,
                stacklevel=user_stacklevel(),
            )
            continue
        # two branch points joined by one crossing branch give it twice: keep it once
        if any(
            len(o.values) == len(b.omega)
            and np.allclose(o.values, b.omega, rtol=1e-6)
            and np.allclose(o.X, b.X, rtol=1e-6, atol=1e-9 * np.max(np.abs(b.X)))
            for o in out
        ):
            continue
        mu, methods, stable, det, fl, pts = branch_labels(prob, b, shooting)
        A, mean = branch_amplitudes(prob, b)
        cont = {
            "n_points": len(b.omega),
            "stopped": "left the parameter range" if b.stopped == "left the frequency range" else b.stopped,
            "born_at": float(branch.omega[i]),
            "steps_rejected": int(b.steps_rejected),
        }
        info = {"time_samples": prob.n_time}
        out.append(
            ParameterResult(
                key,
                unit,
                b.omega.copy(),
                float(f_hz),
                b.X,
                tuple(m0.dofs),
                H,
                m0.mode,
                A,
                mean,
                stable,
                mu,
                methods,
                fl,
                pts,
                b.tangent,
                det,
                cont,
                info,
            )
        )
    return out
