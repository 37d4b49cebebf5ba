"""The machine description: what the user described, before assembly.

A :class:`Machine` holds the components read from a configuration (masses,
bearing, support, static load, harmonic forces, analysis settings).
:meth:`Machine.system` assembles them into a :class:`rbh.system.System`.
The raw configuration is kept so that a study can derive variants
(``machine.derive({"support.thickness": "3 mm"})``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .components import REGISTRY, OperatingPoint
from .errors import InputError
from .results import Travels
from .system import System, dof_names

__all__ = ["Harmonic", "Machine", "StaticLoad", "FrfSettings", "MODEL_BUILDERS"]


@dataclass(frozen=True)
class StaticLoad:
    """The static radial load Q on a node, magnitude (N) and direction (rad from +x towards +y).

    The paper's text and Fig. 1 put Q along Y; its eq. (1) note says x_i.
    rbh's default is +y (90 deg) on the shaft node ``i``: the text and the
    figure describe the physical set-up, and the direction is an input.
    """

    magnitude: float = 0.0
    angle: float = math.pi / 2
    node: str = "i"

    @property
    def vector(self) -> tuple[float, float]:
        """(F_x, F_y) in N."""
        fx = self.magnitude * math.cos(self.angle)
        fy = self.magnitude * math.sin(self.angle)
        # round-off of cos(pi/2) is not a load
        return (0.0 if abs(fx) < 1e-12 * self.magnitude else fx, 0.0 if abs(fy) < 1e-12 * self.magnitude else fy)

    def by_dof(self) -> dict[str, float]:
        x, y = dof_names(self.node)
        fx, fy = self.vector
        return {x: fx, y: fy}


@dataclass(frozen=True)
class Harmonic:
    """A harmonic force amplitude (N) and phase (rad) on a DOF."""

    dof: str
    amplitude: float
    phase: float = 0.0


@dataclass(frozen=True)
class FrfSettings:
    """Defaults of the FRF analysis (``[frf]``), overridable on the command line."""

    fmin: float = 0.0
    fmax: float = 200.0
    df: float = 0.1
    input: str = "y_i"
    output: str = "y_i"
    kind: str = "receptance"


def _build_4dof(machine: "Machine") -> System:
    bearing = machine.bearing.link(machine.point("bearing"))
    links = [bearing]
    fixed: tuple[str, ...] = ()
    support_point = machine.point("support")
    if machine.support.fixed:
        fixed = ("o",)
        support_info = machine.support.describe(support_point)
    else:
        link = machine.support.link(support_point)
        links.append(link)
        # a layer's link already carries describe(point) when no temperature shifts it: not computed twice
        same = getattr(machine.support, "link_info_is_description", False) and support_point.temperature_k is None
        support_info = dict(link.info) if same else machine.support.describe(support_point)
    info = {"model": "4-DOF planar (eq. 1)", "bearing": dict(bearing.info), "support": support_info}
    return System(dict(machine.masses), links, fixed, machine.load.by_dof(), info)


#: ``[model] dofs = ...`` -> builder of the System: a function or a "module:function" string (lazy import);
#: the registry's ``model`` table.
MODEL_BUILDERS: dict[Any, Any] = REGISTRY.adopt("model", {4: _build_4dof, "extended": "rbh.extended:build"})


def _entry(raw, field: str):
    node: Any = raw or {}
    for part in field.split("."):
        node = node.get(part, "(derived)") if isinstance(node, Mapping) else "(derived)"
    return node


@dataclass(frozen=True)
class Machine(Travels):
    """A rotor-bearing-housing assembly as described by the user."""

    name: str
    masses: Mapping[str, float]
    bearing: Any
    support: Any
    load: StaticLoad = field(default_factory=StaticLoad)
    forcing: tuple[Harmonic, ...] = ()
    frf: FrfSettings = field(default_factory=FrfSettings)
    dofs: Any = 4
    extras: Mapping[str, Any] = field(default_factory=dict)
    raw: Mapping[str, Any] = field(default_factory=dict, repr=False)
    source: str = "python"
    #: directory that relative file names of the configuration are resolved against
    base_dir: Any = None

    def point(self, component: str = "bearing") -> OperatingPoint:
        """What a component of this machine needs to know: its carried static load and the node masses.

        ``component`` is ``"bearing"`` (carries Q when Q acts on the shaft
        node ``i``) or ``"support"`` (it carries the whole load, but its link
        does not depend on it: (0, 0) is given).
        """
        carried = (0.0, 0.0)
        if component == "bearing" and self.load.node == "i":
            carried = tuple(float(v) for v in self.load.vector)
        return OperatingPoint(carried, dict(self.masses))

    def system(self, check: bool = True) -> System:
        """Assemble the linear system (M, C(omega), K(omega), named DOFs).

        ``check=False`` leaves out :func:`rbh.checks.check_system`, for a caller
        that checks many systems at once and rebuilds a failing one with the
        check, so that the user sees its error (:mod:`rbh.study.sweep`).
        """
        builder = REGISTRY.resolve("model", self.dofs)
        from .checks import ensure_checked, responsible_field

        try:
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # check_system judges the result
                system = builder(self)
        except (OverflowError, ZeroDivisionError):  # Python float arithmetic on extreme entries
            field = responsible_field(self.raw, None)
            raise InputError(
                field,
                _entry(self.raw, field),
                "a value whose derived model stays within floating point (the assembly overflowed)",
            ) from None

        if check:
            ensure_checked(system, self)  # finite and representable, once, naming the field that is not
        return system

    def derive(self, overrides: Mapping[str, Any]) -> "Machine":
        """A variant of this machine with dotted-key overrides (validated like the file).

        The validating reader is the registry's ``("reader", "config")`` entry
        (:func:`rbh.config.machine_from_dict`): the machine does not import the
        configuration layer above it.
        """
        reader = REGISTRY.resolve("reader", "config")
        return reader(self.raw, overrides=overrides, source=self.source, base_dir=self.base_dir)


REGISTRY.register("reader", "config", "rbh.config:machine_from_dict")
