"""Plots of sweep datasets: the first natural frequency and a chosen output over the varied keys."""

from __future__ import annotations

import numpy as np

from ..errors import InputError

__all__ = ["plot_sweep", "variable_2d"]


def variable_2d(ds, name: str):
    """A data variable reduced to the varied dims: the first entry along mode/pair/peak/dof/node/critical,
    the largest over the speeds of the unbalance output."""
    if name not in ds.data_vars:
        raise InputError("plot_var", name, "a variable of the sweep, one of " + ", ".join(ds.data_vars))
    da = ds[name]
    if "speed_hz" in da.dims:
        da = da.max("speed_hz", keep_attrs=True).rename(f"{name} (max over speed)")
    for dim in ("mode", "pair", "peak", "dof", "f_hz", "node", "critical"):
        if dim in da.dims:
            da = da.isel({dim: 0})
    return da


#: Display scales of SI units (factor, unit shown), by the largest |value| drawn: 0.002 m reads as 2 mm.
_SCALES = {
    "m": ((1e-3, 1e6, "um"), (0.1, 1e3, "mm")),
    "m/N": ((1e-3, 1e6, "um/N"),),
    "Pa": ((float("inf"), 1e-6, "MPa"),),
    "N/m": ((float("inf"), 1e-6, "MN/m"),),
    "N": ((float("inf"), 1e-3, "kN"),),
}
#: The least |value| from which the "Pa", "N/m" and "N" scales apply.
_FROM = {"Pa": 1e5, "N/m": 1e5, "N": 1e3}


def display_scale(unit: str, values) -> tuple[float, str]:
    """(factor, unit) in which to draw ``values`` (SI, in ``unit``): mm or um for lengths below 0.1 m, MPa
    for moduli, ...; (1, unit) where no scale applies (or nothing is finite)."""
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v) & (v > 0)]
    if not v.size or unit not in _SCALES:
        return 1.0, unit
    top = float(v.max())
    if top < _FROM.get(unit, 0.0):
        return 1.0, unit
    for below, factor, shown in _SCALES[unit]:
        if top < below:
            return factor, shown
    return 1.0, unit


def _label(da, unit: str | None = None) -> str:
    unit = da.attrs.get("units", "") if unit is None else unit
    extra = []
    for dim in ("mode", "pair", "peak", "dof", "node", "critical"):
        if dim in da.coords and da.coords[dim].ndim == 0:
            extra.append(f"{dim} {da.coords[dim].item()}")
    return f"{da.name}{' (' + ', '.join(extra) + ')' if extra else ''} [{unit}]"


def plot_sweep(ds, variable: str | None = None, path=None, ax=None):
    """Line (one varied key), contour (two keys of a grid) or scatter (paired) plots of f1 and ``variable``.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep's dataset (:func:`rbh.study.sweep.run_sweep`).
    variable : str, optional
        The output drawn beside the first natural frequency (default: the peak
        amplitude, else the support strain).
    path : str or path-like, optional
        Where to save the figure as PNG.
    ax : matplotlib Axes or sequence of Axes, optional
        Draw into these, one per panel: one per drawn variable, in order, then the
        orbits over speed when the dataset has the unbalance output.

    Returns
    -------
    matplotlib.figure.Figure or the given axes
        A new figure, or ``ax`` when given (the matplotlib convention of every ``plot`` in rbh).
    """
    from ..results import finish_plot, plot_axes

    names = ["f_n_hz"] if "f_n_hz" in ds.data_vars else []
    if variable is None:
        defaults = ("peak_amplitude_m_per_n", "support_strain", "unbalance_max_major_m")
        variable = next((v for v in defaults if v in ds.data_vars), None)
    if variable is not None and variable not in names:
        names.append(variable)
    if not names:
        names = [next(iter(ds.data_vars))]
    keys = [k for k in ds.attrs["varied"].split(", ")]
    speed_panel = "unbalance_major_m" in ds.data_vars  # the orbits over speed beside the maps
    panels = len(names) + speed_panel
    given = ax
    fig, axes = plot_axes(
        given,
        (panels,),
        lambda f: f.subplots(1, panels, squeeze=False)[0],
        figsize=(6.5 * panels, 4.5),
    )
    if speed_panel:
        _orbits_over_speed(axes[-1], ds)
    for ax, name in zip(axes[: len(names)], names, strict=True):  # the speed panel, if any, is the last
        da = variable_2d(ds, name)
        k0 = ds[keys[0]]
        fx, ux = display_scale(k0.attrs.get("units", ""), k0.values)
        fz, uz = display_scale(da.attrs.get("units", ""), da.values)
        label = _label(da, uz)
        xlabel = f"{keys[0]} [{ux}]"
        if ds.attrs["mode"] == "grid" and len(keys) == 2:
            k1 = ds[keys[1]]
            fy, uy = display_scale(k1.attrs.get("units", ""), k1.values)
            z = da.transpose(keys[1], keys[0]).values * fz
            cs = ax.contourf(k0.values * fx, k1.values * fy, z, levels=20)
            fig.colorbar(cs, ax=ax, label=label)
            ax.set_ylabel(f"{keys[1]} [{uy}]")
        elif ds.attrs["mode"] == "grid" and len(keys) == 1:
            ax.plot(k0.values * fx, da.values * fz, "-")
            ax.set_ylabel(label)
        else:
            # paired samples or more than two keys: the output against the first key
            x = np.broadcast_to(k0.values, da.shape) if ds.attrs["mode"] == "grid" else k0.values
            ax.plot(np.ravel(x) * fx, np.ravel(da.values) * fz, ".", ms=3)
            ax.set_ylabel(label)
        ax.set_xlabel(xlabel)
        ax.grid(True, alpha=0.3)
        ax.set_title(label.split(" [")[0])
    return finish_plot(fig, path, given, axes)


def _orbits_over_speed(ax, ds) -> None:
    """The unbalance node's orbit over speed: its range over the designs, and the designs of least and most
    worst-case orbit."""
    node = ds.attrs.get("unbalance_node", str(ds.node.values[0]))
    major = ds.unbalance_major_m.sel(node=node)
    flat = major.values.reshape(-1, ds.sizes["speed_hz"]) * 1e6  # designs x speeds, um
    rpm = ds.speed_rpm.values
    worst = np.nanmax(flat, axis=1)
    ax.fill_between(rpm, np.nanmin(flat, axis=0), np.nanmax(flat, axis=0), alpha=0.25, label="range over the designs")
    ax.plot(rpm, flat[int(np.nanargmin(worst))], label="least worst-case orbit")
    ax.plot(rpm, flat[int(np.nanargmax(worst))], label="largest worst-case orbit")
    if "operating_min_rpm" in ds.attrs:
        ax.axvspan(
            ds.attrs["operating_min_rpm"], ds.attrs["operating_max_rpm"], color="g", alpha=0.15, label="operating band"
        )
    top = np.nanmax(flat)
    ax.set_yscale("log")
    if top > 0:  # the response vanishes at rest: five decades below the largest value
        ax.set_ylim(top * 1e-5, top * 3)
    ax.set_xlabel("shaft speed [rpm]")
    ax.set_ylabel(f"orbit semi-major, node {node} [um]")
    ax.set_title(f"unbalance response ({ds.attrs.get('unbalance', '')}), {flat.shape[0]} designs")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
