"""CSV files of FRFs and of time records.

FRF CSV
-------
Written by rbh (``rbh frf --csv``, ``rbh estimate-frf --out x.csv``)::

    f_hz, re(y_o/y_i) [m/N], im(y_o/y_i) [m/N], |y_o/y_i| [m/N], phase(y_o/y_i) [deg], coherence(y_o/y_i) [-]

with optional leading ``# rbh: frf=y_o/y_i estimator=H1 n_averages=599 ...``
lines.  Also read: a frequency column (``f_hz``, ``f``, ``freq``,
``frequency``, with an optional unit such as ``f [Hz]``) and either real and
imaginary parts (``re``/``real``, ``im``/``imag``) or magnitude and phase
(``mag``/``abs``/``magnitude``, ``phase`` in degrees unless ``[rad]``),
optionally ``coherence``.  The FRF unit in a header (``[m/N]``,
``[m/s^2/N]``, ``[g/N]``, ``[mm/(s N)]``...) gives the kind (receptance,
mobility, accelerance) and the conversion to SI; without one the kind must
be given.

Time CSV
--------
A header row naming the columns, one row per sample.  A column name may
carry its unit: ``a_y_o [m/s^2]``, ``force (kN)``.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..frfdata import MEASURABLE_KINDS, FRFData, as_frfs, clean_lines
from ..results import atomic_write

MeasuredFRF = FRFData

__all__ = ["frf_columns", "read_frf_csv", "read_time_csv", "split_unit", "write_frf_csv"]

_SI_FRF = {"receptance": "m/N", "mobility": "m/s/N", "accelerance": "m/s**2/N"}
_NAME_UNIT = re.compile(r"^\s*(.*?)\s*(?:\[([^\]]*)\]|\(([^()]*(?:\([^()]*\)[^()]*)*)\))\s*$")


def split_unit(header: str) -> tuple[str, str | None]:
    """``"a_y_o [m/s^2]"`` -> (``"a_y_o"``, ``"m/s^2"``); ``"force"`` -> (``"force"``, None)."""
    m = _NAME_UNIT.match(header)
    if m and m.group(1):
        return m.group(1), (m.group(2) if m.group(2) is not None else m.group(3))
    return header.strip(), None


def frf_unit(text: str, field: str) -> tuple[str, float]:
    """(kind, factor to SI) of an FRF unit such as ``m/N``, ``m/(s^2 N)``, ``g/N``, ``mm/s/N``."""
    from ..units import unit_factor

    t = text.strip()
    t = re.sub(r"([A-Za-z])(\d)\b", r"\1**\2", t) if "**" not in t and "^" not in t else t  # m/s2 -> m/s**2
    return unit_factor(
        t,
        _SI_FRF,
        field,
        "an FRF unit of displacement, velocity or acceleration per force (m/N, m/(s N), m/(s^2 N), g/N)",
    )


def _read_rows(path: Path, what: str):
    """Header, ``#`` comment lines, numeric data and the table (with its cell text) of a CSV, by :mod:`rbh.tables`."""
    from ..tables import read_csv_table

    table = read_csv_table(path, what)
    if len(table.rows) < 1:
        raise InputError(what, str(path), "a CSV with a header row and data rows")
    return list(table.columns), list(table.comments), table.numbers(), table


class TimeColumns(dict):
    """Columns of a time CSV: name -> (samples, unit or None); :attr:`text` keeps each column's cells as printed."""

    text: dict


def read_time_csv(path: str | os.PathLike) -> TimeColumns:
    """Columns of a time-record CSV: name -> (samples, unit or None), in file order."""
    path = Path(path)
    header, _, data, table = _read_rows(path, "data")
    out = TimeColumns()
    out.text = {}
    for j, h in enumerate(header):
        name, unit = split_unit(h)
        if name in out:
            raise InputError("data", str(path), f"distinct column names ({name!r} twice)")
        out[name] = (data[:, j], unit)
        out.text[name] = [row[j] for row in table.rows]
    return out


_NUMBER = re.compile(r"^[+-]?(\d*)(?:\.(\d*))?(?:[eE]([+-]?\d+))?$")


def printed_resolution(cells) -> np.ndarray:
    """Half a unit in the last printed digit of each number (``"0.001953"`` -> 5e-7, ``"1.2e-3"`` -> 5e-5)."""
    out = np.empty(len(cells))
    for k, cell in enumerate(cells):
        m = _NUMBER.match(cell.strip())
        if m is None:  # inf, nan, hex...: no decimal resolution to speak of
            out[k] = 0.0
            continue
        decimals = len(m.group(2) or "")
        exponent = int(m.group(3) or 0)
        out[k] = 0.5 * 10.0 ** (exponent - decimals)
    return out


