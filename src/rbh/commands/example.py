"""``rbh example NAME [--out FILE] [--force]`` and ``rbh example --list``: built-in examples to copy and edit.

The examples ship inside the package (``rbh/data/examples``), so a pip user
gets the same files as a clone's ``examples/`` without knowing where the
package was installed.
"""

from __future__ import annotations

import sys
import tomllib
from importlib import resources

from ..errors import MISSING, InputError
from .common import check_output_path, emit


def add_parser(sub):
    p = sub.add_parser(
        "example",
        help="write a built-in example config to edit (--list: what there is)",
        description="Copy a built-in example configuration into a file you can edit "
        "(default NAME.toml in the working directory; '--out -' prints it).",
    )
    p.add_argument("name", metavar="NAME", nargs="?", help="example name (see --list)")
    p.add_argument("--out", metavar="FILE", help="file to write (default NAME.toml; '-' for stdout)")
    p.add_argument("--force", action="store_true", help="replace an existing FILE")
    p.add_argument("--list", action="store_true", help="list the built-in examples, one line each")
    p.set_defaults(func=run)


def example_text(name: str) -> str:
    """The TOML text of built-in example ``name``."""
    from ..config import BUILTIN_EXAMPLES

    if name not in BUILTIN_EXAMPLES:
        raise InputError(
            "NAME",
            name,
            "a built-in example name, one of " + ", ".join(sorted(BUILTIN_EXAMPLES)) + " (rbh example --list)",
        )
    return resources.files("rbh.data").joinpath("examples", BUILTIN_EXAMPLES[name]).read_text(encoding="utf-8")


def example_lines() -> list[str]:
    """One line per built-in example: its name and its ``[model] name``."""
    from ..config import BUILTIN_EXAMPLES

    names = sorted(BUILTIN_EXAMPLES)
    width = max(map(len, names))
    lines = []
    for name in names:
        try:
            title = tomllib.loads(example_text(name)).get("model", {}).get("name", "")
        except tomllib.TOMLDecodeError as exc:  # a shipped file that does not parse is a packaging bug
            raise RuntimeError(f"built-in example {name!r} is not valid TOML: {exc}") from exc
        lines.append(f"{name:<{width}}  {title}")
    return lines


def run(args) -> int:
    from ..results import atomic_write

    if args.list:
        if args.name or args.out:
            raise InputError("--list", "with NAME/--out", "--list alone (it only lists)")
        emit("\n".join(example_lines()))
        return 0
    if not args.name:
        raise InputError("NAME", MISSING, "an example name (rbh example --list shows them)")
    text = example_text(args.name)
    if args.out == "-":
        sys.stdout.write(text)
        return 0
    target = args.out or f"{args.name}.toml"
    path = check_output_path(target, "--out", (".toml",))
    if path.exists() and not args.force:
        raise InputError("--out", target, "a file that does not exist yet (add --force to replace it)")
    atomic_write(path, text)
    sys.stderr.write(f"rbh: wrote {path} (built-in example {args.name!r}); edit it, then e.g. rbh modal {path}\n")
    return 0
