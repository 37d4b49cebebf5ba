"""The unit registry's cold start: pint without its dask interop, and pint's disk cache of its definitions.

Checked by behaviour, never by time (the times are in bench/startup.py): reading units imports no dask;
dask imports afterwards; pint Quantities behave in dask exactly as in a process that imported dask
first (pint's own eager path, the reference); a registry read from the cache converts exactly as one
that parsed pint's definition files; a cache that cannot be used is a warning, never a failure.
"""

from __future__ import annotations

import json
import math
import os
import pickle
import platform
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import rbh
from rbh import units
from rbh.errors import RbhWarning

SRC = str(Path(rbh.__file__).resolve().parents[1])


def _fresh(code: str, cache: str | Path = "off", timeout: int = 240) -> dict:
    """Run ``code`` in a fresh interpreter (rbh importable, unit cache ``cache``); it prints one JSON line last."""
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""), MPLBACKEND="Agg")
    env[units.CACHE_ENV] = str(cache)
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout, env=env)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout.strip().splitlines()[-1])


_READ_UNITS = """
import json, sys
from rbh.units import parse_quantity
si = parse_quantity("2 mm", "t", "length")
out = {"si": si, "pint": "pint" in sys.modules, "dask": sorted(m for m in sys.modules if m.split(".")[0] == "dask")}
"""


def test_reading_units_imports_pint_but_not_dask():
    pytest.importorskip("dask")  # installed with rbh[sweep]: without it there is nothing to hide
    out = _fresh(_READ_UNITS + "print(json.dumps(out))")
    assert out["si"] == pytest.approx(0.002, rel=1e-12)
    assert out["pint"] is True
    assert out["dask"] == []


def test_the_probe_sees_dask_when_pint_imports_it():
    # the check above can fail: pint alone, imported the ordinary way, brings dask in
    pytest.importorskip("dask")
    out = _fresh("import json, sys, pint\nprint(json.dumps({'dask': 'dask' in sys.modules}))")
    assert out["dask"] is True


#: what dask makes of pint Quantities: run after the units are read, with dask imported before (the reference:
#: pint's own eager import) or after them (rbh's deferred interop)
_IN_DASK = """
import importlib.util, json, sys
{dask_first}
from rbh.units import parse_quantity, registry
parse_quantity("2 mm", "t", "length")
hidden_left = "dask" in sys.modules and sys.modules["dask"] is None
import dask, dask.array as da
from dask.base import is_dask_collection, tokenize
ureg = registry()
q = ureg.Quantity(2.0, "mm")
qa = ureg.Quantity(da.arange(4.0, chunks=2), "mm")
try:
    q.compute()
    scalar_compute = "ran"
except AttributeError as exc:
    scalar_compute = "AttributeError: " + str(exc).split(",")[0]
computed = qa.compute()
persisted = qa.persist()
out = {{
    "hidden_left": hidden_left,
    "found": importlib.util.find_spec("dask") is not None,
    "scalar_is_collection": is_dask_collection(q),
    "array_is_collection": is_dask_collection(qa),
    "delayed_m": dask.delayed(lambda x: x.to("m").magnitude)(q).compute(),
    "computed": [str(computed.units), [float(v) for v in computed.magnitude], type(computed.magnitude).__name__],
    "persisted": [str(persisted.units), type(persisted.magnitude).__name__, is_dask_collection(persisted)],
    "sum_m": float((qa.sum().to("m")).compute().magnitude),
    "scalar_compute": scalar_compute,
    "tokens_differ": tokenize(q) != tokenize(ureg.Quantity(3.0, "mm")),
    "has_dask": getattr(__import__("pint").compat, "HAS_DASK", "absent"),
}}
print(json.dumps(out))
"""


