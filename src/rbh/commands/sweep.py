"""``rbh sweep CONFIG --vary KEY=VALUES [...] --out FILE.nc|.zarr``: many variants as one dataset."""

from __future__ import annotations

import json
import sys

from ..errors import MISSING, InputError
from .common import add_config_arguments, add_deprecated_option, check_output_path, emit
from .ranges import SPEED_POINTS as DEFAULT_POINTS


def add_parser(sub):
    p = sub.add_parser(
        "sweep",
        help="evaluate many variants (grid or paired): modes, FRF peaks, static strain",
        description="Vary config keys over a grid (or paired samples) and evaluate every variant "
        "with the batched kernel; write an xarray dataset (netCDF or Zarr).",
    )
    add_config_arguments(p)
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="KEY=VALUES",
        required=True,
        help="a varied key: START:STOP:COUNT[:log] or a comma list, e.g. "
        '--vary support.thickness="1 mm:10 mm:1000" (repeatable)',
    )
    # --combine, not --mode: --mode is the contact mode or a mode number in the nonlinear commands
    add_deprecated_option(p, "--mode", "--combine", dest="combine", choices=("grid", "paired"))
    p.add_argument(
        "--combine",
        choices=("grid", "paired"),
        default="grid",
        help="grid: every combination; paired: the k-th values of every key form design k",
    )
    p.add_argument(
        "--outputs",
        default="modes,peaks,static",
        help="comma list of modes, peaks, static, frf, unbalance (default modes,peaks,static)",
    )
    p.add_argument(
        "--speed",
        help="speed range of the unbalance output, e.g. '0:6000 rpm' (as rbh unbalance; the residual "
        "unbalance is the config's [unbalance])",
    )
    p.add_argument(
        "--points",
        type=int,
        default=None,
        help=f"number of speeds of the unbalance output from low to high (default {DEFAULT_POINTS})",
    )
    p.add_argument(
        "--operating",
        help="operating speed band of the unbalance output, e.g. '1450:1550 rpm' (margins of the critical speeds)",
    )
    p.add_argument(
        "--pair",
        action="append",
        default=[],
        metavar="OUTPUT/INPUT",
        help="DOF pair of the FRF, e.g. y_o/y_i (repeatable; default: the config's [frf])",
    )
    p.add_argument("--out", metavar="FILE", help="write the dataset to FILE.nc (netCDF-4) or FILE.zarr")
    p.add_argument("--chunk", type=int, default=None, metavar="N", help="designs per chunk (default 2000)")
    grp = p.add_mutually_exclusive_group()
    grp.add_argument("--workers", type=int, metavar="N", help="run on a local dask cluster of N processes")
    grp.add_argument("--scheduler", metavar="ADDRESS", help="run on a dask cluster, e.g. tcp://host:8786")
    grp.add_argument(
        "--scheduler-file",
        metavar="FILE",
        help="run on the dask cluster whose scheduler wrote FILE (dask scheduler --scheduler-file FILE)",
    )
    p.add_argument("--plot", metavar="FILE.png", help="line/contour plot of f1 and of --plot-var")
    p.add_argument(
        "--plot-var",
        metavar="NAME",
        help="the second plotted variable (default the first peak amplitude, else the support strain)",
    )
    p.add_argument("--json", action="store_true", help="one JSON object on stdout (ranges of every output)")
    p.set_defaults(func=run)


def _vary(items) -> dict:
    out = {}
    for text in items:
        if "=" not in text:
            raise InputError("--vary", text, 'KEY=VALUES, e.g. support.thickness="1 mm:10 mm:100"')
        key, values = text.split("=", 1)
        key = key.strip()
        if key in out:
            raise InputError("--vary", key, "each key once")
        out[key] = values.strip().strip('"').strip("'")
    return out


def _pairs(items):
    if not items:
        return None
    pairs = []
    for text in items:
        if text.count("/") != 1:
            raise InputError("--pair", text, "OUTPUT/INPUT DOF names, e.g. y_o/y_i")
        o, i = (s.strip() for s in text.split("/"))
        pairs.append((o, i))
    return pairs


