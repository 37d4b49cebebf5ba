"""``rbh report CONFIG --out DIR``: one self-contained HTML page with every analysis of a configuration."""

from __future__ import annotations

import sys
from ..errors import InputError
from .common import add_config_arguments, check_output_path, machine_from_args

REPORT_FILE = "report.html"


def add_parser(sub):
    p = sub.add_parser(
        "report",
        help="one self-contained HTML report: parameters, equations, statics, modes, "
        "FRFs, transmissibility, layer, bearing",
        description="Write DIR/report.html: the machine and its parameters with their sources, the "
        "equations of motion (MathML), the static equilibrium, the modes with shape "
        "plots, the FRF and the transmissibility, the layer and the bearing; figures "
        "embedded, nothing loaded from the network when it is viewed.",
    )
    add_config_arguments(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if missing)")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..config import resolve_config
    from ..htmlreport import ReportContext, render_report
    from ..results import atomic_write

    out = check_output_path(args.out, "--out", kind="dir")
    target = out / REPORT_FILE
    if target.is_dir():
        raise InputError("--out", args.out, f"a directory whose {REPORT_FILE} is not a directory")
    text, _ = resolve_config(args.config)
    machine = machine_from_args(args)
    page = render_report(ReportContext(machine, config_text=text, config_name=str(args.config)))
    atomic_write(target, page)  # rendered completely before anything is written
    sys.stderr.write(f"rbh: wrote {target}\n")
    return 0
