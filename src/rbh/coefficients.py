"""Link coefficients from the configuration: scalars or tables over frequency.

A coefficient entry is either a quantity (``k = "1e8 N/m"``) or a table over
frequency, given inline or as a CSV file::

    c = { f_hz = [0, 100, 200], value = ["1 kN*s/m", "1.5 kN*s/m", "2 kN*s/m"] }
    c = { file = "cb.csv", column = "c" }     # CSV with a column f_hz (format: rbh.tables)

A 2x2 matrix is read from an isotropic key (``k``) or per direction
(``kx``, ``ky``, and optional cross terms ``kxy``, ``kyx``).
"""

from __future__ import annotations

import numpy as np

from .errors import InputError
from .fields import Fields
from .system import Coefficient2x2
from .tables import read_csv_table

__all__ = ["read_matrix", "read_scalar_or_table"]

_ENTRIES = {"x": (0, 0), "y": (1, 1), "xy": (0, 1), "yx": (1, 0)}


def read_scalar_or_table(fields: Fields, key: str, dimension: str, *, nonnegative=True, positive=False):
    """Read a coefficient: a float (SI) or a tuple ``(f_hz, values)`` of arrays."""
    value = fields.raw(key)
    name = fields.name(key)
    if not isinstance(value, dict):
        return fields.quantity(key, dimension, nonnegative=nonnegative, positive=positive)
    sub = fields.sub(key)
    if "file" in sub:
        path = sub.path_value("file")
        column = sub.string("column", "value")
        f_hz, values = _read_csv_table(path, column, name, dimension, nonnegative, positive)
    else:
        f_hz = sub.quantity_list("f_hz", "frequency", nonnegative=True)
        values = sub.quantity_list("value", dimension, nonnegative=nonnegative, positive=positive)
        if values.size != f_hz.size:
            raise InputError(f"{name}.value", f"{values.size} values", f"as many values as frequencies ({f_hz.size})")
    sub.finish()
    if f_hz.size < 2 or np.any(np.diff(f_hz) <= 0):
        raise InputError(f"{name}.f_hz", f_hz.tolist(), "at least two strictly increasing frequencies")
    return f_hz, values


def _read_csv_table(path, column, name, dimension, nonnegative, positive):
    table = read_csv_table(path, f"{name}.file")
    table.require(["f_hz", column], f"a CSV with columns 'f_hz' and {column!r}")
    f_hz = table.quantities("f_hz", "frequency", nonnegative=True)
    values = table.quantities(column, dimension, nonnegative=nonnegative, positive=positive)
    return f_hz, values


def read_matrix(
    fields: Fields, base: str, dimension: str, *, required: bool = True, description: str = ""
) -> Coefficient2x2 | None:
    """Read a 2x2 link coefficient from ``base`` or ``base``x/y/xy/yx keys.

    Returns None when nothing is given and ``required`` is False.
    """
    need = "required: " if required else ""
    fields.declare(
        base,
        "quantity",
        None,
        dimension=dimension,
        positive=dimension == "stiffness",
        nonnegative=dimension != "stiffness",
        note=f"{need}{base} (isotropic) or {base}x and {base}y; a number, or a table over frequency",
    )
    for suffix in _ENTRIES:
        fields.declare(
            base + suffix,
            "quantity",
            None,
            dimension=dimension,
            note=f"{base}{suffix}: entry of the 2x2 {base}"
            + ("" if suffix in ("x", "y") else " (cross term, any sign)"),
        )
    iso = base in fields
    per = {suffix: base + suffix in fields for suffix in _ENTRIES}
    if iso and (per["x"] or per["y"]):
        raise InputError(
            fields.name(base + "x"),
            fields.table.get(base + "x"),
            f"either {base!r} (isotropic) or {base}x/{base}y, not both",
        )
    if not iso and not (per["x"] and per["y"]):
        if not required and not any(per.values()):
            return None
        missing = base + ("x" if not per["x"] else "y")
        raise fields.missing(missing, f"a value: give {base!r} (isotropic) or both {base}x and {base}y")
    # a stiffness must be > 0 on the diagonal (a damping >= 0); cross terms may have any sign
    positive = dimension == "stiffness"
    entries: dict[tuple[int, int], object] = {}
    if iso:
        v = read_scalar_or_table(fields, base, dimension, positive=positive)
        entries[(0, 0)] = entries[(1, 1)] = v
    for suffix, ij in _ENTRIES.items():
        if per[suffix]:
            cross = suffix in ("xy", "yx")
            entries[ij] = read_scalar_or_table(
                fields, base + suffix, dimension, nonnegative=not cross, positive=positive and not cross
            )
    return _matrix(entries, description)


def _matrix(entries, description) -> Coefficient2x2:
    """A 2x2 coefficient from entries that are constants or (f_hz, values) tables, each on its own grid."""
    constant = np.zeros((2, 2))
    tabulated = []
    for ij, v in entries.items():
        if isinstance(v, tuple):
            values = np.zeros((v[0].size, 2, 2))
            values[:, ij[0], ij[1]] = v[1]
            tabulated.append(Coefficient2x2.table(v[0], values))
        else:
            constant[ij] = v
    result = Coefficient2x2(constant=constant)
    for table in tabulated:
        result = result + table
    result.description = description + (" (tabulated over frequency)" if tabulated else "")
    return result
