"""``rbh paper --out DIR [--force]``: reproduce the source paper's study (Table 2, Figs. 2-4, report)."""

from __future__ import annotations

from pathlib import Path

from ..progress import Progress
from .common import emit


def add_parser(sub):
    p = sub.add_parser(
        "paper",
        help="reproduce the source paper's study: Table 2, Figs. 2-4, report",
        description="Identify the paper's unknowns (K_b, C_b, A) from three of its numbers, "
        "predict the rest of Table 2, check its statements, and write table2.csv/.md, "
        "fig2-4.png, results.json and report.md into DIR.",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (new or empty)")
    p.add_argument("--force", action="store_true", help="replace a non-empty DIR")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..paper.output import FILES, check_out_dir, render, write_outputs
    from ..paper.study import run_study, study_steps

    check_out_dir(args.out, args.force)  # refuse before any work
    bar = Progress(study_steps() + 1, "rbh paper", enabled=not args.quiet)  # the study, then the rendering
    from ..plausibility import derived_inputs

    with derived_inputs():  # the study's cases are rbh's numbers, not bare user input
        study = run_study(progress=bar)
    files = render(study)
    bar.update(message="rendered tables, figures and report")
    out = write_outputs(files, args.out, args.force)
    bar.done(f"wrote {', '.join(FILES)} to {out}")
    emit(console_summary(study, out))
    return 0


#: The heading of report.md's section that explains the amplitudes (the console points to it).
AMPLITUDE_SECTION = "Are the printed amplitudes consistent with the masses, stiffnesses and η = 0.12?"


def console_summary(study, out) -> str:
    """Table 2 beside the paper, then what the report concludes in two lines and where to read it."""
    rr = study.primary
    unit = rr.reading.unit
    lines = [
        f"Table 2 ({rr.reading.label}); response y_i / F_y,i (shaft receptance, driving point)",
        f"  {'case':<11} {'f_res rbh':>10} {'paper':>7}   {'amplitude rbh':>13} {'paper':>10}  [{unit}]",
    ]
    for r in rr.rows:
        lines.append(
            f"  {r.case.name:<11} {r.f_res_hz:7.2f} Hz {r.case.f_res_hz:7.2f}   {r.amplitude:13.3e} "
            f"{r.case.amplitude:10.3e}" + ("   (identified)" if r.used else "")
        )
    predicted = [r for r in rr.rows if not r.used]
    f_err = max((abs(r.errors()["f_res_pct"]) for r in predicted), default=0.0)
    pu = [r for r in rr.rows if r.case.thickness is not None]
    ratio = [r.amplitude / r.case.amplitude for r in pu]
    lo, hi = f"{100 * min(ratio):.2g}", f"{100 * max(ratio):.2g}"
    share = f"{lo} %" if lo == hi else f"{lo}-{hi} %"
    lines.append(
        f"Conclusion: the paper's frequencies are reproduced (predicted rows within {f_err:.2f} %); its "
        f"amplitudes are not: with eta = {rr.identified.eta:g} the PU peaks are {share} of the printed ones."
    )
    lines.append(
        f'Read why in {Path(out) / "report.md"}, section "{AMPLITUDE_SECTION}"; '
        f"figures {Path(out) / 'fig2.png'} .. fig4.png."
    )
    return "\n".join(lines)