def test_pint_quantities_behave_in_dask_as_with_an_eager_import():
    pytest.importorskip("dask.array")
    deferred = _fresh(_IN_DASK.format(dask_first=""))
    eager = _fresh(_IN_DASK.format(dask_first="import dask"))
    assert deferred == eager
    # and what both say is right: the independent facts
    assert deferred["hidden_left"] is False and deferred["found"] is True
    assert deferred["has_dask"] in (True, "absent")  # pint < 0.24 has no such flag
    assert deferred["scalar_is_collection"] is False and deferred["array_is_collection"] is True
    assert deferred["delayed_m"] == pytest.approx(0.002, rel=1e-12)
    assert deferred["computed"] == ["millimeter", [0.0, 1.0, 2.0, 3.0], "ndarray"]
    assert deferred["persisted"] == ["millimeter", "Array", True]
    assert deferred["sum_m"] == pytest.approx(0.006, rel=1e-12)
    assert deferred["scalar_compute"].startswith("AttributeError: Method compute only implemented for")
    assert deferred["tokens_differ"] is True


# --- pint's disk cache of its parsed definitions ---

#: unit strings of every dimension rbh reads, and a few compound and offset ones
_TEXTS = [
    ("2 mm", "length"),
    ("0.01 m^2", "area"),
    ("140 kg", "mass"),
    ("9 kN", "force"),
    ("60 MPa", "pressure"),
    ("1 kN/mm", "stiffness"),
    ("2 kN*s/m", "damping"),
    ("140 Hz", "frequency"),
    ("1500 rpm", "angular_velocity"),
    ("90 deg", "angle"),
    ("2 ms", "time"),
    ("20 degC", "temperature"),
    ("51.6 delta_degC", "temperature_difference"),
    ("120 kJ/mol", "molar_energy"),
    ("7.85 g/cm^3", "density"),
    ("1 standard_gravity", "acceleration"),
    ("1e-4 kg*m", "mass_length"),
    ("0.2 W/(m*K)", "thermal_conductivity"),
    ("50 W/(m^2*K)", "heat_transfer_coefficient"),
    ("3 lbf", "force"),
    ("1 inch", "length"),
]


def _si_values(ureg) -> list[float]:
    values = []
    for text, dim in _TEXTS:
        number, unit = text.split(" ", 1)
        q = ureg.Quantity(float(number), unit.replace("^", "**"))
        values.append(float(q.to(units.DIMENSIONS[dim]).magnitude))
    return values


@pytest.fixture(scope="module")
def parsed():
    """A registry that parsed pint's definition files (no cache): the reference."""
    pint = units._import_pint()
    return units._new_registry(pint, None)


def test_a_registry_from_the_cache_converts_as_one_that_parsed_the_definitions(tmp_path, parsed):
    pint = units._import_pint()
    made = units._cached_registry(pint, tmp_path)  # first run: parses and fills the cache
    slot = units._cache_slot(pint, tmp_path)
    assert (slot / "complete").is_file() and list(slot.glob("*.pickle"))
    assert [p.name for p in tmp_path.iterdir()] == [slot.name]  # no temporary directory left behind
    files = {p.name: p.stat().st_mtime_ns for p in slot.iterdir()}
    read = units._cached_registry(pint, tmp_path)  # second run: reads it, and never writes into it
    assert {p.name: p.stat().st_mtime_ns for p in slot.iterdir()} == files
    assert platform.python_version() in slot.name and pint.__version__ in slot.name
    reference = _si_values(parsed)
    for ureg in (made, read):
        for (text, _), got, want in zip(_TEXTS, _si_values(ureg), reference, strict=True):
            assert math.isclose(got, want, rel_tol=1e-14), text
    # and the reference itself is right (independent values)
    assert reference[0] == pytest.approx(0.002, rel=1e-15)
    assert reference[-2] == pytest.approx(4.4482216152605 * 3, rel=1e-12)
    assert reference[-1] == pytest.approx(0.0254, rel=1e-15)
    assert reference[11] == pytest.approx(293.15, rel=1e-15)


def test_the_cache_is_what_the_second_registry_reads(tmp_path):
    # damaging the cached pickles makes the next read fail: so the second registry came from them
    pint = units._import_pint()
    units._cached_registry(pint, tmp_path)
    for p in units._cache_slot(pint, tmp_path).glob("*.pickle"):
        p.write_bytes(b"not a pickle")
    with pytest.raises(pickle.UnpicklingError):
        units._cached_registry(pint, tmp_path)


