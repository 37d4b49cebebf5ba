"""Synchronous unbalance response over speed: orbits, transmitted forces, critical speeds.

A residual unbalance U = m e (kg m) on the node ``i`` rotating at Omega (rad/s)
exerts the centrifugal force U Omega^2 (cos(Omega t + phi), sin(Omega t + phi)),
a *forward* rotating load (the shaft turns from +x towards +y).  With the
convention q(t) = Re(Q e^{i Omega t}) its complex amplitudes are

    F_x = U Omega^2 e^{i phi},   F_y = -i U Omega^2 e^{i phi},

and the steady response is Q = D(Omega)^-1 F with the dynamic stiffness
D = K(Omega) + i Omega C(Omega) - Omega^2 M of the paper's eq. (5), every
frequency-dependent coefficient (viscoelastic layer, tables) taken at
omega = Omega.  All speeds are solved in one batched call.

Orbits.  A node with amplitudes (X, Y) moves on the ellipse
z = x + i y = a_f e^{i Omega t} + a_b e^{-i Omega t}, the sum of a forward
circle of radius a_f = |X + i Y| / 2 and a backward one a_b = |X - i Y| / 2:
semi-major axis a_f + a_b, semi-minor |a_f - a_b|, whirl forward when
a_f > a_b.  Peak-to-peak in the direction of each DOF: 2|X|, 2|Y|.

Forces.  A link carries (K_l + i Omega C_l)(Q_a - Q_b); the force into the
foundation is the sum over the links to ground, reported (like the orbit) as
the semi-major axis of its rotating vector.

Critical speeds are the peaks of the response amplitude (the semi-major axis
at the unbalance node), refined below the grid step; the amplification
factor is N_c / (N_2 - N_1) with N_1, N_2 the half-power speeds (amplitude
peak / sqrt 2) either side (API 684).  The separation margin from an
operating band [N_min, N_max] is (N_min - N_c) / N_c for a critical below the
band and (N_c - N_max) / N_max above it (so a margin m keeps the criticals
outside [N_min / (1 + m), N_max (1 + m)]); a critical inside the band has a
negative margin.  The margin API 617 (8th ed., 6.8.2) / API 684 ask for, given
AF: none for AF < 2.5; otherwise min(16, 17 (1 - 1/(AF - 1.5))) % below the
band and min(26, 10 + 17 (1 - 1/(AF - 1.5))) % above it.  (API writes the
actual margin below the band relative to N_min; rbh's ratio form is slightly
stricter, and the same on both sides.)

ISO 21940-11 balance quality grade G (mm/s): the permissible residual
specific unbalance e_per = G / Omega_max at the maximum service speed.  The
rotor carries that one residual unbalance U = m e_per at every speed, so the
force grows with Omega^2 (the service speed is ``service_speed`` of
``[unbalance]``, else the top of the operating band).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..checks import check_frequency
from ..errors import InputError
from ..results import Result, finish_plot, plot_axes
from ..system import System

# the pieces live in modules named after what they are; their names stay importable from here
from .criticals import batch_criticals, critical_speeds, required_margin, separation_margin
from .synchronous import (
    _link_motion,  # noqa: F401  (rbh.analysis.thermal and older callers import it from here)
    _node_amplitudes,
    link_forces,
    node_link_force,
    orbit_axes,
    solve_synchronous,
    system_arrays,
    unbalance_force,
    vector_amplitude,
)
from .unbalance_spec import ISO_GRADES, UnbalanceSpec, from_config, parse_grade  # noqa: F401  (parse_grade: re-export)

__all__ = [
    "ISO_GRADES",
    "UnbalanceResult",
    "UnbalanceSpec",
    "batch_criticals",
    "critical_speeds",
    "from_config",
    "orbit_axes",
    "required_margin",
    "separation_margin",
    "system_arrays",
    "unbalance_force",
    "unbalance_response",
]


# --------------------------------------------------------------------------- result
@dataclass(frozen=True)
class UnbalanceResult(Result):
    """Steady unbalance response over speed (see the module notes)."""

    speed_hz: np.ndarray
    nodes: tuple
    X: dict  # node -> complex x amplitudes (ns,)
    Y: dict  # node -> complex y amplitudes (ns,)
    forces: dict  # link name / "foundation" -> complex (ns, 2)
    criticals: list
    unbalance: UnbalanceSpec
    moment_kg_m: float
    response_node: str
    operating: tuple | None = None
    info: dict = field(default_factory=dict)
    #: speed (Hz) -> {node: (X, Y)} of the orbits asked for by ``orbit_speeds``
    orbits_at: dict = field(default_factory=dict)

    def orbit(self, node):
        return orbit_axes(self.X[node], self.Y[node])

    @property
    def force_bearing_n(self) -> np.ndarray:
        """Amplitude of the force through the bearing: the links of the unbalance node (K_b in eq. 1)."""
        return vector_amplitude(self.forces["bearing_total"])

    @property
    def force_foundation_n(self) -> np.ndarray:
        return vector_amplitude(self.forces["foundation"])

    @property
    def ok(self):
        if self.operating is None:
            return None
        return all(c["ok"] for c in self.criticals)

    def verdict(self) -> str:
        if self.operating is None:
            return "no operating band given (--operating): criticals listed, not judged"
        bad = [c for c in self.criticals if not c["ok"]]
        lo, hi = (60 * s for s in self.operating)
        if not self.criticals:
            return f"no critical speed in the sweep: the band {lo:.5g}-{hi:.5g} rpm is clear"
        if not bad:
            return f"every critical speed clears the band {lo:.5g}-{hi:.5g} rpm by the margin API 684 asks for"
        c = bad[0]
        return (
            f"critical speed {c['speed_rpm']:.5g} rpm is too close to the band {lo:.5g}-{hi:.5g} rpm: margin "
            f"{100 * c['separation_margin']:.3g} % < required {100 * c['required_margin']:.3g} %"
        )

    def to_dict(self) -> dict:
        points = []
        orbits = {n: self.orbit(n) for n in self.nodes}
        fb, ff = self.force_bearing_n, self.force_foundation_n
        for k, s in enumerate(self.speed_hz):
            orbit = {}
            for n in self.nodes:
                major, minor, fwd = orbits[n]
                X, Y = self.X[n][k], self.Y[n][k]
                orbit[n] = {
                    "major_m": major[k],
                    "minor_m": minor[k],
                    "whirl": "forward" if fwd[k] else "backward",
                    "pp_x_m": 2 * abs(X),
                    "pp_y_m": 2 * abs(Y),
                    "phase_x_deg": math.degrees(np.angle(X)) if X != 0 else 0.0,
                    "phase_y_deg": math.degrees(np.angle(Y)) if Y != 0 else 0.0,
                }
            points.append(
                {
                    "speed_rpm": 60 * s,
                    "speed_hz": s,
                    "orbit": orbit,
                    "force_bearing_n": fb[k],
                    "force_foundation_n": ff[k],
                }
            )
        crit = [
            {
                "speed_rpm": c["speed_rpm"],
                "speed_hz": c["speed_hz"],
                "amplification_factor": c["amplification_factor"],
                "separation_margin": c["separation_margin"],
                "required_margin": c["required_margin"],
                "position": c["position"],
                "ok": c["ok"],
                "peak_major_m": c["peak"],
                "half_power_rpm": [
                    None if c["n1_hz"] is None else 60 * c["n1_hz"],
                    None if c["n2_hz"] is None else 60 * c["n2_hz"],
                ],
            }
            for c in self.criticals
        ]
        op = None if self.operating is None else {"min_rpm": 60 * self.operating[0], "max_rpm": 60 * self.operating[1]}
        orbits = []
        for s_hz, by_node in self.orbits_at.items():
            for n, (X, Y) in by_node.items():
                major, minor, fwd = orbit_axes(X, Y)
                orbits.append(
                    {
                        "speed_rpm": 60 * s_hz,
                        "node": n,
                        "major_m": major,
                        "minor_m": minor,
                        "whirl": "forward" if fwd else "backward",
                        "x_m": {"re": X.real, "im": X.imag},
                        "y_m": {"re": Y.real, "im": Y.imag},
                    }
                )
        return {
            "analysis": "unbalance response",
            "grade": self.unbalance.label,
            "orbits": orbits,
            "unbalance": self.unbalance.describe(),
            "unbalance_kg_m": self.moment_kg_m,
            "node": self.unbalance.node,
            "phase_deg": math.degrees(self.unbalance.phase),
            "response_node": self.response_node,
            "operating": op,
            "points": points,
            "critical_speeds": crit,
            "ok": self.ok,
            "verdict": self.verdict(),
            "units": {
                "speed_rpm": "rev/min",
                "speed_hz": "rev/s",
                "major_m": "m",
                "minor_m": "m",
                "pp_x_m": "m (peak-to-peak)",
                "pp_y_m": "m (peak-to-peak)",
                "phase_x_deg": "deg",
                "force_bearing_n": "N (amplitude, semi-major axis)",
                "force_foundation_n": "N (amplitude, semi-major axis)",
                "unbalance_kg_m": "kg m",
                "separation_margin": "fraction (0.2 = 20 %)",
                "required_margin": "fraction",
                "amplification_factor": "-",
            },
            "model": self.info,
        }

    def csv_rows(self):
        header = ["speed_rpm", "speed_hz"]
        cols = [60 * self.speed_hz, self.speed_hz]
        for n in self.nodes:
            major, minor, _ = self.orbit(n)
            header += [f"major_{n}_m", f"minor_{n}_m", f"pp_x_{n}_m", f"pp_y_{n}_m"]
            cols += [major, minor, 2 * np.abs(self.X[n]), 2 * np.abs(self.Y[n])]
        header += ["force_bearing_n", "force_foundation_n"]
        cols += [self.force_bearing_n, self.force_foundation_n]
        return header, [list(map(float, row)) for row in zip(*cols, strict=True)]

    def summary(self) -> str:
        major = self.orbit(self.response_node)[0]
        ff = self.force_foundation_n
        k = int(np.argmax(major))
        lines = [
            f"unbalance {self.unbalance.describe()} (U = {self.moment_kg_m * 1e6:.4g} g mm) on node "
            f"{self.unbalance.node}; {self.speed_hz.size} speeds {60 * self.speed_hz[0]:.5g}-"
            f"{60 * self.speed_hz[-1]:.5g} rpm",
            f"largest orbit at {self.response_node}: semi-major {major[k] * 1e6:.4g} um at "
            f"{60 * self.speed_hz[k]:.5g} rpm; largest foundation force {ff.max():.4g} N",
            f"{'critical [rpm]':>15} {'AF':>7} {'margin [%]':>11} {'required [%]':>13}  verdict",
        ]
        for c in self.criticals:
            af = "-" if c["amplification_factor"] is None else f"{c['amplification_factor']:.3g}"
            sm = "-" if c["separation_margin"] is None else f"{100 * c['separation_margin']:.3g}"
            rq = "-" if c["required_margin"] is None else f"{100 * c['required_margin']:.3g}"
            v = "-" if c["ok"] is None else ("ok" if c["ok"] else "TOO CLOSE")
            lines.append(f"{c['speed_rpm']:>15.6g} {af:>7} {sm:>11} {rq:>13}  {v}")
        if not self.criticals:
            lines.append("no response peak inside the sweep")
        if self.operating is not None:
            lo, hi = self.operating
            inband = (self.speed_hz >= lo) & (self.speed_hz <= hi)
            if inband.any():
                lines.append(
                    f"in the operating band: orbit <= {major[inband].max() * 1e6:.4g} um, foundation "
                    f"force <= {ff[inband].max():.4g} N"
                )
        lines.append("verdict: " + self.verdict())
        return "\n".join(lines)

    def plot(self, path=None, ax=None):
        """Orbit and forces over speed, and (``orbits_at``) the orbits at a few speeds.

        ``ax``: the caller's axes, 2 + len(orbits_at) of them (orbit size, forces, then one per orbit).
        """
        n_orb = len(self.orbits_at)

        def make(fig):
            if not n_orb:
                return list(fig.subplots(2, 1, sharex=True))
            grid = fig.add_gridspec(3, max(n_orb, 1), height_ratios=[1, 1, 0.9])
            top = fig.add_subplot(grid[0, :])
            return [top, fig.add_subplot(grid[1, :], sharex=top)] + [fig.add_subplot(grid[2, j]) for j in range(n_orb)]

        given = ax
        fig, axes = plot_axes(given, (2 + n_orb,), make, figsize=(7.5, 6.5 + (2.6 if n_orb else 0)))
        ax1, ax2 = axes[0], axes[1]
        theta = np.linspace(0, 2 * np.pi, 181)
        for j, (s_hz, by_node) in enumerate(self.orbits_at.items()):
            ax = axes[2 + j]
            for n, (X, Y) in by_node.items():
                ax.plot(np.real(X * np.exp(1j * theta)) * 1e6, np.real(Y * np.exp(1j * theta)) * 1e6, label=f"node {n}")
                ax.plot([np.real(X) * 1e6], [np.real(Y) * 1e6], "k.", ms=4)
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_title(f"orbit at {60 * s_hz:.0f} rpm [um]", fontsize=8)
            ax.tick_params(labelsize=7)
            if j == 0:
                ax.legend(fontsize=7)
        rpm = 60 * self.speed_hz
        for n in self.nodes:
            major, minor, _ = self.orbit(n)
            ax1.plot(rpm, np.maximum(major, 1e-30) * 1e6, label=f"semi-major, node {n}")
        ax2.plot(rpm, np.maximum(self.force_foundation_n, 1e-30), label="into the foundation")
        ax2.plot(rpm, np.maximum(self.force_bearing_n, 1e-30), ls="--", label="through the bearing")
        tops = [max(np.max(self.orbit(n)[0]) for n in self.nodes) * 1e6, float(np.max(self.force_foundation_n))]
        for ax, top in zip((ax1, ax2), tops, strict=True):
            ax.set_yscale("log")
            if top > 0:  # the response vanishes at rest: show five decades below the largest value
                ax.set_ylim(top * 1e-5, top * 3)
            if self.operating is not None:
                ax.axvspan(
                    60 * self.operating[0], 60 * self.operating[1], color="g", alpha=0.15, label="operating band"
                )
            for c in self.criticals:
                ax.axvline(c["speed_rpm"], color="r", lw=0.8, ls=":")
            ax.grid(True, which="both", alpha=0.3)
        for c in self.criticals:
            ax1.annotate(
                f"{c['speed_rpm']:.0f} rpm",
                (c["speed_rpm"], c["peak"] * 1e6),
                fontsize=8,
                color="r",
                textcoords="offset points",
                xytext=(4, 2),
            )
        ax1.set_ylabel("orbit semi-major [um]")
        ax2.set_ylabel("force amplitude [N]")
        ax2.set_xlabel("shaft speed [rpm]")
        ax1.set_title(f"unbalance response, {self.unbalance.describe()} on node {self.unbalance.node}")
        ax1.legend(fontsize=8)
        ax2.legend(fontsize=8)
        return finish_plot(fig, path, given, axes)


MAX_POINTS = 50_000  # (speeds, n, n) complex arrays: ~13 MB each for the 4-DOF model


def unbalance_response(
    system: System,
    spec: UnbalanceSpec,
    speeds_hz,
    operating=None,
    masses=None,
    response_node: str | None = None,
    orbit_speeds=(),
) -> UnbalanceResult:
    """Steady response to the residual unbalance ``spec`` at every speed of ``speeds_hz`` (rev/s).

    Parameters
    ----------
    system : System
    spec : UnbalanceSpec
    speeds_hz : array_like
        Shaft speeds, rev/s, increasing and >= 0.
    operating : (float, float), optional
        Operating band (n_min, n_max) in rev/s: margins and verdict.
    masses : dict, optional
        Node masses for the default rotor mass (default: the system's).
    response_node : str, optional
        Node whose orbit defines the critical speeds (default: the unbalance node).
    orbit_speeds : sequence of float
        Speeds (rev/s) at which the orbits are kept for the plot and JSON (at most 6).
    """
    speeds = np.asarray(speeds_hz, dtype=float)
    if (
        speeds.ndim != 1
        or speeds.size < 3
        or not np.all(np.isfinite(speeds))
        or speeds[0] < 0
        or np.any(np.diff(speeds) <= 0)
    ):
        raise InputError("speed", speeds_hz, "at least 3 increasing speeds >= 0")
    if speeds.size > MAX_POINTS:
        raise InputError("points", speeds.size, f"at most {MAX_POINTS} speeds")
    check_frequency(float(speeds[-1]), system, "speed")  # Omega^2 M would overflow: a range error, not a resonance
    if operating is not None:
        lo, hi = operating
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
            raise InputError("operating", operating, "a band of speeds 0 < min <= max, e.g. '1450:1550 rpm'")
    masses = dict(system.masses) if masses is None else masses
    if spec.node not in system.nodes or spec.node in system.fixed:
        raise InputError(
            "unbalance.node",
            spec.node,
            "a free node of the model, one of " + ", ".join(n for n in system.nodes if n not in system.fixed),
        )
    node = response_node or spec.node
    U = spec.moment_kg_m(masses, None if operating is None else operating[1])
    omega = 2 * np.pi * speeds
    arrays = system_arrays(system, omega)
    F = unbalance_force(system, spec.node, U, spec.phase, omega)
    Q = solve_synchronous(system.M, arrays["K"], arrays["C"], omega, F)
    nodes = tuple(n for n in system.nodes if n not in system.fixed)
    X, Y = {}, {}
    for n in nodes:
        X[n], Y[n] = _node_amplitudes(system, Q, n)
    forces = link_forces(system, Q, arrays)
    forces["bearing_total"] = node_link_force(system, forces, spec.node)
    ix, iy = system.dofs.index(f"x_{node}"), system.dofs.index(f"y_{node}")

    def evaluate(s):
        w = 2 * np.pi * np.asarray(s, dtype=float)
        a = system_arrays(system, w)
        q = solve_synchronous(system.M, a["K"], a["C"], w, unbalance_force(system, spec.node, U, spec.phase, w))
        return orbit_axes(q[:, ix], q[:, iy])[0]

    crit = critical_speeds(speeds, orbit_axes(X[node], Y[node])[0], evaluate, operating)
    orbit_speeds = [float(s) for s in orbit_speeds]
    if len(orbit_speeds) > 6 or any(not (math.isfinite(s) and s > 0) for s in orbit_speeds):
        raise InputError("orbits", orbit_speeds, "at most 6 speeds > 0, e.g. '1500,3000 rpm'")
    orbits_at = {}
    if orbit_speeds:
        w = 2 * np.pi * np.array(orbit_speeds)
        a = system_arrays(system, w)
        q = solve_synchronous(system.M, a["K"], a["C"], w, unbalance_force(system, spec.node, U, spec.phase, w))
        for k, s_hz in enumerate(orbit_speeds):
            orbits_at[s_hz] = {n: tuple(v[k] for v in _node_amplitudes(system, q, n)) for n in nodes}
    return UnbalanceResult(
        speeds,
        nodes,
        X,
        Y,
        forces,
        crit,
        spec,
        U,
        node,
        None if operating is None else (float(operating[0]), float(operating[1])),
        dict(system.info),
        orbits_at,
    )
