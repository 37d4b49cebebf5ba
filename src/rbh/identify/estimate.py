"""FRF estimation from time records of force and response: H1, H2, Hv and coherence.

With the one-sided cross-spectral densities of the force f and a response y,
averaged over segments (Welch) or impacts,

    G_ff = E[|F|^2],  G_yy = E[|Y|^2],  G_fy = E[conj(F) Y],

the estimators are (Bendat & Piersol, *Random Data*, 4th ed., ch. 9; Ewins,
*Modal Testing*, 2nd ed., sec. 3.10)

    H1 = G_fy / G_ff          (unbiased by noise on the response)
    H2 = G_yy / G_yf          (unbiased by noise on the force), G_yf = conj(G_fy)
    Hv = (G_yy - G_ff + sqrt((G_ff - G_yy)^2 + 4 |G_fy|^2)) / (2 G_yf)

Hv is the total-least-squares estimate (the eigenvector of the 2x2 spectral
matrix for its smallest eigenvalue): it lies between H1 and H2 and is
optimal when force and response carry noise of equal spectral density *in
the units used* (SI here).  The ordinary coherence is
gamma^2 = |G_fy|^2 / (G_ff G_yy) = H1 / H2.

Windows
-------
``hann``   segments of random or swept-sine excitation, 50 % overlap by default.
``rect``   no window: periodic excitation whose period is the segment length
           (pseudo-random, periodic chirp), or transients that fit the segment.
``impact`` impact tests: records triggered on each hit; a force window keeps
           the pulse (with a short cosine taper) and zeroes the rest of the
           force record; an optional exponential window exp(-t/tau) is
           applied to *both* force and response.  Applied to both, it
           multiplies the impulse response by exp(-t/tau) exactly, so the
           estimate is H(i omega + 1/tau): every pole moves left by 1/tau,
           i.e. the damping ratio of a mode at omega_n grows by about
           1/(tau omega_n).  That is reported, kept with the FRF
           (``exp_tau_s``) and removed by the modal and physical fits.

Responses are acceleration, velocity or displacement (by their unit) and
are converted to the requested kind (receptance, mobility, accelerance) by
powers of i omega.  The DC bin is always dropped (there is no information
at 0 Hz after detrending, and converting would divide by zero).

Bad records are refused (:class:`rbh.errors.InputError`), never used:
non-finite samples, mismatched lengths, too few samples for the requested
resolution or for two averages, a clipped (flat-topped) channel, an
incomplete or double impact.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from ..errors import MISSING, DataWarning, InputError, user_stacklevel
from ..frfdata import KINDS, MEASURABLE_KINDS, FRFData, FRFSet, kind_power
from ..io.signals import signal_unit
from ..results import Result, finish_plot, plot_axes

MeasuredFRF = FRFData

__all__ = [
    "FRFEstimateResult",
    "ESTIMATORS",
    "WINDOWS",
    "FRFEstimate",
    "check_channel",
    "estimate_frf",
    "find_impacts",
    "signal_unit",
]

ESTIMATORS = ("H1", "H2", "Hv")
WINDOWS = ("hann", "rect", "impact")

#: physical quantity of a response -> power of (i omega) relative to displacement
QUANTITY_POWER = {"displacement": 0, "velocity": 1, "acceleration": 2}


def check_channel(x: np.ndarray, name: str, fs: float, clip_run: int = 3, full_scale: float | None = None) -> None:
    """Refuse a channel that is not finite or is clipped.

    Clipping is a flat top: the extreme value (max or min, when it is a crest
    away from the median) held for ``clip_run`` or more consecutive samples,
    or reached by more than 0.1 % of the samples; or, when the instrument range ``full_scale`` is known,
    any sample at or beyond it.  ``clip_run = 0`` disables the flat-top test
    (e.g. for slow, coarsely quantised signals whose crests repeat a level).
    """
    bad = ~np.isfinite(x)
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise InputError(
            name, f"{int(bad.sum())} non-finite samples (first at t = {j / fs:.6g} s)", "finite samples (no NaN or inf)"
        )
    if full_scale is not None:
        over = np.abs(x) >= full_scale
        if over.any():
            j = int(np.flatnonzero(over)[0])
            raise InputError(
                name,
                f"{int(over.sum())} samples at or beyond the range {full_scale:g} (first at t = {j / fs:.6g} s)",
                "a record without overload",
            )
    if clip_run and x.size > 10:
        span = float(np.ptp(x))
        if span == 0:
            raise InputError(name, "a constant signal", "a signal that varies (is the channel connected?)")
        median = float(np.median(x))
        for extreme in (x.max(), x.min()):
            if abs(extreme - median) < 0.25 * span:
                continue  # a baseline (e.g. the zero force between noise-free impacts) is not a clipped crest
            at = np.abs(x - extreme) <= 1e-9 * span
            n_at = int(at.sum())
            run = _longest_run(at)
            if run >= clip_run or n_at > max(clip_run, 1e-3 * x.size):
                j = int(np.flatnonzero(at)[0])
                raise InputError(
                    name,
                    f"a flat top at {extreme:g} ({n_at} samples, {run} in a row, first at t = {j / fs:.6g} s)",
                    "an unclipped record (reduce the gain or the excitation level; `clip_run` 0 disables this check)",
                )


def _longest_run(mask: np.ndarray) -> int:
    if not mask.any():
        return 0
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    return int((ends - starts).max())


def find_impacts(
    force: np.ndarray,
    fs: float,
    nperseg: int,
    *,
    trigger: float = 0.2,
    pretrigger: int | None = None,
    double_hit: float = 0.1,
    pulse_level: float = 0.05,
) -> list[tuple[int, int]]:
    """Records around each impact: list of (start, pulse_end) sample indices.

    A hit starts where |f| first reaches ``trigger`` x the largest force; its
    record runs from ``pretrigger`` samples before that for ``nperseg``
    samples.  The pulse ends where |f| falls below ``pulse_level`` x the hit's
    peak.  A second pulse above ``double_hit`` x the peak inside the record
    is a double impact: refused.  A hit whose record runs past the end of
    the data is dropped with a warning.
    """
    n = force.size
    # an ICP hammer's record sits on an offset (20 % of the peak is seen): trigger on the departure from it
    force = force - np.median(force)
    peak_all = float(np.max(np.abs(force)))
    if peak_all == 0:
        raise InputError("force", "a constant record", "a force record with impacts")
    pre = max(int(round(0.01 * nperseg)), 2) if pretrigger is None else int(pretrigger)
    above = np.flatnonzero(np.abs(force) >= trigger * peak_all)
    hits = []
    pos = 0
    while True:
        cand = above[above >= pos]
        if cand.size == 0:
            break
        i0 = int(cand[0])
        start = max(i0 - pre, 0)
        end = start + nperseg
        if end > n:
            warnings.warn(
                f"the impact at t = {i0 / fs:.4g} s has less than one record ({nperseg / fs:.4g} s) of "
                "data after it: not used",
                DataWarning,
                stacklevel=user_stacklevel(),
            )
            break
        seg = np.abs(force[start:end])
        k_peak = int(np.argmax(seg[: (i0 - start) + max(int(0.05 * nperseg), 8)]))
        hit_peak = float(seg[k_peak])
        below = np.flatnonzero(seg[k_peak:] < pulse_level * hit_peak)
        if below.size == 0:
            raise InputError(
                "force",
                f"the impact at t = {i0 / fs:.4g} s never returns to the force's pre-trigger level within its record",
                "impacts that decay within the "
                "record (a longer record, a harder tip, or a force channel whose offset "
                "does not drift)",
            )
        pulse_end = k_peak + int(below[0])
        second = np.flatnonzero(seg[pulse_end:] > double_hit * hit_peak)
        if second.size:
            t2 = (start + pulse_end + int(second[0])) / fs
            amp = float(seg[pulse_end + int(second[0]) :].max())
            raise InputError(
                "force",
                f"a double impact: a second pulse at t = {t2:.4g} s "
                f"({100 * amp / hit_peak:.0f} % of the hit at t = {i0 / fs:.4g} s) within "
                "its record",
                "one clean impact per record (repeat the hit)",
            )
        hits.append((start, start + pulse_end))
        pos = end
    if not hits:
        raise InputError(
            "force",
            f"too short: no impact is followed by a full record ({nperseg / fs:.4g} s, {nperseg} samples) of data",
            "a longer recording after the last hit or a shorter record (coarser `df`)",
        )
    return hits


def _pretrigger_offsets(force: np.ndarray, hits, nperseg: int, fs: float) -> np.ndarray:
    """The force offset of each impact record: the mean of the samples before its pulse.

    The window runs back from the pulse onset (where the force leaves the
    median level by 5 % of the peak) over up to a tenth of a record, never
    into the previous record.  An offset above 1 % of the peak is reported; one
    that changes across the record (pre-trigger vs the record's last fifth)
    by more than 5 % of the peak is a drifting baseline: refused.
    """
    base = float(np.median(force))
    offsets = []
    prev_end = 0
    for start, pulse_end in hits:
        seg = force[start:pulse_end] - base
        peak = float(np.max(np.abs(seg)))
        onset = start + int(np.flatnonzero(np.abs(seg) > 0.05 * peak)[0])
        lo = max(prev_end, onset - max(nperseg // 10, 16))
        pre = force[lo:onset]
        offset = float(pre.mean()) if pre.size >= 2 else base
        tail = force[start + nperseg - nperseg // 5 : start + nperseg]
        if abs(float(tail.mean()) - offset) > 0.05 * peak:
            raise InputError(
                "force",
                f"an offset that drifts: {offset:.4g} before the impact at "
                f"t = {onset / fs:.4g} s, {float(tail.mean()):.4g} at the end of its record "
                f"(peak {peak:.4g} above the offset)",
                "a force record whose offset stays put (AC-couple or high-pass the channel)",
            )
        offsets.append(offset)
        prev_end = start + nperseg
    offsets = np.array(offsets)
    peaks = np.array([float(np.max(np.abs(force[s:e] - o))) for (s, e), o in zip(hits, offsets, strict=True)])
    rel = np.abs(offsets) / peaks
    if rel.max() > 0.01:
        warnings.warn(
            f"force offset {offsets.mean():.4g} (up to {100 * rel.max():.0f} % of the peak) removed from "
            "each impact record (the mean before its pulse)",
            DataWarning,
            stacklevel=user_stacklevel(),
        )
    return offsets


@dataclass(frozen=True)
class FRFEstimateResult(Result, FRFSet):
    """FRFs estimated from time records, one per response, with coherence.

    Attributes
    ----------
    frfs : list of MeasuredFRF
    settings : dict
        fs_hz, df_hz, nperseg, overlap, n_averages, window, estimator,
        exp_tau_s, added decay rate, bin factor.
    """

    frfs: list
    settings: dict

    def pairs(self) -> list:
        """The estimated FRFs (:class:`rbh.frfdata.FRFData`), one per response."""
        return list(self.frfs)

    @property
    def kind(self) -> str:
        return self.frfs[0].kind

    @property
    def f_hz(self) -> np.ndarray:
        return self.frfs[0].f_hz

    def to_dict(self) -> dict:
        out = {"analysis": "estimate-frf", **self.settings, "frfs": []}
        for m in self.frfs:
            coh = m.coherence
            good = coh > 0.95 if coh is not None else np.zeros(m.f_hz.size, bool)
            # the peak among coherent points: noise divided by omega^2 is not a resonance
            pk = np.abs(m.H) * (coh > 0.8) if coh is not None and (coh > 0.8).any() else np.abs(m.H)
            out["frfs"].append(
                {
                    "output": m.output,
                    "input": m.input,
                    "response": m.response_label,
                    "kind": m.kind,
                    "unit": m.unit,
                    "n_points": int(m.f_hz.size),
                    "fmin_hz": float(m.f_hz[0]),
                    "fmax_hz": float(m.f_hz[-1]),
                    "coherence_min": float(coh.min()) if coh is not None else None,
                    "coherence_mean": float(coh.mean()) if coh is not None else None,
                    "fraction_coherence_above_0_95": float(good.mean()),
                    "peak_f_hz": float(m.f_hz[np.argmax(pk)]),
                    "peak_abs": float(pk.max()),
                }
            )
        return out

    def csv_rows(self):
        from ..io.frf_csv import frf_columns

        return frf_columns(self.frfs)

    def summary(self) -> str:
        s = self.settings
        source = ""
        if s.get("fs_from"):
            source = (
                f" (from {s['fs_from']}"
                + (f", printed to {s['time_resolution_s']:.2g} s" if s.get("time_resolution_s") else "")
                + ")"
            )
        lines = [
            f"{s['estimator']} estimate, window {s['window']}, fs = {s['fs_hz']:g} Hz{source}, df = {s['df_hz']:.6g} Hz, "
            f"{s['n_averages']} averages"
            + (f" ({100 * s['overlap']:.0f} % overlap)" if s["window"] != "impact" else " (impacts)")
        ]
        if s.get("exp_tau_s"):
            lines.append(
                f"exponential window tau = {s['exp_tau_s']:.6g} s: adds {s['added_decay_rate_1_per_s']:.4g} 1/s "
                "to every pole's decay rate (zeta + 1/(tau omega_n)); the fits remove it"
            )
        for d in self.to_dict()["frfs"]:
            coh = (
                ""
                if d["coherence_min"] is None
                else (
                    f", coherence mean {d['coherence_mean']:.3f}, "
                    f"> 0.95 on {100 * d['fraction_coherence_above_0_95']:.0f} %"
                )
            )
            lines.append(
                f"{d['response']} -> {d['output'] or '?'}/{d['input'] or '?'}: {d['kind']} [{d['unit']}], "
                f"{d['fmin_hz']:g}-{d['fmax_hz']:g} Hz, peak |H| {d['peak_abs']:.4e} at "
                f"{d['peak_f_hz']:.3f} Hz{coh}"
            )
        return "\n".join(lines)

    def plot(self, path=None, title: str | None = None, ax=None):
        """Magnitude, phase and coherence of each estimated FRF."""
        given = ax
        fig, axes = plot_axes(
            given,
            (3,),
            lambda f: f.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2, 1.3]}),
            figsize=(8, 7.5),
        )
        for m in self.frfs:
            (line,) = axes[0].semilogy(m.f_hz, np.abs(m.H), label=m.label)
            axes[1].plot(m.f_hz, np.degrees(np.angle(m.H)), color=line.get_color())
            if m.coherence is not None:
                axes[2].plot(m.f_hz, m.coherence, color=line.get_color())
        kind = self.frfs[0].kind
        axes[0].set_ylabel(f"|{kind}| [{KINDS[kind]}]")
        axes[0].legend(title="output / input")
        axes[1].set_ylabel("phase [deg]")
        axes[2].set_ylabel("coherence [-]")
        axes[2].set_ylim(0, 1.05)
        axes[2].set_xlabel("frequency [Hz]")
        for ax in axes:
            ax.grid(True, which="both", alpha=0.3)
        axes[0].set_title(
            title
            or f"{self.settings['estimator']} estimate ({self.settings['window']} window, "
            f"{self.settings['n_averages']} averages)"
        )
        return finish_plot(fig, path, given, axes)


#: the former name (kept as an alias)
FRFEstimate = FRFEstimateResult


def _hann(n: int) -> np.ndarray:
    # periodic Hann (as scipy.signal.get_window("hann", n)): the DFT-even form used for spectral analysis
    return 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)


def _bin_correlation(w: np.ndarray) -> np.ndarray:
    """Correlation of noise spectra at bins m = 1, 2, ... apart: rho_m = |c_m|^2, c_m = DFT(w^2)[m] / sum(w^2).

    The window multiplies the noise in time, so its spectrum is convolved
    with the window's transform and neighbouring bins share noise: Hann
    gives rho_1 = 4/9, rho_2 = 1/36 (then 0); a rectangular window none; an
    exponential window a slowly decaying (Lorentzian) sequence.
    """
    w2 = w**2
    c = np.fft.fft(w2)[1 : w.size // 2] / w2.sum()
    rho = np.abs(c) ** 2
    return np.where(rho > 1e-12, rho, 0.0)


def _nperseg(fs: float, df: float | None, nperseg: int | None, n: int) -> int:
    if nperseg is None:
        if df is None:
            raise InputError("df", MISSING, "a frequency resolution (df) or a segment length (nperseg)")
        if not (math.isfinite(df) and df > 0):
            raise InputError("df", df, "a frequency resolution > 0 Hz")
        nperseg = int(round(fs / df))
    if nperseg < 8:
        raise InputError("nperseg", nperseg, "a segment of at least 8 samples (a finer df)")
    if nperseg > n:
        raise InputError(
            "record",
            f"{n} samples ({n / fs:.6g} s)",
            f"at least {nperseg} samples ({nperseg / fs:.6g} s) for df = {fs / nperseg:.6g} Hz "
            "(a longer record or a coarser df)",
        )
    return nperseg


def estimate_frf(
    force,
    responses,
    fs: float,
    *,
    estimator: str = "H1",
    window: str = "hann",
    df: float | None = None,
    nperseg: int | None = None,
    overlap: float | None = None,
    response_quantity: str | dict = "acceleration",
    kind: str = "receptance",
    outputs: dict | None = None,
    input_dof: str | None = None,
    exp_tau: float | None = None,
    fmin: float = 0.0,
    fmax: float | None = None,
    clip_run: int = 3,
    full_scale: dict | None = None,
    trigger: float = 0.2,
    double_hit: float = 0.1,
    min_averages: int | None = None,
) -> FRFEstimate:
    """Estimate FRFs from a force record and one or more response records.

    Parameters
    ----------
    force : array_like (n,)
        Force in N.
    responses : dict
        Channel name -> response record (n,) in SI (m, m/s or m/s^2).
    fs : float
        Sampling rate, Hz.
    estimator : {"H1", "H2", "Hv"}
    window : {"hann", "rect", "impact"}
        See the module notes.
    df, nperseg : float, int
        Frequency resolution (Hz) or segment length (samples); one is needed.
        For impacts the segment is the record after each hit.
    overlap : float, optional
        Segment overlap fraction in [0, 1) (default 0.5 for hann, 0 for rect).
    response_quantity : str or dict
        ``acceleration``, ``velocity`` or ``displacement``, for all channels
        or per channel name.
    kind : {"receptance", "mobility", "accelerance"}
        Kind of the FRFs returned.
    outputs : dict, optional
        Channel name -> model DOF name (e.g. ``{"a_y_o": "y_o"}``).
    input_dof : str, optional
        Model DOF of the force.
    exp_tau : float, optional
        Exponential window time constant, s (impact window only).
    fmin, fmax : float
        Band kept, Hz (default: above 0 Hz up to Nyquist).
    clip_run, full_scale : see :func:`check_channel` (full_scale by channel name, ``"force"`` for the force).
    trigger, double_hit : see :func:`find_impacts`.
    min_averages : int, optional
        Fewest averages accepted (default 2 for hann/rect, 1 for impact).

    Returns
    -------
    FRFEstimate
    """
    if estimator not in ESTIMATORS:
        raise InputError("estimator", estimator, "one of " + ", ".join(ESTIMATORS))
    if window not in WINDOWS:
        raise InputError("window", window, "one of " + ", ".join(WINDOWS))
    if kind not in MEASURABLE_KINDS:
        raise InputError("kind", kind, "one of " + ", ".join(MEASURABLE_KINDS))
    if not (isinstance(fs, (int, float)) and math.isfinite(fs) and fs > 0):
        raise InputError("fs", fs, "a sampling rate > 0 Hz")
    f = np.asarray(force, dtype=float)
    if f.ndim != 1:
        raise InputError("force", f"shape {f.shape}", "a 1-D record")
    if not responses:
        raise InputError("response", MISSING, "at least one response channel")
    ys = {}
    for name, y in responses.items():
        y = np.asarray(y, dtype=float)
        if y.shape != f.shape:
            raise InputError(name, f"{y.size} samples", f"as many samples as the force ({f.size})")
        ys[name] = y
    full_scale = full_scale or {}
    check_channel(f, "force", fs, clip_run, full_scale.get("force"))
    for name, y in ys.items():
        check_channel(y, name, fs, clip_run, full_scale.get(name))
    if exp_tau is not None and window != "impact":
        raise InputError("exp_tau", exp_tau, "no exponential window except with window 'impact'")
    if exp_tau is not None and not (math.isfinite(exp_tau) and exp_tau > 0):
        raise InputError("exp_tau", exp_tau, "a time constant > 0 s")
    n = f.size
    nseg = _nperseg(fs, df, nperseg, n)
    quantities = {
        name: (response_quantity[name] if isinstance(response_quantity, dict) else response_quantity) for name in ys
    }
    for name, q in quantities.items():
        if q not in QUANTITY_POWER:
            raise InputError(f"{name}: quantity", q, "one of " + ", ".join(QUANTITY_POWER))

    if window == "impact":
        hits = find_impacts(f, fs, nseg, trigger=trigger, double_hit=double_hit)
        starts = np.array([h[0] for h in hits])
        F = np.stack([f[s : s + nseg] for s in starts]) - _pretrigger_offsets(f, hits, nseg, fs)[:, None]
        fw = np.zeros((len(hits), nseg))
        for j, (s, pulse_end) in enumerate(hits):
            # force window: 1 through the pulse, a short half-cosine taper, then 0 (keeps noise out)
            k = pulse_end - s
            taper = max(4, k // 4)
            fw[j, :k] = 1.0
            m = min(taper, nseg - k)
            fw[j, k : k + m] = 0.5 + 0.5 * np.cos(np.pi * np.arange(1, m + 1) / (m + 1))
        expw = np.exp(-np.arange(nseg) / fs / exp_tau) if exp_tau else np.ones(nseg)
        F = F * fw * expw
        segs = {name: np.stack([y[s : s + nseg] for s in starts]) * expw for name, y in ys.items()}
        n_avg = len(hits)
        ov = 0.0
        wnorm = np.sum(expw**2)
        w_resp = expw
    else:
        ov = (0.5 if window == "hann" else 0.0) if overlap is None else float(overlap)
        if not (0 <= ov < 1):
            raise InputError("overlap", overlap, "a fraction in [0, 1)")
        step = max(1, int(round(nseg * (1 - ov))))
        w = _hann(nseg) if window == "hann" else np.ones(nseg)
        F = sliding_window_view(f, nseg)[::step]
        F = (F - F.mean(axis=1, keepdims=True)) * w  # detrend 'constant' per segment, as scipy.signal.csd
        segs = {}
        for name, y in ys.items():
            Y = sliding_window_view(y, nseg)[::step]
            segs[name] = (Y - Y.mean(axis=1, keepdims=True)) * w
        n_avg = F.shape[0]
        wnorm = np.sum(w**2)
        w_resp = w
    need = (1 if window == "impact" else 2) if min_averages is None else min_averages
    if n_avg < need:
        raise InputError(
            "record",
            f"{n_avg} average{'s' if n_avg != 1 else ''}",
            f"at least {need} averages for a coherence and a variance (a longer record, more overlap or a coarser df)",
        )
    if window != "impact" and n_avg < 10:
        warnings.warn(
            f"only {n_avg} averages: the coherence and the H estimate are noisy (aim for >= 10)",
            DataWarning,
            stacklevel=user_stacklevel(),
        )

    rho = _bin_correlation(w_resp)
    bin_factor = 1.0 + 2.0 * float(rho.sum())
    freqs = np.fft.rfftfreq(nseg, 1 / fs)
    Ff = np.fft.rfft(F, axis=1)
    scale = 2.0 / (fs * wnorm)  # one-sided density; cancels in H and coherence
    Gff = scale * np.mean(np.abs(Ff) ** 2, axis=0)
    fmax = freqs[-1] if fmax is None else fmax
    band = (freqs > 0) & (freqs >= fmin) & (freqs <= fmax + 1e-9 * fs)
    power_out = kind_power(kind)
    frfs = []
    for name, Y in segs.items():
        Fy = np.fft.rfft(Y, axis=1)
        Gyy = scale * np.mean(np.abs(Fy) ** 2, axis=0)
        Gfy = scale * np.mean(np.conj(Ff) * Fy, axis=0)
        keep = band & (Gff > 0) & (Gyy > 0) & (np.abs(Gfy) > 0)
        if not keep.all() and (band & ~keep).any():
            warnings.warn(
                f"{name}: {int((band & ~keep).sum())} frequencies without signal dropped",
                DataWarning,
                stacklevel=user_stacklevel(),
            )
        if keep.sum() < 2:
            raise InputError(name, "no frequencies with signal", "force and response with signal in the band")
        gff, gyy, gfy = Gff[keep], Gyy[keep], Gfy[keep]
        if estimator == "H1":
            H = gfy / gff
        elif estimator == "H2":
            H = gyy / np.conj(gfy)
        else:
            H = (gyy - gff + np.sqrt((gff - gyy) ** 2 + 4 * np.abs(gfy) ** 2)) / (2 * np.conj(gfy))
        coh = np.clip(np.abs(gfy) ** 2 / (gff * gyy), 0.0, 1.0)
        fk = freqs[keep]
        H = H * (1j * 2 * np.pi * fk) ** (power_out - QUANTITY_POWER[quantities[name]])
        out_dof = (outputs or {}).get(name)
        frfs.append(
            MeasuredFRF(
                fk,
                H,
                kind,
                out_dof,
                input_dof,
                response_label=name,
                reference_label="force",
                coherence=coh,
                n_averages=n_avg,
                exp_tau_s=exp_tau,
                estimator=estimator,
                info={"response_quantity": quantities[name]},
                bin_factor=bin_factor,
            )
        )
    settings = {
        "estimator": estimator,
        "window": window,
        "fs_hz": float(fs),
        "df_hz": float(fs / nseg),
        "nperseg": int(nseg),
        "overlap": float(ov),
        "n_averages": int(n_avg),
        "kind": kind,
        "unit": KINDS[kind],
        "n_samples": int(n),
        "duration_s": n / fs,
        "exp_tau_s": exp_tau,
        "added_decay_rate_1_per_s": (1.0 / exp_tau) if exp_tau else 0.0,
        "bin_correlation_rho_1_2_3": [float(r) for r in rho[:3]],
        "bin_factor": bin_factor,
    }
    return FRFEstimate(frfs, settings)
