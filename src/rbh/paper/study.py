"""The paper's study reproduced: identify, predict Table 2, check the paper's statements.

:func:`run_study` returns a :class:`PaperStudy` holding, for each reading of
the amplitude column (:data:`rbh.paper.identify.READINGS`), the identified
unknowns and the predicted rows; and the checks of the paper's claims.
Nothing here writes files (see :mod:`rbh.paper.output`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..analysis.modal import modal
from ..config import load_machine
from ..machine import Machine
from ..progress import Progress
from .identify import READINGS, Identified, Reading, case_machine, identify, resonance
from .table import Case, paper_table, shift_and_change

__all__ = ["PaperStudy", "ReadingResult", "Row", "run_study"]


@dataclass(frozen=True)
class Row:
    """rbh's prediction for one case of Table 2 (amplitude in the reading's unit)."""

    case: Case
    f_res_hz: float
    amplitude: float
    shift_pct: float | None
    change_pct: float | None
    frf: object = field(repr=False)
    used: tuple[str, ...] = ()

    def errors(self) -> dict:
        """rbh minus paper: frequency and amplitude in %, shift and change in percentage points."""
        c = self.case
        out = {
            "f_res_pct": 100 * (self.f_res_hz / c.f_res_hz - 1),
            "amplitude_pct": 100 * (self.amplitude / c.amplitude - 1),
        }
        if c.shift_pct is not None:
            out["shift_pp"] = self.shift_pct - c.shift_pct
            out["change_pp"] = self.change_pct - c.change_pct
        return out


@dataclass(frozen=True)
class ReadingResult:
    reading: Reading
    identified: Identified
    rows: list

    def row(self, name: str) -> Row:
        return next(r for r in self.rows if r.case.name == name)


@dataclass(frozen=True)
class PaperStudy:
    base: Machine
    table: list
    meta: dict
    readings: list
    checks: dict

    @property
    def primary(self) -> ReadingResult:
        """The paper's own reading: receptance in m/N with eta = 0.12."""
        return self.readings[0]


def predict(
    base: Machine, table: list[Case], ident: Identified, reading: Reading, damping_law: str | None = None
) -> list[Row]:
    """Predicted rows of Table 2 for identified unknowns (amplitudes in the reading's unit)."""
    rows = []
    ref = None
    for case in table:
        m = case_machine(base, case, ident.k_b, ident.c_b, ident.area, ident.eta)
        if damping_law is not None and case.thickness is not None:
            m = m.derive({"support.damping": damping_law})
        peak, res = resonance(m, reading.kind)
        amp = peak.amplitude / reading.to_si
        if ref is None:
            ref = (peak.f_hz, amp)
            shift = change = None
        else:
            shift, change = shift_and_change(peak.f_hz, amp, *ref)
        used = tuple(u.split(": ", 1)[1] for u in ident.used if u.startswith(case.name + ":"))
        rows.append(Row(case, peak.f_hz, amp, shift, change, res, used))
    return rows


def study_steps() -> int:
    """The steps :func:`run_study` reports to its progress: one per reading, then the checks."""
    return len(READINGS) + 1


def run_study(base: Machine | None = None, progress: Progress | None = None) -> PaperStudy:
    """Identify and predict under every reading, then run the checks of the paper's statements.

    The study's trial and derived cases (the bracket of layer areas searched, the bonded layers compared)
    are rbh's, not the user's: their :class:`~rbh.errors.ValidityWarning` (an implausible trial area, a
    law's approximation) are not shown.  Those about ``base`` came when it was loaded.  ``progress``
    receives :func:`study_steps` steps.
    """
    import warnings

    from ..errors import ValidityWarning

    base = base or load_machine("paper")
    table, meta = paper_table()
    bar = progress or Progress(study_steps(), "rbh paper", enabled=False)
    results = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ValidityWarning)  # about rbh's own trial cases, not the user's input
        for reading in READINGS:
            ident = identify(base, table, reading)
            if reading.to_si is None:  # the scale was identified: the reading carries it from here on
                reading = dataclasses.replace(reading, to_si=ident.to_si)
            results.append(ReadingResult(reading, ident, predict(base, table, ident, reading)))
            bar.update(message=f"reading '{reading.key}' identified and predicted")
        checks = _checks(base, table, results)
    bar.update(message="checks of the paper's statements")
    return PaperStudy(base, table, meta, results, checks)


