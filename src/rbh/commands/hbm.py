"""``rbh hbm CONFIG --fmin ... --fmax ... --harmonics H``: nonlinear forced response by harmonic balance."""

from __future__ import annotations

from ..errors import MISSING, InputError
from ..units import parse_quantity
from .common import (
    add_config_arguments,
    add_deprecated_option,
    add_output_arguments,
    emit,
    machine_from_args,
    output_paths,
)


def add_parser(sub):
    p = sub.add_parser(
        "hbm",
        help="nonlinear frequency response (bearing contacts with clearance) by harmonic balance and continuation",
        description="Periodic responses of the model with Hertzian bearing contacts, continued in "
        "frequency through turning points, with Floquet stability, bifurcation flags "
        "and a convergence check in the number of harmonics.  The [nonlinear] section "
        "gives the contact mode, the excitation and the contact constants "
        "(docs/nonlinear.md).",
    )
    add_config_arguments(p)
    p.add_argument(
        "--fmin",
        help="start of the continuation, Hz (default: [frf] fmin, or fmax/100 if that is 0); "
        "in rotating-cage mode the ball-pass frequency",
    )
    p.add_argument("--fmax", help="end of the continuation, Hz (default: [frf] fmax)")
    p.add_argument(
        "--harmonics", type=int, metavar="H", help="harmonics retained (default: [nonlinear] harmonics, else 7)"
    )
    # --contact-mode as in rbh simulate and rbh nonlinear-modes (whose --mode is the number of a linear mode)
    modes = ["frozen", "cage-averaged", "rotating-cage"]
    add_deprecated_option(p, "--mode", "--contact-mode", dest="contact_mode", choices=modes)
    p.add_argument("--contact-mode", choices=modes, help="contact mode (default: [nonlinear] mode)")
    p.add_argument("--subharmonic", type=int, metavar="NU", help="fundamental = excitation / NU (default 1)")
    p.add_argument(
        "--h-check", type=int, metavar="H2", help="harmonics of the convergence check (default 2 H; 0 skips it)"
    )
    p.add_argument(
        "--period-doubling",
        action="store_true",
        help="follow the period-2T branch born at every period doubling (JSON key 'period_doubled_branches')",
    )
    p.add_argument(
        "--branch-points",
        action="store_true",
        help="follow the branch crossing at every branch point (symmetry breaking: the asymmetric "
        "branch; JSON key 'branch_point_branches')",
    )
    p.add_argument("--max-points", type=int, default=5000, help="largest number of continuation points")
    p.add_argument("--step", type=float, help="largest continuation step in scaled arclength (default 0.02)")
    p.add_argument("--min-step", type=float, help="smallest continuation step in scaled arclength (default 1e-6)")
    p.add_argument(
        "--max-angle",
        type=float,
        default=20.0,
        metavar="DEG",
        help="largest turn of the tangent per step, degrees (default 20); corners where contacts "
        "open or close are accepted as kinks whatever this limit",
    )
    p.add_argument("--no-kinks", action="store_true", help="do not accept corners of the branch (kinks)")
    p.add_argument(
        "--no-shooting",
        action="store_true",
        help="stability from the monodromy on the HBM orbit only (no shooting where contacts change)",
    )
    add_output_arguments(
        p,
        "one JSON object on stdout (key 'points', in continuation order)",
        "write the points as CSV",
        "amplitude-frequency curves (stable solid, unstable dashed)",
    )
    p.add_argument(
        "--parameter",
        metavar="KEY=START:END",
        help="continue in a configuration value instead of the frequency, e.g. "
        "nonlinear.clearance='0 um:40 um', load.Q='1 kN:20 kN', forcing.0.amplitude='1 kN:3 kN', "
        "support.thickness='2 mm:4 mm' (needs --frequency)",
    )
    p.add_argument("--frequency", help="the fixed excitation frequency of --parameter, e.g. '61 Hz'")
    p.add_argument("--plot-dof", metavar="DOF", help="DOF whose harmonics are plotted (default: largest response)")
    p.set_defaults(func=run)


def _positive_int(value, option, low=1):
    if value is not None and value < low:
        raise InputError(option, value, f"an integer >= {low}")
    return value


