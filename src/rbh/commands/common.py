"""Pieces shared by the sub-commands: the config argument, --set, output files."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..errors import InputError

__all__ = [
    "add_config_arguments",
    "add_frequency_arguments",
    "add_output_arguments",
    "check_output_path",
    "emit",
    "frequencies_from_args",
    "finish",
    "machine_from_args",
    "output_dir",
    "output_paths",
]


def add_config_arguments(p: argparse.ArgumentParser) -> None:
    """The CONFIG positional and the repeatable --set KEY=VALUE override."""
    p.add_argument(
        "config", metavar="CONFIG", help="TOML file describing the machine, or a built-in example name (paper)"
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help='override a config entry, e.g. --set support.thickness="3 mm" (repeatable)',
    )


def machine_from_args(args):
    from ..config import load_machine, parse_override  # numpy and the unit registry: not for --help

    overrides = [parse_override(text) for text in args.overrides]
    return load_machine(args.config, overrides)


def show_notes() -> None:
    """Print, once per run, which bare numbers were read as SI (``support.thickness = 4 → 4 m``).

    Called by :func:`rbh.cli.main` when a command succeeds: bad input stays one line.
    """
    from ..plausibility import bare_si_notes

    text = bare_si_notes()
    if text:
        sys.stderr.write(f"rbh: note: {text}\n")


def check_output_path(value: str | None, option: str, suffixes: tuple[str, ...]) -> Path | None:
    """Validate an output file option before any work is done (no partial output on error)."""
    if value is None:
        return None
    path = Path(value)
    if suffixes and path.suffix.lower() not in suffixes:
        raise InputError(option, value, "a file name ending in " + " or ".join(suffixes))
    parent = path.parent if str(path.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise InputError(option, value, f"a path in a directory ({parent} is not a directory)")
    if path.is_dir():
        raise InputError(option, value, "a file name, not a directory")
    existing = next((p for p in [parent, *parent.parents] if p.exists()), Path("."))
    if not os.access(existing, os.W_OK):
        raise InputError(option, value, f"a file in a writable directory ({existing} is not writable)")
    return path


def output_dir(value: str | os.PathLike, option: str = "--out") -> Path:
    """An output directory for this command: created if missing, locked against a concurrent rbh run.

    Files written into it appear together when the command succeeds (the command line runs every
    command in one :func:`rbh.outputs.transaction`); on failure nothing appears and the directory is
    removed again if this command made it.
    """
    from ..outputs import lock_dir, make_dir

    path = Path(value)
    if path.exists() and not path.is_dir():
        raise InputError(option, str(value), "a directory (a file of that name exists)")
    make_dir(path, option)
    lock_dir(path, option)
    return path


def add_output_arguments(
    p: argparse.ArgumentParser, json_help: str, csv_help: str | None = None, plot_help: str | None = None
) -> None:
    """The usual --json, --csv FILE and --plot FILE.png options (omit a help text to leave one out)."""
    p.add_argument("--json", action="store_true", help=json_help)
    if csv_help:
        p.add_argument("--csv", metavar="FILE", help=csv_help)
    if plot_help:
        p.add_argument("--plot", metavar="FILE.png", help=plot_help)


def output_paths(args) -> tuple[Path | None, Path | None]:
    """Validated --csv and --plot paths (before any work is done)."""
    return (
        check_output_path(getattr(args, "csv", None), "--csv", (".csv",)),
        check_output_path(getattr(args, "plot", None), "--plot", (".png",)),
    )


def finish(result, args, paths) -> int:
    """Write the result's CSV and plot if asked, print JSON or the summary; exit code 0.

    Everything is rendered in memory first, so that a failure in any part
    (e.g. a value JSON cannot hold) writes no file at all.
    """
    from ..results import atomic_write, figure_png

    csv_path, plot_path = paths
    text = result.to_json() if args.json else result.summary()
    csv_text = result.to_csv() if csv_path else None
    png = figure_png(result.plot()) if plot_path else None
    if csv_path:
        atomic_write(csv_path, csv_text)
    if plot_path:
        atomic_write(plot_path, png)
    emit(text)
    return 0


def add_frequency_arguments(p: argparse.ArgumentParser, what: str = "[frf]") -> None:
    p.add_argument("--fmin", help=f"lowest frequency, Hz or with units (default: {what} fmin)")
    p.add_argument("--fmax", help=f"highest frequency, Hz (default: {what} fmax)")
    p.add_argument("--df", help=f"frequency step, Hz (default: {what} df)")


def frequencies_from_args(args, settings):
    """The frequency grid (Hz) from --fmin/--fmax/--df, defaulting to ``settings`` (an FrfSettings)."""
    from ..analysis.frf import frequency_grid
    from ..units import parse_quantity

    fmin = settings.fmin if args.fmin is None else parse_quantity(args.fmin, "--fmin", "frequency")
    fmax = settings.fmax if args.fmax is None else parse_quantity(args.fmax, "--fmax", "frequency")
    df = settings.df if args.df is None else parse_quantity(args.df, "--df", "frequency")
    return frequency_grid(fmin, fmax, df, field_prefix="--")


def emit(text: str) -> None:
    sys.stdout.write(text if text.endswith("\n") else text + "\n")
