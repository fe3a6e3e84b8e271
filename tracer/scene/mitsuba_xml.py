"""Read Mitsuba 3 XML scenes into tracer.Scene (the format layer: plain Python).

`<scene>` (and the scene's own properties, its acceleration-structure settings, which change
nothing here), `<default>` with `$name` substitution (and overrides), `<path>`, `<include>`, `id` /
`<ref>`, nested plugins, `to_world` transforms (`lookat`, `translate`, `rotate`, `scale`,
`matrix`, composed in the listed order), `rgb`, scalar and `spectrum` values (constants and
wavelength lists, converted to RGB as Mitsuba's RGB modes do).  Plugins: sensor `perspective`
(fov / fov_axis, or Mitsuba's default 50 mm focal length on a 36 x 24 mm film, its fov
measured along the diagonal), `thinlens` (aperture_radius, focus_distance) and `orthographic`; film
`hdrfilm` (width, height, the crop window as render.region, rfilter box, tent, gaussian (the default),
mitchell, catmullrom or lanczos, splatted as Mitsuba's film does; any other property refused by name); samplers `independent`, `stratified`, `multijitter` and `ldsampler` with
Mitsuba's rounding of their sample_count (MITSUBA_SAMPLERS); integrators `path` (max_depth, rr_depth),
`direct` (as path with max_depth 2: the same expectation), `moment` (its nested integrator);
shapes `obj` (read as Mitsuba reads it), `ply`, `serialized`, `sphere`, `rectangle`, `disk`, `cylinder`, `cube`,
`shapegroup` + `instance`; BSDFs `diffuse`, `conductor` (eta/k), `roughconductor`, `dielectric`,
`thindielectric`, `roughdielectric`, `plastic`, `roughplastic` (ggx or beckmann), `principled`,
`principledthin`, `twosided`, `mask`, `null`, with
Mitsuba's named IORs; textures `bitmap` (filter_type, wrap_mode, raw, to_uv as scale and
translation) and `checkerboard`; emitters `point`, `spot`, `directional`, `constant`, `envmap`,
`area`.  Anything else is a SceneError naming the plugin, the file and the line, never a
silently different image.  Mitsuba's BSDFs are one-sided unless wrapped in `twosided`, and
that is kept; a shape without a BSDF gets Mitsuba's default (diffuse 0.5, black on an
emitter); a PLY's uv is read as Mitsuba reads it (as written; its OBJ reader flips v).
"""
from __future__ import annotations

import math
import os
import re
import xml.etree.ElementTree as ET
from typing import Any, Optional

import numpy as np

from . import types as T
from .affine import inverse3
from .errors import SceneError
from .loader import validate_scene
from .ply import PlyError, read_ply


# Mitsuba's samplers and ours: independent is the same; stratified (a jittered grid) and
# multijitter (Kensler's correlated multi-jittered pattern) both become our stratified sampler,
# which is the multi-jittered one (so at least as stratified as Mitsuba's `stratified`);
# ldsampler (a scrambled (0, 2)-sequence) becomes our sobol, an Owen-scrambled (0, 2)-sequence.
MITSUBA_SAMPLERS = {"independent": "independent", "stratified": "stratified", "multijitter": "stratified",
                    "ldsampler": "sobol"}


# the plugins this importer reads, by tag (each is refused with its file and line otherwise)
PLUGINS = {
    "shape": ("obj", "ply", "serialized", "sphere", "rectangle", "disk", "cylinder", "cube", "shapegroup", "instance"),
    "bsdf": ("twosided", "mask", "null", "blendbsdf", "normalmap", "bumpmap", "diffuse", "conductor", "roughconductor",
             "dielectric", "thindielectric", "roughdielectric", "plastic", "roughplastic", "principled",
             "principledthin"),
    "texture": ("bitmap", "checkerboard", "rawconstant", "mesh_attribute"),
    "emitter": ("point", "spot", "directional", "constant", "envmap", "area", "projector"),
    "sensor": ("perspective", "thinlens", "orthographic"),
    "integrator": ("path", "ptracer", "direct", "moment"),
    "film": ("hdrfilm",), "rfilter": ("box", "tent", "gaussian", "mitchell", "catmullrom", "lanczos"),
    "sampler": tuple(MITSUBA_SAMPLERS),
}


def missing(file: str) -> list[str]:
    """Everything a Mitsuba scene uses that this importer cannot give it, found without
    loading it: plugins not in PLUGINS and files that do not exist (relative to the scene or
    its <path> entries), each once, in document order.  (load_mitsuba stops at the first.)"""
    try:
        root = ET.parse(file).getroot()
    except (OSError, ET.ParseError) as e:
        return [f"cannot read {file}: {e}"]
    base = os.path.dirname(os.path.abspath(file))
    dirs = [base] + [os.path.join(base, el.get("value", "")) for el in root.iter("path")]
    out: list[str] = []
    for el in root.iter():
        if el.tag in PLUGINS and el.get("type") and el.get("type") not in PLUGINS[el.tag] \
                and not el.get("type", "").startswith("$"):
            out.append(f"{el.tag} plugin {el.get('type')!r}")
        if el.tag == "string" and el.get("name") == "filename":
            v = el.get("value", "")
            if "$" not in v and not any(os.path.exists(os.path.join(d, v)) for d in dirs):
                out.append(f"file {v} (not in this copy)")
    seen: set = set()
    return [m for m in out if not (m in seen or seen.add(m))]


LINES: dict[int, int] = {}
_KEEP: list = []


class _Ctx:
    def __init__(self, file: str, defaults: dict[str, str]):
        self.file = file
        self.dirs = [os.path.dirname(os.path.abspath(file))]
        self.defaults = dict(defaults)
        self.overrides = dict(defaults)
        self.ids: dict[str, Any] = {}            # plugins built, by id
        self.by_id: dict[str, Any] = {}          # every element with an id in the document (first pass)
        self.building: list[str] = []            # ids being built: a <ref> to one of them is a cycle
        self.current = None                      # the plugin element being read (for the last-resort error)
        self.images: dict[tuple[str, str], np.ndarray] = {}

    def err(self, el, msg: str) -> SceneError:
        line = LINES.get(id(el), "?")
        return SceneError(self.file, f"line {line}", msg)

    def resolve(self, name: str) -> str:
        for d in reversed(self.dirs):
            p = os.path.normpath(os.path.join(d, name))
            if os.path.exists(p):
                return p
        return os.path.normpath(os.path.join(self.dirs[0], name))

    def value(self, el, attr="value") -> str:
        v = el.get(attr)
        if v is None:
            raise self.err(el, f"<{el.tag}> has no {attr}")
        return re.sub(r"\$(\w+)", lambda m: self._sub(el, m.group(1)), v)

    def _sub(self, el, name: str) -> str:
        if name not in self.defaults:
            raise self.err(el, f"${name} is not defined (no <default name=\"{name}\">)")
        return self.defaults[name]


def _floats(s: str) -> list[float]:
    return [float(x) for x in re.split(r"[,\s]+", s.strip()) if x]


def _with_lines(file: str) -> ET.Element:
    """Parse, attaching the source line to each element (for error messages)."""
    try:
        root = ET.parse(file).getroot()
    except FileNotFoundError:
        raise SceneError(file, "", "file not found") from None
    except OSError as e:
        raise SceneError(file, "", f"cannot read: {e.strerror or e}") from None
    except ET.ParseError as e:
        raise SceneError(file, "", f"invalid XML: {e}") from None
    import xml.parsers.expat as expat
    lines: list[int] = []
    p = expat.ParserCreate()
    p.StartElementHandler = lambda name, attrs: lines.append(p.CurrentLineNumber)
    with open(file, "rb") as f:
        p.Parse(f.read(), True)
    LINES.update({id(el): ln for el, ln in zip(root.iter(), lines)})
    _KEEP.append(root)   # ids stay valid while the tree lives
    return root


def _numbers(ctx: _Ctx, t, attr: str, counts: tuple, default=None) -> list[float]:
    """A transform step's list of finite numbers in attribute attr, of one of the counts."""
    if t.get(attr) is None and default is not None:
        return list(default)
    text = ctx.value(t, attr)
    try:
        v = _floats(text)
    except ValueError:
        raise ctx.err(t, f"<{t.tag} {attr}=\"{text}\">: not a list of numbers") from None
    if len(v) not in counts or not all(math.isfinite(x) for x in v):
        raise ctx.err(t, f"<{t.tag} {attr}=\"{text}\">: expected {' or '.join(map(str, counts))} finite numbers")
    return v


def _xyz(ctx: _Ctx, t, default: float) -> list[float]:
    """A transform step's x, y, z attributes (each defaulting to `default`)."""
    return [_numbers(ctx, t, k, (1,), (default,))[0] for k in "xyz"]


