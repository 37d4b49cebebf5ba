"""Results of the modal analysis: damped and undamped modes and growing roots.

See :mod:`rbh.analysis.modal` for how they are computed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..results import Result, finish_plot, plot_axes

__all__ = ["Mode", "ModalResult", "UndampedMode", "Unstable"]


@dataclass(frozen=True)
class Mode:
    """One mode: frequencies in Hz, damping ratio, complex shape by DOF name."""

    f_n_hz: float
    f_d_hz: float
    zeta: float
    shape: dict
    eigenvalue: complex
    iterations: int = 0

    def to_dict(self) -> dict:
        return {
            "f_n_hz": self.f_n_hz,
            "f_d_hz": self.f_d_hz,
            "zeta": self.zeta,
            "eigenvalue_rad_s": self.eigenvalue,
            "iterations": self.iterations,
            "shape": {d: {"re": v.real, "im": v.imag, "abs": abs(v)} for d, v in self.shape.items()},
        }


@dataclass(frozen=True)
class UndampedMode:
    """An undamped mode: f in Hz and a real shape scaled to phi^T M phi = 1 (1/sqrt(kg))."""

    f_hz: float
    shape: dict

    def to_dict(self) -> dict:
        return {"f_hz": self.f_hz, "shape": self.shape}


@dataclass(frozen=True)
class Unstable:
    """A growing root: x(t) ~ exp(lambda t) with Re(lambda) > 0.

    Attributes
    ----------
    kind : str
        ``"divergence"`` (real lambda: a static instability, negative
        stiffness) or ``"flutter"`` (a growing oscillation).
    eigenvalue : complex
        The growing root lambda in rad/s (Im >= 0).
    problem : str
        ``"damped"`` (state space) or ``"undamped"`` (K phi = omega^2 M phi).
    omega_squared : complex or None
        For the undamped problem, the eigenvalue omega^2 in rad^2/s^2
        (lambda = i sqrt(omega^2)).
    shape : dict
        Displacement shape by DOF name (largest component 1).
    """

    kind: str
    eigenvalue: complex
    problem: str
    omega_squared: complex | None = None
    shape: dict = field(default_factory=dict)

    @property
    def growth_rate(self) -> float:
        """Re(lambda) in 1/s (> 0)."""
        return float(self.eigenvalue.real)

    @property
    def f_hz(self) -> float:
        """Oscillation frequency Im(lambda) / 2 pi in Hz (0 for a divergence)."""
        return float(abs(self.eigenvalue.imag) / (2 * np.pi))

    def to_dict(self) -> dict:
        out = {
            "kind": self.kind,
            "problem": self.problem,
            "growth_rate_1_per_s": self.growth_rate,
            "f_hz": self.f_hz,
            "eigenvalue_rad_s": self.eigenvalue,
            "shape": {d: {"re": v.real, "im": v.imag, "abs": abs(v)} for d, v in self.shape.items()},
        }
        if self.omega_squared is not None:
            out["omega_squared_rad2_s2"] = self.omega_squared
        return out

    def describe(self) -> str:
        what = f"{self.kind}, growth rate {self.growth_rate:.4g} 1/s"
        if self.kind == "flutter":
            what += f" at {self.f_hz:.4f} Hz"
        if self.omega_squared is not None:
            w2 = self.omega_squared
            what += (
                f" (omega^2 = {w2.real:.4g} rad^2/s^2)"
                if w2.imag == 0
                else f" (omega^2 = {w2.real:.4g}{w2.imag:+.4g}i rad^2/s^2)"
            )
        return what


@dataclass(frozen=True)
class ModalResult(Result):
    """Damped modes (sorted by f_n), undamped modes (sorted by f), overdamped and growing roots.

    Attributes
    ----------
    modes : list of Mode
        Oscillatory damped modes (a flutter mode, zeta < 0, included).
    undamped : list of UndampedMode
        Undamped modes with omega^2 >= 0.
    overdamped_rates : list of float
        Decay rates -lambda > 0 (1/s) of the real, decaying roots.
    method : str
        How the modes were computed.
    info : dict
        Provenance of the model.
    unstable : list of Unstable
        Growing roots of the damped (state-space) problem; empty when stable.
    undamped_unstable : list of Unstable
        omega^2 < 0 or complex of the undamped problem.
    dofs : tuple of str
        DOF names of the shapes.
    circulatory : bool
        True when K is not symmetric (non-conservative bearing cross terms).
    notes : list of str
        Remarks on the solution (defective roots, modes lost to overdamping...).
    """

    modes: list
    undamped: list
    overdamped_rates: list = field(default_factory=list)
    method: str = "state space"
    info: dict = field(default_factory=dict)
    unstable: list = field(default_factory=list)
    undamped_unstable: list = field(default_factory=list)
    dofs: tuple = ()
    circulatory: bool = False
    notes: list = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.modes)

    def __getitem__(self, j) -> Mode:
        return self.modes[j]

    @property
    def stable(self) -> bool:
        """True when no root of the damped problem grows."""
        return not self.unstable

    @property
    def f_n_hz(self) -> np.ndarray:
        return np.array([m.f_n_hz for m in self.modes])

    @property
    def f_d_hz(self) -> np.ndarray:
        return np.array([m.f_d_hz for m in self.modes])

    @property
    def zeta(self) -> np.ndarray:
        return np.array([m.zeta for m in self.modes])

    def _dofs(self) -> list:
        if self.dofs:
            return list(self.dofs)
        return list(self.modes[0].shape) if self.modes else []

    def to_dict(self) -> dict:
        return {
            "analysis": "modal",
            "method": self.method,
            "stable": self.stable,
            "circulatory": self.circulatory,
            "modes": [m.to_dict() for m in self.modes],
            "undamped": [m.to_dict() for m in self.undamped],
            "overdamped_decay_rates_1_per_s": self.overdamped_rates,
            "unstable": [u.to_dict() for u in self.unstable],
            "undamped_unstable": [u.to_dict() for u in self.undamped_unstable],
            "notes": list(self.notes),
            "model": self.info,
        }

    def csv_rows(self):
        dofs = self._dofs()
        header = ["mode", "f_n_hz", "f_d_hz", "zeta"] + [f"|{d}|" for d in dofs] + [f"phase_{d}_deg" for d in dofs]
        rows = []
        for j, m in enumerate(self.modes, 1):
            rows.append(
                [j, m.f_n_hz, m.f_d_hz, m.zeta]
                + [abs(m.shape.get(d, 0j)) for d in dofs]
                + [float(np.degrees(np.angle(m.shape.get(d, 0j)))) for d in dofs]
            )
        return header, rows

    def summary(self) -> str:
        dofs = self._dofs()
        head = f"{'mode':>4} {'f_n [Hz]':>10} {'f_d [Hz]':>10} {'zeta [-]':>10} {'dir':>3}  " + "  ".join(
            d.rjust(11) for d in dofs
        )
        lines = [f"modes ({self.method})", head]
        for j, m in enumerate(self.modes, 1):
            lines.append(
                f"{j:>4} {m.f_n_hz:>10.4f} {m.f_d_hz:>10.4f} {m.zeta:>10.5f} {direction(m.shape):>3}  "
                + "  ".join(shape_text(m.shape.get(d, 0j)).rjust(11) for d in dofs)
            )
        if self.modes:
            lines.append(
                "shapes: displacement relative to the largest DOF (+1); a minus sign is opposite phase, "
                "a∠p° a phase p off 0/180° (damped modes); dir: the direction the mode moves in (x, y, "
                "or xy when neither has 99 % of it)"
            )
        if not self.modes:
            lines.append("   (no oscillatory modes)")
        lines.append(
            "undamped: " + (", ".join(f"{u.f_hz:.4f}" for u in self.undamped) + " Hz" if self.undamped else "none")
        )
        if self.overdamped_rates:
            lines.append(
                "overdamped (non-oscillatory) roots: " + ", ".join(f"{r:.4g}" for r in self.overdamped_rates) + " 1/s"
            )
        if self.unstable:
            lines.append("UNSTABLE: " + "; ".join(u.describe() for u in self.unstable))
        if self.undamped_unstable:
            lines.append("undamped problem unstable: " + "; ".join(u.describe() for u in self.undamped_unstable))
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    def plot(self, path=None, ax=None):
        """Bar chart of the mode shape magnitudes (a text panel when there are no oscillatory modes).

        ``ax``: one axes per mode (or one axes when there is no oscillatory mode) to draw into.
        """
        given = ax
        if not self.modes:
            fig, ax = plot_axes(given, (), lambda f: f.subplots(), figsize=(7, 3))
            axes = ax
            ax.set_axis_off()
            text = ["no oscillatory modes"]
            if self.overdamped_rates:
                text.append("overdamped roots: " + ", ".join(f"{r:.4g}" for r in self.overdamped_rates) + " 1/s")
            if self.unstable:
                text.append("UNSTABLE: " + "; ".join(u.describe() for u in self.unstable))
            ax.text(0.5, 0.5, "\n".join(text), ha="center", va="center", wrap=True, fontsize=9, transform=ax.transAxes)
        else:
            n = len(self.modes)
            fig, axes = plot_axes(
                given, (n,), lambda f: f.subplots(n, 1, squeeze=False)[:, 0], figsize=(7, 3 + 0.6 * n)
            )
            for ax, m in zip(axes, self.modes, strict=True):
                dofs = list(m.shape)
                # signed: the largest DOF is +1 and real, so Re gives the in/opposite-phase sign
                values = [m.shape[d].real for d in dofs]
                ax.bar(dofs, values, color=["C0" if v >= 0 else "C3" for v in values])
                ax.axhline(0.0, color="k", lw=0.6)
                ax.set_ylim(-1.1, 1.1)
                ax.set_ylabel("Re shape [-]")
                ax.set_title(f"f_n = {m.f_n_hz:.2f} Hz, zeta = {m.zeta:.4f}", fontsize=9)
        return finish_plot(fig, path, given, axes)


#: Phases within this many degrees of 0 or 180 are printed as a sign; others as a magnitude and angle.
PHASE_AS_SIGN_DEG = 10.0


def shape_text(v: complex) -> str:
    """A mode-shape component relative to the largest one: ``+0.7651``, ``-0.7651`` or ``0.7651∠37°``."""
    mag = abs(v)
    if mag < 5e-5:
        return "0"
    phase = float(np.degrees(np.angle(v)))
    if abs(phase) <= PHASE_AS_SIGN_DEG:
        return f"+{mag:.4f}"
    if abs(phase) >= 180.0 - PHASE_AS_SIGN_DEG:
        return f"-{mag:.4f}"
    return f"{mag:.4f}∠{phase:.0f}°"


def direction(shape: dict) -> str:
    """``"x"`` or ``"y"`` when DOFs of that direction carry >= 99 % of the squared shape, else ``"xy"``."""
    total = sum(abs(v) ** 2 for v in shape.values())
    if total == 0:
        return "-"
    share_x = sum(abs(v) ** 2 for d, v in shape.items() if d.startswith("x")) / total
    return "x" if share_x >= 0.99 else "y" if share_x <= 0.01 else "xy"
