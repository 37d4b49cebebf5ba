"""Many variants of one machine built at once: component laws over arrays, stacked M, C, K.

Building a variant through the configuration (:func:`rbh.config.machine_and_system`)
parses, validates and assembles one design at a time (milliseconds each).
For the fields listed in :data:`VECTOR_FIELDS` this module does the same work
over arrays of designs:

* one range check per varied field over all designs (the rules of the
  configuration reader: a positive thickness, a Poisson's ratio in (-1, 0.5),
  finite values ...); a design that breaks one is rebuilt by the one-design
  path, which raises its usual one-line :class:`~rbh.errors.InputError`
  naming the field and the value;
* the component laws evaluated over arrays: the shear pad's eq. (6)
  (:func:`rbh.support.shear_pad.stiffness_array`), the compression pad's and
  the bushing's laws (``stiffness_array`` and ``strains_array`` of
  :mod:`rbh.support.compression_pad` and :mod:`rbh.support.bushing`), the
  viscous damping laws (:func:`rbh.support.layer.viscous_damping_array`), the
  Hertz bearing's K_b from the ring equilibrium under each design's load
  (:func:`rbh.bearing.arrays.pass_stiffness`), given 2x2 bearing and support
  coefficients, node masses, the static load;
* the stacked (N, n, n) M, C, K assembled from the links' 2x2 blocks on the
  base system's DOFs, checked together (:func:`rbh.checks.constant_systems_ok`);
* the plausibility and validity warnings of the one-design path, once per
  kind with the number of designs concerned.

Anything else (frequency-dependent layers, a material key of a
material table, a temperature, a key that is not in the base configuration,
the extended model) is not vectorised: :meth:`ArrayBuilder.reason` says why,
and the sweep builds those variants one at a time.  tests/test_variants.py
and tests/test_variants_arrays2.py check every vectorised field against the
one-design path to 1e-10 relative.

Where each part lives: :mod:`~rbh.study.variants.fields` (the vectorised
keys, their rules, :meth:`ArrayBuilder.reason`),
:mod:`~rbh.study.variants.builder` (:class:`ArrayBuilder`: the checks, the
shear pad and the given coefficients, the assembly),
:mod:`~rbh.study.variants.layers` (compression pads and bushings),
:mod:`~rbh.study.variants.hertz` (a Hertz bearing),
:mod:`~rbh.study.variants.static_checks` (static checks and warnings) and
:mod:`~rbh.study.variants.plans` (the builder of a sweep plan).  This package
re-exports their public names.
"""

from __future__ import annotations

from .builder import ArrayBuilder
from .fields import VECTOR_FIELDS
from .plans import builder_for, design_values, forget

__all__ = ["ArrayBuilder", "VECTOR_FIELDS", "builder_for", "design_values", "forget"]
