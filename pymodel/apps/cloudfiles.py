"""Point-cloud files checked before they are trusted.

open3d reads PLY and PCD well, but it trusts their headers: a binary PLY cut off mid-body comes back
zero-filled, an ASCII one with fewer rows than its header comes back with uninitialised memory, and
its XYZ reader skips rows it cannot parse. So every file is checked here first, against its own
header, and open3d's result is checked after (pymodel.apps.io):

* PLY (ASCII and binary, either byte order): the header's grammar, the vertex element with scalar
  x, y, z, every property's type, and the body against the header: every element's rows (ASCII) or
  bytes (binary) present, and for a file whose last element is the vertex list, no more than that.
* PCD: FIELDS with x, y, z; SIZE, TYPE and COUNT of one entry per field and legal together; WIDTH x
  HEIGHT = POINTS; DATA ascii, binary or binary_compressed; the body against POINTS (rows, bytes, or
  the compressed block's sizes).
* XYZ, XYZN, XYZRGB, PTS: parsed here, every row: a row that is not all numbers, or has fewer than
  the format's columns, is an error naming its line, unless the caller asks to skip bad rows.

Each check raises InputError with one line that names the file and what is wrong.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError

PLY_NP = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2", "ushort": "u2",
    "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4",
    "double": "f8", "float64": "f8",
}
PLY_TYPES = {name: np.dtype(code).itemsize for name, code in PLY_NP.items()}  # bytes per value
PLY_FORMATS = ("ascii", "binary_little_endian", "binary_big_endian")
MAX_HEADER = 1 << 16


def _split_header(data: bytes, end: bytes, what: str) -> tuple[list[str], int]:
    """The header's lines and the body's offset; ``end`` is the header's last keyword line."""
    head = data[:MAX_HEADER]
    try:
        text = head.decode("ascii")
    except UnicodeDecodeError:
        # the body may be binary: decode only up to the end keyword
        i = head.find(end)
        if i < 0:
            raise InputError(f"{what}: no '{end.decode()}' line in the first {MAX_HEADER} bytes") from None
        text = head[: head.find(b"\n", i) + 1 or len(head)].decode("ascii", errors="replace")
    lines, pos = [], 0
    for raw in text.splitlines(keepends=True):
        pos += len(raw)
        line = raw.strip()
        lines.append(line)
        if line.split()[:1] == [end.decode()]:
            return lines, pos
    raise InputError(f"{what}: the header never ends (no '{end.decode()}' line)")


# ------------------------------------------------------------------ PLY
class _Element:
    def __init__(self, name: str, count: int):
        self.name, self.count = name, count
        self.props: list[tuple[str, str, str | None]] = []  # (name, type, list count type or None)

    @property
    def fixed(self) -> bool:
        return all(p[2] is None for p in self.props)

    @property
    def row_bytes(self) -> int:
        return sum(PLY_TYPES[p[1]] for p in self.props)


def ply_header(data: bytes, what: str) -> tuple[str, list[_Element], int]:
    """(format, elements, body offset) of a PLY file's bytes; raises InputError."""
    if not data.startswith(b"ply"):
        raise InputError(f"{what}: not a PLY file (it does not start with 'ply')")
    lines, body = _split_header(data, b"end_header", what)
    fmt, elems = None, []
    for n, line in enumerate(lines[1:-1], start=2):
        tok = line.split()
        if not tok or tok[0] in ("comment", "obj_info"):
            continue
        if tok[0] == "format":
            if len(tok) != 3 or tok[1] not in PLY_FORMATS:
                raise InputError(f"{what}: header line {n}: unknown format {line!r}")
            fmt = tok[1]
        elif tok[0] == "element":
            if len(tok) != 3 or not tok[2].isdigit():
                raise InputError(f"{what}: header line {n}: expected 'element NAME COUNT', got {line!r}")
            elems.append(_Element(tok[1], int(tok[2])))
        elif tok[0] == "property":
            if not elems:
                raise InputError(f"{what}: header line {n}: a property before any element")
            if len(tok) == 5 and tok[1] == "list":
                if tok[2] not in PLY_TYPES or tok[3] not in PLY_TYPES:
                    raise InputError(f"{what}: header line {n}: unknown property type in {line!r}")
                elems[-1].props.append((tok[4], tok[3], tok[2]))
            elif len(tok) == 3 and tok[1] in PLY_TYPES:
                elems[-1].props.append((tok[2], tok[1], None))
            else:
                raise InputError(f"{what}: header line {n}: unknown property {line!r}")
        else:
            raise InputError(f"{what}: header line {n}: unknown keyword {tok[0]!r}")
    if fmt is None:
        raise InputError(f"{what}: the PLY header has no format line")
    vert = [e for e in elems if e.name == "vertex"]
    if len(vert) != 1:
        raise InputError(f"{what}: expected one 'element vertex', found {len(vert)}")
    names = {p[0]: p for p in vert[0].props}
    for axis in "xyz":
        if axis not in names:
            raise InputError(f"{what}: the vertex element has no property {axis!r}")
        if names[axis][2] is not None:
            raise InputError(f"{what}: vertex property {axis!r} is a list")
    return fmt, elems, body


