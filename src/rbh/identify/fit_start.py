"""Starting values of a fit from the modes identified in the data (``fit_frfs(..., start_from="modes")``)."""

from __future__ import annotations

import warnings

import numpy as np

from ..analysis.modal import modal
from ..errors import NumericalWarning, user_stacklevel
from .fit_model import visible_modes

__all__ = ["DAMPING_PARAMS", "FREQ_EXPONENT", "start_from_modes"]

#: parameters that set damping (the others set natural frequencies)
DAMPING_PARAMS = ("eta", "c_pu", "c_b")
#: parameters that set natural frequencies, with the sign of their effect
FREQ_EXPONENT = {"k_pu": 1, "E": 1, "area": 1, "k_b": 1, "k_bx": 1, "k_by": 1, "thickness": -1, "m_i": -1, "m_o": -1}


def start_from_modes(param, names, x0, lower, upper, frfs, band):
    """Starting values whose model modes match the modes identified from the data, and what was done.

    The stiffness-like parameters (stiffnesses, layer geometry, masses) and
    the damping parameters are moved together to match the identified
    natural frequencies and damping ratios: one small least-squares problem
    in the log of the parameters, each identified mode paired with the
    nearest visible mode of the model, with a weak pull towards the
    configuration (1e-4 per unit log change) where modes are fewer than
    parameters.

    Returns
    -------
    x : ndarray
        The starting values (``x0`` when no mode was identified).
    note : str
        ``""`` when the start was moved, else why it stayed at the configuration.
    """
    from .modal_fit import modal_fit

    same = all(np.array_equal(f.f_hz, frfs[0].f_hz) for f in frfs)
    measured = modal_fit(frfs if same else frfs[:1], band).modes
    if not measured:
        note = (
            f"no mode identified by LSCF in {band[0]:g}-{band[1]:g} Hz: started from the configuration "
            "(try a band around the resonances, or rbh modal-fit to see the stabilisation diagram)"
        )
        warnings.warn(note, NumericalWarning, stacklevel=user_stacklevel())
        return x0, note
    target = {0: np.log([m.f_n_hz for m in measured]), 1: np.log([m.zeta for m in measured])}

    def modes_at(x):
        vis = visible_modes(modal(param.system(x)), frfs)
        if not vis:
            return None
        lf = np.log([m.f_n_hz for m in vis])
        lz = np.log([max(m.zeta, 1e-12) for m in vis])
        idx = [int(np.argmin(np.abs(lf - t))) for t in target[0]]
        return {0: lf[idx], 1: lz[idx]}

    group = [j for j, n in enumerate(names) if n in FREQ_EXPONENT or n in DAMPING_PARAMS]
    if not group:
        note = "none of the fitted parameters sets a natural frequency or damping: started from the configuration"
        warnings.warn(note, NumericalWarning, stacklevel=user_stacklevel())
        return x0, note
    x = x0.copy()
    lo, hi = np.log(lower[group] / x[group]), np.log(upper[group] / x[group])

    def residual(a):
        trial = x.copy()
        trial[group] = x[group] * np.exp(a)
        got = modes_at(trial)
        n = target[0].size
        miss = np.full(2 * n, 10.0) if got is None else np.concatenate([got[0] - target[0], got[1] - target[1]])
        return np.concatenate([miss, 1e-4 * a])

    # frequencies and damping ratios together: with non-proportional damping |lambda| depends on both
    from scipy.optimize import least_squares

    sol = least_squares(residual, np.zeros(len(group)), bounds=(lo, hi), diff_step=1e-4, max_nfev=100)
    x[group] = x[group] * np.exp(sol.x)
    return np.minimum(np.maximum(x, lower), upper), ""
