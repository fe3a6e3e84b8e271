"""Evaluated depsgraph -> tracer.Scene (the glTF-Blender-IO layering: this module is the only
one that reads Blender data; the result is plain scene-format objects).

What is converted, and how (Blender units are metres, Z up, like the scene format):
  metaballs    a family's balls and ellipsoids as an implicit surface, sphere traced (each ball the
               exact surface Blender shows for it alone; the family a smooth union), else its mesh
  SDF empties  an Empty with the custom property tracer_sdf (sphere, box, torus) as that exact
               implicit primitive of its display size, material from tracer_material
  analytic shapes  a mesh with the custom property tracer_shape = sphere (its bounding sphere:
               the box's centre, half its extent, under a uniform scale) or plane (the infinite
               plane through its origin, normal its local Z) as that exact shape
  height fields  a mesh with the custom property tracer_heightfield whose evaluated vertices form
               a regular x-y grid (a Grid with a Displace modifier, a sculpted grid) as a height
               field of those heights, ray marched (bilinear between the vertices, where the mesh
               is piecewise flat); an Empty with tracer_heightfield = an image's name as a height
               field of that image's grey values, size 2 x its display size, tracer_height metres
               per unit (default 1)
  meshes       every mesh instance of the evaluated depsgraph (modifiers applied); instances of
               one mesh (collection or geometry-nodes instances) share one exported mesh;
               smooth shading when the mesh's faces are smooth
  cameras      perspective: fov from the focal length and sensor, sensor fit AUTO/HORIZONTAL/
               VERTICAL as fov_axis larger/x/y; depth of field: aperture radius = focal length /
               (2 f-stop), focus distance or focus object; orthographic: ortho_scale / 2 along the
               fitted axis; lens shift (a fraction of the fitted dimension in both); panoramic:
               every Cycles panorama type (equirectangular, equiangular cube-map face, mirror ball,
               fisheye equidistant, equisolid and lens polynomial, central cylindrical) with its
               settings, as Cycles projects it; Clip Start and Clip End as every camera's near and far clip.
  lights       point: intensity = power / (4 pi) W/sr (mitsuba-blender's convention); with a
               radius, a sphere emitter of radiance power / (4 pi^2 r^2), with Soft Falloff a facing
               disk of that radiance (Cycles' disk turned to each shading point); sun: irradiance =
               strength along the light's -Z, its Angle as the disk's diameter
               (soft shadows);
               spot: cutoff = spot_size / 2, Cycles' smoothstep edge of Spot Blend (beam width
               cutoff (1 - blend) kept for Mitsuba-style use); with a radius, the point light's
               sphere or facing disk with that cone on its emission; area (square,
               rectangle): a one-sided emitting quad of radiance power / (pi area); area (disk,
               ellipse): a one-sided emitting disk (an ellipse: the disk scaled), the same radiance;
               hidden from camera rays as the light is (Ray Visibility > Camera, off by default),
               as is any mesh whose Camera visibility is off; transparent, as Cycles' lights are (rays
               pass through after collecting the emission; no shadow)
  materials    the Tracer: Classic (Phong) panel, when enabled -> the lecture's Phong material;
               Principled BSDF -> Blender's Principled model as Cycles renders it (base colour,
               metallic, roughness, IOR, specular IOR level and tint, transmission, coat weight,
               roughness, IOR and tint, each a value or an Image
               Texture node: its pixels in scene linear (a byte image's colour space converted
               through Blender's OpenColorIO configuration, a float image's by Blender), on
               the active UV map; Closest interpolation -> nearest, Linear -> bilinear;
               Repeat/Extend/Mirror), Alpha -> a mask (a value or an image's Alpha output),
               emission strength > 0 -> an area emitter; Diffuse BSDF; Emission; Mix Shader ->
               a blend of its two inputs; a tangent-space Normal Map of an image on the
               Principled Normal -> a normal-map material.  Anything else falls back to a grey
               diffuse, with a warning.
  world        the Background node's colour times strength (or world.color) as a constant
               background; an Environment Texture (equirectangular) linked to its colour,
               directly or through a Mapping node's Z rotation, as an importance-sampled
               envmap in Blender's layout
Every fallback is added to ExportContext.warnings; nothing is dropped silently.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from tracer.scene import types as T
from tracer.scene.affine import affine_inverse, inverse3

from .node_program import GENERATED


@dataclass
class ExportContext:
    warnings: list[str] = field(default_factory=list)
    meshes: dict = field(default_factory=dict)        # mesh key -> TriangleMesh (shared by instances)
    materials: dict = field(default_factory=dict)     # material name -> (material, emission or None)
    images: dict = field(default_factory=dict)        # image name -> linear RGB pixels (top row first)
    used: set = field(default_factory=set)            # the mesh keys an export looked up (viewport.py)
    metaballs_as_sdf: bool = True                     # metaballs as implicit surfaces (else Blender's mesh)

    def warn(self, msg: str) -> None:
        if msg not in self.warnings:
            self.warnings.append(msg)


def _matrix(m) -> np.ndarray:
    return np.array([list(row) for row in m], dtype=np.float64)


def prop(obj, name, default=None):
    """An object's custom property, read from the original datablock: a property set from Python
    does not tag the depsgraph, so the evaluated copy may not have it yet."""
    orig = getattr(obj, "original", None) or obj
    return orig.get(name, default)


def _translation(v) -> np.ndarray:
    M = np.eye(4)
    M[:3, 3] = v
    return M


def forget_meshes(ctx: ExportContext, names=(), pointers=(), keep=None) -> int:
    """Drop from ctx's cache the meshes exported from the objects named `names` or from the mesh
    datablocks at `pointers` (and, when `keep` is given, every mesh whose key is not in it), with
    what was made from them (their material slots, per-slot parts and shapes), and the materials'
    mesh needs (keyed by material objects that a new export makes anew); returns how many meshes
    went.  The viewport's incremental export (viewport.py) calls it with what the depsgraph says
    changed, and after each export with the meshes that export used."""
    names, pointers = set(names), set(pointers)
    gone = set()
    for key in list(ctx.meshes):
        if key[0] not in ("data", "object"):
            continue
        if (key[0] == "data" and key[1] in pointers) or (key[0] == "object" and key[1] in names) or \
                (keep is not None and key not in keep):
            tm = ctx.meshes.pop(key)
            if tm is not None:
                gone.add(id(tm))
    n = len(gone)
    for key in list(ctx.meshes):
        if key[0] in ("slots", "parts") and key[1] in gone:
            value = ctx.meshes.pop(key)
            if key[0] == "parts":
                gone.update(id(part) for _, part in value)
    for key in list(ctx.meshes):
        if (key[0] == "shape" and key[1] in gone) or key[0] == "needs":
            del ctx.meshes[key]
    return n


def export_mesh(ctx: ExportContext, obj_eval, uvs: bool = False, tangents: bool = False,
                colors: tuple = ()) -> T.TriangleMesh | None:
    """The evaluated object's triangles.  uvs: with texture coordinates (one vertex per face
    corner); tangents: with Blender's MikkTSpace tangents and bitangent signs of the active UV
    map (the vertex_tangent attribute; for tangent-space normal maps, as Cycles shades them);
    colors: the colour attributes (Blender's names; "" the active render one) the materials read,
    each as the mesh attribute vertex_<name> (one vertex per face corner), black with a warning
    where the mesh lacks it."""
    # one exported mesh per evaluated mesh datablock: objects without modifiers that use the same
    # mesh (linked duplicates, collection instances) share it, as do the instances of one geometry
    # that a Geometry Nodes modifier makes (their evaluated object is the modified one, each
    # instance's data its own geometry: keyed by the object, every instance took the first's mesh,
    # and an object whose modifier outputs only instances rendered nothing)
    orig = obj_eval.original
    tangents = tangents and uvs
    colors = tuple(sorted(set(colors)))
    if obj_eval.type == "MESH" and obj_eval.data is not None:
        key = ("data", obj_eval.data.as_pointer(), uvs, tangents, colors)
    else:
        key = ("object", orig.name_full, uvs, tangents, colors)
    ctx.used.add(key)
    if key in ctx.meshes:
        return ctx.meshes[key]
    mesh = obj_eval.to_mesh()
    try:
        mesh.calc_loop_triangles()
        nv, nt = len(mesh.vertices), len(mesh.loop_triangles)
        if nt == 0:
            ctx.meshes[key] = None
            return None
        pos = np.empty(nv * 3, np.float32)
        mesh.vertices.foreach_get("co", pos)
        tri = np.empty(nt * 3, np.int32)
        mesh.loop_triangles.foreach_get("vertices", tri)
        slot = np.empty(nt, np.int32)
        mesh.loop_triangles.foreach_get("material_index", slot)
        smooth = np.empty(len(mesh.polygons), bool)
        mesh.polygons.foreach_get("use_smooth", smooth)
        normals = None
        if len(smooth) and smooth.all():
            normals = np.empty(nv * 3, np.float32)
            mesh.vertex_normals.foreach_get("vector", normals)
            normals = normals.reshape(-1, 3)
        uv_layer = mesh.uv_layers.active
        if (uv_layer is not None and uvs) or colors:
            # texture coordinates are per face corner: one vertex per triangle corner (no welding;
            # only for objects whose material samples a texture)
            loops = np.empty(nt * 3, np.int32)
            mesh.loop_triangles.foreach_get("loops", loops)
            uv = None
            if uv_layer is not None and uvs:
                uv = np.empty(len(mesh.loops) * 2, np.float32)
                uv_layer.data.foreach_get("uv", uv)
                uv = uv.reshape(-1, 2)[loops]
            corner_n = None
            if normals is not None:
                corner_n = np.empty(len(mesh.loops) * 3, np.float32)
                mesh.corner_normals.foreach_get("vector", corner_n)
                corner_n = corner_n.reshape(-1, 3)[loops]
            tm = T.TriangleMesh(positions=pos.reshape(-1, 3)[tri], faces=np.arange(nt * 3, dtype=np.uint32).reshape(-1, 3),
                                normals=corner_n, uvs=uv)
            for name in colors:
                if name == GENERATED:
                    tm.attributes["vertex_generated"] = _generated(orig, pos.reshape(-1, 3)[tri])
                    continue
                tm.attributes["vertex_" + (name or "color")] = _color_attribute(ctx, orig, mesh, name, tri, loops)
            if tangents and uv is not None:
                try:
                    mesh.calc_tangents(uvmap=uv_layer.name)
                except RuntimeError as e:     # n-gons: MikkTSpace takes triangles and quads only
                    ctx.warn(f"object {orig.name!r}: no tangents ({e}); its normal map uses dp/du per triangle")
                else:
                    tan = np.empty(len(mesh.loops) * 3, np.float32)
                    mesh.loops.foreach_get("tangent", tan)
                    sign = np.empty(len(mesh.loops), np.float32)
                    mesh.loops.foreach_get("bitangent_sign", sign)
                    tm.attributes["vertex_tangent"] = np.ascontiguousarray(
                        np.concatenate([tan.reshape(-1, 3), sign[:, None]], axis=1)[loops])
        else:
            tm = T.TriangleMesh(positions=pos.reshape(-1, 3), faces=tri.reshape(-1, 3).astype(np.uint32),
                                normals=normals)
    finally:
        obj_eval.to_mesh_clear()
    ctx.meshes[key] = tm
    if slot.any():
        ctx.meshes[("slots", id(tm))] = slot     # the material slot of each triangle (material_parts)
    return tm


def _generated(orig, corners: np.ndarray) -> np.ndarray:
    """Cycles' Generated coordinates at the corners' positions: (p - loc) / (2 size) + 1/2 of the
    original data's texture space (its automatic one: the bounding box), per axis; 1/2 on an axis
    of size 0."""
    data = getattr(orig, "data", None)
    loc = np.asarray(getattr(data, "texspace_location", (0.0, 0.0, 0.0)), float)
    size = np.asarray(getattr(data, "texspace_size", (1.0, 1.0, 1.0)), float)
    half = np.where(size != 0, 0.5 / np.where(size != 0, size, 1.0), 0.0)
    return np.ascontiguousarray((corners - loc) * half + 0.5, np.float32)


def _color_attribute(ctx: ExportContext, orig, mesh, name: str, tri, loops) -> np.ndarray:
    """A colour attribute's linear RGB at each triangle corner (point or corner domain), as Blender
    gives it; "" names the render colour attribute.  Black with a warning where there is none."""
    attrs = mesh.color_attributes
    a = attrs.get(name) if name else (attrs[attrs.render_color_index] if 0 <= attrs.render_color_index < len(attrs)
                                     else None)
    if a is None or a.domain not in ("POINT", "CORNER"):
        ctx.warn(f"object {orig.name!r}: no colour attribute {name or '(render)'!r} on points or corners; it reads "
                 "black")
        return np.zeros((len(tri), 3), np.float32)
    c = np.empty(len(a.data) * 4, np.float32)
    a.data.foreach_get("color", c)
    c = c.reshape(-1, 4)[:, :3]
    return np.ascontiguousarray(c[tri] if a.domain == "POINT" else c[loops])


def _blender_attribute(t: T.AttributeTexture) -> str:
    """The Blender colour attribute an attribute texture reads ("" the render one; _texture_of)."""
    return getattr(t, "_blender_name", t.name[len("vertex_"):])


def _colors_read(m) -> set:
    """The colour attributes (by Blender name, "" the render one) a material reads."""
    import dataclasses
    out = set()
    if isinstance(m, T.NodeTexture):
        for n in m.ops:
            if isinstance(n.texture, T.AttributeTexture):
                out.add(_blender_attribute(n.texture))
        return out
    if dataclasses.is_dataclass(m):
        for f in dataclasses.fields(m):
            v = getattr(m, f.name, None)
            if isinstance(v, T.AttributeTexture) and v.name.startswith("vertex_"):
                out.add(_blender_attribute(v))
            elif dataclasses.is_dataclass(v):
                out |= _colors_read(v)
    return out


def material_parts(ctx: ExportContext, tm: T.TriangleMesh, n_slots: int) -> list:
    """[(slot, mesh)]: a mesh whose faces use several material slots as one mesh per slot used,
    each its share of the faces over the same vertex arrays (made once per mesh: instances share
    them); a face's slot past the last is the last one's, as Blender renders it.  A mesh of one
    slot is itself."""
    index = ctx.meshes.get(("slots", id(tm)))
    if index is None or n_slots <= 1:
        return [(0, tm)]
    index = np.minimum(index, n_slots - 1)
    used = np.unique(index)
    if len(used) == 1:
        return [(int(used[0]), tm)]
    key = ("parts", id(tm), n_slots)
    if key not in ctx.meshes:
        faces = np.asarray(tm.faces).reshape(-1, 3)
        ctx.meshes[key] = [(int(k), T.TriangleMesh(
            positions=tm.positions, faces=np.ascontiguousarray(faces[index == k]), normals=tm.normals, uvs=tm.uvs,
            attributes={n: (a[index == k] if n.startswith("face_") else a) for n, a in tm.attributes.items()}))
            for k in used]
    return ctx.meshes[key]


def _socket(node, name, default):
    s = node.inputs.get(name)
    if s is None:
        return default
    if s.is_linked:
        return None
    v = s.default_value
    try:
        return tuple(v)
    except TypeError:
        return float(v)


SCENE_LINEAR = ("Linear Rec.709", "Linear")       # Blender's scene-linear space (and its old name)


def _is_data(img) -> bool:
    return bool(getattr(img.colorspace_settings, "is_data", False)) or img.colorspace_settings.name in ("Non-Color", "Raw")


def image_pixels(ctx: ExportContext, img, raw: bool = False) -> np.ndarray:
    """An image datablock's pixels as linear Rec.709 (Blender's scene linear) RGB, top row first:
    Blender's pixels run from the bottom row; a float image's are scene linear already (Blender
    converts them on load), a byte image's are in its colour space, converted here (sRGB by its
    curve, any other space of Blender's configuration through OpenColorIO) unless it is data
    (Non-Color) or raw is asked (normal maps, height fields)."""
    key = ("raw", img.name_full) if raw else img.name_full
    if key in ctx.images:
        return ctx.images[key]
    if _tiled(img):
        return _udim_atlas(ctx, img, raw)[0]
    w, h = img.size
    if w == 0 or h == 0:
        raise ValueError(f"image {img.name!r}: no pixels (file {img.filepath!r} missing?)")
    px = np.empty(w * h * img.channels, np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(h, w, img.channels)[::-1]
    rgb = px[..., :3] if img.channels >= 3 else np.repeat(px[..., :1], 3, axis=2)
    if not raw and not img.is_float:
        rgb = _decoded(ctx, img, rgb, byte=True)
    out = np.ascontiguousarray(rgb, np.float32)
    ctx.images[key] = out
    return out


def _decoded(ctx: ExportContext, img, rgb: np.ndarray, byte: bool) -> np.ndarray:
    """Pixels in the image's colour space as scene linear: none to do for data and scene-linear
    images, sRGB bytes by the sRGB curve, anything else through Blender's OpenColorIO configuration."""
    space = img.colorspace_settings.name
    if _is_data(img) or space in SCENE_LINEAR:
        return rgb
    if space == "sRGB" and byte:
        from tracer.imageio import srgb_decode
        return srgb_decode(rgb)
    return _to_scene_linear(ctx, img, rgb, space)


