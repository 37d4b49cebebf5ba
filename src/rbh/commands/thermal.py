"""``rbh thermal CONFIG --speed "1500 rpm"``: the steady temperature of the support layer heated by its own loss."""

from __future__ import annotations

from ..units import parse_quantity
from .common import add_config_arguments, add_output_arguments, finish, machine_from_args, output_paths
from .ranges import parse_speed_range, speed_option


def add_parser(sub):
    p = sub.add_parser(
        "thermal",
        help="self-heating of the support layer at a running speed",
        description="Hysteresis loss of the layer under the unbalance response (or a given "
        "vibration amplitude), steady 1-D conduction through its thickness ([thermal]: "
        "conductivity, face temperatures, film coefficients) and the coupled temperature "
        "-> modulus -> response -> loss fixed point; thermal runaway as a verdict.",
    )
    add_config_arguments(p)
    p.add_argument("--speed", required=True, help="running speed, e.g. '1500 rpm'")
    p.add_argument(
        "--amplitude",
        help="a circular vibration amplitude of the housing (e.g. '50 um') instead of the unbalance response",
    )
    p.add_argument(
        "--operating",
        help="operating band, e.g. '1450:1550 rpm' (its top is the service speed of an "
        "unbalance grade; default: --speed)",
    )
    add_output_arguments(
        p, "one JSON object on stdout", "write the fixed-point iterations as CSV", "the fixed-point map T -> F(T)"
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from ..analysis.thermal import self_heating
    from ..plausibility import check_speed

    paths = output_paths(args)
    speed = speed_option(args.speed, "--speed")
    amplitude = (
        None if args.amplitude is None else parse_quantity(args.amplitude, "--amplitude", "length", positive=True)
    )
    top = None if args.operating is None else parse_speed_range(args.operating, "--operating", allow_equal=True)[1]
    machine = machine_from_args(args)
    result = self_heating(machine, speed, amplitude=amplitude, operating_top_hz=top)
    # after the analysis: a speed it refuses is one error line, not a warning before it
    check_speed("--speed", speed, machine)
    if top is not None:
        check_speed("--operating", top, machine)
    return finish(result, args, paths)
