"""Point-cloud files checked before they are trusted, then read by name.

Every file is checked here first, against its own header, so that a reader never sees a file whose
body disagrees with it; then the coordinates are read *by property name*, whatever their order,
scalar type and byte order, by a well-kept library (plyfile for PLY, pypcd4 for PCD, laspy for
LAS/LAZ), and the count read is checked against the header:

* PLY (ASCII and binary, either byte order): the header's grammar, the vertex element with scalar
  x, y, z, every property's type, no element or property named twice, and the body against the
  header: every element's rows (ASCII) or bytes (binary) present, and no more than the header
  declares (an ASCII file with extra rows, a binary one with extra bytes after a fixed-size last
  element, is refused). Read by plyfile: x, y, z are picked by name from any order, any PLY scalar
  type, around other properties and elements.
* PCD: FIELDS with x, y, z (each COUNT 1); SIZE, TYPE and COUNT of one entry per field and legal
  together; no field named twice (except PCL's '_' padding); WIDTH x HEIGHT = POINTS; DATA ascii,
  binary or binary_compressed; the body against POINTS (rows and their value counts, bytes, or the
  compressed block's sizes). Read by pypcd4, by field name, every SIZE/TYPE/COUNT.
* LAS/LAZ: read by laspy (LAZ through its lazrs backend); coordinates are the stored integers scaled
  and offset as the header says, in float64; the header's point count must equal the records read.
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
    names = [e.name for e in elems]
    if len(set(names)) != len(names):
        raise InputError(f"{what}: an element is declared twice ({', '.join(names)})")
    for e in elems:
        pn = [q[0] for q in e.props]
        if len(set(pn)) != len(pn):
            dup = next(n for n in pn if pn.count(n) > 1)
            raise InputError(f"{what}: element {e.name!r} declares property {dup!r} twice")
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
    return _ply_layout(data, what)[0]


def _ply_layout(data: bytes, what: str) -> tuple[int, str, _Element, bytes | np.ndarray]:
    """Check a PLY file's body against its header: (vertex count, format, the vertex element, the
    vertex element's values (ASCII without list properties: (N, properties) float64, as written) or
    its bytes (its rows or records))."""
    fmt, elems, off = ply_header(data, what)
    body = data[off:]
    vert = next(e for e in elems if e.name == "vertex")
    if fmt == "ascii":
        rows = body.split(b"\n")
        i, vrows, vals = 0, [], []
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
                if e is vert:
                    try:
                        vals.append([float(t) for t in tok])
                    except ValueError:
                        raise InputError(f"{what}: vertex row {r + 1} is not numbers: "
                                         f"{rows[i][:60].decode(errors='replace')!r}") from None
                    vrows.append(rows[i])
                i += 1
        if body.rstrip(b" \t\r") and not body.rstrip(b" \t\r").endswith(b"\n"):
            raise InputError(f"{what}: the last row has no end of line (cut off in the middle of a number?)")
        extra = sum(1 for row in rows[i:] if row.strip())
        if extra:
            raise InputError(f"{what}: the body has {extra} row(s) more than the header declares "
                             f"({', '.join(f'{e.count} {e.name}' for e in elems)})")
        if vert.fixed:  # ASCII values as written, in float64 (not rounded to the declared type)
            return vert.count, fmt, vert, np.asarray(vals, np.float64).reshape(vert.count, len(vert.props))
        return vert.count, fmt, vert, b"\n".join(vrows) + b"\n"
    # binary: walk every element (a miscounted vertex list would otherwise eat into the next element's bytes)
    end = "<" if fmt == "binary_little_endian" else ">"
    pos, span = 0, None
    for e in elems:
        before = pos
        if e.fixed:
            need = e.count * e.row_bytes
            if pos + need > len(body):
                have = max(len(body) - pos, 0) // max(e.row_bytes, 1)
                raise InputError(f"{what}: the header says {e.count} {e.name} records ({need} bytes), the body "
                                 f"holds {have} (truncated?)")
            pos += need
        else:
            pos = _walk_list_element(body, pos, e, end, what)
        if e is vert:
            span = (before, pos)
    last = elems[-1]
    least = last.row_bytes if last.fixed else sum(PLY_TYPES[c or t] for _n, t, c in last.props)
    if len(body) - pos >= max(least, 1):
        raise InputError(f"{what}: the body holds {len(body) - pos} bytes more than the header declares "
                         f"({', '.join(f'{e.count} {e.name}' for e in elems)})")
    return vert.count, fmt, vert, body[span[0]:span[1]]


def read_ply(data: bytes, what: str) -> np.ndarray:
    """A PLY file's vertices, (N, 3) float64, x, y, z by name (checked first: :func:`check_ply`).
    ASCII values are taken as written (the checked rows, in float64, as open3d reads them); binary
    vertices are read by plyfile from a file of the vertex element alone (the checked bytes), so
    other elements cost nothing and cannot shift the vertices."""
    import io

    from plyfile import PlyData, PlyParseError

    nvert, fmt, vert, vbytes = _ply_layout(data, what)
    if isinstance(vbytes, np.ndarray):
        names = [q[0] for q in vert.props]
        return vbytes[:, [names.index(a) for a in "xyz"]].copy()
    props = "".join(f"property list {c} {t} {n}\n" if c else f"property {t} {n}\n" for n, t, c in vert.props)
    head = f"ply\nformat {fmt} 1.0\nelement vertex {nvert}\n{props}end_header\n".encode()
    try:
        v = PlyData.read(io.BytesIO(head + vbytes), mmap=False)["vertex"]
        pts = np.column_stack([np.asarray(v[a], dtype=np.float64) for a in "xyz"]) if nvert else np.zeros((0, 3))
    except (PlyParseError, ValueError, IndexError, KeyError) as exc:
        raise InputError(f"{what}: the vertex data cannot be read ({str(exc).splitlines()[0][:80]})") from None
    if pts.shape != (nvert, 3):
        raise InputError(f"{what}: the header declares {nvert} vertices, {pts.shape[0]} were read")
    return pts


def _walk_list_element(body: bytes, pos: int, e: _Element, end: str, what: str) -> int:
    """The offset after element ``e``'s records (their list lengths read from the body). Records of
    one size throughout (a triangle mesh's faces) are checked at once; others one by one."""
    if e.count == 0:
        return pos
    lists = [i for i, q in enumerate(e.props) if q[2] is not None]
    if len(lists) == 1:  # one list property: if the records are all as long as the first, check it at once
        li, ctyp = lists[0], e.props[lists[0]][2]
        size = _record_size(body, pos, e, end, what)
        if pos + size * e.count <= len(body):
            lead = sum(PLY_TYPES[t] for _n, t, _c in e.props[:li])  # the list length's offset in a record
            recs = np.frombuffer(body, dtype=np.uint8, count=size * e.count, offset=pos).reshape(e.count, size)
            cnt = recs[:, lead:lead + PLY_TYPES[ctyp]].copy().view(end + PLY_NP[ctyp])[:, 0]
            if np.all(cnt == cnt[0]):  # every record then has the first's size, by induction over records
                return pos + size * e.count
    for r in range(e.count):
        pos += _record_size(body, pos, e, end, what, r)
    return pos


def _record_size(body: bytes, pos: int, e: _Element, end: str, what: str, r: int = 0) -> int:
    """The size in bytes of element ``e``'s record at ``pos`` (its list lengths read from the body)."""
    start = pos
    for _name, typ, ctyp in e.props:
        if ctyp is None:
            pos += PLY_TYPES[typ]
            continue
        if pos + PLY_TYPES[ctyp] > len(body):
            raise InputError(f"{what}: {e.name} record {r + 1}: the body ends (truncated?)")
        cnt = int(np.frombuffer(body, dtype=end + PLY_NP[ctyp], count=1, offset=pos)[0])
        if cnt < 0:
            raise InputError(f"{what}: {e.name} record {r + 1}: a negative list length")
        pos += PLY_TYPES[ctyp] + cnt * PLY_TYPES[typ]
    if pos > len(body):
        raise InputError(f"{what}: {e.name} record {r + 1}: the body ends (truncated?)")
    return pos - start


# ------------------------------------------------------------------ PCD
PCD_SIZES = {"F": (4, 8), "I": (1, 2, 4, 8), "U": (1, 2, 4, 8)}


def check_pcd(data: bytes, what: str) -> int:
    """Check a PCD file's header and body; returns POINTS."""
    return _pcd_layout(data, what)["points"]


def _pcd_layout(data: bytes, what: str) -> dict:
    """Check a PCD file's header and body: the header's values (fields, sizes, types, counts, width,
    height, points, kind), the body and, for ASCII, its rows as float64 (points, values)."""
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
    named = [f for f in fields if f != "_"]  # '_' is PCL's padding field, legal any number of times
    if len(set(named)) != len(named):
        dup = next(f for f in named if named.count(f) > 1)
        raise InputError(f"{what}: FIELDS names {dup!r} twice")
    try:
        sizes, counts = [int(s) for s in hdr["SIZE"]], [int(c) for c in count]
        width, height = int(hdr["WIDTH"][0]), int(hdr["HEIGHT"][0])
        points = int(hdr["POINTS"][0]) if "POINTS" in hdr else width * height
    except (ValueError, IndexError):
        raise InputError(f"{what}: SIZE, COUNT, WIDTH, HEIGHT and POINTS must be integers") from None
    for f, t, s, c in zip(fields, hdr["TYPE"], sizes, counts, strict=True):
        if t not in PCD_SIZES or s not in PCD_SIZES[t] or c < 1:
            raise InputError(f"{what}: field {f!r}: TYPE {t} SIZE {s} COUNT {c} is not a legal combination")
    for axis in "xyz":
        if counts[fields.index(axis)] != 1:
            raise InputError(f"{what}: field {axis!r} has COUNT {counts[fields.index(axis)]}; a coordinate is "
                             "one value")
    if width < 0 or height < 0 or points < 0 or width * height != points:
        raise InputError(f"{what}: WIDTH x HEIGHT = {width} x {height} does not equal POINTS = {points}")
    kind = hdr["DATA"][0] if hdr["DATA"] else ""
    body = data[off:]
    row = sum(s * c for s, c in zip(sizes, counts, strict=True))
    if kind == "ascii":
        if body.rstrip(b" \t\r") and not body.rstrip(b" \t\r").endswith(b"\n"):
            raise InputError(f"{what}: the last row has no end of line (cut off in the middle of a number?)")
        rows = [r for r in body.split(b"\n") if r.strip()]
        if len(rows) != points:
            raise InputError(f"{what}: POINTS says {points}, the body has {len(rows)} rows")
        ncol = sum(counts)
        values = np.empty((points, ncol))
        for i, r in enumerate(rows, start=1):
            tok = r.split()
            if len(tok) != ncol:
                raise InputError(f"{what}: point row {i}: expected {ncol} values, got {len(tok)}")
            try:
                values[i - 1] = [float(t) for t in tok]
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
    return dict(points=points, fields=fields, sizes=sizes, types=hdr["TYPE"], counts=counts, width=width,
                height=height, kind=kind, body=body, values=values if kind == "ascii" else None)


def read_pcd(data: bytes, what: str) -> np.ndarray:
    """A PCD file's points, (N, 3) float64, x, y, z by field name (checked first: :func:`check_pcd`).
    ASCII rows are the checked values; binary and binary_compressed bodies are read by pypcd4 under
    a header rebuilt from the checked one, so it sees exactly what was checked."""
    import io

    lay = _pcd_layout(data, what)
    n, fields, counts = lay["points"], lay["fields"], lay["counts"]
    if lay["kind"] == "ascii":
        col = np.cumsum([0, *counts])
        return np.column_stack([lay["values"][:, col[fields.index(a)]] for a in "xyz"]) if n else np.zeros((0, 3))
    from pypcd4 import PointCloud

    head = (f"VERSION 0.7\nFIELDS {' '.join(fields)}\nSIZE {' '.join(map(str, lay['sizes']))}\n"
            f"TYPE {' '.join(lay['types'])}\nCOUNT {' '.join(map(str, counts))}\nWIDTH {lay['width']}\n"
            f"HEIGHT {lay['height']}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {lay['kind']}\n").encode()
    try:
        pc = PointCloud.from_fileobj(io.BytesIO(head + lay["body"]))
        with np.errstate(invalid="ignore"):  # a NaN, as organized clouds hold, is checked by the caller
            pts = np.column_stack([np.asarray(pc.pc_data[a], np.float64) for a in "xyz"]) if n else np.zeros((0, 3))
    except Exception as exc:  # pypcd4 raises ValueError, RuntimeError (LZF) or pydantic's errors
        raise InputError(f"{what}: the point data cannot be read ({type(exc).__name__}: "
                         f"{str(exc).splitlines()[0][:80] if str(exc) else ''})") from None
    if pts.shape != (n, 3):
        raise InputError(f"{what}: POINTS says {n}, {pts.shape[0]} were read")
    return pts


# ------------------------------------------------------------------ LAS/LAZ
LAS_EXTS = (".las", ".laz")


def read_las(data: bytes, what: str) -> np.ndarray:
    """A LAS or LAZ file's points, (N, 3) float64 metres (or the file's unit): the stored integers
    times the header's scale plus its offset, computed in float64 by laspy. The header's point count
    must equal the records read (a truncated file is refused, not read short)."""
    import io

    import laspy

    if not data.startswith(b"LASF"):
        raise InputError(f"{what}: not a LAS/LAZ file (it does not start with 'LASF')")
    try:
        las = laspy.read(io.BytesIO(data))
        n_hdr = int(las.header.point_count)
        pts = np.column_stack([np.asarray(las.x, np.float64), np.asarray(las.y, np.float64),
                               np.asarray(las.z, np.float64)])
    except Exception as exc:  # laspy's LaspyException, lazrs' errors, numpy's on a short buffer
        raise InputError(f"{what}: cannot read the LAS/LAZ data ({type(exc).__name__}: "
                         f"{str(exc).splitlines()[0][:80] if str(exc) else 'truncated?'})") from None
    if pts.shape[0] != n_hdr:
        raise InputError(f"{what}: the header declares {n_hdr} points, the file holds {pts.shape[0]} (truncated?)")
    return pts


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
