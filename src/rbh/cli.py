"""The ``rbh`` command line.

Bad input prints one line, ``rbh: error: <field>: got <value>, expected
<what>``, on stderr and exits with code 2, without a traceback and without
writing any output file.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import sys
import warnings
from collections.abc import Collection, Sequence

from . import __version__, interrupt
from .commands import COMMANDS, INDEX
from .errors import InputError

__all__ = ["console_main", "main"]

EXIT_INPUT = 2
EXIT_INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, as for any bad input
        sys.stderr.write(f"rbh: error: {message} (see 'rbh --help')\n")
        raise SystemExit(EXIT_INPUT)


def build_parser(commands: Collection[str] | None = None) -> argparse.ArgumentParser:
    """The parser of ``rbh``.

    Parameters
    ----------
    commands
        Names (or aliases) of the commands whose options the parser reads: their modules are imported and
        their ``add_parser`` run.  Every other command is only listed, with its one-line help from
        :data:`rbh.commands.INDEX`, so that ``rbh --help`` imports no command module (and no numpy).
        ``None``, the default, builds every command: the complete parser, for tests and documentation.
    """
    parser = _Parser(
        prog="rbh", description="Dynamics of rotor-bearing-housing assemblies on polyurethane support layers."
    )
    parser.add_argument("--version", action="version", version=f"rbh {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    wanted = None if commands is None else set(commands)
    for module in COMMANDS:
        entry = INDEX.get(module)
        if entry is None or wanted is None or wanted & {entry[0], *entry[1]}:
            add_command(sub, module)
        else:
            name, aliases, help_text = entry
            sub.add_parser(name, aliases=list(aliases), help=help_text)
    return parser


class _Declared:
    """Stands in for the sub-parsers action handed to a command module: notes what its ``add_parser`` declares."""

    def __init__(self, sub):
        self._sub = sub
        self.entries = []

    def add_parser(self, name, **kwargs):
        self.entries.append((name, tuple(kwargs.get("aliases", ())), kwargs.get("help")))
        return self._sub.add_parser(name, **kwargs)


def add_command(sub, module: str) -> tuple[str, tuple[str, ...], str | None]:
    """Import ``rbh.commands.<module>`` and add its command to ``sub`` (an ``add_subparsers`` action).

    Returns
    -------
    tuple
        ``(command, aliases, help)`` as the module declares them, the form of an :data:`rbh.commands.INDEX` entry.
    """
    declared = _Declared(sub)
    importlib.import_module(f"rbh.commands.{module}").add_parser(declared)
    if len(declared.entries) != 1:  # a programming error in the command module, not bad input
        raise RuntimeError(f"rbh.commands.{module}.add_parser added {len(declared.entries)} commands, expected 1")
    return declared.entries[0]


def requested_command(argv: Sequence[str]) -> tuple[str, ...]:
    """The command named in ``argv`` (as a 0- or 1-tuple), found before parsing so that only its module is imported.

    It is the first argument that is not an option: ``rbh``'s own options (``--help``, ``--version``) take no
    value.  A name that is no command is returned as well; the parser then rejects it in one line.
    """
    for i, arg in enumerate(argv):
        if arg == "--":
            return tuple(argv[i + 1 : i + 2])
        if not arg.startswith("-"):
            return (arg,)
    return ()


def option_field(field: str, parser: argparse.ArgumentParser | None) -> str:
    """The command-line spelling of an error's field (:func:`rbh.commands.common.option_field`)."""
    from .commands.common import option_field  # a command module: not imported for rbh --help

    return option_field(field, parser)


def _command_parser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser | None:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices.get(command)
    return None


def _format_warning(message, category, filename, lineno, line=None) -> str:
    return f"rbh: warning: {message}\n"


def _show_warning(message, category, filename, lineno, file=None, line=None):
    sys.stderr.write(_format_warning(message, category, filename, lineno, line))


@contextlib.contextmanager
def cli_warnings():
    """rbh's one-line warnings for the duration of a command; the process's own hooks are restored after."""
    saved_format = warnings.formatwarning
    with warnings.catch_warnings():  # restores showwarning and the filters on exit
        warnings.showwarning = _show_warning
        warnings.formatwarning = _format_warning
        try:
            yield
        finally:
            warnings.formatwarning = saved_format


def main(argv=None) -> int:
    """Entry point of ``rbh``; returns the exit code.

    Ctrl-C or SIGTERM at any moment, also while the sub-commands are being
    imported, prints one line and returns 130, leaving no partial output.
    """
    previous = interrupt.install()
    try:
        code = _main(argv)
        interrupt.check()  # a library that swallowed the KeyboardInterrupt does not make it a success
        return code
    except KeyboardInterrupt:
        sys.stderr.write("rbh: interrupted\n")
        return EXIT_INTERRUPTED
    finally:
        interrupt.restore(previous)


def console_main() -> None:
    """The ``rbh`` executable (and ``python -m rbh``): :func:`main`, then exit with its code.

    After an interrupt the process ends at once, once its streams are flushed: the outputs are already
    cleaned up, and an interpreter shutdown that a late signal can still disturb (seen as a death by
    SIGINT instead of exit code 130) has nothing left to do.
    """
    code = main()
    if code == EXIT_INTERRUPTED:
        import os

        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:  # a closed pipe: nothing more to say
                pass
        os._exit(EXIT_INTERRUPTED)
    sys.exit(code)


def _main(argv) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(requested_command(argv))
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_INPUT
    with cli_warnings():
        return _run(args, _command_parser(parser, args.command))


def _run(args, command_parser) -> int:
    from .outputs import transaction
    from .plausibility import forget_bare_numbers

    forget_bare_numbers()  # the notes of one command run are about that run's input only
    try:
        with transaction():  # every output file appears at the end, or none does
            code = int(args.func(args) or 0)
        from .commands.common import show_notes

        show_notes()  # after the output, so that an error stays one line
        return code
    except InputError as exc:
        from .commands.common import option_text

        # the library names its parameters; the user typed options
        field = option_field(exc.field, command_parser)
        expected = option_text(str(exc.expected), command_parser) if "`" in str(exc.expected) else exc.expected
        if field != exc.field or expected != exc.expected:
            exc = InputError(field, exc.value, expected)
        sys.stderr.write(f"rbh: error: {exc}\n")
        return EXIT_INPUT
    except OSError as exc:  # a file rbh was asked to read or write: the user's input, not a crash
        sys.stderr.write(f"rbh: error: {exc}\n")
        return EXIT_INPUT
    except MemoryError:
        sys.stderr.write(
            "rbh: error: out of memory: the problem asked for is too large for this machine "
            "(use fewer points, samples or harmonics)\n"
        )
        return EXIT_INPUT
    except RecursionError:
        sys.stderr.write("rbh: error: an input nested too deeply to be read\n")
        return EXIT_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
