"""Nonlinear bearing dynamics: Hertzian contacts with clearance, time integration, harmonic balance.

Modules, in the order the data flows:

``settings``          the ``[nonlinear]`` section (contact mode, excitation, contact constants)
``contact``           the Z rolling elements: force, tangent stiffness, exact cage average
``model``             the nonlinear system (4-DOF or extended): contact forces, static state, linearisation
``contact_laws``      the model's contact law as functions of the state and the phase (HBM, shooting)
``builder``           build_model(): the nonlinear model of a :class:`rbh.machine.Machine`
``hbm``               multi-harmonic balance with AFT (FFT) and analytic Jacobians
``continuation``      pseudo-arclength continuation in frequency through folds
``stability``         Floquet multipliers from a monodromy matrix on the HBM orbit, bifurcation flags
``integrator``        the shooting's DOP853 loop, restarted at contact changes
``shooting``          the monodromy on the true orbit (stability where contacts switch)
``convergence``       checks of a branch: convergence in H, AFT aliasing, extended-determinant signs
``response``          frequency_response(): all of the above, with the convergence check in H
``branch_switching``  the period-2T branches of period doublings, the branches crossing at branch points
``parameter_problem`` the HBM equations at a fixed frequency as functions of a model parameter
``parameter_branch``  labels, amplitudes and checks of a branch continued in a parameter
``parameter``         parameter_response(): continuation in a model parameter at a fixed frequency
``modes``             nonlinear modes (EPMC): backbone, amplitude-dependent frequency and damping
``transient``         time integration (run-up, steady state, orbit, spectrum)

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
from .builder import build_model
from .model import ContactLink, NonlinearModel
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
