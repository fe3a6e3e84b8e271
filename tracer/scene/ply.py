"""PLY meshes (binary little/big endian and ASCII): read and write.

PLY is what Blender, Mitsuba and most tools exchange.  The reader checks
everything it is given (header grammar, element sizes against the file size
before allocating, finite coordinates, face indices in range) and raises
PlyError with a message that names the problem; it never allocates more than
the file can hold, so a hostile header cannot exhaust memory.

Why not plyfile (measured on a 1M-triangle binary mesh, the issue's test): its general reader keeps
each face's index list as a Python object, which is two orders of magnitude slower than this one,
and its fast path (known_list_len) holds only for files whose faces all have one length, which
Blender's quad-and-triangle exports do not; its current releases also need numpy 2, which bpy 5.0
cannot load.  This reader takes either kind of file in one vectorised pass.
"""
from __future__ import annotations

import os
from typing import Optional

import numpy as np

from .types import TriangleMesh

_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
_MAX_HEADER = 1 << 20


class PlyError(ValueError):
    pass


class _Element:
    def __init__(self, name: str, count: int):
        self.name = name
        self.count = count
        self.props: list[tuple[str, str, Optional[str]]] = []  # (name, dtype, list count dtype)


def _parse_header(data: bytes) -> tuple[str, list[_Element], int]:
    end = data.find(b"end_header", 0, _MAX_HEADER)
    if not data.startswith(b"ply") or end < 0:
        raise PlyError("not a PLY file (no 'ply' magic or no 'end_header' in the first MiB)")
    nl = data.find(b"\n", end)
    if nl < 0:
        raise PlyError("truncated header (no newline after end_header)")
    try:
        header = data[:end].decode("ascii")
    except UnicodeDecodeError:
        raise PlyError("header is not ASCII") from None
    fmt = None
    elements: list[_Element] = []
    for lineno, raw in enumerate(header.splitlines()[1:], start=2):
        words = raw.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format":
            if len(words) != 3 or words[1] not in ("ascii", "binary_little_endian", "binary_big_endian"):
                raise PlyError(f"header line {lineno}: unsupported format {raw.strip()!r}")
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise PlyError(f"header line {lineno}: bad element line {raw.strip()!r}")
            elements.append(_Element(words[1], int(words[2])))
        elif words[0] == "property":
            if not elements:
                raise PlyError(f"header line {lineno}: property before any element")
            if len(words) == 5 and words[1] == "list":
                if words[2] not in _TYPES or words[3] not in _TYPES:
                    raise PlyError(f"header line {lineno}: unknown type in {raw.strip()!r}")
                elements[-1].props.append((words[4], _TYPES[words[3]], _TYPES[words[2]]))
            elif len(words) == 3 and words[1] in _TYPES:
                elements[-1].props.append((words[2], _TYPES[words[1]], None))
            else:
                raise PlyError(f"header line {lineno}: bad property line {raw.strip()!r}")
        else:
            raise PlyError(f"header line {lineno}: unknown keyword {words[0]!r}")
    if fmt is None:
        raise PlyError("header has no format line")
    return fmt, elements, nl + 1


