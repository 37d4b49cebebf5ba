"""``rbh static CONFIG [--json]``: equilibrium under the static load Q."""

from __future__ import annotations

from .common import add_config_arguments, add_output_arguments, finish, machine_from_args, output_paths


def add_parser(sub):
    p = sub.add_parser(
        "static",
        help="static equilibrium under the load Q",
        description="Static displacements under Q, layer deflection, strain and stress.",
    )
    add_config_arguments(p)
    add_output_arguments(p, "one JSON object on stdout", "write the displacements as CSV")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..analysis.static import static

    paths = output_paths(args)
    return finish(static(machine_from_args(args).system()), args, paths)
