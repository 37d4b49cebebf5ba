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


def _label(da) -> str:
    unit = da.attrs.get("units", "")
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
    for ax, name in zip(axes, names):
        da = variable_2d(ds, name)
        k0 = ds[keys[0]]
        xlabel = f"{keys[0]} [{k0.attrs.get('units', '')}]"
        if ds.attrs["mode"] == "grid" and len(keys) == 2:
            k1 = ds[keys[1]]
            z = da.transpose(keys[1], keys[0]).values
            cs = ax.contourf(k0.values, k1.values, z, levels=20)
            fig.colorbar(cs, ax=ax, label=_label(da))
            ax.set_ylabel(f"{keys[1]} [{k1.attrs.get('units', '')}]")
        elif ds.attrs["mode"] == "grid" and len(keys) == 1:
            ax.plot(k0.values, da.values, "-")
            ax.set_ylabel(_label(da))
        else:
            # paired samples or more than two keys: the output against the first key
            x = np.broadcast_to(k0.values, da.shape) if ds.attrs["mode"] == "grid" else k0.values
            ax.plot(np.ravel(x), np.ravel(da.values), ".", ms=3)
            ax.set_ylabel(_label(da))
        ax.set_xlabel(xlabel)
        ax.grid(True, alpha=0.3)
        ax.set_title(_label(da).split(" [")[0])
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
