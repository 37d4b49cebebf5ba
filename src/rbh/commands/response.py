"""``rbh response CONFIG``: steady-state response to the config's [[forcing]] harmonic forces."""

from __future__ import annotations

from .common import (
    add_config_arguments,
    add_frequency_arguments,
    add_output_arguments,
    finish,
    frequencies_from_args,
    machine_from_args,
    output_paths,
)


def add_parser(sub):
    p = sub.add_parser(
        "response",
        help="steady-state response to the [[forcing]] harmonic forces",
        description="Displacement amplitudes of every DOF under the harmonic forces of the "
        "config ([[forcing]] dof, amplitude, phase) over a frequency grid.",
    )
    add_config_arguments(p)
    add_frequency_arguments(p)
    add_output_arguments(p, "one JSON object on stdout", "write amplitudes and phases as CSV", "plot the amplitudes")
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np

    from ..analysis.frf import harmonic_response

    paths = output_paths(args)
    machine = machine_from_args(args)
    f_hz = frequencies_from_args(args, machine.frf)
    forces: dict = {}
    for h in machine.forcing:
        forces[h.dof] = forces.get(h.dof, 0) + h.amplitude * np.exp(1j * h.phase)
    return finish(harmonic_response(machine.system(), forces, f_hz), args, paths)
