"""``rbh design CONFIG --operating RANGE --vary KEY=RANGE ...``: choose the insert."""

from __future__ import annotations

import numpy as np

from ..design import parse_constraint, parse_vary, run_design
from ..design.batch import METRICS
from ..design.study import DEFAULT_SPEEDS
from ..errors import InputError
from ..units import parse_quantity
from .common import add_config_arguments, add_output_arguments, finish, machine_from_args, output_paths
from .ranges import parse_speed_range


def add_parser(sub):
    p = sub.add_parser(
        "design",
        help="choose the insert: thickness, material, layer type under constraints",
        description="Evaluate support-layer designs (continuous keys on a grid refined at the "
        "feasibility boundaries and the optimum; categorical keys enumerated) under the "
        "[unbalance] of the config: critical-speed margin from the operating band, force "
        "into the foundation, orbit, static deflection and strain, layer temperature. "
        "Reports the feasible designs, the best (one objective) or the Pareto front (two) "
        "and the constraint that binds each infeasible region. Metrics: " + ", ".join(METRICS) + ".",
    )
    add_config_arguments(p)
    p.add_argument("--operating", required=True, help="operating speed band, e.g. '1450:1550 rpm'")
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="KEY=RANGE|A,B",
        help='a varied key: support.thickness="1 mm:10 mm", support.material=NAME,NAME, '
        "support.type=shear-pad,bushing (repeatable)",
    )
    p.add_argument(
        "--constraint",
        nargs="+",
        action="extend",
        default=[],
        metavar="EXPR",
        help="constraints, e.g. 'margin>=0.2' 'strain<=0.1' 'temperature<=80 degC' 'static_deflection<=0.5 mm'",
    )
    p.add_argument(
        "--objective",
        action="append",
        default=[],
        metavar="METRIC",
        help="objective to minimise (margin is maximised); give two for a Pareto front (default foundation_force)",
    )
    p.add_argument("--speed", help="speed range of the critical-speed search (default 0.02-2.5 x the top of the band)")
    p.add_argument(
        "--points",
        type=int,
        default=DEFAULT_SPEEDS,
        help=f"speeds of the critical-speed search (default {DEFAULT_SPEEDS})",
    )
    p.add_argument("--grid", type=int, default=41, help="initial grid points per continuous variable (default 41)")
    p.add_argument("--refine", type=int, default=12, help="refinement rounds (default 12)")
    p.add_argument(
        "--bushing-radius",
        default="70 mm",
        help="inner radius of a bushing made from another layer type (default 70 mm)",
    )
    add_output_arguments(
        p,
        "one JSON object on stdout",
        "write every evaluated design as CSV",
        "the design space: critical speeds and objective over the first continuous variable",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    paths = output_paths(args)
    operating = parse_speed_range(args.operating, "--operating", allow_equal=True)
    variables = [parse_vary(v) for v in args.vary]
    constraints = [parse_constraint(c) for c in args.constraint]
    objectives = args.objective or ["foundation_force"]
    speeds = None
    if not 20 <= args.points <= 5000:
        raise InputError("--points", args.points, "20 to 5000 speeds")
    if args.speed is not None:
        lo, hi = parse_speed_range(args.speed, "--speed", allow_zero=True)
        speeds = np.linspace(lo, hi, args.points)
    elif args.points != DEFAULT_SPEEDS:
        speeds = np.linspace(0.02 * operating[1], 2.5 * operating[1], args.points)
    radius = parse_quantity(args.bushing_radius, "--bushing-radius", "length", positive=True)
    machine = machine_from_args(args)
    result = run_design(machine, operating, variables, constraints, objectives, speeds, args.grid, args.refine, radius)
    from ..plausibility import check_speed

    # after the analysis: a speed it refuses is one error line, not a warning before it
    check_speed("--operating", operating[1], machine)
    if args.speed is not None:
        check_speed("--speed", speeds[-1], machine)
    return finish(result, args, paths)
