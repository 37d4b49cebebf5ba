"""What the support layer does: stiffness and damping per direction, statics, the material over the band.

:func:`layer_report` gathers, for a machine whose support is a layer
(:class:`rbh.components.LayerSupport`, e.g. :class:`rbh.support.layer.Layer`):

* k'_x, k'_y (N/m, storage), the layer loss factors eta_x, eta_y and the
  equivalent viscous damping c = C + Im k / omega (N s/m) at a reference
  frequency — by default the first natural frequency, where a designer
  needs them;
* the static deflection of the layer under the load Q, its strains and
  stresses, checked against the allowable strain (``rbh static`` shows the
  same checks);
* every natural frequency (modal analysis, each mode iterated at its own
  frequency for a frequency-dependent material) with E' and eta of the
  material and k', eta of the layer there;
* the spectrum: E', eta and k'(f), eta(f) per direction over the analysis
  band ([frf] fmin-fmax).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..components import LayerSupport
from ..errors import InputError
from ..results import Result, finish_plot, plot_axes
from .modal import modal
from .static import static

__all__ = ["LayerResult", "layer_report"]


def _direction(mode) -> str:
    """'x' or 'y': the direction of the larger motion of a mode."""
    sx = sum(abs(v) for d, v in mode.shape.items() if d.startswith("x_"))
    sy = sum(abs(v) for d, v in mode.shape.items() if d.startswith("y_"))
    if abs(sx - sy) <= 1e-9 * max(sx, sy):
        return "xy"
    return "x" if sx > sy else "y"


@dataclass(frozen=True)
class LayerResult(Result):
    """The layer's properties at a reference frequency, under the static load and over the band.

    Attributes
    ----------
    reference_frequency_hz : float
    k : ndarray (2,) complex
        k'_x + i (Im k_x + omega c_x), same for y, of the support link at the
        reference frequency, N/m: real part the storage stiffness, imaginary
        over real part the loss factor of the link.
    f_hz : ndarray (nf,)
        The band of the spectrum.
    E : ndarray (nf,) complex
        Material E*(f), Pa.
    k_band : ndarray (nf, 2) complex
        The same as ``k`` over ``f_hz``.
    modes : list of dict
    static : dict
    support : dict
    """

    reference_frequency_hz: float
    reference_source: str
    k: np.ndarray
    E_ref: complex
    f_hz: np.ndarray
    E: np.ndarray
    k_band: np.ndarray
    modes: list
    static: dict
    support: dict
    info: dict = field(default_factory=dict)

    @property
    def k_x(self) -> float:
        return float(self.k[0].real)

    @property
    def k_y(self) -> float:
        return float(self.k[1].real)

    def _c_equivalent(self):
        """Equivalent viscous damping (Im k + omega c) / omega at the reference frequency (None at 0 Hz)."""
        w = 2 * np.pi * self.reference_frequency_hz
        if w == 0:
            return [None, None]
        return [float(k.imag / w) for k in self.k]

    def to_dict(self) -> dict:
        cx, cy = self._c_equivalent()
        kb = self.k_band
        spectrum = [
            {
                "f_hz": float(f),
                "storage_modulus_pa": float(E.real),
                "loss_factor": float(E.imag / E.real),
                "k_x": float(k[0].real),
                "k_y": float(k[1].real),
                "eta_x": float(k[0].imag / k[0].real),
                "eta_y": float(k[1].imag / k[1].real),
            }
            for f, E, k in zip(self.f_hz, self.E, kb, strict=True)
        ]
        return {
            "analysis": "layer",
            "support_type": self.support["type"],
            "reference_frequency_hz": self.reference_frequency_hz,
            "reference_frequency_source": self.reference_source,
            "k_x": self.k_x,
            "k_y": self.k_y,
            "eta_x": float(self.k[0].imag / self.k[0].real),
            "eta_y": float(self.k[1].imag / self.k[1].real),
            "c_x": cx,
            "c_y": cy,
            "storage_modulus_pa": float(self.E_ref.real),
            "loss_factor": float(self.E_ref.imag / self.E_ref.real),
            **self.static,
            "natural_frequencies": self.modes,
            "spectrum": spectrum,
            "units": {
                "k_x, k_y": "N/m (storage stiffness)",
                "c_x, c_y": "N s/m (equivalent viscous damping "
                "c + Im k / omega of the link at the reference frequency)",
                "eta_x, eta_y, loss_factor": "-",
                "storage_modulus_pa": "Pa (material E')",
                "strain": "- (design strain)",
                "static_deflection_m": "m",
                "f_hz, f_n_hz": "Hz",
            },
            "support": self.support,
            "model": self.info,
        }

    def csv_rows(self):
        header = ["f_hz", "storage_modulus_pa", "loss_factor", "k_x_n_per_m", "k_y_n_per_m", "eta_x", "eta_y"]
        rows = [
            [
                float(f),
                float(E.real),
                float(E.imag / E.real),
                float(k[0].real),
                float(k[1].real),
                float(k[0].imag / k[0].real),
                float(k[1].imag / k[1].real),
            ]
            for f, E, k in zip(self.f_hz, self.E, self.k_band, strict=True)
        ]
        return header, rows

    def summary(self) -> str:
        s = self.support
        mat = s["material"]
        cx, cy = self._c_equivalent()
        fmt_c = lambda c: "n/a (0 Hz)" if c is None else f"{c:.4g} N s/m"  # noqa: E731
        lines = [
            f"layer: {s['type']} ({s.get('law', '')}), material {mat['name']} [{mat['status']}], "
            f"damping law {s['damping law']}",
            f"at {self.reference_frequency_hz:.4g} Hz ({self.reference_source}): "
            f"E' = {self.E_ref.real:.4g} Pa, eta = {self.E_ref.imag / self.E_ref.real:.4g}",
            f"  k_x = {self.k_x:.4e} N/m  eta_x = {self.k[0].imag / self.k[0].real:.4g}  c_x = {fmt_c(cx)}",
            f"  k_y = {self.k_y:.4e} N/m  eta_y = {self.k[1].imag / self.k[1].real:.4g}  c_y = {fmt_c(cy)}",
            f"static: deflection {self.static['static_deflection_m']:.4e} m, strain "
            f"{self.static['strain']:.4g} (allowable {self.static['allowable_strain']:g})",
        ]
        for k, v in self.static["static_checks"].items():
            if k not in ("strain", "allowable_strain"):
                lines.append(f"  {k} = {v:.4g}")
        lines.append(
            f"{'mode':>4} {'f_n [Hz]':>10} {'dir':>3} {'E_prime [Pa]':>13} {'eta':>8} "
            f"{'k_x [N/m]':>11} {'k_y [N/m]':>11}"
        )
        for m in self.modes:
            lines.append(
                f"{m['mode']:>4} {m['f_n_hz']:>10.4f} {m['direction']:>3} {m['storage_modulus_pa']:>13.4e} "
                f"{m['loss_factor']:>8.4f} {m['k_x']:>11.4e} {m['k_y']:>11.4e}"
            )
        return "\n".join(lines)

    def plot(self, path=None, ax=None):
        """k'(f) per direction and the loss factors over the band; natural frequencies marked."""
        given = ax
        fig, (ax_k, ax_eta) = plot_axes(given, (2,), lambda f: f.subplots(2, 1, sharex=True), figsize=(8, 6))
        kb = self.k_band
        for j, d in enumerate("xy"):
            ax_k.semilogy(self.f_hz, kb[:, j].real, label=f"k'_{d}", ls="-" if d == "x" else "--")
            ax_eta.plot(
                self.f_hz, kb[:, j].imag / kb[:, j].real, label=f"eta_{d} (layer)", ls="-" if d == "x" else "--"
            )
        ax_eta.plot(self.f_hz, self.E.imag / self.E.real, ":", color="k", label="eta (material)")
        marks: dict[float, list[str]] = {}  # repeated modes (x and y alike) share one mark
        for m in self.modes:
            if self.f_hz[0] <= m["f_n_hz"] <= self.f_hz[-1]:
                key = next((f for f in marks if abs(f - m["f_n_hz"]) <= 1e-6 * f), m["f_n_hz"])
                marks.setdefault(key, []).append(m["direction"])
        for f, dirs in marks.items():
            for ax in (ax_k, ax_eta):
                ax.axvline(f, color="0.6", lw=0.8)
            ax_k.annotate(
                f"{f:.1f} Hz ({', '.join(sorted(set(dirs)))})",
                (f, ax_k.get_ylim()[0]),
                rotation=90,
                fontsize=7,
                va="bottom",
                ha="right",
            )
        ax_k.set_ylabel("storage stiffness k' [N/m]")
        ax_eta.set_ylabel("loss factor [-]")
        ax_eta.set_xlabel("frequency [Hz]")
        for ax in (ax_k, ax_eta):
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=8)
        ax_k.set_title(f"{self.support['type']} layer, material {self.support['material']['name']}")
        return finish_plot(fig, path, given, np.array([ax_k, ax_eta], dtype=object))


