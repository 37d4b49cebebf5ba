"""Base of the result objects: dict/JSON/CSV export and atomic file writing.

Every analysis returns a result that knows its DOF names and units and can
be written as JSON (:meth:`Result.to_json`) or CSV (:meth:`Result.to_csv`).
Files are written atomically: to a temporary file beside the target, renamed
into place only when complete, so that a failure never leaves half a file.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from . import state as _state
from .errors import InputError

__all__ = [
    "KEY_UNITS",
    "Result",
    "Travels",
    "UNIT_SUFFIXES",
    "unit_of_key",
    "units_map",
    "atomic_write",
    "figure_png",
    "jsonable",
    "finish_plot",
    "plot_axes",
    "save_figure",
]


def jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays and complex numbers for JSON (complex -> {re, im})."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (complex, np.complexfloating)):
        return {"re": float(obj.real), "im": float(obj.imag)}
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        if not math.isfinite(v):
            raise ValueError(f"refusing to write a non-finite number ({v}) to JSON")
        return v
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, Path):
        return str(obj)
    return obj


#: Unit suffixes of JSON keys (``f_hz``, ``k_xx_n_per_m``, ``displacement_m``): the unit of every number under the
#: key.  Longest first, so that ``_n_per_m`` is not read as ``_m``.
UNIT_SUFFIXES: dict[str, str] = {
    "_n_s_per_m": "N s/m",
    "_n_per_m1_5": "N/m^1.5",
    "_n_per_m": "N/m",
    "_1_per_s": "1/s",
    "_rad_s": "rad/s",
    "_m_per_s2": "m/s^2",
    "_m_per_s": "m/s",
    "_m2": "m^2",
    "_pa": "Pa",
    "_hz": "Hz",
    "_rpm": "rpm",
    "_kg": "kg",
    "_deg": "deg",
    "_rad": "rad",
    "_n": "N",
    "_m": "m",
    "_s": "s",
    "_k": "K",
}

#: Units of the keys rbh's reports use without a suffix, wherever they appear ("-": dimensionless).  A report's
#: ``units`` map lists those of its keys (and the result may add its own, e.g. the FRF's amplitude unit).
KEY_UNITS: dict[str, str] = {
    "zeta": "-",
    "eta": "-",
    "eta_x": "-",
    "eta_y": "-",
    "nu": "-",
    "nu_ring": "-",
    "nu_element": "-",
    "loss_factor": "-",
    "strain": "-",
    "allowable_strain": "-",
    "static_safety_s0": "-",
    "exponent": "-",
    "f_inner": "-",
    "f_outer": "-",
    "cage_speed_ratio": "-",
    "inner_share": "-",
    "compliance_share": "-",  # a contact link's share of the bearing's compliance (rbh.nonlinear.model)
    "alpha_r": "-",
    "curvature_difference": "-",
    "elliptic_E": "-",
    "elliptic_K": "-",
    "shape": "- (normalised mode shape)",
    "separation_margin": "- (fraction)",
    "required_margin": "- (fraction)",
    "amplification_factor": "-",
    "magnitude": "- (ratio)",
    "coherence": "-",
    "Z": "count",
    "n_points": "count",
    "iterations": "count",
    "n_averages": "count",
    "averages": "count",
    "mode": "index",
    "k_x": "N/m",
    "k_y": "N/m",
    "k_xx": "N/m",
    "k_yy": "N/m",
    "k_xy": "N/m",
    "k_yx": "N/m",
    "K_n": "N/m^n (n = exponent)",
    "c_x": "N s/m",
    "c_y": "N s/m",
    "strain_exceeds_allowable": "bool",
    "index": "index",
    "epsilon": "- (load zone factor)",
    "loaded_elements": "count",
    "shape_factor": "-",
    "pads_x": "count",
    "pads_y": "count",
    "shear_strain": "-",
    "compressive_strain": "-",
    "bond_edge_shear_strain": "-",
    "bin_correlation_rho_1_2_3": "-",
    "bin_factor": "-",
    "bin_correlation_factor": "-",
    "coherence_mean": "-",
    "coherence_min": "-",
    "fraction_coherence_above_0_95": "- (fraction)",
    "n_samples": "count",
    "nperseg": "count (samples)",
    "overlap": "- (fraction)",
    "chi2": "-",
    "reduced_chi2": "-",
    "jacobian_condition": "-",
    "n_data": "count",
    "n_params": "count",
    "frac": "- (fraction)",
    "nrmse": "- (normalised RMS error)",
    "peak_contribution_fraction": "- (fraction)",
    "residues": "the FRF's unit times rad/s (LSFD residue of the pole)",
    "stable_orders": "count",
    "nfev": "count",
    "relative_stderr": "-",
    "orders": "- (model order)",
    "max_order": "- (model order)",
    "min_contribution": "- (fraction)",
    "min_fraction": "- (fraction)",
    "tol_f": "- (relative)",
    "tol_zeta": "-",
    "zeta_max": "-",
    "seconds": "s (wall clock)",
    "steps_rejected": "count",
    "time_samples": "count",
    "subharmonic": "- (period multiple)",
    "n_rhs": "count",
    "rtol": "-",
    "peak_abs": "the FRF's unit (its 'unit' key)",
    "contact_stress_safety": "- (ratio)",
    "nrmse_weighted": "- (normalised RMS error, weighted)",
    "harmonics": "- (count)",
    "requested_points": "- (count)",
    "eigenvalue_zeta": "-",
    "interpolation_error": "- (relative)",
    "relative_change": "- (relative)",
    "interpolation_nodes": "- (count)",
    "alpha": "- (fractional order)",
    "log10_shift_factor": "- (log10 of the shift factor)",
    "loss_peak_eta": "-",
    "loss_peak_f_hz_at_T_ref": "Hz",
    "C1": "- (WLF constant)",
}


#: qualifiers after a unit suffix (``k_x_n_per_m_0hz``: N/m, at 0 Hz)
_QUALIFIERS = ("_0hz",)


def unit_of_key(key: str) -> str | None:
    """The unit a key's suffix names (``"f_hz"`` -> ``"Hz"``), else its :data:`KEY_UNITS` entry, else None."""
    for q in _QUALIFIERS:
        if key.endswith(q) and len(key) > len(q):
            key = key[: -len(q)]
    for suffix, unit in UNIT_SUFFIXES.items():
        if key.endswith(suffix) and len(key) > len(suffix):
            return unit
    return KEY_UNITS.get(key)


