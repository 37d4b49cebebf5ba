"""The sweep's fast variant path (rbh.config.VariantBuilder) against the full configuration reader.

A variant built by re-reading one component section must be the machine and
system that ``machine_and_system(raw, overrides)`` builds: the same matrices
bit for bit, the same provenance, the same errors and warnings.
"""

import pickle
import warnings

import numpy as np
import pytest

import rbh
from rbh import state
from rbh.config import VariantBuilder, machine_and_system, read_config
from rbh.errors import InputError

CASES = [
    ("paper", [("support.thickness", 3.1e-3)]),
    ("paper", [("support.thickness", "2.5 mm"), ("support.E", "45 MPa")]),
    ("paper", [("support.area", 4e-3)]),
    ("paper", [("bearing.k", "2e8 N/m")]),
    ("paper", [("masses.m_o", "90 kg")]),
    ("paper", [("masses.m_i", 150.0), ("masses.m_o", 80.0)]),
]


def _both(name, overrides):
    raw, base = read_config(name)
    section = VariantBuilder.section_of([k for k, _ in overrides])
    with warnings.catch_warnings(record=True) as w_slow:
        warnings.simplefilter("always")
        slow = machine_and_system(raw, overrides, name, base)
    builder = VariantBuilder(raw, section, name, base)
    with warnings.catch_warnings(record=True) as w_fast:
        warnings.simplefilter("always")
        fast = builder(overrides)
    return slow, fast, [str(w.message) for w in w_slow], [str(w.message) for w in w_fast]


@pytest.mark.parametrize("name, overrides", CASES)
def test_variant_is_the_fully_read_variant(name, overrides):
    (m1, s1), (m2, s2), _, _ = _both(name, overrides)
    for a, b in zip(s1.constant_matrices(), s2.constant_matrices(), strict=True):
        assert a.dtype == b.dtype and np.array_equal(a, b)
    assert s1.dofs == s2.dofs and s1.fixed == s2.fixed and s1.static_load == s2.static_load
    assert s1.info == s2.info
    assert m1.raw == m2.raw
    # every component, value for value (the lossless state documents; Coefficient2x2 compares by identity)
    assert m1.to_json() == m2.to_json()
    assert s1.to_json() == s2.to_json()
    # and it differs from the base where the override says so
    base = rbh.load_machine(name)
    assert not np.array_equal(base.system().constant_matrices()[2], s2.constant_matrices()[2]) or not np.array_equal(
        base.system().M, s2.M
    )


@pytest.mark.parametrize(
    "overrides, field",
    [
        ([("support.thickness", -1e-3)], "support.thickness"),
        ([("support.thickness", float("nan"))], "support.thickness"),
        ([("support.thickness", "2 kg")], "support.thickness"),
        ([("support.thicknes", "2 mm")], "support.thicknes"),
        ([("bearing.k", "1e400 N/m")], "bearing.k"),
        ([("masses.m_o", 0.0)], "masses.m_o"),
    ],
)
def test_bad_values_fail_as_in_the_full_reader(overrides, field):
    raw, base = read_config("paper")
    with pytest.raises(InputError) as slow:
        machine_and_system(raw, overrides, "paper", base)
    builder = VariantBuilder(raw, VariantBuilder.section_of([k for k, _ in overrides]), "paper", base)
    with pytest.raises(InputError) as fast:
        builder(overrides)
    assert slow.value.field == fast.value.field
    assert field in slow.value.field
    assert slow.value.expected == fast.value.expected


def test_plausibility_warnings_are_kept():
    # a layer thicker than the side of its area: the cross-field rule needs the base's other fields too
    _, _, w_slow, w_fast = _both("paper", [("support.thickness", 0.1)])
    assert any("thicker than its own size" in w for w in w_slow)
    assert sorted(w_slow) == sorted(w_fast)


def test_section_of():
    assert VariantBuilder.section_of(["support.thickness", "support.E"]) == "support"
    assert VariantBuilder.section_of(["support.thickness", "bearing.k"]) is None
    assert VariantBuilder.section_of(["load.Q"]) is None
    assert VariantBuilder.section_of(["support"]) is None
    raw, base = read_config("paper")
    with pytest.raises(ValueError):
        VariantBuilder(raw, "support", "paper", base)([("bearing.k", 1e8)])


def test_layer_keeps_its_0hz_stiffness_out_of_its_state():
    system = rbh.load_machine("paper").system()  # the assembly fills the layer's 0 Hz cache
    layer = rbh.load_machine("paper").support
    k = layer.static_stiffness
    assert "_k0_value" in layer.__dict__
    assert "_k0_value" not in layer.__getstate__()
    again = pickle.loads(pickle.dumps(layer))
    assert "_k0_value" not in again.__dict__ and np.array_equal(again.static_stiffness, k)
    assert "_k0_value" not in state.dumps(layer)
    # the cached value is the law's own 0 Hz value: G A / t (eq. 6)
    assert k[0] == pytest.approx(layer.G * layer.area / layer.thickness, rel=1e-14)
    assert system.dofs == ("x_i", "y_i", "x_o", "y_o")


def test_batched_check_agrees_with_the_system_check():
    from rbh.checks import check_system, constant_systems_ok

    raw, base = read_config("paper")
    builder = VariantBuilder(raw, "support", "paper", base)
    values = [2e-3, 1e-150, 3e-3, 1e-300]
    systems, expected = [], []
    for t in values:
        machine, system = builder([("support.thickness", t)], check=False)
        systems.append(system)
        try:
            check_system(system, machine)
            expected.append(True)
        except InputError:
            expected.append(False)
    assert expected == [True, False, True, False]
    M, C, K = (np.stack([s.constant_matrices()[k] for s in systems]) for k in range(3))
    assert constant_systems_ok(M, C, K).tolist() == expected
    K_nan = K.copy()
    K_nan[0, 0, 0] = np.nan
    assert not constant_systems_ok(M, C, K_nan)[0]


def test_sweep_reports_a_bad_variant_as_the_full_reader_does():
    from rbh.study.sweep import sweep

    with pytest.raises(InputError) as full:
        rbh.load_machine("paper", {"support.thickness": 1e-300})
    with pytest.raises(InputError) as swept:
        sweep("paper", {"support.thickness": [2e-3, 1e-300]}, outputs=["modes"], progress=False)
    assert swept.value.field == full.value.field == "support.thickness"
    assert swept.value.expected == full.value.expected