def check_ply(data: bytes, what: str) -> int:
    """Check a PLY file's body against its header; returns the vertex count."""
    fmt, elems, off = ply_header(data, what)
    body = data[off:]
    nvert = next(e.count for e in elems if e.name == "vertex")
    if fmt == "ascii":
        rows = body.split(b"\n")
        i = 0
        for e in elems:
            for r in range(e.count):
                while i < len(rows) and not rows[i].strip():
                    i += 1
                if i >= len(rows):
                    raise InputError(f"{what}: the header says {e.count} {e.name} rows, the body ends after {r}"
                                     " (truncated?)")
                tok = rows[i].split()
                if e.fixed and len(tok) != len(e.props):
                    raise InputError(f"{what}: {e.name} row {r + 1}: expected {len(e.props)} values, "
                                     f"got {len(tok)}")
                if e.name == "vertex":
                    try:
                        [float(t) for t in tok]
                    except ValueError:
                        raise InputError(f"{what}: vertex row {r + 1} is not numbers: "
                                         f"{rows[i][:60].decode(errors='replace')!r}") from None
                i += 1
        return nvert
    # binary: walk the elements up to the vertex list; the rest only where it is fixed-size
    end = "<" if fmt == "binary_little_endian" else ">"
    pos = 0
    for idx, e in enumerate(elems):
        if e.fixed:
            need = e.count * e.row_bytes
            if pos + need > len(body):
                have = max(len(body) - pos, 0) // max(e.row_bytes, 1)
                raise InputError(f"{what}: the header says {e.count} {e.name} records ({need} bytes), the body "
                                 f"holds {have} (truncated?)")
            pos += need
        else:
            if e.name == "vertex" or any(x.name == "vertex" for x in elems[idx + 1:]):
                pos = _walk_list_element(body, pos, e, end, what)
            else:
                return nvert  # a face list after the vertices: open3d reads only the vertices
    if len(body) - pos > 0 and elems[-1].name == "vertex":
        extra = (len(body) - pos) // max(elems[-1].row_bytes, 1)
        if extra:
            raise InputError(f"{what}: the header says {nvert} vertices, the body holds {nvert + extra} or more")
    return nvert


def _walk_list_element(body: bytes, pos: int, e: _Element, end: str, what: str) -> int:
    for r in range(e.count):
        for _name, typ, ctyp in e.props:
            if ctyp is None:
                pos += PLY_TYPES[typ]
                continue
            if pos + PLY_TYPES[ctyp] > len(body):
                raise InputError(f"{what}: {e.name} record {r + 1}: the body ends (truncated?)")
            cnt = int(np.frombuffer(body, dtype=end + PLY_NP[ctyp], count=1, offset=pos)[0])
            pos += PLY_TYPES[ctyp] + cnt * PLY_TYPES[typ]
        if pos > len(body):
            raise InputError(f"{what}: {e.name} record {r + 1}: the body ends (truncated?)")
    return pos


# ------------------------------------------------------------------ PCD
PCD_SIZES = {"F": (4, 8), "I": (1, 2, 4, 8), "U": (1, 2, 4, 8)}


