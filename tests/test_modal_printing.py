"""Printed mode shapes carry their sign (phase), checked against the closed-form two-mass shapes."""

from __future__ import annotations

import math

import numpy as np
import pytest

import rbh
from rbh.analysis.modal import direction, shape_text


def test_shape_text_prints_sign_or_phase():
    assert shape_text(1 + 0j) == "+1.0000"
    assert shape_text(-0.7651 + 0.001j) == "-0.7651"
    assert shape_text(0.5 * np.exp(1j * math.radians(37))) == "0.5000∠37°"
    assert shape_text(1e-9) == "0"


def test_direction():
    assert direction({"x_i": 1, "y_i": 0, "x_o": 0.5, "y_o": 0}) == "x"
    assert direction({"x_i": 0, "y_i": 1, "x_o": 0, "y_o": -0.5}) == "y"
    assert direction({"x_i": 1, "y_i": 1, "x_o": 0, "y_o": 0}) == "xy"


def test_printed_signs_match_the_closed_form_two_mass_shapes():
    """Per direction the paper's model is m_i -k_b- m_o -k_pu- ground: x_i/x_o = k_b / (k_b - m_i w^2)."""
    machine = rbh.load_machine("paper")
    res = rbh.modal(machine.system())
    m_i, m_o = machine.masses["i"], machine.masses["o"]
    k_b = 1.0833e8
    k_pu = 60e6 / (2 * 1.49) * 5.408e-3 / 2e-3  # eq. 6, k_pu = G A / t, the example's numbers
    # undamped closed form
    a, b, c = m_i * m_o, -(m_i * (k_b + k_pu) + m_o * k_b), k_b * k_pu
    w2 = sorted(np.roots([a, b, c]).real)
    ratios = [k_b / (k_b - m_i * w) for w in w2]
    lines = res.summary().splitlines()
    rows = [ln.split() for ln in lines[2 : 2 + len(res.modes)]]
    for row, mode in zip(rows, res.modes, strict=True):
        d = row[4]
        xi, xo = (row[5], row[7]) if d == "x" else (row[6], row[8])
        expected = ratios[0] if mode.f_n_hz < 100 else ratios[1]
        assert float(xi) * float(xo) * expected > 0  # same sign: in phase exactly when the closed form says
        assert abs(float(xi) / float(xo)) == pytest.approx(abs(expected), rel=0.02)
    assert "opposite phase" in res.summary()
