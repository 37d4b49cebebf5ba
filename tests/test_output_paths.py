"""Every output option of every command is checked before the work, and a late write error is one line.

An output that cannot be written is refused in one line naming the option
and the path the user gave (``--csv: got '/proc/x.csv', expected a writable
location (<reason>)``), exit 2, before the configuration or the measured
data are even read; a write that fails later (a full disk, a permission
lost) is reported the same way, never under the name of rbh's temporary
sibling file.
"""

from __future__ import annotations

import argparse
import errno
import os
from pathlib import Path

import pytest

from conftest import EXAMPLES

FORCED = EXAMPLES / "hbm_forced_clearance.toml"

#: every command's output options: (arguments before the option, option, suffix of a file, "dir" for a directory).
#: CONFIG and the measured data do not exist: the output is refused before they are read.
OUTPUTS = [
    (["paper"], "--out", "dir"),
    (["static", "missing.toml"], "--csv", ".csv"),
    (["modal", "missing.toml"], "--csv", ".csv"),
    (["modal", "missing.toml"], "--plot", ".png"),
    (["frf", "missing.toml"], "--csv", ".csv"),
    (["frf", "missing.toml"], "--plot", ".png"),
    (["response", "missing.toml"], "--csv", ".csv"),
    (["response", "missing.toml"], "--plot", ".png"),
    (["speed", "missing.toml", "--speed", "1500 rpm"], "--csv", ".csv"),
    (["speed", "missing.toml", "--speed", "1500 rpm"], "--plot", ".png"),
    (["bearing", "missing.toml"], "--csv", ".csv"),
    (["bearing", "missing.toml"], "--plot", ".png"),
    (["equations", "missing.toml"], "--out", ".txt"),
    (["layer", "missing.toml"], "--csv", ".csv"),
    (["layer", "missing.toml"], "--plot", ".png"),
    (["synth-test", "missing.toml"], "--out", "dir"),
    (["estimate-frf", "missing.csv"], "--save", ".csv"),
    (["estimate-frf", "missing.csv"], "--plot", ".png"),
    (["fit", "missing.toml", "missing.csv", "--params", "k_pu"], "--plot", ".png"),
    (["fit", "missing.toml", "missing.csv", "--params", "k_pu"], "--modal-plot", ".png"),
    (["transient", "missing.toml", "--t-end", "0.01 s"], "--csv", ".csv"),
    (["transient", "missing.toml", "--t-end", "0.01 s"], "--plot", ".png"),
    (["hbm", "missing.toml"], "--csv", ".csv"),
    (["hbm", "missing.toml"], "--plot", ".png"),
    (["modal-fit", "missing.csv"], "--csv", ".csv"),
    (["modal-fit", "missing.csv"], "--plot", ".png"),
    (["sweep", "missing.toml", "--vary", "support.thickness=1 mm:3 mm:3"], "--out", ".nc"),
    (["sweep", "missing.toml", "--vary", "support.thickness=1 mm:3 mm:3"], "--out", ".zarr"),
    (["sweep", "missing.toml", "--vary", "support.thickness=1 mm:3 mm:3"], "--plot", ".png"),
    (["uncertainty", "missing.toml"], "--plot", ".png"),
    (["unbalance", "missing.toml", "--speed", "0:3000 rpm"], "--csv", ".csv"),
    (["unbalance", "missing.toml", "--speed", "0:3000 rpm"], "--plot", ".png"),
    (["thermal", "missing.toml", "--speed", "1500 rpm"], "--csv", ".csv"),
    (["thermal", "missing.toml", "--speed", "1500 rpm"], "--plot", ".png"),
    (["design", "missing.toml", "--operating", "1450:1550 rpm"], "--csv", ".csv"),
    (["design", "missing.toml", "--operating", "1450:1550 rpm"], "--plot", ".png"),
    (["example", "paper"], "--out", ".toml"),
    (["report", "missing.toml"], "--out", "dir"),
    (["explore", "missing.toml"], "--out", ".html"),
    (["nonlinear-modes", "missing.toml"], "--csv", ".csv"),
    (["nonlinear-modes", "missing.toml"], "--plot", ".png"),
]

#: options with a file metavar that name an input, not an output
INPUT_FILES = {("sweep", "--scheduler-file"), ("uncertainty", "--scheduler-file")}


