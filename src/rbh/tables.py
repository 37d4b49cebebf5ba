"""Small CSV tables given by the user (coefficients over frequency, DMA isotherms): one strict reader.

The format:

* UTF-8 text; a byte-order mark (as spreadsheet programs write) is dropped;
* blank lines and lines whose first non-blank character is ``#`` are comments;
* the first other line is the header: column names, unique and non-empty
  (surrounding spaces are dropped);
* every data line has exactly as many cells as the header, none empty;
* at least one data line.

Every problem is an :class:`~rbh.errors.InputError` naming the file (and the
line and column for a bad cell).  Cells are numbers in SI or quantities with
units (``"60 MPa"``), parsed by :meth:`CsvTable.quantities`.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .units import parse_quantity

__all__ = ["CsvTable", "read_csv_table"]


@dataclass(frozen=True)
class CsvTable:
    """A CSV table read by :func:`read_csv_table`.

    Attributes
    ----------
    path : Path
    field : str
        The configuration field that named the file (for messages).
    columns : tuple of str
        Column names, in file order.
    lines : tuple of int
        File line number (1-based) of each data row.
    rows : tuple of tuple of str
        The cells of each data row, stripped.
    comments : tuple of str
        The ``#`` comment lines, in file order (stripped of surrounding blanks).
    """

    path: Path
    field: str
    columns: tuple[str, ...]
    lines: tuple[int, ...]
    rows: tuple[tuple[str, ...], ...]
    comments: tuple[str, ...] = ()

    def require(self, needed, description: str | None = None) -> None:
        """Refuse a table that lacks one of the columns ``needed``."""
        missing = [c for c in needed if c not in self.columns]
        if missing:
            want = description or "a CSV with columns " + ", ".join(map(repr, needed))
            raise InputError(self.field, str(self.path), f"{want} (found {_header(self.columns)})")

    def numbers(self) -> np.ndarray:
        """All cells as plain numbers, shape (rows, columns); a cell that is not a number is refused by line."""
        try:
            return np.array(self.rows, dtype=float).reshape(len(self.rows), len(self.columns))
        except ValueError:
            for line, row in zip(self.lines, self.rows, strict=True):
                for c, cell in zip(self.columns, row, strict=True):
                    try:
                        float(cell)
                    except ValueError:
                        raise InputError(f"{self.field}:line {line}:{c}", cell, "a number") from None
            raise

    def quantities(self, column: str, dimension: str, **checks) -> np.ndarray:
        """The cells of ``column`` as SI values of ``dimension`` (``checks``: as :func:`parse_quantity`)."""
        self.require([column])
        j = self.columns.index(column)
        return np.array(
            [
                parse_quantity(row[j], f"{self.field}:line {line}:{column}", dimension, **checks)
                for line, row in zip(self.lines, self.rows, strict=True)
            ],
            dtype=float,
        )


#: what an error shows instead of a line of the file: a table named in a config may be any file on disk,
#: and its contents are not the error's to print
_NOT_SHOWN = "(line not shown)"
_NAME = re.compile(r"^[\w .\[\]/^*()+-]{1,40}$")


def _shown(name: str) -> str:
    """A column name as an error shows it: only if it looks like one."""
    return repr(name) if _NAME.match(name) else "a column"


def _header(columns) -> str:
    if all(_NAME.match(c) for c in columns):
        return str(list(columns))
    return f"{len(columns)} columns, not shown: they do not look like column names"


def read_csv_table(path, field: str) -> CsvTable:
    """Read a CSV table (see the module notes for the format).

    Parameters
    ----------
    path : str or Path
        The file.
    field : str
        The configuration field that named it, e.g. ``"bearing.c.file"``.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(field, str(path), f"a UTF-8 text CSV file (byte {exc.start}: {exc.reason})") from None
    except OSError as exc:
        raise InputError(field, str(path), f"a readable CSV file ({exc.strerror or exc})") from None
    header: tuple[str, ...] | None = None
    lines, rows, comments = [], [], []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        if line.lstrip().startswith("#"):
            comments.append(line.strip())
            continue
        try:
            cells = tuple(c.strip() for c in next(csv.reader([line], strict=True)))
        except csv.Error as exc:
            raise InputError(f"{field}:line {number}", _NOT_SHOWN, f"a CSV line ({exc})") from None
        if header is None:
            if any(not c for c in cells):
                raise InputError(f"{field}:line {number}", _NOT_SHOWN, "a header of non-empty column names")
            duplicate = next((c for c in cells if cells.count(c) > 1), None)
            if duplicate is not None:
                raise InputError(
                    f"{field}:line {number}", _NOT_SHOWN, f"unique column names ({_shown(duplicate)} twice)"
                )
            header = cells
            continue
        if len(cells) != len(header):
            raise InputError(
                f"{field}:line {number}",
                _NOT_SHOWN,
                f"{len(header)} cells, one per column of the header {_header(header)} (got {len(cells)})",
            )
        empty = next((c for c, v in zip(header, cells, strict=True) if not v), None)
        if empty is not None:
            raise InputError(f"{field}:line {number}:{_shown(empty)}", _NOT_SHOWN, "a value in every cell")
        lines.append(number)
        rows.append(cells)
    if header is None or not rows:
        raise InputError(field, str(path), "a CSV file with a header line and at least one data line")
    return CsvTable(path, field, header, tuple(lines), tuple(rows), tuple(comments))