def check_pcd(data: bytes, what: str) -> int:
    """Check a PCD file's header and body; returns POINTS."""
    lines, off = _split_header(data, b"DATA", what)
    hdr: dict[str, list[str]] = {}
    for n, line in enumerate(lines, start=1):
        if not line or line.startswith("#"):
            continue
        tok = line.split()
        if tok[0] not in ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT",
                          "POINTS", "DATA"):
            raise InputError(f"{what}: header line {n}: unknown PCD keyword {tok[0]!r}")
        hdr[tok[0]] = tok[1:]
    for key in ("FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "DATA"):
        if key not in hdr:
            raise InputError(f"{what}: the PCD header has no {key} line")
    fields = hdr["FIELDS"]
    count = hdr.get("COUNT", ["1"] * len(fields))
    if not (len(hdr["SIZE"]) == len(hdr["TYPE"]) == len(count) == len(fields)):
        raise InputError(f"{what}: FIELDS, SIZE, TYPE and COUNT must have one entry per field "
                         f"({len(fields)}, {len(hdr['SIZE'])}, {len(hdr['TYPE'])}, {len(count)})")
    for axis in "xyz":
        if axis not in fields:
            raise InputError(f"{what}: FIELDS has no {axis!r}")
    try:
        sizes, counts = [int(s) for s in hdr["SIZE"]], [int(c) for c in count]
        width, height = int(hdr["WIDTH"][0]), int(hdr["HEIGHT"][0])
        points = int(hdr["POINTS"][0]) if "POINTS" in hdr else width * height
    except (ValueError, IndexError):
        raise InputError(f"{what}: SIZE, COUNT, WIDTH, HEIGHT and POINTS must be integers") from None
    for f, t, s, c in zip(fields, hdr["TYPE"], sizes, counts, strict=True):
        if t not in PCD_SIZES or s not in PCD_SIZES[t] or c < 1:
            raise InputError(f"{what}: field {f!r}: TYPE {t} SIZE {s} COUNT {c} is not a legal combination")
    if width < 0 or height < 0 or points < 0 or width * height != points:
        raise InputError(f"{what}: WIDTH x HEIGHT = {width} x {height} does not equal POINTS = {points}")
    kind = hdr["DATA"][0] if hdr["DATA"] else ""
    body = data[off:]
    row = sum(s * c for s, c in zip(sizes, counts, strict=True))
    if kind == "ascii":
        rows = [r for r in body.split(b"\n") if r.strip()]
        if len(rows) != points:
            raise InputError(f"{what}: POINTS says {points}, the body has {len(rows)} rows")
        ncol = sum(counts)
        for i, r in enumerate(rows, start=1):
            tok = r.split()
            if len(tok) != ncol:
                raise InputError(f"{what}: point row {i}: expected {ncol} values, got {len(tok)}")
            try:
                [float(t) for t in tok]
            except ValueError:
                raise InputError(f"{what}: point row {i} is not numbers: {r[:60].decode(errors='replace')!r}") \
                    from None
    elif kind == "binary":
        if len(body) != points * row:
            raise InputError(f"{what}: POINTS says {points} ({points * row} bytes), the body has {len(body)} bytes"
                             + (" (truncated?)" if len(body) < points * row else ""))
    elif kind == "binary_compressed":
        if len(body) < 8:
            raise InputError(f"{what}: the compressed body has no size words (truncated?)")
        comp, raw = (int(v) for v in np.frombuffer(body, dtype="<u4", count=2))
        if raw != points * row:
            raise InputError(f"{what}: the compressed block unpacks to {raw} bytes, POINTS needs {points * row}")
        if len(body) < 8 + comp:
            raise InputError(f"{what}: the compressed block needs {comp} bytes, the body has {len(body) - 8}"
                             " (truncated?)")
    else:
        raise InputError(f"{what}: DATA must be ascii, binary or binary_compressed, got {kind!r}")
    return points


# ------------------------------------------------------------------ XYZ family
XYZ_COLUMNS = {".xyz": 3, ".xyzn": 6, ".xyzrgb": 6, ".pts": 3}


def read_xyz(data: bytes, ext: str, what: str, skip_bad_rows: bool = False) -> tuple[np.ndarray, int]:
    """Rows of numbers, the first three x y z; (points, rows skipped). A .pts file may start with its
    point count on a line of its own (then the rows must match it). '#' starts a comment."""
    need = XYZ_COLUMNS[ext]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{what}: not a text file") from None
    rows, skipped, declared = [], 0, None
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        tok = line.replace(",", " ").split()
        if ext == ".pts" and declared is None and not rows and len(tok) == 1 and tok[0].isdigit():
            declared = int(tok[0])
            continue
        try:
            vals = [float(t) for t in tok]
            ok = len(vals) >= need
        except ValueError:
            ok = False
        if not ok:
            if skip_bad_rows:
                skipped += 1
                continue
            raise InputError(f"{what}: line {n}: expected at least {need} numbers, got {raw.strip()[:60]!r} "
                             "(--skip-bad-rows skips such rows)")
        rows.append(vals[:3])
    if declared is not None and declared != len(rows) + skipped:
        raise InputError(f"{what}: the first line declares {declared} points, the file has {len(rows) + skipped} rows")
    return np.asarray(rows, dtype=np.float64).reshape(-1, 3), skipped
