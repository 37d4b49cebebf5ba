"""Pieces shared by the sub-commands: the config argument, --set, output files."""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

from ..errors import InputError

__all__ = [
    "add_config_arguments",
    "add_deprecated_option",
    "add_frequency_arguments",
    "add_output_arguments",
    "check_output_path",
    "deprecated",
    "emit",
    "frequencies_from_args",
    "finish",
    "machine_from_args",
    "output_dir",
    "option_text",
    "output_paths",
    "parse_margin",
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


def check_output_path(
    value: str | None, option: str, suffixes: tuple[str, ...] = (), kind: str = "file"
) -> Path | None:
    """Validate an output option before any work is done (no partial output, no late error).

    The one check of every command's output options (``--csv``, ``--plot``, ``--out``, ``--save`` ...):
    the name's suffix, then the location (:func:`rbh.outputs.check_writable`: the directory exists or
    can be made, and takes new files; ``kind`` ``"file"``, ``"dir"`` or ``"replaced-dir"``).  A write
    that still fails later is reported under ``option`` and ``value`` as well, never under a temporary's name.

    Raises
    ------
    InputError
        ``--csv: got '/proc/x.csv', expected a writable location (<reason>)``, or the suffixes expected.
    """
    from ..outputs import check_writable

    if value is None:
        return None
    path = Path(value)
    if suffixes and path.suffix.lower() not in suffixes:
        raise InputError(option, value, "a file name ending in " + " or ".join(suffixes))
    return check_writable(path, option, value, kind)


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


#: a library parameter named, in backquotes, in an error's text: `force`, `clip_run`, `params[k_pu]`
_PARAMETER = re.compile(r"`([A-Za-z_]\w*)((?:\[[^\]`]*\])?)`")

#: library parameter names whose option is spelt differently (the rest map by argparse's dest)
PARAMETER_OPTIONS = {
    "reference_frequency_hz": "--frequency",
    "speed_hz": "--speed",
    "mapping": "--map",
    "override": "--set",
    "overrides": "--set",
    "forcing_frequency_hz": "--forcing-frequency",
}


def _spellings(parser: argparse.ArgumentParser | None) -> dict[str, str]:
    """A parser's options by destination, each its longest current spelling (never a former one)."""
    options = {}
    for a in parser._actions if parser is not None else ():
        if a.option_strings and a.help != argparse.SUPPRESS:
            options[a.dest] = max(a.option_strings, key=len)
    return options


def _spell(name: str, index: str, options: dict[str, str]) -> str | None:
    option = options.get(name)
    if option is None and PARAMETER_OPTIONS.get(name) in set(options.values()):
        option = PARAMETER_OPTIONS[name]
    if option is None:
        return None
    return option + (f" {index[1:-1]}" if index else "")


def option_field(field: str, parser: argparse.ArgumentParser | None) -> str:
    """The command-line spelling of an error's field: the library's parameter name -> the command's option.

    ``weight`` -> ``--weight``, ``params[k_pu]`` -> ``--params k_pu``; a
    configuration key (``support.thickness``) or a name the command has no
    option for is left as it is.
    """
    m = re.fullmatch(r"([A-Za-z_]\w*)((?:\[[^\]]*\])?)", field)
    if parser is None or m is None:
        return field
    return _spell(m.group(1), m.group(2), _spellings(parser)) or field


def option_text(text: str, parser: argparse.ArgumentParser | None) -> str:
    """``text`` with the library parameters it names in backquotes spelt as the command's options.

    The library's messages name its parameters (``"... with `force` ..."``, see
    :mod:`rbh.errors`); a parameter the command has an option for becomes that
    option (``--force``; ``params[k_pu]`` -> ``--params k_pu``), any other loses
    its quotes.  A former spelling of an option is never the one printed.
    :func:`rbh.cli.main` applies it, with :func:`option_field`, to every
    :class:`~rbh.errors.InputError` a command raises.
    """
    options = _spellings(parser)
    return _PARAMETER.sub(lambda m: _spell(m.group(1), m.group(2), options) or m.group(1) + m.group(2), text)


class _DeprecatedOption(argparse.Action):
    """A former spelling of an option: does what the new spelling does and says so in one line on stderr."""

    def __init__(self, option_strings, dest, new: str, **kwargs):
        self.new = new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, self.const if self.nargs == 0 else values)
        deprecated(
            f"{parser.prog}: {option_string} is deprecated and will be removed in the next release; use {self.new}"
        )


def deprecated(text: str) -> None:
    """Say, in one line on stderr, that a spelling still works but will not in the next release.

    A command-line matter (the library's names do not change), so it is
    written directly rather than as a Python warning: it is shown once, also
    while the arguments are parsed, and never turns into an error.
    """
    sys.stderr.write(f"rbh: warning: {text}\n")


def add_deprecated_option(
    p: argparse.ArgumentParser, old: str, new: str, dest: str, flag: bool = False, **kwargs
) -> None:
    """Accept ``old``, the former spelling of the option ``new`` (stored in ``dest``), for one more release.

    The old spelling works as before (same value, same exit code) and prints
    ``rbh: warning: rbh CMD: OLD is deprecated ...; use NEW`` on stderr; it is
    left out of ``--help``.  ``flag``: an option without a value (``store_true``).  Add it before
    ``new``, so that an error about ``dest`` is reported under the new spelling
    (:func:`rbh.cli.option_field` takes the last option of a destination).  Other keywords
    (``choices``) are argparse's.
    """
    p.add_argument(
        old,
        dest=dest,
        action=_DeprecatedOption,
        new=new,
        nargs=0 if flag else None,
        const=True if flag else None,
        default=argparse.SUPPRESS,
        help=argparse.SUPPRESS,
        **kwargs,
    )


def parse_margin(text: str, option: str = "--margin", bare_percent: bool = False) -> float:
    """A required separation margin |f_n - f| / f (f: the excitation) as a fraction: ``0.15`` or ``"15 %"``.

    ``bare_percent``: a bare number is a percentage, the former meaning of
    ``rbh speed --margin 15``, kept for one release with a deprecation line.
    """
    from ..units import parse_quantity

    expected = "a margin from 0 to 1 (e.g. 0.15) or a percentage below 100 (e.g. '15 %')"
    try:
        bare = float(text)
    except (TypeError, ValueError):
        bare = None
    if bare is not None and bare_percent:
        deprecated(
            f"{option} {text}: a bare number is read as a percentage ({bare:g} %), as before; write "
            f"'{bare:g} %' or {bare / 100:g}: from the next release a bare number is a fraction, as everywhere else"
        )
        margin = bare / 100
    else:
        try:
            margin = parse_quantity(text, option, "dimensionless")
        except InputError:
            raise InputError(option, text, expected) from None
    if not 0 <= margin < 1:
        raise InputError(option, text, expected)
    return margin
