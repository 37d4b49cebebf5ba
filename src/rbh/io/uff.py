"""UFF (universal file) dataset 58: FRFs and time records, ASCII and binary (58b), via pyuff.

Reading
-------
:func:`read_uff` returns the FRFs (function type 4, with the coherence of
type 6 attached to the FRF with the same response/reference) and the time
records (type 1) of a file.  Node, direction and unit information is kept:

* the kind of an FRF follows from its ordinate (numerator) data type:
  8 displacement -> receptance, 11 velocity -> mobility, 12 acceleration ->
  accelerance; the denominator must be a force (13) or unspecified;
* values are converted to SI using the units dataset 164 when present
  (divide by its length / force factors) and the axis unit labels when they
  are given (``m/s2``, ``g``, ``mm``...), else SI is assumed;
* a negative direction code (e.g. -2 = -Y) flips the sign when the FRF is
  mapped onto a model DOF (:func:`rbh.identify.measured.apply_mapping`).

Binary 58b files from lab systems often differ from the specification in
small ways: CR/LF line ends, a line break between the binary block and the
closing ``-1``, a byte count that disagrees with the data, single precision,
big-endian data.  Before pyuff parses such a file it is normalised here:
each 58b block is cut by the *record* structure (its value count and
precision from record 7), not by searching for ``-1`` (which binary data may
contain), and rewritten exactly as the specification says.

Writing
-------
:func:`write_frf_uff` and :func:`write_time_uff` write one dataset 58 per
FRF (plus one for its coherence) or per channel, preceded by a units
dataset 164 (SI), in ASCII or binary.  Files are written to a temporary
file and renamed into place.  pyuff's binary writer records half the true
byte count for complex data (issue ladisk/pyuff#91); the count is corrected
after writing.  It also leaves a file handle open per binary dataset (pyuff
2.5: ``_write58`` reopens the file in text mode for the closing ``-1`` and
never closes that handle); :func:`_closing_pyuff_handles` closes it.
"""

from __future__ import annotations

import builtins
import contextlib
import os
import re
import tempfile
import threading
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import DataWarning, InputError, RbhWarning
from ..frfdata import FRFData, as_frfs, clean_lines, code_text, dof_code, kind_power
from .signals import signal_unit

MeasuredFRF = FRFData

__all__ = ["DEFAULT_NODES", "TimeChannel", "read_uff", "write_frf_uff", "write_time_uff"]

#: Default UFF node numbers of the model's nodes (x -> direction 1, y -> direction 2).
DEFAULT_NODES = {"i": 1, "o": 2, "r": 3, "c": 4}

_SPEC = {"displacement": 8, "velocity": 11, "acceleration": 12, "force": 13, "time": 17, "frequency": 18}
_SPEC_QUANTITY = {8: "displacement", 11: "velocity", 12: "acceleration", 13: "force"}
_KIND_QUANTITY = {"receptance": "displacement", "mobility": "velocity", "accelerance": "acceleration"}
_QUANTITY_KIND = {v: k for k, v in _KIND_QUANTITY.items()}
_UNIT_LABEL = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2", "force": "N"}
_LENGTH_EXP = {"displacement": 1, "velocity": 1, "acceleration": 1, "force": 0}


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


# ---------------------------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------------------------


def _split_lines(data: bytes, pos: int, count: int) -> tuple[list[bytes], int]:
    """``count`` lines from ``pos`` (LF, CR LF or CR ends); returns them without ends and the new position."""
    lines = []
    for _ in range(count):
        m = re.compile(rb"\r\n|\n|\r").search(data, pos)
        if m is None:
            raise ValueError("the file ends inside a dataset header")
        lines.append(data[pos : m.start()])
        pos = m.end()
    return lines, pos


_CLOSE = re.compile(rb"[\r\n \t]*-1[ \t]*(\r\n|\n|\r|$)")


