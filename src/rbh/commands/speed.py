"""``rbh speed CONFIG --speed 1500rpm``: does a running speed sit near a resonance?"""

from __future__ import annotations

from ..errors import InputError
from .common import add_config_arguments, add_output_arguments, finish, machine_from_args, output_paths, parse_margin
from .ranges import speed_option


def add_parser(sub):
    p = sub.add_parser(
        "speed",
        help="separation margins of a running speed from the natural frequencies",
        description="Orders of the running speed (and, for a Hertz bearing, its cage and "
        "ball-pass frequencies) against the damped natural frequencies: separation "
        "margin, amplification factor, force transmitted to the foundation.",
    )
    add_config_arguments(p)
    p.add_argument("--speed", required=True, help="running speed, e.g. '1500 rpm' or '25 Hz'")
    p.add_argument("--orders", default="1,2", help="multiples of the speed to check (default 1,2)")
    p.add_argument(
        "--margin",
        default="15 %",
        help="required separation margin |f_n - f| / f of each excitation f, a fraction or a percentage (default '15 %%'; "
        "a bare number is still read as %% in this release, and is deprecated)",
    )
    add_output_arguments(
        p, "one JSON object on stdout", "write every (excitation, mode) pair as CSV", "interference diagram"
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from ..analysis.speed import speed_check
    from ..plausibility import check_speed

    paths = output_paths(args)
    try:
        orders = [float(o) for o in args.orders.split(",")]
    except ValueError:
        raise InputError("--orders", args.orders, "comma-separated numbers, e.g. 1,2") from None
    margin = parse_margin(args.margin, bare_percent=True)
    speed = speed_option(args.speed, "--speed")
    machine = machine_from_args(args)
    fx, fy = machine.load.vector
    force_dof = "x_i" if abs(fx) > abs(fy) else "y_i"  # along Q (y for no load)
    result = speed_check(
        machine.system(),
        speed,
        orders,
        margin,
        bearing=machine.bearing,
        force_dof=force_dof,
    )
    check_speed("--speed", speed, machine)  # after the analysis: a speed it refuses is one error line
    return finish(result, args, paths)
