"""``rbh equations CONFIG [--latex | --markdown | --text] [--numeric] [--full] [--out FILE]``: the equations of motion.

Derives T (eq. 2), Pi (eq. 3), R (eq. 4) and Lagrange's equations (eq. 5)
of the configured model with sympy (:mod:`rbh.lagrange`) and prints them,
with the matrices M, C, K and the force vector F; ``--numeric`` substitutes
the configuration's numbers.
"""

from __future__ import annotations

import math
from pathlib import Path

from ..errors import InputError
from ..units import parse_quantity
from .common import add_config_arguments, add_deprecated_option, check_output_path, emit, machine_from_args


def add_parser(sub):
    p = sub.add_parser(
        "equations",
        help="equations of motion derived from the Lagrangian (eqs. 2-5)",
        description="Kinetic energy T, potential energy Pi, Rayleigh function R and Lagrange's "
        "equations of the configured model, derived symbolically; the matrices "
        "M, C, K and the force vector F.",
    )
    add_config_arguments(p)
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument(
        "--text",
        dest="format",
        action="store_const",
        const="text",
        help="plain text, derivatives as x_i' and x_i'' (default)",
    )
    fmt.add_argument(
        "--latex", dest="format", action="store_const", const="latex", help="a LaTeX fragment (align* environments)"
    )
    fmt.add_argument(
        "--markdown", dest="format", action="store_const", const="markdown", help="Markdown with $$ display maths"
    )
    p.add_argument("--numeric", action="store_true", help="substitute the configuration's numbers")
    p.add_argument(
        "--full",
        action="store_true",
        help="general 2x2 link matrices (every entry its own symbol, k_xy != k_yx) instead of "
        "dropping entries that are zero in the configuration",
    )
    p.add_argument(
        "--frequency",
        metavar="F",
        help="with --numeric: frequency (Hz, or with units) at which frequency-dependent coefficients are evaluated",
    )
    # --output names a DOF in rbh frf / fit / modal-fit; the file is --out, as in every other command
    add_deprecated_option(p, "--output", "--out", dest="out")
    p.add_argument("--out", metavar="FILE", help="write to FILE (.txt, .md or .tex) instead of stdout")
    p.set_defaults(func=run, format="text")


def run(args) -> int:
    from ..lagrange import derive_machine  # sympy is imported only by this command
    from ..results import atomic_write

    out_path = check_output_path(args.out, "--out", (".txt", ".md", ".tex"))
    if out_path is not None and Path(args.config).exists() and out_path.resolve() == Path(args.config).resolve():
        raise InputError("--out", args.out, "a file other than the configuration it reads")
    if args.frequency is not None and not args.numeric:
        raise InputError("--frequency", args.frequency, "to be used with --numeric")
    machine = machine_from_args(args)
    eq = derive_machine(machine, structure="full" if args.full else "auto")
    if args.numeric:
        omega = None
        if args.frequency is None and not machine.system().is_constant:
            raise InputError(
                "--frequency", None, "a frequency (e.g. --frequency 68Hz): the model's coefficients depend on frequency"
            )
        if args.frequency is not None:
            f = parse_quantity(args.frequency, "--frequency", "frequency", nonnegative=True)
            from ..checks import check_frequency

            check_frequency(f, machine.system(), "--frequency")
            omega = 2 * math.pi * f
        eq = eq.substitute(eq.values(machine.system(), omega, load=machine.load))
    text = {"text": eq.to_text, "latex": eq.to_latex, "markdown": eq.to_markdown}[args.format]()
    if out_path is not None:
        atomic_write(out_path, text)
    else:
        emit(text)
    return 0
