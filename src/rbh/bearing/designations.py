"""A small table of common bearings: catalogue boundary dimensions, internal geometry with its source.

Catalogues give the bore d, outside diameter D and width B (ISO 15
dimension series 02 and 03) but rarely the internal geometry that the
stiffness depends on.  ``rbh/data/bearings.csv`` holds, besides the boundary
dimensions, the internal geometry of each row and where it came from
(``internal_geometry`` = ``published`` or ``estimate``, and ``source``).
Published rows take the number of elements, their diameter and the pitch
diameter from the cited source (the groove curvature factors, which makers
do not publish, stay at the estimate 0.52); estimated rows follow the rules
of :func:`estimate_internal_geometry`.  Where the real geometry is known
(from the maker or by measurement), give it in the configuration: any
geometry key overrides the table.

Estimation rules (for dimension series 02 and 03):

* pitch diameter ``d_m = (d + D) / 2``;
* deep-groove ball bearings (62xx, 63xx): ball diameter ``D_w = 0.3 (D - d)``
  (60 % of the ring section height), ``Z = round(0.6 pi d_m / D_w)``
  (the ball complement of a Conrad-assembled bearing fills about 60 % of
  the pitch circle), groove curvature factors ``f_i = f_o = 0.52``;
* cylindrical roller bearings (NU2xx, NU3xx): roller diameter
  ``D_w = 0.25 (D - d)``, effective length ``l = 0.6 B``,
  ``Z = floor(pi d_m / (1.3 D_w))`` (cage bars take about 30 % of the pitch).

For the SKF 6205 and 6203 of the Case Western Reserve University bearing
data set (published: 9 balls of 7.94 mm on 39.04 mm; 8 balls of 6.75 mm on
28.50 mm) the rules would give 9 balls of 8.10 mm on 38.5 mm and 8 balls of
6.90 mm on 28.5 mm; for the 6312 (published: 8 balls of 22.225 mm on
96.987 mm) 9 balls of 21 mm on 95 mm, one ball too many and 5.5 % too small.
These three rows are ``published`` (sources in the table, docs/bearing.md).

The file is read by the one strict CSV reader (:mod:`rbh.tables`); cells
that do not apply to a row's element type (``f_inner`` of a roller bearing)
hold ``-``.
"""

from __future__ import annotations

import math
from functools import lru_cache
from importlib import resources

from ..errors import InputError
from ..tables import read_csv_table

__all__ = ["COLUMNS", "designations", "estimate_internal_geometry", "lookup", "TABLE_FILE"]

TABLE_FILE = "bearings.csv"

#: The rules, as stated in outputs.
RULES = {
    "ball": "d_m = (d + D)/2, D_w = 0.3 (D - d), Z = round(0.6 pi d_m / D_w), f_i = f_o = 0.52",
    "roller": "d_m = (d + D)/2, D_w = 0.25 (D - d), l = 0.6 B, Z = floor(pi d_m / (1.3 D_w))",
}


def estimate_internal_geometry(element: str, d: float, D: float, B: float) -> dict:
    """Internal geometry estimated from the boundary dimensions (any consistent length unit).

    Returns
    -------
    dict
        ``element_diameter``, ``pitch_diameter``, ``Z`` and, for balls,
        ``f_inner``, ``f_outer``; for rollers ``roller_length``.
    """
    dm = 0.5 * (d + D)
    if element == "ball":
        Dw = 0.3 * (D - d)
        return {
            "element_diameter": Dw,
            "pitch_diameter": dm,
            "Z": int(round(0.6 * math.pi * dm / Dw)),
            "f_inner": 0.52,
            "f_outer": 0.52,
        }
    if element == "roller":
        Dw = 0.25 * (D - d)
        return {
            "element_diameter": Dw,
            "pitch_diameter": dm,
            "Z": int(math.floor(math.pi * dm / (1.3 * Dw))),
            "roller_length": 0.6 * B,
        }
    raise ValueError(f"unknown element type {element!r}")


#: Columns of the table; ``-`` marks a cell that does not apply to the row's element type.
COLUMNS = (
    "designation",
    "type",
    "d_mm",
    "D_mm",
    "B_mm",
    "element_diameter_mm",
    "pitch_diameter_mm",
    "Z",
    "f_inner",
    "f_outer",
    "roller_length_mm",
    "internal_geometry",
    "source",
)
GEOMETRY_ORIGINS = ("published", "estimate")


@lru_cache(maxsize=1)
def designations() -> dict[str, dict]:
    """The built-in table: designation -> row (lengths in m, ``internal_geometry`` and ``source``)."""
    field = f"rbh/data/{TABLE_FILE}"
    with resources.as_file(resources.files("rbh.data").joinpath(TABLE_FILE)) as path:
        csv_table = read_csv_table(path, field)
    csv_table.require(COLUMNS)
    col = {c: csv_table.columns.index(c) for c in COLUMNS}
    table = {}
    for line, cells in zip(csv_table.lines, csv_table.rows, strict=True):
        row = {c: cells[j] for c, j in col.items()}

        def number(name, scale=1.0, row=row, line=line):
            try:
                return float(row[name]) * scale
            except ValueError:
                raise InputError(f"{field}:line {line}:{name}", row[name], "a number") from None

        mm = 1e-3
        if row["type"] not in ("ball", "roller"):
            raise InputError(f"{field}:line {line}:type", row["type"], "'ball' or 'roller'")
        if row["internal_geometry"] not in GEOMETRY_ORIGINS:
            raise InputError(
                f"{field}:line {line}:internal_geometry",
                row["internal_geometry"],
                "one of " + ", ".join(GEOMETRY_ORIGINS),
            )
        entry = {
            "designation": row["designation"],
            "element": row["type"],
            "d": number("d_mm", mm),
            "D": number("D_mm", mm),
            "B": number("B_mm", mm),
            "element_diameter": number("element_diameter_mm", mm),
            "pitch_diameter": number("pitch_diameter_mm", mm),
            "Z": int(number("Z")),
            "internal_geometry": row["internal_geometry"],
            "source": row["source"],
        }
        if row["type"] == "ball":
            entry["f_inner"] = number("f_inner")
            entry["f_outer"] = number("f_outer")
        else:
            entry["roller_length"] = number("roller_length_mm", mm)
        table[row["designation"].upper()] = entry
    return table


def lookup(designation: str, field: str = "bearing.designation") -> dict:
    """The table row of a designation such as ``"6312"`` or ``"NU 212"`` (case and spaces ignored)."""
    key = str(designation).upper().replace(" ", "")
    table = designations()
    if key not in table:
        raise InputError(field, designation, "a designation of the built-in table (" + ", ".join(table) + ")")
    return dict(table[key])
