"""The design-space plot of a :class:`rbh.design.study.DesignResult`."""

from __future__ import annotations

import itertools

import numpy as np

from ..results import finish_plot, plot_axes
from .space import METRIC_KEY


def plot_design_space(result, path=None, ax=None):
    """The design space: critical speeds and the first objective over one continuous variable (two
    panels), else the designs over two variables or the feasible share per category (one panel)."""

    cont = [v for v in result.variables if v.continuous]
    given = ax
    if len(cont) != 1:
        fig, ax = plot_axes(given, (), lambda f: f.subplots(), figsize=(8, 6.5))
        if len(cont) >= 2:
            x, y = result.values[cont[0].key], result.values[cont[1].key]
            ax.scatter(x[~result.feasible], y[~result.feasible], s=6, c="0.7", label="infeasible")
            ax.scatter(x[result.feasible], y[result.feasible], s=6, c="g", label="feasible")
            if result.best is not None:
                ax.plot(x[result.best], y[result.best], "r*", ms=14, label="chosen design")
            ax.set_xlabel(cont[0].key)
            ax.set_ylabel(cont[1].key)
        else:
            ax.bar(
                range(len(result.categories)),
                [result.feasible[result.cat_index == c].mean() for c in range(len(result.categories))],
            )
            ax.set_ylabel("feasible share")
        ax.legend(fontsize=8)
        return finish_plot(fig, path, given, ax)
    key = cont[0].key
    fig, axes = plot_axes(given, (2,), lambda f: f.subplots(2, 1, sharex=True), figsize=(8, 6.5))
    ax1, ax2 = axes
    scale = 1e3 if cont[0].field_name in ("thickness", "length", "width", "inner_radius") else 1.0
    lo, hi = (60 * s for s in result.operating)
    ax1.axhspan(lo, hi, color="b", alpha=0.2, label="operating band")
    colors = itertools.cycle(["C0", "C1", "C2", "C3", "C4", "C5"])
    obj = result.objectives[0]
    for ci, label in enumerate(result.categories):
        color = next(colors)
        idx = np.flatnonzero(result.cat_index == ci)
        idx = idx[np.argsort(result.values[key][idx])]
        x = result.values[key][idx] * scale
        name = ", ".join(f"{v}" for v in label.values()) or "design"
        ncrit = max((len(result.criticals[i] or []) for i in idx), default=0)
        for k in range(ncrit):
            ys = np.array(
                [
                    result.criticals[i][k] if result.criticals[i] and len(result.criticals[i]) > k else np.nan
                    for i in idx
                ]
            )
            ax1.plot(x, ys, color=color, lw=1.2, label=f"critical speeds, {name}" if k == 0 else None)
        y = np.array([np.nan if (v := result._metric_out(obj, i)) is None else v for i in idx])
        ax2.plot(x, y, color=color, label=name)
        feas = result.feasible[idx]
        for a in (ax1, ax2):
            a.fill_between(x, 0, 1, where=feas, color=color, alpha=0.12, transform=a.get_xaxis_transform(), step="mid")
    if result.best is not None:
        xb = result.values[key][result.best] * scale
        for a in (ax1, ax2):
            a.axvline(xb, color="r", ls="--", lw=1, label="chosen design" if a is ax1 else None)
    ax1.set_ylabel("critical speed [rpm]")
    ax1.set_ylim(0, max(3 * hi, ax1.get_ylim()[1] if np.isfinite(ax1.get_ylim()[1]) else 3 * hi))
    ax1.set_ylim(0, 3 * hi)
    ax2.set_ylabel(f"{METRIC_KEY[obj]}")
    if obj in ("foundation_force", "amplitude"):
        ax2.set_yscale("log")
    ax2.set_xlabel(f"{key} [{'mm' if scale == 1e3 else 'SI'}] (shaded: feasible)")
    ax1.legend(fontsize=7, loc="upper right")
    ax2.legend(fontsize=7)
    ax1.set_title("insert design space")
    return finish_plot(fig, path, given, axes)
