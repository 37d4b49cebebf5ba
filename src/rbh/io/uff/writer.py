"""Writing UFF files: FRFs (and their coherence) and time records as datasets 58, ASCII or binary.

:func:`write_frf_uff` and :func:`write_time_uff` write one dataset 58 per FRF
(plus one for its coherence) or per channel, preceded by a units dataset 164
(SI), to a temporary sibling renamed into place.  Two defects of pyuff 2.5
are worked around here: its binary writer records half the true byte count
for complex data (ladisk/pyuff#91; corrected after writing), and it leaves
a file handle open per binary dataset (:func:`_closing_pyuff_handles`).
"""

from __future__ import annotations

import builtins
import contextlib
import os
import re
import tempfile
import threading
import warnings
from pathlib import Path

import numpy as np

from ...errors import InputError, RbhWarning
from ...frfdata import FRFData, as_frfs, dof_code
from .binary58 import _normalise
from .codes import _KIND_QUANTITY, _LENGTH_EXP, _SPEC, _UNIT_LABEL, DEFAULT_NODES

__all__ = ["write_frf_uff", "write_time_uff"]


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

    from ...outputs import make_parents, write_error

    path = Path(path)
    make_parents(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:  # named by the user's option and path, not by the temporary
        raise write_error(path, exc) from None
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
            raise write_error(path, exc) from None
        except Exception as exc:  # pyuff wraps write errors in a bare Exception
            raise write_error(path, reason=f"pyuff: {exc}") from None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RbhWarning)  # the count we are about to correct
            _fix_binary_counts(Path(tmp))
        from ...outputs import commit

        commit(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _codes(frf: FRFData, nodes: dict) -> tuple[tuple[int, int], tuple[int, int]]:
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
