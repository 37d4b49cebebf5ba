"""Running-speed check: how close each excitation order sits to a natural frequency.

For a running speed Omega (rev/s) the excitation frequencies are the orders
n·Omega (1x unbalance, 2x misalignment, ...) and, for a rolling bearing with
known geometry, the bearing's kinematic frequencies: cage (FTF), ball pass
outer (BPFO) and inner (BPFI) race, for a rotating inner ring:

    FTF  = Omega/2 (1 - D cos(alpha)/d_m)
    BPFO = Z FTF,   BPFI = Z (Omega - FTF)

For each excitation frequency f_e and each damped mode (f_n, zeta) rbh
reports the separation margin SM = |f_n - f_e| / f_e, the mode's
amplification factor AF = 1/(2 zeta), and flags pairs closer than the
required margin (default 15 %, a common rule of thumb; standards such as
API 684 scale it with AF — set ``margin`` to the one you design to).  It
also gives the force transmitted to the foundation per unit force at the
shaft at each excitation frequency (below 1: the layer isolates).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..results import Result, finish_plot, plot_axes
from ..system import System
from .frf import frf
from .modal import modal

__all__ = ["SpeedResult", "SpeedCheck", "bearing_frequencies", "speed_check"]


def bearing_frequencies(bearing, speed_hz: float) -> dict:
    """Kinematic bearing frequencies (Hz) for a rotating inner ring, if the bearing has a geometry."""
    ratio = getattr(bearing, "cage_speed_ratio", None)
    Z = getattr(bearing, "Z", None)
    if ratio is None or Z is None:
        return {}
    ftf = ratio * speed_hz
    return {"FTF (cage)": ftf, "BPFO": Z * ftf, "BPFI": Z * (speed_hz - ftf)}


@dataclass(frozen=True)
class SpeedResult(Result):
    """Separation margins of the excitation frequencies from the natural frequencies."""

    speed_hz: float
    excitations: dict
    modes: list
    margin: float
    transmissibility: dict
    info: dict = field(default_factory=dict)

    def pairs(self) -> list[dict]:
        out = []
        for name, fe in self.excitations.items():
            for j, m in enumerate(self.modes, 1):
                sm = abs(m.f_n_hz - fe) / fe
                out.append(
                    {
                        "excitation": name,
                        "f_excitation_hz": fe,
                        "mode": j,
                        "f_n_hz": m.f_n_hz,
                        "zeta": m.zeta,
                        "amplification_factor": 1 / (2 * m.zeta) if m.zeta > 0 else None,
                        "separation_margin": sm,
                        "too_close": sm < self.margin,
                    }
                )
        return out

    @property
    def ok(self) -> bool:
        return not any(p["too_close"] for p in self.pairs())

    def to_dict(self) -> dict:
        return {
            "analysis": "speed check",
            "speed_hz": self.speed_hz,
            "speed_rpm": 60 * self.speed_hz,
            "required_margin": self.margin,
            "ok": self.ok,
            "excitations_hz": self.excitations,
            "pairs": self.pairs(),
            "transmissibility": {k: {"f_hz": f, "magnitude": t} for k, (f, t) in self.transmissibility.items()},
            "model": self.info,
        }

    def csv_rows(self):
        pairs = self.pairs()
        header = [
            "excitation",
            "f_excitation_hz",
            "mode",
            "f_n_hz",
            "zeta",
            "amplification_factor",
            "separation_margin",
            "too_close",
        ]
        return header, [[p[h] for h in header] for p in pairs]

    def summary(self) -> str:
        lines = [
            f"running speed {self.speed_hz:.4g} Hz ({60 * self.speed_hz:.5g} rpm); required separation "
            f"margin {100 * self.margin:.3g} %",
            f"{'excitation':<12} {'f [Hz]':>9} {'nearest mode f_n [Hz]':>22} {'margin [%]':>11} {'AF':>7}  "
            f"{'|T| [N/N]':>9}",
        ]
        pairs = self.pairs()
        if not self.modes:
            lines.append("no oscillatory mode: nothing to resonate with")
        for name, fe in self.excitations.items():
            t = self.transmissibility[name][1]
            own = [p for p in pairs if p["excitation"] == name]
            if not own:
                lines.append(f"{name:<12} {fe:>9.4f} {'-':>22} {'-':>11} {'-':>7}  {t:>9.3g}")
                continue
            near = min(own, key=lambda p: p["separation_margin"])
            flag = "  TOO CLOSE" if near["too_close"] else ""
            af = near["amplification_factor"]
            af_text = "inf" if af is None else f"{af:.3g}"
            lines.append(
                f"{name:<12} {fe:>9.4f} {near['f_n_hz']:>22.4f} {100 * near['separation_margin']:>11.1f} "
                f"{af_text:>7}  {t:>9.3g}{flag}"
            )
        lines.append(
            "AF: amplification factor 1/(2 zeta) of the nearest mode; |T|: force transmissibility "
            "|F_foundation / F_shaft| at the excitation; margin: |f_n - f| / f (f: the excitation)"
        )
        if any(name in self.excitations for name in ("FTF (cage)", "BPFO", "BPFI")):
            lines.append(
                "FTF: cage (fundamental train) frequency; BPFO / BPFI: ball-pass frequency of the outer / inner race"
            )
        lines.append(
            "verdict: "
            + (
                "every excitation clears every mode by the margin"
                if self.ok
                else "at least one excitation is too close to a natural frequency"
            )
        )
        return "\n".join(lines)

    def plot(self, path=None, ax=None):
        """Interference diagram: natural frequencies against the excitation lines, over speed."""
        given = ax
        fig, ax = plot_axes(given, (), lambda f: f.subplots(), figsize=(7, 4.5))
        s = np.linspace(0, 1.5 * self.speed_hz, 200)
        for name, fe in self.excitations.items():
            ax.plot(60 * s, fe / self.speed_hz * s, label=name)
        for m in self.modes:
            ax.axhline(m.f_n_hz, color="k", lw=0.8, alpha=0.6)
            # the excitations f too close to this mode, |f_n - f| < margin f (the margin is relative to f)
            ax.axhspan(m.f_n_hz / (1 + self.margin), m.f_n_hz / (1 - self.margin), color="r", alpha=0.08)
        ax.axvline(60 * self.speed_hz, color="gray", ls="--", label="running speed")
        ax.set_xlabel("shaft speed [rpm]")
        ax.set_ylabel("frequency [Hz]")
        ax.set_title("interference diagram: modes (black, ± margin shaded) and excitations")
        ax.legend(fontsize=8)
        return finish_plot(fig, path, given, ax)


#: the former name (kept as an alias)
SpeedCheck = SpeedResult


def speed_check(
    system: System, speed_hz: float, orders=(1, 2), margin: float = 0.15, bearing=None, force_dof: str = "y_i"
) -> SpeedCheck:
    """Separation margins of ``orders``·speed (and bearing frequencies) from the damped modes.

    Parameters
    ----------
    speed_hz : float
        Running speed in rev/s (Hz).
    orders : sequence of float
        Multiples of the running speed to check (1 = unbalance).
    margin : float
        Required separation margin as a fraction (0.15 = 15 %).
    bearing : object, optional
        A bearing with ``Z`` and ``cage_speed_ratio`` (``[bearing] model = "hertz"``)
        adds its kinematic frequencies.
    force_dof : str
        DOF of the exciting force for the transmissibility; the command line
        passes the shaft DOF along the static load Q (y_i for the default
        load), where unbalance and load-zone forces act most.
    """
    if not (math.isfinite(speed_hz) and speed_hz > 0):
        raise InputError("speed_hz", speed_hz, "a running speed > 0 (e.g. '1500 rpm')")
    if not (0 < margin < 1):
        raise InputError("margin", margin, "a separation margin between 0 and 100 %")
    orders = list(orders)
    if not orders or any(not (math.isfinite(o) and o > 0) for o in orders):
        raise InputError("orders", orders, "positive multiples of the running speed, e.g. 1,2")
    excitations = {f"{o:g}x": o * speed_hz for o in orders}
    if bearing is not None:
        excitations.update(bearing_frequencies(bearing, speed_hz))
    modes = modal(system).modes
    # one mode per frequency: the x and y modes of an isotropic assembly coincide
    distinct = []
    for m in modes:
        if not any(abs(m.f_n_hz - d.f_n_hz) <= 1e-9 * m.f_n_hz for d in distinct):
            distinct.append(m)
    names = list(excitations)
    f = np.array([excitations[n] for n in names])
    direction = force_dof.split("_", 1)[0]
    T = frf(system, force_dof, direction, np.sort(f), kind="transmissibility")
    order = np.argsort(f)
    tr = {}
    for k, j in enumerate(order):
        tr[names[j]] = (float(f[j]), float(abs(T.H[k, 0, 0])))
    return SpeedCheck(float(speed_hz), excitations, distinct, float(margin), tr, dict(system.info))
