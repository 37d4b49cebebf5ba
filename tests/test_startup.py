"""Start-up stays light: ``import rbh`` and the CLI's parser load no heavy library (issue 12).

Checked by the modules present in a fresh interpreter (no wall-clock assertion; the times are in
bench/startup.py).  ``rbh --help``, ``--version`` and an unknown command import no command module and
no numpy: the commands are listed from :data:`rbh.commands.INDEX`, which is checked here against
every module's own ``add_parser``.
"""

import argparse
import functools
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import rbh
from rbh import cli
from rbh.commands import COMMANDS, INDEX

HEAVY = ("scipy.optimize", "scipy.linalg", "scipy.special", "matplotlib", "sympy", "pint", "xarray", "dask", "pandas")


def _loaded_after(code: str) -> list[str]:
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    "code",
    [
        "import rbh",
        "import rbh.cli\nrbh.cli.build_parser().format_help()",
    ],
)
def test_start_up_imports_no_heavy_library(code):
    assert _loaded_after(code) == []


def test_the_probe_sees_a_heavy_import():
    # the check itself can fail: a module that needs scipy.optimize shows up
    assert "scipy.optimize" in _loaded_after("import scipy.optimize")


# --- the command line: ``rbh --help`` lists the commands without importing them (issue 12 § 2) ---

#: packages that take most of a second to import on a loaded machine; none belongs to a bare start
START_UP_FREE = ("numpy", "scipy", "matplotlib", "sympy", "pint")

#: commands whose ``--help`` needs no heavy package: the others read option choices from numpy-backed
#: modules (frf: KINDS, fit: PARAMETERS, ...) or are edited by other work (design, nonlinear-modes, ...)
LIGHT_HELP = (
    "paper",
    "static",
    "modal",
    "response",
    "speed",
    "bearing",
    "equations",
    "layer",
    "transient",
    "hbm",
    "sweep",
    "uncertainty",
    "unbalance",
    "thermal",
    "example",
    "report",
    "explore",
)


#: runs ``python -m rbh ARGV`` (or code) and reports, at exit, every module the process imported: sys.modules
#: rather than ``-X importtime``, which does not log the modules importlib.import_module loads
_PROBE = """\
import atexit, json, runpy, sys
atexit.register(lambda: sys.__stderr__.write("\\n@modules " + json.dumps(sorted(sys.modules)) + "\\n"))
argv = json.loads(sys.argv[1])
if argv[:1] == ["-c"]:
    exec(argv[1])
else:
    sys.argv = ["rbh", *argv]
    runpy.run_module("rbh", run_name="__main__", alter_sys=True)
"""


