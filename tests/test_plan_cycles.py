"""Every FRF plan kept in a system's cache leaves the system free of reference cycles.

A plan lives in ``system.cache``; one that held its system strongly would make a cycle, and a loop over
fresh systems (one per design) would keep each alive until the garbage collector runs.  With the
collector disabled, a system must be freed as soon as its last name goes, whichever plan its FRF made.
"""

import gc
import weakref

import numpy as np
import pytest

from rbh.analysis import receptance as receptance_module
from rbh.analysis.frf import receptance
from rbh.system import Coefficient2x2, Link, System

OMEGA = 2 * np.pi * np.linspace(0.0, 200.0, 201)


def _system(kind: str) -> System:
    kb, cb, ks, cs = 1.0833e8, 4926.0, 5.444e7, 18990.0
    bearing_k = Coefficient2x2.diagonal(kb)
    support_k = Coefficient2x2.diagonal(ks)
    support_c = Coefficient2x2.diagonal(cs)
    if kind == "undamped":
        cb, support_c = 0.0, Coefficient2x2.zero()
    elif kind == "coupled":  # x and y coupled: one 4-DOF group, the modal expansion
        bearing_k = Coefficient2x2(constant=[[kb, 0.2 * kb], [-0.1 * kb, 0.9 * kb]])
    elif kind == "frequency-dependent":  # K(f) tabulated: the direct solve
        f = np.array([0.0, 100.0, 400.0])
        values = np.zeros((3, 2, 2), dtype=complex)
        values[:, 0, 0] = values[:, 1, 1] = [ks, 1.1 * ks * (1 + 0.1j), 1.3 * ks * (1 + 0.2j)]
        support_k, support_c = Coefficient2x2.table(f, values), Coefficient2x2.zero()
    links = [
        Link("bearing", "i", "o", bearing_k, Coefficient2x2.diagonal(cb)),
        Link("support", "o", None, support_k, support_c),
    ]
    return System({"i": 140.0, "o": 115.0}, links)


@pytest.mark.parametrize(
    ("kind", "plan_type"),
    [
        ("paper", "BlockReceptance"),
        ("undamped", "_Undamped"),
        ("coupled", "ModalExpansion"),
        ("frequency-dependent", "_Direct"),
    ],
)
def test_a_system_is_freed_without_the_collector_whatever_plan_its_frf_made(kind, plan_type):
    system = _system(kind)
    H = receptance(system, OMEGA, "y_i", "y_o")
    assert np.all(np.isfinite(H[1:])) and np.any(H != 0)
    plan = system.cache[("frf-plan-names", ("y_i",), ("y_o",))]
    assert type(plan).__name__ == plan_type  # the case covers the plan it is named after
    del plan, H
    alive = weakref.ref(system)
    gc.disable()
    try:
        del system
        assert alive() is None, "the system's FRF plan keeps it alive (a reference cycle)"
    finally:
        gc.enable()


def test_a_plan_whose_system_is_gone_says_so():
    system = _system("undamped")
    receptance(system, OMEGA, "y_i", "y_o")
    plan = system.cache[("frf-plan-names", ("y_i",), ("y_o",))]
    assert isinstance(plan, receptance_module._Undamped)
    del system
    gc.collect()
    with pytest.raises(RuntimeError, match="no longer exists"):
        plan(OMEGA)
