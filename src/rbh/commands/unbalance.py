"""``rbh unbalance CONFIG --speed "0:6000 rpm"``: orbits, forces and critical speeds under the residual unbalance."""

from __future__ import annotations

from ..errors import MISSING, InputError
from .common import add_config_arguments, add_output_arguments, finish, machine_from_args, output_paths
from .ranges import SPEED_POINTS, note_speed, parse_speed_range

DEFAULT_POINTS = SPEED_POINTS


def add_parser(sub):
    p = sub.add_parser(
        "unbalance",
        help="unbalance response over speed: orbits, forces, critical speeds",
        description="Steady response to the residual unbalance of [unbalance] (ISO 21940-11 grade, "
        "eccentricity or moment) over a speed range: orbit semi-axes of every node, force "
        "through the bearing and into the foundation, critical speeds with amplification "
        "factor (half-power) and the API 684 separation margin from --operating.",
    )
    add_config_arguments(p)
    p.add_argument("--speed", required=True, help="speed range, e.g. '0:6000 rpm'")
    p.add_argument(
        "--points",
        type=int,
        default=DEFAULT_POINTS,
        help=f"number of speeds from low to high (default {DEFAULT_POINTS})",
    )
    p.add_argument("--operating", help="operating speed band, e.g. '1450:1550 rpm' (margins and verdict)")
    p.add_argument("--orbits", help="speeds whose orbits are drawn and listed, e.g. '1500,3000 rpm' (at most 6)")
    add_output_arguments(
        p,
        "one JSON object on stdout",
        "write the response over speed as CSV",
        "amplitude and foundation force over speed",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np

    from ..analysis.unbalance import MAX_POINTS, unbalance_response
    from ..plausibility import check_speed

    paths = output_paths(args)
    lo, hi = parse_speed_range(args.speed, "--speed", allow_zero=True)
    if not 3 <= args.points <= MAX_POINTS:
        raise InputError("--points", args.points, f"a number of speeds from 3 to {MAX_POINTS}")
    operating = None if args.operating is None else parse_speed_range(args.operating, "--operating", allow_equal=True)
    orbit_speeds = () if args.orbits is None else _speed_list(args.orbits)
    machine = machine_from_args(args)
    spec = machine.extras.get("unbalance")
    if spec is None:
        raise InputError(
            "unbalance",
            MISSING,
            "an [unbalance] section with grade (e.g. 'G6.3'), eccentricity or moment (or --set unbalance.grade=G6.3)",
        )
    result = unbalance_response(
        machine.system(),
        spec,
        np.linspace(lo, hi, args.points),
        operating,
        masses=machine.masses,
        orbit_speeds=orbit_speeds,
    )
    # after the analysis: a speed it refuses is one error line, not a warning before it
    for option, speeds in (("--speed", hi), ("--operating", operating and operating[1]), ("--orbits", orbit_speeds)):
        if speeds:
            check_speed(option, list(speeds) if isinstance(speeds, (list, tuple)) else speeds, machine)
    return finish(result, args, paths)


def _speed_list(text: str) -> list[float]:
    """``"1500,3000 rpm"`` -> rev/s (a unit after the last value applies to all)."""
    from ..units import parse_speed

    parts = [p.strip() for p in text.split(",") if p.strip()]
    if not parts:
        raise InputError("--orbits", text, "speeds separated by commas, e.g. '1500,3000 rpm'")
    unit = parts[-1].lstrip("0123456789.eE+- ")
    out = []
    for p in parts:
        try:
            float(p)
            p = f"{p} {unit}" if unit else p
        except ValueError:
            pass
        out.append(parse_speed(p, "--orbits"))
    note_speed("--orbits", text, out)
    return out