def _transform(ctx: _Ctx, el) -> np.ndarray:
    M = np.eye(4)
    for t in el:
        if t.tag == "translate":
            v = _numbers(ctx, t, "value", (1, 3)) if t.get("value") else _xyz(ctx, t, 0.0)
            S = np.eye(4)
            S[:3, 3] = v * 3 if len(v) == 1 else v
        elif t.tag == "scale":
            if t.get("value"):
                v = _numbers(ctx, t, "value", (1, 3))
                v = v * 3 if len(v) == 1 else v
            else:
                v = _xyz(ctx, t, 1.0)
            S = np.diag([*v, 1.0])
        elif t.tag == "rotate":
            axis = np.array(_xyz(ctx, t, 0.0) if not t.get("value") else _numbers(ctx, t, "value", (3,)))
            ang = math.radians(_numbers(ctx, t, "angle", (1,))[0])
            if not np.linalg.norm(axis) > 0:
                raise ctx.err(t, "<rotate> has no axis (x, y, z all zero)")
            a = axis / np.linalg.norm(axis)
            K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            S = np.eye(4)
            S[:3, :3] = np.eye(3) + math.sin(ang) * K + (1 - math.cos(ang)) * K @ K
        elif t.tag == "matrix":
            v = _numbers(ctx, t, "value", (9, 16))
            S = np.eye(4)
            if len(v) == 9:
                S[:3, :3] = np.reshape(v, (3, 3))
            else:
                S = np.reshape(v, (4, 4))
        elif t.tag == "lookat":
            o = np.array(_numbers(ctx, t, "origin", (3,)))
            tg = np.array(_numbers(ctx, t, "target", (3,)))
            up = np.array(_numbers(ctx, t, "up", (3,), (0.0, 1.0, 0.0)))
            if not np.linalg.norm(tg - o) > 0:
                raise ctx.err(t, "<lookat>: origin and target are the same point")
            d = (tg - o) / np.linalg.norm(tg - o)
            left = np.cross(up, d)
            if not np.linalg.norm(left) > 1e-12 * max(1.0, float(np.linalg.norm(up))):
                raise ctx.err(t, "<lookat>: up is parallel to the view direction (or zero)")
            left /= np.linalg.norm(left)
            nu = np.cross(d, left)
            S = np.eye(4)
            S[:3, 0], S[:3, 1], S[:3, 2], S[:3, 3] = left, nu, d, o
        else:
            raise ctx.err(t, f"unsupported transform <{t.tag}>")
        M = S @ M
    return M


def _props(ctx: _Ctx, el) -> dict[str, Any]:
    """Named properties of a plugin element: values, transforms and nested plugins."""
    out: dict[str, Any] = {}
    for c in el:
        name = c.get("name")
        if c.tag in ("integer", "float"):
            try:
                out[name] = float(ctx.value(c))
            except ValueError:
                raise ctx.err(c, f"<{c.tag} name=\"{name}\">: {ctx.value(c)!r} is not a number") from None
        elif c.tag == "boolean":
            out[name] = ctx.value(c).lower() == "true"
        elif c.tag == "string":
            out[name] = ctx.value(c)
        elif c.tag in ("vector", "point") and c.get("value") is None:
            out[name] = tuple(_numbers(ctx, c, k, (1,), (0.0,))[0] for k in "xyz")
        elif c.tag == "spectrum":
            out[name] = _spectrum(ctx, c, el.tag == "emitter")
        elif c.tag in ("rgb", "vector", "point"):
            try:
                v = _floats(ctx.value(c))
            except ValueError:
                raise ctx.err(c, f"<{c.tag} name=\"{name}\">: {ctx.value(c)!r} is not a list of numbers") from None
            if len(v) not in (1, 3):
                raise ctx.err(c, f"<{c.tag} name=\"{name}\">: expected 1 or 3 numbers, got {len(v)}")
            out[name] = tuple(v * 3 if len(v) == 1 else v)
        elif c.tag == "transform":
            out[name] = _transform(ctx, c)
        elif c.tag == "ref":
            target = _ref(ctx, c)
            if name and target["_tag"] == "texture":
                out[name] = target                # a texture-valued property, by reference
            else:
                out.setdefault("_children", []).append(target)
        elif c.tag == "texture" and name:
            out[name] = _plugin(ctx, c)           # a texture-valued property (reflectance, say)
        else:
            out.setdefault("_children", []).append(_plugin(ctx, c))
    return out


# Mitsuba's linear XYZ -> sRGB (Rec. 709 primaries, D65 white)
_XYZ_TO_SRGB = np.array([[3.240479, -1.537150, -0.498535],
                         [-0.969256, 1.875991, 0.041556],
                         [0.055648, -0.204043, 1.057311]])


def spectrum_to_rgb(wavelengths, values, emission: bool) -> tuple[float, float, float]:
    """A piecewise-linear spectrum as Mitsuba's RGB modes convert it: 1000 points over the
    CIE range 360-830 nm, zero outside the given wavelengths, against the CIE 1931 2-degree
    matching functions (times the D65 illuminant for reflectances, whose constant spectra
    stay grey; as given for emission, so a constant radiance is the equal-energy white's
    sRGB, (1.205, 0.948, 0.909)), normalised by the same sum for a constant 1, then XYZ ->
    linear sRGB; reflectances are clipped to [0, 1].  Matches Mitsuba 3.9's values to
    1e-5 for emission lists (4e-4 for a constant emission) and 2e-4 for reflectance (its D65
    table differs slightly beyond 780 nm;
    checked in tests/test_mitsuba_suite.py)."""
    try:
        import colour
    except ImportError:
        raise ValueError("wavelength spectra need colour-science (pip install colour-science)") from None
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    d65 = colour.SDS_ILLUMINANTS["D65"]
    x = 360.0 + np.arange(1000) / 999.0 * 470.0
    # Mitsuba interpolates the CIE tables at 5 nm linearly (matching its values to 1e-5)
    w5 = np.arange(360.0, 831.0, 5.0)
    xyz = np.stack([np.interp(x, w5, np.interp(w5, cmfs.wavelengths, cmfs.values[:, k])) for k in range(3)], -1)
    if not emission:
        xyz = xyz * np.interp(x, d65.wavelengths, d65.values)[:, None]
    wl, v = np.asarray(wavelengths, float), np.asarray(values, float)
    inside = (x >= wl[0]) & (x <= wl[-1])
    y = np.where(inside, np.interp(x, wl, v), 0.0)
    rgb = _XYZ_TO_SRGB @ ((xyz * y[:, None]).sum(0) / xyz[:, 1].sum())
    if emission:
        return tuple(float(c) for c in rgb)
    # Mitsuba's reflectances come out 0.1 % darker than this normalised sum (a constant 1 gives
    # 0.9989): its sum steps (830 - 360) / 1000 over 1000 points, 999 intervals, while its
    # normalisation is the integral.  Reproduced, so that imported albedos equal Mitsuba's.
    return tuple(float(c) for c in np.clip(rgb * (999.0 / 1000.0), 0.0, 1.0))


def _spectrum(ctx: _Ctx, c, emission: bool) -> tuple:
    """<spectrum value="0.5"/> or value="400:0.1, 500:0.5, ...": its RGB value."""
    text = ctx.value(c)
    try:
        if ":" not in text:
            v = _floats(text)
            if len(v) != 1:
                raise ValueError
            # a constant: grey as a reflectance, the equal-energy white as an emission
            return tuple(v[0] * e for e in (spectrum_to_rgb([360.0, 830.0], [1.0, 1.0], True) if emission else (1, 1, 1)))
        pairs = [p.split(":") for p in re.split(r"\s*,\s*", text.strip()) if p]
        wl = [float(a) for a, _ in pairs]
        vals = [float(b) for _, b in pairs]
    except ValueError:
        raise ctx.err(c, f"<spectrum name=\"{c.get('name')}\">: {text!r} is neither a number nor a list of "
                         "wavelength:value pairs") from None
    if len(wl) < 2 or any(b <= a for a, b in zip(wl, wl[1:])):
        raise ctx.err(c, f"<spectrum name=\"{c.get('name')}\">: needs two or more increasing wavelengths")
    return spectrum_to_rgb(wl, vals, emission)


def _plugin(ctx: _Ctx, el):
    """A plugin element built into its property dict; one with an id is built once, wherever it
    is defined, and every <ref> to it shares that one."""
    key = el.get("id")
    if key is not None and key in ctx.ids and ctx.ids[key]["_el"] is el:
        return ctx.ids[key]
    kind, typ = el.tag, (ctx.value(el, "type") if el.get("type") else None)
    ctx.current = el
    if key is not None:
        ctx.building.append(key)
    try:
        p = _props(ctx, el)
    finally:
        if key is not None:
            ctx.building.pop()
    p["_tag"], p["_type"], p["_el"] = kind, typ, el
    if key is not None:
        ctx.ids[key] = p
    return p


