"""TOML configuration -> validated :class:`rbh.machine.Machine`.

Quantities may carry units (``"140 kg"``, ``"2 mm"``, ``"60 MPa"``); bare
numbers are SI.  Every key is checked: a typo, a missing field, a wrong
dimension, a bad sign, NaN/inf or an unknown DOF raises
:class:`rbh.errors.InputError` naming the field.

Sections::

    [model]    name, dofs (4 | "extended")
    [masses]   m_i, m_o
    [bearing]  model = "linear" (k/kx/ky/kxy/kyx, c/...)
    [support]  type = "shear-pad" | "explicit" | "rigid"
    [load]     Q, angle (default 90 deg: +y), node ("i")
    [[forcing]] dof, amplitude, phase
    [frf]      fmin, fmax, df, input, output, kind
    [extended] m_r, m_c, inner_share, [extended.cage] k, c  (dofs = "extended", rbh.extended)
    [nonlinear] contact mode, unbalance, harmonic balance settings (docs/nonlinear.md)
"""

from __future__ import annotations

import copy
import math
import tomllib
import warnings
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Mapping

from .errors import MISSING, InputError, ModelWarning
from .frfdata import KINDS
from .bearing import BEARING_MODELS
from .components import REGISTRY
from .fields import Fields, collecting
from .machine import FrfSettings, Harmonic, Machine, MODEL_BUILDERS, StaticLoad
from .support import SUPPORT_TYPES

__all__ = [
    "BUILTIN_EXAMPLES",
    "EXTRA_SECTIONS",
    "load_machine",
    "machine_and_system",
    "machine_from_dict",
    "parse_override",
    "read_config",
    "resolve_config",
    "VariantBuilder",
]


def _builtin_examples() -> dict[str, str]:
    folder = resources.files("rbh.data").joinpath("examples")
    return {p.name[:-5]: p.name for p in folder.iterdir() if p.name.endswith(".toml")}


#: Built-in example configurations (name -> file), shipped in ``rbh/data/examples``: copies of the
#: repository's ``examples/*.toml``, usable by name from any directory (``rbh modal bearing_6312``).
BUILTIN_EXAMPLES = _builtin_examples()

#: Further sections: name -> "module:function(fields) -> object", stored in Machine.extras (the registry's
#: ``section`` table).
EXTRA_SECTIONS: dict[str, str] = {
    "extended": "rbh.extended:from_config",  # m_r, m_c, contact split, cage coupling of dofs = "extended"
    "nonlinear": "rbh.nonlinear.settings:from_config",  # contact mode, excitation, HBM settings (rbh.nonlinear)
    "uncertainty": "rbh.study.uncertainty:from_config",  # distributions of config quantities (rbh uncertainty)
    "unbalance": "rbh.analysis.unbalance:from_config",  # residual unbalance of rbh unbalance / thermal / design
    "thermal": "rbh.analysis.thermal:from_config",  # conduction of the layer's heat (rbh thermal / design)
}

REGISTRY.adopt("section", EXTRA_SECTIONS)

# The keys each table accepts under any type or model, read off the validating code by the schema (an
# application of this reader, hence late-bound): a key outside them is reported before a required key's absence.
REGISTRY.register("schema", "accepted_keys", "rbh.schema:accepted_keys")


def _accepted_keys(path: str):
    return REGISTRY.resolve("schema", "accepted_keys")(path)


FRF_KINDS = tuple(KINDS)

#: The sections :func:`machine_from_dict` reads itself (the further ones: :data:`EXTRA_SECTIONS`).
TOP_SECTIONS = ("model", "masses", "bearing", "support", "load", "forcing", "frf")


def resolve_config(arg: str | Path) -> tuple[str, Path | None]:
    """TOML text and its directory, from a path or a built-in example name."""
    path = Path(arg)
    if path.is_file():
        try:
            return path.read_text(encoding="utf-8"), path.resolve().parent
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError("config", str(arg), f"a readable UTF-8 TOML file ({exc.__class__.__name__})") from None
    if str(arg) in BUILTIN_EXAMPLES:
        text = resources.files("rbh.data").joinpath("examples", BUILTIN_EXAMPLES[str(arg)]).read_text(encoding="utf-8")
        return text, None
    raise InputError(
        "config", str(arg), "an existing TOML file or a built-in example name (" + ", ".join(BUILTIN_EXAMPLES) + ")"
    )


def read_config(arg: str | Path) -> tuple[dict, Path | None]:
    """Parse a configuration file (or built-in example) into a raw dict."""
    text, base = resolve_config(arg)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError("config", str(arg), f"valid TOML ({exc})") from None
    except RecursionError:
        raise InputError("config", str(arg), f"TOML nested at most {MAX_DEPTH} levels deep") from None
    _check_depth(raw, "config")
    return raw, base


