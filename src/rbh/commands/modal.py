"""``rbh modal CONFIG [--json] [--plot FILE.png]``: natural frequencies, damping, mode shapes."""

from __future__ import annotations

from .common import add_config_arguments, add_output_arguments, finish, machine_from_args, output_paths


def add_parser(sub):
    p = sub.add_parser(
        "modal",
        help="natural frequencies, damping ratios and mode shapes",
        description="Damped (state-space) and undamped modes, sorted by frequency.",
    )
    add_config_arguments(p)
    add_output_arguments(
        p, "one JSON object on stdout (key 'modes')", "write the table of modes as CSV", "bar chart of the mode shapes"
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from ..analysis.modal import modal

    paths = output_paths(args)
    return finish(modal(machine_from_args(args).system()), args, paths)