def _ref(ctx: _Ctx, c):
    """What a <ref id="..."> names: the element with that id anywhere in the document or its
    includes, before or after the reference (Mitsuba builds the whole tree, then resolves)."""
    key = c.get("id")
    if key is None:
        raise ctx.err(c, "<ref> has no id")
    if key in ctx.building:
        chain = ctx.building[ctx.building.index(key):] + [key]
        raise ctx.err(c, f"<ref id=\"{key}\"> makes a cycle: " + " -> ".join(chain))
    if key in ctx.ids:
        return ctx.ids[key]
    el = ctx.by_id.get(key)
    if el is None:
        raise ctx.err(c, f"<ref id=\"{key}\"> names nothing in the scene")
    return _plugin(ctx, el)


def _index_ids(ctx: _Ctx, el) -> None:
    """The first pass: note every element with an id under el (a <ref>'s id names, not defines)."""
    for e in el.iter():
        key = e.get("id")
        if key is None or e.tag == "ref":
            continue
        if key in ctx.by_id:
            raise ctx.err(e, f"id {key!r} is defined twice (first at line {LINES.get(id(ctx.by_id[key]), '?')})")
        ctx.by_id[key] = e


def _only(ctx: _Ctx, p, allowed: tuple = (), textures: tuple = ()) -> None:
    """Refuse nested plugins and texture-valued properties this importer would otherwise
    ignore: an unsupported feature is an error, never a silently different image."""
    for c in p.get("_children", []):
        if c["_tag"] not in allowed:
            raise ctx.err(c["_el"], f"nested <{c['_tag']} type=\"{c['_type']}\"> in {p['_tag']} {p['_type']!r} "
                                    "is not supported yet")
    for k, v in p.items():
        if not k.startswith("_") and isinstance(v, dict) and k not in textures:
            raise ctx.err(v["_el"], f"a <texture type=\"{v['_type']}\"> as {k!r} of {p['_tag']} {p['_type']!r} "
                                    "is not supported yet")


def _uv_affine(ctx: _Ctx, p) -> tuple[np.ndarray, np.ndarray]:
    """Mitsuba's to_uv as (A, t): uv' = A uv + t, A its 2 x 2 part (a z-rotation, scale and shear
    of the uv plane), t its translation."""
    M = p.get("to_uv", np.eye(4))
    if np.abs(M[:2, 2]).max() > 1e-12 or np.abs(M[2, :2]).max() > 1e-12:
        raise ctx.err(p["_el"], "to_uv mixes u, v with the third coordinate, which uv lookups do not have")
    return np.array(M[:2, :2], float), np.array(M[:2, 3], float)


def _rotation_scale(ctx: _Ctx, p, A: np.ndarray) -> tuple[float, float, float]:
    """A 2 x 2 uv map as our (rotation in degrees, s_u, s_v) with A = R(rotation) diag(s_u, s_v);
    a sheared map (its columns not orthogonal) is refused."""
    if abs(A[0, 1]) < 1e-12 and abs(A[1, 0]) < 1e-12:
        return 0.0, float(A[0, 0]), float(A[1, 1])
    th = math.atan2(A[1, 0], A[0, 0])
    c, s = math.cos(th), math.sin(th)
    su = math.hypot(A[0, 0], A[1, 0])
    sv = -A[0, 1] * s + A[1, 1] * c
    if not su > 0 or np.abs(A[:, 1] - sv * np.array([-s, c])).max() > 1e-9 * max(1.0, abs(sv)):
        raise ctx.err(p["_el"], "to_uv with a shear is not supported (rotation, scale and translation are)")
    return math.degrees(th), su, sv


def _scalar_texture(ctx: _Ctx, p):
    """A texture used for a scalar (roughness, opacity, a blend weight): Mitsuba evaluates it
    with eval_1, and its checkerboard's eval_1 has the opposite parity to its colour eval
    (measured on Mitsuba 3.9: color1 where eval gives color0), so the colours swap here."""
    t = _texture(ctx, p)
    if isinstance(t, T.CheckerTexture):
        t = T.CheckerTexture(color0=t.color1, color1=t.color0, scale=t.scale, offset=t.offset, rotation=t.rotation)
    return t


def _texture(ctx: _Ctx, p):
    """A Mitsuba texture as ours.  Our shapes carry (u, 1 - v) of Mitsuba's uv (Blender's
    v-up convention, where our image lookup puts v = 1 at the top row), so with Mitsuba's
    uv' = (s_u u + t_u, s_v v + t_v):
      bitmap (v' = 0 at the top row):  ours (s_u, s_v) scale, (t_u, 1 - s_v - t_v) offset;
      checkerboard (color0 where floor(2u') + floor(2v') is even):  ours scale (2 s_u, -2 s_v),
      offset (2 t_u, 2 (s_v + t_v)).
    A to_uv with a rotation, uv' = A uv + t with A = [[a, b], [c, d]], is in ours (v -> 1 - v) the map
    [[a, -b], [-c, d]] with offset (b + t_u, 1 - d - t_v) for a bitmap, and the checkerboard's
    2 [[a, -b], [c, -d]] with offset 2 (b + t_u, d + t_v): a rotation and a scale each."""
    typ = p["_type"]
    _only(ctx, p)
    A, t = _uv_affine(ctx, p)
    (a, b), (c, d) = A
    tu, tv = t
    if typ == "bitmap":
        if "filename" not in p:
            raise ctx.err(p["_el"], "bitmap needs a filename")
        path = ctx.resolve(p["filename"])
        if not os.path.exists(path):
            raise ctx.err(p["_el"], f"bitmap {p['filename']!r}: file not found")
        filt = p.get("filter_type", "bilinear")
        wrap = p.get("wrap_mode", "repeat")
        if filt not in ("bilinear", "nearest"):
            raise ctx.err(p["_el"], f"bitmap filter_type {filt!r}: expected bilinear or nearest")
        if wrap not in ("repeat", "mirror", "clamp"):
            raise ctx.err(p["_el"], f"bitmap wrap_mode {wrap!r}: expected repeat, mirror or clamp")
        cs = "linear" if p.get("raw", False) else "auto"
        key = (path, cs)
        if key not in ctx.images:
            from ..imageio import ImageError, read_image
            try:
                ctx.images[key] = read_image(path, cs)
            except ImageError as e:
                raise ctx.err(p["_el"], f"bitmap {p['filename']!r}: {e}") from None
        rot, su, sv = _rotation_scale(ctx, p, np.array([[a, -b], [-c, d]]))
        return T.ImageTexture(file=path, colorspace=cs, scale=(su, sv), rotation=rot, offset=(b + tu, 1.0 - d - tv),
                              filter=filt, wrap=wrap, pixels=ctx.images[key])
    if typ == "checkerboard":
        c0, c1 = p.get("color0", (0.4,) * 3), p.get("color1", (0.2,) * 3)
        if isinstance(c0, dict) or isinstance(c1, dict):
            raise ctx.err(p["_el"], "checkerboard with textured colours is not supported yet")
        c0, c1 = ((c,) * 3 if isinstance(c, float) else c for c in (c0, c1))   # float-valued checkerboards
        rot, su, sv = _rotation_scale(ctx, p, 2.0 * np.array([[a, -b], [c, -d]]))
        return T.CheckerTexture(color0=tuple(c0), color1=tuple(c1), scale=(su, sv), rotation=rot,
                                offset=(2 * (b + tu), 2 * (d + tv)))
    if typ == "rawconstant":
        v = p.get("value", (1.0,) * 3)
        v = tuple(v) if isinstance(v, tuple) else (float(v),) * 3
        return T.ImageTexture(file="<rawconstant>", colorspace="linear", filter="nearest",
                              pixels=np.array([[v]], np.float32))
    if typ == "mesh_attribute":
        name = p.get("name", "")
        if not (name.startswith("vertex_") or name.startswith("face_")):
            raise ctx.err(p["_el"], f"mesh_attribute name {name!r}: expected vertex_... or face_...")
        if p.get("scale", 1.0) != 1.0:
            raise ctx.err(p["_el"], "mesh_attribute scale is not supported yet")
        return T.AttributeTexture(name=name)
    raise ctx.err(p["_el"], f"unsupported texture plugin {typ!r}")


def _rgb(p, name: str, default) -> tuple:
    """An RGB-valued property (a texture there was already refused by _only)."""
    return tuple(p.get(name, default))


def _color(ctx: _Ctx, p, name: str, default):
    """An RGB or texture-valued property."""
    v = p.get(name, default)
    return _texture(ctx, v) if isinstance(v, dict) else tuple(v)


# Mitsuba's named indices of refraction (its documentation's table)
IOR = {"vacuum": 1.0, "helium": 1.000036, "hydrogen": 1.000132, "air": 1.000277, "carbon dioxide": 1.00045,
       "water": 1.3330, "acetone": 1.36, "ethanol": 1.361, "carbon tetrachloride": 1.461, "glycerol": 1.4729,
       "benzene": 1.501, "silicone oil": 1.52045, "bromine": 1.661, "water ice": 1.31, "fused quartz": 1.458,
       "pyrex": 1.470, "acrylic glass": 1.49, "polypropylene": 1.49, "bk7": 1.5046, "sodium chloride": 1.544,
       "amber": 1.55, "pet": 1.5750, "diamond": 2.419}


