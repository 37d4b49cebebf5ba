"""The configuration schema, read off the code that validates configurations.

rbh validates a configuration by reading it through :class:`rbh.fields.Fields`
(typed reads with units, defaults, bounds and options).  The schema is
therefore not written down twice: :func:`collect` loads every built-in
example under :func:`rbh.fields.recording`, then variants of them — every
option of every choice, every optional table switched on — filling a
required key that a variant lacks with a valid value of its kind, until no
new key appears.  Whatever section or key a component reads is found, so a
new one appears in ``docs/config.md`` when the generator is re-run
(``python docs/generate_config.py``; ``tests/test_config_doc.py`` checks that
the committed file is current).
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
import warnings
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from .errors import InputError
from .fields import CONFIG_KEY as _FIELDS_CONFIG_KEY
from .fields import MISSING, probing, recording, uncollected
from .units import DIMENSIONS, _EXAMPLES

__all__ = ["Key", "accepted_keys", "collect", "render_markdown"]

_TYPED = ("quantity", "quantity_list", "number", "choice", "string", "boolean", "file", "table")
_MAX_RUNS = 400  # bound on validations per collect(); each is milliseconds


@dataclass
class Key:
    """What the code accepts for one key of one table."""

    section: str
    key: str
    kinds: set = field(default_factory=set)
    dimension: str | None = None
    defaults: list = field(default_factory=list)  # distinct defaults seen (several: it depends on other keys)
    required: bool = False
    optional: bool = False
    options: list = field(default_factory=list)
    bounds: dict = field(default_factory=dict)
    sign: str | None = None
    examples: dict = field(default_factory=dict)  # example name -> value given there
    note: str | None = None
    always: bool = False  # read when validating some built-in example as it is
    found_by: str | None = None  # else: the variant that first read it ("support.type = 'bushing'")
    under: set = field(default_factory=set)  # values of the section's discriminating choice when read

    @property
    def kind(self) -> str:
        typed = [k for k in _TYPED if k in self.kinds]
        return typed[0] if typed else "raw"


def _section_name(path: str) -> str:
    """``forcing.0`` -> ``forcing[]``: array entries share one schema."""
    return re.sub(r"\.\d+(?=\.|$)", "[]", path)


class _Recorder:
    def __init__(self):
        self.keys: dict[tuple[str, str], Key] = {}
        self.example: str | None = None
        self.context: str | None = None
        #: section -> the first choice read in it (its "type"), and every value it was seen to take
        self.discriminator: dict[str, str] = {}
        self.values: dict[str, set] = {}
        self._current: dict[str, Any] = {}  # path -> value of its discriminator in the validation running

    def start(self) -> None:
        self._current = {}

    def __call__(self, e: dict) -> None:
        section = _section_name(e["path"])
        if e["kind"] == "choice":
            self.discriminator.setdefault(section, e["key"])
            if self.discriminator[section] == e["key"]:
                value = e.get("given", e["default"])
                self._current[e["path"]] = value
                self.values.setdefault(section, set()).add(repr(value))
        k = self.keys.setdefault((section, e["key"]), Key(section, e["key"]))
        if e["path"] in self._current and self.discriminator.get(section) != e["key"]:
            k.under.add(repr(self._current[e["path"]]))
        elif self.discriminator.get(section) != e["key"]:
            k.under.add(None)
        k.kinds.add(e["kind"])
        if e.get("note"):
            k.note = e["note"]
        if e.get("dimension"):
            k.dimension = e["dimension"]
        default = e["default"]
        if default is MISSING:
            k.required = True
        else:
            k.optional = True
            if e["kind"] != "table" and not any(_same(default, d) for d in k.defaults):
                k.defaults.append(default)
        for opt in e.get("options") or ():
            if opt not in k.options:
                k.options.append(opt)
        for b in ("low", "high"):
            if e.get(b) is not None:
                k.bounds[b] = e[b]
        for b in ("low_open", "high_open", "integer"):
            if e.get(b) is True:
                k.bounds[b] = True
        if e.get("positive"):
            k.sign = "> 0"
        elif e.get("nonnegative") and k.sign is None:
            k.sign = ">= 0"
        if "given" in e and self.example and self.example not in k.examples and e["kind"] != "table":
            k.examples[self.example] = e["given"]
        if self.context is None:
            k.always = True
        elif k.found_by is None:
            k.found_by = self.context


def _same(a, b) -> bool:
    try:
        return type(a) is type(b) and (a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b)))
    except Exception:  # arrays and other objects without a plain ==
        return a is b


def _examples() -> dict[str, dict]:
    from .config import BUILTIN_EXAMPLES

    folder = resources.files("rbh.data").joinpath("examples")
    return {
        name: tomllib.loads(folder.joinpath(BUILTIN_EXAMPLES[name]).read_text(encoding="utf-8"))
        for name in sorted(BUILTIN_EXAMPLES)
    }


def _filler(k: Key):
    """A valid value for a required key a variant lacks (None: cannot invent one)."""
    if k.kind in ("quantity", "quantity_list"):
        text = _EXAMPLES.get(k.dimension or "", "1").strip("'")
        return [text] if k.kind == "quantity_list" else text
    if k.kind == "number":
        low, high = k.bounds.get("low"), k.bounds.get("high")
        if low is not None and high is not None:
            v = (low + high) / 2
        elif low is not None:
            v = low + 1
        elif high is not None:
            v = high - 1
        else:
            v = 1
        return int(round(v)) if k.bounds.get("integer") else float(v)
    if k.kind == "choice" and k.options:
        return k.options[0]
    if k.kind == "boolean":
        return False
    if k.kind == "table":
        return {}
    return None


def _set(raw: dict, dotted: str, value) -> dict:
    from .config import _apply_overrides

    return _apply_overrides(raw, [(dotted, value)])


def _validate(raw: dict, rec: _Recorder) -> None:
    """Validate ``raw``, filling missing required keys from the record until it passes or stalls."""
    from .config import machine_from_dict

    rec.start()
    for _ in range(30):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                machine_from_dict(raw)
            return
        except InputError as exc:
            if exc.value is not MISSING:  # only a missing key can be filled
                return
            section, _, key = exc.field.rpartition(".")
            k = rec.keys.get((_section_name(section), key))
            value = None if k is None else _filler(k)
            if value is None:
                return
            try:
                raw = _set(raw, exc.field, value)
            except InputError:
                return
        except Exception:  # a variant that is valid key by key but not as a whole: its keys were read
            return


def collect() -> dict[tuple[str, str], Key]:
    """Every (section, key) the validating code reads, with what it accepts."""
    global _collecting
    _collecting += 1
    try:
        return _collect()
    finally:
        _collecting -= 1


_collecting = 0  # collect() calls running: their validations' absences are what they explore
_accepted: dict | None = None  # schema section -> every key accepted there, filled on first use


def accepted_keys(path: str) -> frozenset | None:
    """Every key some reader accepts in the table at ``path`` (under any type or model), or None if the
    schema does not know the table.

    The configuration reader asks this when a required key is absent (:meth:`rbh.fields.Fields.missing`):
    a key of the table outside this set is certainly unknown, most likely the typo that made the required
    one absent, and is reported first.  The set is :func:`collect`'s keys and the keys its validations ask
    for with ``in`` (read only when present, e.g. ``bulk_modulus``): read off the validating code, it cannot
    go stale.  It costs a second or two, once per process, on that error path only.
    """
    global _accepted
    if _collecting:
        return None
    if _accepted is None:
        from .plausibility import derived_inputs

        # the validations read rbh's own examples: their numbers are not the user's (no notes, no collected
        # fields, no warnings)
        with warnings.catch_warnings(), uncollected(), derived_inputs(), probing() as probed:
            warnings.simplefilter("ignore")
            keys = set(collect())
        keys |= {(schema_section(_section_name(p)), key) for p, key in probed}
        table: dict = {}
        for section, key in keys:
            table.setdefault(section, set()).add(key)
        _accepted = {section: frozenset(v) for section, v in table.items()}
    return _accepted.get(schema_section(_section_name(path)))


def _collect() -> dict[tuple[str, str], Key]:
    rec = _Recorder()
    examples = _examples()
    runs = 0
    with recording(rec):
        for name, raw in examples.items():
            rec.example, rec.context = name, None
            _validate(raw, rec)
            runs += 1
        rec.example = None
        tried: set = set()
        changed = True
        while changed and runs < _MAX_RUNS:
            changed = False
            for (section, key), k in sorted(rec.keys.items()):
                if "[]" in section:
                    continue
                dotted = f"{section}.{key}" if section else key
                variants = []
                if k.kind == "choice":
                    variants = [(opt, f"{dotted} = {opt!r}") for opt in k.options]
                elif k.kind == "table" and k.optional:
                    variants = [({}, f"[{dotted}] present")]
                for value, context in variants:
                    if (dotted, repr(value)) in tried or runs >= _MAX_RUNS:
                        continue
                    tried.add((dotted, repr(value)))
                    for raw in examples.values():
                        try:
                            variant = _set(raw, dotted, copy.deepcopy(value))
                            # the same with the section holding only this key: keys of the other
                            # choices left in it would stop validation before this choice's keys are read
                            bare = (
                                _set(raw, section, {key: copy.deepcopy(value)})
                                if section and "." not in section and k.kind == "choice"
                                else None
                            )
                        except InputError:
                            continue
                        before = len(rec.keys)
                        rec.context = context
                        for v in (variant, bare):
                            if v is not None:
                                _validate(v, rec)
                                runs += 1
                        rec.context = None
                        changed = changed or len(rec.keys) > before
                        break  # one base example per variant is enough to read its keys
    keys = _generic(rec.keys)
    out = _Schema(keys)
    out.meta = {}
    for sec, disc in rec.discriminator.items():
        _, values = out.meta.setdefault(schema_section(sec), (disc, set()))
        values |= rec.values.get(sec, set())
    return out


#: the name a table-valued entry keyed by a dotted configuration key (``[uncertainty]``'s
#: ``"support.E" = {dist = ...}``) is documented under: its key is the user's, not the schema's
CONFIG_KEY = _FIELDS_CONFIG_KEY


def schema_section(section: str) -> str:
    """``uncertainty."support.E"`` -> ``uncertainty."<config key>"``: entries named by config keys share one schema."""
    return re.sub(r'\."[^"]*"', "." + CONFIG_KEY, section)


def schema_entry(section: str, key: str) -> tuple[str, str]:
    """The (section, key) of :func:`collect` that documents ``key`` of ``section`` as written in a file."""
    return schema_section(section), (CONFIG_KEY if "." in key else key)


def _generic(keys: dict) -> dict:
    """Merge the keys recorded per dotted config key into one documented entry per section."""
    out: dict = {}
    for (section, key), k in keys.items():
        name = schema_entry(section, key)
        if name == (section, key):
            out.setdefault(name, k)
            continue
        m = out.setdefault(name, Key(name[0], name[1]))
        if name[1] == CONFIG_KEY:
            m.kinds.add("raw")
            m.optional = True
            m.under.add(None)  # read whatever the method: not a key of one of its choices
            m.note = (
                f"a dotted configuration key (quoted) whose value is a table, e.g. "
                f'`"support.E" = {{dist = "normal", mean = "60 MPa", std = "6 MPa"}}`; '
                f"its keys: [{section}.{CONFIG_KEY}]"
            )
        else:
            m.kinds |= k.kinds
            m.dimension = m.dimension or k.dimension
            m.required, m.optional = m.required or k.required, m.optional or k.optional
            m.defaults += [d for d in k.defaults if not any(_same(d, e) for e in m.defaults)]
            m.options += [o for o in k.options if o not in m.options]
            m.bounds.update(k.bounds)
            m.sign = m.sign or k.sign
            m.note = m.note or k.note
        for ex, v in k.examples.items():
            m.examples.setdefault(ex, v)
        m.always = m.always or k.always
        m.found_by = m.found_by or k.found_by
        m.under |= k.under
    return out


class _Schema(dict):
    """(section, key) -> :class:`Key`, with ``meta``: section -> (discriminating choice, its values)."""

    meta: dict


# ------------------------------------------------------------------ markdown
def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, str):
        return f'"{v}"'
    if v is None:
        return "none"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{a} = {_fmt(b)}" for a, b in v.items()) + "}"
    return str(v)


def _unit(k: Key) -> str:
    if k.kind in ("quantity", "quantity_list") and k.dimension:
        unit = DIMENSIONS[k.dimension].replace("delta_degC", "K")
        return "–" if k.dimension == "dimensionless" else unit.replace("**", "^").replace("*", "·")
    return "–"


def _allowed(k: Key) -> str:
    if k.options:
        return ", ".join(_fmt(o) for o in k.options)
    parts = []
    if k.kind in ("quantity", "quantity_list"):
        parts.append(
            f"{k.dimension.replace('_', ' ')} (bare number = SI, or a string with units)"
            if k.dimension != "dimensionless"
            else "a number"
        )
        if k.kind == "quantity_list":
            parts[-1] = "a list of: " + parts[-1]
        if k.sign:
            parts.append(k.sign)
    elif k.kind == "number":
        b = k.bounds
        text = "an integer" if b.get("integer") else "a number"
        if "low" in b:
            text += f" {'>' if b.get('low_open') else '>='} {_fmt(b['low'])}"
        if "high" in b:
            text += f"{' and' if 'low' in b else ''} {'<' if b.get('high_open') else '<='} {_fmt(b['high'])}"
        parts.append(text)
    elif k.kind == "string":
        parts.append("a string")
    elif k.kind == "boolean":
        parts.append("true or false")
    elif k.kind == "file":
        parts.append("a file name (relative to the config file)")
    elif k.kind == "table":
        parts.append("a table")
    else:
        parts.append("see the section's documentation")
    if k.note:
        parts.append(k.note)
    elif "raw" in k.kinds and k.kind != "raw":
        parts.append("other forms accepted too (e.g. a table over frequency, a keyword)")
    return "; ".join(parts)


def _default(k: Key) -> str:
    if k.required and not k.optional:
        return "**required**"
    if len(k.defaults) > 1:
        text = "depends on other keys"
    else:
        d = k.defaults[0] if k.defaults else None
        text = "none" if d is None else _fmt(d)
        if (
            k.kind in ("quantity", "quantity_list")
            and isinstance(d, (int, float))
            and not isinstance(d, bool)
            and k.dimension != "dimensionless"
        ):
            text += " " + _unit(k)
    if k.required:
        text += "; required in some cases"
    return text


def _example(k: Key) -> str:
    for name in sorted(k.examples):
        v = k.examples[name]
        if not isinstance(v, dict):
            text = _fmt(v)
            return f"`{k.key} = {text if len(text) <= 60 else text[:56] + ' …' + text[0]}` ({name})"
    if len(k.defaults) == 1 and k.defaults[0] is not None and not isinstance(k.defaults[0], (dict, list)):
        return f"`{k.key} = {_fmt(k.defaults[0])}` (the default)"
    if k.kind == "quantity" and k.dimension in _EXAMPLES:
        return f'`{k.key} = "{_EXAMPLES[k.dimension].strip(chr(39))}"`'
    if k.options:
        return f"`{k.key} = {_fmt(k.options[0])}`"
    return "–"


def _when(k: Key, section: str, meta) -> str:
    """The discriminator values under which ``k`` is read ("" when it is read under all of them)."""
    disc, values = meta.get(section, (None, set()))
    under = {u for u in k.under if u is not None}
    if disc and under and under != values and None not in k.under:
        return f"{disc} = " + ", ".join(sorted(v.replace("'", '"') for v in under))
    return "" if k.always else (k.found_by or "")


def render_markdown(keys: dict | None = None) -> str:
    """docs/config.md from :func:`collect`."""
    keys = collect() if keys is None else keys
    keys_meta = getattr(keys, "meta", {})
    sections: dict[str, list[Key]] = {}
    for (section, _), k in keys.items():
        if section == "" and k.kind == "table":
            sections.setdefault(k.key, [])
            continue
        sections.setdefault(section, []).append(k)
    L = [
        "# Configuration reference",
        "",
        "<!-- Generated by docs/generate_config.py from the code that validates configurations "
        "(rbh.fields, read off by rbh.schema); do not edit by hand.  tests/test_config_doc.py checks it. -->",
        "",
        "A configuration is a TOML file (or a built-in example: `rbh example --list`).  Every key below is "
        "read by the code that validates it; an unknown key is an error that names the accepted ones.  "
        "Quantities take a bare number in SI units (the CLI notes each one once per run: "
        '`support.thickness = 4 → 4 m`) or a string with units, converted once (`"2 mm"`, `"60 MPa"`, '
        '`"1500 rpm"`).  Any key can be overridden on the command line: '
        '`--set support.thickness="3 mm"`.',
        "",
        "Columns: the unit a bare number is read in; the default (**required**: no default, required "
        "whenever the key is read); what is "
        'allowed; an example (from the named built-in example where one sets it).  "Read when" names the '
        "section's choice (its type, model or law) under which a key is read, when it is not read under all of "
        "them.",
        "",
    ]
    for section in sorted(sections, key=lambda s: (s.count("."), s) if s else (-1, "")):
        rows = sorted(sections[section], key=lambda k: (not (k.required and not k.optional), k.key))
        if section == "":
            continue
        title = f"[[{section[:-2]}]]" if section.endswith("[]") else f"[{section}]"
        L += [f"## {title}", ""]
        if not rows:
            L += ["(a table of its own keys, documented in its sub-sections)", ""]
            continue
        L += ["| key | unit | default | allowed | example | read when |", "|---|---|---|---|---|---|"]
        for k in rows:
            when = _when(k, section, keys_meta)
            L.append(
                f"| `{k.key}` | {_unit(k)} | {_default(k)} | {_allowed(k)} | {_example(k)} | {when.replace('|', '/')} |"
            )
        L.append("")
    return "\n".join(L)
