"""Binary UFF datasets (58b) rewritten exactly as the specification says, before pyuff parses them.

Lab systems' 58b files often differ from the specification in small ways:
CR/LF line ends, a line break between the binary block and the closing
``-1``, a byte count that disagrees with the data, single precision,
big-endian data.  :func:`_normalise` cuts each 58b block by its *record*
structure (the value count and precision of record 7), not by searching for
``-1`` (which binary data may contain), and rewrites its header; other
datasets pass unchanged.  The writer uses it to correct the byte counts
pyuff writes.
"""

from __future__ import annotations

import re
import warnings

from ...errors import DataWarning


def _split_lines(data: bytes, pos: int, count: int) -> tuple[list[bytes], int]:
    """``count`` lines from ``pos`` (LF, CR LF or CR ends); returns them without ends and the new position."""
    lines = []
    for _ in range(count):
        m = re.compile(rb"\r\n|\n|\r").search(data, pos)
        if m is None:
            raise ValueError("the file ends inside a dataset header")
        lines.append(data[pos : m.start()])
        pos = m.end()
    return lines, pos


_CLOSE = re.compile(rb"[\r\n \t]*-1[ \t]*(\r\n|\n|\r|$)")


def _normalise(data: bytes) -> bytes:
    """Rewrite 58b blocks exactly as specified (see the module notes); other blocks unchanged."""
    out = []
    pos = 0
    number = 0
    delim = re.compile(rb"^[ \t]*-1[ \t]*(\r\n|\n|\r)", re.M)
    while True:
        m = delim.search(data, pos)
        if m is None:
            break
        start = m.end()
        head, after = _split_lines(data, start, 1)
        head = head[0]
        kind = head[:7].strip()
        number += 1
        if kind.lower() == b"58b":
            try:
                lines, body = _split_lines(data, after, 11)
            except ValueError:
                raise ValueError(f"dataset {number} (58b) is cut off inside its header: a truncated file") from None
            name = f"dataset {number} (58b, {lines[0].decode('latin-1').strip()!r})"
            rec7 = lines[6].split()
            ord_type, num_pts, even = int(rec7[0]), int(rec7[1]), int(rec7[2])
            size = 4 if ord_type in (2, 5) else 8
            per = (2 if ord_type in (5, 6) else 1) + (0 if even else 1)  # values per point (x, re, im)
            nbytes = num_pts * per * size
            fields = head.decode("latin-1").split()
            is_b = bool(fields) and fields[0].lower() == "58b"
            bo = int(fields[1]) if is_b and len(fields) > 1 else 1
            fp = int(fields[2]) if is_b and len(fields) > 2 else 2
            declared = int(fields[4]) if is_b and len(fields) > 4 else nbytes
            if declared != nbytes:
                warnings.warn(
                    f"UFF 58b: header declares {declared} bytes, the record layout gives {nbytes}; using the layout",
                    DataWarning,
                    stacklevel=4,  # at the call of read_uff (via _read_raw); the writer's own use ignores it
                )
            payload = data[body : body + nbytes]
            if len(payload) != nbytes:
                raise ValueError(
                    f"{name} holds {len(payload)} bytes of {nbytes}: the file ends inside it (a truncated file)"
                )
            header = "    -1\n" + "%6i" % 58 + "b%6i%6i%12i%12i%6i%6i%12i%12i\n" % (bo, fp, 11, nbytes, 0, 0, 0, 0)
            out.append(header.encode("latin-1") + b"\n".join(lines) + b"\n" + payload + b"    -1\n")
            end = _CLOSE.match(data, body + nbytes)
            if end is None:
                raise ValueError(f"{name}: its data is not followed by the closing -1")
            pos = end.end()
        else:
            end = delim.search(data, after)
            if end is None:
                raise ValueError(
                    f"dataset {number} ({kind.decode('latin-1')}) has no closing -1: the file ends "
                    "inside it (a truncated file)"
                )
            out.append(data[m.start() : end.end()].replace(b"\r\n", b"\n"))
            pos = end.end()
    return b"".join(out)