def _to_scene_linear(ctx: ExportContext, img, rgb: np.ndarray, space: str) -> np.ndarray:
    """Byte pixels in colour space `space` to scene linear through Blender's OpenColorIO configuration."""
    import OpenImageIO as oiio
    cfg = blender_ocio_config()
    if cfg is None:
        ctx.warn(f"image {img.name!r}: colour space {space!r} is read as linear (no OpenColorIO configuration found)")
        return rgb
    h, w = rgb.shape[:2]
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, 3, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(), np.ascontiguousarray(rgb, np.float32))
    out = oiio.ImageBufAlgo.colorconvert(buf, space, "scene_linear", colorconfig=cfg)
    if out.has_error:
        ctx.warn(f"image {img.name!r}: colour space {space!r} is read as linear ({out.geterror()})")
        return rgb
    return out.get_pixels(oiio.FLOAT)


def file_colorspace(img, raw: bool = False) -> Optional[str]:
    """How the image's file decodes to the pixels image_pixels gives, for a saved scene that keeps
    the file and lets the CLI read it: "srgb" for a byte image Blender reads as sRGB, "linear" for
    data, raw use and scene-linear images; None where the CLI cannot decode the file so (another
    colour space, or a float file Blender converted on load): the scene then carries the pixels."""
    if raw or _is_data(img):
        return "linear"
    space = img.colorspace_settings.name
    if space in SCENE_LINEAR:
        return "linear"
    return "srgb" if space == "sRGB" and not img.is_float else None


def image_file(img, raw: bool = False) -> tuple[str, str]:
    """(file, colorspace) of an ImageTexture for the image: its file when file_colorspace can decode
    it, else no file (a saved scene writes the converted pixels)."""
    cs = None if _tiled(img) else file_colorspace(img, raw)   # a UDIM atlas is not its files: the scene carries it
    return (img.filepath or img.name, cs) if cs is not None else ("", "linear")


def _tiled(img) -> bool:
    return getattr(img, "source", "FILE") == "TILED"


UDIM_MISSING = (1.0, 0.0, 1.0)     # a tile the image lacks (a hole in the grid): Cycles' missing-texture magenta