def run(args) -> int:
    from ..nonlinear.model import build_model
    from ..nonlinear.response import follow_period_doublings, frequency_response
    from ..nonlinear.settings import NonlinearSettings

    csv_path, plot_path = output_paths(args)
    _positive_int(args.harmonics, "--harmonics")
    _positive_int(args.subharmonic, "--subharmonic")
    _positive_int(args.h_check, "--h-check", low=0)
    _positive_int(args.max_points, "--max-points", low=2)
    if args.step is not None and not args.step > 0:
        raise InputError("--step", args.step, "a step > 0")
    machine = machine_from_args(args)
    settings = machine.extras.get("nonlinear") or NonlinearSettings()
    if args.parameter is not None or args.frequency is not None:
        return _run_parameter(args, machine, settings, csv_path, plot_path)
    s = machine.frf
    fmax = s.fmax if args.fmax is None else parse_quantity(args.fmax, "--fmax", "frequency", positive=True)
    if args.fmin is None:
        fmin = s.fmin if s.fmin > 0 else fmax / 100
    else:
        fmin = parse_quantity(args.fmin, "--fmin", "frequency", positive=True)
    if fmin == fmax:
        raise InputError("--fmax", fmax, "a frequency different from --fmin")
    model = build_model(machine, mode=args.contact_mode)
    H = args.harmonics or settings.harmonics
    nu = args.subharmonic or settings.subharmonic
    if args.plot_dof is not None:
        model.index(args.plot_dof, "--plot-dof")
    if args.min_step is not None and not args.min_step > 0:
        raise InputError("--min-step", args.min_step, "a step > 0")
    if not 0 < args.max_angle < 90:
        raise InputError("--max-angle", args.max_angle, "an angle in (0, 90) degrees")
    try:
        result = frequency_response(
            model,
            fmin,
            fmax,
            H,
            subharmonic=nu,
            n_time=settings.time_samples,
            h_check=args.h_check,
            max_points=args.max_points,
            step=args.step,
            max_angle_deg=args.max_angle,
            min_step=args.min_step,
            kinks=not args.no_kinks,
            shooting=not args.no_shooting,
        )
    except InputError as exc:
        raise _as_option(exc, args) from None
    if args.period_doubling:
        result = follow_period_doublings(model, result, fmin, fmax, h_check=args.h_check, step=args.step)
    if args.branch_points:
        from ..nonlinear.response import follow_branch_points

        result = follow_branch_points(model, result, fmin, fmax, step=args.step)
    if csv_path:
        result.to_csv(csv_path)
    if plot_path:
        result.plot(plot_path, dof=args.plot_dof)
    emit(result.to_json() if args.json else result.summary())
    if not result.reached_end:
        import sys

        print(
            f"rbh hbm: the continuation did not reach --fmax {fmax:g} Hz: {result.continuation['stopped']} "
            "(the points computed are output; try --max-angle, --min-step or --step)",
            file=sys.stderr,
        )
        return 3
    return 0


def _run_parameter(args, machine, settings, csv_path, plot_path) -> int:
    """``--parameter KEY=START:END --frequency F``: continuation in a configuration value at a fixed frequency."""
    import sys

    from ..nonlinear.parameter import parameter_response, parse_parameter_range

    if args.parameter is None:
        raise InputError("--parameter", MISSING, "KEY=START:END with --frequency (e.g. load.Q='1 kN:20 kN')")
    if args.frequency is None:
        raise InputError("--frequency", MISSING, "the fixed excitation frequency of --parameter, e.g. '61 Hz'")
    for opt, given in (("--fmin", args.fmin), ("--fmax", args.fmax)):
        if given is not None:
            raise InputError(opt, given, "no value with --parameter (the frequency is fixed by --frequency)")
    if args.period_doubling:
        raise InputError("--parameter", args.parameter, "no --period-doubling (frequency continuation only)")
    f_hz = parse_quantity(args.frequency, "--frequency", "frequency", positive=True)
    key, lo, hi, unit = parse_parameter_range(args.parameter)
    H = args.harmonics or settings.harmonics
    if args.plot_dof is not None:
        from ..nonlinear.model import build_model

        build_model(machine, mode=args.contact_mode).index(args.plot_dof, "--plot-dof")
    result = parameter_response(
        machine,
        key,
        lo,
        hi,
        unit,
        f_hz,
        H,
        mode=args.contact_mode,
        n_time=settings.time_samples,
        max_points=args.max_points,
        step=args.step,
        shooting=not args.no_shooting,
        h_check=args.h_check,
        branch_points=args.branch_points,
    )
    if csv_path:
        result.to_csv(csv_path)
    if plot_path:
        result.plot(plot_path, dof=args.plot_dof)
    emit(result.to_json() if args.json else result.summary())
    if not result.reached_end:
        print(
            f"rbh hbm: the continuation did not reach {key} = {hi:g} {unit}: {result.continuation['stopped']}",
            file=sys.stderr,
        )
        return 3
    return 0


#: library parameter -> the CLI option or config key that sets it
_OPTIONS = {
    "harmonics": "--harmonics",
    "h_check": "--h-check",
    "time_samples": "nonlinear.time_samples",
    "fmin": "--fmin",
    "fmax": "--fmax",
    "max_angle_deg": "--max-angle",
    "min_step": "--min-step",
    "subharmonic": "--subharmonic",
}


def _as_option(exc: InputError, args) -> InputError:
    """The library's error with the field named as the user gave it."""
    field = _OPTIONS.get(exc.field, exc.field)
    if exc.field == "harmonics" and args.harmonics is None:
        field = "nonlinear.harmonics"
    return InputError(field, exc.value, exc.expected)