def _link_dynamic(link, f_hz) -> np.ndarray:
    """k'(f) + i (Im k(f) + omega c(f)) per direction of the support link: ndarray (nf, 2) complex.

    Its real part is the storage stiffness and its imaginary part over the
    real part the loss factor of the link as assembled, whatever the damping
    law (hysteretic: Im k; viscous: omega c).
    """
    omega = 2 * np.pi * np.asarray(f_hz, dtype=float)
    Z = link.stiffness(omega) + 1j * omega[:, None, None] * link.damping(omega).real
    return np.stack([Z[:, 0, 0], Z[:, 1, 1]], axis=-1)


def layer_report(machine, f_hz=None, reference_frequency_hz: float | None = None) -> LayerResult:
    """The layer of ``machine``: see the module notes.

    Parameters
    ----------
    machine : rbh.machine.Machine
        Its support must be a layer (shear-pad, compression-pad, bushing).
    f_hz : array_like, optional
        Frequencies of the spectrum, Hz (default: 201 points over [frf] fmin-fmax).
    reference_frequency_hz : float, optional
        Where k_x, k_y are reported (default: the first natural frequency).
    """
    layer = machine.support
    if not isinstance(layer, LayerSupport):
        kind = layer.describe().get("type", type(layer).__name__) if hasattr(layer, "describe") else "?"
        raise InputError(
            "support.type", kind, "a layer support (shear-pad, compression-pad or bushing) for 'rbh layer'"
        )
    if f_hz is None:
        f_hz = np.linspace(machine.frf.fmin, machine.frf.fmax, 201)
    f_hz = np.atleast_1d(np.asarray(f_hz, dtype=float))
    if f_hz.size == 0 or not np.all(np.isfinite(f_hz)) or np.any(f_hz < 0):
        raise InputError("f_hz", "frequencies", "finite frequencies >= 0 Hz")
    system = machine.system()
    link = system.link("support")

    res = modal(system)
    modes = []
    if res.modes:
        omega_n = 2 * np.pi * res.f_n_hz
        E_n = layer.material.youngs(omega_n)
        k_n = _link_dynamic(link, res.f_n_hz)
        for j, (m, E, k) in enumerate(zip(res.modes, E_n, k_n, strict=True), 1):
            modes.append(
                {
                    "mode": j,
                    "f_n_hz": m.f_n_hz,
                    "zeta": m.zeta,
                    "direction": _direction(m),
                    "storage_modulus_pa": float(E.real),
                    "loss_factor": float(E.imag / E.real),
                    "k_x": float(k[0].real),
                    "k_y": float(k[1].real),
                    "eta_x": float(k[0].imag / k[0].real),
                    "eta_y": float(k[1].imag / k[1].real),
                }
            )
    if reference_frequency_hz is None:
        if not modes:
            raise InputError(
                "reference_frequency_hz", None, "a reference frequency (the system has no oscillatory mode)"
            )
        f_ref, source = modes[0]["f_n_hz"], "first natural frequency"
    else:
        f_ref, source = float(reference_frequency_hz), "given"
        if not (np.isfinite(f_ref) and f_ref >= 0):
            raise InputError("reference_frequency_hz", reference_frequency_hz, "a frequency >= 0 Hz")
    k_ref = _link_dynamic(link, np.array([f_ref]))[0]
    st = static(system)
    state = st.links["support"]
    static_d = {
        "static_deflection_m": float(np.hypot(*state.deflection)),
        "static_deflection_xy_m": {"x": float(state.deflection[0]), "y": float(state.deflection[1])},
        "static_force_n": {"x": float(state.force[0]), "y": float(state.force[1])},
        "strain": float(state.checks["strain"]),
        "allowable_strain": float(state.checks["allowable_strain"]),
        "strain_exceeds_allowable": bool(state.checks["strain"] > state.checks["allowable_strain"]),
        "static_checks": dict(state.checks),
    }
    E_band = layer.material.youngs(2 * np.pi * f_hz)
    k_band = _link_dynamic(link, f_hz)
    E_ref = complex(layer.material.youngs(2 * np.pi * f_ref)[0])
    return LayerResult(
        f_ref,
        source,
        k_ref,
        E_ref,
        f_hz,
        E_band,
        k_band,
        modes,
        static_d,
        layer.describe(machine.point("support")),
        dict(system.info),
    )