def _ior(ctx: _Ctx, p, name: str, default: float) -> float:
    v = p.get(name, default)
    if isinstance(v, str):
        if v.lower() in IOR:
            return IOR[v.lower()]
        try:
            return float(v)
        except ValueError:
            raise ctx.err(p["_el"], f"{p['_type']} {name} {v!r}: not a number or a known material "
                                    f"({', '.join(sorted(IOR))})") from None
    return float(v)


def _bsdf(ctx: _Ctx, p, two_sided: bool = False):
    typ = p["_type"]
    if typ not in PLUGINS["bsdf"]:
        raise ctx.err(p["_el"], f"unsupported bsdf plugin {typ!r}")
    if typ in ("principled", "principledthin"):
        return _principled(ctx, p)
    textured = {"diffuse": ("reflectance",), "plastic": ("diffuse_reflectance",), "mask": ("opacity",),
                "blendbsdf": ("weight",), "normalmap": ("normalmap",),
                "roughplastic": ("diffuse_reflectance",), "roughconductor": ("alpha", "alpha_u", "alpha_v"),
                "roughdielectric": ("alpha", "alpha_u", "alpha_v")}
    if typ == "bumpmap":
        # the height texture may have any name
        textured = dict(textured, bumpmap=tuple(k for k, v in p.items() if isinstance(v, dict) and not k.startswith("_")))
    _only(ctx, p, ("bsdf",) if typ in ("twosided", "mask", "blendbsdf", "normalmap", "bumpmap") else (), textured.get(typ, ()))
    if typ == "bumpmap":
        inner = [c for c in p.get("_children", []) if c["_tag"] == "bsdf"]
        heights = [v for k, v in p.items() if isinstance(v, dict) and not k.startswith("_")]
        if len(inner) != 1 or len(heights) != 1:
            raise ctx.err(p["_el"], "bumpmap needs one height texture and one nested bsdf")
        nested = _bsdf(ctx, inner[0], two_sided)
        if isinstance(nested, (T.MaskMaterial, T.BlendMaterial, T.NormalMapMaterial, T.BumpMapMaterial)):
            raise ctx.err(inner[0]["_el"], "a mask, blend, normal or bump map inside a bumpmap is not supported")
        return T.BumpMapMaterial(height=_texture(ctx, heights[0]), scale=float(p.get("scale", 1.0)), material=nested)
    if typ == "normalmap":
        inner = [c for c in p.get("_children", []) if c["_tag"] == "bsdf"]
        if len(inner) != 1 or not isinstance(p.get("normalmap"), dict):
            raise ctx.err(p["_el"], "normalmap needs a normalmap texture and one nested bsdf")
        nested = _bsdf(ctx, inner[0], two_sided)
        if isinstance(nested, (T.MaskMaterial, T.BlendMaterial, T.NormalMapMaterial)):
            raise ctx.err(inner[0]["_el"], "a mask, blend or normal map inside a normalmap is not supported")
        return T.NormalMapMaterial(normal_map=_texture(ctx, p["normalmap"]), material=nested)
    if typ == "blendbsdf":
        inner = [c for c in p.get("_children", []) if c["_tag"] == "bsdf"]
        if len(inner) != 2:
            raise ctx.err(p["_el"], "blendbsdf needs exactly two nested bsdfs")
        a, b = (_bsdf(ctx, c, two_sided) for c in inner)
        for c, mat in zip(inner, (a, b)):
            if isinstance(mat, (T.MaskMaterial, T.BlendMaterial)):
                raise ctx.err(c["_el"], "a mask or blendbsdf inside a blendbsdf is not supported")
        wt = p.get("weight", 0.5)
        weight = _scalar_texture(ctx, wt) if isinstance(wt, dict) else float(wt[0] if isinstance(wt, tuple) else wt)
        return T.BlendMaterial(weight=weight, a=a, b=b)
    if typ == "null":
        # no surface: light passes unchanged, a delta of its own for the path (Mitsuba's null BSDF
        # is the mask's null lobe, which the mask at opacity 0 is alone)
        _only(ctx, p)
        return T.MaskMaterial(opacity=0.0, material=T.DiffuseMaterial(reflectance=(0.0, 0.0, 0.0)))
    if typ == "mask":
        inner = [c for c in p.get("_children", []) if c["_tag"] == "bsdf"]
        if len(inner) != 1:
            raise ctx.err(p["_el"], "mask needs exactly one nested bsdf")
        nested = _bsdf(ctx, inner[0], two_sided)
        if isinstance(nested, T.MaskMaterial):
            raise ctx.err(inner[0]["_el"], "a mask inside a mask is not supported")
        op = p.get("opacity", 0.5)
        opacity = _scalar_texture(ctx, op) if isinstance(op, dict) else float(op[0] if isinstance(op, tuple) else op)
        return T.MaskMaterial(opacity=opacity, material=nested)
    if typ == "twosided":
        inner = [c for c in p.get("_children", []) if c["_tag"] == "bsdf"]
        if not inner:
            raise ctx.err(p["_el"], "twosided needs a nested bsdf")
        return _bsdf(ctx, inner[0], True)
    if typ == "diffuse":
        return T.DiffuseMaterial(reflectance=_color(ctx, p, "reflectance", (0.5,) * 3), two_sided=two_sided)
    if typ in ("conductor", "roughconductor"):
        name = p.get("material", "none")
        if name != "none":
            from .conductors import CONDUCTORS
            if name not in CONDUCTORS:
                raise ctx.err(p["_el"], f"conductor material {name!r}: not one of Mitsuba's named conductors "
                                        f"({', '.join(sorted(CONDUCTORS))})")
            if "eta" in p or "k" in p:
                raise ctx.err(p["_el"], f"conductor material {name!r} and an explicit eta / k: give one of them")
            p = dict(p, eta=CONDUCTORS[name][0], k=CONDUCTORS[name][1])
        common = dict(eta=_rgb(p, "eta", (0.0,) * 3), k=_rgb(p, "k", (1.0,) * 3),
                      specular_reflectance=_rgb(p, "specular_reflectance", (1.0,) * 3), two_sided=two_sided)
        if typ == "conductor":
            return T.ConductorMaterial(**common)
        return T.RoughConductorMaterial(**_rough(ctx, p), **common)
    if typ == "dielectric":
        return T.DielectricMaterial(int_ior=_ior(ctx, p, "int_ior", 1.5046), ext_ior=_ior(ctx, p, "ext_ior", 1.000277),
                                    specular_reflectance=_rgb(p, "specular_reflectance", (1.0,) * 3),
                                    specular_transmittance=_rgb(p, "specular_transmittance", (1.0,) * 3))
    if typ == "thindielectric":
        return T.ThinDielectricMaterial(int_ior=_ior(ctx, p, "int_ior", 1.5046), ext_ior=_ior(ctx, p, "ext_ior", 1.000277),
                                        specular_reflectance=_rgb(p, "specular_reflectance", (1.0,) * 3),
                                        specular_transmittance=_rgb(p, "specular_transmittance", (1.0,) * 3))
    if typ == "roughdielectric":
        return T.RoughDielectricMaterial(int_ior=_ior(ctx, p, "int_ior", 1.5046), ext_ior=_ior(ctx, p, "ext_ior", 1.000277),
                                         specular_reflectance=_rgb(p, "specular_reflectance", (1.0,) * 3),
                                         specular_transmittance=_rgb(p, "specular_transmittance", (1.0,) * 3),
                                         **_rough(ctx, p))
    if typ in ("plastic", "roughplastic"):
        common = dict(diffuse_reflectance=_color(ctx, p, "diffuse_reflectance", (0.5,) * 3),
                      specular_reflectance=_rgb(p, "specular_reflectance", (1.0,) * 3),
                      int_ior=_ior(ctx, p, "int_ior", 1.49), ext_ior=_ior(ctx, p, "ext_ior", 1.000277),
                      nonlinear=bool(p.get("nonlinear", False)), two_sided=two_sided)
        if typ == "plastic":
            return T.PlasticMaterial(**common)
        return T.RoughPlasticMaterial(**_rough(ctx, p), **common)
    raise ctx.err(p["_el"], f"unsupported bsdf plugin {typ!r}")


PRINCIPLED_WEIGHTS = {
    "principled": ("roughness", "anisotropic", "metallic", "spec_trans", "spec_tint", "sheen", "sheen_tint",
                   "flatness", "clearcoat", "clearcoat_gloss"),
    "principledthin": ("roughness", "anisotropic", "spec_trans", "spec_tint", "sheen", "sheen_tint", "flatness",
                       "eta", "diff_trans")}
# these only change how Mitsuba spends its samples, not the image it converges to
PRINCIPLED_SAMPLING = ("main_specular_sampling_rate", "clearcoat_sampling_rate", "diffuse_reflectance_sampling_rate",
                       "specular_reflectance_sampling_rate", "specular_transmittance_sampling_rate",
                       "diffuse_transmittance_sampling_rate")