def _speeds(args, outputs):
    """(speeds rev/s, operating band or None) of ``--outputs unbalance``, parsed as ``rbh unbalance`` does."""
    import numpy as np

    from ..analysis.unbalance import MAX_POINTS
    from .ranges import parse_speed_range

    options = (("--speed", args.speed), ("--points", args.points), ("--operating", args.operating))
    given = [(o, v) for o, v in options if v is not None]
    if "unbalance" not in outputs:
        if given:
            raise InputError(given[0][0], given[0][1], "only with --outputs unbalance")
        return None, None
    if args.speed is None:
        raise InputError("--speed", MISSING, "a speed range for --outputs unbalance, e.g. '0:6000 rpm'")
    lo, hi = parse_speed_range(args.speed, "--speed", allow_zero=True)
    points = DEFAULT_POINTS if args.points is None else args.points
    if not 3 <= points <= MAX_POINTS:
        raise InputError("--points", points, f"a number of speeds from 3 to {MAX_POINTS}")
    operating = None if args.operating is None else parse_speed_range(args.operating, "--operating", allow_equal=True)
    return np.linspace(lo, hi, points), operating


def summary(ds) -> dict:
    """Ranges of every output over the designs, units beside them."""
    import numpy as np

    out = {}
    for name, da in ds.data_vars.items():
        v = np.asarray(da.values, dtype=float)
        v = v[np.isfinite(v)]
        if v.size:
            out[name] = {"min": float(v.min()), "max": float(v.max()), "units": da.attrs.get("units", "")}
    return out


def run(args) -> int:
    from ..config import parse_override
    from ..study.cluster import client_for
    from ..study.plots import plot_sweep
    from ..study.sweep import CHUNK, plan, run as run_plan, to_dataset, write_dataset

    out_path = None
    if args.out is not None:
        from pathlib import Path

        target = Path(args.out)
        if target.suffix.lower() == ".zarr" and target.is_dir():
            # a Zarr store is a directory: an existing one is replaced (atomically), like a file
            out_path = check_output_path(args.out, "--out", (".zarr",), kind="replaced-dir")
        else:
            out_path = check_output_path(args.out, "--out", (".nc", ".zarr"))
    plot_path = check_output_path(args.plot, "--plot", (".png",))
    if args.chunk is not None and args.chunk < 1:
        raise InputError("--chunk", args.chunk, "an integer >= 1")
    outputs = [o.strip() for o in args.outputs.split(",") if o.strip()]
    speeds, operating = _speeds(args, outputs)
    overrides = [parse_override(text) for text in args.overrides]
    try:
        p = plan(
            args.config, _vary(args.vary), outputs, args.combine, _pairs(args.pair), None, overrides, speeds, operating
        )
        from ..study.chunk import why_design_by_design

        why = why_design_by_design(p)
        if why is not None:  # said once, before the (slower) work starts
            sys.stderr.write(
                f"rbh: note: sweep: the {p.size} designs are built and solved one at a time (not vectorised): {why}\n"
            )
        with client_for(args.workers, args.scheduler, scheduler_file=args.scheduler_file) as client:
            ds = to_dataset(p, run_plan(p, args.chunk or CHUNK, client))
    except InputError as exc:
        if exc.field != "speeds_hz":
            raise
        raise InputError("--speed", exc.value, exc.expected) from None  # the library's name of --speed
    if speeds is not None:
        from ..plausibility import check_speed

        check_speed("--speed", float(speeds[-1]))  # the designs' bearings differ: the bound without a bearing size
    png = None
    if plot_path:
        from ..results import figure_png

        png = figure_png(plot_sweep(ds, args.plot_var))
    if out_path:
        write_dataset(ds, out_path)
    if plot_path:
        from ..results import atomic_write

        atomic_write(plot_path, png)
    info = {
        "analysis": "sweep",
        "designs": p.size,
        "mode": p.mode,
        "varied": {
            k: {"min": float(c.min()), "max": float(c.max()), "count": int(c.size), "units": u}
            for k, c, u in zip(p.keys, p.coords, p.units, strict=True)
        },
        "outputs": summary(ds),
        "out": str(out_path) if out_path else None,
    }
    if args.json:
        emit(json.dumps(info, indent=2))
    else:
        lines = [
            f"sweep of {p.size} designs ({p.mode}) over "
            + ", ".join(
                f"{k} {v['min']:.4g}..{v['max']:.4g} {v['units']} ({v['count']})" for k, v in info["varied"].items()
            )
        ]
        for name, r in info["outputs"].items():
            lines.append(f"  {name:<32} {r['min']:>14.6g} .. {r['max']:<14.6g} {r['units']}")
        if out_path:
            lines.append(f"written: {out_path}")
        emit("\n".join(lines))
    return 0
