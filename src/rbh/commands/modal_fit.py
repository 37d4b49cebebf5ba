"""``rbh modal-fit DATA [--band 150:300] [--model-orders 2:40]``: modes from measured FRFs alone (LSCF + LSFD).

DATA is one or more UFF (dataset 58) or CSV FRF files on one frequency
grid.  No model is needed: natural frequencies, damping ratios and residues
come from the data (see :mod:`rbh.identify.modal_fit`); ``--plot`` draws the
stabilisation diagram.  JSON: ``{"modes": [{"f_hz", "zeta", "residue_abs",
...}], "band_hz": [lo, hi], "units": {...}}``.
"""

from __future__ import annotations

from ..errors import InputError
from ..frfdata import MEASURABLE_KINDS
from ..identify.modal_fit import modal_fit
from .common import add_deprecated_option, check_output_path, finish
from .simulate_test import parse_band


def add_parser(sub):
    p = sub.add_parser(
        "modal-fit",
        help="natural frequencies and damping from measured FRFs alone (LSCF)",
        description="Modal parameters (LSCF poles with automatic stabilisation, LSFD residues) from "
        "measured FRFs, without a model; --plot draws the stabilisation diagram.",
    )
    p.add_argument("measured", nargs="+", metavar="DATA", help="measured FRFs: .uff/.unv (dataset 58) or .csv")
    p.add_argument("--band", help="frequency band FMIN:FMAX, Hz (default: the data's range)")
    # --orders are multiples of the running speed in rbh speed; these are the orders of the LSCF model
    add_deprecated_option(p, "--orders", "--model-orders", dest="model_orders")
    p.add_argument(
        "--model-orders", default="2:40", metavar="MIN:MAX", help="LSCF model orders MIN:MAX, even (default 2:40)"
    )
    p.add_argument(
        "--map",
        action="append",
        default=[],
        metavar="FROM=DOF",
        help="model DOF of a UFF node+direction or CSV label, e.g. 2+Y=y_o (labels only; repeatable)",
    )
    p.add_argument(
        "--kind",
        choices=MEASURABLE_KINDS,
        help="kind of FRFs whose file does not say (CSV without unit, UFF ordinate data type 0)",
    )
    p.add_argument("--output", help="model DOF of the response of a generic single-FRF CSV")
    p.add_argument("--input", help="model DOF of the force of a generic single-FRF CSV")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--csv", metavar="FILE", help="write the modes (f_n_hz, zeta, ...) as CSV")
    p.add_argument("--plot", metavar="FILE.png", help="stabilisation diagram")
    p.set_defaults(func=run)


def parse_orders(text: str) -> tuple[int, int]:
    """``"2:40"`` -> (2, 40): even orders, at least three of them."""
    try:
        lo, hi = (int(v) for v in text.split(":"))
    except ValueError:
        raise InputError("--model-orders", text, "MIN:MAX, two even integers, e.g. 2:40") from None
    if lo < 2 or lo % 2 or hi % 2 or hi < lo + 4:
        raise InputError("--model-orders", text, "even orders MIN >= 2 and MAX >= MIN + 4, e.g. 2:40")
    return lo, hi


def run(args) -> int:
    from .fit import read_measured

    paths = (check_output_path(args.csv, "--csv", (".csv",)), check_output_path(args.plot, "--plot", (".png",)))
    lo, hi = parse_orders(args.model_orders)
    band = parse_band(args.band, "--band") if args.band else None
    frfs = read_measured(args.measured, args.map, args.kind, args.output, args.input)
    result = modal_fit(frfs, band, max_order=hi, min_order=lo)
    return finish(result, args, paths)