def _principled(ctx: _Ctx, p):
    """Mitsuba's principled and principledthin BSDFs, with its defaults (base colour 0.5,
    roughness 0.5, specular 0.5 or a thin eta of 1.5, the other weights 0); weights are values
    or textures (read with eval_1, as the scalar checkerboard's swapped parity needs)."""
    typ = p["_type"]
    weights = PRINCIPLED_WEIGHTS[typ]
    _only(ctx, p, (), ("base_color",) + weights)
    known = {"base_color", *weights, *PRINCIPLED_SAMPLING} | ({"eta", "specular"} if typ == "principled" else set())
    for k in p:
        if not k.startswith("_") and k not in known:
            raise ctx.err(p["_el"], f"{typ}: unknown parameter {k!r}")
    if "eta" in p and "specular" in p:
        raise ctx.err(p["_el"], "principled: give eta or specular, not both (Mitsuba refuses both)")
    kw = {}
    for name in weights:
        if name in p:
            v = p[name]
            kw[name] = _scalar_texture(ctx, v) if isinstance(v, dict) else float(v[0] if isinstance(v, tuple) else v)
    try:
        if typ == "principledthin":
            return T.PrincipledThinMaterial(base_color=_color(ctx, p, "base_color", (0.5,) * 3), **kw)
        return T.PrincipledMaterial(base_color=_color(ctx, p, "base_color", (0.5,) * 3),
                                    eta=float(p["eta"]) if "eta" in p else None,
                                    specular=float(p.get("specular", 0.5)), **kw)
    except (TypeError, ValueError) as e:
        raise ctx.err(p["_el"], f"{typ}: {e}") from None


def _rough(ctx: _Ctx, p) -> dict:
    """alpha and distribution of a rough BSDF, with Mitsuba's defaults (beckmann, 0.1);
    anisotropic roughness (alpha_u != alpha_v) is refused."""
    dist = p.get("distribution", "beckmann")
    if dist not in ("ggx", "beckmann"):
        raise ctx.err(p["_el"], f"{p['_type']}: distribution {dist!r} (expected ggx or beckmann)")
    if "alpha_u" in p or "alpha_v" in p:
        au, av = p.get("alpha_u", p.get("alpha", 0.1)), p.get("alpha_v", p.get("alpha", 0.1))
        if isinstance(au, dict) or isinstance(av, dict):
            if p["_type"] == "roughplastic":
                raise ctx.err(p["_el"], "roughplastic: textured roughness is not supported")
            out = {"distribution": dist}
            for key, v in (("alpha", au), ("alpha_v", av)):
                if isinstance(v, dict):
                    out[key] = 0.1
                    out[key + "_texture"] = _scalar_texture(ctx, v)
                else:
                    out[key] = float(v)
            return out
        if float(au) != float(av):
            if p["_type"] == "roughplastic":
                raise ctx.err(p["_el"], "roughplastic: anisotropic roughness is not supported")
            return {"alpha": float(au), "alpha_v": float(av), "distribution": dist}
        alpha = float(au)
    else:
        alpha = p.get("alpha", 0.1)
        if isinstance(alpha, dict):
            if p["_type"] == "roughplastic":
                raise ctx.err(alpha["_el"], "roughplastic: textured roughness is not supported")
            return {"alpha": 0.1, "alpha_texture": _scalar_texture(ctx, alpha), "distribution": dist}
        alpha = float(alpha)
    return {"alpha": alpha, "distribution": dist}


def _coordinate_system(n: np.ndarray) -> tuple:
    """Mitsuba's coordinate_system (Duff et al. 2017): s, t, n, a right-handed frame."""
    sign = math.copysign(1.0, n[2])
    a = -1.0 / (sign + n[2])
    b = n[0] * n[1] * a
    s = np.array([1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]])
    t = np.array([b, sign + n[1] * n[1] * a, -n[1]])
    return s, t, n


def _cube(M: np.ndarray) -> T.TriangleMesh:
    """Mitsuba's cube: the six faces of [-1, 1]^3, each four vertices of its own with the
    face's normal and uv (0, 1), (1, 1), (1, 0), (0, 0) in Mitsuba's order (our v = 1 - that),
    two triangles (0, 1, 2), (3, 0, 2) a face; to_world is baked into the vertices (normals by
    its inverse transpose), as Mitsuba does."""
    # per face: its normal, then its four corners in Mitsuba's order
    faces = [((0, -1, 0), ((1, -1, -1), (1, -1, 1), (-1, -1, 1), (-1, -1, -1))),
             ((0, 1, 0), ((1, 1, -1), (-1, 1, -1), (-1, 1, 1), (1, 1, 1))),
             ((1, 0, 0), ((1, -1, -1), (1, 1, -1), (1, 1, 1), (1, -1, 1))),
             ((0, 0, 1), ((1, -1, 1), (1, 1, 1), (-1, 1, 1), (-1, -1, 1))),
             ((-1, 0, 0), ((-1, -1, 1), (-1, 1, 1), (-1, 1, -1), (-1, -1, -1))),
             ((0, 0, -1), ((1, 1, -1), (1, -1, -1), (-1, -1, -1), (-1, 1, -1)))]
    P = np.array([c for _, cs in faces for c in cs], float)
    N = np.array([n for n, cs in faces for _ in cs], float)
    uv = np.tile(np.array([(0, 1), (1, 1), (1, 0), (0, 0)], float), (6, 1))
    F = np.array([(4 * f + a, 4 * f + b, 4 * f + c) for f in range(6) for a, b, c in ((0, 1, 2), (3, 0, 2))])
    P = P @ M[:3, :3].T + M[:3, 3]
    N = N @ inverse3(M[:3, :3])
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    return T.TriangleMesh(positions=P.astype(np.float32), faces=F.astype(np.uint32), normals=N.astype(np.float32),
                          uvs=np.stack([uv[:, 0], 1.0 - uv[:, 1]], 1).astype(np.float32))


def vertex_normals(P: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Mitsuba's normals for a mesh without them: face normals weighted by the face's angle
    at the vertex (Thürmer and Wüthrich), summed and normalised."""
    P = P.astype(np.float64)
    acc = np.zeros_like(P)
    v = P[F]                                   # (M, 3 corners, 3)
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    for i in range(3):
        d0 = v[:, (i + 1) % 3] - v[:, i]
        d1 = v[:, (i + 2) % 3] - v[:, i]
        d0 /= np.maximum(np.linalg.norm(d0, axis=1, keepdims=True), 1e-300)
        d1 /= np.maximum(np.linalg.norm(d1, axis=1, keepdims=True), 1e-300)
        angle = np.arccos(np.clip(np.sum(d0 * d1, axis=1), -1.0, 1.0))
        np.add.at(acc, F[:, i], n * angle[:, None])
    ln = np.linalg.norm(acc, axis=1, keepdims=True)
    return (acc / np.where(ln > 0, ln, 1)).astype(np.float32)


def _obj(path: str) -> T.TriangleMesh:
    """An OBJ mesh as Mitsuba reads it: one vertex per distinct (position, texcoord, normal)
    triple of the faces, polygons fan-triangulated; texcoords kept as (u, v), which is our
    (u, 1 - v) of Mitsuba's flipped (u, 1 - v)."""
    V, VT, VN = [], [], []
    corners: dict[tuple[int, int, int], int] = {}
    F = []

    def index(item: str, n: int) -> int:
        i = int(item)
        return i - 1 if i > 0 else n + i
    with open(path) as f:
        for line in f:
            w = line.split()
            if not w:
                continue
            if w[0] == "v":
                V.append([float(x) for x in w[1:4]])
            elif w[0] == "vt":
                VT.append([float(x) for x in w[1:3]])
            elif w[0] == "vn":
                VN.append([float(x) for x in w[1:4]])
            elif w[0] == "f":
                face = []
                for c in w[1:]:
                    parts = c.split("/") + ["", ""]
                    key = (index(parts[0], len(V)), index(parts[1], len(VT)) if parts[1] else -1,
                           index(parts[2], len(VN)) if parts[2] else -1)
                    face.append(corners.setdefault(key, len(corners)))
                for k in range(1, len(face) - 1):
                    F.append([face[0], face[k], face[k + 1]])
    keys = np.array(list(corners), np.int64).reshape(-1, 3)
    P = np.array(V, np.float64)[keys[:, 0]]
    F = np.array(F, np.int64).reshape(-1, 3)
    uvs = np.array(VT, np.float32)[keys[:, 1]] if VT and (keys[:, 1] >= 0).all() else None
    if VN and (keys[:, 2] >= 0).all():
        N = np.array(VN, np.float64)[keys[:, 2]]
        N /= np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-300)
        normals = N.astype(np.float32)
    else:
        normals = vertex_normals(P, F)
    return T.TriangleMesh(positions=P.astype(np.float32), faces=F.astype(np.uint32), normals=normals, uvs=uvs)


