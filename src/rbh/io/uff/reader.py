"""Reading UFF files: FRFs (function type 4, with the coherence of type 6 attached) and time records (type 1).

:func:`read_uff` returns both in SI, with what the file says of their nodes,
directions and units (the rules are in the notes of :mod:`rbh.io.uff`);
:class:`TimeChannel` is a time record read.  An ASCII file whose last dataset
is cut off is refused (pyuff would skip it silently); a binary one is first
normalised (:mod:`rbh.io.uff.binary58`).
"""

from __future__ import annotations

import os
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import InputError
from ...frfdata import FRFData, clean_lines, code_text
from .binary58 import _normalise
from .codes import (
    _QUANTITY_KIND,
    _SPEC_QUANTITY,
    _UNIT_LABEL,
    _frf_unit_factor,
    _kind_from_labels,
    _label,
    _unit_factor,
)

__all__ = ["TimeChannel", "read_uff"]


@dataclass(frozen=True)
class TimeChannel:
    """A time record from a UFF file: samples in SI, with what the file says about them."""

    label: str
    quantity: str  # force, acceleration, velocity, displacement or "unknown"
    data: np.ndarray
    dt: float
    t0: float
    node: int = 0
    direction: int = 0
    unit: str = ""
    info: dict = field(default_factory=dict)
    factor: float = 1.0  # the factor that took the file's numbers to SI (to re-read them in another unit)
    unit_label: str = ""  # the unit the file gives the channel ("" when it gives none)

    @property
    def fs(self) -> float:
        return 1.0 / self.dt

    @property
    def code(self) -> str:
        return code_text(self.node, self.direction) if self.node else ""


def _check_complete(data: bytes, path: Path) -> None:
    """Refuse an ASCII universal file whose last dataset is cut off (pyuff would skip it silently)."""
    marks = [m.start() for m in re.finditer(rb"^[ \t]*-1[ \t]*$", data, re.M)]
    if len(marks) % 2:
        start = marks[-1]
        head = data[start : start + 200].splitlines()
        kind = head[1].strip().decode("latin-1") if len(head) > 1 else "?"
        label = head[2].strip().decode("latin-1") if len(head) > 2 else ""
        line = data[:start].count(b"\n") + 1
        raise InputError(
            "uff",
            f"{path} dataset {len(marks) // 2 + 1} (type {kind}{', ' + repr(label) if label else ''}, "
            f"from line {line})",
            "a complete dataset ending in -1 (the file ends inside it: a truncated file)",
        )
    tail = data[marks[-1] :].split(b"\n", 1)[1] if marks else data
    if marks and tail.strip():
        raise InputError(
            "uff",
            f"{path} after its last dataset",
            "nothing but datasets between -1 lines (a truncated or corrupt file)",
        )


def _read_raw(path: Path) -> list[dict]:
    import pyuff

    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError("uff", str(path), f"a readable file ({exc})") from None
    tmp = None
    try:
        if re.search(rb"^[ \t]*58b", data, re.M | re.I):
            try:
                norm = _normalise(data)
            except ValueError as exc:
                raise InputError("uff", str(path), f"a readable binary dataset 58b ({exc})") from None
            fd, tmp = tempfile.mkstemp(suffix=".uff")
            with os.fdopen(fd, "wb") as fh:
                fh.write(norm)
            target = tmp
        else:
            _check_complete(data, path)
            target = str(path)
        uff = pyuff.UFF(target)
        types = list(uff.get_set_types())
        if not types:
            raise InputError("uff", str(path), "a universal file with datasets (none found)")
        sets = []
        for j, t in enumerate(types):
            if int(t) not in (58, 164):
                continue
            try:
                sets.append(uff.read_sets(j))
            except Exception as exc:  # pyuff raises bare Exception on malformed data
                raise InputError("uff", f"{path} dataset {j + 1}", f"a readable dataset {int(t)} ({exc})") from None
        return sets
    finally:
        if tmp:
            Path(tmp).unlink(missing_ok=True)


