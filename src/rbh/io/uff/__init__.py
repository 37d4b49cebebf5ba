"""UFF (universal file) dataset 58: FRFs and time records, ASCII and binary (58b), via pyuff.

Reading
-------
:func:`read_uff` returns the FRFs (function type 4, with the coherence of
type 6 attached to the FRF with the same response/reference) and the time
records (type 1) of a file.  Node, direction and unit information is kept:

* the kind of an FRF follows from its ordinate (numerator) data type:
  8 displacement -> receptance, 11 velocity -> mobility, 12 acceleration ->
  accelerance; the denominator must be a force (13) or unspecified;
* values are converted to SI using the units dataset 164 when present
  (divide by its length / force factors) and the axis unit labels when they
  are given (``m/s2``, ``g``, ``mm``...), else SI is assumed;
* a negative direction code (e.g. -2 = -Y) flips the sign when the FRF is
  mapped onto a model DOF (:func:`rbh.identify.measured.apply_mapping`).

Binary 58b files from lab systems often differ from the specification in
small ways: CR/LF line ends, a line break between the binary block and the
closing ``-1``, a byte count that disagrees with the data, single precision,
big-endian data.  Before pyuff parses such a file it is normalised (:mod:`~rbh.io.uff.binary58`):
each 58b block is cut by the *record* structure (its value count and
precision from record 7), not by searching for ``-1`` (which binary data may
contain), and rewritten exactly as the specification says.

Writing
-------
:func:`write_frf_uff` and :func:`write_time_uff` write one dataset 58 per
FRF (plus one for its coherence) or per channel, preceded by a units
dataset 164 (SI), in ASCII or binary.  Files are written to a temporary
file and renamed into place.  pyuff's binary writer records half the true
byte count for complex data (issue ladisk/pyuff#91); the count is corrected
after writing.  It also leaves a file handle open per binary dataset (pyuff
2.5: ``_write58`` reopens the file in text mode for the closing ``-1`` and
never closes that handle); :func:`~rbh.io.uff.writer._closing_pyuff_handles` closes it.

Where each part lives: :mod:`~rbh.io.uff.reader`, :mod:`~rbh.io.uff.writer`,
:mod:`~rbh.io.uff.codes` (data types and unit labels, both ways) and
:mod:`~rbh.io.uff.binary58` (the 58b normalisation).  This package
re-exports their public names.
"""

from __future__ import annotations

from ...frfdata import FRFData, kind_power
from .codes import DEFAULT_NODES
from .reader import TimeChannel, read_uff
from .writer import write_frf_uff, write_time_uff

MeasuredFRF = FRFData

__all__ = ["DEFAULT_NODES", "TimeChannel", "read_uff", "write_frf_uff", "write_time_uff"]


def frf_kind_power(kind: str) -> int:  # re-exported for convenience
    return kind_power(kind)
