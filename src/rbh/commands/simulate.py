"""``rbh transient CONFIG --t-end T [--speed S]``: time integration of the nonlinear model.

``rbh simulate`` is the former name (an alias): "simulate" also named the
synthetic test (``rbh synth-test``).
"""

from __future__ import annotations

from ..errors import InputError
from ..units import parse_quantity
from .common import (
    add_config_arguments,
    add_deprecated_option,
    add_output_arguments,
    finish,
    machine_from_args,
    output_paths,
)


CONTACT_MODES = ("frozen", "cage-averaged", "rotating-cage")


def add_parser(sub):
    p = sub.add_parser(
        "transient",
        aliases=["simulate"],
        help="time integration of the model with Hertzian bearing contacts",
        description="Transient response of the nonlinear model (static load, unbalance at the "
        "shaft speed, [[forcing]] at --forcing-frequency, contacts with clearance and "
        "an orbiting cage), from the static equilibrium or from rest; detects the "
        "steady state of periodic runs and plots time series, orbit and spectrum.",
    )
    add_config_arguments(p)
    p.add_argument("--t-end", required=True, help="duration, s (or with units, e.g. '500 ms')")
    p.add_argument(
        "--speed",
        help="shaft speed: '25 Hz', '1500 rpm', or a run-up 'FROM:TO' (e.g. '5 Hz:60 Hz'); "
        "default [nonlinear] speed, else 0",
    )
    # the contact mode is --contact-mode as in rbh nonlinear-modes (whose --mode is the number of a linear mode)
    add_deprecated_option(p, "--mode", "--contact-mode", dest="contact_mode", choices=CONTACT_MODES)
    p.add_argument("--contact-mode", choices=CONTACT_MODES, help="contact mode (default: [nonlinear] mode)")
    p.add_argument(
        "--forcing-frequency", help="frequency of the [[forcing]] forces, Hz (default: [nonlinear] forcing_frequency)"
    )
    p.add_argument(
        "--initial",
        choices=["static", "rest"],
        default="static",
        help="start from the static equilibrium (default) or from rest at q = 0",
    )
    p.add_argument("--rtol", type=float, default=1e-9, help="relative tolerance of the integrator (default 1e-9)")
    p.add_argument(
        "--method",
        default="DOP853",
        choices=["DOP853", "RK45", "Radau", "BDF", "LSODA"],
        help="scipy integrator (default DOP853; Radau/BDF for very stiff contacts)",
    )
    add_output_arguments(
        p,
        "one JSON object on stdout (steady state, amplitudes, contacts)",
        "write the time series as CSV",
        "time series, orbit, spectrum and contacts",
    )
    p.set_defaults(func=run)


def parse_speed_arg(text: str):
    from ..nonlinear.settings import parse_speed

    from .ranges import note_speed

    if ":" in text:
        a, b = text.split(":", 1)
        speed = (parse_speed(a.strip(), "--speed"), parse_speed(b.strip(), "--speed"))
        note_speed("--speed", text, speed)
        return speed
    speed = parse_speed(text.strip(), "--speed")
    note_speed("--speed", text, (speed,))
    return speed


def run(args) -> int:
    from ..nonlinear.model import build_model
    from ..nonlinear.settings import NonlinearSettings
    from ..nonlinear.transient import simulate

    paths = output_paths(args)
    t_end = parse_quantity(args.t_end, "--t-end", "time", positive=True)
    if not (0 < args.rtol < 1):
        raise InputError("--rtol", args.rtol, "a relative tolerance in (0, 1)")
    speed = parse_speed_arg(args.speed) if args.speed is not None else None
    ff = (
        parse_quantity(args.forcing_frequency, "--forcing-frequency", "frequency", positive=True)
        if args.forcing_frequency is not None
        else None
    )
    machine = machine_from_args(args)
    given_speed = speed
    settings = machine.extras.get("nonlinear") or NonlinearSettings()
    if speed is None:
        speed = settings.speed_hz or 0.0
    if ff is None:
        ff = settings.forcing_frequency_hz
    model = build_model(machine, mode=args.contact_mode)
    result = simulate(
        model, t_end, speed, forcing_frequency_hz=ff, initial=args.initial, rtol=args.rtol, method=args.method
    )
    if given_speed is not None:  # after the analysis: a speed it refuses is one error line
        from ..plausibility import check_speed

        check_speed("--speed", list(given_speed) if isinstance(given_speed, tuple) else given_speed, machine)
    return finish(result, args, paths)
