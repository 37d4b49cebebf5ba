"""One chunk of a sweep: designs start..stop-1 of a plan evaluated as stacked arrays.

The same function runs serially and on dask workers (its arguments are
plain data).  Variants whose varied keys are vectorised
(:mod:`rbh.study.variants`) are built as stacked M, C, K at once; the others
one by one from the configuration.  Constant real systems go through the
batched kernel (:mod:`rbh.analysis.batch`); frequency-dependent or
hysteretic ones through the batched per-mode iteration or the one-design
analyses.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import MISSING, InputError
from .plan import SweepPlan

__all__ = ["WarningTally", "allocate", "evaluate_chunk", "evaluate_chunk_tallied", "why_design_by_design"]


def why_design_by_design(p: SweepPlan) -> str | None:
    """Why the plan's designs are built and solved one at a time (one line), or None when they are vectorised.

    The same decision as :func:`evaluate_chunk`'s, taken on the base before any design is evaluated.
    """
    from .variants import builder_for
    from .variants.builder import ArrayBuilder

    arrays = builder_for(p)
    if arrays is None:
        machine, _ = p.description.machine_and_system()
        return ArrayBuilder.reason(machine, p.keys) or "the varied keys are not vectorised for this configuration"
    if "static" in p.outputs and not arrays.covers(p.link_checks):
        return "a static check of the links is not evaluated over arrays of designs"
    system = arrays.system
    if "unbalance" in p.outputs and system.is_constant and np.iscomplexobj(system.constant_matrices()[2]):
        return "a hysteretic (complex) stiffness with the unbalance output"
    return None


#: "N warnings like this one in M designs: text" (the array builders' count) or this module's former wording
_COUNTED = re.compile(r"(\d+) warnings like this one in (?:\d+ designs|designs \d+\.\.\d+): (.*)", re.S)


class WarningTally:
    """The warnings of a sweep's designs counted by kind (the same text with other numbers), shown once at the end.

    Plain data (it pickles): a dask worker returns its chunk's tally with the results.
    """

    def __init__(self):
        self.kinds: dict[str, list] = {}  # kind -> [category, the first text, count]

    def add(self, caught) -> None:
        """Count caught :class:`warnings.WarningMessage` objects (a count already in a text is added)."""
        for w in caught:
            self._add(w.category, str(w.message), 1)

    def _add(self, category, text: str, count: int) -> None:
        m = _COUNTED.fullmatch(text)
        if m:
            count, text = count * int(m.group(1)), m.group(2)
        kind = re.sub(r"[-+]?\d+\.?\d*(e[-+]?\d+)?", "#", text)  # the same warning with other numbers
        entry = self.kinds.setdefault(kind, [category, text, 0])
        entry[2] += count

    def merge(self, other: "WarningTally") -> None:
        for category, text, count in other.kinds.values():
            self._add(category, text, count)

    def emit(self, N: int, stacklevel: int | None = None) -> None:
        """Warn once per kind: its first text, with the count over the ``N`` designs when it came more than once."""
        from ..errors import user_stacklevel

        level = user_stacklevel() if stacklevel is None else stacklevel
        for category, text, count in self.kinds.values():
            warnings.warn(
                f"{count} warnings like this one in {N} designs: {text}" if count > 1 else text,
                category,
                stacklevel=level,
            )


def evaluate_chunk_tallied(p: SweepPlan, start: int, stop: int) -> tuple[dict[str, np.ndarray], WarningTally]:
    """:func:`evaluate_chunk` returning its warnings, counted, instead of showing them (a dask worker's task)."""
    tally = WarningTally()
    return evaluate_chunk(p, start, stop, tally=tally), tally


def evaluate_chunk(
    p: SweepPlan, start: int, stop: int, into: dict | None = None, tally: WarningTally | None = None
) -> dict[str, np.ndarray]:
    """Evaluate designs ``start .. stop - 1`` of a plan: arrays with the design axis first.

    The same function runs serially and on dask workers; its arguments are
    plain data.  ``into``: arrays of the whole plan (:func:`allocate`) whose
    rows start..stop-1 receive the results (the returned arrays are views).
    ``tally``: the warnings are counted into it (to be shown once for the
    whole sweep); without it they are shown at the end of the chunk, once per kind.
    """
    from .variants import builder_for, design_values

    N = stop - start
    out = allocate(p, N) if into is None else {k: v[start:stop] for k, v in into.items()}
    with warnings.catch_warnings(record=True) as caught:
        # one design's warning repeated for thousands is noise: summarised once below
        warnings.simplefilter("always")
        arrays = builder_for(p)
        if arrays is not None and "static" in p.outputs and not arrays.covers(p.link_checks):
            arrays = None  # a link check the array laws do not evaluate: design by design
        if arrays is not None:
            n_caught = len(caught)
            M, C, K, links = arrays.build(design_values(p, start, stop), lambda j: p.design_overrides(start + j))
            if np.iscomplexobj(K) and "unbalance" in p.outputs:
                # a hysteretic layer: the unbalance output goes through the one-design analysis, as for a
                # complex K built one by one (unbalance_path 2); the build's warnings come again from there
                del caught[n_caught:]
                arrays = None
            elif np.iscomplexobj(K):  # a hysteretic layer: modes by the per-mode iteration, FRF by the expansion
                if "modes" in p.outputs:
                    for k, v in arrays.iterated_modes(M, C, K, lambda j: p.design_overrides(start + j)).items():
                        out[k][:] = v
                _kernel(replace(p, outputs=tuple(o for o in p.outputs if o != "modes")), M, C, K, np.arange(N), out)
            else:
                _kernel(p, M, C, K, np.arange(N), out)
                if "unbalance" in p.outputs:
                    _unbalance_arrays(p, arrays, M, C, K, out)
        if arrays is not None:
            if "static" in p.outputs:
                _static_arrays(p, arrays, K, links, out)
        else:
            _one_by_one(p, start, stop, out)
    if tally is not None:
        tally.add(caught)
    else:
        own = WarningTally()
        own.add(caught)
        own.emit(N, stacklevel=3)  # the caller of evaluate_chunk
    return out


def allocate(p: SweepPlan, N: int) -> dict[str, np.ndarray]:
    """The result arrays of N designs (NaN where nothing is found), design axis first."""
    out: dict[str, np.ndarray] = {}
    n, nf, npair = p.n_dofs, p.f_hz.size, len(p.pairs)
    if "modes" in p.outputs:
        for k in ("f_n_hz", "f_d_hz", "zeta"):
            out[k] = np.full((N, n), np.nan)
    if "peaks" in p.outputs:
        out["peak_f_hz"] = np.full((N, npair, p.max_peaks), np.nan)
        out["peak_amplitude"] = np.full((N, npair, p.max_peaks), np.nan)
        out["n_peaks"] = np.zeros((N, npair), dtype=np.int64)
    if "frf" in p.outputs:
        out["frf"] = np.zeros((N, npair, nf), dtype=complex)
    if "unbalance" in p.outputs:
        from .unbalance import allocate as allocate_unbalance

        allocate_unbalance(p, N, out)
    return out


def _unbalance_arrays(p: SweepPlan, arrays, M, C, K, out: dict) -> None:
    """The unbalance output of vectorised variants: the base's [unbalance], U from each design's rotor mass."""
    from . import unbalance

    spec = arrays.machine.extras["unbalance"]
    j = p.dofs.index(f"x_{spec.node}")
    U = unbalance.moments(p, spec, M[:, j, j])
    unbalance.batched(p, spec, M, C, K, U, np.arange(M.shape[0]), out)


def _kernel(p: SweepPlan, M, C, K, idx, out: dict) -> None:
    """Modes, FRFs and peaks of the constant real designs ``idx`` of the chunk (stacked M, C, K)."""
    from ..analysis import batch

    want_modes, want_peaks, want_frf = "modes" in p.outputs, "peaks" in p.outputs, "frf" in p.outputs
    if not (idx.size and (want_modes or want_peaks or want_frf)):
        return
    if want_modes:
        m = batch.modes(M, C, K)  # closed-form poles of the 2-DOF blocks: no eigenvectors needed
        for k in ("f_n_hz", "f_d_hz", "zeta"):
            out[k][idx] = m[k]
    if want_peaks or want_frf:
        cache: dict = {}  # one decomposition per group of coupled DOFs, shared by the pairs
        omega = 2 * np.pi * p.f_hz
        for j, (o, i) in enumerate(p.pairs):
            oi, ii = p.dofs.index(o), p.dofs.index(i)
            # the closed-form inverse of the input's 2x2 block (a direct solve) where it applies: H, or |H|^2
            # alone for peaks, on the grid and at the refined peaks; else the modal expansion
            H = squared = None
            exact = batch.block_inverse(M, C, K, ii, oi)
            if exact is not None:
                full = idx.size == out["frf"].shape[0] if want_frf else False
                if want_frf:
                    H = exact(omega, out=out["frf"][:, j] if full else None)[:, :, None, None]
                    if not full:
                        out["frf"][idx, j] = H[:, :, 0, 0]
                elif want_peaks:
                    squared = exact.peak_input(omega)  # |H|^2, or only its grid maxima (compiled)
                ref = exact
            else:
                ref = batch.expansion(M, C, K, [ii], [oi], cache=cache)
                H = ref(omega)
                if want_frf:
                    out["frf"][idx, j] = H[:, :, 0, 0]
            if want_peaks:
                pk = batch.peaks(ref, p.f_hz, H, p.max_peaks, squared=squared)
                out["peak_f_hz"][idx, j] = pk["f_hz"][:, 0, 0]
                out["peak_amplitude"][idx, j] = pk["amplitude"][:, 0, 0]
                out["n_peaks"][idx, j] = pk["n_peaks"][:, 0, 0]


def _one_by_one(p: SweepPlan, start: int, stop: int, out: dict) -> None:
    """Variants built one at a time from the configuration (keys :mod:`rbh.study.variants` does not vectorise)."""
    from ..checks import CHECKED, constant_systems_ok, ensure_checked
    from ..config import VariantBuilder

    systems, machines = [], []
    build = _variant_builder(p)
    # a VariantBuilder's variants are checked together below (the same rules as each system's own check)
    batched_check = isinstance(build, VariantBuilder)
    for d in range(start, stop):
        machine, system = build(p.design_overrides(d), check=False) if batched_check else build(p.design_overrides(d))
        if system.dofs != p.dofs:
            raise InputError("vary", dict(p.design_overrides(d)), f"variants with the DOFs {', '.join(p.dofs)}")
        if batched_check and not system.is_constant:
            ensure_checked(system, machine)
        systems.append(system)
        machines.append(machine)
    if batched_check:
        const = [j for j, s in enumerate(systems) if s.is_constant]
        if const:
            M, C, K = (np.stack([systems[j].constant_matrices()[k] for j in const]) for k in range(3))
            for j in np.flatnonzero(~constant_systems_ok(M, C, K)):
                build(p.design_overrides(start + const[j]))  # raises the InputError naming the field
            for j in const:  # all passed: the analyses below need not check them again (rbh.checks.ensure_checked)
                systems[j].cache[CHECKED] = True
    fast = np.array(
        [
            s.is_constant
            and not np.iscomplexobj(s.constant_matrices()[2])
            and not np.iscomplexobj(s.constant_matrices()[1])
            for s in systems
        ]
    )
    idx = np.flatnonzero(fast)
    if idx.size:
        M, C, K = (np.stack([systems[d].constant_matrices()[j] for d in idx]) for j in range(3))
        _kernel(p, M, C, K, idx, out)
        if "unbalance" in p.outputs:
            _unbalance_constant(p, [machines[d] for d in idx], [systems[d] for d in idx], M, C, K, idx, out)
    slow = np.flatnonzero(~fast)
    iterated = np.zeros(len(systems), dtype=bool)
    if "modes" in p.outputs and slow.size:
        iterated[slow] = _iterated_modes(p, [systems[d] for d in slow], slow, out)
    for d in slow:
        _slow_design(p, systems[d], d, out, modes=not iterated[d])
        if "unbalance" in p.outputs:
            from .unbalance import one_design

            one_design(p, machines[d], systems[d], d, out)
    if "static" in p.outputs:
        _static(p, systems, out)


def _unbalance_constant(p: SweepPlan, machines, systems, M, C, K, idx, out: dict) -> None:
    """The unbalance output of constant real variants built one by one, batched by their [unbalance] specs."""
    from . import unbalance

    specs = [m.extras.get("unbalance") for m in machines]
    by_spec: dict = {}
    for j, (machine, system, spec) in enumerate(zip(machines, systems, specs, strict=True)):
        if spec is None:
            raise InputError("unbalance", MISSING, "an [unbalance] section in every variant")
        if spec.node not in system.nodes or spec.node in system.fixed:
            unbalance.check(machine, system, p.speeds_hz, p.operating)  # raises the one-line error
        by_spec.setdefault(spec, []).append(j)
    service = None if p.operating is None else p.operating[1]
    for spec, rows in by_spec.items():
        rows = np.array(rows)
        U = np.array([spec.moment_kg_m(machines[j].masses, service) for j in rows])
        unbalance.batched(p, spec, M[rows], C[rows], K[rows], U, idx[rows], out)


def _static_arrays(p: SweepPlan, arrays, K, links, out: dict) -> None:
    """Static deflection and the link checks of vectorised variants (linear links: one batched solve)."""
    s = arrays.system
    q = arrays.static_displacements(K, links)  # the designs' own load.Q, load.angle; a Hertz bearing's own law
    out["static_displacement_m"] = q
    deflection = {}
    for link in s.links:
        sa, sb = s._node_slice(link.a), s._node_slice(link.b)
        d = np.zeros((K.shape[0], 2))
        if sa is not None:
            d += q[:, sa]
        if sb is not None:
            d -= q[:, sb]
        deflection[link.name] = d
    checks = arrays.link_checks(deflection, links)
    for name, key in p.link_checks:
        out[f"static:{name}:{key}"] = checks[(name, key)]
    for name in dict.fromkeys(n for n, _ in p.link_checks):
        out[f"static:{name}:deflection_m"] = np.hypot(deflection[name][:, 0], deflection[name][:, 1])


def _variant_builder(p: SweepPlan):
    """The function (overrides) -> (machine, system) of this plan's variants.

    When every varied key lies in one component section (``masses.*``,
    ``bearing.*``, ``support.*``), a :class:`rbh.config.VariantBuilder`
    validates the base once and re-reads only that section per variant (the
    same field rules and system check); otherwise every variant is read
    from the whole configuration.
    """
    from ..config import VariantBuilder

    section = VariantBuilder.section_of(p.keys)
    if section is None:
        return p.description.machine_and_system
    d = p.description
    return VariantBuilder(d.raw, section, d.source, None if d.base_dir is None else Path(d.base_dir))


def _iterated_modes(p: SweepPlan, systems, idx, out: dict) -> np.ndarray:
    """Modes of frequency-dependent designs by the batched per-mode iteration; True where it converged.

    Designs of one chunk share their DOFs; their coefficients are evaluated
    design by design (the laws are the components'), all modes at once.
    """
    from ..analysis import batch

    M = np.stack([s.M for s in systems])

    def evaluate(omega):
        K = np.stack([s.K(w) for s, w in zip(systems, omega, strict=True)])
        C = np.stack([s.C(w) for s, w in zip(systems, omega, strict=True)])
        return K, C

    res = batch.iterated_modes(M, evaluate)
    ok = res["ok"]
    for k in ("f_n_hz", "f_d_hz", "zeta"):
        out[k][idx[ok]] = res[k][ok]
    return ok


def _slow_design(p: SweepPlan, system, d: int, out: dict, modes: bool = True) -> None:
    """One frequency-dependent or hysteretic design through the one-design analyses."""
    from ..analysis.frf import frf
    from ..analysis.modal import modal

    if modes and "modes" in p.outputs:
        res = modal(system)
        k = min(len(res.modes), p.n_dofs)
        out["f_n_hz"][d, :k] = res.f_n_hz[:k]
        out["f_d_hz"][d, :k] = res.f_d_hz[:k]
        out["zeta"][d, :k] = res.zeta[:k]
    for j, (o, i) in enumerate(p.pairs):
        if "peaks" not in p.outputs and "frf" not in p.outputs:
            break
        h = frf(system, i, o, p.f_hz)
        if "frf" in p.outputs:
            out["frf"][d, j] = h.H[:, 0, 0]
        if "peaks" in p.outputs:
            found = h.peaks()
            out["n_peaks"][d, j] = len(found)
            for r, pk in enumerate(found[: p.max_peaks]):
                out["peak_f_hz"][d, j, r] = pk.f_hz
                out["peak_amplitude"][d, j, r] = pk.amplitude


def _node_q(system, disp: dict, node) -> np.ndarray:
    """(x, y) displacement (m) of ``node`` from the free DOFs' ``disp``; the ground (None) and fixed nodes are at 0."""
    from ..system import dof_names

    if node is None or node in system.fixed:
        return np.zeros(2)
    x, y = dof_names(node)
    return np.array([disp[x], disp[y]])


def _static(p: SweepPlan, systems, out: dict) -> None:
    """Static deflection of every DOF (batched solve for linear links) and the links' checks."""
    from ..analysis import batch
    from ..analysis.static import static, system_link_force

    N = len(systems)
    q = np.zeros((N, p.n_dofs))
    linear = np.array([all(link.static_deflection is None for link in s.links) for s in systems])
    idx = np.flatnonzero(linear)
    if idx.size:
        K0 = np.stack([systems[d].K(0.0)[0].real for d in idx])
        f = np.stack([systems[d].static_force() for d in idx])
        q[idx] = batch.static_deflection(K0, f)
    checks = {c: np.full(N, np.nan) for c in p.link_checks}
    deflection = {name: np.zeros(N) for name in dict.fromkeys(n for n, _ in p.link_checks)}
    for d, system in enumerate(systems):
        if linear[d]:
            disp = dict(zip(system.dofs, q[d], strict=True))
            states = {}
            for link in system.links:
                delta = _node_q(system, disp, link.a) - _node_q(system, disp, link.b)
                force = system_link_force(link, delta)
                states[link.name] = (delta, link.report(delta, force) if link.report else {})
        else:
            res = static(system)
            q[d] = [res.displacement[dof] for dof in system.dofs]
            states = {name: (st.deflection, st.checks) for name, st in res.links.items()}
        for (name, key), arr in checks.items():
            if name in states and key in states[name][1]:
                arr[d] = float(states[name][1][key])
        for name in deflection:
            if name in states:
                deflection[name][d] = float(np.hypot(*states[name][0]))
    out["static_displacement_m"] = q
    for (name, key), arr in checks.items():
        out[f"static:{name}:{key}"] = arr
    for name, arr in deflection.items():
        out[f"static:{name}:deflection_m"] = arr
