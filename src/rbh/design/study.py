"""Choosing an insert: the design space, its refinement, feasibility, optimum and Pareto front.

A design is a choice of categorical values (layer ``support.type``,
``support.material``, any key with a list of values) and continuous values
(dataclass fields of the layer, e.g. ``support.thickness``, ``support.area``).
Every category is a base machine (:class:`rbh.design.batch.Category`); its
continuous variables start on a uniform grid (``grid`` points per variable,
the tensor product) and are refined where it matters:

* feasibility boundaries: every pair of neighbouring points (along one axis)
  of which one is feasible and the other not is bisected ``refine`` times,
  keeping the pair that straddles the boundary, so the boundary is located to
  (range / (grid - 1)) / 2^refine along that axis;
* the optimum: around the best feasible point a compass search halves its
  step ``refine`` times along each axis.

The best design minimises (or, for ``margin``, maximises) the objective over
every feasible design evaluated; with two objectives the non-dominated
feasible designs are the Pareto front.  An infeasible region (a contiguous run of
infeasible designs along the continuous variable) is reported with its
*binding* constraint, the one violated by most of its designs (ties: the
larger total violation, normalised by the limit), and every constraint
violated in it; with several continuous variables the infeasible designs are
grouped by the constraint each violates most (violation normalised by the
limit), each group with its bounding box.  At the optimum the constraint closest to its limit is the
active one.

Changing ``support.type`` keeps the layer's material, thickness and
temperature and its projected area A (a shear pad's ``area``): a
compression pad becomes one square pad of side sqrt(A) compressed along the
load (``pads_y = 1``), a bushing a sleeve of inner radius ``bushing_radius``
(default 70 mm, the examples' assumption) and length A / (2 a).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import MISSING, InputError
from ..progress import Progress
from ..results import Result
from .batch import METHODS, METRICS, Category, evaluate_designs

# the pieces live in modules named after what they are; their names stay importable from here
from .formatting import _fmt, _fmt_metric, _metric_unit
from .layer_types import _COMMON_KEYS, _category_machine, _convert_type  # noqa: F401
from .pareto import _pareto
from .plot import plot_design_space
from .refine import compass_search, refine_boundaries
from .space import (  # noqa: F401
    FIELD_DIMENSION,
    LAYER_TYPES,
    METRIC_DIMENSION,
    METRIC_KEY,
    Constraint,
    Variable,
    _si,
    parse_constraint,
    parse_vary,
)

__all__ = ["Constraint", "DesignResult", "Variable", "parse_constraint", "parse_vary", "run_design"]

MAX_DESIGNS = 2_000_000
DEFAULT_SPEEDS = 300


@dataclass
class DesignResult(Result):
    """Every evaluated design with its metrics, feasibility, best and Pareto designs."""

    variables: list
    constraints: list
    objectives: list
    operating: tuple
    categories: list  # labels (dict) per category
    cat_index: np.ndarray  # (N,)
    values: dict  # continuous key -> (N,)
    metrics: dict  # metric -> (N,)
    criticals: list
    feasible: np.ndarray
    violation: np.ndarray  # (N, n_constraints)
    best: int | None
    pareto: np.ndarray
    tolerance: dict
    info: dict = field(default_factory=dict)

    # -- helpers
    def design(self, i: int) -> dict:
        values = {v.key: self.categories[self.cat_index[i]].get(v.key) for v in self.variables if not v.continuous}
        values.update({k: float(a[i]) for k, a in self.values.items()})
        return {
            "values": values,
            "objectives": {METRIC_KEY[o]: self._metric_out(o, i) for o in self.objectives},
            "constraints": {
                c.text: {
                    "value": self._metric_out(c.metric, i),
                    "unit": _metric_unit(c.metric),
                    "ok": bool(self.violation[i, j] <= 0),
                }
                for j, c in enumerate(self.constraints)
            },
            "metrics": {
                METRIC_KEY[m]: self._metric_out(m, i)
                for m in METRICS
                if np.isfinite(self.metrics[m]).any() or m in ("margin", "api_margin")
            },
            "critical_speeds_rpm": self.criticals[i],
            "feasible": bool(self.feasible[i]),
        }

    def _metric_out(self, m: str, i: int):
        v = float(self.metrics[m][i])
        if math.isnan(v) or math.isinf(v):
            return None  # inf: no critical in the sweep (margin) or runaway (temperature)
        return v - 273.15 if m == "temperature" else v

    def binding(self) -> dict:
        """Per category: contiguous infeasible runs along the first continuous variable and what binds."""
        out = {}
        cont = [v for v in self.variables if v.continuous]
        for ci, label in enumerate(self.categories):
            name = ", ".join(f"{k}={v}" for k, v in label.items()) or "base"
            idx = np.flatnonzero(self.cat_index == ci)
            if not cont:
                bad = idx[~self.feasible[idx]]
                out[name] = [self._region(bad)] if bad.size else []
                continue
            if len(cont) > 1:
                # several continuous variables: one region per most-violated constraint, with its bounding box
                bad = idx[~self.feasible[idx]]
                worst = np.argmax(self.violation[bad], axis=1) if bad.size else np.zeros(0, dtype=int)
                regions = []
                for j in np.unique(worst):
                    members = bad[worst == j]
                    r = self._region(members)
                    r["binding"] = self.constraints[int(j)].text
                    r["range"] = {
                        v.key: [float(self.values[v.key][members].min()), float(self.values[v.key][members].max())]
                        for v in cont
                    }
                    regions.append(r)
                out[name] = regions
                continue
            key = cont[0].key
            order = idx[np.argsort(self.values[key][idx], kind="stable")]
            regions, run = [], []
            for i in order:
                if not self.feasible[i]:
                    run.append(i)
                elif run:
                    regions.append(self._region(np.array(run), key))
                    run = []
            if run:
                regions.append(self._region(np.array(run), key))
            out[name] = regions
        return out

    def _region(self, members: np.ndarray, key: str | None = None) -> dict:
        viol = self.violation[members]
        # the constraint violated by most designs of the region (ties: the larger total violation)
        counts = (viol > 0).sum(axis=0)
        total = np.where(np.isfinite(viol), np.maximum(viol, 0), 1e300).sum(axis=0)
        binding = self.constraints[int(np.lexsort((total, counts))[-1])].text if len(self.constraints) else None
        d = {
            "designs": int(members.size),
            "binding": binding,
            "violated": sorted(
                {self.constraints[j].text for j in range(len(self.constraints)) if (viol[:, j] > 0).any()}
            ),
        }
        if key is not None:
            d["range"] = {key: [float(self.values[key][members].min()), float(self.values[key][members].max())]}
        return d

    def best_by_category(self) -> dict:
        """The best feasible design of every category (first objective), by category label."""
        o = self.objectives[0]
        score = -METRICS[o][1] * self.metrics[o]
        out = {}
        for ci, label in enumerate(self.categories):
            name = ", ".join(f"{k}={v}" for k, v in label.items()) or "base"
            idx = np.flatnonzero((self.cat_index == ci) & self.feasible)
            out[name] = None if not idx.size else self.design(int(idx[np.nanargmin(score[idx])]))
        return out

    def active_constraint(self) -> str | None:
        """What binds the optimum: a constraint within 1 % of its limit, else a bound of a variable, else None."""
        if self.best is None:
            return None
        b = self.best
        cont = [v for v in self.variables if v.continuous]
        if self.constraints and cont:
            # the nearest infeasible design of the same category, if it is a refinement step away, says what binds
            same = np.flatnonzero((self.cat_index == self.cat_index[b]) & ~self.feasible)
            if same.size:
                d = np.max(
                    [
                        np.abs(self.values[v.key][same] - self.values[v.key][b]) / max(self.tolerance[v.key], 1e-300)
                        for v in cont
                    ],
                    axis=0,
                )
                k = int(np.argmin(d))
                if d[k] <= 2.5:
                    return self.constraints[int(np.argmax(self.violation[same[k]]))].text
        if self.constraints:
            v = self.violation[b]
            j = int(np.argmax(v))
            if v[j] > -0.01:
                return self.constraints[j].text
        for var in self.variables:
            if var.continuous:
                x = self.values[var.key][self.best]
                tol = 1e-9 * (var.high - var.low)
                if abs(x - var.low) <= tol:
                    return f"the lower bound of {var.key}"
                if abs(x - var.high) <= tol:
                    return f"the upper bound of {var.key}"
        return None

    def to_dict(self) -> dict:
        units = {
            v.key: "m"
            if v.continuous and v.field_name in ("thickness", "length", "width", "inner_radius")
            else ("m^2" if v.continuous and v.field_name == "area" else ("SI" if v.continuous else "-"))
            for v in self.variables
        }
        units.update(
            {
                "margin": "fraction (0.2 = 20 %)",
                "api_margin": "fraction",
                "foundation_force_n": "N",
                "amplitude_m": "m",
                "static_deflection_m": "m",
                "strain": "-",
                "temperature_c": "degC",
                "critical_speeds_rpm": "rev/min",
                "evaluated": "count (designs)",
                "feasible": "count (designs; a design's own: bool)",
                "designs": "count",
                "designs_by_modal_expansion": "count (designs)",
                "designs_by_direct_solve": "count (designs)",
            }
        )
        return {
            "analysis": "insert design",
            "evaluated": int(self.cat_index.size),
            "feasible": int(self.feasible.sum()),
            "operating_rpm": [60 * self.operating[0], 60 * self.operating[1]],
            "variables": [
                {
                    "key": v.key,
                    **(
                        {"low": v.low, "high": v.high, "unit": units[v.key]}
                        if v.continuous
                        else {"values": list(v.values)}
                    ),
                }
                for v in self.variables
            ],
            "constraints": [c.text for c in self.constraints],
            "objectives": list(self.objectives),
            "best": None
            if self.best is None
            else {**self.design(self.best), "active_constraint": self.active_constraint()},
            "pareto": [self.design(int(i)) for i in self.pareto] if len(self.objectives) > 1 else [],
            "best_by_category": self.best_by_category() if len(self.categories) > 1 else {},
            "binding": self.binding(),
            "tolerance": self.tolerance,
            "units": units,
            "model": self.info,
        }

    def csv_rows(self):
        cat_keys = [v.key for v in self.variables if not v.continuous]
        cont = list(self.values)
        ms = [m for m in METRICS if np.isfinite(self.metrics[m]).any() or m in ("margin", "api_margin")]
        header = cat_keys + cont + [METRIC_KEY[m] for m in ms] + ["feasible"]
        rows = []
        for i in range(self.cat_index.size):
            label = self.categories[self.cat_index[i]]
            rows.append(
                [label.get(k) for k in cat_keys]
                + [float(self.values[k][i]) for k in cont]
                + [("" if (x := self._metric_out(m, i)) is None else x) for m in ms]
                + [bool(self.feasible[i])]
            )
        return header, rows

    def summary(self) -> str:
        lines = [
            f"{self.cat_index.size} designs evaluated, {int(self.feasible.sum())} feasible; operating band "
            f"{60 * self.operating[0]:.5g}-{60 * self.operating[1]:.5g} rpm",
            "constraints: " + (", ".join(c.text for c in self.constraints) or "none"),
            "objective" + ("s" if len(self.objectives) > 1 else "") + ": " + ", ".join(self.objectives),
        ]
        if self.best is None:
            lines.append("no feasible design")
        else:
            d = self.design(self.best)
            vals = ", ".join(f"{k} = {_fmt(k, v)}" for k, v in d["values"].items())
            lines.append(f"best: {vals}")
            lines.append("  " + ", ".join(f"{k} = {_fmt_metric(k, v)}" for k, v in d["metrics"].items()))
            crit = d["critical_speeds_rpm"] or []
            lines.append("  critical speeds: " + (", ".join(f"{c:.5g} rpm" for c in crit) or "none in the sweep"))
            lines.append(f"  binding at the optimum: {self.active_constraint() or 'none'}")
        if len(self.categories) > 1:
            obj = METRIC_KEY[self.objectives[0]]
            for name, d in self.best_by_category().items():
                if d is None:
                    lines.append(f"best of [{name}]: no feasible design")
                else:
                    vals = ", ".join(f"{k} = {_fmt(k, v)}" for k, v in d["values"].items() if k in self.values)
                    lines.append(f"best of [{name}]: {vals}, {obj} = {_fmt_metric(obj, d['objectives'][obj])}")
        if len(self.objectives) > 1:
            lines.append(f"Pareto front: {len(self.pareto)} designs")
        for cat, regions in self.binding().items():
            for r in regions:
                rng = "".join(f" {k} {_fmt(k, a)}..{_fmt(k, b)}" for k, (a, b) in r.get("range", {}).items())
                lines.append(f"infeasible [{cat}]{rng}: {r['binding']} binds")
        return "\n".join(lines)

    def plot(self, path=None, ax=None):
        """The design space: critical speeds and the first objective over one continuous variable (two
        panels), else the designs over two variables or the feasible share per category (one panel)."""
        return plot_design_space(self, path, ax)


def run_design(
    machine,
    operating,
    variables,
    constraints=(),
    objectives=("foundation_force",),
    speeds_hz=None,
    grid: int = 41,
    refine: int = 12,
    bushing_radius: float = 0.07,
    temperatures: int = 61,
    progress: bool | None = None,
    method: str = "auto",
) -> DesignResult:
    """Evaluate, refine and rank the designs (see the module notes).

    Parameters
    ----------
    machine : Machine
        The base design; ``machine.extras["unbalance"]`` is the excitation (required).
    operating : (float, float)
        Operating band, rev/s.
    variables : list of Variable
    constraints : list of Constraint
    objectives : sequence of str
        One or two metric names.
    speeds_hz : ndarray, optional
        Speed grid of the critical-speed search (default 0.02 .. 2.5 x the top of the band, 400 points).
    grid, refine : int
        Initial points per continuous variable; refinement rounds.
    method : {"auto", "direct"}
        How designs are evaluated (:func:`rbh.design.batch.evaluate_designs`): ``"auto"`` through the
        batched modal expansion of :mod:`rbh.analysis.batch` where the layer's coefficients are constant,
        else by the batched direct solve; ``"direct"`` the direct solve for every design (the reference).
    """
    if not variables:
        raise InputError("vary", MISSING, "at least one variable in `vary`: KEY=RANGE or KEY=A,B")
    keys = [v.key for v in variables]
    if len(set(keys)) != len(keys):
        raise InputError("vary", keys, "each key varied once")
    objectives = list(objectives)
    if not 1 <= len(objectives) <= 2 or any(o not in METRICS for o in objectives):
        raise InputError("objective", objectives, "one or two of " + ", ".join(METRICS))
    if not 2 <= grid <= 100_000:
        raise InputError("grid", grid, "2 to 100000 points per continuous variable")
    if not 0 <= refine <= 40:
        raise InputError("refine", refine, "0 to 40 refinement rounds")
    if method not in METHODS:
        raise InputError("method", method, "one of " + ", ".join(METHODS))
    spec = machine.extras.get("unbalance")
    if spec is None:
        raise InputError(
            "unbalance",
            MISSING,
            "an [unbalance] section (grade, eccentricity or moment): the excitation of the designs",
        )
    lo, hi = operating
    if speeds_hz is None:
        speeds_hz = np.linspace(0.02 * hi, 2.5 * hi, DEFAULT_SPEEDS)
    band = np.linspace(lo, hi, 5) if hi > lo else np.array([lo])
    cont = [v for v in variables if v.continuous]
    cats = [v for v in variables if not v.continuous]
    total = (grid ** len(cont)) * math.prod(len(v.values) for v in cats)
    if total > MAX_DESIGNS:
        raise InputError("grid", grid, f"a design space of at most {MAX_DESIGNS} initial designs (gives {total})")
    need_T = "temperature" in objectives or any(c.metric == "temperature" for c in constraints)
    thermal = machine.extras.get("thermal")
    if need_T and thermal is None:
        from ..analysis.thermal import ThermalSettings

        thermal = ThermalSettings()
    U = spec.moment_kg_m(machine.masses, hi)
    categories, cat_objs = [], []
    for combo in itertools.product(*[v.values for v in cats]) if cats else [()]:
        label = dict(zip([v.key for v in cats], combo, strict=True))
        m = _category_machine(machine.raw, label, bushing_radius, machine.source, machine.base_dir)
        for v in cont:
            if not hasattr(m.support, v.field_name) or not isinstance(getattr(m.support, v.field_name), (int, float)):
                raise InputError("vary", v.key, f"a numeric field of the {getattr(m.support, 'kind', '?')} layer")
        cat_objs.append(
            Category(m, speeds_hz, band, U, spec.node, spec.phase, thermal if need_T else None, temperatures, label)
        )
        categories.append(label)
    axes = [np.linspace(v.low, v.high, grid) for v in cont]
    step = {v.key: (v.high - v.low) / (grid - 1) for v in cont}

    records = {
        "cat": [],
        "values": {v.key: [] for v in cont},
        "metrics": {m: [] for m in METRICS},
        "crit": [],
        "path": [],
    }
    seen: set = set()
    bar = Progress(None, "design", progress)

    def evaluate(ci: int, points: list[tuple]):
        pts = []
        for p in points:
            key = (ci,) + tuple(round(x, 15) for x in p)
            if key not in seen:
                seen.add(key)
                pts.append(p)
        if not pts:
            return
        res = evaluate_designs(
            cat_objs[ci],
            [{v.field_name: x for v, x in zip(cont, p, strict=True)} for p in pts],
            operating,
            need_T,
            method,
        )
        records["path"].extend(res["path"].tolist())
        records["cat"].extend([ci] * len(pts))
        for j, v in enumerate(cont):
            records["values"][v.key].extend(p[j] for p in pts)
        for m in METRICS:
            records["metrics"][m].extend(res[m].tolist())
        records["crit"].extend(res["critical_rpm"])
        bar.update(len(pts), message="designs evaluated")

    for ci in range(len(cat_objs)):
        evaluate(ci, list(itertools.product(*axes)) if cont else [()])

    def arrays():
        cat = np.array(records["cat"], dtype=int)
        vals = {k: np.array(v, dtype=float) for k, v in records["values"].items()}
        mets = {m: np.array(v, dtype=float) for m, v in records["metrics"].items()}
        if constraints:
            viol = np.stack([c.violation(mets[c.metric]) for c in constraints], axis=1)
        else:
            viol = np.zeros((cat.size, 0))
        feas = np.all(viol <= 0, axis=1) if constraints else np.ones(cat.size, dtype=bool)
        return cat, vals, mets, viol, feas

    def score(mets):
        o = objectives[0]
        s = -METRICS[o][1] * mets[o]
        return np.where(np.isnan(s), np.inf, s)

    # refinement: boundaries (bisection of straddling neighbour pairs) and the optimum (compass search)
    if cont and refine:
        for ci in range(len(cat_objs)):
            refine_boundaries(ci, cont, step, refine, arrays, evaluate)
        for ci in range(len(cat_objs)):
            compass_search(ci, cont, step, refine, arrays, evaluate, score)
    bar.done(f"{len(records['cat'])} designs")
    cat, vals, mets, viol, feas = arrays()
    best = None
    fi = np.flatnonzero(feas)
    if fi.size:
        best = int(fi[np.argmin(score(mets)[fi])])
    pareto = np.zeros(0, dtype=int)
    if len(objectives) == 2 and fi.size:
        F = np.stack([-METRICS[o][1] * mets[o][fi] for o in objectives], axis=1)
        F = np.where(np.isnan(F), np.inf, F)
        pareto = fi[_pareto(F)]
    tol = {v.key: step[v.key] / 2**refine for v in cont}
    return DesignResult(
        list(variables),
        list(constraints),
        objectives,
        (float(lo), float(hi)),
        categories,
        cat,
        vals,
        mets,
        records["crit"],
        feas,
        viol,
        best,
        pareto,
        tol,
        {
            "unbalance": spec.describe(),
            "unbalance_kg_m": U,
            "speeds_rpm": [60 * float(speeds_hz[0]), 60 * float(speeds_hz[-1])],
            "base": dict(machine.system().info),
            # how the designs were evaluated (rbh.design.batch): batched modal expansion or batched direct solve
            "designs_by_modal_expansion": records["path"].count("modal"),
            "designs_by_direct_solve": records["path"].count("direct"),
        },
    )