#: Deepest nesting of tables and arrays read from a configuration or a --set value (rbh's own use 4).
MAX_DEPTH = 16
#: Most dotted parts in a --set key (``forcing.0.amplitude``: 3).
MAX_KEY_PARTS = 8


def _check_depth(value, field: str, depth: int = 0) -> None:
    """Refuse tables/arrays nested deeper than :data:`MAX_DEPTH` (before anything recurses into them)."""
    if depth > MAX_DEPTH:
        raise InputError(field, "...", f"tables and arrays nested at most {MAX_DEPTH} levels deep")
    items = value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()
    for item in items:
        if isinstance(item, (dict, list)):
            _check_depth(item, field, depth + 1)


def parse_override(text: str) -> tuple[str, Any]:
    """``"support.thickness=3 mm"`` -> ``("support.thickness", "3 mm")``.

    The value is read as a TOML value when it is one (``3``, ``true``,
    ``"x"``, ``[1, 2]``), otherwise kept as a string (``3 mm``).
    """
    if "=" not in text:
        raise InputError("override", text, 'KEY=VALUE with a dotted key, e.g. support.thickness="3 mm"')
    key, value = text.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise InputError("override", text, 'KEY=VALUE with a dotted key, e.g. support.thickness="3 mm"')
    if key.count(".") >= MAX_KEY_PARTS:
        raise InputError("override", text, f"a dotted key of at most {MAX_KEY_PARTS} parts, e.g. support.thickness")
    value = value.strip()
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    except RecursionError:
        raise InputError(key, "...", f"a value nested at most {MAX_DEPTH} levels deep") from None
    _check_depth(parsed, key)
    return key, parsed


def _apply_overrides(raw: dict, overrides: Mapping[str, Any] | Iterable[tuple[str, Any]]) -> dict:
    """Deep copy of ``raw`` with dotted keys set (``forcing.0.amplitude`` indexes arrays)."""
    raw = copy.deepcopy(dict(raw))
    items = overrides.items() if isinstance(overrides, Mapping) else overrides
    for key, value in items:
        parts = key.split(".")
        node: Any = raw
        for j, part in enumerate(parts):
            last = j == len(parts) - 1
            if isinstance(node, list):
                if not (part.isdigit() and int(part) < len(node)):
                    raise InputError(key, value, f"an index 0..{len(node) - 1} of the array {'.'.join(parts[:j])}")
                part = int(part)
            elif not isinstance(node, dict):
                raise InputError(key, value, f"a key inside a table ({'.'.join(parts[:j])} is not a table)")
            if last:
                node[part] = value
            else:
                if isinstance(node, dict) and part not in node:
                    node[part] = {}
                node = node[part]
    return raw


def load_machine(arg: str | Path, overrides: Mapping[str, Any] | Iterable[tuple[str, Any]] = ()) -> Machine:
    """Read, override and validate a configuration file (or built-in example)."""
    raw, base = read_config(arg)
    return machine_from_dict(raw, overrides=overrides, source=str(arg), base_dir=base)


def machine_from_dict(
    raw: Mapping[str, Any], overrides=(), source: str = "python", base_dir: Path | None = None
) -> Machine:
    """Validate a raw configuration dict (as from TOML) into a :class:`Machine`.

    Bare numbers of dimensional quantities are remembered for the CLI's note
    (:func:`rbh.plausibility.bare_si_notes`); implausible values warn
    (:func:`rbh.plausibility.check`).
    """
    return machine_and_system(raw, overrides, source, base_dir)[0]


def machine_and_system(raw: Mapping[str, Any], overrides=(), source: str = "python", base_dir: Path | None = None):
    """:func:`machine_from_dict` and the system it assembled to validate it (a sweep needs both, once)."""
    from . import plausibility

    with collecting() as seen:
        machine, system = _machine_and_system(raw, overrides, source, base_dir)
    plausibility.remember_bare_numbers(seen)
    plausibility.check(seen, machine)
    return machine, system


def _build(raw, section: str, make):
    """``make()``, a component whose construction (with its validity checks) may overflow Python floats on
    extreme entries: that is bad input of the section's entry farthest from 1, not a crash."""
    try:
        return make()
    except (OverflowError, ZeroDivisionError):
        from .checks import responsible_field

        field = responsible_field(raw, section)
        node: Any = raw
        for part in field.split("."):
            node = node.get(part, "(derived)") if isinstance(node, Mapping) else "(derived)"
        raise InputError(
            field, node, f"a value whose derived model stays within floating point (the {section} overflowed)"
        ) from None