def sampling_rate(t: np.ndarray, resolution: np.ndarray, name: str) -> tuple[float, dict]:
    """Sampling rate of a time column uniform to its printed precision, and how it was found.

    An analyser writes times rounded: to a fixed number of decimals, to ~10
    significant digits, or as float32 (about 7 digits, so 300 s is written to
    ~3e-5 s, 3 % of a 1 ms step).  The times are fitted with t0 + k dt by
    least squares; the column is uniform when every time lies within its
    rounding (half a unit in its last printed digit, and float32 round-off
    2^-24 |t|) of that line, plus 1e-9 of a step.  The rate is reported as
    the simplest number (fewest significant digits) whose line still fits.
    """
    n = t.size
    if n < 2 or not np.all(np.isfinite(t)):
        raise InputError(name, "the time column", "finite times, at least two samples")
    dt_raw = np.diff(t)
    if not np.all(dt_raw > 0):
        j = int(np.flatnonzero(dt_raw <= 0)[0])
        raise InputError(
            name,
            f"time {t[j + 1]:.9g} s after {t[j]:.9g} s (row {j + 2})",
            "strictly increasing times",
        )
    k = np.arange(n, dtype=float)
    tol = np.maximum(resolution, 2.0**-24 * np.abs(t)) * 1.0001
    dt_ls, t0 = np.polyfit(k, t, 1, w=1.0 / np.maximum(tol, 1e-300))  # weighted: each time by its rounding
    tol = tol + 1e-9 * dt_ls

    def fits(dt):
        # the best offset for this step: the middle of the band each time allows
        lo, hi = np.max(t - k * dt - tol), np.min(t - k * dt + tol)
        return lo <= hi

    if not fits(dt_ls):
        resid = t - (t0 + k * dt_ls)
        j = int(np.argmax(np.abs(resid) - tol))
        raise InputError(
            name,
            f"time {t[j]:.10g} s (row {j + 2}) is {abs(resid[j]):.3g} s off a uniform grid of "
            f"step {dt_ls:.9g} s (the column is printed to {np.median(resolution):.2g} s)",
            "uniformly sampled times (one sampling rate)",
        )
    fs = 1.0 / dt_ls
    for digits in range(1, 13):
        cand = float(f"{fs:.{digits}g}")
        if fits(1.0 / cand):
            fs = cand
            break
    how = {
        "fs_from": f"time column {name!r}",
        "time_resolution_s": float(np.median(np.maximum(resolution, 2.0**-24 * np.abs(t)))),
        "fs_least_squares_hz": float(1.0 / dt_ls),
    }
    return fs, how


_RBH_COL = re.compile(r"^(re|im|\||phase|coherence)\(?(.+?)\)?\|?\s*(?:\[(.*)\])?$")


def _meta_lines(comments) -> dict:
    out = {}
    for line in comments:
        text = line.lstrip("#").strip()
        if not text.startswith("rbh:"):
            continue
        items = dict(i.split("=", 1) for i in text[4:].split() if "=" in i)
        if "frf" in items:
            out[items["frf"]] = items
    return out


