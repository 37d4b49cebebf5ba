"""CLI conventions: options named once, errors in the user's spelling, warnings scoped to a run, kinds of warning."""

from __future__ import annotations

import ast
import re
import sys
import warnings
from pathlib import Path

import pytest

import rbh
from rbh import cli
from rbh.errors import DataWarning, InputError, ModelWarning, NumericalWarning, RbhWarning, ValidityWarning

SRC = Path(__file__).resolve().parents[1] / "src" / "rbh"


def _parser(command):
    return cli._command_parser(cli.build_parser(), command)


def test_library_field_names_map_to_the_command_options():
    assert cli.option_field("params[k_pu]", _parser("fit")) == "--params k_pu"
    assert cli.option_field("weight", _parser("fit")) == "--weight"
    assert cli.option_field("start_from", _parser("fit")) == "--start-from"
    assert cli.option_field("reference_frequency_hz", _parser("layer")) == "--frequency"
    assert cli.option_field("speed_hz", _parser("speed")) == "--speed"
    assert cli.option_field("override", _parser("static")) == "--set"
    assert cli.option_field("t_end", _parser("transient")) == "--t-end"
    # a parameter named in an error's text, too (the nonlinear simulation's missing forcing frequency)
    from rbh.commands.common import option_text

    assert option_text("Hz (or `forcing_frequency_hz`)", _parser("simulate")) == "Hz (or --forcing-frequency)"
    assert option_text("Hz (or `forcing_frequency_hz`)", _parser("modal")) == "Hz (or forcing_frequency_hz)"
    # configuration keys and names without an option stay as they are
    assert cli.option_field("support.thickness", _parser("static")) == "support.thickness"
    assert cli.option_field("f_hz", _parser("frf")) == "f_hz"
    assert cli.option_field("speed_hz", _parser("modal")) == "speed_hz"


def test_the_library_names_python_parameters():
    from rbh.analysis.speed import speed_check
    from rbh.config import parse_override

    with pytest.raises(InputError) as exc:
        speed_check(rbh.load_machine("paper").system(), -1.0)
    assert exc.value.field == "speed_hz"
    with pytest.raises(InputError) as exc:
        parse_override("no equals sign")
    assert exc.value.field == "override"


#: modules another change owns now, whose messages still name a CLI flag (listed, to be cleaned up there)
OWNED_ELSEWHERE: set[str] = set()

_FLAG = re.compile(r"(?<![\w-])--[a-z][\w-]*")


def _texts(node) -> list[str]:
    """The literal text of a call's arguments (strings and the constant parts of f-strings)."""
    return [
        sub.value
        for arg in [*node.args, *(k.value for k in node.keywords)]
        for sub in ast.walk(arg)
        if isinstance(sub, ast.Constant) and isinstance(sub.value, str)
    ]


def _flags_in_library_messages() -> list[str]:
    found = []
    for path in SRC.rglob("*.py"):
        rel = path.relative_to(SRC).as_posix()
        if rel.startswith("commands/") or rel == "cli.py" or rel in OWNED_ELSEWHERE:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.Call):
                continue
            name = getattr(node.func, "id", None) or getattr(node.func, "attr", None)
            if name in ("InputError", "warn", "make_dir", "lock_dir"):
                for text in _texts(node):
                    if _FLAG.search(text):
                        found.append(f"{rel}:{node.lineno} {text!r}")
    return found


def test_no_library_error_or_warning_names_a_cli_flag():
    """Fields, expectations and warnings of the library name parameters and config keys, never ``--flags``."""
    found = _flags_in_library_messages()
    assert not found, found


def test_the_flag_scan_finds_a_flag(monkeypatch, tmp_path):
    """The scan above is not vacuous: a library module naming a flag in an expectation is caught."""
    (tmp_path / "bad.py").write_text('raise InputError("kind", None, f"a unit or --kind {1}")\n')
    monkeypatch.setattr(sys.modules[__name__], "SRC", tmp_path)
    assert _flags_in_library_messages() == ["bad.py:1 'a unit or --kind '"]


def test_cli_errors_use_the_option_spelling(capsys):
    assert cli.main(["speed", "paper", "--speed", "-5 Hz"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rbh: error: --speed: ") and err.count("\n") == 1


def test_cli_warnings_are_scoped_to_the_run(capsys):
    before = (warnings.showwarning, warnings.formatwarning, list(warnings.filters))
    code = cli.main(["static", "paper", "--set", "support.allowable_strain=1e-6"])
    assert code == 0
    err = capsys.readouterr().err
    assert "rbh: warning: support (shear-pad): static design strain" in err
    assert (warnings.showwarning, warnings.formatwarning, list(warnings.filters)) == before
    with pytest.warns(ValidityWarning):  # outside a CLI run, a warning is an ordinary Python warning
        rbh.load_machine("paper", {"support.allowable_strain": 1e-6}).system()
        from rbh.analysis.static import static

        static(rbh.load_machine("paper", {"support.allowable_strain": 1e-6}).system())


def test_warning_kinds_are_rbh_warnings_and_filter_separately():
    for kind in (ValidityWarning, ModelWarning, NumericalWarning, DataWarning):
        assert issubclass(kind, RbhWarning) and kind is not RbhWarning
    from rbh.analysis.static import static

    machine = rbh.load_machine("paper", {"support.allowable_strain": 1e-6})
    with warnings.catch_warnings():
        warnings.simplefilter("error", ValidityWarning)
        with pytest.raises(ValidityWarning, match="allowable strain"):
            static(machine.system())
    with warnings.catch_warnings():
        warnings.simplefilter("error", NumericalWarning)
        warnings.simplefilter("ignore", ValidityWarning)
        static(machine.system())  # a validity note is not a numerical one


def test_renamed_commands_keep_their_old_names():
    parser = cli.build_parser()
    for new, old in (("transient", "simulate"), ("synth-test", "simulate-test")):
        a = parser.parse_args([new, "paper", *(["--t-end", "1"] if new == "transient" else ["--out", "d"])])
        b = parser.parse_args([old, "paper", *(["--t-end", "1"] if new == "transient" else ["--out", "d"])])
        assert a.func is b.func
    a = parser.parse_args(["estimate-frf", "data.csv", "--save", "frf.csv"])
    b = parser.parse_args(["estimate-frf", "data.csv", "--out", "frf.csv"])
    assert a.out == b.out == "frf.csv"
