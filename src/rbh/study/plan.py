"""A sweep's plan: the machine description shipped to workers and everything validated before any work."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import InputError
from .values import has_bare_numbers, parse_values, unit_of_existing

__all__ = ["Description", "MAX_FRF_BYTES", "MAX_RESULT_BYTES", "OUTPUTS", "SweepPlan", "plan"]

#: What a sweep can compute.
OUTPUTS = ("modes", "peaks", "static", "frf", "unbalance")

#: Largest full-FRF output (bytes) :func:`sweep` will hold in memory.
MAX_FRF_BYTES = 2 * 2**30

#: Largest result (modes, peaks, static; bytes) :func:`sweep` will hold in memory.
MAX_RESULT_BYTES = 8 * 2**30


@dataclass(frozen=True)
class Description:
    """The plain machine description shipped to workers: a raw config dict, its source and directory."""

    raw: Mapping[str, Any]
    source: str = "python"
    base_dir: str | None = None

    @classmethod
    def of(cls, machine_or_config, overrides=()) -> "Description":
        """From a :class:`rbh.machine.Machine`, a config path or example name, or a raw dict."""
        from ..config import machine_from_dict, read_config
        from ..machine import Machine

        if isinstance(machine_or_config, Machine):
            machine = machine_or_config.derive(overrides) if overrides else machine_or_config
        elif isinstance(machine_or_config, Mapping):
            machine = machine_from_dict(machine_or_config, overrides=overrides)
        else:
            raw, base = read_config(machine_or_config)
            machine = machine_from_dict(raw, overrides=overrides, source=str(machine_or_config), base_dir=base)
        base = None if machine.base_dir is None else str(machine.base_dir)
        return cls(_plain(machine.raw), machine.source, base)

    def machine(self, overrides=()):
        return self.machine_and_system(overrides)[0]

    def machine_and_system(self, overrides=()):
        """The validated variant and its assembled system (assembled once)."""
        from ..config import machine_and_system

        return machine_and_system(
            self.raw,
            overrides=overrides,
            source=self.source,
            base_dir=None if self.base_dir is None else Path(self.base_dir),
        )


def _plain(obj):
    """A deep copy with plain containers (TOML tables can be dict subclasses)."""
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


@dataclass(frozen=True)
class SweepPlan:
    """Everything a chunk needs, as plain data (it pickles: no closures)."""

    description: Description
    keys: tuple[str, ...]
    coords: tuple[np.ndarray, ...]
    units: tuple[str, ...]
    mode: str
    overrides: tuple[tuple, ...]  # per key, the override values (grid: per axis; paired: per design)
    outputs: tuple[str, ...]
    pairs: tuple[tuple[str, str], ...]  # (output, input) DOF names
    f_hz: np.ndarray = field(repr=False)
    max_peaks: int = 0
    n_dofs: int = 0
    dofs: tuple[str, ...] = ()
    link_checks: tuple[tuple[str, str], ...] = ()  # (link, check name) of the static link reports
    speeds_hz: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)  # unbalance output, rev/s
    operating: tuple[float, float] | None = None  # unbalance output: operating band, rev/s
    unbalance_attrs: tuple[tuple[str, Any], ...] = ()  # unbalance output: the dataset attributes of [unbalance]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(c.size for c in self.coords) if self.mode == "grid" else (self.coords[0].size,)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def design_overrides(self, index: int) -> list[tuple[str, Any]]:
        """The overrides of design ``index`` (row-major over the grid)."""
        if self.mode == "grid":
            sub = np.unravel_index(index, self.shape)
            return [(k, self.overrides[j][sub[j]]) for j, k in enumerate(self.keys)]
        return [(k, self.overrides[j][index]) for j, k in enumerate(self.keys)]


def plan(
    machine_or_config,
    vary: Mapping[str, Any],
    outputs: Sequence[str] = ("modes", "peaks", "static"),
    mode: str = "grid",
    pairs: Sequence[tuple[str, str]] | None = None,
    f_hz=None,
    overrides=(),
    speeds_hz=None,
    operating=None,
) -> SweepPlan:
    """Validate a sweep before any work: keys, values, outputs, DOF pairs, frequencies, speeds.

    The first variant is built here, so that a bad key or value fails at once.  ``speeds_hz``
    (rev/s) and ``operating`` (min, max rev/s) belong to the ``unbalance`` output, whose residual
    unbalance is the configuration's ``[unbalance]`` (see :mod:`rbh.study.unbalance`).
    """
    from ..analysis.frf import frequency_grid

    if not isinstance(vary, Mapping) or not vary:
        raise InputError(
            "vary", vary, "at least one config key with values, e.g. {'support.thickness': '1 mm:10 mm:100'}"
        )
    if mode not in ("grid", "paired"):
        raise InputError("mode", mode, "'grid' or 'paired'")
    outputs = tuple(dict.fromkeys(outputs))
    for o in outputs:
        if o not in OUTPUTS:
            raise InputError("outputs", o, "some of " + ", ".join(OUTPUTS))
    if not outputs:
        raise InputError("outputs", "", "some of " + ", ".join(OUTPUTS))
    desc = Description.of(machine_or_config, overrides)
    base = desc.machine()
    keys, coords, units, ovs = [], [], [], []
    for key, values in vary.items():
        if not isinstance(key, str) or not key or any(not p for p in key.split(".")):
            raise InputError("vary", key, "a dotted config key, e.g. support.thickness")
        c, o, u = parse_values(key, values)
        if u == "":
            u = unit_of_existing(base.raw, key)
        keys.append(key)
        coords.append(c)
        units.append(u)
        ovs.append(tuple(o))
    if len(set(keys)) != len(keys):
        raise InputError("vary", keys, "each key once")
    if mode == "paired" and len({c.size for c in coords}) != 1:
        raise InputError(
            "vary",
            {k: c.size for k, c in zip(keys, coords, strict=True)},
            "the same number of values for every key (mode 'paired')",
        )
    system = base.system()
    if pairs is None:
        pairs = [(base.frf.output, base.frf.input)]
    pairs = tuple((str(o), str(i)) for o, i in pairs)
    if "peaks" in outputs or "frf" in outputs:
        if not pairs:
            raise InputError("pairs", [], "at least one (output, input) DOF pair")
        for o, i in pairs:
            system.index(o, "output")
            system.index(i, "input")
    else:
        pairs = ()
    if f_hz is None:
        f_hz = frequency_grid(base.frf.fmin, base.frf.fmax, base.frf.df)
    f_hz = np.atleast_1d(np.asarray(f_hz, dtype=float))
    if f_hz.size < 3 or not np.all(np.isfinite(f_hz)) or np.any(f_hz < 0) or np.any(np.diff(f_hz) <= 0):
        raise InputError("f_hz", f"{f_hz.size} points", "at least 3 increasing finite frequencies >= 0 Hz")
    from ..plausibility import derived_inputs

    converted = [k for k in keys if not has_bare_numbers(vary[k])]  # rbh's SI conversions of values with units
    speeds = np.zeros(0)
    first = None  # (machine, system) of design 0, built once
    unbalance_attrs = ()
    if "unbalance" in outputs:
        from .unbalance import attributes, check

        # on design 0: its [unbalance] may come from varied unbalance.* keys
        with derived_inputs(converted):
            first = desc.machine_and_system([(k, o[0]) for k, o in zip(keys, ovs, strict=True)])
        speeds, operating = check(*first, speeds_hz, operating)
        unbalance_attrs = attributes(first[0], keys, operating)
    elif speeds_hz is not None or operating is not None:
        raise InputError("speeds_hz", "given", "speeds (and an operating band) only with the 'unbalance' output")
    p = SweepPlan(
        desc,
        tuple(keys),
        tuple(coords),
        tuple(units),
        mode,
        tuple(ovs),
        outputs,
        pairs,
        f_hz,
        max_peaks=system.n,
        n_dofs=system.n,
        dofs=tuple(system.dofs),
        speeds_hz=speeds,
        operating=operating,
        unbalance_attrs=unbalance_attrs,
    )
    from .unbalance import result_bytes_per_design

    per_design = result_bytes_per_design(p) * ("unbalance" in outputs) + 8 * (
        3 * system.n * ("modes" in outputs)
        + (2 * system.n + 1) * len(pairs) * ("peaks" in outputs)
        + 2 * system.n * ("static" in outputs)
    )
    if p.size * per_design > MAX_RESULT_BYTES:
        raise InputError(
            "vary",
            f"{p.size} designs",
            f"results of at most {MAX_RESULT_BYTES / 2**30:.0f} GiB "
            f"(these need {p.size * per_design / 2**30:.1f} GiB: fewer designs, or split the sweep)",
        )
    if "frf" in outputs:
        need = p.size * f_hz.size * len(pairs) * 16
        if need > MAX_FRF_BYTES:
            raise InputError(
                "outputs",
                "frf",
                f"a full FRF of at most {MAX_FRF_BYTES / 2**30:.0f} GiB (this one "
                f"needs {need / 2**30:.1f} GiB: ask for peaks, or fewer designs or points)",
            )
    # build the first variant now: a bad key or value fails before any work.  Its bare SI numbers are noted,
    # except those rbh converted from values given with units (every later variant's are rbh's: see run)
    with derived_inputs(converted):
        first = (first or desc.machine_and_system(p.design_overrides(0)))[1]
    checks = []
    if "static" in outputs:
        checks = [(name, key) for name, key in _link_check_names(first)]
    return SweepPlan(**{**p.__dict__, "link_checks": tuple(checks)})


def _link_check_names(system) -> list[tuple[str, str]]:
    from ..analysis.static import static

    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # only the names are wanted here; the sweep reports the values
        links = static(system).links
    for name, st in links.items():
        for key, value in st.checks.items():
            if isinstance(value, (int, float, np.floating)) and not isinstance(value, bool):
                out.append((name, key))
    return out
