"""Static load distribution of a rolling bearing and its stiffness over one ball pass.

:func:`analyse` solves the ring equilibrium under a load at a set of cage
angles spanning one ball pass (2 pi / Z), and returns a
:class:`BearingAnalysis`: the element table at a reference cage angle (the
angle, deflection and load of every element, Q_max, the load zone), the
tangent stiffness K(psi) at every sampled cage angle — the varying
compliance — and its mean over the pass, which is the time-invariant K_b
of the linear model.

The mean over the pass is taken of the tangent stiffness along the
quasi-static path d(psi): it is the constant (zeroth-harmonic) part of the
periodic stiffness the rotor sees as the cage turns.  The samples start at
the reference cage angle and are uniformly spaced (rectangle rule, the
natural quadrature of a periodic function).

Cross stiffness terms below 1e-12 of the diagonal, and displacement
components below 1e-12 of the displacement, are the equilibrium solver's
round-off (its force tolerance is 1e-11 of the load) and are set to zero: a
load along a symmetry axis of the sampled pass has exactly zero cross
stiffness and transverse displacement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..results import Result, finish_plot, plot_axes
from .rolling import RollingBearing

__all__ = ["BearingResult", "BearingAnalysis", "analyse", "drop_round_off", "drop_cross_round_off", "sweep_stiffness"]

#: Relative size below which a cross stiffness or a displacement component is round-off.
ROUND_OFF = 1e-12


def drop_round_off(d) -> np.ndarray:
    """Displacements (..., 2) with the components below ROUND_OFF of their magnitude set to 0."""
    d = np.array(d, dtype=float)
    mag = np.hypot(d[..., 0], d[..., 1])[..., None]
    d[np.abs(d) <= ROUND_OFF * mag] = 0.0
    return d


def drop_cross_round_off(K) -> np.ndarray:
    """Stiffnesses (..., 2, 2) with k_xy, k_yx below ROUND_OFF of the larger diagonal term set to 0."""
    K = np.array(K, dtype=float)
    diag = np.maximum(np.abs(K[..., 0, 0]), np.abs(K[..., 1, 1]))
    for i, j in ((0, 1), (1, 0)):
        K[..., i, j] = np.where(np.abs(K[..., i, j]) <= ROUND_OFF * diag, 0.0, K[..., i, j])
    return K


@dataclass(frozen=True)
class BearingResult(Result):
    """Load distribution and tangent stiffness of a bearing under one load.

    Attributes (SI)
    ---------------
    load : ndarray (2,)
        The radial load [F_x, F_y] carried from the inner to the outer ring, N.
    cage_angle : float
        Reference cage angle of the element table, rad.
    displacement : ndarray (2,)
        Inner minus outer ring displacement at the reference cage angle, m.
    angles, approach, deflection, loads : ndarray (Z,)
        Element angles (rad), radial approach d.e - c_r (m, negative: a gap),
        normal elastic deflection (m) and normal load (N) at the reference cage angle.
    stiffness : ndarray (2, 2)
        Tangent stiffness at the reference cage angle, N/m.
    pass_angles : ndarray (S,)
        Cage angles sampled over one ball pass, rad.
    pass_displacement : ndarray (S, 2), pass_stiffness : ndarray (S, 2, 2), pass_q_max : ndarray (S,)
        Equilibrium displacement (m), tangent stiffness (N/m) and largest
        element load (N) at each sampled cage angle.
    mean_stiffness : ndarray (2, 2)
        Mean of the tangent stiffness over the pass, N/m.
    """

    bearing: RollingBearing
    load: np.ndarray
    cage_angle: float
    displacement: np.ndarray
    angles: np.ndarray
    approach: np.ndarray
    deflection: np.ndarray
    loads: np.ndarray
    stiffness: np.ndarray
    pass_angles: np.ndarray
    pass_displacement: np.ndarray
    pass_stiffness: np.ndarray
    pass_q_max: np.ndarray
    mean_stiffness: np.ndarray
    basis: str = "mean"
    info: dict = field(default_factory=dict)

    @property
    def K_b(self) -> np.ndarray:
        """The equivalent stiffness of the linear model, N/m: the pass mean (``basis = "mean"``)
        or the tangent stiffness at the reference cage angle (``basis = "cage_angle"``)."""
        return self.stiffness if self.basis == "cage_angle" else self.mean_stiffness

    @property
    def basis_text(self) -> str:
        if self.basis == "cage_angle":
            return f"tangent stiffness at cage angle {math.degrees(self.cage_angle):.6g} deg"
        return f"tangent stiffness averaged over one ball pass ({len(self.pass_angles)} cage angles)"

    # ----- derived quantities ---------------------------------------------
    @property
    def q_max(self) -> float:
        """Largest element normal load at the reference cage angle, N."""
        return float(self.loads.max())

    @property
    def q_max_over_pass(self) -> float:
        """Largest element normal load over the ball pass, N."""
        return float(max(self.pass_q_max.max(), self.q_max))

    @property
    def p_max(self) -> float:
        """Largest Hertz contact pressure over the ball pass, Pa."""
        return float(self.bearing.max_pressure(self.q_max_over_pass))

    @property
    def static_equivalent_load(self) -> float:
        """ISO 76 P0 (N) of this (planar, purely radial) load: max(X0 F_r + Y0 F_a, F_r) = F_r."""
        return self.bearing.static_equivalent_load(float(np.hypot(*self.load)), 0.0)

    @property
    def static_safety(self) -> float | None:
        """ISO 76 static safety factor s0 = C0 / P0 (None without load).

        C0 is the rating by the standard's definition (see
        :attr:`RollingBearing.static_load_rating`); P0 the static equivalent
        load.  It assumes the standard's load distribution (Q_max = 5 F_r / Z),
        not the one computed here: see :attr:`contact_stress_safety`.
        """
        p0 = self.static_equivalent_load
        if p0 == 0:
            return None
        return self.bearing.static_load_rating / p0

    @property
    def contact_stress_safety(self) -> float | None:
        """(p_limit / p_max)^3 balls, ^2 rollers: the load margin of the most loaded contact as computed here.

        Equal to Q_limit / Q_max with the load distribution of this clearance
        and load (not ISO 76's s0, which takes Q_max = 5 F_r / Z whatever
        the clearance: at zero clearance Q_max is about 4.4 F_r / Z and this
        margin is correspondingly larger).
        """
        if self.p_max == 0:
            return None
        power = 3.0 if self.bearing.element == "ball" else 2.0
        return (self.bearing.pressure_limit / self.p_max) ** power

    @property
    def load_zone(self) -> dict:
        """Load zone: half angle (deg) about the displacement direction, Harris's factor epsilon, loaded count."""
        e = float(np.hypot(*self.displacement))
        cr = self.bearing.radial_clearance
        if e == 0:
            half, eps = (180.0 if cr < 0 else 0.0), None  # preloaded rings held concentric
        else:
            ratio = cr / e  # element j is loaded where cos(psi_j - direction) > c_r / e
            half = 180.0 if ratio <= -1 else 0.0 if ratio >= 1 else math.degrees(math.acos(ratio))
            eps = 0.5 * (1.0 - ratio)
        return {
            "half_angle_deg": half,
            "epsilon": eps,
            "loaded_elements": int(np.count_nonzero(self.loads > 0)),
            "direction_deg": math.degrees(math.atan2(self.displacement[1], self.displacement[0])) % 360.0,
        }

    @property
    def variation(self) -> dict:
        """Variation over the ball pass: min/max/mean of k_xx, k_yy, k_xy and the displacement ripple."""
        k = self.pass_stiffness
        d = self.pass_displacement
        out = {}
        for name, (i, j) in (("k_xx", (0, 0)), ("k_yy", (1, 1)), ("k_xy", (0, 1))):
            v = k[:, i, j]
            out[name] = {"min": float(v.min()), "max": float(v.max()), "mean": float(v.mean())}
        out["dx_peak_to_peak_m"] = float(np.ptp(d[:, 0]))
        out["dy_peak_to_peak_m"] = float(np.ptp(d[:, 1]))
        out["q_max_n"] = {"min": float(self.pass_q_max.min()), "max": float(self.pass_q_max.max())}
        return out

    # ----- output -----------------------------------------------------------
    def to_dict(self) -> dict:
        K = self.K_b
        inner, outer = self.bearing.contacts
        elements = [
            {
                "index": j,
                "angle_deg": math.degrees(a) % 360.0,
                "approach_m": float(ap),
                "deflection_m": float(dl),
                "load_n": float(q),
            }
            for j, (a, ap, dl, q) in enumerate(
                zip(self.angles, self.approach, self.deflection, self.loads, strict=True)
            )
        ]
        return {
            "analysis": "bearing",
            "load": [float(self.load[0]), float(self.load[1])],
            "load_unit": "N",
            "k_xx": float(K[0, 0]),
            "k_yy": float(K[1, 1]),
            "k_xy": float(K[0, 1]),
            "k_yx": float(K[1, 0]),
            "stiffness_unit": "N/m",
            "stiffness_basis": self.basis_text,
            "q_max": self.q_max,
            "q_max_over_pass_n": self.q_max_over_pass,
            "p_max_pa": self.p_max,
            "pressure_limit_pa": self.bearing.pressure_limit,
            "static_safety_s0": self.static_safety,
            "static_safety_basis": "ISO 76: s0 = C0 / P0, P0 = max(X0 F_r + Y0 F_a, F_r), C0 by the ISO 76 "
            "definition from this geometry",
            "static_load_rating_c0_n": self.bearing.static_load_rating,
            "static_equivalent_load_p0_n": self.static_equivalent_load,
            "contact_stress_safety": self.contact_stress_safety,
            "cage_angle_deg": math.degrees(self.cage_angle),
            "displacement_m": [float(self.displacement[0]), float(self.displacement[1])],
            "stiffness_at_cage_angle": {
                "k_xx": float(self.stiffness[0, 0]),
                "k_yy": float(self.stiffness[1, 1]),
                "k_xy": float(self.stiffness[0, 1]),
            },
            "stiffness_mean_over_pass": {
                "k_xx": float(self.mean_stiffness[0, 0]),
                "k_yy": float(self.mean_stiffness[1, 1]),
                "k_xy": float(self.mean_stiffness[0, 1]),
            },
            "load_zone": self.load_zone,
            "elements": elements,
            "ball_pass": {
                "cage_angle_deg": np.degrees(self.pass_angles),
                "k_xx": self.pass_stiffness[:, 0, 0],
                "k_yy": self.pass_stiffness[:, 1, 1],
                "k_xy": self.pass_stiffness[:, 0, 1],
                "dx_m": self.pass_displacement[:, 0],
                "dy_m": self.pass_displacement[:, 1],
                "q_max_n": self.pass_q_max,
                "variation": self.variation,
            },
            "contacts": {
                "inner": inner.describe(),
                "outer": outer.describe(),
                "K_n": self.bearing.K_n,
                "exponent": self.bearing.exponent,
            },
            "bearing": {**self.bearing.describe(), **self.info},
        }

    def csv_rows(self):
        header = ["index", "angle_deg", "approach_m", "deflection_m", "load_n"]
        rows = [
            [j, math.degrees(a) % 360.0, float(ap), float(dl), float(q)]
            for j, (a, ap, dl, q) in enumerate(
                zip(self.angles, self.approach, self.deflection, self.loads, strict=True)
            )
        ]
        return header, rows

    def summary(self) -> str:
        b = self.bearing
        inner, outer = b.contacts
        unit = "N/m^1.5" if b.element == "ball" else "N/m^(10/9)"
        name = self.info.get("designation") or f"{b.element} bearing"
        lines = [
            f"bearing: {name} ({b.Z} {b.element}s of {b.element_diameter * 1e3:.4g} mm on "
            f"{b.pitch_diameter * 1e3:.4g} mm, contact angle {math.degrees(b.contact_angle):.3g} deg, "
            f"diametral clearance {b.clearance * 1e6:.4g} um)"
        ]
        if self.info.get("geometry_estimated"):
            lines.append("  internal geometry ESTIMATED from catalogue dimensions: " + self.info.get("rule", ""))
        elif self.info.get("designation") and self.info.get("geometry_source") and not self.info.get("overrides"):
            lines.append("  internal geometry published: " + self.info["geometry_source"])
        lines.append("contact constants:")
        for label, c in (("inner", inner), ("outer", outer)):
            if b.element == "ball":
                k, K, E = c.elliptic()
                lines.append(
                    f"  {label}: R_x = {c.R_x * 1e3:.4f} mm, R_y = {c.R_y * 1e3:.4f} mm, "
                    f"k = {k:.4f}, K = {K:.4f}, E = {E:.4f}, K_c = {c.constant:.4e} N/m^1.5"
                )
            else:
                lines.append(f"  {label}: l = {c.length * 1e3:.4g} mm, K_c = {c.constant:.4e} N/m^(10/9) (Palmgren)")
        lines.append(f"  element (inner + outer in series): K_n = {b.K_n:.4e} {unit}, n = {b.exponent:.4g}")
        fx, fy = self.load
        lines.append(
            f"load [F_x, F_y] = [{fx:.6g}, {fy:.6g}] N; cage angle {math.degrees(self.cage_angle):.4g} deg; "
            f"ring displacement [{self.displacement[0]:.4e}, {self.displacement[1]:.4e}] m"
        )
        lines.append(f"{'j':>3} {'angle [deg]':>12} {'approach [m]':>14} {'deflection [m]':>15} {'load [N]':>12}")
        for j, (a, ap, dl, q) in enumerate(zip(self.angles, self.approach, self.deflection, self.loads, strict=True)):
            lines.append(f"{j:>3} {math.degrees(a) % 360:>12.3f} {ap:>14.4e} {dl:>15.4e} {q:>12.5g}")
        z = self.load_zone
        lines.append(
            f"Q_max = {self.q_max:.6g} N (over the pass {self.q_max_over_pass:.6g} N), "
            f"p_max = {self.p_max / 1e6:.5g} MPa (ISO 76 limit {b.pressure_limit / 1e6:.0f} MPa; "
            f"contact-stress margin (p_lim/p_max)^{3 if b.element == 'ball' else 2} = "
            f"{_fmt(self.contact_stress_safety, '.3g')})"
        )
        lines.append(
            f"ISO 76: C0 = {b.static_load_rating:.5g} N (its definition, this geometry), "
            f"P0 = {self.static_equivalent_load:.5g} N, s0 = C0/P0 = {_fmt(self.static_safety, '.3g')}"
        )
        lines.append(
            f"load zone: +/-{z['half_angle_deg']:.4g} deg about {z['direction_deg']:.4g} deg, "
            f"epsilon = {_fmt(z['epsilon'], '.4g')}, {z['loaded_elements']} elements loaded"
        )
        K = self.K_b
        lines.append(f"K_b ({self.basis_text}): k_xx = {K[0, 0]:.5e}, k_yy = {K[1, 1]:.5e}, k_xy = {K[0, 1]:.4e} N/m")
        v = self.variation
        lines.append(
            f"ball-pass variation ({len(self.pass_angles)} cage angles): "
            f"k_xx {v['k_xx']['min']:.4e}..{v['k_xx']['max']:.4e}, "
            f"k_yy {v['k_yy']['min']:.4e}..{v['k_yy']['max']:.4e}, "
            f"k_xy {v['k_xy']['min']:.3e}..{v['k_xy']['max']:.3e} N/m; "
            f"displacement ripple {v['dx_peak_to_peak_m']:.3e} m (x), {v['dy_peak_to_peak_m']:.3e} m (y)"
        )
        return "\n".join(lines)

    def units(self) -> dict:
        return {"load": "N", "q_max": "N"}

    def plot(self, path=None, ax=None):
        """Element loads around the ring (polar) and the stiffness over one ball pass."""
        given = ax
        fig, (ax, ax2) = plot_axes(
            given,
            (2,),
            lambda f: [f.add_subplot(1, 2, 1, projection="polar"), f.add_subplot(1, 2, 2)],
            figsize=(10, 4.5),
        )
        width = 2 * math.pi / self.bearing.Z * 0.35
        ax.bar(self.angles, self.loads, width=width, color="tab:blue", edgecolor="k")
        ax.set_title(f"element loads [N], Q_max = {self.q_max:.4g} N", fontsize=9)
        load = np.hypot(*self.load)
        if load > 0:
            ang = math.atan2(self.load[1], self.load[0])
            ax.annotate(
                "",
                xy=(ang, self.loads.max() * 1.05 if self.loads.max() > 0 else 1),
                xytext=(0, 0),
                arrowprops={"arrowstyle": "->", "color": "tab:red"},
            )
        deg = np.degrees(self.pass_angles - self.pass_angles[0])
        ax2.plot(deg, self.pass_stiffness[:, 0, 0], label="k_xx")
        ax2.plot(deg, self.pass_stiffness[:, 1, 1], label="k_yy")
        ax2.plot(deg, self.pass_stiffness[:, 0, 1], label="k_xy")
        ax2.set_xlabel("cage angle from the reference [deg] (one ball pass)")
        ax2.set_ylabel("tangent stiffness [N/m]")
        ax2.legend(fontsize=8)
        ax2.grid(True, alpha=0.3)
        return finish_plot(fig, path, given, np.array([ax, ax2], dtype=object))