def load_mitsuba(file: str, defaults: Optional[dict[str, str]] = None) -> T.Scene:
    """A Mitsuba 3 XML scene as a tracer.Scene (SceneError on what is not supported)."""
    root = _with_lines(file)
    if root.tag != "scene":
        raise SceneError(file, "line 1", f"the root element must be <scene>, not <{root.tag}>")
    ctx = _Ctx(file, defaults or {})
    try:
        scene = _scene(ctx, root)
    except (ValueError, TypeError, KeyError, IndexError, OverflowError, np.linalg.LinAlgError) as e:
        if isinstance(e, SceneError):
            raise
        # a property of the wrong kind that a plugin reads as a number, say: never a traceback,
        # the plugin being read named by its line
        el = ctx.current
        where = f"line {LINES.get(id(el), '?')}" if el is not None else ""
        what = f"<{el.tag} type=\"{el.get('type')}\">: " if el is not None else ""
        raise SceneError(file, where, f"{what}cannot be read ({type(e).__name__}: {e})") from None
    finally:
        _KEEP.clear()
        LINES.clear()
    try:     # what the scene format refuses (a singular transform, a negative radius...), named here
        validate_scene(scene)
    except SceneError as e:
        raise SceneError(file, f"imported as {e.path}" if e.path else "imported", e.message) from None
    return scene


# The properties Mitsuba 3's scene itself takes (src/render/scene.cpp): settings of its acceleration
# structures and its JIT, which do not change what the image means.  The tracer's BVH is always
# watertight (embree_use_robust_intersections asks Embree for that) and has no kd-tree, so each is
# accepted, type-checked, and has nothing to set here.
_SCENE_PROPERTIES = {"allow_thread_reordering": "boolean", "compact_acceleration_structures": "boolean",
                     "embree_use_robust_intersections": "boolean", "kd_intersection_cost": "float",
                     "kd_traversal_cost": "float", "kd_empty_space_bonus": "float", "kd_stop_prims": "integer",
                     "kd_max_depth": "integer", "kd_min_max_bins": "integer", "kd_clip": "boolean",
                     "kd_retract_bad_splits": "integer", "kd_exact_primitive_threshold": "integer"}
_SCENE_PROPERTY_TAGS = ("boolean", "integer", "float", "string", "rgb", "spectrum", "vector", "point", "transform")


def _scene_property(ctx: _Ctx, el) -> None:
    name = el.get("name")
    want = _SCENE_PROPERTIES.get(name)
    if want is None:
        raise ctx.err(el, f"the scene has no property {name!r} (Mitsuba 3's scene takes "
                          f"{', '.join(sorted(_SCENE_PROPERTIES))})")
    if el.tag != want and not (want == "float" and el.tag == "integer"):
        raise ctx.err(el, f"scene property {name!r} must be a <{want}>, not <{el.tag}>")
    v = ctx.value(el)
    if want == "boolean" and v.lower() not in ("true", "false"):
        raise ctx.err(el, f"scene property {name!r}: {v!r} is not true or false")
    if want != "boolean":
        try:
            x = float(v)
        except ValueError:
            raise ctx.err(el, f"scene property {name!r}: {v!r} is not a number") from None
        if want == "integer" and x != int(x):
            raise ctx.err(el, f"scene property {name!r}: {v!r} is not an integer")


def _scene(ctx: _Ctx, root) -> T.Scene:
    """Two passes, as Mitsuba: the document with its includes, <default>s and <path>s read into
    one list of top-level elements (every id noted), then each built, a <ref> to an element
    defined later building it there (a cycle, a dangling or a duplicate id is an error)."""
    scene = T.Scene(name=os.path.splitext(os.path.basename(ctx.file))[0])
    objects, lights = [], []
    sensor = integrator = None
    queue, top = list(root), []
    depth: dict[int, int] = {}
    while queue:
        el = queue.pop(0)
        if el.tag == "default":
            name = el.get("name")
            if name not in ctx.overrides:
                ctx.defaults[name] = el.get("value")
            continue
        if el.tag == "path":
            ctx.dirs.append(os.path.normpath(os.path.join(ctx.dirs[0], ctx.value(el))))
            continue
        if el.tag == "include":
            inc = ctx.resolve(ctx.value(el, "filename"))
            if not os.path.isfile(inc):
                raise ctx.err(el, f"include {ctx.value(el, 'filename')!r}: file not found")
            level = depth.get(id(el), 0) + 1
            if level > 64:
                raise ctx.err(el, f"include {ctx.value(el, 'filename')!r}: includes nest deeper than 64 (a cycle?)")
            ctx.dirs.append(os.path.dirname(inc))
            inner = _with_lines(inc)
            if inner.tag != "scene":
                raise SceneError(inc, "line 1", f"an included file's root element must be <scene>, not <{inner.tag}>")
            for e in inner:
                depth[id(e)] = level
            queue = list(inner) + queue   # the included scene's elements, in place
            continue
        _index_ids(ctx, el)
        top.append(el)
    for el in top:
        if el.tag in _SCENE_PROPERTY_TAGS:
            _scene_property(ctx, el)
            continue
        if el.tag in ("bsdf", "texture", "spectrum") or (el.tag == "emitter" and el.get("type")
                                                         and ctx.value(el, "type") == "area"):
            if el.tag == "emitter" and el.get("id") is None:
                raise ctx.err(el, "an area emitter at the top level needs an id (a shape uses it through <ref>)")
            continue   # defined by id, used through <ref> (and built there)
        p = _plugin(ctx, el)
        ctx.current = el       # what follows reads this top-level plugin
        if el.tag == "sensor":
            sensor = p
        elif el.tag == "integrator":
            integrator = p
        elif el.tag == "emitter":
            lights += _emitter(ctx, p, scene)
        elif el.tag == "shape":
            objects += _shapes(ctx, p)
        else:
            raise ctx.err(el, f"unsupported element <{el.tag}>")
    if sensor is None:
        raise SceneError(ctx.file, "", "the scene has no <sensor>")
    ctx.current = sensor["_el"]
    _sensor(ctx, sensor, scene)
    _integrator(ctx, integrator, scene)
    for o in objects:
        if isinstance(o.instances, list):      # a shapegroup's objects: their instances' matrices
            o.instances = np.array(o.instances, float).reshape(-1, 16)
    scene.objects, scene.lights = objects, lights
    return scene


