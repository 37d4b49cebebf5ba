"""Benchmark: model updating, FRF estimation and modal extraction on a simulated test.

In one run, on a simulated random test of the paper's machine with a
"true" layer and bearing different from the starting model (1 % noise):

* a 4-parameter fit (k_pu, eta, k_b, c_b) to 2 000 frequency points —
  target < 1 s — with rbh's ``fit_frfs`` (systems built from parameter
  values, vectorised D(omega)^-1, analytic Jacobian) against a naive fit
  that rebuilds the machine from the configuration (``Machine.derive``)
  and calls ``rbh.frf`` at every evaluation, with scipy's finite-difference
  Jacobian; both reach the same estimates;
* H1 and coherence of 2 channels x 300 s at 1024 Hz against
  scipy.signal.csd / welch / coherence;
* LSCF + LSFD modal extraction (orders 2-40) on the estimated FRFs.

    python bench/fit.py
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("RBH_PROGRESS", "0")

import numpy as np  # noqa: E402
import scipy.signal  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

import rbh  # noqa: E402
from rbh.identify.estimate import estimate_frf  # noqa: E402
from rbh.identify.fit import fit_frfs  # noqa: E402
from rbh.identify.modal_fit import modal_fit  # noqa: E402
from rbh.testrig import simulate_test  # noqa: E402
from timing import best_of  # noqa: E402

TRUE = [("support.area", "6e-3 m^2"), ("support.eta", 0.15), ("bearing.c", "6000 N*s/m"), ("bearing.k", "1.2e8 N/m")]
NAMES = ["k_pu", "eta", "k_b", "c_b"]


def naive_fit(start, frf):
    """Baseline: re-read the configuration and call rbh.frf per evaluation; finite-difference Jacobian."""
    w = 1.0 / (np.abs(frf.H) * frf.relative_sigma())
    p0 = np.array([start.support.k, start.support.eta, 1.0833e8, 4926.0])
    t, G = start.support.thickness, start.support.G

    def residual(u):
        k_pu, eta, k_b, c_b = np.exp(u)
        m = start.derive({"support.area": k_pu * t / G, "support.eta": eta, "bearing.k": k_b, "bearing.c": c_b})
        h = rbh.frf(m.system(), "y_i", "y_o", frf.f_hz)["y_o", "y_i"]
        r = w * (h - frf.H)
        return np.concatenate([r.real, r.imag])

    sol = least_squares(residual, np.log(p0), method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12)
    return np.exp(sol.x), sol.nfev


def main():
    print(f"paper machine, 'true' layer and bearing differ from the start; 1 % noise; numpy {np.__version__}")
    start = rbh.load_machine("paper")
    true = rbh.load_machine("paper", TRUE)
    test = simulate_test(true, measured=["y_o", "y_i"], excitation="random", duration=300, seed=1)
    chans = {f"a_{d}": a for d, a in test.accelerations.items()}

    # --- FRF estimation vs scipy.signal ---------------------------------------------------------
    nper = 1024

    def ours():
        return estimate_frf(
            test.force, chans, test.fs, nperseg=nper, outputs={"a_y_o": "y_o", "a_y_i": "y_i"}, input_dof="y_i"
        )

    def scipy_way():
        out = []
        _, pff = scipy.signal.welch(test.force, test.fs, nperseg=nper)
        for a in chans.values():
            _, pfy = scipy.signal.csd(test.force, a, test.fs, nperseg=nper)
            _, coh = scipy.signal.coherence(test.force, a, test.fs, nperseg=nper)
            out.append((pfy / pff, coh))
        return out

    t_o, _, est = best_of(ours, 5)
    t_s, _, ref = best_of(scipy_way, 5)
    acc = estimate_frf(test.force, chans, test.fs, nperseg=nper, kind="accelerance").frfs
    d_h = max(float(np.max(np.abs(a.H - r[0][1:]) / np.abs(r[0][1:]))) for a, r in zip(acc, ref, strict=True))
    d_c = max(float(np.max(np.abs(a.coherence - r[1][1:]))) for a, r in zip(acc, ref, strict=True))
    print(f"H1 + coherence, 2 channels x {test.force.size} samples, {est.settings['n_averages']} averages:")
    print(f"  rbh estimate_frf          {t_o * 1e3:8.1f} ms   1.0x")
    print(
        f"  scipy csd/welch/coherence {t_s * 1e3:8.1f} ms   {t_s / t_o:.1f}x   "
        f"(max rel. difference in H {d_h:.1e}, in coherence {d_c:.1e})"
    )

    # --- the 4-parameter fit to 2000 points ---------------------------------------------------------
    est2 = estimate_frf(
        test.force, {"a_y_o": chans["a_y_o"]}, test.fs, df=0.2, outputs={"a_y_o": "y_o"}, input_dof="y_i"
    )
    frf = est2.frfs[0].band(0.1, 400.0)
    assert frf.f_hz.size == 2000, frf.f_hz.size
    t_f, t_fm, res = best_of(lambda: fit_frfs(start, frf, NAMES, measured_modes=False), 5)
    t_full, _, res_full = best_of(lambda: fit_frfs(start, frf, NAMES), 3)
    t_n, _, (p_naive, nfev_naive) = best_of(lambda: naive_fit(start, frf), 1)
    ours_p = np.array([p.value for p in res.params])
    truth = np.array([rbh.identify.parameters.Parameterisation(true, []).value(n) for n in NAMES])
    print(f"4-parameter fit ({', '.join(NAMES)}) to {frf.f_hz.size} points of y_o/y_i, 0.2-400 Hz (target < 1 s):")
    print(
        f"  rbh fit_frfs                  {t_f * 1e3:8.1f} ms (median {t_fm * 1e3:.1f})   1.0x   {res.nfev} evaluations"
    )
    print(f"  rbh fit_frfs + LSCF cross-check {t_full * 1e3:6.1f} ms")
    print(f"  naive (derive + rbh.frf, FD)  {t_n * 1e3:8.1f} ms   {t_n / t_f:.1f}x   {nfev_naive} evaluations")
    print(
        f"  max relative difference of the estimates: {np.max(np.abs(p_naive / ours_p - 1)):.1e}; "
        f"error vs truth: "
        + ", ".join(f"{n} {100 * (v / t - 1):+.3f} %" for n, v, t in zip(NAMES, ours_p, truth, strict=True))
    )

    # --- LSCF -----------------------------------------------------------------------------------------
    t_m, _, mf = best_of(lambda: modal_fit(est.frfs, (5, 400)), 5)
    exact = rbh.modal(true.system())
    print(
        f"LSCF + LSFD, 2 FRFs x {est.frfs[0].band(5, 400).f_hz.size} points, orders 2-40: {t_m * 1e3:.1f} ms; "
        + "; ".join(
            f"f_n {m.f_n_hz:.3f} Hz (exact {f:.3f}), zeta {m.zeta:.5f} (exact {z:.5f})"
            # LSCF may find fewer or more modes than the two visible ones: print the pairs there are
            for m, f, z in zip(mf.modes, exact.f_n_hz[[0, 2]], exact.zeta[[0, 2]], strict=False)
        )
    )


if __name__ == "__main__":
    main()
