"""The files of ``rbh paper --out DIR``: Table 2, Figs. 2-4, results.json, report.md.

Everything is computed first (:func:`rbh.paper.study.run_study`), rendered in
memory, written into a temporary directory beside ``DIR`` and moved into
place at the end, so that an error never leaves a half-written ``DIR``.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import tempfile
from itertools import pairwise
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..results import csv_text, jsonable, new_figure
from .study import PaperStudy, ReadingResult

__all__ = ["FILES", "render", "write_outputs"]

FILES = ("table2.csv", "table2.md", "fig2.png", "fig3.png", "fig4.png", "results.json", "report.md")

#: Written beside FILES: a directory holding it is an earlier output of ``rbh paper``, which a re-run
#: replaces without ``--force`` (so that the README's first command can be run twice).
MARKER = ".rbh-paper"


def _signed(x: float, digits: int) -> str:
    """``x`` with its sign at ``digits`` decimals; a value that rounds to zero is "+0.00", never "-0.00"
    (its sign would be round-off: the report must not change with the machine)."""
    r = round(float(x), digits)
    return f"{(r if r != 0 else 0.0):+.{digits}f}"


def _fmt(v, spec=".4g", none="—"):
    return none if v is None else format(v, spec)


# ----------------------------------------------------------------- Table 2
def _span(values, spec: str) -> str:
    """``"a-b"`` of the smallest and largest value as formatted, or one value when they print alike."""
    lo, hi = format(min(values), spec), format(max(values), spec)
    return lo if lo == hi else f"{lo}-{hi}"


def table_rows(rr: ReadingResult) -> tuple[list[str], list[list]]:
    unit = rr.reading.unit
    header = [
        "case",
        "f_res_hz_rbh",
        "f_res_hz_paper",
        "f_res_diff_pct",
        f"amplitude_rbh [{unit}]",
        f"amplitude_paper [{unit}]",
        "amplitude_diff_pct",
        "shift_pct_rbh",
        "shift_pct_paper",
        "shift_diff_pp",
        "change_pct_rbh",
        "change_pct_paper",
        "change_diff_pp",
        "identified_from",
    ]
    rows = []
    for r in rr.rows:
        e = r.errors()
        rows.append(
            [
                r.case.name,
                r.f_res_hz,
                r.case.f_res_hz,
                e["f_res_pct"],
                r.amplitude,
                r.case.amplitude,
                e["amplitude_pct"],
                r.shift_pct,
                r.case.shift_pct,
                e.get("shift_pp"),
                r.change_pct,
                r.case.change_pct,
                e.get("change_pp"),
                "; ".join(r.used) if r.used else "predicted",
            ]
        )
    return header, rows


def table_markdown(rr: ReadingResult) -> str:
    unit = rr.reading.unit
    lines = [
        f"| case | f_res rbh [Hz] | f_res paper [Hz] | diff [%] | amplitude rbh [{unit}] | "
        f"amplitude paper [{unit}] | diff [%] | shift rbh [%] | shift paper [%] | diff [pp] | "
        "change rbh [%] | change paper [%] | diff [pp] | |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in rr.rows:
        e = r.errors()
        tag = ("identified from: " + ", ".join(r.used)) if r.used else "predicted"
        lines.append(
            f"| {r.case.name} | {r.f_res_hz:.2f} | {r.case.f_res_hz:g} | {_signed(e['f_res_pct'], 2)} | "
            f"{r.amplitude:.3e} | {r.case.amplitude:.3g} | {_signed(e['amplitude_pct'], 1)} | "
            f"{_fmt(r.shift_pct, '+.1f')} | {_fmt(r.case.shift_pct, '+g')} | {_fmt(e.get('shift_pp'), '+.1f')} | "
            f"{_fmt(r.change_pct, '+.1f')} | {_fmt(r.case.change_pct, '+g')} | {_fmt(e.get('change_pp'), '+.1f')} | "
            f"{tag} |"
        )
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------- figures
#: One colour per case of Table 2 (in table order), the same in every figure.
CASE_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b")

#: Where report.md explains why the paper's amplitudes sit far above the curves.
AMPLITUDE_NOTE = (
    "paper's amplitudes (×) lie far above rbh's curves:\nsee report.md, § \"Are the printed amplitudes consistent …\""
)


def case_color(rr: ReadingResult, name: str) -> str:
    """The colour of case ``name``: fixed by its row in Table 2, not by the figure it is drawn in."""
    names = [r.case.name for r in rr.rows]
    return CASE_COLORS[names.index(name) % len(CASE_COLORS)]


def build_figure(rr: ReadingResult, names: list[str], title: str):
    """FRFs of the named cases, log amplitude, rbh's peaks (dots) and the paper's values (crosses).

    Colours are per case (:func:`case_color`); the legend sits outside the axes so that it never
    covers a curve; a note points to the report's section on the paper's amplitudes.
    """
    fig = new_figure(figsize=(10, 4.8))
    ax = fig.subplots()
    kind, unit = rr.reading.kind, rr.reading.unit
    far = False
    for r in rr.rows:
        if r.case.name not in names:
            continue
        far = far or not 0.5 < r.case.amplitude / r.amplitude < 2.0
        color = case_color(rr, r.case.name)
        h = np.abs(r.frf.H[:, 0, 0]) / rr.reading.to_si
        ax.semilogy(r.frf.f_hz, h, color=color, label=f"rbh: {r.case.name}")
        ax.plot([r.f_res_hz], [r.amplitude], "o", color=color)
        ax.annotate(
            f"{r.f_res_hz:.1f} Hz",
            (r.f_res_hz, r.amplitude),
            textcoords="offset points",
            xytext=(5, 4),
            fontsize=8,
            color=color,
        )
        ax.plot(
            [r.case.f_res_hz], [r.case.amplitude], "x", ms=9, mew=2, color=color, label=f"paper Table 2: {r.case.name}"
        )
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"|{kind} y_i / F_y,i| [{unit}]")
    ax.set_title(title, fontsize=10)
    ax.set_xlim(0, 200)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    if far:
        ax.text(1.01, 0.0, AMPLITUDE_NOTE, transform=ax.transAxes, fontsize=7, va="bottom", ha="left", wrap=True)
    fig.tight_layout()
    return fig


_WHO = "shaft driving point y_i / F_y at the shaft"

#: file -> (study -> (case names, title)) of the paper's Figs. 2-4.
FIGURES = {
    "fig2.png": lambda st: (["without PU"], f"Fig. 2: without PU (outer ring fixed), {_WHO}"),
    "fig3.png": lambda st: ([c.name for c in st.table if c.thickness is not None], f"Fig. 3: PU 2, 3, 4 mm, {_WHO}"),
    "fig4.png": lambda st: ([c.name for c in st.table], f"Fig. 4: all cases, {_WHO}"),
}


def figures(study: PaperStudy) -> dict[str, bytes]:
    out = {}
    for name, spec in FIGURES.items():
        buf = io.BytesIO()
        build_figure(study.primary, *spec(study)).savefig(buf, format="png", dpi=110)
        out[name] = buf.getvalue()
    return out


# ----------------------------------------------------------------- results.json
def results_dict(study: PaperStudy) -> dict:
    rr = study.primary
    cases = {}
    for r in rr.rows:
        cases[r.case.name] = {
            "f_res_hz": r.f_res_hz,
            "amplitude": r.amplitude,
            "amplitude_unit": rr.reading.unit,
            "response": "receptance y_i / F_y,i (shaft driving point)",
            "shift_pct": r.shift_pct,
            "change_pct": r.change_pct,
            "identified_from": list(r.used),
            "paper": {
                "f_res_hz": r.case.f_res_hz,
                "amplitude": r.case.amplitude,
                "amplitude_unit": study.meta.get("amplitude_unit", "m/N"),
                "shift_pct": r.case.shift_pct,
                "change_pct": r.case.change_pct,
            },
            "difference": r.errors(),
        }
    return {
        "source": study.meta.get("source"),
        "reading": rr.reading.label,
        "identified": rr.identified.to_dict(),
        "cases": cases,
        "readings": [
            {
                "key": x.reading.key,
                "label": x.reading.label,
                "unit": x.reading.unit,
                "identified": x.identified.to_dict(),
                "cases": {
                    r.case.name: {
                        "f_res_hz": r.f_res_hz,
                        "amplitude": r.amplitude,
                        "errors": r.errors(),
                        "identified_from": list(r.used),
                    }
                    for r in x.rows
                },
            }
            for x in study.readings
        ],
        "checks": study.checks,
        "model": {k: v for k, v in rr.rows[1].frf.info.items()},
    }


# ----------------------------------------------------------------- report.md
def report_markdown(study: PaperStudy) -> str:
    rr = study.primary
    ident = rr.identified
    base = study.base
    ch = study.checks
    L = []
    add = L.append
    add("# rbh paper: the study of Makhmudova, Tursunov & Avazova (2025) reproduced\n")
    add(f"Source: {study.meta.get('source')}.\n")
    add("## What was computed\n")
    add(
        "The planar 4-DOF model of the paper (q = [x_i, y_i, x_o, y_o], eq. 1; matrices from eqs. 2-5; the "
        'layer by eq. 6) for the four cases of Table 2: the outer ring fixed to the foundation ("without PU") '
        "and a polyurethane shear layer k_pu = G A / t of t = 2, 3 and 4 mm.  For each case the receptance of the "
        "shaft, y_i per unit force on the shaft along y (the direction of Q), is swept over 0-200 Hz in 0.1 Hz "
        "steps (as the paper), and its resonance peak is located and refined below the grid step on the model.\n"
    )
    add(
        "The response is the shaft's: with the outer ring fixed the housing does not move in this model, so the "
        'housing accelerometer of the paper\'s test cannot have produced the "without PU" curve; the shaft is '
        "the only response that exists in all four cases.\n"
    )
    add("## Parameters and where they came from\n")
    add("| parameter | value | source |\n|---|---|---|")
    add(f"| m_i | {base.masses['i']:g} kg | paper, Table 1 |")
    add(f"| m_o | {base.masses['o']:g} kg | paper, Table 1 |")
    sp = base.support
    add(f"| E | {sp.E / 1e6:g} MPa | paper, Table 1 |")
    add(f"| ν | {sp.nu:g} | paper, Table 1 |")
    add(f"| G = E/(2(1+ν)) | {sp.G / 1e6:.4g} MPa | eq. 6 |")
    add(f"| η | {ident.eta:g} | paper, Table 1 |")
    add(f"| Q | {base.load.magnitude:g} N along +y | paper, Table 1; direction: text and Fig. 1 (see below) |")
    add("| damping law | c_pu = 2 η k_pu / ω_n, ω_n = √(k_pu/m_o) | eq. 6 as printed; ω_n: docs/model.md |")
    add(f"| k_b | {ident.k_b:.6g} N/m | identified (step 1) |")
    add(f"| c_b | {ident.c_b:.6g} N s/m (ζ_b = {ident.zeta_b:.3g}) | identified (step 1) |")
    add(f"| A | {ident.area:.6g} m² | identified (step 2) |\n")
    add("## Identification: numbers used, procedure\n")
    add("Three of the paper's numbers are used; everything else in Table 2 is predicted:\n")
    for u in ident.used:
        add(f"- {u}")
    add("")
    add(
        "1. *Without PU* the model is m_i on K_b, C_b (one oscillator per direction).  For a receptance peak "
        "at f_p with amplitude |H|max, ζ solves |H|max m ω_p² 2ζ√(1−ζ²)/(1−2ζ²) = 1 (a monotone 1-D root), then "
        "k_b = m_i ω_p²/(1−2ζ²) and c_b = 2ζ√(k_b m_i) — closed form up to that root."
    )
    add(
        "2. *PU 2 mm*: the layer area A is the root of f_res(A) = 68 Hz of the full model (monotone in A; "
        "Brent's method on log A)."
    )
    add(
        "3. The predicted rows are the same model with t = 3 and 4 mm (k_pu ∝ 1/t by eq. 6).  The round trip "
        "(identify from a table rbh generated from known parameters, recover them) is a test of the suite.\n"
    )
    ea = ch["example_area"]
    ex, idn = ea["example"], ea["identified"]
    add(
        "The built-in example (`rbh modal paper`, `examples/paper.toml`) and this study use different areas, "
        f"A = {ex['area_m2']:.4g} m² against {idn['area_m2']:.4g} m², because they fit different things to the "
        f"paper's {ea['target_f_hz']:g} Hz.  The example takes k_b from the rigid 140 Hz, assumes c_b "
        f"({ex['c_b_n_s_per_m']:.4g} N s/m) and puts the *undamped* first natural frequency at "
        f"{ex['undamped_f1_hz']:.2f} Hz; its receptance peaks are then at {ex['peak_y_i_over_y_i_hz']:.2f} Hz "
        f"(shaft, y_i/y_i) and {ex['peak_y_o_over_y_i_hz']:.2f} Hz (housing, y_o/y_i).  This study identifies "
        f"k_b and c_b ({idn['c_b_n_s_per_m']:.4g} N s/m) from the rigid row and puts the *peak of the shaft's "
        f"receptance* at {idn['peak_y_i_over_y_i_hz']:.2f} Hz (undamped: {idn['undamped_f1_hz']:.2f} Hz).  Both "
        'are defensible readings of "the first resonance at 68 Hz"; the areas differ by '
        f"{_signed(100 * (idn['area_m2'] / ex['area_m2'] - 1), 2)} %.\n"
    )
    add("## Table 2: rbh beside the paper\n")
    add(table_markdown(rr))
    add("Differences: rbh − paper; frequencies and amplitudes in %, shifts and changes in percentage points.\n")

    add("## The paper's statements, checked\n")
    add("### Frequency reduction 50-64 %, amplitude growth 67-146 %\n")
    own = ch["paper_percentages"]
    add(
        "The printed percentages follow from the printed rows: "
        + "; ".join(
            f"{o['case']}: shift {_signed(o['shift_pct_from_rows'], 1)} % (printed {o['shift_pct_printed']:+g}), "
            f"change {_signed(o['change_pct_from_rows'], 1)} % (printed {o['change_pct_printed']:+g})"
            for o in own
        )
        + ".  The abstract's \"50-64 %\" is the table's 51-64 %.\n"
    )
    f_pred = [r for r in rr.rows[1:] if not r.used]
    add(
        "rbh predicts the frequencies the paper prints for 3 and 4 mm to "
        + ", ".join(f"{_signed(r.errors()['f_res_pct'], 2)} %" for r in f_pred)
        + ", so its shifts of "
        + ", ".join(f"{_signed(r.shift_pct, 1)} %" for r in rr.rows[1:])
        + " reproduce the claimed 51-64 %.  The amplitude claim does not survive: with η = 0.12 the predicted "
        "amplitude *changes* are "
        + ", ".join(f"{_signed(r.change_pct, 1)} %" for r in rr.rows[1:])
        + " (see the next section).\n"
    )
    add("### k_pu ∝ 1/t\n")
    add("| case | k_pu [N/m] | k_pu·t [N] | f·√t paper [Hz·√mm] | f·√t rbh [Hz·√mm] |\n|---|---:|---:|---:|---:|")
    for x in ch["k_pu_inverse_t"]:
        add(
            f"| {x['case']} | {x['k_pu_n_per_m']:.4e} | {x['k_pu_times_t_n']:.5g} | {x['f_times_sqrt_t_paper']:.2f} | "
            f"{x['f_times_sqrt_t_rbh']:.2f} |"
        )
    add(
        "\nk_pu·t is constant by eq. 6.  The resonance does not scale as 1/√t (f·√t would be constant), "
        "because the mode is the two masses on the bearing and the layer in series, not a mass on the layer; "
        "the paper's own frequencies show the same departure from 1/√t, and rbh's coupled model reproduces "
        "it.  So the paper's frequencies are consistent with its masses, eq. 6 and k_pu ∝ 1/t.\n"
    )
    add("### Are the printed amplitudes consistent with the masses, stiffnesses and η = 0.12?\n")
    amp = ch["amplitudes"]
    pu_rows = [r for r in rr.rows if r.case.thickness]
    pu_amps = [r.amplitude for r in pu_rows]
    pu_frac = [r.amplitude / r.case.amplitude for r in pu_rows]
    add(
        f"No.  Read as receptance in m/N (the printed unit), the rigid case's 5.4e-5 m/N needs a bearing damping "
        f"ratio ζ_b = {amp['zeta_b_needed_for_rigid_amplitude_as_receptance']:.3g} (a resonant magnification of "
        f"{1 / (2 * amp['zeta_b_needed_for_rigid_amplitude_as_receptance']):.0f}); the static compliance 1/k_b is "
        f"{1 / ident.k_b:.3g} m/N.  With η = 0.12 the layer then damps the PU cases so much that their peaks fall "
        f"to {_span(pu_amps, '.2g')} m/N, {_span([100 * f for f in pu_frac], '.2g')} % of the "
        "printed values, and *below* the rigid case's — the opposite of the claimed growth.\n"
    )
    add(
        "What the amplitudes are consistent with, each reading identified from the same numbers (plus one "
        "where said) and the remaining amplitudes predicted:\n"
    )
    add("| reading | ζ_b | η | predicted amplitude error [%] |\n|---|---:|---:|---|")
    for x in amp["readings"]:
        errs = ", ".join(f"{k}: {_signed(v, 1)}" for k, v in x["amplitude_errors_pct"].items())
        add(f"| {x['label']} | {x['zeta_b']:.3g} | {x['eta']:.3g} | {errs} |")
    by_key = {r.reading.key: r for r in study.readings}
    tiny, scaled, mob = by_key["eta-from-amplitude"], by_key["scale-from-amplitude"], by_key["mobility"]

    def predicted(r):
        return ", ".join(
            f"{_signed(x.errors()['amplitude_pct'], 1)} %" for x in r.rows if not x.used and x.case.thickness
        )

    mob_err = [abs(x.errors()["amplitude_pct"]) for x in mob.rows if x.case.thickness]
    add(
        "\nTwo readings fit the four numbers they use and predict the other two amplitudes equally well; "
        "the table cannot tell them apart:\n"
    )
    add(
        f"* **tiny damping, amplitudes in m/N as printed**: η identified from the 2 mm amplitude "
        f"(η = {tiny.identified.eta:.3g}, {0.12 / tiny.identified.eta:.0f} times less than the paper's 0.12) and "
        f"ζ_b = {tiny.identified.zeta_b:.3g}; the 3 and 4 mm amplitudes are predicted to {predicted(tiny)};"
    )
    add(
        f"* **η = 0.12 as printed, amplitudes in another scale**: every printed amplitude is "
        f"{1 / scaled.identified.to_si:.4g} times the receptance in m/N (the scale identified from the 2 mm "
        f"amplitude), with ζ_b = {scaled.identified.zeta_b:.3g} (a plausible bearing damping); the 3 and "
        f"4 mm amplitudes are predicted to {predicted(scaled)}.\n"
    )
    add(
        "No fixed unit reading with η = 0.12 fits all three PU amplitudes (mobility comes closest, within "
        f"{_span(mob_err, '.0f')} %, with ζ_b = {mob.identified.zeta_b:.3g}).  So either the "
        "paper's table was computed with a damping far below what η = 0.12 implies, or its amplitudes are in a "
        "unit or scale other than the printed m/N; either way they cannot be reproduced from its stated "
        "parameters and unit.\n"
    )
    laws = ch["damping_laws"]
    rising = all(
        all(b["zeta_first_mode"] > a["zeta_first_mode"] for a, b in pairwise(rows[1:])) for rows in laws.values()
    )
    zeta_text = "; ".join(
        f"{law}: " + " → ".join(f"{x['zeta_first_mode']:.4f}" for x in rows[1:]) for law, rows in laws.items()
    )
    growth = ", ".join(f"{x['k_pu_n_per_m']:.3g}" for x in ch["k_pu_inverse_t"])
    add(
        'The paper attributes the amplitude growth to "greater energy dissipation per cycle".  More '
        "dissipation lowers a resonance peak.  In the model the first mode's damping ratio "
        + ("*rises*" if rising else "does not fall monotonically")
        + " with t under all three damping laws "
        f"({zeta_text}; 2 → 3 → 4 mm), so the growth of the peak does not come from less damping: it comes "
        f"from the compliance of the softer layer (k_pu = {growth} N/m for 2, 3, 4 mm, ∝ 1/t), which raises "
        "the response more than the added damping lowers it.\n"
    )
    add("### Is c_pu = 2η k_pu/ω_n the dashpot of the loss factor η?\n")
    e = ch["c_pu_energy"]
    add(
        f"No.  Per cycle at ω_n a dashpot dissipates π c ω_n X², a loss factor π η k X².  For the 2 mm case "
        f"(k_pu = {e['k_pu_n_per_m']:.4g} N/m, c_pu = {e['c_pu_n_s_per_m']:.4g} N s/m, ω_n/2π = "
        f"{e['omega_n_hz']:.2f} Hz) the ratio is {e['energy_ratio_viscous_to_loss_factor_at_omega_n']:.6f}: the "
        "paper's law dissipates twice the energy of its loss factor (it is the loss factor 2η, ζ = η).  The "
        'equal-energy dashpot is c = η k/ω_n (`damping = "equivalent-viscous"`).  The three laws, same k_b, '
        "c_b, A:\n"
    )
    add("| law | " + " | ".join(x["case"] for x in ch["damping_laws"]["paper"][1:]) + " |\n|---|---:|---:|---:|")
    for law, rows in ch["damping_laws"].items():
        add(
            f"| {law} | "
            + " | ".join(
                f"{x['f_res_hz']:.2f} Hz, {x['amplitude']:.3e} m/N, ζ₁ = {x['zeta_first_mode']:.4f}" for x in rows[1:]
            )
            + " |"
        )
    add("")
    add("### Which axis Q acts on, and whether it matters\n")
    q = ch["load_Q"]
    add(
        "The text and Fig. 1 put Q along Y; the note under eq. (1) says it acts along x_i.  rbh takes the "
        "direction as an input and defaults to +y (the physical description).  In the linear model Q only sets "
        "the static deflection: the natural frequencies with Q = 9 kN along y, Q = 0 and Q along x differ by "
        f"{q['max_abs_change_hz']:.3g} Hz.  Q matters once K_b comes from Hertz contact, whose stiffness grows "
        "with load.\n"
    )
    hz = ch["load_Q_hertz"]
    add(
        f"With K_b from the Hertz contacts of a real bearing ({hz['bearing']}; `rbh bearing`, docs/bearing.md), "
        "the same machine gives:\n"
    )
    add("| Q [N] | k_xx [N/m] | k_yy [N/m] | without PU: f_n [Hz] | PU 2 mm: f_n [Hz] |\n|---:|---:|---:|---|---|")
    for r in hz["rows"]:
        add(
            f"| {r['Q_n']:g} | {r['k_xx_n_per_m']:.4g} | {r['k_yy_n_per_m']:.4g} | "
            + ", ".join(f"{f:.1f}" for f in r["f_rigid_hz"])
            + " | "
            + ", ".join(f"{f:.1f}" for f in r["f_pu_2mm_hz"])
            + " |"
        )
    rows = {r["Q_n"]: r for r in hz["rows"]}
    q0 = study.base.load.magnitude
    lo, hi = rows[0.5 * q0], rows[2.0 * q0]
    add(
        f"\nHalving or doubling Q changes k_yy by {_signed(100 * (lo['k_yy_n_per_m'] / rows[q0]['k_yy_n_per_m'] - 1), 0)} % "
        f"/ {_signed(100 * (hi['k_yy_n_per_m'] / rows[q0]['k_yy_n_per_m'] - 1), 0)} % (k ∝ Q^(1/3) for balls without "
        "clearance) and the rigid-support resonance in y by "
        f"{_signed(100 * (max(lo['f_rigid_hz']) / max(rows[q0]['f_rigid_hz']) - 1), 1)} % / "
        f"{_signed(100 * (max(hi['f_rigid_hz']) / max(rows[q0]['f_rigid_hz']) - 1), 1)} %; on the 2 mm layer the first "
        f"mode moves only {_signed(100 * (min(lo['f_pu_2mm_hz']) / min(rows[q0]['f_pu_2mm_hz']) - 1), 1)} % / "
        f"{_signed(100 * (min(hi['f_pu_2mm_hz']) / min(rows[q0]['f_pu_2mm_hz']) - 1), 1)} %, because the layer, not "
        "the bearing, is the soft element.  The load direction matters too: a radial load makes the bearing "
        f"anisotropic, k_xx/k_yy = {rows[q0]['k_xx_n_per_m'] / rows[q0]['k_yy_n_per_m']:.2f} at 9 kN — more than "
        'the "slight anisotropy k_bx ≠ k_by" the paper mentions — and the stiff axis is the load\'s.\n'
    )
    q_kb = hz["Q_at_which_6312_has_identified_k_b_n"]
    add(
        f"The k_b identified from the paper's 140 Hz ({ident.k_b:.4g} N/m) is "
        f"{rows[q0]['k_yy_n_per_m'] / ident.k_b:.1f} times softer than a 6312 under 9 kN"
        + (f"; a 6312 is that soft only at Q ≈ {q_kb:.0f} N" if q_kb else "")
        + ".  So the paper's 140 Hz cannot be the shaft on a rolling bearing of this size at this load; its "
        "own caption calls it the first bending mode of the shaft, which a 4-DOF rigid-body model does not "
        "contain.  rbh keeps the paper's number (to reproduce its table) and says so.\n"
    )

    add("### A bonded layer instead of G A / t\n")
    bl = ch["bonded_layers"]
    names = [r["case"] for r in next(iter(bl.values()))]
    add(
        "Eq. 6 is the stiffness of a pad loaded in *shear*.  The same area, material and thicknesses as a layer "
        "bonded to both faces and loaded through its thickness (the usual mounting of a bearing insert) give "
        "(response y_i/F_y, same k_b, c_b, η; thin-layer law, docs/layer.md):\n"
    )
    add("| layer | " + " | ".join(names[1:]) + " |\n|---|" + "---:|" * (len(names) - 1))
    for name, rows in bl.items():
        add(
            f"| {name} | "
            + " | ".join(
                f"{r['f_res_hz']:.1f} Hz ({_signed(r['shift_pct'], 1)} %), k_y = {r['k_pu_y_n_per_m']:.3g} N/m"
                for r in rows[1:]
            )
            + " |"
        )
    layers = list(bl.values())
    ratio = [
        b["k_pu_y_n_per_m"] / s["k_pu_y_n_per_m"]
        for bonded in layers[1:]
        for s, b in zip(layers[0][1:], bonded[1:], strict=True)
    ]
    add(
        f"\nBonded and compressed, the nearly incompressible polymer (ν = 0.49) is {min(ratio):.0f}-"
        f"{max(ratio):.0f} times stiffer than G A / t and its stiffness falls much faster than 1/t; the "
        "resonance then stays within a few per cent of the rigid case's 140 Hz.  The paper's 50-64 % drops "
        "need an insert that works in shear (or is not bonded); with the bonded bushings of its experiment the "
        "measured shifts would have been small.\n"
    )
    return "\n".join(L) + "\n"


# ----------------------------------------------------------------- writing
def render(study: PaperStudy) -> dict[str, bytes]:
    """All files of the output directory, rendered in memory."""
    header, rows = table_rows(study.primary)
    out = {
        "table2.csv": csv_text(header, rows).encode(),
        "table2.md": (
            "# Table 2 reproduced (" + study.primary.reading.label + ")\n\n" + table_markdown(study.primary)
        ).encode(),
        "results.json": (json.dumps(jsonable(results_dict(study)), indent=2) + "\n").encode(),
        "report.md": report_markdown(study).encode(),
    }
    out.update(figures(study))
    return out


def check_out_dir(out: str | os.PathLike, force: bool) -> Path:
    """Refuse a file, the working directory or one of its parents, and a non-empty directory.

    A non-empty directory is replaced when it holds :data:`MARKER` (an
    earlier ``rbh paper`` output), or with ``force``, and only when
    everything in it is a file that ``rbh paper`` writes: nothing else is
    ever deleted.
    """
    given = str(out)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("out", given, "a directory (a file of that name exists)")
    cwd = Path.cwd().resolve()
    if out.resolve() == cwd or out.resolve() in cwd.parents:
        raise InputError("out", given, "a new or empty sub-directory, not the working directory or a parent of it")
    if out.is_dir():
        entries = {p.name for p in out.iterdir()}
        if entries and not force and MARKER not in entries:
            raise InputError(
                "out",
                given,
                "an empty or new directory (it is not empty and has no "
                f"{MARKER} marker of an earlier rbh paper run: `force` replaces "
                "rbh paper's files in it; or choose another `out`)",
            )
        foreign = sorted(entries - set(FILES) - {MARKER})
        if foreign:
            raise InputError(
                "out",
                given,
                "a directory holding only rbh paper's files (it also holds "
                f"{', '.join(foreign[:3])}{' ...' if len(foreign) > 3 else ''}; "
                "`force` replaces nothing else)",
            )
    from ..outputs import check_writable

    # replaced as a whole by a temporary sibling: the parent must take new files (tried, not read off the mode)
    check_writable(out, "out", given, kind="replaced-dir")
    return out


def write_outputs(files: dict[str, bytes], out: str | os.PathLike, force: bool = False) -> Path:
    """Write ``files`` into ``out`` atomically (a temporary sibling directory, renamed by :func:`rbh.outputs.commit`)."""
    from ..outputs import commit, make_parents, write_error

    out = check_out_dir(out, force)
    make_parents(out)  # removed again if the command fails and they stay empty
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    except OSError as exc:  # named by the user's path, not by the temporary
        raise write_error(out, exc) from None
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private; the result is an ordinary directory
        for name, data in files.items():
            (tmp / name).write_bytes(data)
        (tmp / MARKER).write_text(
            "written by rbh paper; a re-run of rbh paper replaces this directory\n", encoding="utf-8"
        )
    except OSError as exc:  # a full disk while writing
        shutil.rmtree(tmp, ignore_errors=True)
        raise write_error(out, exc) from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    # the whole directory replaces an earlier one at once, at the end of the command's outputs transaction
    # (rbh.outputs: on failure or a signal the temporary is removed and the earlier output stays)
    commit(tmp, out)
    return out