def mitsuba_sample_count(kind: str, n: int) -> int:
    """The sample count Mitsuba 3 renders for `sample_count` n (checked against its samplers in
    the tests): stratified rounds up to a square, multijitter to floor(sqrt n) x its ceiling
    quotient, ldsampler to a power of four (at least 4)."""
    n = max(int(n), 1)
    if kind == "stratified":
        r = math.isqrt(n)
        return r * r if r * r == n else (r + 1) ** 2
    if kind == "multijitter":
        w = max(math.isqrt(n), 1)
        return w * -(-n // w)
    if kind == "ldsampler":
        c = 4
        while c < n:
            c *= 4
        return c
    return n


# each Mitsuba rfilter's properties, as our RenderSettings fields (Mitsuba's defaults beside)
RFILTER_PARAMS = {"box": {}, "catmullrom": {}, "tent": {"radius": ("filter_radius", 1.0)},
                  "gaussian": {"stddev": ("filter_stddev", 0.5)},
                  "mitchell": {"B": ("filter_b", 1.0 / 3.0), "C": ("filter_c", 1.0 / 3.0)},
                  "lanczos": {"lobes": ("filter_lobes", 3)}}


def _rfilter(ctx: _Ctx, c) -> dict:
    """An <rfilter> as RenderSettings fields; a property the filter does not read is refused."""
    _only(ctx, c)
    known = RFILTER_PARAMS[c["_type"]]
    for k in c:
        if not k.startswith("_") and k not in known:
            raise ctx.err(c["_el"], f"rfilter {c['_type']!r} has no property {k!r}"
                                    + (f" (it reads {', '.join(known)})" if known else ""))
    out = {"pixel_filter": c["_type"]}
    for k, (field_name, default) in known.items():
        v = c.get(k, default)
        out[field_name] = int(v) if field_name == "filter_lobes" else float(v)
    return out


# Mitsuba 3's hdrfilm properties: what it accepts (and refuses, as Mitsuba does, anything else);
# the formats are the file's, which our writers choose from the output's extension
FILM_PROPERTIES = ("width", "height", "crop_offset_x", "crop_offset_y", "crop_width", "crop_height", "file_format",
                   "pixel_format", "component_format", "sample_border", "compensate")


# what Mitsuba 3's integrators take (the direct integrator's sample counts change its noise, not its
# expectation, which our path tracer at max_depth 2 renders)
INTEGRATOR_PROPERTIES = {"path": ("max_depth", "rr_depth", "hide_emitters"),
                         "ptracer": ("max_depth", "rr_depth", "hide_emitters", "samples_per_pass"),
                         "direct": ("shading_samples", "emitter_samples", "bsdf_samples", "hide_emitters")}


def _known(ctx: _Ctx, p, names: tuple) -> None:
    """Refuse a property the plugin does not take (Mitsuba refuses it too: 'unreferenced property'),
    rather than ignore what may change the image."""
    for k, v in p.items():
        if not k.startswith("_") and not isinstance(v, dict) and k not in names:
            raise ctx.err(p["_el"], f"{p['_tag']} {p['_type']!r} has no property {k!r} (Mitsuba 3 takes "
                                    f"{', '.join(names)})")


def _crop(ctx: _Ctx, film, w: int, h: int):
    """The film's crop window (crop_offset_x/y, crop_width/height) as our render.region, None when
    it is the whole film."""
    if not film:
        return None
    x0, y0 = int(film.get("crop_offset_x", 0)), int(film.get("crop_offset_y", 0))
    cw, ch = int(film.get("crop_width", w - x0)), int(film.get("crop_height", h - y0))
    if not (0 <= x0 and 0 <= y0 and cw >= 1 and ch >= 1 and x0 + cw <= w and y0 + ch <= h):
        raise ctx.err(film["_el"], f"the crop window (offset {x0}, {y0}, size {cw} x {ch}) does not lie in the "
                                   f"{w} x {h} film")
    return None if (x0, y0, cw, ch) == (0, 0, w, h) else (x0, y0, x0 + cw, y0 + ch)


def _sensor(ctx: _Ctx, p, scene: T.Scene) -> None:
    M = p.get("to_world", np.eye(4))
    o = M[:3, 3]
    d = M[:3, 2] / np.linalg.norm(M[:3, 2])
    up = M[:3, 1] / np.linalg.norm(M[:3, 1])
    _only(ctx, p, ("film", "sampler"))
    film = next((c for c in p.get("_children", []) if c["_tag"] == "film"), {})
    samp = next((c for c in p.get("_children", []) if c["_tag"] == "sampler"), {})
    rf = {"pixel_filter": "gaussian", "filter_stddev": 0.5}   # Mitsuba's default: a Gaussian of stddev 0.5 px
    for c in film.get("_children", []) if film else []:
        if c["_tag"] != "rfilter" or c["_type"] not in PLUGINS["rfilter"]:
            raise ctx.err(c["_el"], f"<{c['_tag']} type=\"{c['_type']}\">: the film takes an rfilter of "
                                    f"{', '.join(PLUGINS['rfilter'])}")
        rf = _rfilter(ctx, c)
    if film and film.get("_type") != "hdrfilm":
        raise ctx.err(film["_el"], f"unsupported film {film['_type']!r}")
    kind = samp.get("_type", "independent") if samp else "independent"
    if kind not in MITSUBA_SAMPLERS:
        raise ctx.err(samp["_el"], f"sampler {kind!r}: expected one of {', '.join(MITSUBA_SAMPLERS)}")
    w, h = int(film.get("width", 768)), int(film.get("height", 576))
    if film:
        _known(ctx, film, FILM_PROPERTIES)
        if str(film.get("sample_border", "false")).lower() == "true":
            raise ctx.err(film["_el"], "hdrfilm sample_border = true (samples beyond the film's edge) is not supported yet")
    spp = mitsuba_sample_count(kind, int(samp.get("sample_count", 4)))
    scene.render = T.RenderSettings(width=w, height=h, spp=spp, integrator="path",
                                    sampler=MITSUBA_SAMPLERS[kind], region=_crop(ctx, film, w, h), **rf)
    clips = dict(near_clip=float(p.get("near_clip", 0.01)), far_clip=float(p.get("far_clip", 1e4)))
    if p["_type"] in ("perspective", "thinlens"):
        axis = p.get("fov_axis", "x")
        if "fov" in p:
            fov = float(p["fov"])
            if axis == "diagonal":
                raise ctx.err(p["_el"], "fov_axis diagonal with an explicit fov is not supported yet")
        else:
            # a 50 mm lens on a 36 x 24 mm film sets the fov along the diagonal; express it along fov_axis
            # (a diagonal axis becomes x)
            f = float(str(p.get("focal_length", "50mm")).rstrip("m") or 50)
            diag = 2 * math.atan(math.hypot(36, 24) / 2 / f)
            axis = "x" if axis == "diagonal" else axis
            ax = {"x": w, "y": h, "larger": max(w, h), "smaller": min(w, h)}[axis]
            fov = math.degrees(2 * math.atan(math.tan(diag / 2) * ax / math.hypot(w, h)))
        # thinlens: a disk aperture (Mitsuba's concentric map, as ours) focused on the plane at focus_distance
        # (Mitsuba's default: the far clip); Mitsuba requires the aperture_radius
        lens = {}
        if p["_type"] == "thinlens":
            if "aperture_radius" not in p:
                raise ctx.err(p["_el"], "thinlens needs an aperture_radius (Mitsuba requires it too)")
            lens = dict(aperture_radius=float(p["aperture_radius"]),
                        focus_distance=float(p.get("focus_distance", clips["far_clip"])))
        scene.camera = T.PerspectiveCamera(position=tuple(o), look_at=tuple(o + d), up=tuple(up), fov=fov, fov_axis=axis,
                                           **clips, **lens)
    elif p["_type"] == "orthographic":
        sx = float(np.linalg.norm(M[:3, 0]))
        scene.camera = T.OrthographicCamera(position=tuple(o), look_at=tuple(o + d), up=tuple(up), size=sx, fov_axis="x",
                                            **clips)
    else:
        raise ctx.err(p["_el"], f"unsupported sensor plugin {p['_type']!r}")


def _integrator(ctx: _Ctx, p, scene: T.Scene) -> None:
    while p is not None and p["_type"] == "moment":
        p = next((c for c in p.get("_children", []) if c["_tag"] == "integrator"), None)
    if p is None:
        scene.render.max_depth, scene.render.rr_depth = 1024, 5
        return
    if p["_type"] in INTEGRATOR_PROPERTIES:
        _known(ctx, p, INTEGRATOR_PROPERTIES[p["_type"]])
    scene.render.hide_emitters = bool(p.get("hide_emitters", False))
    if p["_type"] == "direct":
        scene.render.max_depth, scene.render.rr_depth = 2, 1 << 20
    elif p["_type"] in ("path", "ptracer"):
        # ptracer (Mitsuba's particle tracer) estimates the same image: rendered by our path tracer
        md = int(p.get("max_depth", -1))
        scene.render.max_depth = 1024 if md < 0 else md
        scene.render.rr_depth = int(p.get("rr_depth", 5))
    else:
        raise ctx.err(p["_el"], f"unsupported integrator plugin {p['_type']!r}")


def _emitter(ctx: _Ctx, p, scene: T.Scene) -> list:
    typ = p["_type"]
    _only(ctx, p, (), {"projector": ("irradiance",), "spot": ("texture",)}.get(typ, ()))
    if typ == "directional":
        return [T.DirectionalLight(direction=tuple(p.get("direction", (0, 0, 1))), color=tuple(p.get("irradiance", (1,) * 3)),
                                   irradiance=1.0)]
    if typ == "point":
        pos = tuple(p["position"]) if "position" in p else tuple(p.get("to_world", np.eye(4))[:3, 3])
        return [T.PointLight(position=pos, color=tuple(p.get("intensity", (1,) * 3)), intensity=1.0)]
    if typ == "spot":
        M = p.get("to_world", np.eye(4))
        tex = _texture(ctx, p["texture"]) if isinstance(p.get("texture"), dict) else None
        return [T.SpotLight(position=tuple(M[:3, 3]), look_at=tuple(M[:3, 3] + M[:3, 2]), up=tuple(M[:3, 1]), texture=tex,
                            color=tuple(p.get("intensity", (1,) * 3)), intensity=1.0,
                            cutoff_angle=float(p.get("cutoff_angle", 20.0)),
                            beam_width=float(p.get("beam_width", 0.75 * float(p.get("cutoff_angle", 20.0)))))]
    if typ == "constant":
        scene.background = T.ConstantBackground(color=tuple(p.get("radiance", (1,) * 3)))
        return []
    if typ == "projector":
        M = np.array(p.get("to_world", np.eye(4)), float)
        o, fwd, up = M[:3, 3], M[:3, 2], M[:3, 1]
        irr = p.get("irradiance", (1.0,) * 3)
        aspect = 1.0
        if isinstance(irr, dict):
            tex = _texture(ctx, irr)
            if isinstance(tex, T.ImageTexture):
                aspect = tex.pixels.shape[1] / tex.pixels.shape[0]
            irr = tex
        else:
            irr = tuple(irr)
        if "fov" in p:
            fov = float(p["fov"])
        else:
            # Mitsuba's default, as for its cameras: a 50 mm lens on a 36 x 24 mm film sets the fov
            # along the diagonal, expressed along x for the image's aspect (measured: 34.02 deg square)
            diag = 2 * math.atan(math.hypot(36, 24) / 2 / 50)
            fov = math.degrees(2 * math.atan(math.tan(diag / 2) * aspect / math.hypot(aspect, 1.0)))
        return [T.ProjectorLight(position=tuple(o), look_at=tuple(o + fwd), up=tuple(up), fov=fov,
                                 aspect=aspect, irradiance=irr, intensity=float(p.get("scale", 1.0)))]
    if typ == "envmap":
        if "filename" not in p:
            raise ctx.err(p["_el"], "envmap needs a filename")
        path = ctx.resolve(p["filename"])
        from ..imageio import ImageError, read_image
        try:
            pixels = read_image(path, "linear")
        except ImageError as e:
            raise ctx.err(p["_el"], f"envmap {p['filename']!r}: {e}") from None
        M = np.array(p.get("to_world", np.eye(4)), float)
        R = M[:3, :3]
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6):
            raise ctx.err(p["_el"], "envmap to_world must be a rotation")
        Mr = np.eye(4)
        Mr[:3, :3] = R
        scene.background = T.EnvmapBackground(file=path, strength=float(p.get("scale", 1.0)), layout="mitsuba",
                                              to_world=tuple(Mr.ravel()), pixels=pixels)
        return []
    raise ctx.err(p["_el"], f"unsupported emitter plugin {typ!r}")