def units_map(doc: Any, extra: dict | None = None) -> dict:
    """The ``units`` map of a report: every key of ``doc`` without a unit suffix that :data:`KEY_UNITS` (or
    ``extra``) names, with its unit."""
    table = {**KEY_UNITS, **(extra or {})}
    found: dict[str, str] = {}

    def walk(x):
        if isinstance(x, dict):
            for k, v in x.items():
                if k == "units":
                    continue
                if (
                    isinstance(k, str)
                    and k in table
                    and not isinstance(v, (str, bool))
                    and v is not None
                    and not any(k.endswith(s) and len(k) > len(s) for s in UNIT_SUFFIXES)
                ):
                    found.setdefault(k, table[k])
                walk(v)
        elif isinstance(x, (list, tuple)):
            for v in x:
                walk(v)

    walk(doc)
    return dict(sorted(found.items()))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file + rename), with the usual permissions."""
    path = Path(path)
    mode = "wb" if isinstance(data, bytes) else "w"
    fd, tmp = _temporary(path)
    try:
        with os.fdopen(fd, mode, **({} if mode == "wb" else {"encoding": "utf-8", "newline": ""})) as fh:
            fh.write(data)
        from .interrupt import check
        from .outputs import commit

        check()  # an interrupt that something swallowed still keeps the output from appearing
        commit(tmp, path)  # now, or with the command's other outputs at its end (rbh.outputs)
    except OSError as exc:  # a full disk, a vanished directory: one line naming the output
        Path(tmp).unlink(missing_ok=True)
        raise _write_error(path, exc) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _temporary(path: Path) -> tuple[int, str]:
    """A new temporary sibling of ``path`` (its missing parents made): (descriptor, name).

    A failure is one line naming the option and the location the user gave (:func:`rbh.outputs.write_error`).
    """
    from .outputs import make_parents

    make_parents(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise _write_error(path, exc) from None
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes the file private; the result is an ordinary file
    except OSError as exc:
        os.close(fd)
        Path(tmp).unlink(missing_ok=True)
        raise _write_error(path, exc) from None
    return fd, tmp


def _write_error(path: Path, exc: OSError):
    from .outputs import write_error

    return write_error(path, exc)


def write_csv_columns(
    path: str | os.PathLike, header: Sequence[str], columns: Sequence[np.ndarray], chunk: int = 65536
) -> Path:
    """Write equal-length float columns as CSV, streamed in chunks (a long record never exists as text).

    Atomic like :func:`atomic_write`; floats in full precision (17 significant digits).
    """
    path = Path(path)
    fd, tmp = _temporary(path)
    n = len(columns[0]) if columns else 0
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            csv.writer(fh, lineterminator="\n").writerow(header)
            for start in range(0, n, chunk):
                block = np.column_stack([np.asarray(c[start : start + chunk], dtype=float) for c in columns])
                np.savetxt(fh, block, fmt="%.17g", delimiter=",")
        from .interrupt import check
        from .outputs import commit

        check()
        commit(tmp, path)
    except OSError as exc:  # a full disk, a vanished directory: one line naming the output
        Path(tmp).unlink(missing_ok=True)
        raise _write_error(path, exc) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def csv_text(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """CSV text with a header row; floats written with full precision."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([repr(float(v)) if isinstance(v, (float, np.floating)) else v for v in row])
    return buf.getvalue()


