"""Warnings of variants built over arrays (rbh.study.variants) against the one-design path's own warnings."""

import re
import warnings

import numpy as np

import rbh
from rbh.config import machine_and_system, read_config
from rbh.errors import ValidityWarning
from rbh.study import variants

PAPER, _ = read_config("paper")
NUMBER = re.compile(r"strain (\d[\d.e+-]*) exceeds")


def _support_checks(key, values):
    """The array path's static checks of the paper's support with ``key`` varied, and the warnings they gave."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)  # the build's own plausibility warnings
        machine, system = machine_and_system(PAPER)
        b = variants.ArrayBuilder(machine, system, [key], lambda ov: machine_and_system(PAPER, ov))
        M, C, K, links = b.build({key: values}, lambda j: [(key, float(values[j]))])
        q = b.static_displacements(K, links)
    o = system.dofs.index("x_o")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        checks = b.link_checks({"support": q[:, o : o + 2]}, links)
    return checks, [w for w in caught if "allowable strain" in str(w.message)]


def test_shear_pad_strain_warning_is_the_one_design_text_with_a_count():
    # the shear strain is tau / G: the softer layers (the first and the last) exceed the allowable strain
    checks, caught = _support_checks("support.E", np.array([30e6, 80e6, 45e6]))
    assert [w.category for w in caught] == [ValidityWarning]
    got = str(caught[0].message)
    prefix = "2 warnings like this one in 3 designs: "
    assert got.startswith(prefix)
    # the one-design path: rbh.static of the first design that exceeds (its layer's own strains())
    with warnings.catch_warnings(record=True) as one:
        warnings.simplefilter("always")
        st = rbh.static(machine_and_system(PAPER, [("support.E", 30e6)])[1])
    ref = [str(w.message) for w in one if "allowable strain" in str(w.message)]
    assert len(ref) == 1
    # the same text but for the strain printed to 4 digits (the two paths agree to round-off, not bit for bit)
    a, b = (float(NUMBER.search(t).group(1)) for t in (got, ref[0]))
    assert abs(a - b) <= 1e-3 * b
    assert NUMBER.sub("strain S exceeds", got[len(prefix) :]) == NUMBER.sub("strain S exceeds", ref[0])
    strain = st.links["support"].checks["strain"]
    assert abs(checks[("support", "strain")][0] - strain) <= 1e-10 * strain
    assert checks[("support", "strain")][1] < checks[("support", "allowable_strain")][1] < strain


def test_no_strain_warning_below_the_allowable_strain():
    checks, caught = _support_checks("support.E", np.array([60e6, 80e6]))
    assert not caught
    assert np.all(checks[("support", "strain")] < checks[("support", "allowable_strain")])
