"""Draw docs/figures/model.svg: the two masses, the bearing, the layer and the DOFs of the 4-DOF model.

    python docs/figures/model_sketch.py            # rewrite docs/figures/model.svg
    python docs/figures/model_sketch.py --check    # exit 1 if the committed file differs

The SVG is written without dates or random ids (``svg.hashsalt`` fixed, no
metadata), so that the same matplotlib produces the same bytes.
"""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, FancyArrowPatch, Rectangle  # noqa: E402

OUT = Path(__file__).with_name("model.svg")


def _spring(ax, x0, y0, x1, y1, n=6, w=0.12, **kw):
    """A zig-zag spring from (x0, y0) to (x1, y1)."""
    import numpy as np

    p0, p1 = np.array([x0, y0]), np.array([x1, y1])
    d = p1 - p0
    length = np.hypot(*d)
    t = d / length
    nrm = np.array([-t[1], t[0]])
    s = np.linspace(0.2, 0.8, 2 * n + 1)
    pts = [p0, p0 + 0.2 * d]
    for j, sj in enumerate(s[1:-1]):
        pts.append(p0 + sj * d + (w if j % 2 == 0 else -w) * nrm)
    pts += [p0 + 0.8 * d, p1]
    xs, ys = zip(*pts, strict=True)
    ax.plot(xs, ys, **kw)


def _dashpot(ax, x0, y0, x1, y1, **kw):
    import numpy as np

    p0, p1 = np.array([x0, y0]), np.array([x1, y1])
    d = p1 - p0
    t = d / np.hypot(*d)
    nrm = np.array([-t[1], t[0]])
    a, b = p0 + 0.4 * d, p0 + 0.55 * d
    ax.plot(*zip(p0, b, strict=True), **kw)
    ax.plot(*zip(p0 + 0.6 * d, p1, strict=True), **kw)
    for s in (-1, 1):
        ax.plot(*zip(a + s * 0.1 * nrm, b + 0.1 * d + s * 0.1 * nrm, strict=True), **kw)
    ax.plot(*zip(a - 0.1 * nrm, a + 0.1 * nrm, strict=True), **kw)
    ax.plot(*zip(b - 0.07 * nrm, b + 0.07 * nrm, strict=True), lw=3, color=kw.get("color", "k"))


def draw():
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.set_aspect("equal")
    ax.axis("off")
    k = dict(color="k", lw=1.2)
    # foundation (hatched ground) under and beside the housing
    ax.add_patch(Rectangle((-3.0, -2.75), 6.0, 0.25, hatch="///", fill=False, lw=0))
    ax.plot([-3.0, 3.0], [-2.5, -2.5], **k)
    ax.add_patch(Rectangle((2.75, -2.5), 0.25, 4.6, hatch="///", fill=False, lw=0))
    ax.plot([2.75, 2.75], [-2.5, 2.1], **k)
    # outer ring + housing m_o (annulus drawn as a box), inner ring + shaft m_i (disc)
    ax.add_patch(Rectangle((-1.2, -1.2), 2.4, 2.4, fc="#d9e4f0", ec="k", lw=1.2))
    ax.add_patch(Circle((0, 0), 0.45, fc="#f3d9c4", ec="k", lw=1.2))
    ax.text(0, 0, "$m_i$", ha="center", va="center", fontsize=11)
    ax.text(-0.72, 0.95, "$m_o$", ha="center", va="center", fontsize=11)
    # bearing K_b, C_b between m_i and m_o (y: downwards, x: rightwards)
    _spring(ax, 0.0, -0.45, 0.0, -1.2, n=4, w=0.09, **k)
    _spring(ax, -0.45, 0.0, -1.2, 0.0, n=4, w=0.09, **k)
    ax.text(0.12, -0.85, "$K_b, C_b$", fontsize=9, va="center")
    # PU layer K_pu, C_pu between m_o and the foundation, in y and in x
    _spring(ax, -0.5, -1.2, -0.5, -2.5, **k)
    _dashpot(ax, 0.5, -1.2, 0.5, -2.5, **k)
    _spring(ax, 1.2, 0.4, 2.75, 0.4, **k)
    _dashpot(ax, 1.2, -0.4, 2.75, -0.4, **k)
    ax.text(-1.45, -1.9, "PU layer\n$K_{pu}, C_{pu}$", fontsize=9, ha="center", va="center")
    ax.text(1.98, 0.85, "$K_{pu}, C_{pu}$", fontsize=9, ha="center")
    # DOFs (absolute displacements from the static equilibrium; +x right, +y up)
    arrow = dict(arrowstyle="-|>", mutation_scale=12, lw=1.4)
    for x0, y0, x1, y1, lab, col, tx, ty in (
        (0.0, 0.0, 0.0, 0.9, "$y_i$", "C3", 0.08, 0.75),
        (0.0, 0.0, 0.9, 0.0, "$x_i$", "C3", 0.6, 0.1),
        (-1.6, 0.0, -1.6, 1.0, "$y_o$", "C0", -1.95, 0.85),
        (-1.2, 1.45, -0.2, 1.45, "$x_o$", "C0", -0.15, 1.38),
    ):
        ax.add_patch(FancyArrowPatch((x0, y0), (x1, y1), color=col, **arrow))
        ax.text(tx, ty, lab, color=col, fontsize=11)
    # static load Q on the shaft, default angle 90 deg from +x: along +y
    ax.add_patch(FancyArrowPatch((0.9, 0.5), (0.9, 1.9), color="k", **arrow))
    ax.text(1.0, 1.6, "static load $Q$\n(default +y)", fontsize=8)
    ax.set_xlim(-3.1, 3.1)
    ax.set_ylim(-2.85, 2.2)
    ax.set_title("planar 4-DOF model, q = [x_i, y_i, x_o, y_o]", fontsize=10)
    return fig


def render() -> bytes:
    plt.rcParams["svg.hashsalt"] = "rbh-model-sketch"
    plt.rcParams["svg.fonttype"] = "path"
    fig = draw()
    buf = io.BytesIO()
    fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None}, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    data = render()
    if args.check:
        same = OUT.is_file() and OUT.read_bytes() == data
        print("up to date" if same else f"{OUT} is out of date: run python {Path(__file__).name}")
        return 0 if same else 1
    OUT.write_bytes(data)
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
