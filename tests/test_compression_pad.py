"""Bonded compression pads: thin-layer pressure solutions against numerical solutions and limits."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.sparse as sps
import scipy.sparse.linalg as spla
from scipy.integrate import solve_bvp, trapezoid

from rbh.errors import InputError, RbhWarning
from rbh.materials import ConstantMaterial
from rbh.support.compression_pad import (
    CompressionPad,
    gent_lindley_modulus,
    pressure_disc,
    pressure_rectangle,
    shape_factor,
    thin_layer_modulus,
)

G = 1e6


def _fd_mean_pressure(a, b, t, G, Kc, n):
    """Mean of p solving nabla^2 p - beta^2 p = -12 G / t^2 (unit strain), p = 0 on the edge (5-point FD)."""
    nx, ny = n, max(int(round(n * b / a)), 4)
    hx, hy = a / (nx + 1), b / (ny + 1)
    beta2 = 12 * G * Kc / t**2
    Dx = sps.diags([1.0, -2.0, 1.0], [-1, 0, 1], shape=(nx, nx)) / hx**2
    Dy = sps.diags([1.0, -2.0, 1.0], [-1, 0, 1], shape=(ny, ny)) / hy**2
    A = sps.kron(sps.identity(ny), Dx) + sps.kron(Dy, sps.identity(nx)) - beta2 * sps.identity(nx * ny)
    p = spla.spsolve(A.tocsc(), -12 * G / t**2 * np.ones(nx * ny))
    return p.sum() * hx * hy / (a * b)


@pytest.mark.parametrize("Kc", [0.0, 1 / (50 * G)])
@pytest.mark.parametrize("a, b", [(0.05, 0.05), (0.03, 0.08)])
def test_rectangle_series_against_finite_differences(a, b, Kc):
    t = 0.004
    # Richardson extrapolation of two second-order grids
    p1, p2 = _fd_mean_pressure(a, b, t, G, Kc, 60), _fd_mean_pressure(a, b, t, G, Kc, 120)
    ref = p2 + (p2 - p1) / 3
    got = pressure_rectangle(G, Kc, a, b, t)[0].real
    assert np.isclose(got, ref, rtol=5e-5)


def test_rectangle_limits_square_torsion_constant_and_long_strip():
    t = 0.002
    # square, incompressible: the Saint-Venant torsion function of a square, J = 0.1406 a^4 (Timoshenko &
    # Goodier), gives mean p = 12 G / t^2 * J / (4 a^2) per unit strain
    a = 0.06
    assert np.isclose(pressure_rectangle(G, 0.0, a, a, t)[0].real, 12 * G / t**2 * 0.140577 * a**2 / 4, rtol=1e-5)
    # long strip of width a: 4 G S^2 with S = a / (2 t)
    S = a / (2 * t)
    assert np.isclose(pressure_rectangle(G, 0.0, a, 1e4 * a, t)[0].real, 4 * G * S**2, rtol=1e-4)


def test_disc_pressure_against_a_numerical_radial_solution():
    D, t = 0.1, 0.003
    for Kc in (0.0, 1 / (50 * G), 1 / (5 * G)):
        R = D / 2
        b2 = 12 * G * Kc / t**2 * R**2  # (beta R)^2; q = p / (12 G R^2 / t^2) of rho = r / R

        def f(rho, y, b2=b2):
            return np.vstack([y[1], b2 * y[0] - 1.0])

        rho = np.linspace(0, 1, 400)
        sol = solve_bvp(
            f,
            lambda ya, yb: np.array([ya[1], yb[0]]),
            rho,
            np.zeros((2, rho.size)),
            S=np.array([[0, 0], [0, -1]]),
            tol=1e-9,
            max_nodes=100000,
        )
        assert sol.success
        rr = np.linspace(0, 1, 20001)
        mean = 12 * G * R**2 / t**2 * trapezoid(sol.sol(rr)[0] * 2 * rr, rr)
        assert np.isclose(pressure_disc(G, Kc, D, t)[0].real, mean, rtol=1e-6), Kc


def test_incompressible_disc_thin_layer_is_gent_lindley_less_one_shear_modulus():
    # thin-layer: sigma_zz = -p + 2 G eps, p_mean = 6 G S^2 eps (disc, K -> inf): E_c = 2 G + 6 G S^2;
    # Gent-Lindley: E (1 + 2 S^2) = 3 G + 6 G S^2 (E = 3 G): the same pressure term, one G apart
    E = 3 * G  # nu = 1/2
    for S in (0.3, 1.0, 5.0, 20.0):
        D, t = 4 * S * 0.002, 0.002
        tl = thin_layer_modulus(E, G, 0.0, "disc", D, None, t)
        gl = gent_lindley_modulus(E, 0.0, shape_factor("disc", D, None, t))
        assert np.isclose(tl.real, 2 * G + 6 * G * S**2, rtol=1e-12)
        assert np.isclose((gl - tl).real, G, rtol=1e-9)
    # and the compressible solution tends to it as K -> inf
    D, t = 0.08, 0.002
    inc = thin_layer_modulus(E, G, 0.0, "disc", D, None, t)
    near = thin_layer_modulus(E, G, 1e-9 / G, "disc", D, None, t)
    assert np.isclose(near, inc, rtol=1e-6)


@pytest.mark.parametrize("shape", ["disc", "rectangle"])
def test_bulk_limit_large_shape_factor_is_the_confined_modulus(shape):
    # a layer that cannot expand sideways (S -> inf) is in uniaxial strain: sigma = (K + 4 G / 3) eps,
    # the P-wave modulus of linear elasticity
    E, K = 3 * G, 50 * G
    w, t = 1.0, 1e-4  # S = 2500 (disc), 2500 (square)
    length = None if shape == "disc" else w
    tl = thin_layer_modulus(E, G, 1 / K, shape, w, length, t)[0].real
    gl = gent_lindley_modulus(E, 1 / K, shape_factor(shape, w, length, t))[0].real
    assert np.isclose(tl, K + 4 * G / 3, rtol=2e-3)  # E in place of 2 G would be 2 % high here
    assert np.isclose(gl, K, rtol=1e-4)  # Gent-Lindley's series bulk correction misses the 4 G / 3


@pytest.mark.parametrize("shape", ["disc", "rectangle"])
def test_shape_factor_to_zero(shape):
    nu = 0.45
    E = 2 * G * (1 + nu)
    Kc = 3 * (1 - 2 * nu) / E
    w, t = 0.05, 50.0  # S = 2.5e-4: far outside thin-layer theory (flagged), only the limits are checked
    length = None if shape == "disc" else w
    assert shape_factor(shape, w, length, t) < 1e-3
    tl = thin_layer_modulus(E, G, Kc, shape, w, length, t)[0].real
    assert np.isclose(tl, 2 * G, rtol=1e-6)  # the pressure vanishes, the thin-layer 2 G remains
    gl = gent_lindley_modulus(E, Kc, shape_factor(shape, w, length, t))[0].real
    assert np.isclose(gl, E / (1 + E * Kc), rtol=1e-6)  # Gent-Lindley's bulk correction stays at S -> 0
    assert np.isclose(gent_lindley_modulus(E, 0.0, 1e-4)[0].real, E, rtol=1e-7)  # exactly E when incompressible


def test_default_law_is_thin_layer_and_a_disagreement_over_5_percent_warns():
    from rbh.support.compression_pad import DEFAULT_LAW, LAW_TOLERANCE

    assert DEFAULT_LAW == "thin-layer" and LAW_TOLERANCE == 0.05
    mat = ConstantMaterial(60e6, 0.1, nu=0.49)  # the paper's PU: K = E / (3 (1 - 2 nu)) = 1 GPa
    for S in (5.0, 10.0):
        t = 0.002
        with pytest.warns(RbhWarning, match="Gent-Lindley modulus differs by"):
            pad = CompressionPad(mat, thickness=t, width=4 * S * t, shape="disc")
        assert pad.law == "thin-layer"
        # Gent-Lindley by hand: E (1 + 2 S^2) in series with K
        E, K = 60e6, 60e6 / (3 * (1 - 2 * 0.49))
        Ea = E * (1 + 2 * S**2)
        gl = 1 / (1 / Ea + 1 / K)
        ratio = gl / pad.apparent_modulus(0.0)[0].real
        assert 1.05 < ratio < 1.15, ratio
    # where the laws agree (a nearly incompressible disc at S = 2: 27 G against 26 G) no law warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        CompressionPad(ConstantMaterial(60e6, 0.1, nu=0.4999), thickness=0.002, width=0.016, shape="disc")


def test_pad_stiffness_per_direction_and_constant_loss_factor():
    mat = ConstantMaterial(60e6, 0.12, nu=0.49)
    pad = CompressionPad(mat, thickness=0.002, width=0.05, length=0.08, pads_x=2, pads_y=1, law="thin-layer")
    k = pad.directional_stiffness(np.array([0.0, 100.0]))
    m = mat.moduli(0.0)
    Ec = thin_layer_modulus(m.E, m.G, m.bulk_compliance, "rectangle", 0.05, 0.08, 0.002)[0]
    A_t = 0.05 * 0.08 / 0.002
    assert np.allclose(k[0], [(2 * Ec + m.G[0]) * A_t, (Ec + 2 * m.G[0]) * A_t])
    # a constant nu-material: every modulus scales with E*, so the layer has the material's loss factor
    assert np.allclose(k.imag / k.real, 0.12)
    assert np.allclose(k[0], k[1])


def test_bulk_dominated_pad_loses_damping():
    # with a lossless bulk modulus, a pad dominated by bulk compression has a small loss factor
    pad = CompressionPad(ConstantMaterial(60e6, 0.12, bulk_modulus=2.5e9), thickness=0.002, width=0.1, law="thin-layer")
    kx, ky = pad.directional_stiffness(1.0)[0]
    assert np.isclose(kx.imag / kx.real, 0.12, rtol=0.01)  # shear only
    assert ky.imag / ky.real < 0.05


def test_static_strains_incompressible_disc_bond_edge_is_6_S_eps():
    pad = CompressionPad(
        ConstantMaterial(3 * G, 0.0, nu=0.5),
        thickness=0.002,
        width=0.08,
        shape="disc",
        law="thin-layer",
        allowable_strain=10.0,
    )
    k = pad.static_stiffness
    F = np.array([0.0, 100.0])
    delta = F / k
    checks = pad.static_report(delta, F)
    eps = delta[1] / 0.002
    assert np.isclose(checks["compressive_strain"], eps)
    assert np.isclose(checks["bond_edge_shear_strain"], 6 * pad.S * eps, rtol=1e-6)
    assert np.isclose(checks["compressive_stress_pa"], 100.0 / pad.area, rtol=1e-9)
    assert checks["strain"] == max(eps, checks["bond_edge_shear_strain"])


def test_allowable_strain_warning():
    pad = CompressionPad(ConstantMaterial(60e6, 0.1, nu=0.49), thickness=0.002, width=0.05, allowable_strain=0.01)
    with pytest.warns(RbhWarning, match="exceeds the allowable strain"):
        pad.static_report(np.array([0.0, 1e-4]), np.array([0.0, 1e4]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pad.static_report(np.array([0.0, 1e-7]), np.array([0.0, 10.0]))


def test_validity_warnings():
    mat = ConstantMaterial(60e6, 0.1, nu=0.49)
    with pytest.warns(RbhWarning, match="shape factor"):
        CompressionPad(mat, thickness=0.02, width=0.03)
    with pytest.warns(RbhWarning, match="Gent-Lindley modulus differs"):
        CompressionPad(ConstantMaterial(60e6, 0.1, bulk_modulus=2.5e9), thickness=0.002, width=0.048, shape="disc")


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(shape="oval"), "support.shape"),
        (dict(law="magic"), "support.law"),
        (dict(pads_x=0, pads_y=0), "support.pads_y"),
        (dict(pads_y=-1), "support.pads_y"),
        (dict(shape="disc", length=0.1), "support.length"),
        (dict(thickness=-0.001), "support.thickness"),
        (dict(damping_law="paper", material=None), "support.damping"),
    ],
)
def test_bad_pads(kwargs, field):
    from rbh.materials import load_material

    base = dict(material=ConstantMaterial(60e6, 0.1, nu=0.49), thickness=0.002, width=0.05)
    base.update(kwargs)
    if base["material"] is None:
        base["material"] = load_material("pu-shore-90a-typical")
    with pytest.raises(InputError) as exc:
        CompressionPad(**base)
    assert exc.value.field == field