def figure_png(fig) -> bytes:
    """A matplotlib figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    return buf.getvalue()


def save_figure(fig, path: str | os.PathLike) -> Path:
    """Save a matplotlib figure atomically as PNG."""
    return atomic_write(path, figure_png(fig))


def new_figure(*args, **kwargs):
    """A matplotlib figure without a display (Agg), independent of pyplot state."""
    from matplotlib.figure import Figure

    return Figure(*args, **kwargs)


def plot_axes(given, shape: tuple, make, **figure_kwargs):
    """(figure, axes) of a result's ``plot``: a new Agg figure and ``make(fig)``, or the axes the caller gave.

    ``shape`` is the layout of the plot's panels: ``()`` for one axes, ``(n,)``
    or ``(r, c)`` for several; ``given`` is then one matplotlib axes, or a
    sequence of as many axes (any nesting), drawn into in that order.
    """
    if given is None:
        fig = new_figure(**figure_kwargs)
        return fig, make(fig)
    axes = np.empty(int(np.prod(shape, dtype=int)), dtype=object)
    flat = [a for a in np.asarray(given, dtype=object).ravel()]
    if len(flat) != axes.size or not all(hasattr(a, "figure") for a in flat):
        raise InputError("ax", f"{len(flat)} object(s)", f"{axes.size} matplotlib axes (the panels of this plot)")
    axes[:] = flat
    return flat[0].figure, (flat[0] if shape == () else axes.reshape(shape))


def finish_plot(fig, path, given, axes):
    """Lay out and save a result's plot; return the figure (a new plot) or the caller's axes (``ax`` given)."""
    if given is None:
        fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig if given is None else axes


class Travels:
    """Objects that leave the process: ``to_json(state=True)`` and :meth:`from_json` (:mod:`rbh.state`).

    Systems, machines and results pickle (they hold no closures) and write a
    lossless JSON *state document* that :meth:`from_json` reads back.
    """

    def to_json(self, path: str | os.PathLike | None = None, indent: int = 2, *, state: bool = True) -> str:
        """The lossless state document (JSON text; also written atomically to ``path`` if given)."""
        if not state:
            raise ValueError(f"a {type(self).__name__} has only its state document (state=True)")
        return self._write(_state.dumps(self, indent=indent), path)

    @staticmethod
    def _write(text: str, path) -> str:
        if path is not None:
            atomic_write(path, text + "\n")
        return text

    @classmethod
    def from_json(cls, source: str | os.PathLike):
        """The object of a state document written by ``to_json(state=True)`` (JSON text or a path)."""
        return _state.loads(source, cls)


class Result(Travels):
    """Common export behaviour; subclasses implement :meth:`to_dict` and :meth:`csv_rows`.

    ``plot(path=None, ..., ax=None)``: without ``ax`` a new figure, returned
    (and saved to ``path``); with ``ax`` (one matplotlib axes, or as many as
    the plot has panels) the plot is drawn into it and the axes are returned.

    ``to_json()`` is the *report* (:meth:`to_dict`, units in the keys or a
    ``units`` map); ``to_json(state=True)`` the lossless state document that
    :meth:`from_json` reads back (``Result.from_json`` reads any result).
    """

    def to_dict(self) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError

    def csv_rows(self) -> tuple[list[str], list[list[Any]]]:  # pragma: no cover - abstract
        raise NotImplementedError

    def units(self) -> dict:
        """Units of this result's own keys without a unit suffix (beyond :data:`KEY_UNITS`), for the report."""
        return {}

    def report(self) -> dict:
        """:meth:`to_dict` with its ``units`` map (docs/cli.md): every number's unit is the suffix of its key or
        of the nearest enclosing key (``displacement_m: {x_i: ...}``), else the ``units`` entry of such a key."""
        d = dict(self.to_dict())
        given = d.get("units")
        d["units"] = {**units_map(d, self.units()), **(given if isinstance(given, dict) else {})}
        return d

    def to_json(self, path: str | os.PathLike | None = None, indent: int = 2, *, state: bool = False) -> str:
        """JSON text of the report (also written to ``path`` if given); ``state=True``: the state document."""
        if state:
            return super().to_json(path, indent, state=True)
        return self._write(json.dumps(jsonable(self.report()), indent=indent), path)

    def to_csv(self, path: str | os.PathLike | None = None) -> str:
        """CSV text (also written to ``path`` if given); column names carry units."""
        header, rows = self.csv_rows()
        text = csv_text(header, rows)
        if path is not None:
            atomic_write(path, text)
        return text
