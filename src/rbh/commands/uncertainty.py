"""``rbh uncertainty CONFIG [--samples N] [--sampling mc|lhs|sobol]``: quantiles, failure probabilities, Sobol indices."""

from __future__ import annotations

from ..errors import InputError
from .common import add_config_arguments, add_deprecated_option, check_output_path, emit


def add_parser(sub):
    p = sub.add_parser(
        "uncertainty",
        help="propagate [uncertainty] distributions: quantiles, P(fail), Sobol indices",
        description="Sample the distributions of the [uncertainty] section (Monte Carlo, Latin "
        "hypercube or Sobol points), evaluate every variant with the batched sweep, and "
        "report mean, std and 5/50/95 %% quantiles, the probability that each constraint "
        "fails, and Sobol first-order/total indices (SALib).",
    )
    add_config_arguments(p)
    p.add_argument("--samples", type=int, help="number of samples (default: [uncertainty] samples)")
    # --method is the integrator of `transient`: the sampling has its own name
    add_deprecated_option(p, "--method", "--sampling", dest="sampling", choices=("mc", "lhs", "sobol"))
    p.add_argument(
        "--sampling",
        choices=("mc", "lhs", "sobol"),
        help="sampling method: Monte Carlo, Latin hypercube or Sobol points (default: [uncertainty] method)",
    )
    p.add_argument(
        "--seed", type=int, help="random seed (default: [uncertainty] seed); the same seed gives the same numbers"
    )
    p.add_argument(
        "--sobol-base",
        type=int,
        metavar="N",
        help="Saltelli base sample of the Sobol indices, N (d + 2) runs; 0 for none "
        "(default: [uncertainty] sobol_base)",
    )
    grp = p.add_mutually_exclusive_group()
    grp.add_argument("--workers", type=int, metavar="N", help="run on a local dask cluster of N processes")
    grp.add_argument("--scheduler", metavar="ADDRESS", help="run on a dask cluster, e.g. tcp://host:8786")
    grp.add_argument(
        "--scheduler-file",
        metavar="FILE",
        help="run on the dask cluster whose scheduler wrote FILE (dask scheduler --scheduler-file FILE)",
    )
    p.add_argument(
        "--json", action="store_true", help="one JSON object on stdout (quantities, sobol, failure_probability)"
    )
    p.add_argument("--plot", metavar="FILE.png", help="histograms and a Sobol bar chart")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..config import parse_override
    from ..results import atomic_write, figure_png
    from ..study.cluster import client_for
    from ..study.uncertainty import propagate

    plot_path = check_output_path(args.plot, "--plot", (".png",))
    if args.samples is not None and args.samples < 2:
        raise InputError("--samples", args.samples, "an integer >= 2")
    if args.seed is not None and args.seed < 0:
        raise InputError("--seed", args.seed, "an integer >= 0")
    overrides = [parse_override(text) for text in args.overrides]
    with client_for(args.workers, args.scheduler, scheduler_file=args.scheduler_file) as client:
        result = propagate(
            args.config, args.samples, args.sampling, args.seed, args.sobol_base, overrides=overrides, client=client
        )
    text = result.to_json() if args.json else result.summary()
    if plot_path:
        atomic_write(plot_path, figure_png(result.plot()))
    emit(text)
    return 0