def _checks(base: Machine, table: list[Case], results: list[ReadingResult]) -> dict:
    primary = results[0]
    ident = primary.identified
    checks: dict = {}

    # 1. the paper's own percentages, recomputed from its own rows
    ref = table[0]
    own = []
    for c in table[1:]:
        s, ch = shift_and_change(c.f_res_hz, c.amplitude, ref.f_res_hz, ref.amplitude)
        own.append(
            {
                "case": c.name,
                "shift_pct_from_rows": s,
                "shift_pct_printed": c.shift_pct,
                "change_pct_from_rows": ch,
                "change_pct_printed": c.change_pct,
            }
        )
    checks["paper_percentages"] = own

    # 2. k_pu proportional to 1/t, and what it means for the frequencies
    layer = []
    for row in primary.rows[1:]:
        m = case_machine(base, row.case, ident.k_b, ident.c_b, ident.area, ident.eta)
        k = m.system().link("support").stiffness(0.0)[0, 1, 1].real
        layer.append(
            {
                "case": row.case.name,
                "thickness_m": row.case.thickness,
                "k_pu_n_per_m": k,
                "k_pu_times_t_n": k * row.case.thickness,
                "f_times_sqrt_t_paper": row.case.f_res_hz * math.sqrt(row.case.thickness * 1e3),
                "f_times_sqrt_t_rbh": row.f_res_hz * math.sqrt(row.case.thickness * 1e3),
            }
        )
    checks["k_pu_inverse_t"] = layer

    # 3. are the printed amplitudes consistent with the masses, stiffnesses and eta = 0.12?
    checks["amplitudes"] = {
        "zeta_b_needed_for_rigid_amplitude_as_receptance": ident.zeta_b,
        "eta_needed_for_2mm_amplitude_as_receptance": results[1].identified.eta,
        "readings": [
            {
                "reading": r.reading.key,
                "label": r.reading.label,
                "unit": r.reading.unit,
                "zeta_b": r.identified.zeta_b,
                "eta": r.identified.eta,
                "printed_amplitude_to_si": r.identified.to_si,
                "amplitude_errors_pct": {
                    row.case.name: row.errors()["amplitude_pct"]
                    for row in r.rows[1:]
                    if not row.used or "amplitude" not in " ".join(row.used)
                },
            }
            for r in results
        ],
    }

    # 4. is c_pu = 2 eta k_pu / w_n the dashpot of the loss factor eta?
    m2 = case_machine(base, table[1], ident.k_b, ident.c_b, ident.area, ident.eta)
    link = m2.system().link("support")
    k = link.stiffness(0.0)[0, 1, 1].real
    c = link.damping(0.0)[0, 1, 1].real
    wn = 2 * math.pi * link.info["omega_n_hz"]
    checks["c_pu_energy"] = {
        "k_pu_n_per_m": k,
        "c_pu_n_s_per_m": c,
        "omega_n_hz": wn / (2 * math.pi),
        "energy_ratio_viscous_to_loss_factor_at_omega_n": (math.pi * c * wn) / (math.pi * ident.eta * k),
    }
    laws = {}
    for law in ("paper", "equivalent-viscous", "hysteretic"):
        rows = predict(base, table, ident, primary.reading, damping_law=law)
        laws[law] = [
            {
                "case": r.case.name,
                "f_res_hz": r.f_res_hz,
                "amplitude": r.amplitude,
                "zeta_first_mode": _first_zeta(
                    case_machine(base, r.case, ident.k_b, ident.c_b, ident.area, ident.eta).derive(
                        {"support.damping": law}
                    )
                    if r.case.thickness
                    else None
                ),
            }
            for r in rows
        ]
    checks["damping_laws"] = laws

    # 5. Q: direction and effect in the linear model
    m0 = m2.derive({"load.Q": 0.0})
    m90 = m2.derive({"load.angle": "0 deg"})
    f_q = modal(m2.system()).f_n_hz
    checks["load_Q"] = {
        "f_n_hz_Q_9kN": f_q.tolist(),
        "f_n_hz_Q_0": modal(m0.system()).f_n_hz.tolist(),
        "f_n_hz_Q_along_x": modal(m90.system()).f_n_hz.tolist(),
        "max_abs_change_hz": float(
            max(np.max(np.abs(modal(m0.system()).f_n_hz - f_q)), np.max(np.abs(modal(m90.system()).f_n_hz - f_q)))
        ),
    }
    checks["load_Q_hertz"] = hertz_load_effect(base, ident)
    checks["example_area"] = example_area(base, table, ident)
    checks["bonded_layers"] = bonded_layers(base, table, ident, primary.reading)
    return checks


def example_area(base: Machine, table: list[Case], ident: Identified) -> dict:
    """Why the built-in ``paper`` example's A differs from the one ``rbh paper`` identifies.

    The example's A puts the *undamped* first natural frequency of the 2 mm
    case at the paper's 68 Hz, with k_b from 140 Hz and an assumed c_b; rbh
    paper's A puts the *peak of the shaft's receptance* (y_i/y_i, with c_b
    and k_b identified from the rigid row) at 68 Hz.
    """
    from ..analysis.frf import frf

    first = next(c for c in table if c.thickness is not None)

    def describe(m: Machine) -> dict:
        sysm = m.system()
        res = modal(sysm)
        peaks = {}
        for out in ("y_i", "y_o"):
            p = frf(sysm, "y_i", out, np.arange(0.0, 200.0 + 1e-9, 0.1)).peaks()
            peaks[out] = max(p, key=lambda q: q.amplitude).f_hz
        return {
            "area_m2": m.support.area if hasattr(m.support, "area") else None,
            "undamped_f1_hz": float(min(u.f_hz for u in res.undamped)),
            "peak_y_i_over_y_i_hz": peaks["y_i"],
            "peak_y_o_over_y_i_hz": peaks["y_o"],
            "k_b_n_per_m": float(m.system().link("bearing").stiffness(0.0)[0, 1, 1].real),
            "c_b_n_s_per_m": float(m.system().link("bearing").damping(0.0)[0, 1, 1].real),
        }

    ex = base.derive({"support.thickness": first.thickness})
    return {
        "example": describe(ex),
        "identified": describe(case_machine(base, first, ident.k_b, ident.c_b, ident.area, ident.eta)),
        "target_f_hz": first.f_res_hz,
    }


