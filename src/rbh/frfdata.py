"""The FRF data type at the bottom of the house: one FRF between a force and a response.

:class:`FRFData` is what a model FRF, a measured FRF and an estimate have in
common: frequencies, complex values, the kind (receptance, mobility,
accelerance, transmissibility) and its SI unit, the DOF names of the model it
maps onto (``output``/``input``, e.g. ``y_o``/``y_i``; ``None`` until
mapped), the coherence and number of averages when it was measured, the
exponential-window time constant when one was applied, and what the source
file called the channels (label, UFF node and direction).

Collections of FRFs (:class:`rbh.analysis.frf.FRFResult` of the model,
:class:`rbh.identify.estimate.FRFEstimate` of an estimation) derive from
:class:`FRFSet` and give their FRFs as :meth:`FRFSet.pairs`; readers and
writers (:mod:`rbh.io.uff`, :mod:`rbh.io.frf_csv`) take either
(:func:`as_frfs`) and give lists of :class:`FRFData`.

This module imports nothing from the analyses, the identification or the
readers: the vocabulary flows down from here.  Conversions between kinds use
the e^{i omega t} convention of the model: mobility = i omega x receptance,
accelerance = -omega^2 x receptance.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from dataclasses import dataclass, field, replace

import numpy as np

from .errors import DataWarning, InputError, user_stacklevel

__all__ = [
    "COHERENCE_TOLERANCE",
    "FRFData",
    "FRFSet",
    "KINDS",
    "MEASURABLE_KINDS",
    "as_frfs",
    "clean_lines",
    "code_text",
    "dof_code",
    "kind_power",
    "parse_code",
]

#: kind -> SI unit of the FRF.
KINDS = {"receptance": "m/N", "mobility": "m/(s N)", "accelerance": "m/(s^2 N)", "transmissibility": "N/N"}

#: FRF kinds a measurement can be (transmissibility is not a force -> motion FRF).
MEASURABLE_KINDS = ("receptance", "mobility", "accelerance")

#: Coherence up to this much above 1 (or below 0) is analyser round-off: clipped, with a warning.
COHERENCE_TOLERANCE = 0.01

_POWER = {"receptance": 0, "mobility": 1, "accelerance": 2}


def kind_power(kind: str) -> int:
    """Power p of (i omega) between receptance and ``kind``: H_kind = (i omega)^p H_receptance."""
    if kind not in _POWER:
        raise InputError("kind", kind, "one of " + ", ".join(MEASURABLE_KINDS))
    return _POWER[kind]


def _lines_text(f: np.ndarray, mask: np.ndarray, limit: int = 4) -> str:
    hz = f[mask]
    text = ", ".join(f"{v:g}" for v in hz[:limit])
    return text + (f" ... ({hz.size} lines)" if hz.size > limit else "") + " Hz"


def clean_lines(f_hz, H, coherence, name: str):
    """Drop the frequency lines a file cannot mean: NaN/inf values or an exact zero (pyuff writes NaN as 0).

    Returns ``(f_hz, H, coherence)`` without those lines, with a warning naming
    them; refuses when fewer than two lines remain.
    """
    f = np.asarray(f_hz, dtype=float)
    h = np.asarray(H, dtype=complex)
    if f.shape != h.shape:
        raise InputError(name, f"{f.size} frequencies, {h.size} values", "one FRF value per frequency")
    bad = ~np.isfinite(f) | ~np.isfinite(h) | (h == 0)
    if bad.any():
        if (~bad).sum() < 2:
            raise InputError(
                name,
                f"{int(bad.sum())} of {f.size} lines NaN, infinite or exactly zero",
                "an FRF with finite, non-zero values",
            )
        warnings.warn(
            f"{name}: {int(bad.sum())} line{'s' if bad.sum() > 1 else ''} NaN, infinite or exactly zero "
            f"dropped (at {_lines_text(f, bad)})",
            DataWarning,
            stacklevel=user_stacklevel(),
        )
        keep = ~bad
        f, h = f[keep], h[keep]
        if coherence is not None:
            coherence = np.asarray(coherence, dtype=float)[keep]
    return f, h, coherence


@dataclass(frozen=True)
class FRFData:
    """One FRF between a force and a response (model, measured or estimated).

    Attributes
    ----------
    f_hz : ndarray (nf,)
        Frequencies in Hz, strictly increasing.
    H : ndarray (nf,), complex
        The FRF in :attr:`unit` (SI).
    kind : str
        ``receptance`` (m/N), ``mobility`` (m/(s N)), ``accelerance`` (m/(s^2 N))
        (or ``transmissibility`` for a model FRF).
    output, input : str or None
        Model DOF names of the response and the force (``None``: not mapped yet).
    response_label, reference_label : str
        What the source called the channels (CSV column, UFF node/direction).
    response_node, response_dir, reference_node, reference_dir : int
        UFF node numbers and direction codes (1 = +X, 2 = +Y, ...; 0 unknown).
    coherence : ndarray (nf,) or None
        Ordinary coherence (0..1) of the estimate.  Values up to
        :data:`COHERENCE_TOLERANCE` outside [0, 1] are clipped with a warning;
        values further out are kept and refused by :meth:`band` when they lie
        in the band used (see :attr:`bad_coherence`).
    n_averages : int or None
        Number of averages behind the estimate (for its variance).
    exp_tau_s : float or None
        Time constant (s) of an exponential window applied to force and
        response: the FRF is then H(i omega + 1/tau), every pole moved left
        by 1/tau (added damping).
    estimator : str
        ``H1``, ``H2``, ``Hv`` or ``""`` (unknown / model).
    bin_factor : float
        1 + 2 sum_m rho_m, with rho_m the correlation of the estimate's errors
        at bins m apart (from the window: rho_m = |c_m|^2, c_m the normalised
        DFT of w^2 at lag m; Hann: 4/9 and 1/36, factor 1.944; rectangular: 1).
        The variance of a quantity smooth over neighbouring bins is this
        factor times what independent points would give.
    source : str
        File it came from (``model`` for a model FRF).
    """

    f_hz: np.ndarray
    H: np.ndarray
    kind: str = "receptance"
    output: str | None = None
    input: str | None = None
    response_label: str = ""
    reference_label: str = ""
    response_node: int = 0
    response_dir: int = 0
    reference_node: int = 0
    reference_dir: int = 0
    coherence: np.ndarray | None = None
    n_averages: int | None = None
    exp_tau_s: float | None = None
    estimator: str = ""
    source: str = ""
    info: dict = field(default_factory=dict)
    bin_factor: float = 1.0

    def __post_init__(self):
        f = np.asarray(self.f_hz, dtype=float)
        H = np.asarray(self.H, dtype=complex)
        name = self.source or "frf"
        if f.ndim != 1 or H.shape != f.shape or f.size < 2:
            raise InputError(
                name, f"{f.size} frequencies, {H.size} values", "at least two frequencies with one FRF value each"
            )
        if not np.all(np.isfinite(f)) or not np.all(np.isfinite(H)):
            raise InputError(name, "non-finite values", "finite frequencies and FRF values (no NaN/inf)")
        if np.any(np.diff(f) <= 0) or f[0] < 0:
            raise InputError(name, "frequencies", "frequencies >= 0 Hz, strictly increasing")
        if self.kind not in KINDS:
            raise InputError("kind", self.kind, "one of " + ", ".join(KINDS))
        object.__setattr__(self, "f_hz", f)
        object.__setattr__(self, "H", H)
        if self.coherence is not None:
            c = np.array(self.coherence, dtype=float)
            if c.shape != f.shape:
                raise InputError(f"{name}: coherence", f"{c.size} values", "one coherence per frequency")
            tol = COHERENCE_TOLERANCE
            near = np.isfinite(c) & (((c > 1) & (c <= 1 + tol)) | ((c < 0) & (c >= -tol)))
            if near.any() and not self.info.get("_coherence_checked"):
                warnings.warn(
                    f"{name} {self.label}: coherence outside [0, 1] by at most {np.max(np.abs(c[near] - np.clip(c[near], 0, 1))):.2g} "
                    f"at {int(near.sum())} lines (round-off within the tolerance {tol:g}): clipped",
                    DataWarning,
                    stacklevel=user_stacklevel(),
                )
            c[near] = np.clip(c[near], 0.0, 1.0)
            bad = ~np.isfinite(c) | (c > 1 + tol) | (c < -tol)
            if bad.any() and not self.info.get("_coherence_checked"):
                warnings.warn(
                    f"{name} {self.label}: coherence physically meaningless (outside [0, 1] by more than "
                    f"{tol:g}) at {_lines_text(f, bad)}: refused if used (choose a band without them)",
                    DataWarning,
                    stacklevel=user_stacklevel(),
                )
            object.__setattr__(self, "coherence", c)
            object.__setattr__(self, "info", {**self.info, "_coherence_checked": True})

    @property
    def unit(self) -> str:
        return KINDS[self.kind]

    @property
    def omega(self) -> np.ndarray:
        return 2 * np.pi * self.f_hz

    @property
    def label(self) -> str:
        """``output/input`` (model DOF names if mapped, else the source's labels)."""
        return f"{self.output or self.response_label or '?'}/{self.input or self.reference_label or '?'}"

    @property
    def described(self) -> str:
        """:attr:`label` for a message: ``"y_o/y_i"``, or, where the source names no DOF or channel, says so
        (``"lab_frf.csv (no DOF labels)"``) instead of printing ``?/?``."""
        out = self.output or self.response_label
        inp = self.input or self.reference_label
        if out and inp:
            return f"{out}/{inp}"
        name = Path(self.source).name if self.source else "the FRF"
        if not out and not inp:
            return f"{name} (no DOF labels)"
        return f"{name} ({out or 'no output label'}/{inp or 'no input label'})"

    @property
    def bad_coherence(self) -> np.ndarray:
        """Lines whose coherence is physically meaningless (outside [0, 1] beyond the tolerance, or NaN)."""
        if self.coherence is None:
            return np.zeros(self.f_hz.size, bool)
        c = self.coherence
        return ~np.isfinite(c) | (c > 1 + COHERENCE_TOLERANCE) | (c < -COHERENCE_TOLERANCE)

    def pairs(self) -> list["FRFData"]:
        return [self]

    def to_kind(self, kind: str) -> "FRFData":
        """The same FRF as another kind (drops f = 0 when dividing by omega)."""
        p = kind_power(kind) - kind_power(self.kind)
        if p == 0:
            return self
        keep = self.f_hz > 0 if p < 0 else np.ones(self.f_hz.size, bool)
        s = 1j * self.omega[keep]
        H = self.H[keep] * s**p
        coh = None if self.coherence is None else self.coherence[keep]
        return replace(self, f_hz=self.f_hz[keep], H=H, kind=kind, coherence=coh)

    def band(self, fmin: float, fmax: float) -> "FRFData":
        """The points with fmin <= f <= fmax (refused if their coherence is meaningless)."""
        keep = (self.f_hz >= fmin) & (self.f_hz <= fmax)
        if keep.sum() < 2:
            raise InputError(
                "band",
                f"{fmin:g}:{fmax:g} Hz",
                f"a band holding measured points: {self.described} covers {self.f_hz[0]:g}-{self.f_hz[-1]:g} Hz",
            )
        bad = self.bad_coherence & keep
        if bad.any():
            worst = float(np.nanmax(np.abs(self.coherence[bad] - 0.5))) + 0.5
            raise InputError(
                f"{self.source or 'frf'} {self.label}: coherence",
                f"{worst:.4g} at {_lines_text(self.f_hz, bad)}",
                f"a coherence in [0, 1] (+/- {COHERENCE_TOLERANCE:g} round-off) inside the band "
                f"{fmin:g}-{fmax:g} Hz (choose a band without those lines)",
            )
        coh = None if self.coherence is None else self.coherence[keep]
        return replace(self, f_hz=self.f_hz[keep], H=self.H[keep], coherence=coh)

    def with_dofs(self, output: str | None, input: str | None) -> "FRFData":
        return replace(self, output=output, input=input)

    def relative_sigma(self) -> np.ndarray | None:
        """Standard deviation of |H1| relative to |H| from the coherence (Bendat & Piersol eq. 9.90).

        sigma / |H| = sqrt(1 - gamma^2) / (|gamma| sqrt(2 n_d)); ``None`` without
        coherence or number of averages.
        """
        if self.coherence is None or not self.n_averages:
            return None
        g2 = np.clip(np.nan_to_num(self.coherence, nan=1e-12), 1e-12, 1.0)
        return np.sqrt((1.0 - g2) / (2.0 * self.n_averages * g2))


class FRFSet:
    """A collection of FRFs (model FRF over several DOF pairs, an estimate): its FRFs are :meth:`pairs`."""

    def pairs(self) -> list[FRFData]:  # pragma: no cover - every subclass defines it
        raise NotImplementedError


def as_frfs(obj) -> list[FRFData]:
    """A list of :class:`FRFData` from one, a :class:`FRFSet`, or an iterable of either."""
    if isinstance(obj, (FRFData, FRFSet)):
        return list(obj.pairs())
    out: list[FRFData] = []
    for item in obj:
        out += as_frfs(item)
    return out


# ---------------------------------------------------------------------------------------------
# UFF node/direction codes of model DOFs
# ---------------------------------------------------------------------------------------------

_DIRS = {"x": 1, "y": 2, "z": 3}
_CODE = re.compile(r"^\s*(\d+)\s*(?::\s*([+-]?\d)|([+-])\s*([xyzXYZ]))\s*$")


def dof_code(dof: str, nodes: dict) -> tuple[int, int]:
    """UFF (node, direction) of a model DOF name (``y_o`` -> (2, 2) with nodes {"o": 2})."""
    direction, _, node = dof.partition("_")
    if direction not in ("x", "y") or not node:
        raise InputError("dof", dof, "a DOF name such as y_o")
    if node not in nodes:
        raise InputError(
            "dof", dof, "a node with a UFF node number (" + ", ".join(f"{k}={v}" for k, v in nodes.items()) + ")"
        )
    return nodes[node], _DIRS[direction]


def parse_code(text: str) -> tuple[int, int] | None:
    """``"2+Y"`` or ``"2:2"`` -> (2, 2); ``"2-Y"`` -> (2, -2); None if not a node/direction code."""
    m = _CODE.match(text)
    if not m:
        return None
    node = int(m.group(1))
    if m.group(2) is not None:
        return node, int(m.group(2))
    sign = -1 if m.group(3) == "-" else 1
    return node, sign * _DIRS[m.group(4).lower()]


def code_text(node: int, direction: int) -> str:
    """(2, 2) -> ``"2+Y"``; (2, -1) -> ``"2-X"``; direction 0 -> ``"2"``."""
    if direction == 0:
        return str(node)
    names = {1: "X", 2: "Y", 3: "Z", 4: "RX", 5: "RY", 6: "RZ"}
    return f"{node}{'+' if direction > 0 else '-'}{names.get(abs(direction), abs(direction))}"
