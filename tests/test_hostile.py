"""Hostile inputs through every command: huge, tiny, non-finite after derivation, deeply nested, typos, interrupts.

Each case must end with exit 2 (130 when interrupted), one line on stderr
naming the field, no traceback, no NaN or inf printed, and no output file
left behind.  Most run in this process (rbh.cli.main); the signal cases run
``python -m rbh`` as a user does.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import rbh
from conftest import EXAMPLES

BEARING = EXAMPLES / "bearing_6312.toml"
PAD = EXAMPLES / "compression_pad.toml"
BUSH = EXAMPLES / "bushing.toml"
FORCED = EXAMPLES / "hbm_forced_clearance.toml"

DEEP = "[" * 3000 + "1" + "]" * 3000
LONG_UNIT = "1 " + "m*" * 20000 + "m"


def _refused(r, field, *outputs):
    """Exit 2, one line on stderr naming ``field``, no traceback, no NaN/inf printed, no output left."""
    lines = r.stderr.strip().splitlines()
    errors = [ln for ln in lines if ln.startswith("rbh: error:")]
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert len(errors) == 1 and lines[-1] == errors[0], r.stderr[-2000:]
    assert "Traceback" not in r.stderr
    assert field in errors[0], (field, errors[0])
    assert len(errors[0]) < 600, "an error is one readable line"
    for token in ("nan", "inf"):
        assert token not in r.stdout.lower().split(), r.stdout
    for path in outputs:
        assert not Path(path).exists(), path


# ----- derived models that are not finite ----------------------------------------------------------------
@pytest.mark.parametrize(
    "args, field",
    [
        (["static", "paper", "--set", "support.area=1e300", "--csv", "s.csv"], "support.area"),
        (["static", "paper", "--set", "load.Q=1e308", "--csv", "s.csv"], "load.Q"),
        (["equations", "paper", "--numeric", "--set", "support.area=1e300"], "support.area"),
        (["equations", "paper", "--numeric", "--frequency", "1e308 Hz"], "--frequency"),
        (["modal", "paper", "--set", "masses.m_o=1e-300 kg", "--csv", "s.csv"], "masses.m_o"),
        (["frf", "paper", "--set", "bearing.c=1e300", "--csv", "s.csv"], "bearing.c"),
        (["modal", "paper", "--set", "masses.m_i=2**10000 kg"], "masses.m_i"),
        (["modal", BEARING, "--set", "bearing.clearance=1e308 m"], "bearing.clearance"),
        (["modal", BEARING, "--set", "bearing.clearance=1 m"], "bearing.clearance"),
        (["static", BEARING, "--set", "load.Q=4e-240 N"], "load"),
        (["modal", PAD, "--set", "support.thickness=4.8e186 mm"], "support.thickness"),
        (["static", BUSH, "--set", "support.thickness=4.8e186 mm"], "support.thickness"),
        (["frf", "paper", "--fmax", "1e308", "--df", "1e306", "--csv", "s.csv"], "--fmax"),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_non_finite_derived_models_are_refused(cli, tmp_path, args, field):
    _refused(cli(*args), field, tmp_path / "s.csv")


def test_frf_beyond_floating_point_is_not_called_a_resonance(cli):
    r = cli("frf", "paper", "--fmax", "1e308", "--df", "1e306")
    assert "resonance" not in r.stderr and "overflow" in r.stderr


def test_the_check_does_not_refuse_a_soft_limit_case():
    """A support lost in round-off against the bearing is a legitimate (free-floating) limit: not refused."""
    rbh.load_machine("paper", [("support.area", "1e-18 m^2")]).system()
    rbh.load_machine("paper", [("masses.m_i", "1e300 kg")]).system()


# ----- unit strings, nesting, typos ----------------------------------------------------------------------
@pytest.mark.parametrize(
    "value",
    [
        "kg",  # a unit without its number is not 1 kg
        "2**10000 kg",  # an expression, not a number
        "8e9 N/m^1.5 (",  # the tokenizer's error
        "(" * 3000 + "1" + ")" * 3000 + " kg",
        LONG_UNIT,
        "[[[[1]]]] kg",
        "1e5000 kg",
        "nan kg",
    ],
)
def test_bad_unit_strings(cli, value):
    _refused(cli("modal", "paper", "--set", f"masses.m_i={value}"), "masses.m_i")


def test_contact_constant_typo_is_one_line(cli, tmp_path):
    _refused(
        cli("hbm", FORCED, "--set", 'nonlinear.K_n="8e9 N/m^1.5 ("', "--csv", "h.csv"),
        "nonlinear.K_n",
        tmp_path / "h.csv",
    )


def test_offset_temperature_is_not_a_difference():
    from rbh.units import parse_quantity

    with pytest.raises(rbh.InputError, match="delta_degC"):
        parse_quantity("100 degC", "material.C2", "temperature_difference", positive=True)
    assert parse_quantity("51.6 K", "material.C2", "temperature_difference") == pytest.approx(51.6)
    assert parse_quantity("51.6 delta_degC", "material.C2", "temperature_difference") == pytest.approx(51.6)
    assert parse_quantity("20 degC", "T", "temperature") == pytest.approx(293.15)


@pytest.mark.parametrize(
    "args, field",
    [
        (["modal", "paper", "--set", ".".join(["a"] * 20000) + "=1"], "--set"),
        (["modal", "paper", "--set", f"masses.m_i={DEEP}"], "masses.m_i"),
        (["simulate-test", "paper", "--out", "st", "--seed", "-1"], "seed"),
        (["simulate-test", "paper", "--out", "st", "--excitation", "impact", "--pulse", "10 s"], "pulse"),
        (["estimate-frf", "time.csv", "--force-channel", "force", "--response", "a_y_o", "--map", "a_y_o"], "--map"),
    ],
    ids=["dotted-key", "deep-value", "seed", "pulse", "map"],
)
def test_typos_and_absurd_values(cli, tmp_path, args, field):
    (tmp_path / "time.csv").write_text(
        "t,force,a_y_o\n" + "".join(f"{i / 1024},{(i % 7) - 3},{(i % 5) - 2}\n" for i in range(4096))
    )
    _refused(cli(*args), field, tmp_path / "st")


def test_deep_toml_file(cli, tmp_path):
    (tmp_path / "deep.toml").write_text("[masses]\nm_i = " + DEEP + "\n")
    _refused(cli("modal", "deep.toml"), "config")


def test_long_values_are_echoed_short():
    err = rbh.InputError("x", "y" * 100000, "z")
    assert len(str(err)) < 400


# ----- memory bombs ------------------------------------------------------------------------------------
@pytest.mark.parametrize("extra", [["--duration", "65000 s"], ["--fs", "1e7 Hz", "--duration", "6 s"]])
def test_memory_is_bounded_before_allocating(cli, tmp_path, extra):
    r = cli("simulate-test", "paper", "--out", "st", *extra)
    _refused(r, "duration", tmp_path / "st")
    assert "GiB" in r.stderr


# ----- files named in a config ----------------------------------------------------------------------------
def test_table_files_stay_in_the_config_folder(cli, tmp_path):
    secret = tmp_path / "secret.csv"
    secret.write_text("s3cr3t:x:0:0:s3cr3t:/home/s3cr3t:/bin/bash\nd43mon:x:1:1\n")
    cfg_dir = tmp_path / "cfg"
    cfg_dir.mkdir()
    text = (EXAMPLES / "paper.toml").read_text()
    (cfg_dir / "c.toml").write_text(text)
    r = cli("frf", cfg_dir / "c.toml", "--set", 'bearing.c={file = "../secret.csv", column = "c"}')
    _refused(r, "bearing.c.file")
    assert "configuration's folder" in r.stderr
    # an absolute path is the user's explicit choice: read, but its contents are never echoed
    r = cli("frf", cfg_dir / "c.toml", "--set", f'bearing.c={{file = "{secret}", column = "c"}}')
    _refused(r, "bearing.c")
    assert "s3cr3t" not in r.stderr and "d43mon" not in r.stderr


@pytest.mark.parametrize("name", ["../../../../etc/passwd", "/etc/passwd", ".hidden"])
def test_material_names_are_names(cli, name):
    r = cli("layer", BUSH, "--set", f'support.material="{name}"')
    _refused(r, "support.material")
    assert "root:" not in r.stderr


# ----- all-or-nothing outputs -------------------------------------------------------------------------------
def test_a_late_failure_leaves_no_earlier_output(cli, tmp_path, monkeypatch):
    """Files written before a failure do not appear (the issue's fit --plot ok.png --modal-plot case)."""
    from rbh import results
    from rbh.commands import static as static_cmd

    def run(args):
        results.atomic_write(tmp_path / "ok.png", b"png")
        raise rbh.InputError("--modal-plot", "modes.png", "measured modes")

    monkeypatch.setattr(static_cmd, "run", run)
    r = cli("static", "paper")
    assert r.returncode == 2 and not (tmp_path / "ok.png").exists()
    assert [p.name for p in tmp_path.iterdir()] == []  # no temporary either


def test_outputs_of_a_successful_run_appear(cli, tmp_path):
    r = cli("frf", "paper", "--csv", "h.csv", "--plot", "h.png", "--df", "1")
    assert r.returncode == 0 and (tmp_path / "h.csv").stat().st_size > 100 and (tmp_path / "h.png").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["h.csv", "h.png"]


def test_a_busy_output_directory_is_refused(cli, tmp_path):
    """Two runs into one --out: the second is refused while the first holds it (simulated by its flock)."""
    out = tmp_path / "st"
    out.mkdir()
    fd = os.open(out, os.O_RDONLY)  # another run holds it
    import fcntl

    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        r = cli("simulate-test", "paper", "--out", out, "--duration", "8 s")
        _refused(r, "--out")
        assert list(out.iterdir()) == []
    finally:
        os.close(fd)
    r = cli("simulate-test", "paper", "--out", out, "--duration", "8 s")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in out.iterdir()) == ["exact_frf.csv", "time.csv", "time.uff", "truth.json"]


