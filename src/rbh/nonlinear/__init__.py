"""Nonlinear bearing dynamics: Hertzian contacts with clearance, time integration, harmonic balance.

Modules, in the order the data flows:

``settings``      the ``[nonlinear]`` section (contact mode, excitation, contact constants)
``contact``       the Z rolling elements: force, tangent stiffness, exact cage average
``model``         the nonlinear system built from a :class:`rbh.machine.Machine` (4-DOF or extended)
``hbm``           multi-harmonic balance with AFT (FFT) and analytic Jacobians
``continuation``  pseudo-arclength continuation in frequency through folds
``stability``     Floquet multipliers from a monodromy matrix on the HBM orbit, bifurcation flags
``response``      frequency_response(): all of the above, with the convergence check in H
``modes``         nonlinear modes (EPMC): backbone, amplitude-dependent frequency and damping
``transient``     time integration (run-up, steady state, orbit, spectrum)

Typical use::

    import rbh
    from rbh.nonlinear import build_model, frequency_response, simulate

    model = build_model(rbh.load_machine("examples/hbm_forced_clearance.toml"))
    curve = frequency_response(model, 20, 200, H=7)        # HBMResult
    run = simulate(model, 1.0, forcing_frequency_hz=61.4)  # TransientResult

See ``docs/nonlinear.md`` for the physics, the periodicity of each mode and
the validation.
"""

from .contact import HertzContact
from .hbm import HarmonicBalance
from .model import ContactLink, NonlinearModel, build_model
from .response import HBMResult, frequency_response, harmonic_balance_problem
from .settings import MODES, NonlinearSettings
from .transient import TransientResult, simulate

__all__ = [
    "ContactLink",
    "HBMResult",
    "HarmonicBalance",
    "HertzContact",
    "MODES",
    "NonlinearModel",
    "NonlinearSettings",
    "TransientResult",
    "build_model",
    "frequency_response",
    "harmonic_balance_problem",
    "simulate",
]
