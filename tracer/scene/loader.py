"""Load and validate scene files (JSON + PLY) into tracer.scene types.

Validation is driven by the dataclasses in types.py: their type hints and
field metadata (bounds, units) say what each field accepts.  Every error is a
SceneError naming the file and the JSON path of the bad field, e.g.

    scene.json: objects[3].material.ior: must be >= 1, got 0.2

Nothing a file holds can crash or hang the loader: NaN/Infinity literals,
wrong types, unknown keys, deep nesting, missing or truncated PLY files and
out-of-range indices are all reported this way.
"""
from __future__ import annotations

import json
import math
import os
import typing
from dataclasses import MISSING, fields, is_dataclass, replace
from typing import Any, Literal, Union, get_args, get_origin

import numpy as np

from . import types as T
from .affine import det3, placements, stacked_transforms
from .errors import SceneError
from .ply import PlyError, read_ply
from .writer import _plain, scene_to_dict

MAX_FILE_BYTES = 256 << 20
# colours and intensities above this would overflow float32 images after a few products
MAX_RADIOMETRIC = 1e30


_HINTS: dict[type, dict[str, Any]] = {}


def hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls, vars(T))
    return _HINTS[cls]


def type_tag(cls: type) -> str | None:
    """The `type` string of a tagged dataclass (its Literal's single value)."""
    tp = hints(cls).get("type")
    if tp is not None and get_origin(tp) is Literal:
        return get_args(tp)[0]
    return None


def _tags(cls: type) -> tuple[str, ...]:
    tp = hints(cls).get("type")
    return get_args(tp) if tp is not None and get_origin(tp) is Literal else ()