def _shapes(ctx: _Ctx, p) -> list[T.Object]:
    """A top-level <shape>: one object, none for a shapegroup (it is used by reference), or
    a shapegroup's objects placed by an instance's to_world (meshes shared, not copied)."""
    import dataclasses
    typ = p["_type"]
    if typ == "shapegroup":
        for c in p.get("_children", []):
            if c["_tag"] != "shape" or c["_type"] in ("shapegroup", "instance"):
                raise ctx.err(c["_el"], f"<{c['_tag']} type=\"{c['_type']}\"> cannot be in a shapegroup")
        return []
    if typ != "instance":
        return [_shape(ctx, p)]
    groups = [c for c in p.get("_children", []) if c["_tag"] == "shape" and c["_type"] == "shapegroup"]
    if len(groups) != 1 or len(p.get("_children", [])) != 1:
        raise ctx.err(p["_el"], "an instance needs exactly one <ref> to a shapegroup")
    group = groups[0]
    M = np.asarray(p.get("to_world", np.eye(4)), float)
    A = M[:3, :3]
    if not abs(np.linalg.det(A)) > 0:
        raise ctx.err(p["_el"], "an instance's to_world is singular")
    if "_objects" not in group:
        group["_objects"] = [_shape(ctx, c) for c in group.get("_children", [])]
        # the group's objects, each placed by every instance of the group (Object.instances: each
        # instance's to_world after the object's own); made at the group's first instance, where
        # they stand in the scene's objects, and given the later instances' matrices in turn
        group["_records"] = [dataclasses.replace(o, instances=[]) for o in group["_objects"]]
        out = group["_records"]
    else:
        out = []
    if any(isinstance(o.shape, T.Sphere) for o in group["_objects"]):
        s = float(np.cbrt(abs(np.linalg.det(A))))
        if not np.allclose(A.T @ A, s * s * np.eye(3), atol=1e-9 * max(1.0, s * s)):
            raise ctx.err(p["_el"], "an instance of a sphere needs a similarity to_world (rotation, uniform scale, "
                                    "translation)")
    for o in group["_records"]:
        o.instances.append(M.ravel())
    return out


def _shape(ctx: _Ctx, p) -> T.Object:
    typ = p["_type"]
    _only(ctx, p, ("bsdf", "emitter"))
    M = p.get("to_world", np.eye(4))
    kids = p.get("_children", [])
    bsdfs = [c for c in kids if c["_tag"] == "bsdf"]
    em = [c for c in kids if c["_tag"] == "emitter"]
    # Mitsuba's default BSDF: diffuse 0.5, black on an emitter (measured on Mitsuba 3.9)
    material = (_bsdf(ctx, bsdfs[0]) if bsdfs
                else T.DiffuseMaterial(reflectance=(0.0 if em else 0.5,) * 3, two_sided=False))
    emitter = None
    if em:
        if em[0]["_type"] != "area":
            raise ctx.err(em[0]["_el"], "only area emitters can be attached to shapes")
        _only(ctx, em[0], (), ("radiance",))
        rad = em[0].get("radiance", (1,) * 3)
        if isinstance(rad, dict):
            emitter = T.AreaEmitter(radiance=(1.0, 1.0, 1.0), texture=_texture(ctx, rad))
        else:
            emitter = T.AreaEmitter(radiance=tuple(rad))
    if typ in ("obj", "ply", "serialized"):
        if "filename" not in p:
            raise ctx.err(p["_el"], f"{typ} needs a filename")
        path = ctx.resolve(p["filename"])
        file_face_normals = False
        try:
            if typ == "obj":
                mesh = _obj(path)
            elif typ == "ply":
                mesh = read_ply(path)
            else:
                from .serialized import read_serialized
                mesh, file_face_normals = read_serialized(path, int(p.get("shape_index", 0)))
        except (OSError, PlyError, ValueError) as e:
            raise ctx.err(p["_el"], f"{p['filename']}: {e}") from None
        if typ != "obj" and mesh.uvs is not None:
            # Mitsuba reads PLY and serialized (u, v) as they are (its OBJ reader flips v); ours is (u, 1 - v)
            mesh.uvs = np.stack([mesh.uvs[:, 0], 1.0 - mesh.uvs[:, 1]], axis=1).astype(np.float32)
        smooth = not (p.get("face_normals", False) or file_face_normals)
        if smooth and mesh.normals is None and len(mesh.faces):
            # Mitsuba computes vertex normals for a mesh that has none
            mesh.normals = vertex_normals(mesh.positions, mesh.faces.astype(np.int64))
        return T.Object(shape=T.Mesh(data=mesh, smooth=smooth), material=material, emitter=emitter,
                        transform=tuple(M.ravel()))
    if typ == "sphere":
        c = np.array(p.get("center", (0, 0, 0)), float)
        r = float(p.get("radius", 1.0))
        wc = (M @ np.array([*c, 1.0]))[:3]
        s = float(np.cbrt(abs(np.linalg.det(M[:3, :3]))))
        return T.Object(shape=T.Sphere(center=tuple(wc), radius=r * s), material=material, emitter=emitter)
    if p.get("flip_normals", False) and typ in ("rectangle", "disk", "cylinder", "cube", "sphere", "obj", "ply"):
        raise ctx.err(p["_el"], f"{typ}: flip_normals is not supported yet")
    if typ == "disk":
        A = M[:3, :3]
        g = A.T @ A
        if abs(g[0, 1]) > 1e-6 * max(g[0, 0], g[1, 1]) or abs(g[0, 2]) > 1e-6 * g[0, 0] or abs(g[1, 2]) > 1e-6 * g[1, 1]:
            raise ctx.err(p["_el"], "disk: a to_world with shear (Mitsuba refuses it)")
        return T.Object(shape=T.Disk(radius=1.0), material=material, emitter=emitter, transform=tuple(M.ravel()))
    if typ == "cylinder":
        # Mitsuba: to_world . translate(p0) . frame(p1 - p0) . scale(radius, radius, |p1 - p0|), of which it
        # keeps the rotation, the translation and the scales along the local axes
        p0 = np.array(p.get("p0", (0.0, 0.0, 0.0)), float)
        p1 = np.array(p.get("p1", (0.0, 0.0, 1.0)), float)
        r = float(p.get("radius", 1.0))
        d = p1 - p0
        length = float(np.linalg.norm(d))
        if not (length > 0.0 and r > 0.0):
            raise ctx.err(p["_el"], "cylinder: p0 and p1 must differ and the radius be positive")
        F = np.eye(4)
        F[:3, :3] = np.column_stack(_coordinate_system(d / length))
        F[:3, 3] = p0
        W = M @ F @ np.diag([r, r, length, 1.0])
        g = W[:3, :3].T @ W[:3, :3]
        off = g - np.diag(np.diag(g))
        if np.abs(off).max() > 1e-6 * g.max() or abs(g[0, 0] - g[1, 1]) > 1e-6 * g.max():
            raise ctx.err(p["_el"], "cylinder: a to_world with shear or unequal x and y scales (Mitsuba drops "
                                    "them with a warning)")
        return T.Object(shape=T.Cylinder(radius=1.0, height=1.0), material=material, emitter=emitter,
                        transform=tuple(W.ravel()))
    if typ == "cube":
        return T.Object(shape=T.Mesh(data=_cube(M), smooth=True), material=material, emitter=emitter)
    if typ == "rectangle":
        # Mitsuba's uv = ((x + 1) / 2, (y + 1) / 2), stored as ours (u, 1 - v)
        quad = T.TriangleMesh(positions=np.array([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], np.float32),
                              faces=np.array([(0, 1, 2), (0, 2, 3)], np.uint32),
                              uvs=np.array([(0, 1), (1, 1), (1, 0), (0, 0)], np.float32))
        return T.Object(shape=T.Mesh(data=quad, smooth=False), material=material, emitter=emitter,
                        transform=tuple(M.ravel()))
    raise ctx.err(p["_el"], f"unsupported shape plugin {typ!r}")
