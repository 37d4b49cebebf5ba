"""Frequency response functions: receptance, mobility, accelerance, transmissibility.

The receptance H(omega) = D(omega)^-1 with the dynamic stiffness
D = K(omega) + i omega C(omega) - omega^2 M (the paper's harmonic balance of
the linear eqs. 5 is exactly this: one complex solve per frequency).  It is
evaluated by :func:`rbh.analysis.receptance.receptance`, which picks once per
system, vectorised over frequency:

* constant coefficients whose requested DOFs lie in groups of one or two
  DOFs (a direction of the paper model): adj D / det D in closed form
  (:mod:`rbh.analysis.block_receptance`), checked at two frequencies;
* other constant coefficients (groups of more DOFs, e.g. x and y coupled): the modal expansion
  of the state-space form, H_kj(omega) = sum_r R_kjr / (i omega - lambda_r)
  (:mod:`rbh.analysis.modal_expansion`), self-checked against a direct solve
  at three frequencies, with a fall-back to the direct solve;
* frequency-dependent coefficients: the direct solve per direction, in closed
  form for two nodes (:mod:`rbh.analysis.direct_frf`).

Mobility is i omega H, accelerance -omega^2 H, and transmissibility the force
on the foundation per unit input force, sum over ground links of
(K_l + i omega C_l) H.  This module holds the entry points and the result
objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import InputError
from ..frfdata import KINDS, FRFData, FRFSet
from ..results import Result, finish_plot, plot_axes
from ..system import System, dof_names
from .direct_frf import direct as _direct  # noqa: F401 - re-exported (tests solve directly through it)
from .direct_frf import direction_entries
from .modal_expansion import SELF_CHECK_RTOL as _SELF_CHECK_RTOL  # noqa: F401 - kept for importers
from .modal_expansion import ModalExpansion as _ModalExpansion  # noqa: F401 - the block size lives there
from .receptance import receptance, receptance_idx as _receptance_idx
from .undamped import is_undamped, participates, resonance_frequencies

__all__ = ["FRFResult", "Peak", "KINDS", "ResponseResult", "frf", "frequency_grid", "harmonic_response", "receptance"]

# KINDS (kind -> unit of the FRF) lives in rbh.frfdata, re-exported here.


def frequency_grid(fmin: float, fmax: float, df: float, field_prefix: str = "frf.") -> np.ndarray:
    """Frequencies fmin, fmin + df, ..., fmax (Hz), fmax included."""
    for name, v in (("fmin", fmin), ("fmax", fmax), ("df", df)):
        if not np.isfinite(v):
            raise InputError(f"{field_prefix}{name}", v, "a finite frequency in Hz")
    if fmin < 0:
        raise InputError(f"{field_prefix}fmin", fmin, "a frequency >= 0 Hz")
    if not fmax > fmin:
        raise InputError(f"{field_prefix}fmax", fmax, f"a frequency > fmin ({fmin} Hz)")
    if not df > 0:
        raise InputError(f"{field_prefix}df", df, "a frequency step > 0 Hz")
    from ..checks import MAX_RATE2

    if (2 * np.pi * fmax) ** 2 > MAX_RATE2:  # omega^2 M would overflow: not a resonance, a range error
        raise InputError(
            f"{field_prefix}fmax",
            fmax,
            f"a frequency below {np.sqrt(MAX_RATE2) / (2 * np.pi):.1e} Hz "
            "(omega^2 M overflows floating point beyond it)",
        )
    npts = int(np.floor((fmax - fmin) / df + 1e-9)) + 1
    if npts > 2_000_000:  # memory: a frequency-dependent model holds (n_f, n, n) complex arrays
        raise InputError(f"{field_prefix}df", df, f"a step giving at most 2e6 points (gives {npts})")
    f = fmin + df * np.arange(npts)
    # fmin + k df rounded to the decimals of fmin and df: 0.3, not 0.30000000000000004 (the double nearest
    # the decimal grid the user wrote; the change is below one unit in the last place)
    decimals = max(_decimals(fmin), _decimals(df))
    if decimals is not None and decimals <= 12 and (fmax + df) * 10.0**decimals < 2.0**52:
        f = np.round(f, decimals)
    if f[-1] < fmax - 1e-9 * df:
        f = np.append(f, fmax)
    return f


def _decimals(x: float) -> int | None:
    """Decimal places of the shortest repr of ``x`` (0.1 -> 1, 2.5e-3 -> 4, 200.0 -> 0); None if not finite."""
    import decimal

    exponent = decimal.Decimal(repr(float(x))).normalize().as_tuple().exponent
    return None if not isinstance(exponent, int) else max(0, -exponent)


def _as_list(names) -> list[str]:
    return [names] if isinstance(names, str) else list(names)


@dataclass(frozen=True)
class Peak:
    """A resonance peak of |H|, refined below the grid step.

    ``unbounded``: an undamped resonance, f_hz exact from the eigenvalues and
    the amplitude infinite (``None`` in :meth:`to_dict`).
    """

    f_hz: float
    amplitude: float
    unit: str
    output: str
    input: str
    unbounded: bool = False

    def to_dict(self) -> dict:
        return {
            "f_hz": self.f_hz,
            "amplitude": None if self.unbounded else self.amplitude,
            "unit": self.unit,
            "output": self.output,
            "input": self.input,
            "unbounded": self.unbounded,
        }


@dataclass(frozen=True)
class FRFResult(Result, FRFSet):
    """An FRF over a frequency grid, indexed by (output, input) DOF names.

    Attributes
    ----------
    f_hz : ndarray (nf,)
    H : ndarray (nf, nout, nin), complex, in :attr:`unit`
    outputs, inputs : list of str
    kind : str
        One of :data:`KINDS`.
    resonances_hz : tuple of float
        Undamped natural frequencies inside the grid of an undamped system
        (unbounded peaks); empty when there is damping.
    """

    f_hz: np.ndarray
    H: np.ndarray
    outputs: list
    inputs: list
    kind: str
    evaluate: Callable = field(repr=False)
    info: dict = field(default_factory=dict)
    resonances_hz: tuple = ()

    @property
    def unit(self) -> str:
        return KINDS[self.kind]

    def pairs(self) -> list[FRFData]:
        """The FRF of every (output, input) pair as :class:`rbh.frfdata.FRFData` (source ``model``)."""
        return [
            FRFData(self.f_hz, self.H[:, oi, ii], self.kind, o, i, response_label=o, reference_label=i, source="model")
            for oi, o in enumerate(self.outputs)
            for ii, i in enumerate(self.inputs)
        ]

    def __getitem__(self, key) -> np.ndarray:
        """``result["y_o", "y_i"]`` -> complex array over f_hz."""
        out, inp = key
        return self.H[:, self.outputs.index(out), self.inputs.index(inp)]

    def peaks(self, output: str | None = None, input: str | None = None) -> list[Peak]:
        """Local maxima of |H| on the grid, each refined by a bounded scalar search on the model.

        An undamped system's resonances (:attr:`resonances_hz`) are unbounded
        peaks at their exact frequencies (in each FRF whose output and input
        the mode moves); a grid maximum next to one is not a peak.
        """
        out_names = [output] if output else self.outputs
        in_names = [input] if input else self.inputs
        found = []
        f_top = float(self.f_hz[-1]) or 1.0
        for o in out_names:
            for i in in_names:
                oi, ii = self.outputs.index(o), self.inputs.index(i)
                poles = [f for f in self.resonances_hz if participates(self.evaluate, f, oi, ii, f_top)]
                found += [Peak(f, float("inf"), self.unit, o, i, unbounded=True) for f in poles]
                mag = np.abs(self.H[:, oi, ii])
                for k in np.flatnonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] >= mag[2:])) + 1:
                    lo, hi = self.f_hz[k - 1], self.f_hz[k + 1]
                    if any(lo <= f <= hi for f in poles):
                        continue  # the grid's view of an unbounded peak

                    def neg(f, oi=oi, ii=ii):
                        return -abs(self.evaluate(np.array([f]))[0, oi, ii])

                    from scipy.optimize import minimize_scalar

                    res = minimize_scalar(
                        neg, bounds=(lo, hi), method="bounded", options={"xatol": 1e-9 * max(hi, 1e-6)}
                    )
                    f_best, a_best = (res.x, -res.fun) if -res.fun >= mag[k] else (self.f_hz[k], mag[k])
                    found.append(Peak(float(f_best), float(a_best), self.unit, o, i))
        return sorted(found, key=lambda p: (p.output, p.input, p.f_hz))

    def to_dict(self) -> dict:
        return {
            "analysis": "frf",
            "kind": self.kind,
            "unit": self.unit,
            "inputs": self.inputs,
            "outputs": self.outputs,
            "fmin_hz": float(self.f_hz[0]),
            "fmax_hz": float(self.f_hz[-1]),
            "n_points": int(self.f_hz.size),
            "peaks": [p.to_dict() for p in self.peaks()],
            "model": self.info,
        }

    def csv_rows(self):
        header = ["f_hz"]
        cols = []
        for oi, o in enumerate(self.outputs):
            for ii, i in enumerate(self.inputs):
                h = self.H[:, oi, ii]
                tag = f"{o}/{i}"
                header += [
                    f"re({tag}) [{self.unit}]",
                    f"im({tag}) [{self.unit}]",
                    f"|{tag}| [{self.unit}]",
                    f"phase({tag}) [deg]",
                ]
                cols += [h.real, h.imag, np.abs(h), np.degrees(np.angle(h))]
        data = np.column_stack([self.f_hz] + cols)
        return header, data.tolist()

    def summary(self) -> str:
        lines = [
            f"{self.kind} [{self.unit}], {self.f_hz[0]:g}-{self.f_hz[-1]:g} Hz, {self.f_hz.size} points",
            f"{'output':<8} {'input':<8} {'peak f [Hz]':>12} {'|H| [' + self.unit + ']':>20}",
        ]
        for p in self.peaks():
            amp = f"{'unbounded':>20}" if p.unbounded else f"{p.amplitude:>20.6e}"
            lines.append(f"{p.output:<8} {p.input:<8} {p.f_hz:>12.4f} {amp}")
        if self.resonances_hz:
            lines.append(
                "undamped model: the FRF is real and each resonance is an unbounded peak "
                "(frequency from the eigenvalues); add damping for finite amplitudes"
            )
        return "\n".join(lines)

    def plot(self, path=None, title: str | None = None, phase: bool = True, ax=None):
        """Log magnitude (and phase) against frequency, peaks marked."""
        given = ax
        fig, axes = plot_axes(
            given,
            (2 if phase else 1,),
            lambda f: f.subplots(2 if phase else 1, 1, sharex=True, squeeze=False)[:, 0],
            figsize=(8, 6 if phase else 4),
        )
        peaks = self.peaks()
        for oi, o in enumerate(self.outputs):
            for ii, i in enumerate(self.inputs):
                h = self.H[:, oi, ii]
                label = f"{o} / {i}"
                (line,) = axes[0].semilogy(self.f_hz, np.abs(h), label=label)
                for p in (p for p in peaks if p.output == o and p.input == i):
                    if p.unbounded:
                        axes[0].axvline(p.f_hz, color=line.get_color(), ls="--", lw=0.8)
                        axes[0].annotate(
                            f"{p.f_hz:.1f} Hz (unbounded)",
                            (p.f_hz, np.max(np.abs(h))),
                            textcoords="offset points",
                            xytext=(4, -10),
                            fontsize=8,
                        )
                        continue
                    axes[0].plot(p.f_hz, p.amplitude, "o", color=line.get_color())
                    axes[0].annotate(
                        f"{p.f_hz:.1f} Hz", (p.f_hz, p.amplitude), textcoords="offset points", xytext=(4, 4), fontsize=8
                    )
                if phase:
                    axes[1].plot(self.f_hz, np.degrees(np.angle(h)), color=line.get_color())
        axes[0].set_ylabel(f"|{self.kind}| [{self.unit}]")
        axes[0].grid(True, which="both", alpha=0.3)
        axes[0].legend(title="output / input")
        if phase:
            axes[1].set_ylabel("phase [deg]")
            axes[1].grid(True, alpha=0.3)
        axes[-1].set_xlabel("frequency [Hz]")
        axes[0].set_title(title or f"{self.kind} of {', '.join(self.outputs)} to force at {', '.join(self.inputs)}")
        return finish_plot(fig, path, given, axes)


def _transmissibility(system: System, omega, in_idx, out_dirs) -> np.ndarray:
    """Force on the foundation (direction per output) per unit input force: (nf, nout, nin)."""
    ground = system.ground_links()
    if not ground:
        raise InputError("kind", "transmissibility", "a system with a link to the foundation")
    nodes = sorted({node for _, node in ground})
    dof_idx = [system.dofs.index(d) for node in nodes for d in dof_names(node)]
    Hn = _receptance_idx(system, omega, in_idx, dof_idx)  # (nf, 2*nnodes, nin)
    F = np.zeros((omega.size, 2, len(in_idx)), dtype=complex)
    # a frequency-dependent model's ground-link values z = k + i omega c per direction, already evaluated
    # for the receptance on a grid it keeps (the layer law is not evaluated twice)
    kept = None if system.is_constant else direction_entries(system, omega, evaluate=False)
    for link, node in ground:
        k = nodes.index(node)
        if kept is not None and id(link) in kept[1][0]:
            for axis in (0, 1):
                F[:, axis, :] += np.reshape(kept[1][axis][id(link)], (-1, 1)) * Hn[:, 2 * k + axis, :]
            continue
        Z = link.stiffness(omega) + 1j * omega[:, None, None] * link.damping(omega)
        F += Z @ Hn[:, 2 * k : 2 * k + 2, :]
    return F[:, out_dirs, :]


@dataclass(frozen=True)
class FRFModel:
    """The model behind an :class:`FRFResult`: ``model(f_hz) -> H (nf, nout, nin)`` at any frequencies.

    A plain object (not a closure), so that the result pickles and travels.
    ``outputs`` are DOF indices, or directions 0/1 of the foundation force
    for ``kind="transmissibility"``.
    """

    system: System
    kind: str
    inputs: tuple
    outputs: tuple

    def __call__(self, f):
        omega = 2 * np.pi * np.asarray(f, dtype=float)
        if self.kind == "transmissibility":
            return _transmissibility(self.system, omega, list(self.inputs), list(self.outputs))
        power = {"receptance": 0, "mobility": 1, "accelerance": 2}[self.kind]
        H = _receptance_idx(self.system, omega, list(self.inputs), list(self.outputs))
        return H * ((1j * omega) ** power)[:, None, None] if power else H


def frf(system: System, inputs, outputs, f_hz=None, kind: str = "receptance") -> FRFResult:
    """FRF between named input and output DOFs.

    Parameters
    ----------
    system : System
    inputs, outputs : str or sequence of str
        DOF names.  For ``kind="transmissibility"`` an output names the
        direction of the foundation force by any DOF of that direction
        (``x_o`` -> F_x) or by ``"x"``/``"y"``.
    f_hz : array_like, optional
        Frequencies in Hz (default 0-200 Hz step 0.1 Hz, as the paper).
    kind : str
        One of :data:`KINDS`.

    Returns
    -------
    FRFResult
    """
    if kind not in KINDS:
        raise InputError("kind", kind, "one of " + ", ".join(KINDS))
    f_hz = frequency_grid(0.0, 200.0, 0.1) if f_hz is None else np.atleast_1d(np.asarray(f_hz, dtype=float))
    if f_hz.size == 0 or not np.all(np.isfinite(f_hz)) or np.any(f_hz < 0):
        raise InputError("f_hz", "frequencies", "finite frequencies >= 0 Hz")
    inputs, outputs = _as_list(inputs), _as_list(outputs)
    in_idx = [system.index(d, "input") for d in inputs]
    if kind == "transmissibility":
        dirs = []
        for o in outputs:
            d = o.split("_", 1)[0]
            if d not in ("x", "y") or (o not in ("x", "y") and o not in system.all_dofs):
                raise InputError("output", o, "a direction 'x' or 'y', or a DOF name giving it")
            dirs.append(0 if d == "x" else 1)

        evaluate = FRFModel(system, kind, tuple(in_idx), tuple(dirs))
    else:
        evaluate = FRFModel(system, kind, tuple(in_idx), tuple(system.index(d, "output") for d in outputs))
    H = evaluate(f_hz)
    if not np.all(np.isfinite(H)):
        bad = f_hz[~np.all(np.isfinite(H), axis=(1, 2))]
        raise InputError(
            "f_hz",
            float(bad[0]),
            "frequencies away from an undamped resonance (the response there is unbounded: add damping)",
        )
    poles = tuple(resonance_frequencies(system, float(f_hz.min()), float(f_hz.max()))) if is_undamped(system) else ()
    return FRFResult(f_hz, H, outputs, inputs, kind, evaluate, dict(system.info), poles)


@dataclass(frozen=True)
class ResponseResult(Result):
    """Steady-state complex displacement amplitudes (m) of every DOF under harmonic forces."""

    f_hz: np.ndarray
    X: dict
    forces: dict
    info: dict = field(default_factory=dict)

    def __getitem__(self, dof: str) -> np.ndarray:
        return self.X[dof]

    def maxima(self) -> dict:
        """Largest amplitude of each DOF over the grid: {dof: (f_hz, amplitude_m)}."""
        out = {}
        for d, x in self.X.items():
            k = int(np.argmax(np.abs(x)))
            out[d] = (float(self.f_hz[k]), float(abs(x[k])))
        return out

    def to_dict(self) -> dict:
        return {
            "analysis": "harmonic response",
            "unit": "m",
            "forces_n": {
                d: {"amplitude": abs(v), "phase_deg": float(np.degrees(np.angle(v)))} for d, v in self.forces.items()
            },
            "maxima": {d: {"f_hz": f, "amplitude_m": a} for d, (f, a) in self.maxima().items()},
            "model": self.info,
        }

    def csv_rows(self):
        header = ["f_hz"] + [c for d in self.X for c in (f"|{d}| [m]", f"phase({d}) [deg]")]
        cols = [self.f_hz]
        for x in self.X.values():
            cols += [np.abs(x), np.degrees(np.angle(x))]
        return header, np.column_stack(cols).tolist()

    def summary(self) -> str:
        lines = [
            "steady-state response to " + ", ".join(f"{abs(v):g} N at {d}" for d, v in self.forces.items()),
            f"{'dof':<6} {'max amplitude [m]':>18} {'at f [Hz]':>10}",
        ]
        for d, (f, a) in self.maxima().items():
            lines.append(f"{d:<6} {a:>18.6e} {f:>10.3f}")
        return "\n".join(lines)

    def plot(self, path=None, ax=None):
        given = ax
        fig, ax = plot_axes(given, (), lambda f: f.subplots(), figsize=(8, 4.5))
        for d, x in self.X.items():
            if np.any(x != 0):
                ax.semilogy(self.f_hz, np.abs(x), label=d)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("displacement amplitude [m]")
        ax.set_title("steady-state response to " + ", ".join(f"{abs(v):g} N at {d}" for d, v in self.forces.items()))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(title="DOF")
        return finish_plot(fig, path, given, ax)


def harmonic_response(system: System, forces: dict, f_hz) -> ResponseResult:
    """Steady-state complex amplitudes (m) of every DOF under harmonic forces.

    Parameters
    ----------
    forces : dict
        DOF name -> complex force amplitude in N (phase as its argument), all
        at the same frequency.
    f_hz : array_like
        Excitation frequencies in Hz.
    """
    f_hz = np.atleast_1d(np.asarray(f_hz, dtype=float))
    if not forces:
        raise InputError("forcing", [], "at least one harmonic force ([[forcing]] dof, amplitude, phase)")
    names = list(forces)
    H = receptance(system, 2 * np.pi * f_hz, names, list(system.dofs))
    F = np.array([forces[d] for d in names], dtype=complex)
    X = H @ F
    out = {d: np.zeros(f_hz.size, dtype=complex) for d in system.all_dofs}
    for k, d in enumerate(system.dofs):
        out[d] = X[:, k]
    return ResponseResult(f_hz, out, {d: complex(v) for d, v in forces.items()}, dict(system.info))