def _normalise(data: bytes) -> bytes:
    """Rewrite 58b blocks exactly as specified (see the module notes); other blocks unchanged."""
    out = []
    pos = 0
    number = 0
    delim = re.compile(rb"^[ \t]*-1[ \t]*(\r\n|\n|\r)", re.M)
    while True:
        m = delim.search(data, pos)
        if m is None:
            break
        start = m.end()
        head, after = _split_lines(data, start, 1)
        head = head[0]
        kind = head[:7].strip()
        number += 1
        if kind.lower() == b"58b":
            try:
                lines, body = _split_lines(data, after, 11)
            except ValueError:
                raise ValueError(f"dataset {number} (58b) is cut off inside its header: a truncated file") from None
            name = f"dataset {number} (58b, {lines[0].decode('latin-1').strip()!r})"
            rec7 = lines[6].split()
            ord_type, num_pts, even = int(rec7[0]), int(rec7[1]), int(rec7[2])
            size = 4 if ord_type in (2, 5) else 8
            per = (2 if ord_type in (5, 6) else 1) + (0 if even else 1)  # values per point (x, re, im)
            nbytes = num_pts * per * size
            fields = head.decode("latin-1").split()
            is_b = bool(fields) and fields[0].lower() == "58b"
            bo = int(fields[1]) if is_b and len(fields) > 1 else 1
            fp = int(fields[2]) if is_b and len(fields) > 2 else 2
            declared = int(fields[4]) if is_b and len(fields) > 4 else nbytes
            if declared != nbytes:
                warnings.warn(
                    f"UFF 58b: header declares {declared} bytes, the record layout gives {nbytes}; using the layout",
                    DataWarning,
                )
            payload = data[body : body + nbytes]
            if len(payload) != nbytes:
                raise ValueError(
                    f"{name} holds {len(payload)} bytes of {nbytes}: the file ends inside it (a truncated file)"
                )
            header = "    -1\n" + "%6i" % 58 + "b%6i%6i%12i%12i%6i%6i%12i%12i\n" % (bo, fp, 11, nbytes, 0, 0, 0, 0)
            out.append(header.encode("latin-1") + b"\n".join(lines) + b"\n" + payload + b"    -1\n")
            end = _CLOSE.match(data, body + nbytes)
            if end is None:
                raise ValueError(f"{name}: its data is not followed by the closing -1")
            pos = end.end()
        else:
            end = delim.search(data, after)
            if end is None:
                raise ValueError(
                    f"dataset {number} ({kind.decode('latin-1')}) has no closing -1: the file ends "
                    "inside it (a truncated file)"
                )
            out.append(data[m.start() : end.end()].replace(b"\r\n", b"\n"))
            pos = end.end()
    return b"".join(out)


def _label(text) -> str | None:
    text = (text or "").strip()
    if not text or text.upper() == "NONE":
        return None
    return re.sub(r"([A-Za-z])(\d)\b", r"\1^\2", text)  # m/s2 -> m/s^2


def _unit_factor(label, quantity: str, field_name: str) -> float | None:
    """SI factor from an axis units label, or None when the label says nothing (NONE / blank)."""
    text = _label(label)
    if text is None:
        return None
    return signal_unit(text, field_name, (quantity,))[1]


def _frf_unit_factor(ds, kind: str, field_name: str) -> float | None:
    """SI factor of an FRF from its unit labels, or None if unlabelled.

    The numerator label is a response unit (``m/s2``) with the denominator
    label a force unit (``N``); some systems put the whole FRF unit in the
    numerator label (``(m/s2)/N``) instead: both are read.
    """
    from ..units import unit_factor

    quantity = _KIND_QUANTITY[kind]
    num, den = _label(ds.get("ordinate_axis_units_lab")), _label(ds.get("orddenom_axis_units_lab"))
    if num is None and den is None:
        return None
    try:
        n = _unit_factor(num, quantity, field_name) if num is not None else 1.0
    except InputError:
        if den is not None:
            raise
        si = {"displacement": "m/N", "velocity": "m/s/N", "acceleration": "m/s**2/N"}[quantity]
        return unit_factor(num, {quantity: si}, field_name, f"an FRF unit of {quantity} per force (e.g. {si})")[1]
    d = _unit_factor(den, "force", field_name) if den is not None else 1.0
    return n / d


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


def _kind_from_labels(ds) -> str | None:
    """The kind an FRF's unit labels imply (``m/s2`` over ``N`` -> accelerance), or None."""
    from ..units import unit_factor

    num, den = _label(ds.get("ordinate_axis_units_lab")), _label(ds.get("orddenom_axis_units_lab"))
    if num is None:
        return None
    text = num if den is None else f"({num})/({den})"
    try:
        kind, _ = unit_factor(
            text,
            {"receptance": "m/N", "mobility": "m/s/N", "accelerance": "m/s**2/N"},
            "ordinate_axis_units_lab",
            "an FRF unit",
        )
    except InputError:  # garbage or another dimension: the labels then do not tell
        return None
    return kind


