"""``rbh layer CONFIG [--json] [--plot FILE.png]``: the polyurethane support layer in detail.

The band of the spectrum takes ``--fmin/--fmax/--df`` as every other command
(:func:`~rbh.commands.common.add_frequency_arguments`).  Without ``--df`` it
has ``--points`` points (default 201) rather than the [frf] step: k'(f) and
eta(f) are smooth curves of the material law, and the FRF's 0.1 Hz step
would list thousands of spectrum rows to draw them.
"""

from __future__ import annotations

from ..errors import InputError
from ..units import parse_quantity
from .common import (
    add_config_arguments,
    add_frequency_arguments,
    add_output_arguments,
    finish,
    frequencies_from_args,
    machine_from_args,
    output_paths,
)

DEFAULT_POINTS = 201


def add_parser(sub):
    p = sub.add_parser(
        "layer",
        help="stiffness, damping, statics and material of the support layer",
        description="Per-direction stiffness and damping of the support layer at a reference "
        "frequency (default: the first natural frequency), its static deflection, "
        "strain and stress under Q, E' and eta at every natural frequency, and k(f), "
        "eta(f) over the analysis band ([frf] fmin-fmax).",
    )
    add_config_arguments(p)
    p.add_argument(
        "--frequency",
        metavar="F",
        help="reference frequency for k_x, k_y (Hz or with units; default: first natural frequency)",
    )
    add_frequency_arguments(p)
    p.add_argument(
        "--points",
        type=int,
        metavar="N",
        help=f"points of the spectrum from fmin to fmax, instead of a step --df (default {DEFAULT_POINTS})",
    )
    add_output_arguments(
        p,
        "one JSON object on stdout (keys k_x, k_y, static_deflection_m, strain, spectrum, ...)",
        "write the spectrum as CSV",
        "plot k(f) and eta(f) over the band",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np

    from ..analysis.layer import layer_report

    paths = output_paths(args)
    if args.points is not None and args.df is not None:
        raise InputError("--points", args.points, "either --points or --df, not both")
    points = DEFAULT_POINTS if args.points is None else args.points
    if not 2 <= points <= 100_000:
        raise InputError("--points", points, "a number of points from 2 to 100000")
    f_ref = (
        None if args.frequency is None else parse_quantity(args.frequency, "--frequency", "frequency", nonnegative=True)
    )
    machine = machine_from_args(args)
    # the band (and its checks) is the one of every command: --fmin/--fmax, else [frf]
    f_hz = frequencies_from_args(args, machine.frf)
    if args.df is None:
        f_hz = np.linspace(f_hz[0], f_hz[-1], points)
    return finish(layer_report(machine, f_hz, f_ref), args, paths)