def _imported(*argv: str) -> tuple[set[str], subprocess.CompletedProcess]:
    """The modules a fresh process running ``rbh ARGV`` (or ``-c CODE``) imported, and the run (marker line removed)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(Path(rbh.__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
    env["MPLBACKEND"] = "Agg"
    run = subprocess.run(
        [sys.executable, "-c", _PROBE, json.dumps(argv)], capture_output=True, text=True, timeout=300, env=env
    )
    lines = run.stderr.splitlines()
    marker = [line for line in lines if line.startswith("@modules ")]
    assert len(marker) == 1, run.stderr[-2000:]
    run.stderr = "\n".join(line for line in lines if line and not line.startswith("@modules "))
    return set(json.loads(marker[0].split(" ", 1)[1])), run


def _heavy(modules: set[str]) -> list[str]:
    return sorted(m for m in modules if m.split(".")[0] in START_UP_FREE)


@pytest.mark.parametrize(
    "argv, code",
    [
        (["--help"], 0),
        (["-h"], 0),
        (["--version"], 0),
        (["no-such-command"], 2),
        ([], 2),
        (["-c", "import rbh; rbh.__version__"], 0),
    ],
)
def test_a_bare_start_imports_no_numerical_library(argv, code):
    modules, run = _imported(*argv)
    assert run.returncode == code, run.stderr[-2000:]
    assert "Traceback" not in run.stderr
    assert _heavy(modules) == []
    if argv in (["--help"], ["-h"]):
        # every command listed, from the index, and none of their modules imported
        assert all(entry[0] in run.stdout for entry in INDEX.values())
        assert sorted(m for m in modules if m.startswith("rbh.commands.")) == []


def test_an_unknown_command_is_one_line():
    modules, run = _imported("no-such-command")
    assert run.returncode == 2 and run.stdout == "" and "\n" not in run.stderr
    assert run.stderr.startswith("rbh: error: ") and "invalid choice: 'no-such-command'" in run.stderr


def test_the_import_log_shows_numpy_when_a_command_runs():
    # the structural check can fail: running an analysis imports numpy, and only that command's module
    modules, run = _imported("modal", "paper", "--json")
    assert run.returncode == 0, run.stderr[-2000:]
    assert "numpy" in _heavy(modules) and "pint" in _heavy(modules)
    assert {m for m in modules if m.startswith("rbh.commands.")} == {"rbh.commands.common", "rbh.commands.modal"}


@pytest.mark.parametrize("command", LIGHT_HELP)
def test_command_help_imports_only_its_module_and_no_numerical_library(command):
    modules, run = _imported(command, "--help")
    assert run.returncode == 0 and "usage: rbh " + command in run.stdout, run.stderr[-2000:]
    assert _heavy(modules) == []
    module = next(m for m, entry in INDEX.items() if entry[0] == command)
    assert {m for m in modules if m.startswith("rbh.commands.")} <= {
        f"rbh.commands.{module}",
        "rbh.commands.common",
        "rbh.commands.ranges",
    }


@pytest.mark.parametrize("module", COMMANDS)
def test_the_index_is_what_each_module_declares(module):
    sub = argparse.ArgumentParser().add_subparsers()
    declared = cli.add_command(sub, module)
    assert INDEX.get(module) == declared, f"rbh.commands.INDEX needs {module!r}: {declared!r}"


def test_the_listed_help_is_that_of_the_complete_parser():
    assert cli.build_parser(()).format_help() == cli.build_parser().format_help()


@pytest.mark.parametrize(
    "argv, expected",
    [
        ([], ()),
        (["--version"], ()),
        (["-h", "modal"], ("modal",)),
        (["modal", "paper", "--json"], ("modal",)),
        (["--", "frf", "paper"], ("frf",)),
        (["simulate", "paper", "--t-end", "1"], ("simulate",)),
    ],
)
def test_the_requested_command_is_found_before_parsing(argv, expected):
    assert cli.requested_command(argv) == expected


def test_a_parser_built_for_one_command_reads_it_as_the_complete_one():
    full = cli.build_parser()
    for argv in (
        ["transient", "paper", "--t-end", "1"],
        ["simulate", "paper", "--t-end", "1"],
        ["fit", "paper", "a.uff", "--params", "k_pu"],
    ):
        one = cli.build_parser(cli.requested_command(argv))
        a, b = vars(one.parse_args(argv)), vars(full.parse_args(argv))
        # compare the function a command's run wraps, if it is wrapped per parser
        fa, fb = (getattr(d["func"], "__wrapped__", d.pop("func")) for d in (a, b))
        assert fa is fb
        assert a == b
    # option_field sees the options of the command that was built
    one = cli.build_parser(["fit"])
    assert cli.option_field("start_from", cli._command_parser(one, "fit")) == "--start-from"


def test_a_command_missing_from_the_index_is_built_from_its_module(monkeypatch):
    # another branch appends a command to COMMANDS without an INDEX entry: it still works (imported eagerly)
    index = {module: entry for module, entry in INDEX.items() if module != "modal"}
    monkeypatch.setattr(cli, "INDEX", index)
    parser = cli.build_parser(())
    assert "natural frequencies, damping ratios and mode shapes" in parser.format_help()
    assert parser.parse_args(["modal", "paper", "--json"]).func.__module__ == "rbh.commands.modal"


# --- a one-design command's cold start: only its own numerics (issue 12, the coldstart branch) ---

#: the one-design commands users type most, the built-in example each runs on, and the scipy sub-package it needs
#: (beyond the top-level package, which pint imports): the 4-DOF static solve none, the modes scipy.linalg's
#: eigensolvers, the FRF's peaks a bounded scalar minimiser and the Hertz contact a root finder (scipy.optimize).
#: A command that comes to need more changes this table, with the reason.
ONE_DESIGN = {
    "static": ("paper", None),
    "modal": ("paper", "scipy.linalg"),
    "layer": ("paper", "scipy.linalg"),
    "frf": ("paper", "scipy.optimize"),
    "bearing": ("bearing_6312", "scipy.optimize"),
}
#: what no one-design analysis needs unless a plot is asked for: plotting, symbolic algebra, labelled arrays,
#: the cluster (which pint would import for its dask interop, see rbh.units), sensitivity indices, UFF files
NOT_FOR_ONE_DESIGN = ("matplotlib", "sympy", "xarray", "dask", "distributed", "SALib", "pandas", "pyuff")
#: scipy's sub-packages, as far as a one-design command could reach them
SCIPY_PACKAGES = (
    "scipy.linalg",
    "scipy.optimize",
    "scipy.special",
    "scipy.sparse",
    "scipy.integrate",
    "scipy.interpolate",
    "scipy.signal",
    "scipy.stats",
    "scipy.fft",
    "scipy.spatial",
)


@functools.lru_cache
def _scipy_packages(package: str | None) -> frozenset[str]:
    """The scipy sub-packages a fresh ``import PACKAGE`` loads (scipy.optimize brings scipy.linalg, .special ...)."""
    if package is None:
        return frozenset()
    code = f"import json, sys, {package}\nprint(json.dumps([m for m in {SCIPY_PACKAGES!r} if m in sys.modules]))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    return frozenset(json.loads(out.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize("command", sorted(ONE_DESIGN))
def test_a_one_design_command_imports_only_its_numerics(command):
    config, needed = ONE_DESIGN[command]
    modules, run = _imported(command, config, "--json")
    scipy_packages = _scipy_packages(needed)
    assert run.returncode == 0, run.stderr[-2000:]
    json.loads(run.stdout)  # it did its work
    tops = {m.split(".")[0] for m in modules}
    assert sorted(tops & set(NOT_FOR_ONE_DESIGN)) == []
    assert {"numpy", "pint"} <= tops  # the units were read (pint's registry), the analysis ran
    assert {m for m in SCIPY_PACKAGES if m in modules} == scipy_packages
    assert {m for m in modules if m.startswith("rbh.commands.")} == {"rbh.commands.common", f"rbh.commands.{command}"}


def test_a_plot_asked_for_imports_matplotlib(tmp_path):
    # the check above can fail: with --plot the same command imports matplotlib (and only then)
    modules, run = _imported("modal", "paper", "--plot", str(tmp_path / "modes.png"))
    assert run.returncode == 0, run.stderr[-2000:]
    assert "matplotlib" in {m.split(".")[0] for m in modules}
    assert (tmp_path / "modes.png").stat().st_size > 0


# --- the optional compiled kernels (rbh.analysis.compiled): numba only where the work pays for its import ---


@pytest.mark.parametrize("argv", [["-c", "import rbh"], ["--help"], ["frf", "paper", "--json"]])
def test_numba_stays_out_of_start_up_and_a_one_design_command(argv, monkeypatch):
    monkeypatch.delenv("RBH_COMPILED", raising=False)  # the automatic choice, as a user gets it
    modules, run = _imported(*argv)
    assert run.returncode == 0, run.stderr[-2000:]
    assert not any(m.split(".")[0] in ("numba", "llvmlite") for m in modules)
    if argv[0] == "frf":
        # the check can fail: the FRF went through the module that would have loaded numba
        assert "rbh.analysis.compiled" in modules