#: the former name (kept as an alias)
BearingAnalysis = BearingResult


def _fmt(value, spec: str) -> str:
    return "n/a" if value is None else format(value, spec)


def pass_angles(bearing: RollingBearing, start: float, samples: int) -> np.ndarray:
    """``samples`` cage angles uniformly over one ball pass from ``start``, rad."""
    return start + (2.0 * math.pi / bearing.Z) * np.arange(samples) / samples


def analyse(
    bearing: RollingBearing,
    load,
    cage_angle: float | None = None,
    samples: int = 32,
    basis: str = "mean",
    info: dict | None = None,
) -> BearingAnalysis:
    """Load distribution and stiffness of ``bearing`` under ``load`` ([F_x, F_y], N).

    Parameters
    ----------
    cage_angle : float, optional
        Reference cage angle (angle of element 0 from +x, rad) for the element
        table and the ball-pass samples; default: element 0 on the load line.
    samples : int
        Cage angles per ball pass.
    basis : {"mean", "cage_angle"}
        Which stiffness is :attr:`BearingAnalysis.K_b`.
    """
    if basis not in ("mean", "cage_angle"):
        raise ValueError(f"basis must be 'mean' or 'cage_angle', got {basis!r}")
    load = np.asarray(load, dtype=float).reshape(2)
    if cage_angle is None:
        cage_angle = math.atan2(load[1], load[0]) if np.any(load != 0) else math.pi / 2
    angles = pass_angles(bearing, cage_angle, samples)
    dx, dy = bearing.equilibrium(load, angles)
    K = drop_cross_round_off(bearing.stiffness(dx, dy, angles))
    q = bearing.element_loads(dx, dy, angles)
    d = drop_round_off(np.stack([dx, dy], axis=-1))
    d0 = d[0]
    return BearingAnalysis(
        bearing=bearing,
        load=load,
        cage_angle=float(cage_angle),
        displacement=d0,
        angles=bearing.element_angles(cage_angle),
        approach=bearing.radial_approach(d0[0], d0[1], cage_angle),
        deflection=bearing.deflections(d0[0], d0[1], cage_angle),
        loads=q[0],
        stiffness=K[0],
        pass_angles=angles,
        pass_displacement=d,
        pass_stiffness=K,
        pass_q_max=q.max(axis=-1),
        mean_stiffness=drop_cross_round_off(K.mean(axis=0)),
        basis=basis,
        info=dict(info or {}),
    )


def sweep_stiffness(bearing: RollingBearing, loads, samples: int = 32) -> np.ndarray:
    """Pass-averaged tangent stiffness for many loads at once, N/m.

    Parameters
    ----------
    loads : array_like (N, 2)
        Load vectors [F_x, F_y], N.

    Returns
    -------
    ndarray (N, 2, 2)
        The mean of K over one ball pass for each load, samples starting with
        an element on the load line (as :func:`analyse`).
    """
    loads = np.asarray(loads, dtype=float).reshape(-1, 2)
    start = np.arctan2(loads[:, 1], loads[:, 0])
    start = np.where(np.any(loads != 0, axis=1), start, math.pi / 2)
    angles = start[:, None] + (2.0 * math.pi / bearing.Z) * np.arange(samples) / samples
    dx, dy = bearing.equilibrium(loads[:, None, :], angles)
    return drop_cross_round_off(bearing.stiffness(dx, dy, angles).mean(axis=1))
