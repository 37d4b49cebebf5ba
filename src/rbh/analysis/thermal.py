"""Self-heating of the support layer: hysteresis loss, conduction, the coupled temperature.

Loss.  A link with dynamic stiffness Z = K + i Omega C moving harmonically
with complex relative amplitude q absorbs the mean power

    P = 1/2 Re( conj(i Omega q) . Z q ),

which for a layer of loss factor eta is f pi eta k' |q|^2 per direction, i.e.
the textbook pi eta E' eps^2 (shear: pi eta G' gamma^2) per unit volume and
cycle, times the frequency f = Omega / 2 pi.  The motion is the steady
unbalance response at the shaft speed (:mod:`rbh.analysis.unbalance`) or a
given circular vibration amplitude of the housing.

Conduction.  The loss is spread uniformly over the layer volume V (q_dot = P / V)
and conducted through the thickness t (1-D, heat-flow area V / t) to the
housing face (z = 0) and the foundation face (z = t), each held at a given
temperature or cooled through a film coefficient h to it:

    k T'' = -q_dot,   k T'(0) = h_1 (T(0) - T_1),   -k T'(t) = h_2 (T(t) - T_2).

T(z) = T(0) + a z - q_dot z^2 / (2 k); both faces at T_a give the classical
peak rise q_dot t^2 / (8 k) at mid-thickness and the mean rise q_dot t^2 / (12 k).
The conductivity defaults to 0.2 W/(m K), a *typical* value for cast
polyurethane elastomers (about 0.19-0.25 W/(m K)), not a measured one.

Coupling.  The layer's modulus and loss factor depend on temperature (the
WLF/Arrhenius shift of its material, :mod:`rbh.materials`), so the mean layer
temperature T (``modulus_at = "peak"``: the peak) is a fixed point
T = F(T): material at T -> response -> power -> conduction -> temperature.
rbh scans F(T) - T upwards from the ambient temperature, brackets the first
sign change and refines it with Brent's method: the *lowest* fixed point,
the one a machine warming up from ambient reaches.  No fixed point below the
material's temperature limit (the upper end of its shift's validity range,
else ``limit``, default 80 degC) is thermal runaway, reported as a verdict.
A material without a temperature shift has F independent of T: one pass.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import MISSING, InputError, RbhWarning
from ..fields import Fields
from ..materials import NoShift
from ..plausibility import derived_inputs
from ..results import Result, finish_plot, plot_axes
from .unbalance import UnbalanceSpec, _link_motion, solve_synchronous, system_arrays, unbalance_force

__all__ = [
    "DEFAULT_CONDUCTIVITY",
    "DEFAULT_LIMIT_K",
    "SlabTemperature",
    "ThermalResult",
    "ThermalSettings",
    "from_config",
    "layer_volume",
    "link_power",
    "self_heating",
    "slab_temperature",
]

#: Typical thermal conductivity of cast polyurethane elastomers, W/(m K) (typical, not measured).
DEFAULT_CONDUCTIVITY = 0.2
#: Temperature limit when the material states none: 80 degC, a common continuous-service
#: limit of polyurethane elastomers (typical; set [thermal] limit for your grade).
DEFAULT_LIMIT_K = 353.15
_SCAN_STEPS = 40


@dataclass(frozen=True)
class ThermalSettings:
    """``[thermal]``: conductivity, face temperatures, film coefficients, limit.

    Temperatures in K, conductivity in W/(m K), film coefficients in W/(m^2 K);
    a film coefficient of ``None`` holds that face at its temperature.
    """

    conductivity: float = DEFAULT_CONDUCTIVITY
    ambient: float | None = None
    housing_temperature: float | None = None
    foundation_temperature: float | None = None
    h_housing: float | None = None
    h_foundation: float | None = None
    limit: float | None = None
    modulus_at: str = "mean"

    def __post_init__(self):
        if not (math.isfinite(self.conductivity) and self.conductivity > 0):
            raise InputError("thermal.conductivity", self.conductivity, "a conductivity > 0 W/(m K)")
        if self.modulus_at not in ("mean", "peak"):
            raise InputError("thermal.modulus_at", self.modulus_at, "'mean' or 'peak'")


def from_config(fields: Fields) -> ThermalSettings:
    """``[thermal]``: conductivity, ambient, housing_temperature, foundation_temperature, h_housing,
    h_foundation, limit, modulus_at."""

    def temp(key):
        return fields.quantity(key, "temperature", None, positive=True)

    def film(key):
        return fields.quantity(key, "heat_transfer_coefficient", None, positive=True)

    return ThermalSettings(
        fields.quantity("conductivity", "thermal_conductivity", DEFAULT_CONDUCTIVITY, positive=True),
        temp("ambient"),
        temp("housing_temperature"),
        temp("foundation_temperature"),
        film("h_housing"),
        film("h_foundation"),
        temp("limit"),
        fields.choice("modulus_at", ("mean", "peak"), "mean"),
    )


# --------------------------------------------------------------------------- loss and conduction
def layer_volume(support) -> float:
    """Volume (m^3) of the elastomer of a layer support."""
    kind = getattr(support, "kind", None)
    t = getattr(support, "thickness", None)
    if kind == "shear-pad":
        return support.area * t
    if kind == "compression-pad":
        return (support.pads_x + support.pads_y) * support.area * t
    if kind == "bushing":
        return 2 * math.pi * (support.inner_radius + t / 2) * t * support.length
    raise InputError(
        "support.type",
        kind or type(support).__name__,
        "a layer with a geometry (shear-pad, compression-pad, bushing) for the heating of the layer",
    )


def link_power(Z: np.ndarray, q: np.ndarray, omega) -> np.ndarray:
    """Mean power (W) absorbed by a link of dynamic stiffness Z (..., 2, 2) moving with q (..., 2)."""
    omega = np.asarray(omega, dtype=float)
    f = np.einsum("...ij,...j->...i", Z, q)
    v = 1j * omega[..., None] * q
    return 0.5 * np.real(np.sum(np.conj(v) * f, axis=-1))


@dataclass(frozen=True)
class SlabTemperature:
    """Steady temperature of a slab with uniform generation: T(z) = T0 + a z - q z^2 / (2 k)."""

    thickness: float
    conductivity: float
    generation: float  # W/m^3
    T0: float
    a: float

    def __call__(self, z):
        z = np.asarray(z, dtype=float)
        return self.T0 + self.a * z - self.generation * z**2 / (2 * self.conductivity)

    @property
    def mean(self) -> float:
        t, k = self.thickness, self.conductivity
        return self.T0 + self.a * t / 2 - self.generation * t**2 / (6 * k)

    @property
    def peak(self) -> float:
        t = self.thickness
        zs = [0.0, t]
        if self.generation > 0:
            z_star = self.a * self.conductivity / self.generation
            if 0 < z_star < t:
                zs.append(z_star)
        return float(max(self(z) for z in zs))

    @property
    def flux_housing(self) -> float:
        """Heat flux out through the face z = 0, W/m^2."""
        return self.conductivity * self.a

    @property
    def flux_foundation(self) -> float:
        """Heat flux out through the face z = t, W/m^2."""
        return self.generation * self.thickness - self.conductivity * self.a


def slab_temperature(
    thickness, conductivity, generation, T_housing, T_foundation, h_housing=None, h_foundation=None
) -> SlabTemperature:
    """Solve the 1-D conduction of the module notes (``h = None``: the face is held at its temperature)."""
    t, k, q = float(thickness), float(conductivity), float(generation)
    R1 = 0.0 if h_housing is None else 1.0 / h_housing
    R2 = 0.0 if h_foundation is None else 1.0 / h_foundation
    # T0 - R1 k a = T1 ;  T0 + a (t + R2 k) = T2 + q t^2 / (2k) + R2 q t
    A = np.array([[1.0, -R1 * k], [1.0, t + R2 * k]])
    b = np.array([T_housing, T_foundation + q * t**2 / (2 * k) + R2 * q * t])
    T0, a = np.linalg.solve(A, b)
    return SlabTemperature(t, k, q, float(T0), float(a))


# --------------------------------------------------------------------------- the coupled problem
@dataclass(frozen=True)
class ThermalResult(Result):
    """Self-heating of the layer at one speed (see the module notes)."""

    speed_hz: float
    temperature: float  # K, the layer temperature that sets the modulus at the fixed point
    mean_temperature: float
    peak_temperature: float
    ambient: float
    power: float
    k_xy: tuple
    converged: bool
    runaway: bool
    iterations: int
    limit: float
    history: list  # (T_in, T_out, P) of every model evaluation
    profile: SlabTemperature | None
    excitation: str
    volume: float
    info: dict = field(default_factory=dict)

    def verdict(self) -> str:
        if self.runaway:
            return (
                f"THERMAL RUNAWAY: no steady temperature below the limit {self.limit - 273.15:.4g} degC "
                "(the layer heats, softens and heats further)"
            )
        text = (
            f"steady: mean layer temperature {self.mean_temperature - 273.15:.4g} degC, peak "
            f"{self.peak_temperature - 273.15:.4g} degC (limit {self.limit - 273.15:.4g} degC)"
        )
        if self.peak_temperature > self.limit:
            text += "; the PEAK EXCEEDS THE LIMIT inside the layer"
        return text

    @property
    def over_limit(self) -> bool:
        """True under runaway or when the peak temperature exceeds the limit."""
        return self.runaway or self.peak_temperature > self.limit

    def to_dict(self) -> dict:
        kx, ky = self.k_xy
        return {
            "analysis": "layer self-heating",
            "speed_rpm": 60 * self.speed_hz,
            "speed_hz": self.speed_hz,
            "excitation": self.excitation,
            "temperature_c": self.temperature - 273.15,
            "temperature_rise_k": self.temperature - self.ambient,
            "mean_temperature_c": self.mean_temperature - 273.15,
            "peak_temperature_c": self.peak_temperature - 273.15,
            "ambient_c": self.ambient - 273.15,
            "limit_c": self.limit - 273.15,
            "power_w": self.power,
            "heat_generation_w_per_m3": self.power / self.volume,
            "layer_volume_m3": self.volume,
            "k_x": kx,
            "k_y": ky,
            "k_x_n_per_m": kx,
            "k_y_n_per_m": ky,
            "converged": self.converged,
            "runaway": self.runaway,
            "iterations": self.iterations,
            "over_limit": self.over_limit,
            "verdict": self.verdict(),
            "history": [
                {"temperature_in_c": a - 273.15, "temperature_out_c": b - 273.15, "power_w": p}
                for a, b, p in self.history
            ],
            "units": {
                **{
                    k: "degC"
                    for k in (
                        "temperature_c",
                        "mean_temperature_c",
                        "peak_temperature_c",
                        "ambient_c",
                        "limit_c",
                        "temperature_in_c",
                        "temperature_out_c",
                        "housing_face_c",
                        "foundation_face_c",
                    )
                },
                "temperature_rise_k": "K",
                "power_w": "W",
                "k_x": "N/m (storage stiffness of the layer at the speed and temperature)",
                "k_y": "N/m",
                "speed_rpm": "rev/min",
                "layer_volume_m3": "m^3",
                "heat_generation_w_per_m3": "W/m^3",
            },
            "model": self.info,
        }

    def csv_rows(self):
        header = ["temperature_in_c", "temperature_out_c", "power_w"]
        return header, [[a - 273.15, b - 273.15, p] for a, b, p in self.history]

    def summary(self) -> str:
        kx, ky = self.k_xy
        lines = [
            f"layer self-heating at {60 * self.speed_hz:.5g} rpm ({self.excitation})",
            f"dissipated power {self.power:.4g} W in {self.volume * 1e6:.4g} cm^3 of elastomer",
            f"layer temperature {self.temperature - 273.15:.4g} degC (rise {self.temperature - self.ambient:.4g} K "
            f"over {self.ambient - 273.15:.4g} degC); mean {self.mean_temperature - 273.15:.4g}, peak "
            f"{self.peak_temperature - 273.15:.4g} degC",
            f"layer stiffness at that temperature: k_x = {kx:.4g} N/m, k_y = {ky:.4g} N/m",
            (
                f"no fixed point below the limit ({self.iterations} model evaluations)"
                if self.runaway
                else f"fixed point: {'converged' if self.converged else 'NOT converged'} after {self.iterations} "
                "model evaluations"
            ),
            "verdict: " + self.verdict(),
        ]
        return "\n".join(lines)

    def plot(self, path=None, ax=None):
        """The fixed-point map: the temperature the loss produces against the one assumed."""
        given = ax
        fig, ax = plot_axes(given, (), lambda f: f.subplots(), figsize=(7, 4.5))
        h = np.array(self.history)
        order = np.argsort(h[:, 0])
        ax.plot(h[order, 0] - 273.15, h[order, 1] - 273.15, "o-", label="F(T): temperature the loss produces")
        lim = [h[:, 0].min() - 273.15, max(h[:, 0].max(), h[:, 1].max()) - 273.15]
        ax.plot(lim, lim, "k--", lw=0.8, label="T = F(T)")
        ax.axvline(self.limit - 273.15, color="r", lw=0.8, label="limit")
        if not self.runaway:
            ax.plot([self.temperature - 273.15], [self.temperature - 273.15], "r*", ms=12, label="fixed point")
        ax.set_xlabel("layer temperature assumed [degC]")
        ax.set_ylabel("layer temperature produced [degC]")
        ax.set_title(self.verdict(), fontsize=9)
        ax.legend(fontsize=8)
        return finish_plot(fig, path, given, ax)


def _material_temperature_range(machine):
    material = getattr(machine.support, "material", None)
    if material is None:
        return None, None
    rng = getattr(material.shift, "valid_range", None)
    return material, rng


def self_heating(
    machine,
    speed_hz: float,
    settings: ThermalSettings | None = None,
    unbalance: UnbalanceSpec | None = None,
    amplitude: float | None = None,
    operating_top_hz: float | None = None,
) -> ThermalResult:
    """Steady self-heating of the layer of ``machine`` at ``speed_hz`` (rev/s).

    Parameters
    ----------
    machine : rbh.machine.Machine
        Its support must be a layer (shear-pad, compression-pad, bushing).
    speed_hz : float
        Shaft speed, rev/s.
    settings : ThermalSettings, optional
        Default: ``machine.extras["thermal"]`` or the defaults.
    unbalance : UnbalanceSpec, optional
        The excitation (default ``machine.extras["unbalance"]``), unless ``amplitude`` is given.
    amplitude : float, optional
        A circular (forward) vibration amplitude of the housing, m, instead of the unbalance response.
    operating_top_hz : float, optional
        Maximum service speed for an unbalance grade (default: ``speed_hz``).
    """
    if not (math.isfinite(speed_hz) and speed_hz > 0):
        raise InputError("speed", speed_hz, "a running speed > 0 (e.g. '1500 rpm')")
    settings = settings or machine.extras.get("thermal") or ThermalSettings()
    if amplitude is None:
        unbalance = unbalance or machine.extras.get("unbalance")
        if unbalance is None:
            raise InputError(
                "unbalance",
                MISSING,
                "an [unbalance] section (grade, eccentricity or moment) or "
                "`amplitude` for the vibration that heats the layer",
            )
    elif not (math.isfinite(amplitude) and amplitude > 0):
        raise InputError("amplitude", amplitude, "a vibration amplitude > 0 (e.g. '50 um')")
    support = machine.support
    volume = layer_volume(support)
    t = support.thickness
    material = support.material
    shifts = not isinstance(material.shift, NoShift)
    ambient = settings.ambient
    if ambient is None:
        ambient = material.service_temperature if material.service_temperature is not None else 293.15
    T1 = settings.housing_temperature if settings.housing_temperature is not None else ambient
    T2 = settings.foundation_temperature if settings.foundation_temperature is not None else ambient
    rng = getattr(material.shift, "valid_range", None)
    limit = settings.limit if settings.limit is not None else (rng[1] if rng is not None else DEFAULT_LIMIT_K)
    if limit <= max(T1, T2):
        raise InputError(
            "thermal.limit", limit, f"a limit above the face temperatures ({max(T1, T2) - 273.15:.4g} degC)"
        )
    omega = 2 * math.pi * speed_hz
    U = None if amplitude is not None else unbalance.moment_kg_m(machine.masses, operating_top_hz or speed_hz)
    cache: dict = {}

    def model(T):
        """(temperature produced, power, (k_x, k_y), slab) with the material at T (K)."""
        key = round(float(T), 9)
        if key in cache:
            return cache[key]
        if shifts:
            # a trial temperature is rbh's number, not the user's: no bare-number note (the user's own stays)
            with warnings.catch_warnings(), derived_inputs({"support.temperature"}):
                warnings.simplefilter("ignore", RbhWarning)  # a trial temperature may leave the shift's range
                m = machine.derive({"support.temperature": float(T)})
        else:
            m = machine
        system = m.system()
        arrays = system_arrays(system, np.array([omega]))
        support_link = [(lk, Z) for lk, Z in arrays["links"] if lk.name == "support"]
        if not support_link:
            raise InputError("support.type", getattr(m.support, "kind", "?"), "a support layer (not rigid)")
        link, Z = support_link[0]
        if amplitude is not None:
            q = np.array([[amplitude, -1j * amplitude]])
        else:
            F = unbalance_force(system, unbalance.node, U, unbalance.phase, np.array([omega]))
            Q = solve_synchronous(system.M, arrays["K"], arrays["C"], np.array([omega]), F)
            q = _link_motion(system, Q, link)
        P = float(link_power(Z, q, np.array([omega]))[0])
        slab = slab_temperature(t, settings.conductivity, P / volume, T1, T2, settings.h_housing, settings.h_foundation)
        k = m.support.directional_stiffness(omega)[0].real
        out = (slab.mean if settings.modulus_at == "mean" else slab.peak, P, (float(k[0]), float(k[1])), slab)
        cache[key] = out
        return out

    history = []

    def g(T):
        out = model(T)
        history.append((float(T), out[0], out[1]))
        return out[0] - T

    T_start = min(T1, T2)
    converged, runaway = True, False
    if not shifts:
        g(T_start)
        T_fix = history[-1][1]
        runaway = T_fix > limit
    else:
        grid = np.linspace(T_start, limit, _SCAN_STEPS + 1)
        prev_T, prev_g = grid[0], g(grid[0])
        T_fix = None
        if prev_g <= 0:
            T_fix = prev_T
        else:
            for T in grid[1:]:
                gT = g(T)
                if gT <= 0:
                    from scipy.optimize import brentq

                    T_fix = brentq(g, prev_T, T, xtol=1e-9, rtol=1e-12)
                    break
                prev_T, prev_g = T, gT
        if T_fix is None:
            runaway = True
            T_fix = limit
    T_out, P, k_xy, slab = model(T_fix)
    if runaway:
        converged = False  # there is no fixed point to converge to
    elif shifts:
        converged = abs(T_out - T_fix) <= 1e-6
    T_report = T_out  # under runaway: what the layer would reach from the limit, above the limit
    excitation = (
        f"housing orbit {amplitude * 1e6:.4g} um (circular, forward)"
        if amplitude is not None
        else f"unbalance {unbalance.describe()}" + (f" (U = {U * 1e6:.4g} g mm)" if unbalance.label else "")
    )
    info = {
        "conductivity_w_per_m_k": settings.conductivity,
        "housing_face_c": T1 - 273.15,
        "foundation_face_c": T2 - 273.15,
        "h_housing_w_per_m2_k": settings.h_housing,
        "h_foundation_w_per_m2_k": settings.h_foundation,
        "modulus_at": settings.modulus_at,
        "material_temperature_shift": shifts,
        **dict(machine.system().info),
    }
    return ThermalResult(
        float(speed_hz),
        float(T_report),
        float(slab.mean),
        float(slab.peak),
        float(ambient),
        float(P),
        k_xy,
        bool(converged),
        bool(runaway),
        len(history),
        float(limit),
        history,
        slab,
        excitation,
        float(volume),
        info,
    )