def _simplest_interval(dt: float) -> float:
    """The sampling interval with the simplest rate 1/dt that the file's 6-digit field (E13.5) allows.

    Record 7 stores the interval with six significant digits, so 1/1024 s
    reads back as 9.76563e-4 s (1024.0005 Hz); the simplest rate within half
    a unit of the sixth digit (here 1024 Hz) is taken.
    """
    tol = 5e-6 * dt
    for digits in range(1, 10):
        fs = float(f"{1.0 / dt:.{digits}g}")
        if abs(1.0 / fs - dt) <= tol:
            return 1.0 / fs
    return dt


def _meta(ds) -> dict:
    """rbh's own notes in ID lines 4 and 5: ``rbh: key=value ...``."""
    out = {}
    for line in ("id4", "id5"):
        text = str(ds.get(line, "") or "").strip()
        if text.startswith("rbh:"):
            for item in text[4:].split():
                if "=" in item:
                    k, v = item.split("=", 1)
                    out[k] = v
    return out


def read_uff(path: str | os.PathLike, kind: str | None = None) -> tuple[list[FRFData], list[TimeChannel]]:
    """FRFs (with coherence attached) and time records of a UFF file, in SI.

    Parameters
    ----------
    path : str or Path
    kind : {"receptance", "mobility", "accelerance"}, optional
        Kind of FRFs whose ordinate data type does not say (0, pyuff's
        default): required for such FRFs unless their unit labels tell.

    Notes
    -----
    A channel at a negative direction (e.g. -2 = -Y) measures the negative of
    the +Y motion (or force): its values are negated and it is returned at
    the positive direction, so that a -Y accelerometer gives the same FRF as
    a +Y one (``info["reversed"]`` records it).  FRF lines that are NaN or
    exactly zero are dropped with a warning.
    """
    path = Path(path)
    sets = _read_raw(path)
    length_f, force_f = 1.0, 1.0
    frfs, coherences, channels = [], {}, []
    for j, ds in enumerate(sets):
        if ds.get("type") == 164:
            length_f, force_f = float(ds.get("length", 1.0)), float(ds.get("force", 1.0))
            if not (length_f > 0 and force_f > 0):
                raise InputError("uff", f"{path} units dataset", "positive unit factors")
            continue
        name = f"{path.name} dataset {j + 1}"
        x, y = np.asarray(ds.get("x")), np.asarray(ds.get("data"))
        if x.size != y.size or x.size != int(ds.get("num_pts", x.size)):
            raise InputError("uff", name, f"{ds.get('num_pts')} values as its header says (found {y.size})")
        ftype = int(ds.get("func_type", 0))
        # bad FRF lines are dropped below, bad coherence is judged in the band used (FRFData.band)
        if ftype not in (4, 6) and not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise InputError("uff", name, "finite values (no NaN/inf)")
        rsp = (int(ds.get("rsp_node", 0)), int(ds.get("rsp_dir", 0)))
        ref = (int(ds.get("ref_node", 0)), int(ds.get("ref_dir", 0)))
        # a channel at a negative direction measures minus the positive one
        sign = (-1 if rsp[1] < 0 else 1) * (-1 if ref[1] < 0 and ftype == 4 else 1)
        reversed_ends = [code_text(*c) for c, use in ((rsp, True), (ref, ftype == 4)) if use and c[1] < 0]
        rsp, ref = (rsp[0], abs(rsp[1])), (ref[0], abs(ref[1]))
        label = str(ds.get("id1", "") or "").strip()
        meta = _meta(ds)
        extra = {"reversed": reversed_ends} if reversed_ends else {}
        if ftype == 4:
            spec = int(ds.get("ordinate_spec_data_type", 0))
            den = int(ds.get("orddenom_spec_data_type", 0))
            if spec == 0:
                got = _kind_from_labels(ds)
                if got is None and kind is None:
                    raise InputError(
                        "uff",
                        name,
                        "an FRF whose kind is known: its ordinate data type is 0 "
                        "(unknown) and its unit labels do not say; give `kind` "
                        "receptance, mobility or accelerance",
                    )
                if got is not None and kind is not None and got != kind:
                    raise InputError("kind", kind, f"the kind the unit labels of {name} give ({got})")
                frf_kind = got or kind
            elif spec in (8, 11, 12):
                frf_kind = _QUANTITY_KIND[_SPEC_QUANTITY[spec]]
                if kind is not None and kind != frf_kind:
                    raise InputError("kind", kind, f"the kind {name} declares ({frf_kind}, ordinate data type {spec})")
            else:
                raise InputError(
                    "uff",
                    name,
                    "an FRF of displacement (8), velocity (11) or acceleration (12) per "
                    f"force, or of unknown type 0 with `kind` (ordinate data type {spec})",
                )
            if den not in (0, 13):
                raise InputError("uff", name, f"an FRF per force (denominator data type 13, got {den})")
            labelled = _frf_unit_factor(ds, frf_kind, name)
            factor = labelled if labelled is not None else force_f / length_f
            f_hz, H, _ = clean_lines(x.astype(float), y.astype(complex) * (factor * sign), None, name)
            n_avg = int(meta["n_averages"]) if meta.get("n_averages", "").isdigit() else None
            tau = float(meta["exp_tau_s"]) if meta.get("exp_tau_s") not in (None, "", "none") else None
            info = {"response_quantity": meta["quantity"]} if "quantity" in meta else {}
            frfs.append(
                FRFData(
                    f_hz,
                    H,
                    frf_kind,
                    response_label=meta.get("response", code_text(*rsp)),
                    reference_label=meta.get("reference", code_text(*ref)),
                    response_node=rsp[0],
                    response_dir=rsp[1],
                    reference_node=ref[0],
                    reference_dir=ref[1],
                    coherence=None,
                    n_averages=n_avg,
                    exp_tau_s=tau,
                    estimator=meta.get("estimator", ""),
                    source=str(path),
                    info={**info, **extra},
                    bin_factor=float(meta.get("bin_factor", 1.0)),
                )
            )
        elif ftype == 6:
            coherences[(rsp, ref)] = (x.astype(float), np.real(y).astype(float))
        elif ftype == 1:
            spec = int(ds.get("ordinate_spec_data_type", 0))
            quantity = _SPEC_QUANTITY.get(spec, "unknown")
            dx = float(ds.get("abscissa_inc", 0.0)) or (float(x[1] - x[0]) if x.size > 1 else 0.0)
            if not dx > 0:
                raise InputError("uff", name, "a time record with a sampling interval > 0")
            dx = 1.0 / float(meta["fs_hz"]) if "fs_hz" in meta else _simplest_interval(dx)
            x = float(x[0]) + dx * np.arange(x.size)
            if x.size > 2 and np.max(np.abs(np.diff(x) - dx)) > 1e-6 * dx:
                raise InputError("uff", name, "a uniformly sampled time record")
            unit_label = ""
            if quantity == "unknown":
                factor = 1.0
            else:
                unit_f = _unit_factor(ds.get("ordinate_axis_units_lab", ""), quantity, name)
                base = 1.0 / force_f if quantity == "force" else 1.0 / length_f
                factor = unit_f if unit_f is not None else base
                unit_label = _label(ds.get("ordinate_axis_units_lab", "")) or ""
            channels.append(
                TimeChannel(
                    label or code_text(*rsp),
                    quantity,
                    np.real(y).astype(float) * (factor * sign),
                    dx,
                    float(x[0]),
                    rsp[0],
                    rsp[1],
                    _UNIT_LABEL.get(quantity, ""),
                    {**meta, **extra},
                    factor * sign,
                    unit_label,
                )
            )
    for k, m in enumerate(frfs):
        key = ((m.response_node, m.response_dir), (m.reference_node, m.reference_dir))
        if key in coherences:
            xc, c = coherences[key]
            keep = np.isin(xc, m.f_hz) if xc.size != m.f_hz.size else np.ones(xc.size, bool)
            xc, c = xc[keep], c[keep]
            if xc.size == m.f_hz.size and np.allclose(xc, m.f_hz, rtol=1e-6, atol=1e-9):
                frfs[k] = FRFData(**{**m.__dict__, "coherence": c})
    return frfs, channels