def _machine_and_system(raw, overrides, source, base_dir):
    raw = _apply_overrides(raw, overrides)
    top = Fields(raw, "", base_dir, _accepted_keys)
    if not raw:
        raise InputError(
            "config",
            MISSING if source == "python" else source,
            "a configuration with at least the sections [masses], [bearing] and [support] (it has none; "
            "every built-in example is a complete one to start from)",
        )
    # the top level's sections are known up front: a misspelt one is reported before the absence it causes
    top.refuse_unknown(TOP_SECTIONS + tuple(EXTRA_SECTIONS))

    model = top.sub("model", {})
    name = model.string("name", "unnamed")
    dofs = model.raw("dofs", 4, _kind="choice", options=list(MODEL_BUILDERS))  # options: for docs/config.md
    if isinstance(dofs, bool) or not isinstance(dofs, (int, str)) or dofs not in MODEL_BUILDERS:
        raise InputError("model.dofs", dofs, "one of " + ", ".join(repr(k) for k in MODEL_BUILDERS))
    model.finish()

    masses_f = top.sub("masses")
    masses = {
        "i": masses_f.quantity("m_i", "mass", positive=True),
        "o": masses_f.quantity("m_o", "mass", positive=True),
    }
    masses_f.finish()

    bearing_f = top.sub("bearing")
    bmodel = bearing_f.choice("model", BEARING_MODELS, "linear")
    bearing = _build(raw, "bearing", lambda: REGISTRY.resolve("bearing", bmodel)(bearing_f))
    bearing_f.finish()

    support_f = top.sub("support")
    stype = support_f.choice("type", SUPPORT_TYPES, "shear-pad")
    support = _build(raw, "support", lambda: REGISTRY.resolve("support", stype)(support_f))
    support_f.finish()

    load_f = top.sub("load", {})
    load = StaticLoad(
        load_f.quantity("Q", "force", 0.0, nonnegative=True),
        load_f.quantity("angle", "angle", math.pi / 2),
        load_f.string("node", "i"),
    )
    load_f.finish()

    forcing = []
    entries = top.raw("forcing", [])
    if not isinstance(entries, list):
        raise InputError("forcing", entries, "an array of tables [[forcing]] with dof, amplitude, phase")
    for j, entry in enumerate(entries):
        f = Fields(entry, f"forcing.{j}", base_dir, _accepted_keys)
        forcing.append(
            Harmonic(
                f.string("dof"), f.quantity("amplitude", "force", nonnegative=True), f.quantity("phase", "angle", 0.0)
            )
        )
        f.finish()

    frf_f = top.sub("frf", {})
    d = FrfSettings()
    frf = FrfSettings(
        frf_f.quantity("fmin", "frequency", d.fmin, nonnegative=True),
        frf_f.quantity("fmax", "frequency", d.fmax, positive=True),
        frf_f.quantity("df", "frequency", d.df, positive=True),
        frf_f.string("input", d.input),
        frf_f.string("output", d.output),
        frf_f.choice("kind", FRF_KINDS, d.kind),
    )
    frf_f.finish()
    if frf.fmax <= frf.fmin:
        raise InputError("frf.fmax", frf.fmax, f"a frequency > frf.fmin ({frf.fmin} Hz)")

    extras = {}
    for section in EXTRA_SECTIONS:
        sub = top.sub(section, None)
        if sub is not None:
            extras[section] = REGISTRY.resolve("section", section)(sub)
            sub.finish()
    top.finish()
    if "extended" in extras and dofs != "extended":
        warnings.warn(
            f"extended: the [extended] section is read but not used: [model] dofs is {dofs!r}, not 'extended'",
            ModelWarning,
            stacklevel=2,
        )

    machine = Machine(name, masses, bearing, support, load, tuple(forcing), frf, dofs, extras, raw, source, base_dir)
    system = machine.system()  # validates DOF names and the assembled model up front
    for j, h in enumerate(forcing):
        if h.dof not in system.all_dofs:
            raise InputError(f"forcing.{j}.dof", h.dof, "a DOF name, one of " + ", ".join(system.all_dofs))
    for key in ("input", "output"):
        dof = getattr(frf, key)
        if dof not in system.all_dofs:
            raise InputError(f"frf.{key}", dof, "a DOF name, one of " + ", ".join(system.all_dofs))
    return machine, system


# The component sections of _machine_and_system, read alone (VariantBuilder); tests/test_variant_builder.py
# checks that a variant read this way is the one the full reader builds.


