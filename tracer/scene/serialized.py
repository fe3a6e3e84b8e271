"""Mitsuba's .serialized meshes (read only), as its documentation describes the format.

A file is a sequence of meshes, each a little-endian uint16 0x041C, a uint16 version (3 or 4)
and a zlib stream holding: uint32 flags (0x1 normals, 0x2 texture coordinates, 0x8 vertex
colours, 0x10 face normals, 0x1000 single / 0x2000 double precision), in version 4 a
NUL-terminated UTF-8 name, uint64 vertex and triangle counts, positions, then the normals,
texture coordinates and colours the flags announce, then uint32 triangle indices (uint64
when there are more than 2^32 vertices).  The file ends with the meshes' uint64 (version 3:
uint32) offsets and a uint32 count, which shape_index uses.  Texture coordinates are
returned as written (Mitsuba's convention; the importer turns them into ours).
"""
from __future__ import annotations

import struct
import zlib

import numpy as np

from .types import TriangleMesh

MAGIC = 0x041C
HAS_NORMALS, HAS_TEXCOORDS, HAS_COLORS, FACE_NORMALS, SINGLE, DOUBLE = 0x1, 0x2, 0x8, 0x10, 0x1000, 0x2000


class SerializedError(ValueError):
    pass


def read_serialized(path: str, shape_index: int = 0) -> tuple[TriangleMesh, bool]:
    """The mesh at shape_index and whether the file asks for face normals."""
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 4:
        raise SerializedError("too short for a serialized mesh header")
    magic, version = struct.unpack_from("<HH", data, 0)
    if magic != MAGIC:
        raise SerializedError(f"not a serialized mesh (format identifier 0x{magic:04X}, expected 0x041C)")
    if version not in (3, 4):
        raise SerializedError(f"version {version} is not supported (3 and 4 are)")
    if shape_index < 0:
        raise SerializedError("shape_index must be non-negative")
    offset = 0
    if shape_index > 0:
        (count,) = struct.unpack_from("<I", data, len(data) - 4)
        if shape_index >= count:
            raise SerializedError(f"shape_index {shape_index} is out of range (the file has {count} meshes)")
        size = 8 if version == 4 else 4
        at = len(data) - 4 - size * (count - shape_index)
        if at < 4:
            raise SerializedError("the end-of-file dictionary is damaged")
        (offset,) = struct.unpack_from("<Q" if version == 4 else "<I", data, at)
        if offset + 4 > len(data) or struct.unpack_from("<HH", data, offset) != (MAGIC, version):
            raise SerializedError(f"mesh {shape_index}: its offset {offset} does not point at a mesh header")
    try:
        raw = zlib.decompressobj().decompress(data[offset + 4:])
    except zlib.error as e:
        raise SerializedError(f"mesh {shape_index}: the compressed stream is damaged ({e})") from None
    pos = 0

    def take(n: int) -> bytes:
        nonlocal pos
        if pos + n > len(raw):
            raise SerializedError(f"mesh {shape_index}: the data ends early (truncated file?)")
        b = raw[pos:pos + n]
        pos += n
        return b

    (flags,) = struct.unpack("<I", take(4))
    if version == 4:
        end = raw.find(b"\0", pos)
        if end < 0:
            raise SerializedError(f"mesh {shape_index}: its name is not terminated")
        pos = end + 1
    nv, nf = struct.unpack("<QQ", take(16))
    if nv > 1 << 34 or nf > 1 << 34:
        raise SerializedError(f"mesh {shape_index}: implausible counts ({nv} vertices, {nf} triangles)")
    real = np.dtype("<f8") if flags & DOUBLE else np.dtype("<f4")

    def array(dim: int) -> np.ndarray:
        return np.frombuffer(take(int(nv) * dim * real.itemsize), real).reshape(-1, dim).astype(np.float64)

    P = array(3)
    N = array(3) if flags & HAS_NORMALS else None
    UV = array(2) if flags & HAS_TEXCOORDS else None
    if flags & HAS_COLORS:
        array(3)                    # vertex colours: read past (Mitsuba ignores them too)
    index = np.dtype("<u8") if nv > 0xFFFFFFFF else np.dtype("<u4")
    F = np.frombuffer(take(int(nf) * 3 * index.itemsize), index).reshape(-1, 3).astype(np.int64)
    if len(F) and (F.max() >= nv):
        bad = int(np.argmax((F >= nv).any(axis=1)))
        raise SerializedError(f"mesh {shape_index}: triangle {bad} refers to vertex {int(F[bad].max())} of {nv}")
    if not np.isfinite(P).all():
        raise SerializedError(f"mesh {shape_index}: a vertex position is not finite")
    mesh = TriangleMesh(positions=P.astype(np.float32), faces=F.astype(np.uint32),
                        normals=None if N is None else N.astype(np.float32),
                        uvs=None if UV is None else UV.astype(np.float32), source=path)
    return mesh, bool(flags & FACE_NORMALS)


__all__ = ["SerializedError", "read_serialized"]