def test_full_disk_while_writing_uff_is_one_line(cli, tmp_path, monkeypatch):
    import pyuff

    def full(self, *a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pyuff.UFF, "write_sets", full)
    r = cli("simulate-test", "paper", "--out", "st", "--duration", "8 s")
    _refused(r, "time.uff", tmp_path / "st")
    assert "No space left" in r.stderr


def test_long_records_are_streamed_to_csv(tmp_path):
    import numpy as np

    from rbh.results import write_csv_columns

    n = 200_003
    x = np.linspace(-1, 1, n) ** 3
    write_csv_columns(tmp_path / "t.csv", ["t", "x"], [np.arange(n) / 7.0, x], chunk=10_000)
    back = np.loadtxt(tmp_path / "t.csv", delimiter=",", skiprows=1)
    assert back.shape == (n, 2) and np.array_equal(back[:, 1], x) and np.array_equal(back[:, 0], np.arange(n) / 7.0)


# ----- interrupts (as a user runs rbh) ------------------------------------------------------------------------
def _start(args, cwd):
    env = dict(os.environ)
    env["PYTHONPATH"] = str(Path(rbh.__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
    env["MPLBACKEND"] = "Agg"
    return subprocess.Popen(
        [sys.executable, "-m", "rbh", *map(str, args)],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.mark.parametrize(
    "sig, delay",
    [(signal.SIGINT, 0.4), (signal.SIGTERM, 0.4), (signal.SIGTERM, 4.0)],
    ids=["ctrl-c-during-imports", "sigterm-during-imports", "sigterm-during-work"],
)
def test_interrupt_is_one_line_exit_130_and_leaves_nothing(tmp_path, sig, delay):
    p = _start(["paper", "--out", "res"], tmp_path)
    time.sleep(delay)
    p.send_signal(sig)
    out, err = p.communicate(timeout=120)
    if p.returncode == 0:  # the machine was fast enough to finish first: nothing to check
        pytest.skip("finished before the signal")
    if p.returncode == -sig and delay < 1:  # so early that the interpreter itself had not started rbh yet
        assert err == "" and list(tmp_path.iterdir()) == []
        return
    assert p.returncode == 130, err
    assert err.strip().splitlines()[-1] == "rbh: interrupted" and "Traceback" not in err
    assert list(tmp_path.iterdir()) == [], list(tmp_path.iterdir())  # no res, no hidden temporary


# ----- every command, the same hostile entries ---------------------------------------------------------------
COMMANDS = {
    "static": ["static", "{cfg}"],
    "modal": ["modal", "{cfg}"],
    "frf": ["frf", "{cfg}", "--df", "1"],
    "response": ["response", "{cfg}"],
    "speed": ["speed", "{cfg}", "--speed", "1500 rpm"],
    "bearing": ["bearing", "{bearing}"],
    "equations": ["equations", "{cfg}", "--numeric"],
    "layer": ["layer", "{cfg}"],
    "simulate-test": ["simulate-test", "{cfg}", "--out", "st", "--duration", "8 s"],
    "fit": ["fit", "{cfg}", "frf.csv", "--params", "k_pu"],
    "simulate": ["simulate", "{forced}", "--t-end", "0.01 s"],
    "hbm": ["hbm", "{forced}"],
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize(
    "entry, field",
    [
        ("masses.m_i=kg", "masses.m_i"),  # a unit without a number
        ("masses.m_o=1e-300 kg", "masses.m_o"),  # each value passes, the model would overflow
        ("masses.m_i=" + "(" * 50 + "1" + ")" * 50 + " kg", "masses.m_i"),
    ],
    ids=["unit-only", "overflowing-model", "nested-unit"],
)
def test_every_command_refuses_hostile_entries(cli, tmp_path, command, entry, field):
    args = [a.format(cfg="paper", bearing=BEARING, forced=FORCED) for a in COMMANDS[command]]
    r = cli(*args, "--set", entry)
    _refused(r, field, tmp_path / "st")
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # nothing written, not even a temporary


def test_paper_command_refuses_a_file_as_out(cli, tmp_path):
    (tmp_path / "x").write_text("mine")
    _refused(cli("paper", "--out", "x"), "--out")
    assert (tmp_path / "x").read_text() == "mine"


# ----- one unit parser ------------------------------------------------------------------------------------------
def test_pint_is_used_in_units_py_only():
    src = Path(rbh.__file__).resolve().parent
    users = [
        p.relative_to(src).as_posix()
        for p in src.rglob("*.py")
        if p.name != "units.py"
        and any(s in p.read_text(encoding="utf-8") for s in ("import pint", "registry()", "UnitRegistry"))
    ]
    assert users == []


def test_unit_labels_through_units_py():
    from rbh.units import parse_value, unit_factor

    assert unit_factor("g", {"acceleration": "m/s**2"}, "u", "x") == ("acceleration", pytest.approx(9.80665))
    assert unit_factor("mm/s^2", {"acceleration": "m/s**2"}, "u", "x")[1] == pytest.approx(1e-3)
    assert unit_factor("g/N", {"accelerance": "m/s**2/N"}, "u", "x")[1] == pytest.approx(9.80665)
    assert unit_factor("kg", {"mass": "kg"}, "u", "x", gravity=False) == ("mass", 1.0)
    assert parse_value("8e9 N/m^1.5", "K_n", "N/m**1.5", "x") == pytest.approx(8e9)
    assert parse_value("8 kN/mm^1.5", "K_n", "N/m**1.5", "x") == pytest.approx(8e3 * 1e-3**-1.5)
    for bad in ("N/m^1.5", "8e9 N/m^1.5 (", "8e9 N/m", "2**9 N/m^1.5"):
        with pytest.raises(rbh.InputError):
            parse_value(bad, "K_n", "N/m**1.5", "x")


def test_full_disk_while_writing_csv_is_one_line(cli, tmp_path, monkeypatch):
    import numpy as np

    def full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savetxt", full)
    r = cli("simulate-test", "paper", "--out", "st", "--duration", "8 s")
    _refused(r, "time.csv", tmp_path / "st")
    assert "No space left" in r.stderr
