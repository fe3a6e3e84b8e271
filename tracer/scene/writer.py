"""Write scenes: Scene -> JSON document (+ PLY meshes and EXR images beside it).

In-memory meshes and images (Python API) are written next to the scene, in a
folder named after it; meshes shared by several objects are written once.
Every file is written atomically.
"""
from __future__ import annotations

import json
import os
from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np

from ..atomic import atomic_write_text
from . import types as T
from .ply import write_ply


def _plain(v: Any, arrays: bool = False) -> Any:
    """v as JSON values (arrays: _object's)."""
    if isinstance(v, tuple):
        return [_plain(x, arrays) for x in v]
    if isinstance(v, list):
        return [_plain(x, arrays) for x in v]
    if isinstance(v, dict):
        return {k: _plain(x, arrays) for k, x in v.items()}
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if is_dataclass(v):
        return _object(v, arrays)
    return v


def _object(obj: Any, arrays: bool = False) -> dict:
    """obj's JSON object.  arrays: a matrices field's array kept as it is (validation reads it
    whole, as the loader reads a file's lists, rather than 160,000 floats of a scatter to a list
    and back); written, it is a list of 16 numbers a matrix whatever shape the API gave it."""
    out = {}
    for f in fields(obj):
        if f.metadata.get("api_only"):
            continue
        v = getattr(obj, f.name)
        if f.name == "beam_width" and v is None:
            continue
        if f.metadata.get("kind") == "matrices" and isinstance(v, np.ndarray):
            out[f.name] = v if arrays else v.reshape(len(v), -1).tolist()
            continue
        out[f.name] = _plain(v, arrays)
    return out


def scene_to_dict(scene: T.Scene, *, for_validation: bool = False, mesh_files: dict[int, str] | None = None,
                  image_files: dict[int, str] | None = None, linear: set[int] | None = None) -> dict:
    """The JSON document of a scene.  mesh_files/image_files map id(data) -> relative path."""
    d = _object(scene, arrays=for_validation)
    if not d.get("name"):
        d.pop("name", None)
    for i, o in enumerate(scene.objects):
        shape = o.shape
        if isinstance(shape, T.Mesh) and shape.data is not None:
            rel = (mesh_files or {}).get(id(shape.data))
            d["objects"][i]["shape"]["file"] = rel or shape.file or ("<memory>" if for_validation else "")
    if image_files:
        _patch_images(scene, d, image_files, linear or set())
    elif for_validation:
        _patch_images(scene, d, None, set())
    return d


def _image_nodes(obj: Any, node: Any, out: list) -> None:
    """Every image-holding object (image textures anywhere: materials, nested materials,
    weights, lights, emitters; envmaps) beside its node in the scene's JSON document."""
    if isinstance(obj, (T.ImageTexture, T.EnvmapBackground)) and isinstance(node, dict):
        out.append((obj, node))
    if is_dataclass(obj) and isinstance(node, dict):
        for f in fields(obj):
            if f.name in node:
                _image_nodes(getattr(obj, f.name), node[f.name], out)
    elif isinstance(obj, (list, tuple)) and isinstance(node, list):
        for a, b in zip(obj, node):
            _image_nodes(a, b, out)
    elif isinstance(obj, dict) and isinstance(node, dict):
        for k, a in obj.items():
            if k in node:
                _image_nodes(a, node[k], out)


def _patch_images(scene: T.Scene, d: dict, image_files: dict[int, str] | None, linear: set[int]) -> None:
    """Point each in-memory image's "file" at the file written for it (or "<memory>" for a
    validation hash); an image written as EXR is linear data."""
    nodes: list = []
    _image_nodes(scene, d, nodes)
    for owner, node in nodes:
        if owner.pixels is None:
            continue
        written = (image_files or {}).get(id(owner.pixels))
        node["file"] = written or owner.file or "<memory>"
        if id(owner.pixels) in linear and isinstance(owner, T.ImageTexture):
            node["colorspace"] = "linear"


def save_scene(scene: T.Scene, path: str) -> None:
    """Write `scene` to `path` (JSON), with its meshes as PLY and in-memory images as EXR."""
    from ..imageio import write_exr
    path = os.path.abspath(path)
    base = os.path.dirname(path)
    stem = os.path.splitext(os.path.basename(path))[0]
    assets = os.path.join(base, stem + "_assets")
    mesh_files: dict[int, str] = {}
    used: set[str] = set()
    for i, o in enumerate(scene.objects):
        if isinstance(o.shape, T.Mesh) and o.shape.data is not None and id(o.shape.data) not in mesh_files:
            data = o.shape.data
            if data.source and os.path.exists(data.source):
                mesh_files[id(data)] = os.path.relpath(data.source, base)
                continue
            name = _unique(o.name or f"mesh{i}", used)
            target = os.path.join(assets, name + ".ply")
            write_ply(target, data)
            mesh_files[id(data)] = os.path.relpath(target, base)
    image_files: dict[int, str] = {}
    written: set[int] = set()     # images this call wrote as linear EXR
    owners: list = []
    _image_nodes(scene, scene_to_dict(scene), owners)
    for k, (owner, _) in enumerate(owners):
        if owner.pixels is None or id(owner.pixels) in image_files:
            continue
        if owner.file and os.path.exists(os.path.join(base, owner.file)):
            # the file it came from, kept (relative to the scene where it can be)
            image_files[id(owner.pixels)] = os.path.relpath(os.path.join(base, owner.file), base)
            continue
        target = os.path.join(assets, _unique(f"image{k}", used) + ".exr")
        write_exr(target, np.asarray(owner.pixels, np.float32))
        image_files[id(owner.pixels)] = os.path.relpath(target, base)
        written.add(id(owner.pixels))
    hf_files: dict[int, str] = {}
    for i, o in enumerate(scene.objects):
        h = o.shape
        if isinstance(h, T.Heightfield) and h.data is not None:
            if h.file and os.path.exists(os.path.join(base, h.file)):
                hf_files[i] = h.file
                continue
            target = os.path.join(assets, _unique(o.name or f"heightfield{i}", used) + ".exr")
            grid = np.asarray(h.data, np.float32)
            write_exr(target, np.repeat(grid[..., None], 3, axis=2))
            hf_files[i] = os.path.relpath(target, base)
    d = scene_to_dict(scene, mesh_files=mesh_files, image_files=image_files, linear=written)
    for i, rel in hf_files.items():
        d["objects"][i]["shape"]["file"] = rel
    atomic_write_text(path, json.dumps(d, indent=2, allow_nan=False) + "\n")


def _unique(name: str, used: set[str]) -> str:
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in name) or "asset"
    out, n = safe, 1
    while out in used:
        n += 1
        out = f"{safe}_{n}"
    used.add(out)
    return out
