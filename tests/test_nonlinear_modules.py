"""The split of rbh.nonlinear's long modules: every name keeps working where callers import it from.

``model``, ``response`` and ``parameter`` were split along their seams
(``builder``, ``contact_laws``; ``convergence``, ``branch_switching``;
``parameter_problem``, ``parameter_branch``).  The commands, tests, benches
and docs import from the old modules; these must give the very objects of
the new ones (not copies that could drift), and an unknown name must still
be an AttributeError.
"""

import importlib

import pytest

MOVED = [
    ("model", "build_model", "builder"),
    ("response", "follow_period_doublings", "branch_switching"),
    ("response", "period_doubling_branch", "branch_switching"),
    ("response", "branch_point_branch", "branch_switching"),
    ("response", "follow_branch_points", "branch_switching"),
    ("response", "h_convergence", "convergence"),
    ("response", "aliasing", "convergence"),
    ("response", "extended_det_signs", "convergence"),
    ("response", "ALIASING_TOLERANCE", "convergence"),
    ("response", "MAX_TIME_SAMPLES", "convergence"),
    ("response", "MAX_STABILITY_STEPS", "convergence"),
    ("response", "H_TOLERANCE", "convergence"),
    ("parameter", "ParameterProblem", "parameter_problem"),
]


@pytest.mark.parametrize("old,name,new", MOVED, ids=[f"{o}.{n}" for o, n, _ in MOVED])
def test_a_moved_name_is_the_new_modules_object_under_its_old_import(old, name, new):
    a = importlib.import_module(f"rbh.nonlinear.{old}")
    b = importlib.import_module(f"rbh.nonlinear.{new}")
    assert getattr(a, name) is getattr(b, name)
    # the import statement the callers use
    ns = {}
    exec(f"from rbh.nonlinear.{old} import {name}", ns)
    assert ns[name] is getattr(b, name)


@pytest.mark.parametrize("old", ["model", "response"])
def test_an_unknown_name_is_still_an_attribute_error(old):
    module = importlib.import_module(f"rbh.nonlinear.{old}")
    with pytest.raises(AttributeError, match="no_such_name"):
        _ = module.no_such_name
    assert not hasattr(module, "no_such_name")
