"""``rbh explore CONFIG --out FILE.html``: an interactive design page, self-contained and offline."""

from __future__ import annotations

import sys

from .common import add_config_arguments, check_output_path, machine_from_args, parse_margin


def add_parser(sub):
    p = sub.add_parser(
        "explore",
        help="interactive design page (HTML): sliders for the layer and the speed, "
        "FRF, transmissibility and modes updated live",
        description="Write one HTML file that works offline: sliders for the layer thickness, "
        "modulus, loss factor and area and for the running speed; the FRF, the force "
        "transmissibility and the mode table are recomputed in the browser, with the "
        "operating band and the separation margin.  4-DOF model on a shear-pad layer.",
    )
    add_config_arguments(p)
    p.add_argument("--out", required=True, metavar="FILE.html", help="the page to write")
    p.add_argument(
        "--speed",
        metavar="SPEED",
        help="initial running speed, e.g. '1500 rpm' (a bare number is rev/s, Hz; default: half of [frf] fmax)",
    )
    p.add_argument(
        "--margin",
        default="0.15",
        metavar="M",
        help="required separation margin |f_n - f| / f of the running speed f, a fraction or a percentage (default 0.15 = '15 %%')",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from ..explore import explore_data, render_page
    from ..results import atomic_write
    from ..plausibility import check_speed
    from .ranges import speed_option

    out = check_output_path(args.out, "--out", (".html",))
    margin = parse_margin(args.margin)
    speed_rpm = None if args.speed is None else 60.0 * speed_option(args.speed, "--speed", allow_zero=True)
    machine = machine_from_args(args)
    page = render_page(explore_data(machine, speed_rpm, margin))
    if speed_rpm is not None:  # after the analysis: a speed it refuses is one error line
        check_speed("--speed", speed_rpm / 60.0, machine)
    atomic_write(out, page)
    sys.stderr.write(f"rbh: wrote {out} (open it in a browser; it needs no network)\n")
    return 0
