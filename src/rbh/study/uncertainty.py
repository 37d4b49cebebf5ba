"""Uncertainty propagation and global sensitivity over config quantities.

Distributions are given on dotted config keys, with units, in the
``[uncertainty]`` section::

    [uncertainty]
    samples = 1000            # default of --samples
    method = "lhs"            # mc | lhs | sobol (scipy.stats.qmc)
    seed = 1
    sobol_base = 128          # Saltelli base sample of the Sobol indices (0: none)
    "support.E" = {dist = "normal", mean = "60 MPa", std = "6 MPa"}
    "support.thickness" = {dist = "uniform", low = "1.9 mm", high = "2.1 mm"}
    "load.Q" = {dist = "lognormal", median = "9 kN", sigma = 0.1}   # sigma of ln Q
    "support.temperature" = {dist = "triangular", low = "10 degC", mode = "25 degC", high = "40 degC"}
    [uncertainty.limits]      # constraints: quantity -> min and/or max (SI or with units)
    f1_hz = {min = "45 Hz"}

Samples are drawn in the unit hypercube (Monte Carlo with a seeded
generator, Latin hypercube or scrambled Sobol points) and mapped through
each distribution's inverse CDF; the variants are evaluated by the batched
sweep (paired mode), so a dask client runs them the same way.  Reported:
mean, standard deviation and the 5/50/95 % quantiles of the natural
frequencies, the first FRF peak, the static strains; the probability that
each constraint fails (every layer's strain against its allowable strain,
and the ``limits``); and Sobol first-order and total indices with
bootstrap confidence intervals (SALib, Saltelli's sampling scheme).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from ..errors import MISSING, InputError

__all__ = [
    "DISTRIBUTIONS",
    "Distribution",
    "UncertaintySettings",
    "UncertaintyResult",
    "from_config",
    "propagate",
    "sample_unit",
    "sobol_indices",
    "uncertainty",
]

DISTRIBUTIONS = {
    "normal": ("mean", "std"),
    "uniform": ("low", "high"),
    "lognormal": ("median", "sigma"),
    "triangular": ("low", "mode", "high"),
}
METHODS = ("mc", "lhs", "sobol")
_UNIT_FREE = {"sigma"}  # parameters that are plain numbers
_RATE_WORDS = ("rpm", "rps", "rev", "turn", "cycle")

#: Unit-cube samples are kept this far from 0 and 1 (the inverse CDF of a normal is infinite there).
_U_EPS = 1e-12


@dataclass(frozen=True)
class Distribution:
    """One uncertain config quantity: key, law, SI parameters, SI unit symbol."""

    key: str
    dist: str
    params: Mapping[str, float]
    unit: str = ""

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """The inverse CDF: unit-interval samples -> values in SI."""
        from scipy import stats

        u = np.clip(np.asarray(u, dtype=float), _U_EPS, 1 - _U_EPS)
        p = self.params
        if self.dist == "normal":
            return stats.norm.ppf(u, loc=p["mean"], scale=p["std"])
        if self.dist == "uniform":
            return p["low"] + u * (p["high"] - p["low"])
        if self.dist == "lognormal":
            return p["median"] * np.exp(p["sigma"] * stats.norm.ppf(u))
        c = (p["mode"] - p["low"]) / (p["high"] - p["low"])
        return stats.triang.ppf(u, c, loc=p["low"], scale=p["high"] - p["low"])

    @property
    def mean(self) -> float:
        p = self.params
        return {
            "normal": lambda: p["mean"],
            "uniform": lambda: 0.5 * (p["low"] + p["high"]),
            "lognormal": lambda: p["median"] * math.exp(0.5 * p["sigma"] ** 2),
            "triangular": lambda: (p["low"] + p["mode"] + p["high"]) / 3,
        }[self.dist]()

    @property
    def std(self) -> float:
        p = self.params
        if self.dist == "normal":
            return p["std"]
        if self.dist == "uniform":
            return (p["high"] - p["low"]) / math.sqrt(12)
        if self.dist == "lognormal":
            s2 = p["sigma"] ** 2
            return p["median"] * math.sqrt((math.exp(s2) - 1) * math.exp(s2))
        a, b, c = p["low"], p["high"], p["mode"]
        return math.sqrt((a * a + b * b + c * c - a * b - a * c - b * c) / 18)


@dataclass(frozen=True)
class UncertaintySettings:
    """The ``[uncertainty]`` section, read and checked."""

    distributions: tuple[Distribution, ...] = ()
    samples: int = 1000
    method: str = "lhs"
    seed: int | None = 0
    sobol_base: int = 128
    limits: Mapping[str, Mapping[str, float]] = field(default_factory=dict)


def _si_param(value, name: str) -> tuple[float, str]:
    from .sweep import _quantity, _si

    if isinstance(value, bool):
        raise InputError(name, value, "a number or a quantity with units")
    if isinstance(value, (int, float)):
        if not math.isfinite(value):
            raise InputError(name, value, "a finite value")
        return float(value), ""
    if not isinstance(value, str):
        raise InputError(name, value, "a number or a quantity with units, e.g. '60 MPa'")
    q = _quantity(value, name)
    if any(w in f"{q.units}" for w in _RATE_WORDS):
        raise InputError(name, value, "a rate in Hz (revolutions per time are ambiguous as SI rates here)")
    return _si(q)


def _distribution(key: str, entry, path: str) -> Distribution:
    from ..fields import Fields

    if not isinstance(entry, dict):
        raise InputError(path, entry, 'a table such as {dist = "normal", mean = "60 MPa", std = "6 MPa"}')
    f = Fields(entry, path)
    dist = f.choice("dist", tuple(DISTRIBUTIONS))
    params, units = {}, set()
    for name in DISTRIBUTIONS[dist]:
        raw = f.raw(name)
        if name in _UNIT_FREE:
            v = f.number(name, low=0, low_open=True)
        else:
            v, u = _si_param(raw, f.name(name))
            units.add(u)
        params[name] = float(v)
    f.finish()
    named = {u for u in units if u}
    if len(named) > 1:
        raise InputError(path, entry, f"parameters of one dimension (got {', '.join(sorted(named))})")
    if dist == "normal" and not params["std"] > 0:
        raise InputError(f"{path}.std", entry["std"], "a standard deviation > 0")
    if dist == "uniform" and not params["high"] > params["low"]:
        raise InputError(f"{path}.high", entry["high"], f"a value > low ({entry['low']})")
    if dist == "lognormal" and not params["median"] > 0:
        raise InputError(f"{path}.median", entry["median"], "a median > 0")
    if dist == "triangular" and not (
        params["low"] <= params["mode"] <= params["high"] and params["high"] > params["low"]
    ):
        raise InputError(f"{path}.mode", entry["mode"], "low <= mode <= high with low < high")
    return Distribution(key, dist, params, named.pop() if named else "")


def from_config(fields) -> UncertaintySettings:
    """Read ``[uncertainty]`` (see the module docstring)."""
    d = UncertaintySettings()
    samples = int(fields.number("samples", d.samples, low=2, high=10_000_000, integer=True))
    method = fields.choice("method", METHODS, d.method)
    seed = fields.raw("seed", d.seed, note="an integer >= 0, or omitted")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise InputError(fields.name("seed"), seed, "an integer >= 0")
    base = int(fields.number("sobol_base", d.sobol_base, low=0, high=1_000_000, integer=True))
    limits = {}
    lim = fields.raw(
        "limits", {}, note='a table: result quantity -> {min, max}, e.g. `limits = {f1_hz = {min = "45 Hz"}}`'
    )
    if not isinstance(lim, dict):
        raise InputError(fields.name("limits"), lim, "a table quantity -> {min, max}")
    for q, entry in lim.items():
        path = f"{fields.name('limits')}.{q}"
        if not isinstance(entry, dict) or not entry or set(entry) - {"min", "max"}:
            raise InputError(path, entry, 'a table with min and/or max, e.g. {min = "45 Hz"}')
        limits[q] = {k: _si_param(v, f"{path}.{k}")[0] for k, v in entry.items()}
    dists = []
    for key in list(fields.table):
        if key in ("samples", "method", "seed", "sobol_base", "limits"):
            continue
        if "." not in key:
            continue  # not a dotted config key nor a setting: left unread, so finish() names it
        fields.raw(key)
        dists.append(_distribution(key, fields.table[key], fields.name(f'"{key}"')))
    return UncertaintySettings(tuple(dists), samples, method, seed, base, limits)


# --------------------------------------------------------------------------- sampling


def sample_unit(n: int, d: int, method: str, seed: int | None) -> np.ndarray:
    """``n`` points in the unit hypercube [0, 1)^d: ``mc`` (seeded numpy generator), ``lhs`` or ``sobol``."""
    from scipy.stats import qmc

    if method not in METHODS:
        raise InputError("method", method, "one of " + ", ".join(METHODS))
    rng = np.random.default_rng(seed)
    if method == "mc":
        return rng.random((n, d))
    if method == "lhs":
        return qmc.LatinHypercube(d, seed=rng).random(n)
    import warnings

    with warnings.catch_warnings():
        # balance properties need n = 2^m; other n are still a valid (less balanced) scrambled sequence
        warnings.filterwarnings("ignore", message="The balance properties of Sobol", category=UserWarning)
        return qmc.Sobol(d, scramble=True, seed=rng).random(n)


def sobol_indices(
    names, ppfs, evaluate: Callable[[np.ndarray], Mapping[str, np.ndarray]], base: int, seed: int | None
) -> dict:
    """First-order and total Sobol indices with 95 % bootstrap intervals (SALib, Saltelli sampling).

    Parameters
    ----------
    names : sequence of str
        The inputs.
    ppfs : sequence of callables
        Inverse CDFs mapping unit-interval samples to each input's values.
    evaluate : callable
        ``evaluate(X (n, d)) -> {quantity: values (n,)}``.
    base : int
        Saltelli base sample N; ``N (d + 2)`` evaluations.

    Returns
    -------
    dict
        quantity -> input -> {"S1", "S1_conf", "ST", "ST_conf"}; a quantity
        that does not vary (or is not finite everywhere) is left out.
    """
    from SALib.analyze import sobol as sobol_analyze
    from SALib.sample import sobol as sobol_sample

    d = len(names)
    problem = {"num_vars": d, "names": list(names), "bounds": [[0.0, 1.0]] * d}
    U = sobol_sample.sample(problem, base, calc_second_order=False, scramble=True, seed=seed)
    X = np.column_stack([ppf(U[:, j]) for j, ppf in enumerate(ppfs)])
    Y = evaluate(X)
    out = {}
    for q, y in Y.items():
        y = np.asarray(y, dtype=float)
        if not np.all(np.isfinite(y)) or np.ptp(y) <= 1e-12 * max(np.max(np.abs(y)), 1e-300):
            continue
        res = sobol_analyze.analyze(
            problem, y, calc_second_order=False, conf_level=0.95, seed=seed, print_to_console=False
        )
        out[q] = {
            n: {
                "S1": float(res["S1"][j]),
                "S1_conf": float(res["S1_conf"][j]),
                "ST": float(res["ST"][j]),
                "ST_conf": float(res["ST_conf"][j]),
            }
            for j, n in enumerate(names)
        }
    return out


# --------------------------------------------------------------------------- the study


def quantities(ds) -> dict[str, tuple[np.ndarray, str]]:
    """Scalar quantities per design from a sweep dataset: name -> (values (N,), unit)."""
    out = {}
    if "f_n_hz" in ds:
        f = ds.f_n_hz.values
        for k in range(f.shape[-1]):
            out[f"f{k + 1}_hz"] = (f[..., k], "Hz")
    if "peak_amplitude_m_per_n" in ds:
        for j, pair in enumerate(ds.pair.values):
            tag = "" if ds.sizes["pair"] == 1 else f"_{str(pair).replace('/', '_')}"
            out[f"peak1_f{tag}_hz"] = (ds.peak_f_hz.values[:, j, 0], "Hz")
            out[f"peak1_amplitude{tag}_m_per_n"] = (ds.peak_amplitude_m_per_n.values[:, j, 0], "m/N")
    for name, da in ds.data_vars.items():
        if (
            da.dims == ("design",)
            and (name.endswith("strain") or name.endswith("deflection_m"))
            and not name.endswith("allowable_strain")
        ):
            out[name] = (da.values, da.attrs.get("units", ""))
    return out


@dataclass(frozen=True)
class UncertaintyResult:
    """Statistics of the sampled quantities, constraint failure probabilities and Sobol indices."""

    settings: UncertaintySettings
    method: str
    samples: int
    seed: int | None
    values: Mapping[str, np.ndarray] = field(repr=False)
    units: Mapping[str, str]
    failure: Mapping[str, float]
    sobol: Mapping[str, Any]
    inputs: Mapping[str, np.ndarray] = field(repr=False)

    def statistics(self) -> dict:
        out = {}
        for q, v in self.values.items():
            v = v[np.isfinite(v)]
            if v.size == 0:
                continue
            p05, p50, p95 = np.quantile(v, [0.05, 0.5, 0.95])
            out[q] = {
                "mean": float(v.mean()),
                "std": float(v.std(ddof=1)) if v.size > 1 else 0.0,
                "p05": float(p05),
                "p50": float(p50),
                "p95": float(p95),
                "finite_samples": int(v.size),
            }
        return out

    def to_dict(self) -> dict:
        return {
            "analysis": "uncertainty",
            "method": self.method,
            "samples": self.samples,
            "seed": self.seed,
            "inputs": {d.key: {"dist": d.dist, **d.params, "units": d.unit} for d in self.settings.distributions},
            "quantities": self.statistics(),
            "units": dict(self.units),
            "failure_probability": dict(self.failure),
            "sobol": self.sobol,
        }

    def to_json(self) -> str:
        import json

        from ..results import jsonable

        return json.dumps(jsonable(self.to_dict()), indent=2)

    def summary(self) -> str:
        lines = [
            f"uncertainty: {self.samples} samples ({self.method}, seed {self.seed}) of "
            + ", ".join(f"{d.key} ~ {d.dist}" for d in self.settings.distributions),
            f"{'quantity':<28} {'mean':>12} {'std':>11} {'p05':>12} {'p50':>12} {'p95':>12}  unit",
        ]
        for q, s in self.statistics().items():
            lines.append(
                f"{q:<28} {s['mean']:>12.5g} {s['std']:>11.4g} {s['p05']:>12.5g} {s['p50']:>12.5g} "
                f"{s['p95']:>12.5g}  {self.units[q]}"
            )
        for c, p in self.failure.items():
            lines.append(f"P(fail: {c}) = {p:.4g}")
        for q, by in self.sobol.items():
            lines.append(
                f"Sobol indices of {q}: "
                + "; ".join(
                    f"{k} S1 {v['S1']:.3f}±{v['S1_conf']:.3f}, ST {v['ST']:.3f}±{v['ST_conf']:.3f}"
                    for k, v in by.items()
                )
            )
        return "\n".join(lines)

    def plot(self, path=None, ax=None):
        """Histograms of up to four quantities and a bar chart of the Sobol indices of the first.

        Parameters
        ----------
        path : str or path-like, optional
            Where to save the figure as PNG.
        ax : matplotlib Axes or sequence of Axes, optional
            Draw into these, one per panel: the histograms in order, then the
            Sobol bars (if the sampling computed indices).

        Returns
        -------
        matplotlib.figure.Figure or the given axes
            A new figure, or ``ax`` when given.
        """
        from ..results import finish_plot, plot_axes

        names = []
        preferred = ["f1_hz", "peak1_amplitude_m_per_n", "support_strain"]
        for q in preferred + [q for q in self.values if q not in preferred]:
            v = self.values.get(q)
            # the x and y members of an isotropic pair are the same numbers: one histogram
            if (
                v is not None
                and np.any(np.isfinite(v))
                and not any(np.array_equal(v, self.values[p], equal_nan=True) for p in names)
            ):
                names.append(q)
        names = names[:4]
        has_sobol = bool(self.sobol)
        ncol = len(names) + (1 if has_sobol else 0)
        given = ax
        fig, axes = plot_axes(
            given,
            (max(ncol, 1),),
            lambda f: f.subplots(1, max(ncol, 1), squeeze=False)[0],
            figsize=(4.2 * max(ncol, 1), 3.8),
        )
        stats = self.statistics()
        for ax, q in zip(axes[: len(names)], names, strict=True):  # then the Sobol panel, if any
            v = self.values[q][np.isfinite(self.values[q])]
            ax.hist(v, bins=min(50, max(10, v.size // 20)), color="tab:blue", alpha=0.8)
            for key, style in (("p05", ":"), ("p50", "-"), ("p95", ":")):
                ax.axvline(stats[q][key], color="k", ls=style, lw=1)
            ax.set_xlabel(f"{q} [{self.units[q]}]")
            ax.set_ylabel("samples")
            ax.set_title(f"{q}: p05/p50/p95")
        if has_sobol:
            ax = axes[-1]
            q = next(iter(self.sobol))
            keys = list(self.sobol[q])
            x = np.arange(len(keys))
            s1 = [self.sobol[q][k]["S1"] for k in keys]
            st = [self.sobol[q][k]["ST"] for k in keys]
            ax.bar(x - 0.2, s1, 0.4, yerr=[self.sobol[q][k]["S1_conf"] for k in keys], label="S1", capsize=3)
            ax.bar(x + 0.2, st, 0.4, yerr=[self.sobol[q][k]["ST_conf"] for k in keys], label="ST", capsize=3)
            ax.set_xticks(x, keys, rotation=20, ha="right")
            ax.set_ylabel("Sobol index")
            ax.set_title(f"sensitivity of {q}")
            ax.legend()
            ax.grid(True, axis="y", alpha=0.3)
        return finish_plot(fig, path, given, axes)


def settings_of(machine) -> UncertaintySettings:
    s = machine.extras.get("uncertainty")
    if s is None or not s.distributions:
        raise InputError(
            "uncertainty",
            MISSING,
            "an [uncertainty] section with at least one distribution, e.g. "
            '"support.E" = {dist = "normal", mean = "60 MPa", std = "6 MPa"}',
        )
    return s


def propagate(
    machine_or_config,
    samples: int | None = None,
    method: str | None = None,
    seed=None,
    sobol_base: int | None = None,
    outputs=("modes", "peaks", "static"),
    overrides=(),
    client=None,
    chunk_size: int | None = None,
    progress: bool | None = None,
) -> UncertaintyResult:
    """Sample the ``[uncertainty]`` distributions, evaluate the variants, summarise.

    Parameters default to the ``[uncertainty]`` settings; ``seed`` makes
    the run reproducible (the same seed gives the same numbers exactly).
    """
    from .sweep import CHUNK, Description, plan, run, to_dataset

    desc = Description.of(machine_or_config, overrides)
    machine = desc.machine()
    st = settings_of(machine)
    samples = st.samples if samples is None else samples
    method = st.method if method is None else method
    seed = st.seed if seed is None else seed
    base = st.sobol_base if sobol_base is None else sobol_base
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2:
        raise InputError("samples", samples, "an integer >= 2")
    if isinstance(base, bool) or not isinstance(base, int) or base < 0:
        raise InputError("sobol_base", base, "an integer >= 0")
    dists = st.distributions
    keys = [d.key for d in dists]

    def evaluate(X: np.ndarray, label: str) -> tuple[dict, dict, Any]:
        from ..plausibility import derived_inputs

        vary = {k: X[:, j] for j, k in enumerate(keys)}
        with derived_inputs(keys):  # samples are rbh's numbers, not bare numbers of the user's
            p = plan(machine, vary, outputs, "paired")
            ds = to_dataset(p, run(p, chunk_size or CHUNK, client, progress, label))
        q = quantities(ds)
        return {k: v for k, (v, _) in q.items()}, {k: u for k, (_, u) in q.items()}, ds

    import warnings

    U = sample_unit(samples, len(dists), method, seed)
    X = np.column_stack([d.ppf(U[:, j]) for j, d in enumerate(dists)])
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r".*exceeds the allowable strain")  # counted in failure_probability
        values, units, ds = evaluate(X, f"uncertainty ({method} samples)")
        failure = _failures(ds, values, st.limits)
        sob = {}
        if base:
            sob = sobol_indices(
                keys,
                [d.ppf for d in dists],
                lambda Xs: evaluate(Xs, "uncertainty (Sobol, Saltelli samples)")[0],
                base,
                seed,
            )
    return UncertaintyResult(
        st, method, samples, seed, values, units, failure, sob, {k: X[:, j] for j, k in enumerate(keys)}
    )


def _failures(ds, values, limits) -> dict:
    out = {}
    for name in ds.data_vars:
        if name.endswith("_allowable_strain"):
            link = name[: -len("_allowable_strain")]
            strain = f"{link}_strain"
            if strain in ds:
                s, a = ds[strain].values, ds[name].values
                out[f"{strain} > {name}"] = float(np.mean(s > a))
    for q, lim in limits.items():
        if q not in values:
            raise InputError(f"uncertainty.limits.{q}", q, "a computed quantity, one of " + ", ".join(values))
        v = values[q]
        bad = np.zeros(v.shape, dtype=bool)
        text = []
        if "min" in lim:
            bad |= ~(v >= lim["min"])
            text.append(f"{q} < {lim['min']:g}")
        if "max" in lim:
            bad |= ~(v <= lim["max"])
            text.append(f"{q} > {lim['max']:g}")
        out[" or ".join(text)] = float(np.mean(bad))
    return out


#: ``rbh.uncertainty(...)``: the public name of :func:`propagate`.
uncertainty = propagate