def read_ply(path: str) -> TriangleMesh:
    """Read a PLY file into a TriangleMesh (polygons fan-triangulated)."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except FileNotFoundError:
        raise PlyError("file not found") from None
    except OSError as e:
        raise PlyError(f"cannot read: {e.strerror}") from None
    except ValueError as e:          # a path no file can have (an embedded NUL byte)
        raise PlyError(f"cannot open: {e}") from None
    fmt, elements, offset = _parse_header(data)
    names = [e.name for e in elements]
    if "vertex" not in names:
        raise PlyError("no 'vertex' element")
    if fmt == "ascii":
        columns, faces, face_columns = _read_ascii(data[offset:], elements)
    else:
        columns, faces, face_columns = _read_binary(data, offset, elements,
                                                    "<" if fmt == "binary_little_endian" else ">")
    return _assemble(columns, faces, path, face_columns)


def _read_binary(data: bytes, offset: int, elements: list[_Element], endian: str):
    columns: dict[str, np.ndarray] = {}
    face_columns: dict[str, np.ndarray] = {}
    faces: list[np.ndarray] = []
    size = len(data)
    for el in elements:
        if all(p[2] is None for p in el.props):
            dt = np.dtype([(n if n else f"_{i}", endian + t) for i, (n, t, _) in enumerate(el.props)])
            need = dt.itemsize * el.count
            if offset + need > size:
                raise PlyError(f"truncated: element '{el.name}' needs {need} bytes, "
                               f"{max(size - offset, 0)} remain")
            arr = np.frombuffer(data, dtype=dt, count=el.count, offset=offset)
            offset += need
            if el.name == "vertex":
                columns = {n: arr[n] for n in dt.names}
            continue
        # elements with list properties: only the face element, its vertex list first, then
        # scalar properties (face attributes, repeated for the triangles of each polygon)
        if el.name != "face" or el.props[0][2] is None or any(p[2] is not None for p in el.props[1:]):
            raise PlyError(f"element '{el.name}' with list properties is not supported")
        pname, itype, ctype = el.props[0]
        if pname not in ("vertex_indices", "vertex_index"):
            raise PlyError(f"face list property {pname!r} is not vertex_indices")
        cdt, idt = np.dtype(endian + ctype), np.dtype(endian + itype)
        extra = [(n, np.dtype(endian + t)) for n, t, _ in el.props[1:]]
        if el.count == 0:
            continue
        if offset + cdt.itemsize > size:
            raise PlyError("truncated: face data missing")
        k = int(np.frombuffer(data, dtype=cdt, count=1, offset=offset)[0])
        # fast path: every face has the first face's vertex count k
        rec = np.dtype([("n", cdt), ("i", idt, (max(k, 1),))] + [(f"p_{n}", t) for n, t in extra])
        need = rec.itemsize * el.count
        uniform = None
        if k >= 3 and offset + need <= size:
            arr = np.frombuffer(data, dtype=rec, count=el.count, offset=offset)
            if np.all(arr["n"] == k):
                uniform = arr["i"].astype(np.int64)
                offset += need
                for n, _ in extra:
                    face_columns[n] = np.repeat(arr[f"p_{n}"].astype(np.float64), k - 2)
        if uniform is not None:
            faces.append(_fan(uniform))
            continue
        # general path: walk the faces one by one
        tris = []
        vals: dict[str, list] = {n: [] for n, _ in extra}
        for fi in range(el.count):
            if offset + cdt.itemsize > size:
                raise PlyError(f"truncated: face {fi} of {el.count} missing")
            n = int(np.frombuffer(data, dtype=cdt, count=1, offset=offset)[0])
            offset += cdt.itemsize
            if n < 0 or offset + n * idt.itemsize > size:
                raise PlyError(f"truncated: face {fi} of {el.count} missing")
            idx = np.frombuffer(data, dtype=idt, count=n, offset=offset).astype(np.int64)
            offset += n * idt.itemsize
            for name, t in extra:
                if offset + t.itemsize > size:
                    raise PlyError(f"truncated: face {fi} of {el.count} missing")
                v = float(np.frombuffer(data, dtype=t, count=1, offset=offset)[0])
                offset += t.itemsize
                if n >= 3:
                    vals[name] += [v] * (n - 2)
            if n >= 3:
                tris.append(_fan(idx[None, :]))
        if tris:
            faces.append(np.concatenate(tris))
        face_columns.update({name: np.array(v, np.float64) for name, v in vals.items()})
    return columns, faces, face_columns


def _read_ascii(body: bytes, elements: list[_Element]):
    try:
        tokens = body.split()
    except MemoryError:
        raise PlyError("file too large") from None
    pos = 0
    columns: dict[str, np.ndarray] = {}
    faces: list[np.ndarray] = []
    for el in elements:
        if all(p[2] is None for p in el.props):
            n = len(el.props) * el.count
            if pos + n > len(tokens):
                raise PlyError(f"truncated: element '{el.name}' needs {n} values, {len(tokens) - pos} remain")
            try:
                block = np.array(tokens[pos:pos + n], dtype=np.float64).reshape(el.count, len(el.props))
            except ValueError:
                raise PlyError(f"element '{el.name}': a value is not a number") from None
            pos += n
            if el.name == "vertex":
                columns = {p[0]: block[:, i] for i, p in enumerate(el.props)}
            continue
        if el.name != "face" or len(el.props) != 1:
            raise PlyError(f"element '{el.name}' with list properties (or face attributes in ASCII) is not supported")
        tris = []
        for fi in range(el.count):
            if pos >= len(tokens):
                raise PlyError(f"truncated: face {fi} of {el.count} missing")
            try:
                n = int(tokens[pos])
                idx = np.array([int(t) for t in tokens[pos + 1:pos + 1 + n]], dtype=np.int64)
            except ValueError:
                raise PlyError(f"face {fi}: not an integer") from None
            if n < 0 or len(idx) != n:
                raise PlyError(f"truncated: face {fi} of {el.count} missing")
            pos += 1 + n
            if n >= 3:
                tris.append(_fan(idx[None, :]))
        if tris:
            faces.append(np.concatenate(tris))
    return columns, faces, {}


def _fan(polys: np.ndarray) -> np.ndarray:
    """Fan-triangulate (F, k) polygons into (F*(k-2), 3) triangles."""
    k = polys.shape[1]
    if k == 3:
        return polys
    parts = [np.stack([polys[:, 0], polys[:, j], polys[:, j + 1]], axis=1) for j in range(1, k - 1)]
    return np.stack(parts, axis=1).reshape(-1, 3)


_STANDARD = {"x", "y", "z", "nx", "ny", "nz", "u", "v", "s", "t", "texture_u", "texture_v"}


def _attributes(columns: dict[str, np.ndarray], prefix: str, count: int) -> dict[str, np.ndarray]:
    """Other float properties grouped as Mitsuba groups them: name_0, name_1, ... become one
    attribute `<prefix>_<name>` of as many channels (vertex_color, face_weight, ...)."""
    groups: dict[str, list[tuple[int, np.ndarray]]] = {}
    for key, col in columns.items():
        if key in _STANDARD or key.startswith("_"):
            continue
        base, _, idx = key.rpartition("_")
        if base and idx.isdigit():
            groups.setdefault(base, []).append((int(idx), col))
        else:
            groups.setdefault(key, []).append((0, col))
    out = {}
    for base, cols in groups.items():
        cols.sort(key=lambda c: c[0])
        arr = np.stack([c for _, c in cols], axis=1).astype(np.float32)
        if len(arr) != count:
            raise PlyError(f"{prefix} attribute {base!r} has {len(arr)} values for {count} {prefix}s")
        if not np.isfinite(arr).all():
            raise PlyError(f"{prefix} attribute {base!r} has a non-finite value")
        out[f"{prefix}_{base}"] = arr
    return out


def _assemble(columns: dict[str, np.ndarray], faces: list[np.ndarray], path: str,
              face_columns: dict[str, np.ndarray] | None = None) -> TriangleMesh:
    for c in ("x", "y", "z"):
        if c not in columns:
            raise PlyError(f"vertex element has no '{c}' property")
    pos = np.stack([columns["x"], columns["y"], columns["z"]], axis=1).astype(np.float32)
    nv = len(pos)
    bad = ~np.isfinite(pos).all(axis=1)
    if bad.any():
        raise PlyError(f"vertex {int(np.argmax(bad))} has a non-finite coordinate")
    normals = None
    if all(c in columns for c in ("nx", "ny", "nz")):
        normals = np.stack([columns["nx"], columns["ny"], columns["nz"]], axis=1).astype(np.float32)
        if not np.isfinite(normals).all():
            raise PlyError("a vertex normal is not finite")
    uvs = None
    for a, b in (("u", "v"), ("s", "t"), ("texture_u", "texture_v")):
        if a in columns and b in columns:
            uvs = np.stack([columns[a], columns[b]], axis=1).astype(np.float32)
            break
    tri = np.concatenate(faces) if faces else np.zeros((0, 3), np.int64)
    if len(tri):
        lo, hi = int(tri.min()), int(tri.max())
        if lo < 0 or hi >= nv:
            f = int(np.argmax((tri < 0).any(axis=1) | (tri >= nv).any(axis=1)))
            raise PlyError(f"face {f} refers to vertex {int(tri[f].max() if hi >= nv else tri[f].min())} "
                           f"but the mesh has {nv} vertices")
    attributes = _attributes(columns, "vertex", nv)
    attributes.update(_attributes(face_columns or {}, "face", len(tri)))
    return TriangleMesh(positions=pos, faces=tri.astype(np.uint32), normals=normals, uvs=uvs,
                        source=os.path.abspath(path), attributes=attributes)


def write_ply(path: str, mesh: TriangleMesh) -> None:
    """Write a binary little-endian PLY atomically (temp file + rename)."""
    nv, nf = len(mesh.positions), len(mesh.faces)
    props = [("x", "f4"), ("y", "f4"), ("z", "f4")]
    if mesh.normals is not None:
        props += [("nx", "f4"), ("ny", "f4"), ("nz", "f4")]
    if mesh.uvs is not None:
        props += [("u", "f4"), ("v", "f4")]
    vattr = {k[len("vertex_"):]: a for k, a in mesh.attributes.items() if k.startswith("vertex_")}
    fattr = {k[len("face_"):]: a for k, a in mesh.attributes.items() if k.startswith("face_")}
    for name, a in vattr.items():
        props += [(f"{name}_{c}", "f4") for c in range(a.shape[1])]
    fprops = [(f"{name}_{c}", "f4") for name, a in fattr.items() for c in range(a.shape[1])]
    header = ["ply", "format binary_little_endian 1.0", "comment written by tracer", f"element vertex {nv}"]
    header += [f"property float {n}" for n, _ in props]
    header += [f"element face {nf}", "property list uchar uint vertex_indices"]
    header += [f"property float {n}" for n, _ in fprops] + ["end_header"]
    vdt = np.dtype([(n, "<" + t) for n, t in props])
    v = np.empty(nv, vdt)
    v["x"], v["y"], v["z"] = mesh.positions.T
    if mesh.normals is not None:
        v["nx"], v["ny"], v["nz"] = mesh.normals.T
    if mesh.uvs is not None:
        v["u"], v["v"] = mesh.uvs.T
    for name, a in vattr.items():
        for c in range(a.shape[1]):
            v[f"{name}_{c}"] = a[:, c]
    fdt = np.dtype([("n", "u1"), ("i", "<u4", (3,))] + [(n, "<" + t) for n, t in fprops])
    f = np.empty(nf, fdt)
    f["n"] = 3
    f["i"] = mesh.faces
    for name, a in fattr.items():
        for c in range(a.shape[1]):
            f[f"{name}_{c}"] = a[:, c]
    from ..atomic import atomic_write_bytes
    atomic_write_bytes(path, ("\n".join(header) + "\n").encode("ascii") + v.tobytes() + f.tobytes())


__all__ = ["PlyError", "read_ply", "write_ply"]
