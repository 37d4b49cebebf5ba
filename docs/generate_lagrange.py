"""Regenerate the generated blocks of docs/lagrange.md from the code.

Every block between ``<!-- BEGIN GENERATED name -->`` and
``<!-- END GENERATED name -->`` is produced here by rbh itself (the sympy
derivation of :mod:`rbh.lagrange`, the extended model of :mod:`rbh.extended`
and the core analyses); nothing in them is typed by hand.  The ``[extended]``
section of ``examples/paper_extended.toml`` (between ``# BEGIN GENERATED`` and
``# END GENERATED`` comment lines) is generated the same way.

    PYTHONPATH=src python docs/generate_lagrange.py          # rewrite docs/lagrange.md and the example
    PYTHONPATH=src python docs/generate_lagrange.py --check  # exit 1 if either is out of date

A block counts as up to date when it differs from the computed one only by
numbers within one unit of their last printed digit (another machine's
round-off); the printed digits are chosen to stand far above round-off.

``tests/test_lagrange_doc.py`` runs the check.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

import numpy as np
import scipy.linalg
import sympy as sp

from rbh.analysis.frf import frf
from rbh.analysis.modal import modal
from rbh.config import load_machine
from rbh.bearing.designations import RULES, lookup
from rbh.extended import (
    CAGE_POCKET_FRACTION,
    CAGE_RIBBON_WIDTH,
    CAGE_SHEET,
    CAGE_ZETA,
    DEFAULTS,
    PAPER_BEARING,
    PAPER_DESIGNATION,
    STEEL_DENSITY,
    cage_mass,
    element_set_mass,
    hertz_inner_share,
)
from rbh.lagrange import derive_machine, latex, rotating_ball_set

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "lagrange.md"
EXAMPLE = ROOT / "examples" / "paper_extended.toml"

_BLOCK = re.compile(
    r"(<!-- BEGIN GENERATED (?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- END GENERATED (?P=name) -->)", re.S
)
_TOML_BLOCK = re.compile(
    r"(# BEGIN GENERATED (?P<name>[\w-]+)[^\n]*\n)(?P<body>.*?)(# END GENERATED (?P=name)[^\n]*)", re.S
)


def _g(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}"


def _sci(x: float) -> str:
    """1e7 -> "1e7", 2.5e-3 -> "2.5e-3" (TOML- and pint-readable, as a person writes it)."""
    mantissa, exponent = f"{x:e}".split("e")
    return f"{float(mantissa):g}e{int(exponent)}"


def _pct(x: float) -> str:
    return f"{100 * x:+.3f} %"


def paper():
    return load_machine("paper")


def extended(overrides=()):
    return load_machine(EXAMPLE, overrides)


def _details(summary: str, body: str) -> str:
    return f"<details><summary>{summary}</summary>\n\n{body.rstrip()}\n\n</details>\n"


# ----- derivations -----------------------------------------------------------------
def block_paper_4dof() -> str:
    return derive_machine(paper()).to_markdown()


def block_paper_4dof_numeric() -> str:
    m = paper()
    eq = derive_machine(m)
    num = eq.substitute(eq.values(m.system(), load=m.load))
    return _details(
        "The same derivation with the paper configuration's numbers (<code>rbh equations paper "
        "--numeric --markdown</code>)",
        num.to_markdown(),
    )


def block_full_2x2() -> str:
    return _details(
        "The 4-DOF derivation with general 2&times;2 link matrices (<code>rbh equations paper "
        "--full --markdown</code>)",
        derive_machine(paper(), structure="full").to_markdown(),
    )


def block_rigid() -> str:
    return derive_machine(load_machine("paper", [("support.type", "rigid")])).to_markdown()


def block_extended() -> str:
    return derive_machine(extended()).to_markdown()


# ----- the bearing estimate --------------------------------------------------------
def _cage_dimensions() -> tuple[float, float]:
    """(ribbon width, sheet thickness) of the default cage, m."""
    D = PAPER_BEARING.element_diameter
    return CAGE_RIBBON_WIDTH * D, CAGE_SHEET * D


def _default_cage_damping() -> float:
    return 2 * CAGE_ZETA * math.sqrt(DEFAULTS["cage_k"] * DEFAULTS["m_c"])


def _toml_line(assignment: str, comment: str) -> str:
    """``key = value`` with its comment aligned at column 24, as in the hand-written examples."""
    return f"{assignment:<23} # {comment}"


def _geometry_word(row) -> str:
    """``published`` where the table cites a source for Z and D_w, else ``estimated``."""
    return "published" if str(row.get("internal_geometry", "")).startswith("published") else "estimated"


def extended_section() -> str:
    """The ``[extended]`` and ``[extended.cage]`` sections with the defaults (example and doc)."""
    b, row = PAPER_BEARING, lookup(PAPER_DESIGNATION)
    width, sheet = _cage_dimensions()
    ball_g = element_set_mass(b) / b.Z * 1e3
    m_r, m_c, k = DEFAULTS["m_r"], DEFAULTS["m_c"], DEFAULTS["cage_k"]
    lines = [
        "[extended]",
        f"# The defaults: the {row['designation']} of rbh's bearing table (d = {row['d'] * 1e3:g} mm, "
        f"D = {row['D'] * 1e3:g} mm, B = {row['B'] * 1e3:g} mm;",
        f"# internal geometry {_geometry_word(row).upper()} there: {b.Z} balls of {b.element_diameter * 1e3:.4g} mm on "
        f"d_m = {b.pitch_diameter * 1e3:.4g} mm, f_i = {b.f_inner:g}, f_o = {b.f_outer:g}),",
        '# the bearing that [bearing] model = "hertz", designation = "6312" uses.  See docs/lagrange.md.',
        _toml_line(f'm_r = "{m_r:g} kg"', f"{b.Z} steel balls of {ball_g:.3g} g"),
        _toml_line(
            f'm_c = "{m_c:g} kg"',
            f"pressed-steel cage: 2 ribbons {width * 1e3:.3g} x {sheet * 1e3:.3g} mm "
            f"on the pitch circle, {100 * CAGE_POCKET_FRACTION:g} % pockets",
        ),
        "# K_b, C_b of [bearing] are split between the inner contacts (K_b/s, C_b/s) and",
        "# the outer contacts (K_b/(1-s), C_b/(1-s)): in series they give K_b, C_b back.",
        "# s from the Hertz constants of the two contacts (equal ball loads).",
        f"inner_share = {DEFAULTS['inner_share']:g}",
        "",
        "[extended.cage]",
        "# Ball-pocket contacts carrying the cage with the balls: an order-of-magnitude",
        "# figure (the 0-200 Hz response does not depend on it, docs/lagrange.md).",
        f'k = "{_sci(k)} N/m"',
        f"# c defaults to {100 * CAGE_ZETA:g} % of critical for the cage on k: "
        f"c = 2 * {CAGE_ZETA:g} * sqrt(k m_c) = {_default_cage_damping():.3g} N s/m.",
    ]
    return "\n".join(lines) + "\n"


def block_extended_config() -> str:
    return '```toml\n[model]\ndofs = "extended"\n\n' + extended_section() + "```\n"


def block_bearing_estimate() -> str:
    b, row = PAPER_BEARING, lookup(PAPER_DESIGNATION)
    kb = paper().system().link("bearing").stiffness.constant[0, 0]
    inner, outer = b.contacts
    s_exact = hertz_inner_share(b)
    s = DEFAULTS["inner_share"]
    ext = extended().system()
    c_rc = ext.link("cage").damping.constant[0, 0]
    width, sheet = _cage_dimensions()
    m_ball = element_set_mass(b) / b.Z
    rows = [
        (
            "bearing",
            f"{row['designation']} (`rbh/data/bearings.csv`): d = {row['d'] * 1e3:g} mm, "
            f"D = {row['D'] * 1e3:g} mm, B = {row['B'] * 1e3:g} mm",
        ),
        (
            f"internal geometry ({_geometry_word(row)})",
            f"Z = {b.Z} balls of D_w = {b.element_diameter * 1e3:.4g} mm on d_m = {b.pitch_diameter * 1e3:.4g} mm, "
            f"groove factors f_i = {b.f_inner:g}, f_o = {b.f_outer:g} ("
            + (
                f"the table's rule: {RULES['ball']}"
                if _geometry_word(row) == "estimated"
                else f"source: {row.get('source', '')}"
            )
            + ")",
        ),
        ("one ball", f"rho pi D_w^3 / 6 = {m_ball * 1e3:.4g} g (steel, {STEEL_DENSITY:g} kg/m^3)"),
        ("m_r (ball set)", f"Z m_ball = {element_set_mass(b):.4g} kg -> default **{DEFAULTS['m_r']:g} kg**"),
        (
            "m_c (cage)",
            f"pressed steel, 2 ribbons b = {CAGE_RIBBON_WIDTH:g} D_w = {width * 1e3:.3g} mm wide, "
            f"t = {CAGE_SHEET:g} D_w = {sheet * 1e3:.3g} mm thick on the pitch circle, "
            f"{100 * CAGE_POCKET_FRACTION:g} % punched out: rho 2 pi d_m b t (1 - {CAGE_POCKET_FRACTION:g}) "
            f"= {cage_mass(b):.4g} kg -> default **{DEFAULTS['m_c']:g} kg** "
            f"({cage_mass(b) / element_set_mass(b):.2f} m_r)",
        ),
        (
            "inner contact",
            f"R_x = {inner.R_x * 1e3:.4g} mm, R_y = {inner.R_y * 1e3:.4g} mm: K_in = {inner.constant:.4g} N/m^1.5",
        ),
        (
            "outer contact",
            f"R_x = {outer.R_x * 1e3:.4g} mm, R_y = {outer.R_y * 1e3:.4g} mm: K_out = {outer.constant:.4g} N/m^1.5",
        ),
        ("compliance share s", f"K_out^(2/3) / (K_in^(2/3) + K_out^(2/3)) = {s_exact:.4f} -> default **{s:g}**"),
        (
            "contact stiffnesses",
            f"K_ir = K_b / s = {kb / s:.5g} N/m, K_ro = K_b / (1 - s) = {kb / (1 - s):.5g} N/m "
            f"(K_b = {kb:.5g} N/m; in series: "
            f"{1 / (s / kb + (1 - s) / kb):.5g} N/m)",
        ),
        (
            "cage coupling",
            f"k_rc = {_sci(DEFAULTS['cage_k'])} N/m, c_rc = 2 {CAGE_ZETA:g} sqrt(k_rc m_c) = {c_rc:.4g} N s/m",
        ),
    ]
    lines = ["| quantity | estimate |", "|---|---|"] + [f"| {a} | {b_} |" for a, b_ in rows]
    m = paper()
    added = DEFAULTS["m_r"] + DEFAULTS["m_c"]
    ratio = inner.constant / outer.constant
    which = "softer" if s_exact > 0.5 else "stiffer"
    lines += [
        "",
        f'* m_r and m_c are *not* part of the paper\'s m_i and m_o (those are "shaft + inner ring" and '
        f'"outer ring + housing"), so the extended model adds {added:.3g} kg to the '
        f"{m.masses['i'] + m.masses['o']:g} kg assembly.",
        f"* K_in / K_out = {ratio:.3f}: the inner contact is the {which} one (R_x = "
        f"{inner.R_x * 1e3:.4g} mm on the convex inner raceway against {outer.R_x * 1e3:.4g} mm on the "
        f"concave outer one, R_y = {inner.R_y * 1e3:.4g} and {outer.R_y * 1e3:.4g} mm across the grooves), "
        f"so s = {s_exact:.3f}{', almost an even split' if abs(s_exact - 0.5) < 0.05 else ''}.",
    ]
    return "\n".join(lines) + "\n"


# ----- rotational DOFs ---------------------------------------------------------------
def block_rotation() -> str:
    even = rotating_ball_set(8)
    gap = rotating_ball_set(8, spacing=[2 * sp.pi * j / 8 for j in range(7)])
    out = [
        "Kinetic energy of 8 evenly spaced balls orbiting at $\\theta(t)$ and spinning at $\\psi(t)$ "
        "around the ring centre $(x_r, y_r)$ (exact, before any linearisation):",
        "",
        "$$",
        f"T = {latex(even['T'])}",
        "$$",
        "",
        "Lagrange's equations for $x_r$, $y_r$, $\\theta$, $\\psi$ (left-hand sides):",
        "",
        "$$",
        r"\begin{aligned}",
        rf"x_r:&\quad {latex(even['x'])} \\ y_r:&\quad {latex(even['y'])} \\",
        rf"\theta:&\quad {latex(even['theta'])} \\ \psi:&\quad {latex(even['psi'])}",
        r"\end{aligned}",
        "$$",
        "",
        "The same with one ball missing (7 balls at the 8 positions less one):",
        "",
        "$$",
        r"\begin{aligned}",
        rf"x_r:&\quad {latex(gap['x'])} \\ \theta:&\quad {latex(gap['theta'])}",
        r"\end{aligned}",
        "$$",
    ]
    return "\n".join(out) + "\n"


# ----- folding: extended vs 4-DOF ----------------------------------------------------------
F_TABLE = np.array([1, 5, 10, 20, 50, 60, 65, 68, 70, 80, 100, 150, 200.0])
EPS_ROWS = (1e-2, 1e-4)


def _h(machine, f, inp, out):
    return frf(machine.system(), inp, out, f)[out, inp]


def block_agreement() -> str:
    m4, me = paper(), extended()
    rows = [
        "| f [Hz] | \\|ΔH\\|/\\|H\\| y_i/y_i | \\|ΔH\\|/\\|H\\| y_o/y_i | Δ\\|H\\|/\\|H\\| y_o/y_i |",
        "|---:|---:|---:|---:|",
    ]
    d = {}
    for inp, out in (("y_i", "y_i"), ("y_i", "y_o")):
        h4, he = _h(m4, F_TABLE, inp, out), _h(me, F_TABLE, inp, out)
        d[out] = (np.abs(he - h4) / np.abs(h4), (np.abs(he) - np.abs(h4)) / np.abs(h4))
    for j, f in enumerate(F_TABLE):
        rows.append(f"| {f:g} | {d['y_i'][0][j]:.2e} | {d['y_o'][0][j]:.2e} | {d['y_o'][1][j]:+.2e} |")
    fine = np.arange(0, 200.0001, 0.1)
    p4 = frf(m4.system(), "y_i", "y_o", fine).peaks()[0]
    pe = frf(me.system(), "y_i", "y_o", fine).peaks()[0]
    # first-order (Rayleigh) estimate: the ball set and cage ride on the 4-DOF mode, x_r = (1 - s) x_i + s x_o
    s = DEFAULTS["inner_share"]
    mode = modal(m4.system()).undamped[0]
    sys4 = m4.system()
    phi = np.array([mode.shape[dof] for dof in sys4.dofs])
    direction = "y" if abs(mode.shape["y_i"]) > abs(mode.shape["x_i"]) else "x"
    ui, uo = mode.shape[f"{direction}_i"], mode.shape[f"{direction}_o"]
    ur = (1 - s) * ui + s * uo
    dm = (DEFAULTS["m_r"] + DEFAULTS["m_c"]) * ur**2
    est = mode.f_hz * (1 - 0.5 * dm / (phi @ sys4.M @ phi))
    und_e = modal(me.system()).undamped[0].f_hz
    # massless limit
    eps_rows, eps_rows_values = [], []
    # steps where the difference (~1e-4 and ~1e-6) stands far above round-off (~1e-9 on any machine), so the
    # printed digits are the physics, not the floating-point arithmetic of one machine
    for eps in EPS_ROWS:
        tiny = extended([("extended.m_r", DEFAULTS["m_r"] * eps), ("extended.m_c", DEFAULTS["m_c"] * eps)])
        h4, ht = _h(m4, fine[1:], "y_i", "y_o"), _h(tiny, fine[1:], "y_i", "y_o")
        eps_rows_values.append(np.max(np.abs(ht - h4) / np.abs(h4)))
        eps_rows.append(f"| {eps:g} | {eps_rows_values[-1]:.2e} |")
    # the prose numbers: low-frequency agreement, its f^2 growth, the largest difference, the peak shift
    low = F_TABLE <= 20
    worst_low = max(d["y_i"][0][low].max(), d["y_o"][0][low].max())
    growth = d["y_o"][0][F_TABLE <= 10] / F_TABLE[F_TABLE <= 10] ** 2
    h4f, hef = _h(m4, fine[1:], "y_i", "y_o"), _h(me, fine[1:], "y_i", "y_o")
    worst = np.max(np.abs(hef - h4f) / np.abs(h4f))
    zeta = modal(sys4).modes[0].zeta
    added = DEFAULTS["m_r"] + DEFAULTS["m_c"]
    eps_ratio = float(eps_rows_values[0] / eps_rows_values[1])
    prose = (
        f"Below 20 Hz the models agree to {worst_low:.1e} or better, and the difference grows as f² "
        f"(|ΔH|/|H| / f² of y_o/y_i varies by {100 * (growth.max() / growth.min() - 1):.1f} % over 1–10 Hz: "
        f"it is the inertia of the {added:.3g} kg ball set and cage, ω²Δm, against the static stiffness).  "
        f"Near the {p4.f_hz:.0f} Hz resonance the extra mass lowers the resonance by "
        f"{100 * (1 - pe.f_hz / p4.f_hz):.2f} % — the first-order perturbation estimate with the ball set riding "
        f"on the 4-DOF mode shape predicts the undamped frequency to {abs(est - und_e) / und_e:.0e} "
        f"relative — and the FRFs "
        f"there differ by up to {100 * worst:.1f} % because a {p4.f_hz - pe.f_hz:.2f} Hz shift of a peak with "
        f"ζ ≈ {100 * zeta:.1f} % moves its flank; the peak height changes by "
        f"{100 * abs(pe.amplitude / p4.amplitude - 1):.2f} %.  With the masses scaled down the difference "
        f"vanishes linearly (massless-limit rows: ε × {EPS_ROWS[1] / EPS_ROWS[0]:g} divides it by {eps_ratio:.0f}): "
        f"the folding is exact "
        f"in that limit."
    )
    out = (
        rows
        + [
            "",
            "Resonance of y_o/y_i (refined peak, 0.1 Hz grid):",
            "",
            "| model | peak f [Hz] | peak \\|H\\| [m/N] |",
            "|---|---:|---:|",
            f"| 4-DOF | {p4.f_hz:.4f} | {p4.amplitude:.5e} |",
            f"| extended | {pe.f_hz:.4f} | {pe.amplitude:.5e} |",
            f"| change | {_pct(pe.f_hz / p4.f_hz - 1)} | {_pct(pe.amplitude / p4.amplitude - 1)} |",
            "",
            f"First undamped mode: 4-DOF {mode.f_hz:.4f} Hz; extended {und_e:.4f} Hz; first-order estimate "
            f"with the ball set and cage riding on the 4-DOF mode ($x_r = (1-s)x_i + s x_o$, "
            f"$f \\approx f_4 (1 - \\tfrac12 \\Delta m\\, u_r^2 / \\phi^T M \\phi)$) {est:.4f} Hz "
            f"(differs from the extended model by {abs(est - und_e) / und_e:.1e} relative).",
            "",
            "Massless limit: m_r and m_c scaled by ε, largest relative FRF difference y_o/y_i over 0.1–200 Hz:",
            "",
            "| ε | max \\|ΔH\\|/\\|H\\| |",
            "|---:|---:|",
        ]
        + eps_rows
        + ["", prose]
    )
    return "\n".join(out) + "\n"


# ----- modes ---------------------------------------------------------------------------
def _clamped_ring_cage(system) -> np.ndarray:
    """Undamped frequencies (Hz) of ball set + cage with i and o held still (x direction)."""
    k = {name: system.link(name).stiffness(0.0)[0].real[0, 0] for name in ("inner-contact", "outer-contact", "cage")}
    K = np.array([[k["inner-contact"] + k["outer-contact"] + k["cage"], -k["cage"]], [-k["cage"], k["cage"]]])
    M = np.diag([system.masses["r"], system.masses["c"]])
    return np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)) / (2 * np.pi)


def block_modes() -> str:
    lines, results = [], {}
    for label, over in (("on the 2 mm PU layer", []), ('rigid support ("without PU")', [("support.type", "rigid")])):
        r4 = modal(load_machine("paper", over).system())
        me = extended(over)
        re_ = modal(me.system())
        est = _clamped_ring_cage(me.system())
        und = sorted(u.f_hz for u in re_.undamped)[::2]
        lines += [
            f"**{label}** (one line per x/y pair: the model is isotropic, every mode is double):",
            "",
            "| mode | dominant | extended f_n [Hz] | extended ζ | 4-DOF f_n [Hz] | 4-DOF ζ | in 0–200 Hz | "
            "ball set + cage alone, i and o held [Hz] |",
            "|---|---|---:|---:|---:|---:|:---:|---:|",
        ]
        system_modes = iter(r4.modes[::2])
        for j, m in enumerate(re_.modes[::2]):
            node = max(m.shape, key=lambda d: abs(m.shape[d])).split("_")[1]
            if node in ("i", "o"):
                a = next(system_modes)
                four, ref = f"{a.f_n_hz:.4f} | {a.zeta:.4f}", "–"
            else:
                four = "– | –"
                ref = f"{min(est, key=lambda e: abs(e - und[j])):.5g} (extended, undamped: {und[j]:.5g})"
            name = {"i": "shaft", "o": "housing", "r": "ball set", "c": "cage"}[node]
            lines.append(
                f"| {j + 1} | {name} | {m.f_n_hz:.4f} | {m.zeta:.4f} | {four} | "
                f"{'yes' if m.f_n_hz <= 200 else 'no'} | {ref} |"
            )
        lines.append("")
        results[label] = (r4, re_, me)
    # the prose numbers
    (r4, re_, me), (r4r, re_r, _) = results.values()
    masses = me.system().masses
    heavier = (
        min(masses["i"], masses["o"]) / max(masses["r"], masses["c"]),
        max(masses["i"], masses["o"]) / min(masses["r"], masses["c"]),
    )
    shifts = [
        abs(a.f_n_hz / b.f_n_hz - 1)
        for a4, ae in ((r4, re_), (r4r, re_r))
        for a, b in zip(_system_modes(ae), a4.modes, strict=True)
    ]
    system_f = ", ".join(f"{m.f_n_hz:.0f}" for m in r4.modes[::2])
    cage, ball = _added_mode(re_, "c"), _added_mode(re_, "r")
    in_band = sum(m.f_n_hz <= 200.0 for m in re_.modes) - sum(m.f_n_hz <= 200.0 for m in r4.modes)
    in_band += sum(m.f_n_hz <= 200.0 for m in re_r.modes) - sum(m.f_n_hz <= 200.0 for m in r4r.modes)
    zeta_b = modal(load_machine("paper", [("support.type", "rigid")]).system()).modes[0].zeta
    f140 = r4r.modes[0].f_n_hz
    k_r = sum(me.system().link(n).stiffness(0.0)[0].real[0, 0] for n in ("inner-contact", "outer-contact"))
    f_r = math.sqrt(k_r / masses["r"]) / (2 * math.pi)
    verdict = "**none falls in 0–200 Hz.**" if in_band == 0 else f"**{in_band // 2} pair(s) fall in 0–200 Hz.**"
    lines += [
        f"Ball set and cage are {heavier[0]:.0f}–{heavier[1]:.0f} times lighter than the shaft and the "
        f"housing.  The system modes ({system_f} Hz on the 2 mm layer; {f140:.0f} Hz rigid) move "
        f"by at most {100 * max(shifts):.2f} %.  The two added pairs — the cage on its pocket contacts at "
        f"{cage.f_n_hz / 1e3:.2g} kHz and the ball set between the raceways at {ball.f_n_hz / 1e3:.2g} kHz — lie "
        f"{cage.f_n_hz / 200:.0f} and {ball.f_n_hz / 200:.0f} times above the upper end of the paper's "
        f"0–200 Hz band; {verdict}  The ball-set mode is heavily damped (ζ = {ball.zeta:.2f}): C_b split "
        f"with the stiffness keeps c/k of the bearing, so the {100 * zeta_b:.0f} % of critical assumed for the "
        f"{f140:.0f} Hz rigid-support mode becomes {100 * zeta_b:.0f} % × f_r / {f140:.0f} Hz = "
        f"{100 * zeta_b * f_r / f140:.0f} % for the ball set on its contacts alone "
        f"(f_r = √((k_ir + k_ro)/m_r)/2π = {f_r:.0f} Hz); the cage coupling adds stiffness with a smaller "
        f"c/k and brings it to the table's value.",
        "",
    ]
    return "\n".join(lines)


def _system_modes(result):
    """Modes dominated by the shaft or the housing."""
    return [m for m in result.modes if max(m.shape, key=lambda d: abs(m.shape[d])).split("_")[1] in ("i", "o")]


def _added_mode(result, node):
    """The first mode dominated by node r or c."""
    return next(m for m in result.modes if max(m.shape, key=lambda d: abs(m.shape[d])).split("_")[1] == node)


def block_cage_sensitivity() -> str:
    fine = np.arange(0.1, 200.0001, 0.1)
    base = extended()
    h0 = _h(base, fine, "y_i", "y_o")
    rows = [
        "| k_rc [N/m] | cage mode f_n [Hz] | max \\|ΔH\\|/\\|H\\| y_o/y_i, 0.1–200 Hz (vs k_rc = 1e7) |",
        "|---:|---:|---:|",
    ]
    for k in (1e6, 1e7, 1e8):
        m = extended([("extended.cage.k", f"{k:g} N/m")])
        cage = [
            mm
            for mm in modal(m.system()).modes
            if abs(abs(mm.shape["x_c"]) - 1.0) < 1e-9 or abs(abs(mm.shape["y_c"]) - 1.0) < 1e-9
        ]
        h = _h(m, fine, "y_i", "y_o")
        rows.append(f"| {k:.0e} | {cage[0].f_n_hz:.5g} | {np.max(np.abs(h - h0) / np.abs(h0)):.2e} |")
    m_c = DEFAULTS["m_c"]
    k200 = (2 * math.pi * 200) ** 2 * m_c
    rows += [
        "",
        f"The cage mode (the cage on k_rc, the ball set held by the much stiffer contacts) stays above "
        f"200 Hz for k_rc > (2π·200 Hz)² m_c = {k200:.3g} N/m: only a practically free-floating cage "
        f"would bring a cage mode into the band.",
    ]
    return "\n".join(rows) + "\n"


def block_hertz_bearing() -> str:
    path = EXAMPLE.parent / "bearing_6312.toml"
    m = load_machine(path, [("model.dofs", "extended")])
    system = m.system()
    rb = m.bearing.rolling
    info = system.info["extended"]
    kb = m.bearing.link(m).stiffness.constant
    ki = system.link("inner-contact").stiffness.constant
    ko = system.link("outer-contact").stiffness.constant
    modes = modal(system).modes
    four = modal(load_machine(path).system()).modes
    rows = [
        "| quantity | value |",
        "|---|---|",
        f'| bearing geometry (`[bearing] designation = "6312"`) | Z = {rb.Z} × D = {rb.element_diameter * 1e3:g} mm, '
        f"d_m = {rb.pitch_diameter * 1e3:g} mm, f_i = {rb.f_inner:g}, f_o = {rb.f_outer:g} |",
        f"| m_r ({info['sources']['m_r']}) | {info['m_r_kg']:.4g} kg |",
        f"| m_c ({info['sources']['m_c']}) | {info['m_c_kg']:.4g} kg |",
        f"| s ({info['sources']['inner_share']}) | {info['inner_share']:.4f} |",
        f"| K_b (Hertz, 9 kN) k_xx, k_yy | {kb[0, 0]:.4g}, {kb[1, 1]:.4g} N/m |",
        f"| K_ir k_xx, k_yy | {ki[0, 0]:.4g}, {ki[1, 1]:.4g} N/m |",
        f"| K_ro k_xx, k_yy | {ko[0, 0]:.4g}, {ko[1, 1]:.4g} N/m |",
        "| modes f_n [Hz], 4-DOF | " + ", ".join(f"{x.f_n_hz:.2f}" for x in four) + " |",
        "| modes f_n [Hz], extended | " + ", ".join(f"{x.f_n_hz:.2f}" for x in modes) + " |",
    ]
    return "\n".join(rows) + "\n"


BLOCKS = {
    "paper-4dof": block_paper_4dof,
    "paper-4dof-numeric": block_paper_4dof_numeric,
    "full-2x2": block_full_2x2,
    "rigid": block_rigid,
    "extended": block_extended,
    "extended-config": block_extended_config,
    "bearing-estimate": block_bearing_estimate,
    "rotation": block_rotation,
    "agreement": block_agreement,
    "modes": block_modes,
    "cage-sensitivity": block_cage_sensitivity,
    "hertz-bearing": block_hertz_bearing,
}


EXAMPLE_BLOCKS = {
    "extended-section": extended_section,
}


def _render(text: str, pattern: re.Pattern, blocks: dict, where: str) -> str:
    found = set()

    def sub(m):
        name = m.group("name")
        if name not in blocks:
            raise KeyError(f"unknown generated block {name!r} in {where}")
        found.add(name)
        return m.group(1) + blocks[name]().rstrip("\n") + "\n" + m.group(4)

    out = pattern.sub(sub, text)
    missing = set(blocks) - found
    if missing:
        raise KeyError(f"{where} lacks the generated blocks {sorted(missing)}")
    return out


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _last_digit(token: str) -> float:
    """One unit in the last printed digit of a number token ("1.20e-08" -> 1e-10, "67.8604" -> 1e-4)."""
    mantissa, _, exponent = token.lower().lstrip("+-").partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (int(exponent or 0) - decimals)


def same_to_printed_precision(old: str, new: str) -> bool:
    """True if ``old`` and ``new`` differ only by numbers within 1 unit of their last printed digit.

    A number printed from a floating-point computation can round to a
    neighbouring last digit on another machine (another BLAS, another CPU);
    the words and every digit above the last must agree.
    """
    old_words, new_words = _NUMBER.split(old), _NUMBER.split(new)
    if old_words != new_words:
        return False
    for a, b in zip(_NUMBER.findall(old), _NUMBER.findall(new), strict=True):
        if a == b:
            continue
        if abs(float(a) - float(b)) > 1.01 * max(_last_digit(a), _last_digit(b)):
            return False
    return True


def render(text: str) -> str:
    """``text`` (docs/lagrange.md) with every generated block recomputed (unknown or missing blocks are errors)."""
    return _render(text, _BLOCK, BLOCKS, "docs/lagrange.md")


def render_example(text: str) -> str:
    """``text`` (examples/paper_extended.toml) with its generated ``[extended]`` section recomputed."""
    return _render(text, _TOML_BLOCK, EXAMPLE_BLOCKS, "examples/paper_extended.toml")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--check",
        action="store_true",
        help="exit 1 if docs/lagrange.md or examples/paper_extended.toml is not up to date",
    )
    args = p.parse_args(argv)
    stale = []
    for path, renderer in ((EXAMPLE, render_example), (DOC, render)):  # the doc reads the example
        old = path.read_text(encoding="utf-8")
        new = renderer(old)
        if not same_to_printed_precision(old, new):
            stale.append(path)
            if not args.check:
                path.write_text(new, encoding="utf-8")
                if path == EXAMPLE:  # the installed package ships a copy of every example
                    (ROOT / "src" / "rbh" / "data" / "examples" / path.name).write_text(new, encoding="utf-8")
    if args.check and stale:
        names = ", ".join(str(path.relative_to(ROOT)) for path in stale)
        sys.stderr.write(f"{names} out of date: run PYTHONPATH=src python docs/generate_lagrange.py\n")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