def _udim_atlas(ctx: ExportContext, img, raw: bool):
    """A UDIM image (Image source Tiled) as one image: its tiles side by side, tile 1001 + u + 10 v at
    column u and row v from the bottom of a grid as wide and as high as the tiles it has, each tile
    read from its file (the path's <UDIM> or <UVTILE> token replaced) and decoded as image_pixels
    decodes the image; a lookup at uv then reads the atlas at (u / columns, v / rows)
    (udim_uv).  Returns (rgb, alpha as grey RGB, (columns, rows)), cached per image."""
    key = ("udim", raw, img.name_full)
    if key in ctx.images:
        return ctx.images[key]
    import bpy
    import OpenImageIO as oiio
    place = {t.number: ((t.number - 1001) % 10, (t.number - 1001) // 10) for t in img.tiles}   # tile: (u, v)
    cols = max(u for u, _ in place.values()) + 1
    rows = max(v for _, v in place.values()) + 1
    path = bpy.path.abspath(img.filepath_raw or img.filepath)
    size = None
    planes = {}
    for n, (u, v) in sorted(place.items()):
        f = path.replace("<UDIM>", str(n)).replace("<UVTILE>", f"u{u + 1}_v{v + 1}")
        inp = oiio.ImageInput.open(f)
        if inp is None:
            ctx.warn(f"image {img.name!r}: UDIM tile {n} ({f}) cannot be read ({oiio.geterror()}); it shows magenta, as in Cycles")
            continue
        spec = inp.spec()
        px = inp.read_image(oiio.FLOAT)
        inp.close()
        px = np.asarray(px, np.float32).reshape(spec.height, spec.width, spec.nchannels)
        if size is None:
            size = (spec.height, spec.width)
        elif (spec.height, spec.width) != size:
            buf = oiio.ImageBuf(oiio.ImageSpec(spec.width, spec.height, spec.nchannels, oiio.FLOAT))
            buf.set_pixels(oiio.ROI(), np.ascontiguousarray(px))
            px = np.asarray(oiio.ImageBufAlgo.resize(buf, roi=oiio.ROI(0, size[1], 0, size[0], 0, 1, 0, spec.nchannels))
                            .get_pixels(oiio.FLOAT), np.float32)
            ctx.warn(f"image {img.name!r}: UDIM tile {n} is {spec.width}x{spec.height}, resized to tile 1001's size")
        rgb = px[..., :3] if px.shape[2] >= 3 else np.repeat(px[..., :1], 3, axis=2)
        alpha = px[..., 3] if px.shape[2] == 4 else np.ones(px.shape[:2], np.float32)
        if not raw:   # a tile's file as read, float ones too (Blender converts those on load)
            rgb = _decoded(ctx, img, rgb, byte=spec.format.basetype in (oiio.UINT8, oiio.UINT16))
        planes[(u, v)] = (rgb, alpha)
    if size is None:
        raise ValueError(f"image {img.name!r}: none of its UDIM tiles can be read")
    h, w = size
    atlas = np.empty((rows * h, cols * w, 3), np.float32)
    atlas[:] = UDIM_MISSING
    alpha = np.ones((rows * h, cols * w), np.float32)
    for (u, v), (rgb, a) in planes.items():
        y = (rows - 1 - v) * h            # rows from the top; tile row v counts from the bottom
        atlas[y:y + h, u * w:(u + 1) * w] = rgb
        alpha[y:y + h, u * w:(u + 1) * w] = a
    out = (np.ascontiguousarray(atlas), np.ascontiguousarray(np.repeat(alpha[..., None], 3, axis=2)), (cols, rows))
    ctx.images[key] = out
    return out


def udim_uv(ctx: ExportContext, mat, img, uvt):
    """The texture's uv map (scale, offset, rotation) composed with a UDIM atlas's (u / columns,
    v / rows); unchanged for an image of one tile.  A rotated map on an atlas of unequal columns
    and rows does not compose into the format's map: its rotation is dropped, with a warning."""
    if not _tiled(img):
        return uvt
    cols, rows = _udim_atlas(ctx, img, False)[2]
    (s0, s1), (o0, o1), rot = uvt
    if rot and cols != rows:
        ctx.warn(f"material {mat.name!r}: the rotation of UDIM image {img.name!r}'s mapping is dropped")
        rot = 0.0
    return (s0 / cols, s1 / rows), (o0 / cols, o1 / rows), rot


def image_alpha(ctx: ExportContext, img) -> np.ndarray:
    """An image's alpha channel as grey RGB, top row first (1 where it has none)."""
    key = ("alpha", img.name_full)
    if key not in ctx.images and _tiled(img):
        return _udim_atlas(ctx, img, False)[1]
    if key not in ctx.images:
        w, h = img.size
        px = np.empty(w * h * img.channels, np.float32)
        img.pixels.foreach_get(px)
        px = px.reshape(h, w, img.channels)[::-1]
        a = px[..., 3] if img.channels == 4 else np.ones((h, w), np.float32)
        ctx.images[key] = np.ascontiguousarray(np.repeat(a[..., None], 3, axis=2), np.float32)
    return ctx.images[key]


def _image_lookup(ctx: ExportContext, mat, node) -> tuple[str, str]:
    """An Image Texture node's (wrap, filter): Repeat/Extend/Mirror as repeat/clamp/mirror (another
    extension reported and exported as repeat), Closest as nearest, the rest bilinear."""
    wrap = {"REPEAT": "repeat", "EXTEND": "clamp", "MIRROR": "mirror"}.get(node.extension)
    if wrap is None:
        ctx.warn(f"material {mat.name!r}: extension {node.extension} is exported as repeat")
        wrap = "repeat"
    return wrap, "nearest" if node.interpolation == "Closest" else "bilinear"


def _uv_transform(ctx: ExportContext, mat, vec, default_uv: bool):
    """A texture node's Vector input as (scale, offset, rotation) of the active UV map, uv' =
    R(rotation) (uv scale) + offset: unlinked (when the node's default coordinates are the UV map's:
    default_uv), a UV Map node or a Texture Coordinate node's UV output, optionally through one
    Mapping node (Point, Texture or Vector type, rotated about Z at most; a rotation about X or Y
    leaves the uv plane and is not converted).  None, with a warning, for anything else."""
    if not vec.is_linked:
        return ((1.0, 1.0), (0.0, 0.0), 0.0) if default_uv else None
    link = vec.links[0]
    node = link.from_node
    if node.type == "UVMAP" or (node.type == "TEX_COORD" and link.from_socket.name == "UV"):
        return (1.0, 1.0), (0.0, 0.0), 0.0
    if node.type == "MAPPING":
        inner = _uv_transform(ctx, mat, node.inputs["Vector"], default_uv)
        if inner is None:
            return None
        ins = {k: node.inputs.get(k) for k in ("Location", "Rotation", "Scale")}
        if any(s is not None and s.is_linked for s in ins.values()):
            ctx.warn(f"material {mat.name!r}: a Mapping node with linked inputs is not converted")
            return None
        loc = tuple(ins["Location"].default_value) if ins["Location"] is not None else (0, 0, 0)
        rot = tuple(ins["Rotation"].default_value) if ins["Rotation"] is not None else (0, 0, 0)
        scl = tuple(ins["Scale"].default_value) if ins["Scale"] is not None else (1, 1, 1)
        if abs(rot[0]) > 1e-9 or abs(rot[1]) > 1e-9:
            ctx.warn(f"material {mat.name!r}: a Mapping node's rotation about X or Y is not converted (it leaves "
                     "the uv plane); exported without it")
        (s0, s1), (o0, o1), r0 = inner
        kind = node.vector_type
        if r0 and (rot[2] or kind == "TEXTURE" or abs(scl[0] - scl[1]) > 1e-9):
            ctx.warn(f"material {mat.name!r}: Mapping nodes whose rotation and scale do not commute are not "
                     "converted")
            return None
        a = float(rot[2])
        c, s = math.cos(a), math.sin(a)
        rz = lambda x, y: (c * x - s * y, s * x + c * y)
        if kind in ("POINT", "VECTOR"):   # p' = R (S p) + L (Vector: no L), after the inner map q = s uv + o
            off = rz(scl[0] * o0, scl[1] * o1)
            if kind == "POINT":
                off = (off[0] + loc[0], off[1] + loc[1])
            return (s0 * scl[0], s1 * scl[1]), off, r0 + math.degrees(a)
        if kind == "TEXTURE":             # the inverse: p' = S^-1 R^-1 (p - L)
            if abs(scl[0]) < 1e-12 or abs(scl[1]) < 1e-12:
                ctx.warn(f"material {mat.name!r}: a Texture Mapping of scale 0 is not converted")
                return None
            if a and abs(scl[0] - scl[1]) > 1e-9:
                ctx.warn(f"material {mat.name!r}: a rotated Texture Mapping of unequal scales is not converted")
                return None
            # S^-1 R(-a) (s uv + o - L) = R(-a) (S^-1 s uv) + S^-1 R(-a) (o - L)   (S a multiple of I when rotated)
            cu, cv = c * (o0 - loc[0]) + s * (o1 - loc[1]), -s * (o0 - loc[0]) + c * (o1 - loc[1])
            return (s0 / scl[0], s1 / scl[1]), (cu / scl[0], cv / scl[1]), -math.degrees(a)
        ctx.warn(f"material {mat.name!r}: a {kind} Mapping node is not converted")
        return None
    ctx.warn(f"material {mat.name!r}: texture coordinates from a {node.type} node ({link.from_socket.name}) are not "
             "converted")
    return None


def _uv_transform_quietly(ctx: ExportContext, mat, vec, default_uv: bool):
    """_uv_transform without its warnings when it fails (the caller then compiles a node program)."""
    n = len(ctx.warnings)
    uvt = _uv_transform(ctx, mat, vec, default_uv)
    if uvt is None:
        del ctx.warnings[n:]
    return uvt


def _texture_of(ctx: ExportContext, mat, socket):
    """The texture linked to a socket (an Image Texture node, its Alpha output giving the alpha
    channel; a Checker Texture on UV coordinates; a colour attribute), its coordinates the UV
    map's through a Mapping node where there is one, or None with a warning."""
    node = socket.links[0].from_node
    if node.type == "TEX_CHECKER":
        uvt = _uv_transform_quietly(ctx, mat, node.inputs["Vector"], default_uv=False)
        if uvt is None or any(node.inputs[k].is_linked for k in ("Color1", "Color2", "Scale")):
            return _node_chain(ctx, mat, socket)   # on other coordinates or with linked inputs: a node program
        k = float(node.inputs["Scale"].default_value)
        (s0, s1), (o0, o1), rot = uvt
        # Cycles' checker of p = uv' k: Color1 where floor(p.x) and floor(p.y) differ in parity,
        # which is the scene format's color1 (floor(u) + floor(v) odd); Color2 elsewhere
        out = socket.links[0].from_socket.name
        c1 = tuple(float(c) for c in node.inputs["Color1"].default_value[:3])
        c2 = tuple(float(c) for c in node.inputs["Color2"].default_value[:3])
        if out == "Fac":
            c1, c2 = (1.0, 1.0, 1.0), (0.0, 0.0, 0.0)
        return T.CheckerTexture(color0=c2, color1=c1, scale=(s0 * k, s1 * k), offset=(o0 * k, o1 * k), rotation=rot)
    if node.type == "TEX_IMAGE" and node.image is not None:
        if node.projection != "FLAT":
            ctx.warn(f"material {mat.name!r}: image projection {node.projection} is exported as flat (UV)")
        uvt = _uv_transform_quietly(ctx, mat, node.inputs["Vector"], default_uv=True)
        if uvt is None:
            return _node_chain(ctx, mat, socket)   # coordinates the uv map cannot say: a node program
        return _node_image(ctx, mat, node, socket.links[0].from_socket.name, uvt)
    if node.type in ("VERTEX_COLOR", "ATTRIBUTE"):
        if node.type == "ATTRIBUTE" and node.attribute_type != "GEOMETRY":
            ctx.warn(f"material {mat.name!r}: {node.attribute_type.lower()} attributes are not converted; "
                     f"{socket.name} uses its default")
            return None
        out = socket.links[0].from_socket.name
        if out not in ("Color", "Fac"):
            ctx.warn(f"material {mat.name!r}: a colour attribute's {out} output is not converted; {socket.name} uses "
                     "its default")
            return None
        return _node_texture(ctx, mat, node, out)
    return _node_chain(ctx, mat, socket)


def _node_chain(ctx: ExportContext, mat, socket):
    """A chain of colour and value nodes over constants and one image (addon/node_chain.py):
    a constant, or the image baked through the chain (an ImageTexture of linear texels, looked
    up as the image was); what it cannot bake, a node program the core evaluates at each shading
    point (addon/node_program.py); None with a warning for what neither converts."""
    from . import node_chain

    def image_leaf(node, out_name):
        if node.image is None:
            raise node_chain.Unsupported("an Image Texture without an image")
        uvt = _uv_transform(ctx, mat, node.inputs["Vector"], default_uv=True)
        if uvt is None:
            raise node_chain.Unsupported("an image's texture coordinates")
        wrap, filt = _image_lookup(ctx, mat, node)
        uvt = udim_uv(ctx, mat, node.image, uvt)
        px = image_alpha(ctx, node.image)[..., 0] if out_name == "Alpha" else image_pixels(ctx, node.image)
        return node_chain.Field(np.asarray(px, np.float64), (px.shape[:2], wrap, filt, uvt))
    n = len(ctx.warnings)
    try:
        v = node_chain.Evaluator(ctx, mat, image_leaf).socket(socket)
    except node_chain.Unsupported:
        # not a chain to bake: a program the core runs at each shading point (node_program.py);
        # what the chain's attempt warned of is the program's to say
        del ctx.warnings[n:]
        from . import node_program
        try:
            return node_program.compile_socket(ctx, mat, socket, lambda n, o: _node_texture(ctx, mat, n, o),
                                               lambda n, o: _node_image(ctx, mat, n, o))
        except node_chain.Unsupported as e:
            ctx.warn(f"material {mat.name!r}: {socket.name} comes through {e}, which is not converted; its default "
                     "is used")
            return None
    if v is None or not isinstance(v, node_chain.Field):
        return v
    data = v.data if v.data.ndim == 3 else np.repeat(v.data[..., None], 3, axis=2)
    _, wrap, filt, (scale, offset, rotation) = v.key
    return T.ImageTexture(file="", colorspace="linear", filter=filt, wrap=wrap, scale=scale, offset=offset, rotation=rotation,
                          pixels=np.ascontiguousarray(data, np.float32))


def _node_texture(ctx: ExportContext, mat, node, out_name: str):
    """The texture at the hit of an Image Texture node on the UV map (through a Mapping of it) or
    of a colour attribute node (its geometry attribute); None where neither (the caller warns)."""
    if node.type == "TEX_IMAGE":
        uvt = _uv_transform(ctx, mat, node.inputs["Vector"], default_uv=True)
        if uvt is None:
            return None
        return _node_image(ctx, mat, node, out_name, uvt)
    if node.type in ("VERTEX_COLOR", "ATTRIBUTE"):
        if node.type == "ATTRIBUTE" and node.attribute_type != "GEOMETRY":
            return None
        name = node.layer_name if node.type == "VERTEX_COLOR" else node.attribute_name
        tex = T.AttributeTexture(name="vertex_" + (name or "color"))
        tex._blender_name = name          # the mesh's attribute to export (export_mesh)
        return tex
    return None


def _node_image(ctx: ExportContext, mat, node, out_name: str, uvt=((1.0, 1.0), (0.0, 0.0), 0.0)):
    """An Image Texture node's image (its Alpha output: the alpha as grey) looked up through the
    uv transform uvt: the UV map's, or the identity for coordinates a node program computes (a
    UDIM atlas's tiles placed as the image's own lookup places them)."""
    wrap, filt = _image_lookup(ctx, mat, node)
    (scale, offset, rotation) = udim_uv(ctx, mat, node.image, uvt)
    alpha = out_name == "Alpha"
    px = image_alpha(ctx, node.image) if alpha else image_pixels(ctx, node.image)
    # an alpha texture's pixels are not its file's colours: no file, so a saved scene writes them
    file, cs = ("", "linear") if alpha else image_file(node.image)
    return T.ImageTexture(file=file, colorspace=cs, filter=filt, wrap=wrap, pixels=px, scale=scale, offset=offset,
                          rotation=rotation)


def export_material(ctx: ExportContext, mat) -> tuple:
    """(material, emitted radiance or None) for a Blender material."""
    if mat is None:
        # no material: Cycles' default surface, a Principled BSDF with its defaults (scene/shader.cpp);
        # one for all such objects (instances share it)
        return ctx.materials.setdefault(None, (T.BlenderPrincipledMaterial(), None))
    if mat.name in ctx.materials:
        return ctx.materials[mat.name]
    # read from the original datablock: set from Python, the settings do not tag the depsgraph
    classic = getattr(getattr(mat, "original", None) or mat, "tracer", None)
    if classic is not None and classic.use_classic:
        # the lecture's model, from the material's Tracer: Classic (Phong) panel
        result = (T.PhongMaterial(type=classic.model, color=tuple(float(c) for c in classic.color),
                                  ambient=float(classic.ambient), diffuse=float(classic.diffuse),
                                  specular=tuple(float(c) for c in classic.specular), shininess=float(classic.shininess),
                                  reflectivity=tuple(float(c) for c in classic.reflectivity),
                                  transmissivity=tuple(float(c) for c in classic.transmissivity),
                                  ior=float(classic.ior), fresnel=classic.fresnel), None)
        ctx.materials[mat.name] = result
        return result
    out = _material_output(mat)
    node = out.inputs["Surface"].links[0].from_node if out and out.inputs["Surface"].is_linked else None
    absorbing = export_interior(ctx, mat) is not None
    if absorbing and node is None:
        # a volume alone: Cycles renders no surface at its boundary, only what fills it
        result = (T.MaskMaterial(opacity=0.0, material=T.DiffuseMaterial(reflectance=(0, 0, 0))), None)
        ctx.materials[mat.name] = result
        return result
    if not absorbing and out is not None and "Volume" in out.inputs and out.inputs["Volume"].is_linked:
        if node is None:
            # a volume alone (fog, smoke in a box): Cycles renders no surface at its boundary
            ctx.warn(f"material {mat.name!r}: its Volume output ({out.inputs['Volume'].links[0].from_node.type}) is "
                     "not converted (no volumes yet); with no Surface shader it renders as nothing")
            result = (T.MaskMaterial(opacity=0.0, material=T.DiffuseMaterial(reflectance=(0, 0, 0))), None)
            ctx.materials[mat.name] = result
            return result
        ctx.warn(f"material {mat.name!r}: its Volume output ({out.inputs['Volume'].links[0].from_node.type}) is not "
                 "converted (no volumes yet); the surface alone is rendered")
    if out is not None and "Displacement" in out.inputs and out.inputs["Displacement"].is_linked:
        ctx.warn(f"material {mat.name!r}: its Displacement output is not converted")
    result = _shader(ctx, mat, node)
    if result is None:
        kind = node.type if node is not None else "no surface node"
        ctx.warn(f"material {mat.name!r}: {kind} is not converted; using its viewport colour as a diffuse")
        result = (T.DiffuseMaterial(reflectance=tuple(float(c) for c in mat.diffuse_color[:3])), None)
    ctx.materials[mat.name] = result
    return result


def _material_output(mat):
    """The material's active Material Output node, or None (no node tree, no output)."""
    tree = mat.node_tree
    if tree is None:
        return None
    return next((n for n in tree.nodes if n.type == "OUTPUT_MATERIAL" and n.is_active_output), None)


def export_interior(ctx: ExportContext, mat) -> Optional[T.AbsorbingMedium]:
    """What a material's Volume output fills its object with: a Volume Absorption node of constant
    Color c and Density d is the medium of absorption coefficient d (1 - c) per metre, as Cycles
    absorbs; None for no volume, and for any other volume shader or linked input (reported once,
    in export_material)."""
    if mat is None:
        return None
    key = ("interior", mat.name)
    if key in ctx.materials:
        return ctx.materials[key]
    medium = None
    out = _material_output(mat)
    if out is not None and "Volume" in out.inputs and out.inputs["Volume"].is_linked:
        node = out.inputs["Volume"].links[0].from_node
        if node.type == "VOLUME_ABSORPTION":
            c, d = node.inputs["Color"], node.inputs["Density"]
            if c.is_linked or d.is_linked:
                ctx.warn(f"material {mat.name!r}: a Volume Absorption with linked inputs is not converted (constant "
                         "colour and density are)")
            else:
                density = max(float(d.default_value), 0.0)
                medium = T.AbsorbingMedium(sigma_a=tuple(density * (1.0 - min(max(float(x), 0.0), 1.0))
                                                         for x in c.default_value[:3]))
    ctx.materials[key] = medium
    return medium


def _normal_map(ctx: ExportContext, mat, node):
    """A tangent-space Normal Map node fed by an Image Texture, as the image (read raw); None
    with a warning for anything else.  The frame is Blender's: the mesh is exported with its
    MikkTSpace tangents and bitangent signs (export_mesh), which the tracer uses as Cycles does
    (T, sign N x T, N); where Blender cannot give them (n-gons) dp/du per triangle is used."""
    if node.type != "NORMAL_MAP":
        ctx.warn(f"material {mat.name!r}: a Normal input from a {node.type} node is not converted")
        return None
    if node.space != "TANGENT":
        ctx.warn(f"material {mat.name!r}: {node.space} normal maps are not converted (tangent space is)")
        return None
    strength = node.inputs["Strength"]
    if strength.is_linked or abs(strength.default_value - 1.0) > 1e-6:
        ctx.warn(f"material {mat.name!r}: normal map strength other than 1 is exported as 1")
    col = node.inputs["Color"]
    if not col.is_linked or col.links[0].from_node.type != "TEX_IMAGE":
        ctx.warn(f"material {mat.name!r}: a normal map without an Image Texture is not converted")
        return None
    img = col.links[0].from_node.image
    if img is None:
        return None
    if not img.is_float and img.colorspace_settings.name not in ("Non-Color", "Raw"):
        ctx.warn(f"material {mat.name!r}: normal map image {img.name!r} is not Non-Color; read as raw data anyway")
    tex_node = col.links[0].from_node
    file, cs = image_file(img, raw=True)
    scale, offset, _ = udim_uv(ctx, mat, img, ((1.0, 1.0), (0.0, 0.0), 0.0))
    return T.ImageTexture(file=file, colorspace=cs, scale=scale, offset=offset,
                          filter=_image_lookup(ctx, mat, tex_node)[1], pixels=image_pixels(ctx, img, raw=True))


def _scalar_input(ctx: ExportContext, mat, node, name: str, default: float):
    """A scalar input: its value, or the Image Texture linked to it (its luminance, read in the
    image's colour space as Blender reads it; an Alpha output gives the alpha channel)."""
    s = node.inputs.get(name)
    if s is None:
        return default
    if not s.is_linked:
        return float(s.default_value)
    tex = _texture_of(ctx, mat, s)
    if isinstance(tex, tuple):               # a colour constant from a node chain: its luminance
        return float(np.dot(tex, (0.2126, 0.7152, 0.0722)))
    return float(s.default_value) if tex is None else tex


def _is_white(c) -> bool:
    return c is None or all(abs(float(x) - 1.0) < 1e-6 for x in c[:3])


def _color_input(ctx: ExportContext, mat, node, name: str, default):
    """A colour input: its RGB (alpha dropped), or the Image Texture linked to it."""
    s = node.inputs.get(name)
    if s is None:
        return tuple(default)
    if not s.is_linked:
        return tuple(float(c) for c in s.default_value[:3])
    tex = _texture_of(ctx, mat, s)
    return tex if tex is not None else tuple(float(c) for c in s.default_value[:3])


def _principled(ctx: ExportContext, mat, node):
    """Blender's Principled BSDF as the tracer's model of it (T.BlenderPrincipledMaterial, the
    layers Cycles builds: coat, metallic, glass, specular, Lambertian base; energy compensated
    as Cycles does), each input a value or an Image Texture; Alpha as a mask, a tangent-space
    Normal Map as a normal-map material; anisotropy along the active UV map's u direction
    (Cycles' default tangent runs around the object's Z axis, as a UV sphere's or a cylinder's u
    does).  What it does not model is reported: subsurface (its share renders as the diffuse
    base), sheen, thin film, diffuse roughness, a Tangent or Coat Normal input of its own."""
    kw = {"base_color": _color_input(ctx, mat, node, "Base Color", (0.8, 0.8, 0.8)),
          "specular_tint": _color_input(ctx, mat, node, "Specular Tint", (1.0, 1.0, 1.0)),
          "coat_tint": _color_input(ctx, mat, node, "Coat Tint", (1.0, 1.0, 1.0))}
    for key, name, default, hi in (("metallic", "Metallic", 0.0, 1.0), ("roughness", "Roughness", 0.5, 1.0),
                                   ("specular_ior_level", "Specular IOR Level", 0.5, 10.0),
                                   ("transmission", "Transmission Weight", 0.0, 1.0), ("coat", "Coat Weight", 0.0, 10.0),
                                   ("coat_roughness", "Coat Roughness", 0.03, 1.0), ("coat_ior", "Coat IOR", 1.5, 10.0),
                                   ("anisotropic", "Anisotropic", 0.0, 1.0),
                                   ("anisotropic_rotation", "Anisotropic Rotation", 0.0, 1e6)):
        v = _scalar_input(ctx, mat, node, name, default)
        lo = {"coat_ior": 1.0, "anisotropic_rotation": -1e6}.get(key, 0.0)
        kw[key] = float(np.clip(v, lo, hi)) if isinstance(v, float) else v
    ior = _ior(ctx, mat, node)
    unconverted = []
    for name, what in (("Subsurface Weight", "subsurface (rendered as the diffuse base)"), ("Sheen Weight", "sheen"),
                       ("Thin Film Thickness", "thin film"),
                       ("Diffuse Roughness", "diffuse roughness (rendered Lambertian)")):
        v = _socket(node, name, 0.0)
        if v is None or v > 0:
            unconverted.append(what)
    tangent = node.inputs.get("Tangent")
    if kw["anisotropic"] != 0.0 and tangent is not None and tangent.is_linked:
        unconverted.append("tangent (the UV map's is used)")
    coat_normal = node.inputs.get("Coat Normal")
    if coat_normal is not None and coat_normal.is_linked:
        unconverted.append("coat normal")
    if unconverted:
        ctx.warn(f"material {mat.name!r}: Principled {', '.join(unconverted)} not converted")
    m = _with_normal_map(ctx, mat, node, T.BlenderPrincipledMaterial(
        ior=ior, multiscatter=_distribution(ctx, mat, node), **kw))
    emission = _emission_of(ctx, mat, node, "Emission Color", "Emission Strength", (0.0, 0.0, 0.0), 0.0)
    alpha = _scalar_input(ctx, mat, node, "Alpha", 1.0)
    alpha = float(np.clip(alpha, 0.0, 1.0)) if isinstance(alpha, float) else alpha
    if not isinstance(alpha, float) or alpha < 1.0:
        m = T.MaskMaterial(opacity=alpha, material=m)
    return m, emission


def _ior(ctx: ExportContext, mat, node) -> float:
    """A Principled or Glass node's IOR (a linked one reported and exported as its default)."""
    ior = _socket(node, "IOR", 1.5)
    if ior is None:
        ctx.warn(f"material {mat.name!r}: a linked IOR is exported as its default")
        ior = float(node.inputs["IOR"].default_value)
    return float(np.clip(ior, 1e-3, 10.0))


def _with_normal_map(ctx: ExportContext, mat, node, m):
    """m under the node's Normal input where a tangent-space Normal Map feeds it."""
    normal = node.inputs.get("Normal")
    if normal is not None and normal.is_linked:
        nm = _normal_map(ctx, mat, normal.links[0].from_node)
        if nm is not None:
            return T.NormalMapMaterial(normal_map=nm, material=m)
    return m


def _clear(ctx: ExportContext, mat, node) -> None:
    """A Transparent BSDF is exported clear: a tint is reported."""
    if not _is_white(_socket(node, "Color", (1, 1, 1, 1))):
        ctx.warn(f"material {mat.name!r}: a coloured Transparent BSDF is exported as clear")


def _distribution(ctx: ExportContext, mat, node) -> bool:
    """Whether a Glossy, Glass or Principled node's distribution is Multiscatter GGX (else GGX;
    Beckmann and Ashikhmin-Shirley are reported and exported as GGX)."""
    d = getattr(node, "distribution", "MULTI_GGX")
    if d not in ("GGX", "MULTI_GGX"):
        ctx.warn(f"material {mat.name!r}: the {d} distribution is not converted; exported as GGX")
    return d == "MULTI_GGX"


def _emission_of(ctx: ExportContext, mat, node, color: str, strength: str, dcol, dstr):
    """A node's emission: None, an RGB radiance, or (RGB, texture) for a textured colour (an image,
    a checker, a colour attribute or a node chain on the Color input; the area emitter's radiance
    times the texture, see emitter()).  A textured strength is reported and its default used."""
    k = _scalar_input(ctx, mat, node, strength, dstr)
    if not isinstance(k, float):
        ctx.warn(f"material {mat.name!r}: a textured emission strength is not converted; its default is used")
        k = float(node.inputs[strength].default_value)
    if not k > 0:
        return None
    c = _color_input(ctx, mat, node, color, dcol)
    if isinstance(c, T.NodeTexture):
        # an emitter's points are sampled by their uv alone (tracer/csrc/lights/emitter.c): a
        # program reading the position or normal would light what it does not show
        ctx.warn(f"material {mat.name!r}: an emission {color} through a node program is not converted; its default "
                 "is used")
        c = tuple(float(x) for x in node.inputs[color].default_value[:3])
    if isinstance(c, tuple):
        return tuple(float(x) * k for x in c[:3]) if any(c[:3]) else None
    return (k, k, k), c


def emitter(emission) -> T.AreaEmitter | None:
    """The area emitter of a material's emission (emission_of's forms)."""
    if not emission:
        return None
    if len(emission) == 2:
        return T.AreaEmitter(radiance=emission[0], texture=emission[1])
    return T.AreaEmitter(radiance=emission)


def _scale_emission(emission, k: float):
    if not emission:
        return None
    if len(emission) == 2:
        return tuple(k * e for e in emission[0]), emission[1]
    return tuple(k * e for e in emission)


def _glossy_or_glass(ctx: ExportContext, mat, node):
    """Cycles' Glossy BSDF (a GGX reflection whose Fresnel is its colour at every angle) and Glass
    BSDF (GGX glass tinted by its colour in reflection and transmission) are the Principled
    model's metallic and glass lobes with those Fresnel set-ups (blender_principled.c), energy
    compensated under Multiscatter GGX as Cycles does; the Glossy's anisotropy is reported."""
    color = _color_input(ctx, mat, node, "Color", (0.8, 0.8, 0.8))
    rough = _scalar_input(ctx, mat, node, "Roughness", 0.5)
    rough = float(np.clip(rough, 0.0, 1.0)) if isinstance(rough, float) else rough
    multi = _distribution(ctx, mat, node)
    if node.type == "BSDF_GLOSSY":
        a = _socket(node, "Anisotropy", 0.0)
        if a is None or a != 0.0:
            ctx.warn(f"material {mat.name!r}: the Glossy BSDF's anisotropy is not converted; exported isotropic")
        m = T.BlenderPrincipledMaterial(base_color=color, metallic=1.0, roughness=rough, metal_fresnel="constant",
                                        multiscatter=multi)
    else:
        if (_socket(node, "Thin Film Thickness", 0.0) or 0.0) > 0:
            ctx.warn(f"material {mat.name!r}: the Glass BSDF's thin film is not converted")
        m = T.BlenderPrincipledMaterial(base_color=color, transmission=1.0, roughness=rough, ior=_ior(ctx, mat, node),
                                        glass_tint="color", multiscatter=multi)
    return _with_normal_map(ctx, mat, node, m)


def _transparent_mix(ctx: ExportContext, mat, node, depth: int):
    """A Mix Shader of a (white) Transparent BSDF and a surface as a mask: the surface is there
    with the surface's share of the mix (a value, or an image texture where the Transparent BSDF
    is the first input: opacity = Fac); None when neither input is a Transparent BSDF."""
    ins = [node.inputs[1], node.inputs[2]]
    kinds = [s.links[0].from_node.type if s.is_linked else None for s in ins]
    if "BSDF_TRANSPARENT" not in kinds or kinds == ["BSDF_TRANSPARENT", "BSDF_TRANSPARENT"]:
        return None
    k = kinds.index("BSDF_TRANSPARENT")
    _clear(ctx, mat, ins[k].links[0].from_node)
    other = ins[1 - k]
    sub = _shader(ctx, mat, other.links[0].from_node, depth + 1) if other.is_linked else None
    if sub is None:
        ctx.warn(f"material {mat.name!r}: a Mix Shader input is empty or not converted; black diffuse used")
        sub = (T.DiffuseMaterial(reflectance=(0, 0, 0)), None)
    surface, emission = sub
    fac = _scalar_input(ctx, mat, node, "Fac", 0.5)
    if isinstance(fac, float):
        opacity = float(np.clip(fac if k == 0 else 1.0 - fac, 0.0, 1.0))
    elif k == 0:
        opacity = fac                 # the surface's share is Fac itself
    else:
        ctx.warn(f"material {mat.name!r}: a textured Mix with the Transparent BSDF second is exported opaque "
                 "(its opacity would be 1 - the texture)")
        opacity = 1.0
    if isinstance(surface, (T.MaskMaterial, T.BlendMaterial)):
        ctx.warn(f"material {mat.name!r}: a Transparent mix of a mix or a mask is exported as its surface")
        return surface, emission
    if emission is not None and isinstance(opacity, float):
        emission = _scale_emission(emission, opacity)
    return (T.MaskMaterial(opacity=opacity, material=surface) if not (isinstance(opacity, float) and opacity >= 1.0)
            else surface), emission


def _shader(ctx: ExportContext, mat, node, depth: int = 0):
    """(material, emission or None) for a shader node, None for one that is not converted."""
    if node is None:
        return None
    if node.type == "BSDF_PRINCIPLED":
        return _principled(ctx, mat, node)
    if node.type == "BSDF_DIFFUSE":
        # two-sided: Cycles shades a back face as a front one (its normal turned to the viewer)
        return T.DiffuseMaterial(reflectance=_color_input(ctx, mat, node, "Color", (0.8, 0.8, 0.8)), two_sided=True), None
    if node.type == "EMISSION":
        return (T.DiffuseMaterial(reflectance=(0, 0, 0)),
                _emission_of(ctx, mat, node, "Color", "Strength", (1.0, 1.0, 1.0), 1.0))
    if node.type in ("BSDF_GLOSSY", "BSDF_GLASS"):
        return _glossy_or_glass(ctx, mat, node), None
    if node.type == "BSDF_TRANSPARENT":
        _clear(ctx, mat, node)
        return T.MaskMaterial(opacity=0.0, material=T.DiffuseMaterial(reflectance=(0, 0, 0))), None
    if node.type == "MIX_SHADER" and depth < 4:
        transparent = _transparent_mix(ctx, mat, node, depth)
        if transparent is not None:
            return transparent
        # (1 - fac) first + fac second, as Blender mixes; a blend of the two surfaces
        fac = _socket(node, "Fac", 0.5)
        if fac is None:
            ctx.warn(f"material {mat.name!r}: a linked Mix Shader factor is exported as its default")
            fac = float(node.inputs["Fac"].default_value)
        parts = []
        for sock in (node.inputs[1], node.inputs[2]):
            sub = _shader(ctx, mat, sock.links[0].from_node, depth + 1) if sock.is_linked else None
            if sub is None:
                ctx.warn(f"material {mat.name!r}: a Mix Shader input is empty or not converted; black diffuse used")
                sub = (T.DiffuseMaterial(reflectance=(0, 0, 0)), None)
            parts.append(sub)
        (ma, ea), (mb, eb) = parts
        wrappers = (T.BlendMaterial, T.MaskMaterial, T.NormalMapMaterial)
        if isinstance(ma, wrappers) or isinstance(mb, wrappers):
            ctx.warn(f"material {mat.name!r}: a Mix Shader of mixes or normal-mapped shaders is exported as its "
                     "first input")
            return parts[0]
        emission = None
        if ea or eb:
            if (ea and len(ea) == 2) or (eb and len(eb) == 2):
                if ea and eb:
                    ctx.warn(f"material {mat.name!r}: a Mix Shader of two emissions, one textured, keeps the "
                             "textured one alone")
                emission = _scale_emission(ea, 1 - fac) if ea and len(ea) == 2 else _scale_emission(eb, fac)
            else:
                ea, eb = ea or (0, 0, 0), eb or (0, 0, 0)
                emission = tuple((1 - fac) * x + fac * y for x, y in zip(ea, eb))
        return T.BlendMaterial(weight=float(min(max(fac, 0.0), 1.0)), a=ma, b=mb), emission
    return None


def export_metaball(ctx: ExportContext, obj, depsgraph):
    """A metaball family as an implicit surface (sphere traced, not tessellated), on its mother
    object (the one whose name has no .NNN suffix; the others return False).  Each ball is the
    sphere Blender shows for it alone, radius R sqrt(1 - (threshold / stiffness)^(1/3)) (exact:
    Blender's field is stiffness (1 - r^2 / R^2)^3), ellipsoids scaled by their size; the family
    is their smooth union with a blend radius of half the mean ball radius.  Blender sums the
    fields instead, so where balls meet the two blends differ (reported).  None: not
    convertible (negative or other element types), exported as Blender's mesh instead."""
    base = obj.name.split(".")[0]
    mother = bpy_objects().get(base)
    if mother is None or mother.type != "META":
        mother = obj
    if obj.name != mother.name:
        return False
    t = float(mother.data.threshold)
    M_inv = affine_inverse(_matrix(mother.matrix_world))
    nodes, radii = [], []
    family = [o for o in depsgraph.objects if o.type == "META" and o.name.split(".")[0] == base]
    for fam in family:
        Mw = M_inv @ _matrix(fam.matrix_world)
        for e in fam.data.elements:
            if e.use_negative or e.type not in ("BALL", "ELLIPSOID"):
                ctx.warn(f"metaball {obj.name!r}: {'negative' if e.use_negative else e.type} elements are not "
                         "converted; exported as Blender's mesh")
                return None
            if not e.stiffness > t:
                continue                         # a ball too weak to reach the threshold shows nothing
            r = float(e.radius) * math.sqrt(1.0 - (t / float(e.stiffness)) ** (1.0 / 3.0))
            R = np.eye(4)
            R[:3, :3] = np.array(e.rotation.to_matrix())
            R[:3, 3] = e.co[:]
            if e.type == "BALL":
                prim = T.SdSphere(radius=r)
            else:
                prim = T.SdEllipsoid(radii=(r * e.size_x, r * e.size_y, r * e.size_z))
            nodes.append(T.SdTransform(matrix=tuple((Mw @ R).ravel()), child=prim))
            radii.append(r)
    if not nodes:
        return None
    if len(nodes) > 1:
        ctx.warn(f"metaball {obj.name!r}: exported as a smooth union of its balls (Blender blends by summing "
                 "fields: the joins differ slightly)")
    root = nodes[0] if len(nodes) == 1 else T.SdSmoothUnion(children=nodes, k=0.5 * float(np.mean(radii)))
    return T.Sdf(root=root), _matrix(mother.matrix_world)


SDF_EMPTY_KINDS = ("sphere", "box", "torus")


def export_sdf_empty(ctx: ExportContext, obj):
    """An Empty tagged with the custom property tracer_sdf = sphere | box | torus as an exact
    implicit primitive of the Empty's display size (the torus's tube a quarter of it, or the
    property tracer_minor_radius), placed by the Empty's transform; its material is the one
    named by the property tracer_material (a grey diffuse if none)."""
    kind = str(prop(obj, "tracer_sdf")).lower()
    size = float(obj.empty_display_size)
    if kind == "sphere":
        prim = T.SdSphere(radius=size)
    elif kind == "box":
        prim = T.SdBox(half_size=(size, size, size))
    elif kind == "torus":
        prim = T.SdTorus(major_radius=size, minor_radius=float(prop(obj, "tracer_minor_radius", 0.25 * size)))
    else:
        ctx.warn(f"empty {obj.name!r}: tracer_sdf {kind!r} is not one of {', '.join(SDF_EMPTY_KINDS)}; skipped")
        return None
    return T.Object(name=obj.name, shape=T.Sdf(root=prim), material=_tagged_material(ctx, obj, "implicit surfaces"))


def _tagged_material(ctx: ExportContext, obj, what: str):
    """The material an Empty names by its property tracer_material (a grey diffuse if none), for
    a shape (`what`) that cannot emit."""
    import bpy
    mat_name = prop(obj, "tracer_material")
    mat = bpy.data.materials.get(str(mat_name)) if mat_name else None
    if mat_name and mat is None:
        ctx.warn(f"empty {obj.name!r}: tracer_material {mat_name!r} does not exist; a grey diffuse is used")
    material, emission = export_material(ctx, mat)
    if emission:
        ctx.warn(f"empty {obj.name!r}: {what} cannot emit; its emission is dropped")
    return material


def _grid_heights(co: np.ndarray):
    """Vertices (N, 3) that form a regular grid in x and y: (xs, ys descending, heights[row, col])
    with row 0 at +y; None otherwise."""
    if len(co) < 4:
        return None
    ext = float(np.ptp(co[:, :2], axis=0).max()) or 1.0
    tol = 1e-5 * ext
    def axis(v):
        u = np.unique(np.round(v / tol).astype(np.int64)) * tol
        return u if len(u) >= 2 and np.allclose(np.diff(u), (u[-1] - u[0]) / (len(u) - 1), rtol=1e-3, atol=2 * tol) else None
    xs, ys = axis(co[:, 0]), axis(co[:, 1])
    if xs is None or ys is None or len(xs) * len(ys) != len(co):
        return None
    ix = np.rint((co[:, 0] - xs[0]) / (xs[-1] - xs[0]) * (len(xs) - 1)).astype(np.int64)
    iy = np.rint((ys[-1] - co[:, 1]) / (ys[-1] - ys[0]) * (len(ys) - 1)).astype(np.int64)
    if not (np.abs(xs[0] + ix * (xs[-1] - xs[0]) / (len(xs) - 1) - co[:, 0]) < 4 * tol).all():
        return None
    h = np.full((len(ys), len(xs)), np.nan)
    h[iy, ix] = co[:, 2]
    if np.isnan(h).any():             # two vertices in one grid cell: not a height field
        return None
    return xs, ys[::-1], h


ANALYTIC_KINDS = ("sphere", "plane")


def export_analytic(ctx: ExportContext, obj, M: np.ndarray):
    """A mesh tagged tracer_shape = sphere | plane as that exact shape in the world (M: its
    object -> world matrix); None, with a warning, where it cannot be (the mesh is then exported
    as a mesh)."""
    kind = str(prop(obj, "tracer_shape")).lower()
    if kind not in ANALYTIC_KINDS:
        ctx.warn(f"object {obj.name!r}: tracer_shape {kind!r} is not one of {', '.join(ANALYTIC_KINDS)}; exported as a mesh")
        return None
    if kind == "plane":
        n = inverse3(M[:3, :3]).T @ np.array([0.0, 0.0, 1.0])
        return T.Plane(point=tuple(float(c) for c in M[:3, 3]), normal=tuple(float(c) for c in n / np.linalg.norm(n)))
    corners = np.array([tuple(c) for c in obj.bound_box], float)
    lo, hi = corners.min(0), corners.max(0)
    half = (hi - lo) / 2
    scales = np.linalg.norm(M[:3, :3], axis=0)
    if not (np.ptp(half) <= 1e-3 * half.max() and np.ptp(scales) <= 1e-6 * scales.max() and half.max() > 0):
        ctx.warn(f"object {obj.name!r}: tracer_shape sphere needs a round mesh under a uniform scale "
                 f"(extents {tuple(np.round(2 * half, 4))}, scales {tuple(np.round(scales, 4))}); exported as a mesh")
        return None
    centre = M @ np.array([*((lo + hi) / 2), 1.0])
    return T.Sphere(center=tuple(float(c) for c in centre[:3]), radius=float(half.max() * scales[0]))


def export_heightfield_grid(ctx: ExportContext, obj):
    """A mesh tagged tracer_heightfield whose evaluated vertices form a regular x-y grid, as a
    height field of their z, placed so that its corners are the grid's corners; (shape,
    local offset) or None (with a warning: the mesh is exported as a mesh instead)."""
    mesh = obj.to_mesh()
    try:
        co = np.empty(len(mesh.vertices) * 3, np.float32)
        mesh.vertices.foreach_get("co", co)
    finally:
        obj.to_mesh_clear()
    grid = _grid_heights(co.reshape(-1, 3).astype(np.float64))
    if grid is None:
        ctx.warn(f"object {obj.name!r}: tracer_heightfield is set but its vertices are not a regular x-y grid "
                 "(one vertex per grid point); exported as a mesh")
        return None
    xs, ys, h = grid
    lo, hi = float(h.min()), float(h.max())
    height = hi - lo if hi > lo else 1.0
    cell = min((xs[-1] - xs[0]) / (len(xs) - 1), (ys[0] - ys[-1]) / (len(ys) - 1))
    shape = T.Heightfield(size=(float(xs[-1] - xs[0]), float(ys[0] - ys[-1])), height=height, offset=lo,
                          data=((h - lo) / height).astype(np.float32), method="safe",
                          delt=float(cell) / 4, mint=0.0, normal_epsilon=float(cell) / 4, normal_epsilon_rel=0.0)
    centre = np.array([(xs[0] + xs[-1]) / 2, (ys[0] + ys[-1]) / 2, 0.0])
    return shape, centre


def export_heightfield_empty(ctx: ExportContext, obj):
    """An Empty whose tracer_heightfield names an image: a height field of the image's grey
    values (Rec. 709 luminance of its linear RGB) over 2 x the display size, tracer_height
    metres per unit; None (with a warning) if the image does not exist."""
    import bpy
    name = str(prop(obj, "tracer_heightfield"))
    img = bpy.data.images.get(name)
    if img is None:
        ctx.warn(f"empty {obj.name!r}: tracer_heightfield names no image {name!r}; skipped")
        return None
    px = image_pixels(ctx, img, raw=True)
    grey = (px @ np.array([0.2126, 0.7152, 0.0722], np.float32)).astype(np.float32)
    size = 2.0 * float(obj.empty_display_size)
    return T.Heightfield(size=(size, size), height=float(prop(obj, "tracer_height", 1.0)), data=np.clip(grey, 0, 1),
                         method="safe")


def bpy_objects():
    import bpy
    return bpy.data.objects


def export_camera(ctx: ExportContext, cam_obj, width: int, height: int):
    cam = cam_obj.data
    M = _matrix(cam_obj.matrix_world)
    pos = M[:3, 3]
    forward = -M[:3, 2] / np.linalg.norm(M[:3, 2])
    up = M[:3, 1] / np.linalg.norm(M[:3, 1])
    fit = {"AUTO": "larger", "HORIZONTAL": "x", "VERTICAL": "y"}[cam.sensor_fit]
    # Blender's shift is a fraction of the fitted dimension, as ours is of the extent along fov_axis
    common = dict(position=tuple(pos), look_at=tuple(pos + forward), up=tuple(up),
                  shift=(float(cam.shift_x), float(cam.shift_y)), near_clip=float(cam.clip_start),
                  far_clip=float(cam.clip_end))
    if cam.type == "ORTHO":
        return T.OrthographicCamera(size=cam.ortho_scale / 2, fov_axis=fit, **common)
    if cam.type == "PANO":
        return export_panoramic_camera(ctx, cam, fit, common)
    if cam.type != "PERSP":
        ctx.warn(f"camera: {cam.type} cameras are exported as perspective")
    sensor = cam.sensor_width if fit in ("larger", "x") else cam.sensor_height   # AUTO fits the width
    fov = math.degrees(2 * math.atan(sensor / (2 * cam.lens)))
    kw = {}
    if cam.dof.use_dof:
        dist = cam.dof.focus_distance
        if cam.dof.focus_object is not None:
            dist = float(np.dot(np.array(cam.dof.focus_object.matrix_world.translation) - pos, forward))
        kw = dict(aperture_radius=cam.lens / 1000.0 / (2 * cam.dof.aperture_fstop), focus_distance=max(dist, 1e-4))
    return T.PerspectiveCamera(fov=min(fov, 179.0), fov_axis=fit, **common, **kw)


def _pass_indices(objects: list) -> None:
    """Each exported object's Blender Pass Index (a part of a multi-material mesh, named
    'object/slot', carries its object's), for the Object Index pass."""
    data = bpy_objects()
    for o in objects:
        src = data.get(o.name) or data.get(o.name.rsplit("/", 1)[0])
        if src is not None:
            o.pass_index = int(src.pass_index)


def export_panoramic_camera(ctx: ExportContext, cam, fit: str, common: dict) -> T.PanoramicCamera:
    """A Blender panoramic camera as Cycles projects it (the scene format's PanoramicCamera follows
    Cycles' kernel/camera/projection.h); Blender keeps its angles in radians, the format in degrees."""
    deg = math.degrees
    shift = common.pop("shift")
    if shift != (0.0, 0.0):
        ctx.warn("camera: the lens shift of a panoramic camera is not converted (the view is centred)")
    if cam.dof.use_dof:
        ctx.warn("camera: depth of field of a panoramic camera is not converted (a pinhole)")
    sensor = cam.sensor_height if fit == "y" else cam.sensor_width
    return T.PanoramicCamera(
        projection=cam.panorama_type.lower(), **common,
        longitude=(deg(cam.longitude_min), deg(cam.longitude_max)),
        latitude=(max(deg(cam.latitude_min), -90.0), min(deg(cam.latitude_max), 90.0)),   # pi / 2 in float32 is past 90
        fisheye_fov=deg(cam.fisheye_fov), fisheye_lens=float(cam.fisheye_lens), sensor_size=float(sensor), fov_axis=fit,
        polynomial=tuple(float(getattr(cam, f"fisheye_polynomial_k{i}")) for i in range(5)),
        cylinder_angle=(deg(cam.central_cylindrical_range_u_min), deg(cam.central_cylindrical_range_u_max)),
        cylinder_height=(float(cam.central_cylindrical_range_v_min), float(cam.central_cylindrical_range_v_max)),
        cylinder_radius=float(cam.central_cylindrical_radius))


def _light_object(obj, shape, radiance, transform=T.IDENTITY, spot=None) -> T.Object:
    """A Blender light as an emitting shape: black, transparent and hidden from the camera as
    Cycles treats the light (its Ray Visibility > Camera)."""
    return T.Object(name=obj.name, shape=shape, transform=tuple(transform), material=T.DiffuseMaterial(reflectance=(0, 0, 0)),
                    emitter=T.AreaEmitter(radiance=radiance, transparent=True, spot=spot),
                    camera_visible=bool(obj.visible_camera))


def _sized_light(obj, pos, r: float, color, spot=None) -> T.Object:
    """A point or spot light of radius r > 0: a sphere light, intensity power / (4 pi) spread over its
    projected disk pi r^2, so radiance power / (4 pi^2 r^2), hidden and transparent as the light is.
    With Soft Falloff (Blender's default) Cycles lights from the disk of that radiance turned to each
    shading point instead (kernel/light/point.h): the facing disk."""
    light = obj.data
    radiance = tuple(c * light.energy / (4 * math.pi ** 2 * r * r) for c in color)
    shape = T.FacingDisk if getattr(light, "use_soft_falloff", False) else T.Sphere
    return _light_object(obj, shape(center=pos, radius=r), radiance, spot=spot)


def export_light(ctx: ExportContext, obj, objects: list) -> list:
    light = obj.data
    M = _matrix(obj.matrix_world)
    pos = tuple(M[:3, 3])
    color = tuple(float(c) for c in light.color)
    down = -M[:3, 2] / np.linalg.norm(M[:3, 2])
    if light.type == "POINT":
        r = float(getattr(light, "shadow_soft_size", 0.0))
        if r > 0:
            objects.append(_sized_light(obj, pos, r, color))
            return []
        return [T.PointLight(position=pos, color=color, intensity=light.energy / (4 * math.pi))]
    if light.type == "SUN":
        return [T.DirectionalLight(direction=tuple(down), color=color, irradiance=light.energy,
                                   angle=min(math.degrees(float(getattr(light, "angle", 0.0))), 90.0))]
    if light.type == "SPOT":
        cutoff = math.degrees(light.spot_size) / 2
        r = float(getattr(light, "shadow_soft_size", 0.0))
        if r > 0:
            # the point light's sphere or facing disk, its emission cut by the spot's cone and Cycles'
            # smoothstep edge along each emitted direction (kernel/light/spot.h: the attenuation of the
            # direction from the sampled point)
            spot = T.EmitterSpot(direction=tuple(down), cutoff_angle=min(cutoff, 180.0), blend=float(light.spot_blend))
            objects.append(_sized_light(obj, pos, r, color, spot))
            return []
        return [T.SpotLight(position=pos, look_at=tuple(np.array(pos) + down), color=color,
                            intensity=light.energy / (4 * math.pi), cutoff_angle=min(cutoff, 90.0),
                            beam_width=cutoff * (1 - light.spot_blend), edge="cycles",
                            blend=float(light.spot_blend))]
    if light.type == "AREA":
        sx = light.size
        sy = light.size_y if light.shape in ("RECTANGLE", "ELLIPSE") else light.size
        if light.shape in ("DISK", "ELLIPSE"):
            # the unit disk scaled to the semi-axes and turned over (a half turn about x: it
            # emits along +z, Blender's area lights along their -Z); area pi |W ex x W ey|
            W = M @ np.diag([sx / 2, -sy / 2, -1.0, 1.0])
            area = math.pi * float(np.linalg.norm(np.cross(W[:3, 0], W[:3, 1])))
            radiance = tuple(c * light.energy / (math.pi * max(area, 1e-12)) for c in color)
            objects.append(_light_object(obj, T.Disk(radius=1.0), radiance, W.ravel()))
            return []
        corners = [(-sx / 2, -sy / 2, 0), (-sx / 2, sy / 2, 0), (sx / 2, sy / 2, 0), (sx / 2, -sy / 2, 0)]
        world = [tuple((M @ np.array([*c, 1.0]))[:3]) for c in corners]
        area = sx * sy * abs(np.linalg.det(M[:3, :3])) ** (2 / 3)
        radiance = tuple(c * light.energy / (math.pi * max(area, 1e-12)) for c in color)
        quad = T.TriangleMesh(positions=np.array(world, np.float32), faces=np.array([(0, 1, 2), (0, 2, 3)], np.uint32))
        objects.append(_light_object(obj, T.Mesh(data=quad, smooth=False), radiance))
        return []
    ctx.warn(f"light {obj.name!r}: {light.type} lights are not converted")
    return []


def export_world(ctx: ExportContext, world) -> T.Background:
    if world is None:
        return T.ConstantBackground(color=(0, 0, 0))
    if world.node_tree is not None:
        bg = next((n for n in world.node_tree.nodes if n.type == "BACKGROUND"), None)
        if bg is not None:
            s = bg.inputs["Strength"].default_value
            if bg.inputs["Strength"].is_linked:
                ctx.warn("world: a linked Background strength is not converted; using its default")
            if bg.inputs["Color"].is_linked:
                env = _environment(ctx, bg.inputs["Color"].links[0].from_node, float(s))
                if env is not None:
                    return env
            col = bg.inputs["Color"].default_value
            return T.ConstantBackground(color=tuple(float(c) * s for c in col[:3]))
    return T.ConstantBackground(color=tuple(float(c) for c in world.color))


def _environment(ctx: ExportContext, node, strength: float):
    """An Environment Texture (equirectangular), optionally behind a Mapping node rotating
    about Z, as an envmap; None (with a warning) for anything else."""
    if node.type != "TEX_ENVIRONMENT" or node.image is None:
        ctx.warn(f"world: a Background colour from a {node.type} node is not converted; using its default")
        return None
    if node.projection != "EQUIRECTANGULAR":
        ctx.warn(f"world: {node.projection} environment projection is not converted; using the default colour")
        return None
    rotation = 0.0
    vec = node.inputs["Vector"]
    if vec.is_linked:
        mapping = vec.links[0].from_node
        if mapping.type == "MAPPING":
            rot = mapping.inputs["Rotation"].default_value
            if abs(rot[0]) > 1e-9 or abs(rot[1]) > 1e-9 or mapping.inputs["Scale"].default_value[:] != (1, 1, 1):
                ctx.warn("world: only the Mapping node's Z rotation is converted")
            # a Point/Vector mapping rotates the lookup direction by +rot (the map turns by -rot);
            # a Texture mapping applies the inverse
            rotation = math.degrees(rot[2]) * (1.0 if mapping.vector_type == "TEXTURE" else -1.0)
        elif mapping.type != "TEX_COORD":
            ctx.warn(f"world: environment coordinates from a {mapping.type} node are not converted")
    img = node.image
    # its file where the CLI reads it as Blender does (an envmap's file decodes by its type: float
    # linear, bytes sRGB), else none, so that a saved scene writes the converted pixels
    space = img.colorspace_settings.name
    keep = (space in SCENE_LINEAR) if img.is_float else (space == "sRGB")
    return T.EnvmapBackground(file=(img.filepath or img.name) if keep else "", strength=strength, rotation=rotation,
                              layout="blender", pixels=image_pixels(ctx, img))


def _mesh_needs(ctx: ExportContext, materials: list, emissions: list = ()) -> tuple:
    """What the materials (and their emissions' textures) need of a mesh: uvs, tangents, the colour
    attributes (once per set of materials: the instances of a Geometry Nodes scene share theirs)."""
    key = ("needs",) + tuple(id(m) for m in materials) + tuple(id(e) for e in emissions)
    if key not in ctx.meshes:
        textures = [e[1] for e in emissions if e and len(e) == 2]
        ctx.meshes[key] = (any(_samples_uvs(m) for m in materials) or
                           any(isinstance(t, (T.ImageTexture, T.CheckerTexture)) for t in textures),
                           any(_normal_mapped(m) for m in materials),
                           frozenset().union(*(_colors_read(m) for m in materials),
                                             {_blender_attribute(t) for t in textures
                                              if isinstance(t, T.AttributeTexture)}))
    return ctx.meshes[key]


def _samples_uvs(m) -> bool:
    """Whether a material (or a part of a blend or mask) looks up a texture by uv."""
    import dataclasses
    if dataclasses.is_dataclass(m):
        # any texture-valued field (colours, weights, opacity, maps, the principled weights)
        for f in dataclasses.fields(m):
            if isinstance(getattr(m, f.name, None), (T.ImageTexture, T.CheckerTexture, T.NodeTexture)):
                return True       # (a node program may read the uv map: it is there for it)
        if isinstance(m, T.BlenderPrincipledMaterial) and m.anisotropic != 0.0:
            return True                  # its tangent is the uv map's dp/du
    return any(_samples_uvs(getattr(m, name)) for name in ("a", "b", "material") if getattr(m, name, None) is not None)


def _normal_mapped(m) -> bool:
    """Whether a material (or a part of a blend or mask) has a tangent-space normal map."""
    if isinstance(m, T.NormalMapMaterial):
        return True
    return any(_normal_mapped(getattr(m, name)) for name in ("a", "b", "material") if getattr(m, name, None) is not None)


def _instanced(parts: list[T.Object], more: list) -> None:
    """A mesh's parts (one object a material) placed again at each of `more` (Blender matrices):
    each part's placements become its instances, the first its transform was, and its transform
    the identity."""
    first = np.asarray(parts[0].transform, float).reshape(1, 4, 4)
    mats = np.concatenate([first, np.array(more, float).reshape(-1, 4, 4)]).reshape(-1, 16)
    for o in parts:
        o.instances, o.transform = mats, T.IDENTITY


def export_scene(depsgraph, ctx: ExportContext | None = None) -> tuple[T.Scene, ExportContext]:
    ctx = ctx or ExportContext()
    scene = depsgraph.scene_eval
    r = scene.render
    width = int(r.resolution_x * r.resolution_percentage / 100)
    height = int(r.resolution_y * r.resolution_percentage / 100)
    objects: list[T.Object] = []
    lights: list = []
    # a mesh object exported through the generic path below, by the addresses of its original
    # object and its evaluated geometry: the objects its parts became, and the matrix of each
    # further instance of it (a Geometry Nodes scatter lists one object thousands of times; each
    # instance differs in its matrix alone, so only the matrix is read, and the parts become
    # objects with instances: one record and an array of matrices, however many there are).  Not
    # by the evaluated object's own address: Blender lends every instance one of two temporary
    # objects, so a scatter of spheres and cubes exported the spheres as cubes.
    placed: dict[tuple, list[T.Object]] = {}
    again: dict[tuple, list] = {}
    for inst in depsgraph.object_instances:
        obj = inst.object
        data = obj.data
        ptr = (obj.original.as_pointer(), 0 if data is None else data.as_pointer())
        more = again.get(ptr)
        if more is not None:
            more.append(inst.matrix_world.copy())    # (the instance's own matrix is gone after the step)
            continue
        if inst.is_instance and inst.parent is not None and inst.parent.original.type == "META":
            continue  # a metaball's evaluated mesh, listed beside the metaball object (exported there)
        if obj.type == "LIGHT":
            lights += export_light(ctx, obj, objects)
            continue
        if obj.type in ("MESH", "EMPTY") and prop(obj, "tracer_heightfield"):
            if obj.type == "MESH":
                res = export_heightfield_grid(ctx, obj)
                if res is not None:
                    shape, centre = res
                    material, emission = export_material(ctx, obj.active_material)
                    if emission:
                        ctx.warn(f"object {obj.name!r}: height fields cannot emit; its emission is dropped")
                    M = _matrix(inst.matrix_world) @ _translation(centre)
                    objects.append(T.Object(name=obj.name, shape=shape, material=material, transform=tuple(M.ravel())))
                    continue
            else:
                shape = export_heightfield_empty(ctx, obj)
                if shape is not None:
                    objects.append(T.Object(name=obj.name, shape=shape, material=_tagged_material(ctx, obj, "height fields"),
                                            transform=tuple(_matrix(inst.matrix_world).ravel())))
                continue
        if obj.type == "MESH" and prop(obj, "tracer_shape"):
            shape = export_analytic(ctx, obj, _matrix(inst.matrix_world))
            if shape is not None:
                material, emission = export_material(ctx, obj.active_material)
                objects.append(T.Object(name=obj.name, shape=shape, material=material,
                                        emitter=emitter(emission) if isinstance(shape, T.Sphere) else None))
                if emission and isinstance(shape, T.Plane):
                    ctx.warn(f"object {obj.name!r}: an infinite plane cannot emit; its emission is dropped")
                continue
        if obj.type == "EMPTY" and prop(obj, "tracer_sdf") is not None:
            tagged = export_sdf_empty(ctx, obj)
            if tagged is not None:
                tagged.transform = tuple(_matrix(inst.matrix_world).ravel())
                objects.append(tagged)
            continue
        if obj.type not in ("MESH", "CURVE", "SURFACE", "META", "FONT"):
            if obj.type in ("CURVES", "VOLUME", "POINTCLOUD", "GREASEPENCIL"):
                ctx.warn(f"object {obj.name!r}: {obj.type.lower()} objects are not rendered (not converted)")
            continue
        for ps in getattr(obj, "particle_systems", ()):
            if ps.settings.type == "HAIR" and ps.settings.render_type == "PATH":
                ctx.warn(f"object {obj.name!r}: its hair ({ps.name!r}) is not rendered (hair is not converted)")
        if obj.type == "META" and ctx.metaballs_as_sdf:
            res = export_metaball(ctx, obj, depsgraph)
            if res is False:          # a family member: its balls are on the mother's surface
                continue
            if res is not None:
                sdf, M = res
                material, emission = export_material(ctx, obj.active_material)
                if emission:
                    ctx.warn(f"metaball {obj.name!r}: implicit surfaces cannot emit; its emission is dropped")
                objects.append(T.Object(name=obj.name, shape=sdf, material=material, transform=tuple(M.ravel())))
                continue
        slots = [export_material(ctx, sl.material) for sl in obj.material_slots] or \
            [export_material(ctx, obj.active_material)]
        uvs, tangents, colors = _mesh_needs(ctx, [m for m, _ in slots], [e for _, e in slots])
        tm = export_mesh(ctx, obj, uvs=uvs, tangents=tangents, colors=colors)
        if tm is None:
            continue
        M = _matrix(inst.matrix_world)
        first = len(objects)
        blender_slots = [sl.material for sl in obj.material_slots] or [obj.active_material]
        for k, part in material_parts(ctx, tm, len(slots)):
            material, emission = slots[k]
            shape = ctx.meshes.setdefault(("shape", id(part)), T.Mesh(data=part, smooth=part.normals is not None))
            objects.append(T.Object(name=obj.name if part is tm else f"{obj.name}/{obj.material_slots[k].name}",
                                    shape=shape,  # one shape for all the instances of the part
                                    material=material, transform=tuple(M.ravel()),
                                    emitter=emitter(emission), interior=export_interior(ctx, blender_slots[k]),
                                    camera_visible=bool(obj.visible_camera)))
        placed[ptr] = objects[first:]
        again[ptr] = []
    for ptr, more in again.items():
        if more:
            _instanced(placed[ptr], more)
    _pass_indices(objects)
    if scene.camera is None:
        raise ValueError("the scene has no camera")
    if r.use_motion_blur:
        ctx.warn("Motion Blur is not converted: the frame renders at its shutter's opening, sharp")
    camera = export_camera(ctx, scene.camera.evaluated_get(depsgraph), width, height)
    settings = getattr(scene, "tracer", None)
    rs = T.RenderSettings(width=width, height=height)
    if settings is not None:
        rs = T.RenderSettings(width=width, height=height, spp=settings.spp, integrator=settings.integrator,
                              max_depth=settings.max_depth, min_contribution=settings.min_contribution,
                              seed=settings.seed)
    export_pixel_filter(ctx, rs, getattr(settings, "pixel_filter", "BLACKMAN_HARRIS"),
                        float(getattr(settings, "filter_width", 1.5)))
    rs.film_transparent = bool(r.film_transparent)
    rs.color_management = export_color_management(ctx, scene)
    rs.denoise = bool(getattr(settings, "use_denoising", False))
    if rs.denoise:
        from tracer.denoise import FILM
        rs.film = FILM               # pixels with independent noise, as the denoiser expects (tracer/denoise.py)
    out = T.Scene(name=scene.name, camera=camera, render=rs, background=export_world(ctx, scene.world),
                  objects=objects, lights=lights)
    if rs.integrator == "auto":
        out.render.integrator = auto_integrator(out)
    if out.render.integrator == "path":
        export_light_paths(ctx, scene, out.render)
    return out, ctx


def export_light_paths(ctx: ExportContext, scene, rs: T.RenderSettings) -> None:
    """Cycles' Light Paths settings (Render > Light Paths, shown under this engine too) for the
    path tracer: Max Bounces Total as max_depth = total + 2 (Mitsuba's meaning: 0 bounces is
    direct light, max_depth 2), the Diffuse, Glossy, Transmission and Transparent limits, and
    Clamping's Direct and Indirect Light (Cycles' defaults: 12, 4, 4, 12, 8; clamp 0 and 10), and
    Cycles' transparent shadows (shadow rays pass masks, attenuated).
    Volume bounces have no counterpart (no volumes); Caustics turned off and Fast GI are reported."""
    # read from the original scene: settings changed from Python do not tag the depsgraph
    c = getattr(getattr(scene, "original", None) or scene, "cycles", None)
    if c is None:            # Cycles not in this Blender: the engine's own depth
        return
    rs.max_depth = int(c.max_bounces) + 2
    rs.transparent_shadows = True    # Cycles' shadow rays pass transparent surfaces
    rs.diffuse_bounces, rs.glossy_bounces = int(c.diffuse_bounces), int(c.glossy_bounces)
    rs.transmission_bounces, rs.transparent_bounces = int(c.transmission_bounces), int(c.transparent_max_bounces)
    rs.clamp_direct, rs.clamp_indirect = float(c.sample_clamp_direct), float(c.sample_clamp_indirect)
    if not (c.caustics_reflective and c.caustics_refractive):
        ctx.warn("Light Paths: Caustics turned off is not converted; caustics are rendered")
    if getattr(c, "use_fast_gi", False):
        ctx.warn("Light Paths: Fast GI approximation is not converted; global illumination is path traced")


def export_color_management(ctx: ExportContext, scene) -> T.ColorManagement:
    """Blender's Color Management (display device, view transform, look, exposure, gamma) for the
    CLI's PNG and JPEG output, which applies it with Blender's own OpenColorIO configuration
    (tracer.imageio.display_encode); F12's result is linear and Blender applies it itself.  Curves
    and white balance are reported, not converted."""
    v = scene.view_settings
    if getattr(v, "use_curve_mapping", False):
        ctx.warn("Color Management: Curves are not converted (the CLI's PNG is encoded without them)")
    if getattr(v, "use_white_balance", False):
        ctx.warn("Color Management: White Balance is not converted (the CLI's PNG is encoded without it)")
    return T.ColorManagement(display=str(scene.display_settings.display_device), view=str(v.view_transform),
                             look=str(v.look), exposure=float(v.exposure), gamma=float(v.gamma),
                             config=blender_ocio_config() or "")


def blender_ocio_config() -> Optional[str]:
    """The OpenColorIO configuration Blender runs with: $OCIO when set (Blender honours it), else the
    one in Blender's data files (a Blender install and the bpy module alike)."""
    import os
    p = os.environ.get("OCIO")
    if p and os.path.isfile(p):
        return p
    try:
        import bpy
        p = os.path.join(bpy.utils.system_resource("DATAFILES", path="colormanagement"), "config.ocio")
    except Exception:       # outside Blender
        from tracer.imageio import ocio_config
        return ocio_config()
    return p if os.path.isfile(p) else None


def export_pixel_filter(ctx, rs: T.RenderSettings, kind: str, width: float) -> None:
    """Cycles' pixel filter (its type and width w, Cycles' intern/cycles/scene/film.cpp) as ours:
    Blackman-Harris is the same window over [-w, w]; Cycles' Gaussian exp(-8 x^2 / w^2) on
    [-1.5 w, 1.5 w] is a Gaussian of stddev w / 4, which ours cuts off at 4 stddev (1 w) and shifts
    to reach 0 there (the weights differ by at most 3.4e-4 of the peak); the box is one pixel
    wide (the panel greys the width out for it).  Samples splat (tracer/csrc/film.h): Cycles draws their
    places from the filter instead, the same image in expectation."""
    if kind == "BLACKMAN_HARRIS":
        rs.pixel_filter, rs.filter_radius = "blackman_harris", min(max(width, 0.01), 16.0)
    elif kind == "GAUSSIAN":
        rs.pixel_filter, rs.filter_stddev = "gaussian", min(max(width / 4.0, 0.0025), 4.0)
    else:
        rs.pixel_filter = "box"


def auto_integrator(scene: T.Scene) -> str:
    """The engine's Automatic integrator: the path tracer, which renders node materials (metal and
    glass among them) the way Cycles does, unless the scene is the lecture's: a material from
    the classic Phong panel, or a Whitted-only light, needs Whitted."""
    from tracer.render import check_physically_based
    try:
        check_physically_based(scene)
    except ValueError:
        return "whitted"
    return "path"