def test_a_damaged_cache_is_a_warning_and_units_still_read(tmp_path, monkeypatch, parsed):
    pint = units._import_pint()
    units._cached_registry(pint, tmp_path)
    for p in units._cache_slot(pint, tmp_path).glob("*.pickle"):
        p.write_bytes(p.read_bytes()[:50])  # a write cut short
    monkeypatch.setenv(units.CACHE_ENV, str(tmp_path))
    units.registry.cache_clear()
    try:
        with pytest.warns(RbhWarning, match="unit cache in .* is not usable"):
            ureg = units.registry()
        assert _si_values(ureg) == pytest.approx(_si_values(parsed), rel=1e-14)
    finally:
        units.registry.cache_clear()


def test_a_cache_directory_that_cannot_be_made_is_a_warning(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    monkeypatch.setenv(units.CACHE_ENV, str(blocker / "cache"))
    units.registry.cache_clear()
    try:
        with pytest.warns(RbhWarning, match=units.CACHE_ENV):
            ureg = units.registry()
        assert float(ureg.Quantity(2.0, "mm").to("m").magnitude) == pytest.approx(0.002, rel=1e-15)
    finally:
        units.registry.cache_clear()
    assert blocker.read_text() == "not a directory"


def test_a_race_lost_to_another_process_uses_its_cache(tmp_path, monkeypatch, parsed):
    # two processes fill an empty cache at once: the second rename fails, and its registry reads the winner's
    pint = units._import_pint()
    slot = units._cache_slot(pint, tmp_path)
    real_rename = Path.rename

    def rename_after_the_winner(self, target):
        if Path(target) == slot and not slot.exists():
            winner = tmp_path / "winner"
            units._cached_registry(pint, winner)
            real_rename(winner / slot.name, slot)
        return real_rename(self, target)

    monkeypatch.setattr(Path, "rename", rename_after_the_winner)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ureg = units._cached_registry(pint, tmp_path)
    assert _si_values(ureg) == pytest.approx(_si_values(parsed), rel=1e-14)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([slot.name, "winner"])  # the loser's temp is gone
    assert (slot / "complete").is_file()


@pytest.mark.parametrize("value", ["off", "0", "no", "false", ""])
def test_the_cache_can_be_switched_off(monkeypatch, value):
    monkeypatch.setenv(units.CACHE_ENV, value)
    assert units.cache_folder() is None


def test_the_default_cache_is_in_the_users_cache_directory(monkeypatch, tmp_path):
    platformdirs = pytest.importorskip("platformdirs")
    monkeypatch.delenv(units.CACHE_ENV, raising=False)
    assert units.cache_folder() == platformdirs.user_cache_path("rbh", appauthor=False) / "pint"
    monkeypatch.setenv(units.CACHE_ENV, str(tmp_path / "c"))
    assert units.cache_folder() == tmp_path / "c"


def test_a_fresh_process_fills_then_reads_the_cache(tmp_path):
    probe = _READ_UNITS + (
        "from rbh.units import registry\n"
        "out['folder'] = str(getattr(registry(), '_diskcache').cache_folder)\n"
        "print(json.dumps(out))"
    )
    first = _fresh(probe, cache=tmp_path)
    second = _fresh(probe, cache=tmp_path)
    assert first["si"] == second["si"] == pytest.approx(0.002, rel=1e-12)
    slot = next(tmp_path.glob("pint-*"))
    assert first["folder"] == second["folder"] == str(slot)


def test_the_cli_says_in_one_line_that_the_cache_is_not_usable(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""), MPLBACKEND="Agg")
    env[units.CACHE_ENV] = str(blocker)
    run = subprocess.run(
        [sys.executable, "-m", "rbh", "static", "paper", "--json"],
        capture_output=True,
        text=True,
        timeout=240,
        env=env,
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    warned = [line for line in run.stderr.splitlines() if "unit cache" in line]
    assert len(warned) == 1 and warned[0].startswith("rbh: warning: the unit cache in ")
    assert "Traceback" not in run.stderr
    assert json.loads(run.stdout)["analysis"] == "static"