def read_frf_csv(
    path: str | os.PathLike, kind: str | None = None, output: str | None = None, input: str | None = None
) -> list[MeasuredFRF]:
    """FRFs of a CSV file (see the module notes), in SI.

    ``kind`` is needed when the file's headers carry no FRF unit; ``output``
    and ``input`` name the model DOFs of a generic (single-FRF) file.
    """
    path = Path(path)
    header, comments, data, _ = _read_rows(path, "measured")
    meta = _meta_lines(comments)
    fcol = None
    f_factor = 1.0
    for j, h in enumerate(header):
        name, unit = split_unit(h)
        if name.lower() in ("f_hz", "f", "freq", "frequency"):
            fcol = j
            if unit:
                from ..units import parse_quantity

                f_factor = parse_quantity(f"1 {unit}", f"{path}: {h}", "frequency")
            break
    if fcol is None:
        raise InputError("measured", str(path), f"a frequency column f_hz (found {header})")
    f_hz = data[:, fcol] * f_factor
    groups: dict[str, dict] = {}
    generic: dict[str, tuple[int, str | None]] = {}
    for j, h in enumerate(header):
        if j == fcol:
            continue
        m = _RBH_COL.match(h)
        if m and "/" in m.group(2):
            part = {"re": "re", "im": "im", "|": "abs", "phase": "phase", "coherence": "coherence"}[m.group(1)]
            groups.setdefault(m.group(2).strip(), {})[part] = (j, m.group(3))
            continue
        name, unit = split_unit(h)
        key = {
            "re": "re",
            "real": "re",
            "im": "im",
            "imag": "im",
            "mag": "abs",
            "abs": "abs",
            "magnitude": "abs",
            "phase": "phase",
            "phase_deg": "phase",
            "phase_rad": "phase",
            "coherence": "coherence",
            "coh": "coherence",
        }.get(name.lower())
        if key is None:
            raise InputError(
                "measured",
                f"{path}: column {h!r}",
                "re/im, magnitude/phase or coherence columns (or rbh's re(out/in) [unit] ...)",
            )
        if name.lower() == "phase_rad":
            unit = "rad"
        generic[key] = (j, unit)
    if generic and groups:
        raise InputError("measured", str(path), "either rbh's labelled columns or one generic FRF, not both")
    if generic:
        groups = {f"{output or ''}/{input or ''}": generic}
    frfs = []
    for label, cols in groups.items():
        unit = next((u for part, (j, u) in cols.items() if part in ("re", "im", "abs") and u), None)
        if unit:
            k, factor = frf_unit(unit, f"{path}: {label}")
            if kind is not None and kind != k:
                raise InputError("kind", kind, f"the kind of the file's unit [{unit}] ({k})")
        else:
            if kind is None:
                raise InputError("measured", f"{path}: {label}", "an FRF unit in the header (e.g. re [m/N]) or `kind`")
            if kind not in MEASURABLE_KINDS:
                raise InputError("kind", kind, "one of " + ", ".join(MEASURABLE_KINDS))
            k, factor = kind, 1.0
        if "re" in cols and "im" in cols:
            H = data[:, cols["re"][0]] + 1j * data[:, cols["im"][0]]
        elif "abs" in cols and "phase" in cols:
            ph = data[:, cols["phase"][0]]
            ph_unit = (cols["phase"][1] or "deg").strip().lower()
            ph = ph if ph_unit in ("rad", "radian", "radians") else np.radians(ph)
            H = data[:, cols["abs"][0]] * np.exp(1j * ph)
        else:
            raise InputError("measured", f"{path}: {label}", "re and im, or magnitude and phase columns")
        coh = data[:, cols["coherence"][0]] if "coherence" in cols else None
        f_k, H_k, coh = clean_lines(f_hz, H * factor, coh, f"{path}: {label}")
        out, _, inp = label.partition("/")
        info = meta.get(label, {})
        tau = info.get("exp_tau_s")
        frfs.append(
            MeasuredFRF(
                f_k,
                H_k,
                k,
                output=(out or output) or None,
                input=(inp or input) or None,
                response_label=out,
                reference_label=inp,
                coherence=coh,
                n_averages=int(info["n_averages"]) if info.get("n_averages", "").isdigit() else None,
                exp_tau_s=float(tau) if tau not in (None, "none") else None,
                estimator=info.get("estimator", ""),
                source=str(path),
                info={"response_quantity": info["response_quantity"]} if "response_quantity" in info else {},
                bin_factor=float(info.get("bin_factor", 1.0)),
            )
        )
    if not frfs:
        raise InputError("measured", str(path), "at least one FRF")
    return frfs


def frf_columns(frfs) -> tuple[list[str], list[list]]:
    """Header and rows of an FRF CSV (all FRFs on the frequencies of the first; FRFData, FRFSet or a list)."""
    frfs = as_frfs(frfs)
    f = frfs[0].f_hz
    header = ["f_hz"]
    cols = [f]
    for m in frfs:
        if m.f_hz.shape != f.shape or not np.allclose(m.f_hz, f):
            raise InputError("frfs", m.label, "FRFs on one frequency grid to share a CSV")
        tag = m.label
        header += [f"re({tag}) [{m.unit}]", f"im({tag}) [{m.unit}]", f"|{tag}| [{m.unit}]", f"phase({tag}) [deg]"]
        cols += [m.H.real, m.H.imag, np.abs(m.H), np.degrees(np.angle(m.H))]
        if m.coherence is not None:
            header.append(f"coherence({tag}) [-]")
            cols.append(m.coherence)
    return header, np.column_stack(cols).tolist()


def write_frf_csv(path: str | os.PathLike, frfs) -> Path:
    """Write FRFs (with coherence and rbh's notes as ``#`` lines) atomically."""
    from ..results import csv_text

    frfs = as_frfs(frfs)
    header, rows = frf_columns(frfs)
    notes = []
    for m in frfs:
        items = [f"frf={m.label}", f"kind={m.kind}", f"estimator={m.estimator or 'none'}"]
        if m.n_averages:
            items.append(f"n_averages={m.n_averages}")
        items.append(f"exp_tau_s={m.exp_tau_s:.9g}" if m.exp_tau_s else "exp_tau_s=none")
        if m.info.get("response_quantity"):
            items.append(f"response_quantity={m.info['response_quantity']}")
        items.append(f"bin_factor={m.bin_factor:.9g}")
        notes.append("# rbh: " + " ".join(items) + "\n")
    return atomic_write(path, "".join(notes) + csv_text(header, rows))