def _read_masses(top: Fields) -> dict:
    masses_f = top.sub("masses")
    masses = {
        "i": masses_f.quantity("m_i", "mass", positive=True),
        "o": masses_f.quantity("m_o", "mass", positive=True),
    }
    masses_f.finish()
    return masses


def _read_bearing(top: Fields):
    bearing_f = top.sub("bearing")
    bmodel = bearing_f.choice("model", BEARING_MODELS, "linear")
    bearing = REGISTRY.resolve("bearing", bmodel)(bearing_f)
    bearing_f.finish()
    return bearing


def _read_support(top: Fields):
    support_f = top.sub("support")
    stype = support_f.choice("type", SUPPORT_TYPES, "shear-pad")
    support = REGISTRY.resolve("support", stype)(support_f)
    support_f.finish()
    return support


#: Sections a :class:`VariantBuilder` re-reads alone: section -> (Machine attribute, reader).
_COMPONENT_SECTIONS = {
    "masses": ("masses", _read_masses),
    "bearing": ("bearing", _read_bearing),
    "support": ("support", _read_support),
}


class VariantBuilder:
    """Variants of one validated machine that differ in one component section (masses, bearing or support).

    :func:`machine_and_system` re-reads and re-validates the whole
    configuration for every variant.  When every overridden key lies in one
    of :data:`_COMPONENT_SECTIONS`, the other sections cannot change: this
    builder validates the base once, and per variant re-reads only that
    section with the same field rules (types, dimensions, ranges,
    finiteness, unknown keys), assembles the system with the same builder
    and runs the same system check (:func:`rbh.checks.check_system`) and
    plausibility warnings (over the base's fields with the section's new
    ones).  The machine and system are those of
    ``machine_and_system(raw, base_overrides + overrides)``, value for value.

    Parameters
    ----------
    raw : mapping
        The raw configuration (already carrying any base overrides).
    section : str
        One of ``masses``, ``bearing``, ``support``.
    """

    def __init__(self, raw: Mapping[str, Any], section: str, source: str = "python", base_dir: Path | None = None):
        from . import plausibility

        if section not in _COMPONENT_SECTIONS:
            raise ValueError(f"no variant builder for the section {section!r}")
        self.section = section
        self.attr, self.reader = _COMPONENT_SECTIONS[section]
        self.source, self.base_dir = source, base_dir
        with collecting() as seen:
            self.machine, self.system = _machine_and_system(raw, (), source, base_dir)
        plausibility.remember_bare_numbers(seen)
        plausibility.check(seen, self.machine)
        # the base's fields outside the section: the plausibility rules compare some of them with each other
        self._others = {k: v for k, v in seen.items() if not k.startswith(section + ".")}

    @staticmethod
    def section_of(keys) -> str | None:
        """The one component section all dotted ``keys`` lie in, or None."""
        heads = {str(k).split(".", 1)[0] for k in keys}
        if len(heads) != 1 or any("." not in str(k) for k in keys):
            return None
        head = heads.pop()
        return head if head in _COMPONENT_SECTIONS else None

    def __call__(self, overrides, check: bool = True):
        """(machine, system) of the variant with dotted-key ``overrides``, all inside the section.

        ``check=False``: without the system check (:meth:`rbh.machine.Machine.system`); the caller
        checks the variants together and calls again with the check for any that fails.
        """
        from dataclasses import replace

        from . import plausibility

        items = list(overrides.items() if isinstance(overrides, Mapping) else overrides)
        if self.section_of([k for k, _ in items] or [self.section + ".x"]) != self.section:
            raise ValueError(f"overrides outside the section {self.section!r}: {items}")
        base_raw = self.machine.raw
        changed = _apply_overrides({self.section: base_raw.get(self.section, {})}, items)
        raw = {**base_raw, self.section: changed[self.section]}  # the other sections are shared, not copied
        with collecting() as seen:
            try:
                component = self.reader(Fields(raw, "", self.base_dir))
            except (OverflowError, ZeroDivisionError):
                # a construction that overflows Python floats: the full reader names the entry
                return machine_and_system(base_raw, items, self.source, self.base_dir)
            machine = replace(self.machine, **{self.attr: component}, raw=raw)
            system = machine.system(check=check)
        if system.all_dofs != self.system.all_dofs:  # e.g. support.type = "rigid": the DOF checks of the reader
            return machine_and_system(base_raw, items, self.source, self.base_dir)
        merged = {**self._others, **seen}
        plausibility.remember_bare_numbers(seen)
        plausibility.check(merged, machine)
        return machine, system
