"""``rbh fit CONFIG MEASURED --params k_pu,eta,k_b,c_b``: fit physical parameters to measured FRFs.

MEASURED is one or more UFF (dataset 58) or CSV FRF files.  Each FRF is
mapped onto model DOFs: rbh's own files carry them; for others give
``--map 2+Y=y_o --map 1+Y=y_i`` (UFF node+direction or CSV label = DOF);
UFF nodes 1 and 2 default to the model's nodes i and o.
"""

from __future__ import annotations

import warnings
from pathlib import Path

from ..errors import InputError, NumericalWarning, user_stacklevel
from ..identify.fit import WEIGHTS, fit_frfs
from ..identify.measured import MEASURABLE_KINDS, apply_mapping, parse_mapping
from ..identify.parameters import PARAMETERS
from ..units import parse_quantity
from .common import add_config_arguments, check_output_path, emit, machine_from_args
from .simulate_test import parse_band

_DIMENSION = {
    "N/m": "stiffness",
    "N*s/m": "damping",
    "kg": "mass",
    "Pa": "pressure",
    "m^2": "area",
    "m": "length",
    "-": "dimensionless",
}


def add_parser(sub):
    p = sub.add_parser(
        "fit",
        help="fit physical parameters (k_pu, eta, k_b, c_b, ...) to measured FRFs",
        description="Model updating: complex least squares of the model's FRFs against measured "
        "ones, with standard errors, correlations, identifiability checks and the modes "
        "of the fitted model and of the data.",
    )
    add_config_arguments(p)
    p.add_argument("measured", nargs="+", metavar="MEASURED", help="measured FRFs: .uff/.unv (dataset 58) or .csv")
    p.add_argument("--params", required=True, help="comma-separated parameters: " + ", ".join(PARAMETERS))
    p.add_argument("--band", help="frequency band FMIN:FMAX, Hz (default: the data's range)")
    p.add_argument(
        "--weight",
        choices=WEIGHTS,
        default="auto",
        help="auto (coherence when available, else relative), coherence, relative or uniform",
    )
    p.add_argument(
        "--bounds",
        action="append",
        default=[],
        metavar="NAME=LOW:HIGH",
        help="bounds of a parameter, e.g. k_pu=1e7:1e9 or eta=0.01:0.5 (default start/100..start*100)",
    )
    p.add_argument(
        "--start",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help='starting value (default: from CONFIG), e.g. k_pu="6e7 N/m"',
    )
    p.add_argument(
        "--start-from",
        choices=("config", "modes"),
        default="config",
        help="config (default) or modes: scale stiffness and damping parameters so that the starting "
        "model's modes match those identified from the data (LSCF)",
    )
    p.add_argument(
        "--map",
        action="append",
        default=[],
        metavar="FROM=DOF",
        help="model DOF of a UFF node+direction or CSV label, e.g. 2+Y=y_o; FROM=-DOF or --map=-DOF "
        "flips the sign (a sensor mounted the other way round; repeatable)",
    )
    p.add_argument(
        "--kind",
        choices=MEASURABLE_KINDS,
        help="kind of FRFs whose file does not say (CSV without unit, UFF ordinate data type 0)",
    )
    p.add_argument(
        "--no-modal-check",
        action="store_true",
        help="skip the LSCF identification of the measured modes (the cross-check in the report)",
    )
    p.add_argument(
        "--no-force-gain",
        action="store_true",
        help="do not fit a force-channel gain with H1 estimates (see docs/identification.md)",
    )
    p.add_argument("--output", help="model DOF of the response of a generic single-FRF CSV")
    p.add_argument("--input", help="model DOF of the force of a generic single-FRF CSV")
    p.add_argument("--max-nfev", type=int, default=200, help="largest number of model evaluations (default 200)")
    p.add_argument("--plot", metavar="FILE.png", help="overlay of measured and fitted FRFs (magnitude and phase)")
    p.add_argument("--modal-plot", metavar="FILE.png", help="stabilisation diagram of the measured modes")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout (key 'params')")
    p.set_defaults(func=run)


def _value(name: str, text: str, option: str) -> float:
    unit = PARAMETERS[name].unit
    return parse_quantity(text, f"{option} {name}", _DIMENSION[unit], positive=True)


def read_measured(paths, mapping_items, kind=None, output=None, input=None):
    """Measured FRFs from files, mapped onto model DOFs."""
    from ..io.frf_csv import read_frf_csv
    from ..io.uff import DEFAULT_NODES, read_uff

    mapping = parse_mapping(mapping_items)
    frfs = []
    for text in paths:
        path = Path(text)
        if not path.is_file():
            raise InputError("MEASURED", text, "an existing .uff/.unv or .csv FRF file")
        if path.suffix.lower() in (".uff", ".unv", ".uf"):
            got, _ = read_uff(path, kind=kind)
            if not got:
                raise InputError("MEASURED", text, "a UFF file with FRFs (dataset 58, function type 4)")
        else:
            got = read_frf_csv(path, kind=kind, output=output, input=input)
        frfs += [apply_mapping(f, mapping, DEFAULT_NODES) for f in got]
    return frfs


def run(args) -> int:
    plot_path = check_output_path(args.plot, "--plot", (".png",))
    modal_plot = check_output_path(args.modal_plot, "--modal-plot", (".png",))
    names = [n.strip() for n in args.params.split(",") if n.strip()]
    for n in names:
        if n not in PARAMETERS:
            raise InputError("--params", n, "one of " + ", ".join(PARAMETERS))
    bounds = {}
    for item in args.bounds:
        if "=" not in item or ":" not in item.split("=", 1)[1]:
            raise InputError("--bounds", item, "NAME=LOW:HIGH, e.g. k_pu=1e7:1e9")
        n, rng = item.split("=", 1)
        n = n.strip()
        if n not in PARAMETERS:
            raise InputError("--bounds", n, "one of " + ", ".join(PARAMETERS))
        lo, hi = rng.split(":", 1)
        bounds[n] = (_value(n, lo.strip(), "--bounds"), _value(n, hi.strip(), "--bounds"))
    start = {}
    for item in args.start:
        if "=" not in item:
            raise InputError("--start", item, "NAME=VALUE, e.g. k_pu=6e7")
        n, v = (s.strip() for s in item.split("=", 1))
        if n not in PARAMETERS:
            raise InputError("--start", n, "one of " + ", ".join(PARAMETERS))
        start[n] = _value(n, v, "--start")
    band = parse_band(args.band, "--band") if args.band else None
    if args.max_nfev < 1:
        raise InputError("--max-nfev", args.max_nfev, "a positive number of evaluations")
    machine = machine_from_args(args)
    frfs = read_measured(args.measured, args.map, args.kind, args.output, args.input)
    result = fit_frfs(
        machine,
        frfs,
        names,
        band=band,
        weight=args.weight,
        bounds=bounds,
        start=start,
        max_nfev=args.max_nfev,
        start_from=args.start_from,
        measured_modes=not args.no_modal_check,
        force_gain=False if args.no_force_gain else None,
    )
    for reason in result.reasons:
        warnings.warn(f"not identified: {reason}", NumericalWarning, stacklevel=user_stacklevel())
    if plot_path:
        result.plot(plot_path)
    if modal_plot:
        if result.measured_modes is None:
            raise InputError("--modal-plot", args.modal_plot, f"measured modes ({result.measured_modes_error})")
        result.measured_modes.plot(modal_plot)
    emit(result.to_json() if args.json else result.fit_report())
    return 0