def _target(tmp_path: Path, where: str, suffix: str) -> str:
    name = "x" if suffix == "dir" else "x" + suffix
    if where == "file-as-directory":
        (tmp_path / "blocker").write_text("a file, not a directory")
        return str(Path("blocker") / name)
    return f"/proc/{name}"  # root may write anywhere by its mode bits, not in /proc


def _one_line(r, option: str, value: str, late: bool = False) -> str:
    """Exit 2 and one error line, the last (after the work's progress lines if ``late``, else alone)."""
    lines = r.stderr.strip().splitlines()
    errors = [ln for ln in lines if ln.startswith("rbh: error: ")]
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert len(errors) == 1 and lines[-1] == errors[0], r.stderr[-2000:]
    assert late or len(lines) == 1, r.stderr[-2000:]
    assert "Traceback" not in r.stderr and ".tmp" not in r.stderr, r.stderr
    assert errors[0].startswith(f"rbh: error: {option}: got {value!r}, expected a writable location ("), errors[0]
    return errors[0]


WHERE = ["file-as-directory"] + (["proc"] if Path("/proc/self").exists() else [])


@pytest.mark.parametrize("where", WHERE)
@pytest.mark.parametrize("args, option, suffix", OUTPUTS, ids=lambda v: " ".join(v) if isinstance(v, list) else v)
def test_an_unwritable_output_is_refused_before_the_work(cli, tmp_path, where, args, option, suffix):
    value = _target(tmp_path, where, suffix)
    r = cli(*args, option, value)
    line = _one_line(r, option, value)
    if where == "file-as-directory":
        assert "blocker is not a directory" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == (["blocker"] if where == "file-as-directory" else [])


def test_the_table_holds_every_output_option():
    """A new command or output option is added to :data:`OUTPUTS` (or named an input above)."""
    from rbh.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    found = set()
    for name, command in sub.choices.items():
        if command.prog.split()[-1] != name:  # an alias
            continue
        for action in command._actions:
            if action.help == argparse.SUPPRESS or not action.option_strings:
                continue
            metavar = str(action.metavar or "")
            if metavar.startswith(("FILE", "DIR")):
                found.add((name, max(action.option_strings, key=len)))
    listed = {(args[0], option) for args, option, _ in OUTPUTS}
    assert found - INPUT_FILES == listed, (sorted(found - INPUT_FILES - listed), sorted(listed - found))


# ----- a write that fails after the checks -----------------------------------------------------------------
LATE = [
    (["frf", "paper", "--df", "1"], "--csv", "h.csv"),
    (["frf", "paper", "--df", "1"], "--plot", "h.png"),
    (["example", "paper"], "--out", "p.toml"),
    (["equations", "paper"], "--out", "eq.txt"),
    (["explore", "paper"], "--out", "p.html"),
    (["sweep", "paper", "--vary", "support.thickness=1 mm:3 mm:3"], "--out", "s.nc"),
    (["synth-test", "paper", "--duration", "8 s"], "--out", "st"),
]


def _disk_full(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@pytest.mark.parametrize("args, option, value", LATE, ids=lambda v: " ".join(v) if isinstance(v, list) else v)
@pytest.mark.parametrize("when", ["temporary", "rename"])
def test_a_late_write_error_names_the_option_and_the_users_path(cli, tmp_path, monkeypatch, args, option, value, when):
    import tempfile

    import rbh.outputs

    if when == "temporary":  # the directory stops taking files after the check (a full disk, a permission lost)
        monkeypatch.setattr(tempfile, "mkstemp", _disk_full)
        monkeypatch.setattr(tempfile, "mkdtemp", _disk_full)
    else:  # the outputs are complete and renamed into place at the end of the command
        monkeypatch.setattr(rbh.outputs, "_replace", _disk_full)
        monkeypatch.setattr(os, "replace", _disk_full)  # the dataset writer renames its own temporary
    r = cli(*args, option, value)
    line = _one_line(r, option, value, late=True)
    assert os.strerror(errno.ENOSPC) in line
    assert sorted(p.name for p in tmp_path.iterdir()) == [], "no output, no temporary, no directory made for it"


def test_paper_late_write_error_is_one_line(cli, tmp_path, monkeypatch):
    import rbh.outputs

    monkeypatch.setattr(rbh.outputs, "_replace", _disk_full)
    r = cli("paper", "--out", "p", "--quiet")
    _one_line(r, "--out", "p", late=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == []
