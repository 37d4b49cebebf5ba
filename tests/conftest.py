"""Shared fixtures: run the CLI as a user would, on the same rbh as the tests import."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import rbh

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

#: most workers a default parallel run starts (each holds numpy, scipy, matplotlib and a model: ~350 MB)
MAX_DEFAULT_WORKERS = 8


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config):
    """Run the suite on every core by default (pytest-xdist), the longest tests first.

    ``python -m pytest`` alone becomes ``-n <cores> --dist loadgroup``: each test is
    its own unit of work, except the tests marked ``xdist_group`` that share an
    expensive module fixture, which run on one worker; units are handed out in
    collection order, which :func:`pytest_collection_modifyitems` makes longest
    first, so that no long test starts last.  It stays one process when the
    user chose (``-n``, ``--dist``, ``-p no:xdist``), when xdist cannot
    distribute (``--pdb``, ``-s``, ``--sw``, ``--collect-only``), for a single
    test file and on a single core.  Runs before xdist's own hook, which turns ``numprocesses``
    into workers.
    """
    if hasattr(config, "workerinput"):
        # a worker parses the command line again (no --dist on it): tell it to send the xdist_group names
        if config.workerinput.get("rbh_loadgroup"):
            config.option.loadgroup = True
        return
    if not config.pluginmanager.hasplugin("xdist"):
        return
    o = config.option
    if o.numprocesses is not None or o.dist != "no" or getattr(o, "tx", None):
        return
    if o.usepdb or o.collectonly or o.capture == "no" or getattr(o, "stepwise", False):
        return
    files = {Path(str(a).split("::")[0]) for a in config.args}
    if len(files) == 1 and next(iter(files)).is_file():  # one test file: starting workers costs more than it saves
        return
    workers = config.hook.pytest_xdist_auto_num_workers(config=config)
    if not os.environ.get("PYTEST_XDIST_AUTO_NUM_WORKERS"):
        workers = min(workers, MAX_DEFAULT_WORKERS)
    if workers >= 2:
        o.numprocesses, o.dist = workers, "loadgroup"


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    """xdist (controller): what a worker must know of the distribution chosen above."""
    node.workerinput["rbh_loadgroup"] = node.config.getoption("dist") == "loadgroup"


#: pytest cache key of the seconds each test took in the last runs (read to order the next parallel run)
DURATIONS_KEY = "rbh/durations"
_durations: dict = {}


def pytest_collection_modifyitems(config, items):
    """In a parallel run, the longest tests first (a stable sort: ties keep the file order).

    "Longest" is what the last runs measured (the pytest cache), else the
    ``slow`` marker (a fresh checkout).  Every xdist worker collects and
    reorders alike: they read the same cache, written only by the controller
    at the end of a run (the controller checks that the collections agree).
    A serial run keeps the file order, in which a module's fixtures are set
    up once.
    """
    if not hasattr(config, "workerinput"):
        return
    known = config.cache.get(DURATIONS_KEY, {}) if getattr(config, "cache", None) else {}

    def cost(item):
        slow = item.get_closest_marker("slow") is not None
        return (-known.get(item.nodeid, 60.0 if slow else 0.0), not slow)

    items.sort(key=cost)


def pytest_runtest_logreport(report):
    """Setup + call + teardown of each test (written by the controller, or by a serial run)."""
    nodeid = report.nodeid
    if nodeid.rfind("@") > nodeid.rfind("]"):  # loadgroup's "@group" suffix
        nodeid = nodeid.rsplit("@", 1)[0]
    _durations[nodeid] = _durations.get(nodeid, 0.0) + report.duration


def pytest_sessionfinish(session):
    config = session.config
    if hasattr(config, "workerinput") or not getattr(config, "cache", None) or not _durations:
        return
    known = config.cache.get(DURATIONS_KEY, {})
    known.update({k: round(v, 2) for k, v in _durations.items()})
    config.cache.set(DURATIONS_KEY, known)


@pytest.fixture
def run_cli(tmp_path):
    """Run ``rbh ARGS...`` in a subprocess (cwd = tmp_path); returns CompletedProcess."""

    def run(*args, cwd=None, timeout=300):
        env = dict(os.environ)
        env["PYTHONPATH"] = str(Path(rbh.__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
        env["MPLBACKEND"] = "Agg"
        return subprocess.run(
            [sys.executable, "-m", "rbh", *map(str, args)],
            capture_output=True,
            text=True,
            cwd=cwd or tmp_path,
            env=env,
            timeout=timeout,
        )

    return run


@pytest.fixture
def cli(tmp_path, capsys, monkeypatch):
    """Run ``rbh ARGS...`` in this process (cwd = tmp_path); returns a CompletedProcess.

    For everything but exit codes of the interpreter itself, signals and
    tracebacks printed by Python (tested with :func:`run_cli`): an interpreter
    start costs about a second on a loaded machine.
    """
    import warnings

    from rbh.cli import main

    monkeypatch.setattr(warnings, "showwarning", warnings.showwarning)  # main() replaces it
    monkeypatch.chdir(tmp_path)

    def run(*args, cwd=None):
        if cwd is not None:
            monkeypatch.chdir(cwd)
        capsys.readouterr()
        argv = [str(a) for a in args]
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse: --help, --version, usage errors
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        out = capsys.readouterr()
        return subprocess.CompletedProcess(["rbh", *argv], code, out.out, out.err)

    return run


@pytest.fixture
def paper_toml() -> Path:
    return EXAMPLES / "paper.toml"
