"""The symbolic Lagrange derivation (rbh.lagrange) against the numeric assembly and closed forms."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import sympy as sp

from rbh.config import load_machine
from rbh.errors import InputError
from rbh.lagrange import _matrices, derive, derive_machine, rotating_ball_set, t
from rbh.system import Coefficient2x2, System

EPS = np.finfo(float).eps


def _random_coefficient(rng, scale, kind):
    """A full, non-symmetric 2x2 coefficient: constant real, constant complex, or tabulated over frequency."""
    A = scale * (rng.uniform(0.5, 2.0, (2, 2)) * np.array([[1, 0.3], [0.2, 1]]))
    A[0, 1] *= rng.choice([-1, 1])
    if kind == "complex":
        return Coefficient2x2(constant=A * (1 + 1j * rng.uniform(0.05, 0.3)))
    if kind == "table":
        f = np.array([0.0, 50.0, 300.0])
        values = np.stack([A * (1 + 0.5 * j) for j in range(3)])
        return Coefficient2x2.table(f, values)
    return Coefficient2x2(constant=A)


def _randomised(system: System, rng) -> System:
    """The same topology with random masses and random full 2x2 links (all three coefficient kinds)."""
    kinds = ["real", "complex", "table"]
    links = []
    for j, link in enumerate(system.links):
        links.append(
            dataclasses.replace(
                link,
                stiffness=_random_coefficient(rng, 10 ** rng.uniform(5, 8), kinds[j % 3]),
                damping=_random_coefficient(rng, 10 ** rng.uniform(1, 4), kinds[(j + 1) % 3]),
            )
        )
    masses = {node: float(10 ** rng.uniform(-1, 2.5)) for node in system.masses}
    return System(masses, links, system.fixed, system.static_load, system.info)


def _close(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    scale = np.max(np.abs(b))
    assert np.max(np.abs(a - b)) <= 4 * EPS * scale, np.max(np.abs(a - b)) / scale


MODELS = [
    ("4", []),
    ("4-rigid", [("support.type", "rigid")]),
    ("extended", [("model.dofs", "extended")]),
    ("extended-rigid", [("model.dofs", "extended"), ("support.type", "rigid")]),
]


@pytest.mark.parametrize("name,overrides", MODELS, ids=[m[0] for m in MODELS])
def test_symbolic_matrices_equal_numeric_assembly_for_random_parameters(name, overrides):
    rng = np.random.default_rng([m[0] for m in MODELS].index(name))
    base = load_machine("paper", overrides).system()
    # "full" gives every link entry its own symbol whatever its value, so one derivation serves every
    # random parameter set (deriving per trial repeated the same symbolic work, ~3 s each for "extended")
    eq = derive(base, structure="full")
    for _ in range(3):
        system = _randomised(base, rng)
        omega = 2 * np.pi * rng.uniform(1, 250)
        M, C, K = eq.numeric_matrices(eq.values(system, omega))
        _close(M, system.M)
        _close(K, system.K(omega)[0])
        _close(C, system.C(omega)[0])
        # the symbolic K is not symmetric: cross terms enter as circulatory forces
        assert eq.K != eq.K.T


@pytest.mark.parametrize("name,overrides", MODELS, ids=[m[0] for m in MODELS])
def test_auto_structure_on_the_configuration_equals_numeric_assembly(name, overrides):
    machine = load_machine("paper", overrides)
    system = machine.system()
    eq = derive_machine(machine)
    M, C, K = eq.numeric_matrices(eq.values(system, load=machine.load))
    _close(M, system.M)
    _close(K, system.K(0.0)[0])
    _close(C, system.C(0.0)[0])
    F = eq.numeric_force(eq.values(system, load=machine.load))
    static = np.array([float(F[k].subs({f: 0 for f in eq.forcing.values()})) for k in range(len(eq.dofs))])
    np.testing.assert_allclose(static, system.static_force(), rtol=0, atol=1e-9)
    assert eq.K == eq.K.T and eq.C == eq.C.T  # the paper's links are symmetric: no circulatory forces
    assert all(nc == 0 for nc in eq.Q_nc)


def test_4dof_equals_block_matrices_written_from_the_paper():
    eq = derive_machine(load_machine("paper"), structure="full")
    S = {s.name: s for s in eq.parameters}

    def mat(kind, sub):
        return sp.Matrix([[S[f"{kind}_{sub}x"], S[f"{kind}_{sub}xy"]], [S[f"{kind}_{sub}yx"], S[f"{kind}_{sub}y"]]])

    Kb, Kp, Cb, Cp = mat("k", "b"), mat("k", "p"), mat("c", "b"), mat("c", "p")
    I2 = sp.eye(2)
    # eqs. (3)-(5): Pi = 1/2 (q_i - q_o)^T K_b (q_i - q_o) + 1/2 q_o^T K_pu q_o  ->
    K_paper = sp.BlockMatrix([[Kb, -Kb], [-Kb, Kb + Kp]]).as_explicit()
    C_paper = sp.BlockMatrix([[Cb, -Cb], [-Cb, Cb + Cp]]).as_explicit()
    M_paper = sp.diag(S["m_i"] * I2, S["m_o"] * I2)
    assert sp.simplify(eq.K - K_paper) == sp.zeros(4, 4)
    assert sp.simplify(eq.C - C_paper) == sp.zeros(4, 4)
    assert sp.simplify(eq.M - M_paper) == sp.zeros(4, 4)
    # static load: Q at alpha on the shaft
    Q, alpha = S["Q"], S["alpha"]
    static = eq.F.subs({f: 0 for f in eq.forcing.values()})
    assert sp.simplify(static - sp.Matrix([Q * sp.cos(alpha), Q * sp.sin(alpha), 0, 0])) == sp.zeros(4, 1)


def test_paper_case_reads_like_the_paper():
    """Auto structure: K_b = diag(k_bx, k_by), Q along +y, 4 coordinates."""
    eq = derive_machine(load_machine("paper"))
    names = {s.name for s in eq.parameters}
    assert names == {"m_i", "m_o", "k_bx", "k_by", "c_bx", "c_by", "k_px", "k_py", "c_px", "c_py", "Q"}
    assert eq.dofs == ["x_i", "y_i", "x_o", "y_o"]
    Q = next(s for s in eq.parameters if s.name == "Q")
    assert eq.F[1] == Q + eq.forcing["y_i"]
    text = eq.to_text()
    for needle in ("(eq. 1)", "(eq. 2)", "(eq. 3)", "(eq. 4)", "(eq. 5)", "m_i*x_i''", "k_bx*(x_i - x_o)"):
        assert needle in text


def test_potential_sees_only_the_symmetric_part_and_skew_part_is_circulatory():
    system = _randomised(load_machine("paper").system(), np.random.default_rng(7))
    eq = derive(system, structure="full")
    q = eq.q
    u = sp.symbols(f"u0:{len(q)}")
    Pi = eq.Pi.xreplace(dict(zip(q, u, strict=True)))
    H = sp.hessian(Pi, u)
    assert sp.simplify(H - (eq.K + eq.K.T) / 2) == sp.zeros(len(q), len(q))
    # the circulatory generalized forces are exactly minus the skew part times q
    Qnc = sp.Matrix(eq.Q_nc).xreplace({c.diff(t): 0 for c in q}).xreplace(dict(zip(q, u, strict=True)))
    assert sp.simplify(Qnc + (eq.K - eq.K.T) / 2 * sp.Matrix(u)) == sp.zeros(len(q), 1)


def test_energy_balance_of_the_derived_equations():
    """d(T + Pi)/dt = -2R + sum Q_k dq_k/dt along solutions of the derived equations (symmetric links)."""
    eq = derive_machine(load_machine("paper", [("model.dofs", "extended")]))
    q = eq.q
    qdd = [c.diff(t, 2) for c in q]
    # accelerations from the equations of motion: M q'' = F - C q' - K q
    rhs = eq.F - eq.C * sp.Matrix([c.diff(t) for c in q]) - eq.K * sp.Matrix(q)
    acc = eq.M.inv() * rhs
    dE = sp.diff(eq.T + eq.Pi, t).xreplace(dict(zip(qdd, acc, strict=True)))
    power = -2 * eq.R + sum(Qk * c.diff(t) for Qk, c in zip(eq.Q_ext, q, strict=True))
    assert sp.expand(dE - power) == 0


def test_auto_structure_refuses_an_entry_it_dropped():
    machine = load_machine("paper")
    eq = derive_machine(machine)
    # a system whose bearing has a cross term the auto derivation dropped
    sys0 = machine.system()
    link = sys0.link("bearing")
    K = np.array([[1e8, 1e6], [2e6, 1e8]])
    bad = System(
        dict(sys0.masses),
        [dataclasses.replace(link, stiffness=Coefficient2x2(constant=K)), sys0.link("support")],
        sys0.fixed,
        sys0.static_load,
    )
    with pytest.raises(InputError, match="structure"):
        eq.values(bad, load=machine.load)


def test_auto_structure_refuses_a_load_in_another_direction():
    eq = derive_machine(load_machine("paper"))  # Q along +y
    other = load_machine("paper", [("load.angle", "30 deg")])
    with pytest.raises(InputError, match="load angle"):
        eq.values(other.system(), load=other.load)
    eq30 = derive_machine(other)
    vals = eq30.values(other.system(), load=other.load)
    F = eq30.numeric_force(vals).subs({f: 0 for f in eq30.forcing.values()})
    assert float(F[0]) == pytest.approx(9000 * np.cos(np.pi / 6)) and float(F[1]) == pytest.approx(4500)


def test_frequency_dependent_values_need_a_frequency():
    system = _randomised(load_machine("paper").system(), np.random.default_rng(3))
    eq = derive(system, structure="full")
    with pytest.raises(InputError, match="frequency"):
        eq.values(system)
    assert eq.values(system, 2 * np.pi * 10.0)


def test_extraction_refuses_nonlinear_equations():
    x = sp.Function("x")(t)
    with pytest.raises(ValueError, match="not linear"):
        _matrices([x.diff(t, 2) + x**3], [x])


def test_derive_without_a_load_uses_per_dof_forces():
    system = load_machine("paper").system()
    eq = derive(system)
    names = {s.name for s in eq.parameters}
    assert "Qs_y_i" in names and "Q" not in names
    vals = eq.values(system)
    assert vals[next(s for s in eq.parameters if s.name == "Qs_y_i")] == pytest.approx(9000.0)


def test_latex_and_markdown_render():
    eq = derive_machine(load_machine("paper", [("model.dofs", "extended")]))
    tex = eq.to_latex()
    assert r"\begin{align*}" in tex and r"\ddot{x}_{r}" in tex and "k_{ir,x}" in tex
    md = eq.to_markdown()
    assert md.count("$$") % 2 == 0 and r"\Pi &=" in md


def test_numeric_substitution_keeps_structure():
    machine = load_machine("paper")
    eq = derive_machine(machine)
    num = eq.substitute(eq.values(machine.system(), load=machine.load))
    assert num.numeric and not (num.K.free_symbols | num.M.free_symbols | num.C.free_symbols)
    text = num.to_text()
    assert "1.0833e+08" in text and "f_y_i + 9000" in text


def test_rotations_decouple_for_evenly_spaced_balls():
    even = rotating_ball_set(8)
    s = even["symbols"]
    assert sp.simplify(even["x"] - 8 * s["m_b"] * s["x_r"].diff(t, 2)) == 0
    assert sp.simplify(even["y"] - 8 * s["m_b"] * s["y_r"].diff(t, 2)) == 0
    assert s["theta"] not in even["x"].atoms(sp.Function) and s["psi"] not in even["x"].atoms(sp.Function)
    # one ball missing: the orbit couples into the translation (an unbalance at the cage frequency)
    gap = rotating_ball_set(8, spacing=[2 * sp.pi * j / 8 for j in range(7)])
    assert s["theta"] in gap["x"].atoms(sp.Function)
    with pytest.raises(InputError):
        rotating_ball_set(0)