# ---------------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------------


def _even(x: np.ndarray) -> bool:
    d = np.diff(x)
    return bool(x.size > 1 and np.all(np.abs(d - d[0]) <= 1e-9 * max(abs(d[0]), 1e-300)))


def _dataset(
    func_type, x, data, *, rsp, ref, label, id2, meta, ord_quantity, den_quantity, abscissa, binary, id4="NONE"
):
    import pyuff

    even = _even(x)
    kwargs = dict(
        binary=int(binary),
        func_type=func_type,
        rsp_node=int(rsp[0]),
        rsp_dir=int(rsp[1]),
        ref_node=int(ref[0]),
        ref_dir=int(ref[1]),
        data=data,
        x=np.asarray(x, dtype=float),
        id1=label[:80] or "NONE",
        id2=id2[:80] or "NONE",
        id3="NONE",
        id4=id4 or "NONE",
        id5=meta or "NONE",
        abscissa_spacing=1 if even else 0,
        abscissa_spec_data_type=_SPEC[abscissa],
        ordinate_spec_data_type=_SPEC.get(ord_quantity, 0),
        orddenom_spec_data_type=_SPEC.get(den_quantity, 0),
        abscissa_axis_units_lab="Hz" if abscissa == "frequency" else "s",
        ordinate_axis_units_lab=_UNIT_LABEL.get(ord_quantity, "NONE"),
        orddenom_axis_units_lab=_UNIT_LABEL.get(den_quantity, "NONE"),
        ordinate_len_unit_exp=_LENGTH_EXP.get(ord_quantity, 0),
        ordinate_force_unit_exp=1 if ord_quantity == "force" else 0,
        orddenom_force_unit_exp=1 if den_quantity == "force" else 0,
    )
    for key in ("id4", "id5"):
        if len(kwargs[key]) > 80:  # an ID line holds 80 characters: never lose a note silently
            raise ValueError(f"UFF {key} longer than 80 characters: {kwargs[key]!r}")
    ds = pyuff.prepare_58(**kwargs)
    ds["abscissa_axis_lab"] = "Frequency" if abscissa == "frequency" else "Time"
    ds["ordinate_axis_lab"] = ord_quantity.capitalize() if ord_quantity else "NONE"
    return ds


def _fix_binary_counts(path: Path) -> None:
    """Correct the byte counts pyuff writes in 58b headers (it counts values, not complex pairs)."""
    data = path.read_bytes()
    fixed = _normalise(data) if re.search(rb"^[ \t]*58b", data, re.M) else data
    if fixed != data:
        path.write_bytes(fixed)


_PYUFF_PATCH = threading.Lock()


@contextlib.contextmanager
def _closing_pyuff_handles():
    """Close the handles pyuff's dataset-58 writer opens and leaves open, after each dataset.

    pyuff's binary 58 writer closes the handle it is given, reopens the file
    (binary, then text for the closing ``-1``) and returns with the last handle
    open; CPython closes it when the function's frame goes, with a
    ResourceWarning, other interpreters whenever.  Here every file that writer
    opens is closed as soon as it returns, before the next dataset is appended
    (closing later would write that ``-1`` after the next dataset's header).
    """
    try:
        from pyuff import pyuff as _core
        from pyuff.datasets import dataset_58
    except ImportError:  # pragma: no cover - a pyuff without these modules: nothing to wrap
        yield
        return
    real = getattr(_core, "_write58", None)
    if real is None:  # pragma: no cover - pyuff reorganised: its own handles are its business
        yield
        return

    def write58(*args, **kwargs):
        opened = []

        def tracked_open(*a, **k):
            fh = builtins.open(*a, **k)
            opened.append(fh)
            return fh

        dataset_58.open = tracked_open  # a module global shadows the builtin for that module's code only
        try:
            return real(*args, **kwargs)
        finally:
            del dataset_58.open
            for fh in opened:
                fh.close()  # flushes the dataset's tail; a no-op for the handles pyuff closed itself

    with _PYUFF_PATCH:
        _core._write58 = write58
        try:
            yield
        finally:
            _core._write58 = real