def _join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def _describe(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "null"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return f"the string {v!r}" if len(v) < 40 else "a string"
    if isinstance(v, list):
        return f"a list of {len(v)}"
    if isinstance(v, dict):
        return "an object"
    return type(v).__name__


class _Ctx:
    def __init__(self, file: str, base_dir: str, api: bool = False):
        self.api = api  # validating an API-built scene: in-memory data, no files to load
        self.file = file
        self.base_dir = base_dir
        self.meshes: dict[str, T.TriangleMesh] = {}
        self.images: dict[tuple[str, str], np.ndarray] = {}

    def err(self, path: str, msg: str) -> SceneError:
        return SceneError(self.file, path, msg)


def _number(v: Any, path: str, ctx: _Ctx, meta: dict) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ctx.err(path, f"must be a number, got {_describe(v)}")
    try:
        x = float(v)
    except OverflowError:          # a JSON integer of hundreds of digits: no float holds it
        raise ctx.err(path, f"must be finite, got an integer of {len(str(abs(v)))} digits") from None
    if not math.isfinite(x):
        raise ctx.err(path, f"must be finite, got {v}")
    _bounds(x, path, ctx, meta)
    return x


def _bounds(x: float, path: str, ctx: _Ctx, meta: dict) -> None:
    def fmt(b: float) -> str:
        return f"{b:g}"
    if meta.get("ge") is not None and not x >= meta["ge"]:
        raise ctx.err(path, f"must be >= {fmt(meta['ge'])}, got {x:g}")
    if meta.get("gt") is not None and not x > meta["gt"]:
        raise ctx.err(path, f"must be > {fmt(meta['gt'])}, got {x:g}")
    if meta.get("le") is not None and not x <= meta["le"]:
        raise ctx.err(path, f"must be <= {fmt(meta['le'])}, got {x:g}")
    if meta.get("lt") is not None and not x < meta["lt"]:
        raise ctx.err(path, f"must be < {fmt(meta['lt'])}, got {x:g}")


def _convert(tp: Any, v: Any, path: str, ctx: _Ctx, meta: dict) -> Any:
    if meta.get("kind") == "matrices":
        return _matrices(v, path, ctx, meta)
    origin = get_origin(tp)
    if tp is float:
        return _number(v, path, ctx, meta)
    if tp is int:
        if isinstance(v, bool) or not isinstance(v, int):
            if isinstance(v, float) and math.isfinite(v) and v.is_integer():
                v = int(v)
            else:
                raise ctx.err(path, f"must be an integer, got {_describe(v)}")
        _bounds(v, path, ctx, meta)
        return v
    if tp is bool:
        if not isinstance(v, bool):
            raise ctx.err(path, f"must be true or false, got {_describe(v)}")
        return v
    if tp is str:
        if not isinstance(v, str):
            raise ctx.err(path, f"must be a string, got {_describe(v)}")
        return v
    if origin is Literal:
        choices = get_args(tp)
        if v not in choices or not isinstance(v, str):
            raise ctx.err(path, f"must be one of {', '.join(map(repr, choices))}, got {_describe(v)}")
        return v
    if origin is tuple:
        return _vector(tp, v, path, ctx, meta)
    if origin is list:
        (item,) = get_args(tp)
        if not isinstance(v, list):
            raise ctx.err(path, f"must be a list, got {_describe(v)}")
        return [_convert(item, x, _join(path, i), ctx, {}) for i, x in enumerate(v)]
    if origin is dict:
        _, item = get_args(tp)
        if not isinstance(v, dict):
            raise ctx.err(path, f"must be an object, got {_describe(v)}")
        return {k: _convert(item, x, _join(path, k), ctx, {}) for k, x in v.items()}
    if origin is Union:
        return _union(get_args(tp), v, path, ctx, meta)
    if is_dataclass(tp):
        return _dataclass(tp, v, path, ctx)
    raise ctx.err(path, f"internal: unsupported type {tp}")  # pragma: no cover


def _vector(tp: Any, v: Any, path: str, ctx: _Ctx, meta: dict) -> tuple:
    args = get_args(tp)
    if meta.get("kind") == "matrix":
        n = 16
        if isinstance(v, list) and len(v) == 4 and all(isinstance(r, list) for r in v):
            v = [x for r in v for x in r]  # also accept [[...], [...], [...], [...]]
    else:
        n = len(args)
    if not isinstance(v, list) or len(v) != n:
        raise ctx.err(path, f"must be a list of {n} numbers, got {_describe(v)}")
    out = tuple(_number(x, _join(path, i), ctx, {}) for i, x in enumerate(v))
    if meta.get("kind") == "color":
        for i, x in enumerate(out):
            if x < 0:
                raise ctx.err(_join(path, i), f"colour components must be >= 0, got {x:g}")
            if x > MAX_RADIOMETRIC:
                raise ctx.err(_join(path, i), f"colour components must be <= {MAX_RADIOMETRIC:g}, got {x:g}")
    if meta.get("nonzero") and not any(out):
        raise ctx.err(path, "must not be the zero vector")
    return out


def _matrices(v: Any, path: str, ctx: _Ctx, meta: dict) -> np.ndarray | None:
    """A list of 4x4 matrices (Object.instances): each 16 numbers or 4 rows of 4, or (the Python
    API) a float array of shape (n, 16) or (n, 4, 4); the (n, 16) float64 array.  Their numbers are
    checked all at once (a scatter has thousands); the first one that fails is named as
    _vector names it.  Whether each is affine and invertible: check_scene, with the transforms."""
    if v is None:
        return None
    limit = int(meta.get("le") or T.MAX_INSTANCES)
    if isinstance(v, np.ndarray):
        if v.dtype.kind not in "fiu" or v.ndim not in (2, 3) or v.shape[1:] not in ((16,), (4, 4)):
            raise ctx.err(path, f"must be an array of shape (n, 16) or (n, 4, 4) of numbers, got {v.dtype} "
                                f"{v.shape}")
        a = v.reshape(len(v), 16).astype(np.float64, copy=False)
    else:
        if not isinstance(v, list):
            raise ctx.err(path, f"must be a list of matrices (16 numbers each), got {_describe(v)}")
        rows = []
        for k, r in enumerate(v):
            if isinstance(r, list) and len(r) == 4 and all(isinstance(x, list) for x in r):
                r = [x for q in r for x in q]      # also [[...], [...], [...], [...]], as transform
            if not isinstance(r, list) or len(r) != 16:
                raise ctx.err(_join(path, k), f"must be a list of 16 numbers, got {_describe(r)}")
            rows.append(r)
        def each() -> None:            # bools, nulls, strings, huge integers: named as _vector names them
            for k, r in enumerate(rows):
                for j, x in enumerate(r):
                    _number(x, _join(_join(path, k), j), ctx, {})
        if not set(map(type, (x for r in rows for x in r))) <= {int, float}:
            each()
        try:
            a = np.array(rows, np.float64).reshape(len(rows), 16)
        except OverflowError:
            each()
            raise                      # pragma: no cover (each() names the integer)
    if len(a) == 0:
        raise ctx.err(path, "must hold at least one matrix (null: the object placed once, by transform)")
    if len(a) > limit:
        raise ctx.err(path, f"holds {len(a)} matrices; an object is placed at most {limit} times")
    finite = np.isfinite(a).all(axis=1)
    if not finite.all():
        k = int(np.argmin(finite))
        raise ctx.err(_join(path, k), "must be finite")
    return np.ascontiguousarray(a)


def _union(options: tuple, v: Any, path: str, ctx: _Ctx, meta: dict) -> Any:
    if v is None:
        if type(None) in options:
            return None
        raise ctx.err(path, "must not be null")
    options = tuple(o for o in options if o is not type(None))
    tagged = [o for o in options if is_dataclass(o)]
    others = [o for o in options if not is_dataclass(o)]
    if isinstance(v, dict) and tagged:
        if len(tagged) == 1 and type_tag(tagged[0]) is None:
            return _dataclass(tagged[0], v, path, ctx)
        by_tag = {t: o for o in tagged for t in _tags(o)}
        tag = v.get("type")
        if tag is None and len(tagged) == 1:
            return _dataclass(tagged[0], v, path, ctx)
        if tag is None and T.PhongMaterial in tagged:
            return _dataclass(T.PhongMaterial, v, path, ctx)   # a material's type defaults to phong
        if tag is None:
            raise ctx.err(_join(path, "type"), f"missing; one of {', '.join(map(repr, by_tag))}")
        if not isinstance(tag, str) or tag not in by_tag:
            raise ctx.err(_join(path, "type"), f"must be one of {', '.join(map(repr, by_tag))}, got {_describe(tag)}")
        return _dataclass(by_tag[tag], v, path, ctx)
    for o in others:
        if o is str and isinstance(v, str):
            return v
        if get_origin(o) is tuple and isinstance(v, list):
            return _vector(o, v, path, ctx, meta)
        if o in (float, int) and isinstance(v, (int, float)) and not isinstance(v, bool):
            return _convert(o, v, path, ctx, meta)
    kinds = []
    for o in options:
        if is_dataclass(o):
            kinds.append("an object")
        elif o is str:
            kinds.append("a string")
        elif get_origin(o) is tuple:
            kinds.append(f"a list of {len(get_args(o))} numbers")
        else:
            kinds.append(getattr(o, "__name__", str(o)))
    raise ctx.err(path, f"must be {' or '.join(dict.fromkeys(kinds))}, got {_describe(v)}")


def _dataclass(cls: type, v: Any, path: str, ctx: _Ctx) -> Any:
    if not isinstance(v, dict):
        raise ctx.err(path, f"must be an object, got {_describe(v)}")
    h = hints(cls)
    known = [f for f in fields(cls) if not f.metadata.get("api_only")]
    names = {f.name for f in known}
    for k in v:
        if k not in names:
            raise ctx.err(_join(path, k), f"unknown key (known: {', '.join(sorted(names))})")
    kwargs = {}
    for f in known:
        fp = _join(path, f.name)
        if f.name in v:
            if v[f.name] is None and f.metadata.get("required"):
                raise ctx.err(fp, "missing (required)")
            kwargs[f.name] = _convert(h[f.name], v[f.name], fp, ctx, dict(f.metadata))
        elif f.metadata.get("required") or (f.default is MISSING and f.default_factory is MISSING):
            raise ctx.err(fp, "missing (required)")
    obj = cls(**kwargs)
    check = _CHECKS.get(cls)
    if check:
        check(obj, v, path, ctx)
    return obj


# --------------------------------------------------------------------------- semantic checks

def _check_mesh(m: T.Mesh, raw: dict, path: str, ctx: _Ctx) -> None:
    if ctx.api:
        return
    if not m.file:
        raise ctx.err(_join(path, "file"), "missing (a PLY path)")
    full = os.path.normpath(os.path.join(ctx.base_dir, m.file))
    if full not in ctx.meshes:
        try:
            ctx.meshes[full] = read_ply(full)
        except PlyError as e:
            raise ctx.err(_join(path, "file"), f"{m.file}: {e}") from None
    m.data = ctx.meshes[full]


def _load_image(file: str, colorspace: str, path: str, ctx: _Ctx) -> np.ndarray:
    from ..imageio import ImageError, read_image
    full = os.path.normpath(os.path.join(ctx.base_dir, file))
    key = (full, colorspace)
    if key not in ctx.images:
        try:
            ctx.images[key] = read_image(full, colorspace)
        except ImageError as e:
            raise ctx.err(path, f"{file}: {e}") from None
    return ctx.images[key]


def _check_image_texture(t: T.ImageTexture, raw: dict, path: str, ctx: _Ctx) -> None:
    if ctx.api:
        return
    if not t.file:
        raise ctx.err(_join(path, "file"), "missing (an image path)")
    t.pixels = _load_image(t.file, t.colorspace, _join(path, "file"), ctx)


def _check_envmap(b: T.EnvmapBackground, raw: dict, path: str, ctx: _Ctx) -> None:
    R = np.asarray(b.to_world, float).reshape(4, 4)[:3, :3]
    if not np.isfinite(R).all() or not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise ctx.err(_join(path, "to_world"), "must be a rotation (orthonormal, determinant +1)")
    if ctx.api:
        return
    if not b.file:
        raise ctx.err(_join(path, "file"), "missing (an image path)")
    b.pixels = _load_image(b.file, "auto", _join(path, "file"), ctx)


def _check_spot(s: T.SpotLight, raw: dict, path: str, ctx: _Ctx) -> None:
    if s.beam_width is not None and s.beam_width > s.cutoff_angle:
        raise ctx.err(_join(path, "beam_width"), f"must be <= cutoff_angle ({s.cutoff_angle:g}), got {s.beam_width:g}")
    if tuple(s.position) == tuple(s.look_at):
        raise ctx.err(_join(path, "look_at"), "must differ from position")


def _check_camera(c: Any, raw: dict, path: str, ctx: _Ctx) -> None:
    try:
        T.camera_basis(c.position, c.look_at, c.up)
    except ValueError as e:
        if "look_at" in str(e):
            raise ctx.err(_join(path, "look_at"), "must differ from position") from None
        raise ctx.err(_join(path, "up"), "must not be parallel to the view direction") from None
    if c.far_clip and not c.far_clip > c.near_clip:
        raise ctx.err(_join(path, "far_clip"), f"must exceed near_clip ({c.near_clip:g}) or be 0, got {c.far_clip:g}")


def _check_panoramic(c: Any, raw: dict, path: str, ctx: _Ctx) -> None:
    _check_camera(c, raw, path, ctx)
    for name, lo, hi in (("longitude", -360.0, 360.0), ("latitude", -90.0, 90.0), ("cylinder_angle", -360.0, 360.0),
                         ("cylinder_height", -math.inf, math.inf)):
        a, b = getattr(c, name)
        if not (lo <= a < b <= hi):
            raise ctx.err(_join(path, name), f"must be [min, max] with {lo:g} <= min < max <= {hi:g}, got {[a, b]}")


def _check_children(node: Any, raw: dict, path: str, ctx: _Ctx) -> None:
    if not node.children:
        raise ctx.err(_join(path, "children"), "needs at least one node")
    if isinstance(node, (T.SdSubtraction, T.SdSmoothSubtraction)) and len(node.children) < 2:
        raise ctx.err(_join(path, "children"), "needs a base and at least one node to cut away")


def _check_box(node: Any, raw: dict, path: str, ctx: _Ctx) -> None:
    for name in ("half_size", "radii"):
        v = getattr(node, name, None)
        if v is not None and not all(x > 0 for x in v):
            raise ctx.err(_join(path, name), f"components must be > 0, got {list(v)}")


def _check_repeat(node: Any, raw: dict, path: str, ctx: _Ctx) -> None:
    if any(c < 0 for c in node.period):
        raise ctx.err(_join(path, "period"), "components must be >= 0")
    if node.count is not None and any(c < 0 or c != int(c) or c > 1e6 for c in node.count):
        raise ctx.err(_join(path, "count"), "components must be whole numbers in [0, 1e6]")


def _check_sdf_transform(node: Any, raw: dict, path: str, ctx: _Ctx) -> None:
    m = np.asarray(node.matrix, float).reshape(4, 4)
    if not np.allclose(m[3], [0, 0, 0, 1]):
        raise ctx.err(_join(path, "matrix"), "last row must be 0 0 0 1 (affine)")
    if not abs(np.linalg.det(m[:3, :3])) > 1e-12:
        raise ctx.err(_join(path, "matrix"), "is singular")


def _check_heightfield(h: T.Heightfield, raw: dict, path: str, ctx: _Ctx) -> None:
    if not all(x > 0 for x in h.size):
        raise ctx.err(_join(path, "size"), f"components must be > 0, got {list(h.size)}")
    if ctx.api or not h.file:
        return
    img = _load_image(h.file, "linear", _join(path, "file"), ctx)
    if img.shape[0] < 2 or img.shape[1] < 2:
        raise ctx.err(_join(path, "file"), f"{h.file}: a height field needs at least 2x2 samples")
    h.data = np.ascontiguousarray(img[..., 0], np.float32)


def _check_nodes(t: T.NodeTexture, raw: dict, path: str, ctx: _Ctx) -> None:
    """A node program: each row reads earlier rows only, as many as its op takes, a variant its op
    has, the params and texture and table its op wants; the rows (a ramp's table included) within
    T.MAX_NODE_ROWS."""
    from .textures import MAX_NODE_ROWS, NODE_OPS, NODE_VARIANTS, RAMP_SIZE
    if not t.ops:
        raise ctx.err(_join(path, "ops"), "must hold at least one row")
    rows = 0
    for k, n in enumerate(t.ops):
        p = _join(_join(path, "ops"), k)
        n_in, n_par, looks_up = NODE_OPS[n.op]
        if len(n.inputs) != n_in:
            raise ctx.err(_join(p, "inputs"), f"{n.op} reads {n_in} rows, got {len(n.inputs)}")
        for j, i in enumerate(n.inputs):
            if not 0 <= i < k:
                raise ctx.err(_join(_join(p, "inputs"), j), f"must name an earlier row (0 to {k - 1}), got {i}")
        if len(n.params) > n_par:
            raise ctx.err(_join(p, "params"), f"{n.op} takes at most {n_par} numbers, got {len(n.params)}")
        variants = NODE_VARIANTS.get(n.op, ())
        if n.variant and n.variant not in variants:
            raise ctx.err(_join(p, "variant"), f"{n.op} has " + (f"the variants {', '.join(map(repr, variants))}"
                                                                  if variants else "no variants") + f", got {n.variant!r}")
        if looks_up != (n.texture is not None):
            raise ctx.err(_join(p, "texture"), f"{n.op} " + ("needs a texture" if looks_up else "takes no texture"))
        if n.op == "image" and not isinstance(n.texture, T.ImageTexture):
            raise ctx.err(_join(p, "texture"), "image looks up an image texture")
        if n.op == "voronoi" and n.params and n.params[0] not in range(len(T.VORONOI_METRICS)):
            raise ctx.err(_join(_join(p, "params"), 0), f"the metric's index: 0 to {len(T.VORONOI_METRICS) - 1} "
                                                        f"({', '.join(T.VORONOI_METRICS)}), got {n.params[0]:g}")
        if n.op == "magic" and n.params and n.params[0] not in range(11):
            raise ctx.err(_join(_join(p, "params"), 0), f"a magic texture's depth: 0 to 10, got {n.params[0]:g}")
        if n.op == "wave" and len(n.params) >= 2 and not (n.params[0] in (0, 1) and n.params[1] in range(4)):
            raise ctx.err(_join(p, "params"), f"a wave's first two: 0 (bands) or 1 (rings), and its direction 0 to 3; "
                                              f"got {n.params[0]:g}, {n.params[1]:g}")
        if (n.op in T.TABLE_OPS) != bool(n.table):
            raise ctx.err(_join(p, "table"), f"a {n.op} needs its table" if n.op in T.TABLE_OPS else
                          f"{n.op} takes no table")
        if n.op in T.TABLE_OPS and len(n.table) != 4 * RAMP_SIZE:
            raise ctx.err(_join(p, "table"), f"must hold {4 * RAMP_SIZE} numbers ({RAMP_SIZE} RGBA entries), got "
                                             f"{len(n.table)}")
        rows += 1 + (4 * RAMP_SIZE // 16 if n.op in T.TABLE_OPS else 0)
    if rows > MAX_NODE_ROWS:
        raise ctx.err(_join(path, "ops"), f"take {rows} rows (a ramp's table 64 of them); a program holds at most "
                                          f"{MAX_NODE_ROWS}")


_CHECKS = {
    T.Mesh: _check_mesh,
    T.ImageTexture: _check_image_texture,
    T.EnvmapBackground: _check_envmap,
    T.SpotLight: _check_spot,
    T.PerspectiveCamera: _check_camera,
    T.OrthographicCamera: _check_camera,
    T.PanoramicCamera: _check_panoramic,
    T.SdUnion: _check_children, T.SdIntersection: _check_children, T.SdSubtraction: _check_children,
    T.SdSmoothUnion: _check_children, T.SdSmoothIntersection: _check_children,
    T.SdSmoothSubtraction: _check_children,
    T.SdBox: _check_box, T.SdRoundBox: _check_box, T.SdEllipsoid: _check_box,
    T.SdRepeat: _check_repeat, T.SdTransform: _check_sdf_transform,
    T.Heightfield: _check_heightfield, T.NodeTexture: _check_nodes,
}


def check_scene(scene: T.Scene, file: str = "") -> None:
    """Cross-field checks that need the whole scene (also run on API-built scenes)."""
    ctx = _Ctx(file, ".")
    rs = scene.render
    if rs.region is not None:
        if any(float(v) != int(v) for v in rs.region):
            raise ctx.err("render.region", f"must be whole pixels, got {list(rs.region)}")
        rs.region = tuple(int(v) for v in rs.region)
        x0, y0, x1, y1 = rs.region
        if not (0 <= x0 < x1 <= rs.width and 0 <= y0 < y1 <= rs.height):
            raise ctx.err("render.region", f"must satisfy 0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height for a "
                                           f"{rs.width}x{rs.height} image, got {list(rs.region)}")
    # the transforms' tests on all objects at once (a Geometry Nodes scene has thousands), then
    # each object's in order, so the first failure is reported as before
    n = len(scene.objects)
    mats = stacked_transforms(o.transform for o in scene.objects).reshape(n, 4, 4)
    with np.errstate(over="ignore", invalid="ignore"):
        finite = np.isfinite(mats).all(axis=(1, 2))
        affine = np.isclose(mats[:, 3], [0, 0, 0, 1], rtol=1e-5, atol=1e-8).all(axis=1)
        lin3 = np.where(finite[:, None, None], mats[:, :3, :3], 1.0)
        dets = det3(lin3)
    for i, o in enumerate(scene.objects):
        p = f"objects[{i}]"
        if isinstance(o.material, str) and o.material not in scene.materials and o.material != "default":
            raise ctx.err(_join(p, "material"), f"no material named {o.material!r} in materials"
                          + (f" (have: {', '.join(sorted(scene.materials))})" if scene.materials else ""))
        if not finite[i]:
            raise ctx.err(_join(p, "transform"), "must be finite")
        if not affine[i]:
            raise ctx.err(_join(p, "transform"), "last row must be 0 0 0 1 (affine)")
        lin = mats[i, :3, :3]
        det = dets[i]
        if not abs(det) > 1e-300:
            raise ctx.err(_join(p, "transform"), "is singular (determinant 0)")
        if not np.isfinite(det):       # entries near 1e308: their products overflow, nothing inverts it
            raise ctx.err(_join(p, "transform"), "is out of range (its determinant overflows)")
        if isinstance(o.shape, (T.Sphere, T.FacingDisk)):
            g = lin.T @ lin
            s2 = g[0, 0]
            if not np.allclose(g, np.eye(3) * s2, rtol=1e-9, atol=1e-12 * max(s2, 1e-300)):
                raise ctx.err(_join(p, "transform"), f"{o.shape.type} shapes accept only rotation, uniform scale and "
                                                     "translation")
        if isinstance(o.shape, T.Mesh) and o.shape.data is None:
            raise ctx.err(_join(p, "shape"), "mesh has neither a loaded file nor data")
        if o.emitter is not None and not isinstance(o.shape, (T.Sphere, T.Mesh, T.Disk, T.FacingDisk)):
            raise ctx.err(_join(p, "emitter"), f"only spheres, disks, facing disks and meshes can be area emitters, "
                                               f"not {o.shape.type}")
        if o.emitter is not None and o.emitter.texture is not None and isinstance(o.shape, (T.Sphere, T.FacingDisk)):
            raise ctx.err(_join(p, "emitter.texture"), f"a textured emitter must be a mesh or a disk (a "
                                                       f"{o.shape.type}'s emitted points carry no texture coordinates)")
    placed = 0
    for i, o in enumerate(scene.objects):
        if o.instances is not None:
            placed += _check_instances(o, mats[i], f"objects[{i}].instances", ctx)
        else:
            placed += 1
    if placed > T.MAX_INSTANCES:
        raise ctx.err("objects", f"place {placed} objects (instances included); a scene holds at most "
                                 f"{T.MAX_INSTANCES}")


def _check_instances(o: T.Object, transform: np.ndarray, path: str, ctx: _Ctx) -> int:
    """Each placement affine and invertible (a sphere's a similarity), as an object's transform;
    the number of placements."""
    inst = np.asarray(o.instances, float).reshape(-1, 4, 4)
    with np.errstate(over="ignore", invalid="ignore"):
        affine = np.isclose(inst[:, 3], [0, 0, 0, 1], rtol=1e-5, atol=1e-8).all(axis=1)
        if not affine.all():
            raise ctx.err(_join(path, int(np.argmin(affine))), "last row must be 0 0 0 1 (affine)")
        W = placements(transform, o.instances)
        lin = W[:, :3, :3]
        det = det3(lin)
        bad = ~((np.abs(det) > 1e-300) & np.isfinite(det))
        if bad.any():
            k = int(np.argmax(bad))
            raise ctx.err(_join(path, k), "is singular with the transform (determinant 0)" if np.isfinite(det[k])
                          else "is out of range with the transform (its determinant overflows)")
        if isinstance(o.shape, (T.Sphere, T.FacingDisk)):
            g = np.einsum("nji,njk->nik", lin, lin)
            s2 = g[:, 0, 0]
            ok = np.all(np.abs(g - np.eye(3) * s2[:, None, None]) <=
                        1e-12 * np.maximum(s2, 1e-300)[:, None, None] + 1e-9 * np.abs(np.eye(3) * s2[:, None, None]),
                        axis=(1, 2))
            if not ok.all():
                raise ctx.err(_join(path, int(np.argmin(ok))), f"{o.shape.type} shapes accept only rotation, "
                                                                "uniform scale and translation")
    return len(inst)



def scene_from_dict(data: Any, file: str = "", base_dir: str = ".") -> T.Scene:
    """Validate a parsed JSON document and build the Scene (meshes and images loaded)."""
    ctx = _Ctx(file, base_dir)
    if not isinstance(data, dict):
        raise ctx.err("", f"the document must be a JSON object, got {_describe(data)}")
    if data.get("format") != T.FORMAT_NAME:
        raise ctx.err("format", f"must be {T.FORMAT_NAME!r}, got {_describe(data.get('format'))}")
    ver = data.get("version")
    if not isinstance(ver, int) or isinstance(ver, bool) or ver < 1:
        raise ctx.err("version", f"must be a positive integer, got {_describe(ver)}")
    if ver > T.FORMAT_VERSION:
        raise ctx.err("version", f"{ver} is newer than this tracer supports ({T.FORMAT_VERSION})")
    scene = _dataclass(T.Scene, data, "", ctx)
    check_scene(scene, file)
    return scene


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON (numbers must be finite)")


def load_json(path: str) -> T.Scene:
    """Read a scene file in our JSON format.  Raises SceneError naming the file and the field on
    bad input.  (tracer.scene.load_scene reads Mitsuba's XML too.)"""
    file = os.fspath(path)
    try:
        size = os.path.getsize(file)
        if size > MAX_FILE_BYTES:
            raise SceneError(file, "", f"file is {size} bytes; scene files are limited to {MAX_FILE_BYTES}")
        with open(file, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        raise SceneError(file, "", "file not found") from None
    except IsADirectoryError:
        raise SceneError(file, "", "is a directory, not a scene file") from None
    except OSError as e:
        raise SceneError(file, "", f"cannot read: {e.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise SceneError(file, "", f"not UTF-8 text (byte {e.start})") from None
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as e:
        raise SceneError(file, "", f"invalid JSON at line {e.lineno} column {e.colno}: {e.msg}") from None
    except ValueError as e:
        raise SceneError(file, "", str(e)) from None
    except RecursionError:
        raise SceneError(file, "", "JSON nested too deeply") from None
    base = os.path.dirname(os.path.abspath(file))
    try:
        scene = scene_from_dict(data, file, base)
    except RecursionError:
        raise SceneError(file, "", "JSON nested too deeply") from None
    if not scene.name:
        scene.name = os.path.splitext(os.path.basename(file))[0]
    return scene


_OWN_FIELDS = {"transform", "camera_visible", "name", "pass_index", "instances"}   # an Object's own (not shared) fields
_SHARED_FIELDS = {"shape", "material", "emitter", "interior"}           # the parts instances share
_NUMBER_TYPES = frozenset((float, int, np.float64, np.float32))


def _plainly_valid(objects, indices) -> list:
    """For each of these objects, whether its own fields are what the converter would accept at
    a glance: a str name, a bool camera_visible, an int pass_index within its bounds, and a
    transform of 16 finite numbers (a tuple or list of floats and ints, or a float array of 16).
    A False sends the object through the converter, which names the field that fails; a True
    only skips the converter's per-number walk (0.5 s for 10,000 instances) where it would pass."""
    out, mats, where = [False] * len(indices), [], []
    for k, i in enumerate(indices):
        o = objects[i]
        if type(o.name) is not str or type(o.camera_visible) is not bool or type(o.pass_index) is not int \
                or not 0 <= o.pass_index <= 2**31 - 1 or o.instances is not None:
            continue
        t = o.transform
        if isinstance(t, np.ndarray):
            if t.dtype.kind != "f" or t.shape not in ((16,), (4, 4)):
                continue
        elif type(t) not in (tuple, list) or len(t) != 16 or not set(map(type, t)) <= _NUMBER_TYPES:
            continue
        mats.append(t)
        where.append(k)
    if mats:
        with np.errstate(over="ignore", invalid="ignore"):
            finite = np.isfinite(stacked_transforms(mats)).all(axis=1)
        for k, f in zip(where, finite):
            out[k] = bool(f)
    return out


def validate_scene(scene: T.Scene) -> None:
    """Check an API-built Scene with the same rules as a file (SceneError on failure)."""
    ctx = _Ctx("<scene>", ".", api=True)
    if not isinstance(scene, T.Scene):
        raise ctx.err("", f"expected a tracer.Scene, got {type(scene).__name__}")
    # instances (objects sharing their shape, material, emitter and interior with an earlier one, as a
    # Geometry Nodes scene's thousands) have their shared parts checked once, on the first; each
    # one's own fields by the same converter, field by field (its transform also with the others
    # in check_scene); an error found on the shortened list is found again on the whole one, so it
    # names the right object
    seen, firsts, rest = set(), [], []
    for i, o in enumerate(scene.objects):
        key = (id(o.shape), o.material if isinstance(o.material, str) else id(o.material), id(o.emitter),
               id(o.interior))
        (rest if key in seen else firsts).append(i)
        seen.add(key)
    short = scene if not rest else replace(scene, objects=[scene.objects[i] for i in firsts])

    def as_dict(sc):
        try:
            return scene_to_dict(sc, for_validation=True)
        except (TypeError, ValueError) as e:
            raise ctx.err("", f"cannot be represented: {e}") from None
    try:
        _dataclass(T.Scene, as_dict(short), "", ctx)
    except SceneError:
        if short is scene:
            raise
        _dataclass(T.Scene, as_dict(scene), "", ctx)
    shared = _SHARED_FIELDS
    own = [f for f in fields(T.Object) if f.name not in shared and not f.metadata.get("api_only")]
    h = hints(T.Object)
    plain = _plainly_valid(scene.objects, rest) if {f.name for f in own} == _OWN_FIELDS else [False] * len(rest)
    for i, ok in zip(rest, plain):
        if ok:
            continue
        o = scene.objects[i]
        for f in own:
            v = getattr(o, f.name)
            if not (f.metadata.get("kind") == "matrices" and isinstance(v, np.ndarray)):   # (read whole)
                v = _plain(v)
            _convert(h[f.name], v, f"objects[{i}].{f.name}", ctx, dict(f.metadata))
    checked = set()
    for i, o in enumerate(scene.objects):
        if id(o.shape) in checked:
            continue
        checked.add(id(o.shape))
        if isinstance(o.shape, T.Heightfield) and o.shape.data is not None:
            d = np.asarray(o.shape.data)
            if d.ndim != 2 or d.shape[0] < 2 or d.shape[1] < 2 or not np.isfinite(d).all():
                raise ctx.err(f"objects[{i}].shape.data", "must be a finite (ny, nx) array with nx, ny >= 2")
        if isinstance(o.shape, T.Mesh):
            if o.shape.data is None:
                raise ctx.err(f"objects[{i}].shape", "mesh has no data (load a PLY or give a TriangleMesh)")
            _check_mesh_data(o.shape.data, f"objects[{i}].shape.data", ctx)
    check_scene(scene, "<scene>")


def _check_mesh_data(m: T.TriangleMesh, path: str, ctx: _Ctx) -> None:
    nv = len(m.positions)
    if not np.isfinite(m.positions).all():
        raise ctx.err(path, "positions must be finite")
    if len(m.faces) and int(m.faces.max()) >= nv:
        raise ctx.err(path, f"a face refers to vertex {int(m.faces.max())} but the mesh has {nv} vertices")
    if m.normals is not None and (m.normals.shape != (nv, 3) or not np.isfinite(m.normals).all()):
        raise ctx.err(path, "normals must be finite, one per vertex")
    if m.uvs is not None and (m.uvs.shape != (nv, 2) or not np.isfinite(m.uvs).all()):
        raise ctx.err(path, "uvs must be finite, one per vertex")