#: The bearing the Hertz check uses: a 6312 (see docs/bearing.md, "Sizing a bearing for the paper's load").
HERTZ_BEARING = {"model": "hertz", "designation": "6312", "clearance": "0 um"}
HERTZ_LOAD_FACTORS = (0.25, 0.5, 1.0, 1.5, 2.0)


def hertz_load_effect(base: Machine, ident: Identified) -> dict:
    """How much Q matters once K_b comes from Hertz contact (a 6312 at zero clearance)."""
    from ..config import machine_from_dict
    from scipy.optimize import brentq

    raw = dict(base.raw)
    raw["bearing"] = dict(HERTZ_BEARING, c=ident.c_b)
    raw["support"] = dict(raw["support"], area=ident.area, eta=ident.eta)
    hertz = machine_from_dict(raw, source="paper + 6312")
    Q0 = base.load.magnitude
    rows = []
    for factor in HERTZ_LOAD_FACTORS:
        m2 = hertz.derive({"load.Q": factor * Q0})
        K = m2.system().link("bearing").stiffness(0.0)[0].real
        rigid = modal(m2.derive({"support.type": "rigid"}).system())
        layer = modal(m2.system())
        rows.append(
            {
                "Q_n": factor * Q0,
                "k_xx_n_per_m": K[0, 0],
                "k_yy_n_per_m": K[1, 1],
                "f_rigid_hz": sorted(set(np.round(rigid.f_n_hz, 6))),
                "f_pu_2mm_hz": sorted(set(np.round(layer.f_n_hz, 6))),
            }
        )
    bearing = hertz.bearing

    def k_yy(Q):
        return bearing.K_b(np.array([0.0, Q]))[1, 1] - ident.k_b

    q_for_kb = brentq(k_yy, 1.0, Q0, rtol=1e-8) if k_yy(1.0) < 0 < k_yy(Q0) else None
    return {
        "bearing": "6312 (internal geometry estimated), zero clearance",
        "rows": rows,
        "k_b_identified_n_per_m": ident.k_b,
        "Q_at_which_6312_has_identified_k_b_n": q_for_kb,
    }


def bonded_layers(base: Machine, table: list[Case], ident: Identified, reading: Reading) -> dict:
    """Table 2 with the same area, material and thicknesses as a *bonded* layer instead of G A / t.

    Two geometries of the same area A: a square pad bonded on both faces and
    loaded in compression along y (in shear along x), and a bonded sleeve of
    inner radius 70 mm and length A / (2 a) (projected area A) — the
    "bushings" of the paper's experiment.  Both by the thin-layer law of
    ``rbh.support`` (docs/layer.md).
    """
    from ..config import machine_from_dict

    side = math.sqrt(ident.area)
    a = 0.070
    material = {"E": base.support.E, "nu": base.support.nu, "eta": ident.eta, "damping": "paper", "omega_n": "outer"}
    layers = {
        "shear pad G A / t (paper, eq. 6)": None,
        f"bonded square pad {side * 1e3:.1f} mm, compression along y": dict(
            type="compression-pad",
            law="thin-layer",
            shape="rectangle",
            width=side,
            length=side,
            pads_y=1,
            pads_x=0,
            **material,
        ),
        f"bonded sleeve a = {a * 1e3:.0f} mm, L = {ident.area / (2 * a) * 1e3:.2f} mm": dict(
            type="bushing", law="thin-layer", inner_radius=a, length=ident.area / (2 * a), **material
        ),
    }
    out = {}
    for name, support in layers.items():
        rows = []
        for case in table:
            m = case_machine(base, case, ident.k_b, ident.c_b, ident.area, ident.eta)
            if support is not None and case.thickness is not None:
                raw = dict(m.raw)
                raw["support"] = dict(support, thickness=case.thickness)
                m = machine_from_dict(raw, source=name)
            peak, _ = resonance(m, reading.kind)
            k_y = m.system().link("support").stiffness(0.0)[0, 1, 1].real if case.thickness else None
            rows.append(
                {
                    "case": case.name,
                    "f_res_hz": peak.f_hz,
                    "amplitude": peak.amplitude / reading.to_si,
                    "k_pu_y_n_per_m": k_y,
                }
            )
        f0 = rows[0]["f_res_hz"]
        for r in rows[1:]:
            r["shift_pct"] = 100 * (r["f_res_hz"] / f0 - 1)
        out[name] = rows
    return out


def _first_zeta(machine: Machine | None):
    if machine is None:
        return None
    return float(modal(machine.system()).modes[0].zeta)