def _write(path: str | os.PathLike, datasets: list[dict]) -> Path:
    import pyuff

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    os.unlink(tmp)  # pyuff opens by name; 'add' to a new file (its binary 'overwrite' truncates its own header)
    try:
        uff = pyuff.UFF(tmp)
        units = pyuff.prepare_164(
            units_code=1, units_description="SI - rbh", temp_mode=1, length=1.0, force=1.0, temp=1.0, temp_offset=273.15
        )
        try:
            with _closing_pyuff_handles():
                uff.write_sets([units] + datasets, mode="add")
        except OSError as exc:  # a full disk, a vanished directory: one line naming the output
            raise InputError(str(path), "UFF", f"a location that can be written ({exc.strerror or exc})") from None
        except Exception as exc:  # pyuff wraps write errors in a bare Exception
            raise InputError(str(path), "UFF", f"a location that can be written (pyuff: {exc})") from None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RbhWarning)  # the count we are about to correct
            _fix_binary_counts(Path(tmp))
        from ..outputs import commit

        commit(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _codes(frf: MeasuredFRF, nodes: dict) -> tuple[tuple[int, int], tuple[int, int]]:
    rsp = (frf.response_node, frf.response_dir)
    ref = (frf.reference_node, frf.reference_dir)
    if frf.output is not None:
        rsp = dof_code(frf.output, nodes)
    if frf.input is not None:
        ref = dof_code(frf.input, nodes)
    return rsp, ref


def write_frf_uff(path: str | os.PathLike, frfs, binary: bool = False, nodes: dict | None = None) -> Path:
    """Write FRFs (and their coherence) as UFF datasets 58 (SI, one 164 units set first).

    The response/reference node and direction come from the model DOF names
    (``nodes``: node name -> UFF node number, default :data:`DEFAULT_NODES`)
    or, for unmapped FRFs, from the node/direction the FRF carries.
    """
    nodes = DEFAULT_NODES if nodes is None else nodes
    sets = []
    for m in as_frfs(frfs):
        rsp, ref = _codes(m, nodes)
        meta = ["rbh:", f"estimator={m.estimator or 'none'}"]
        if m.n_averages:
            meta.append(f"n_averages={m.n_averages}")
        if m.exp_tau_s:
            meta.append(f"exp_tau_s={m.exp_tau_s:.9g}")
        label = f"{m.label} {m.kind}"
        id4 = f"rbh: bin_factor={m.bin_factor:.9g}"
        if m.info.get("response_quantity"):
            id4 += f" quantity={m.info['response_quantity']}"
        common = dict(rsp=rsp, ref=ref, label=label, meta=" ".join(meta), abscissa="frequency", binary=binary, id4=id4)
        sets.append(
            _dataset(
                4,
                m.f_hz,
                m.H.astype(complex),
                id2=f"FRF {m.kind} [{m.unit}]",
                ord_quantity=_KIND_QUANTITY[m.kind],
                den_quantity="force",
                **common,
            )
        )
        if m.coherence is not None:
            sets.append(
                _dataset(
                    6,
                    m.f_hz,
                    m.coherence.astype(float),
                    id2="coherence [-]",
                    ord_quantity="",
                    den_quantity="",
                    **common,
                )
            )
    if not sets:
        raise InputError("frfs", "none", "at least one FRF to write")
    return _write(path, sets)


def write_time_uff(
    path: str | os.PathLike,
    channels: dict,
    fs: float,
    quantities: dict,
    dofs: dict | None = None,
    binary: bool = False,
    nodes: dict | None = None,
) -> Path:
    """Write time records (SI) as UFF datasets 58 of function type 1.

    Parameters
    ----------
    channels : dict
        Label -> samples.
    fs : float
        Sampling rate, Hz.
    quantities : dict
        Label -> ``force``, ``acceleration``, ``velocity`` or ``displacement``.
    dofs : dict, optional
        Label -> model DOF name (sets the node and direction).
    """
    nodes = DEFAULT_NODES if nodes is None else nodes
    dofs = dofs or {}
    sets = []
    for label, x in channels.items():
        code = dof_code(dofs[label], nodes) if label in dofs else (0, 0)
        t = np.arange(len(x)) / fs
        sets.append(
            _dataset(
                1,
                t,
                np.asarray(x, dtype=float),
                rsp=code,
                ref=(0, 0),
                label=label,
                id2=f"{quantities[label]} [{_UNIT_LABEL[quantities[label]]}]",
                meta=f"rbh: fs_hz={fs:.12g}",
                ord_quantity=quantities[label],
                den_quantity="",
                abscissa="time",
                binary=binary,
            )
        )
    return _write(path, sets)


def frf_kind_power(kind: str) -> int:  # re-exported for convenience
    return kind_power(kind)
