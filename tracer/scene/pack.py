"""Pack a Scene into the flat arrays the C core reads (tracer/csrc/module.c).

The row layouts here and in module.c must change together; each is a row of
float64 per item.  This module knows the C side's enums but not C itself.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import types as T
from .affine import affine_inverse, inverse3

K_OBJECT, K_MATERIAL, K_TEXTURE, K_LIGHT, K_BACKGROUND, K_CAMERA = 48, 52, 14, 27, 18, 21

SHAPE = {"plane": 0, "sphere": 1, "mesh": 2, "sdf": 3, "heightfield": 4, "disk": 5, "cylinder": 6}
K_HEIGHTFIELD = 28
HF_SOURCE = {"grid": 0, "fbm": 1, "sines": 2}
HF_METHOD = {"fixed": 0, "adaptive": 1, "safe": 2}
TEXTURE = {"constant": 0, "checker": 1, "image": 2, "attribute": 3}
WRAP = {"repeat": 0, "mirror": 1, "clamp": 2}
ENV_LAYOUT = {"blender": 0, "mitsuba": 1}
FILTER = {"bilinear": 0, "nearest": 1}
MATERIAL = {"phong": 0, "blinn_phong": 1, "diffuse": 2, "conductor": 3, "dielectric": 4, "roughconductor": 5,
            "roughdielectric": 6, "plastic": 7, "roughplastic": 8, "blend": 9, "principled": 10,
            "principledthin": 11, "blender_principled": 12}
DISTRIBUTION = {"ggx": 0, "beckmann": 1}
FRESNEL = {"none": 0, "schlick": 1, "exact": 2}
LIGHT = {"point": 0, "spot": 1, "directional": 2, "rect": 3, "sphere": 4, "projector": 5}
BACKGROUND = {"constant": 0, "sky": 1, "envmap": 2}
CAMERA = {"perspective": 0, "orthographic": 1}
APERTURE = {"disk": 0, "square": 1}
INTEGRATOR = {"raycast": 0, "whitted": 1, "path": 2}

DEFAULT_MATERIAL = T.PhongMaterial()


@dataclass
class Packed:
    objects: np.ndarray
    meshes: list
    materials: np.ndarray
    textures: np.ndarray
    images: list
    lights: np.ndarray
    background: np.ndarray
    ambient: np.ndarray
    features: dict
    sdfs: list
    heightfields: list

    def args(self) -> tuple:
        return (self.objects, self.meshes, self.materials, self.textures, self.images, self.lights,
                self.background, self.ambient, self.sdfs, self.heightfields)


def _unit(v) -> np.ndarray:
    a = np.asarray(v, float)
    n = np.linalg.norm(a)
    return a / n if n > 0 else a


def _attribute_slots(data: T.TriangleMesh, slots: dict[str, int]) -> list:
    """For each attribute slot, this mesh's values at its triangles' corners as (M, 3, 3) RGB
    (face values repeated, one channel grey), or None where the mesh lacks it."""
    out: list = [None] * len(slots)
    for name, k in slots.items():
        a = data.attributes.get(name)
        if a is None:
            continue
        if a.shape[1] not in (1, 3):
            raise ValueError(f"mesh attribute {name!r} has {a.shape[1]} channels; colour textures need 1 or 3")
        rgb = np.repeat(a, 3, axis=1) if a.shape[1] == 1 else a
        if name.startswith("vertex_"):
            corners = rgb[data.faces.astype(np.int64)]                       # (M, 3, 3)
        else:
            corners = np.repeat(rgb[:, None, :], 3, axis=1)
        out[k] = np.ascontiguousarray(corners, np.float32)
    return out


def _tangents(data: T.TriangleMesh) -> Optional[np.ndarray]:
    """The mesh's vertex_tangent attribute as (N, 4) float32, or None."""
    a = data.attributes.get("vertex_tangent")
    if a is None:
        return None
    where = f"mesh {data.source!r}" if data.source else "mesh"
    if a.shape != (len(data.positions), 4):
        raise ValueError(f"{where}: vertex_tangent must have 4 values (x, y, z, sign) per vertex, "
                         f"got shape {a.shape} for {len(data.positions)} vertices")
    if not np.isfinite(a).all():
        raise ValueError(f"{where}: vertex_tangent has a non-finite value")
    return np.ascontiguousarray(a, np.float32)


def _mean_color(c) -> float:
    """The mean over channels and texels of a colour or texture (Mitsuba's Texture::mean)."""
    if isinstance(c, T.CheckerTexture):
        return float(np.mean([np.mean(c.color0), np.mean(c.color1)]))
    if isinstance(c, T.ImageTexture):
        return float(np.mean(c.pixels)) if c.pixels is not None else 0.5
    return float(np.mean(c))


# the principled materials' weights, each a texture in columns 40.. (materials/principled.c),
# then the thin one's eta and diff_trans (51, 52)
PRINCIPLED_WEIGHTS = ("roughness", "anisotropic", "metallic", "spec_trans", "spec_tint", "sheen", "sheen_tint",
                      "flatness", "clearcoat", "clearcoat_gloss")

# Blender's Principled inputs in the same columns (materials/blender_principled.c, TR_BP_*)
BLENDER_PRINCIPLED_INPUTS = ("metallic", "roughness", "specular_ior_level", "specular_tint", "transmission", "coat",
                             "coat_roughness", "coat_ior", "coat_tint", "anisotropic", "anisotropic_rotation")


def principled_eta(m: T.PrincipledMaterial) -> float:
    """Mitsuba's principled index: eta as given (1 moved to 1.001 where it transmits), else
    from specular, eta = 2 / (1 - sqrt(0.08 specular)) - 1 (specular 0 moved to 1e-3 where
    it transmits)."""
    transmits = not (isinstance(m.spec_trans, (int, float)) and m.spec_trans == 0.0)
    if m.eta is not None:
        return 1.001 if (transmits and m.eta == 1.0) else float(m.eta)
    s = 1e-3 if (transmits and m.specular == 0.0) else float(m.specular)
    return 2.0 / (1.0 - np.sqrt(0.08 * s)) - 1.0


def pack_scene(scene: T.Scene) -> Packed:
    images: list = []
    image_index: dict[int, int] = {}

    def image(px: np.ndarray) -> int:
        if id(px) not in image_index:
            arr = np.ascontiguousarray(px, np.float32)
            if arr.ndim != 3 or arr.shape[2] != 3:
                raise ValueError("images must be (H, W, 3)")
            image_index[id(px)] = len(images)
            images.append((arr, arr.shape[1], arr.shape[0]))
        return image_index[id(px)]

    textures: list[np.ndarray] = []
    attr_slots: dict[str, int] = {}     # attribute name -> slot in every mesh's attribute list

    def texture(c) -> int:
        row = np.zeros(K_TEXTURE)
        row[7:9] = 1.0
        if isinstance(c, T.CheckerTexture):
            row[0] = TEXTURE["checker"]
            row[1:4], row[4:7] = c.color0, c.color1
            row[7:9], row[9:11] = c.scale, c.offset
        elif isinstance(c, T.AttributeTexture):
            if not (c.name.startswith("vertex_") or c.name.startswith("face_")):
                raise ValueError(f"attribute texture {c.name!r}: the name must start with vertex_ or face_")
            row[0] = TEXTURE["attribute"]
            if c.name not in attr_slots:
                attr_slots[c.name] = len(attr_slots)
            row[11] = attr_slots[c.name]
        elif isinstance(c, T.ImageTexture):
            if c.pixels is None:
                raise ValueError("image texture has no pixels (load the scene from a file or set pixels)")
            row[0] = TEXTURE["image"]
            row[7:9], row[9:11] = c.scale, c.offset
            row[11] = image(c.pixels)
            row[12], row[13] = WRAP[c.wrap], FILTER[c.filter]
        else:
            row[0] = TEXTURE["constant"]
            row[1:4] = c
        textures.append(row)
        return len(textures) - 1

    materials: list[np.ndarray] = []
    mat_index: dict[int, int] = {}

    def roughness(row, m) -> None:
        """A (rough) conductor's or dielectric's microfacet columns: alpha, distribution,
        alpha_v and the roughness textures (smooth ones leave them zero)."""
        row[25] = getattr(m, "alpha", 0.0)
        row[27] = DISTRIBUTION[getattr(m, "distribution", "ggx")]
        row[37] = getattr(m, "alpha_v", None) or 0.0
        for col, name in ((38, "alpha_texture"), (39, "alpha_v_texture")):
            if getattr(m, name, None) is not None:
                row[col] = texture(getattr(m, name)) + 1

    def material(m) -> int:
        if id(m) in mat_index:
            return mat_index[id(m)]
        row = np.zeros(K_MATERIAL)
        row[0] = MATERIAL.get(m.type, 0)
        if isinstance(m, T.PhongMaterial):
            row[1] = texture(m.color)
            row[2], row[3] = m.ambient, m.diffuse
            row[4:7], row[7] = m.specular, m.shininess
            row[8:11], row[11:14] = m.reflectivity, m.transmissivity
            row[14], row[15] = m.ior, FRESNEL[m.fresnel]
            row[16:19] = m.emission
        elif isinstance(m, T.DiffuseMaterial):
            row[1], row[3], row[26] = texture(m.reflectance), 1.0, float(m.two_sided)
        elif isinstance(m, (T.ConductorMaterial, T.RoughConductorMaterial)):
            row[1] = texture((0.0, 0.0, 0.0))
            row[4:7], row[19:22], row[22:25] = m.specular_reflectance, m.eta, m.k
            row[26] = float(m.two_sided)
            roughness(row, m)
        elif isinstance(m, (T.DielectricMaterial, T.RoughDielectricMaterial)):
            row[1] = texture((0.0, 0.0, 0.0))
            row[4:7], row[11:14] = m.specular_reflectance, m.specular_transmittance
            row[14] = m.int_ior / m.ext_ior
            roughness(row, m)
        elif isinstance(m, (T.PlasticMaterial, T.RoughPlasticMaterial)):
            row[1], row[3] = texture(m.diffuse_reflectance), 1.0
            row[4:7], row[14] = m.specular_reflectance, m.int_ior / m.ext_ior
            row[25], row[26] = getattr(m, "alpha", 0.0), float(m.two_sided)
            row[27], row[28] = DISTRIBUTION[getattr(m, "distribution", "ggx")], float(m.nonlinear)
            # Mitsuba's specular sampling weight: mean specular / (mean diffuse + mean specular)
            d_mean, s_mean = _mean_color(m.diffuse_reflectance), float(np.mean(m.specular_reflectance))
            row[29] = s_mean / (d_mean + s_mean) if d_mean + s_mean > 0 else 0.5
        elif isinstance(m, (T.PrincipledMaterial, T.PrincipledThinMaterial)):
            row[1], row[3] = texture(m.base_color), 1.0      # (the albedo AOV: the base colour)
            if isinstance(m, T.PrincipledMaterial):
                row[14] = principled_eta(m)
            for k, name in enumerate(PRINCIPLED_WEIGHTS + ("eta", "diff_trans")):
                v = getattr(m, name, 0.0)
                if isinstance(m, T.PrincipledMaterial) and name == "eta":
                    v = 0.0             # principled's eta is a constant (column 14)
                row[40 + k] = texture((float(v),) * 3 if isinstance(v, (int, float)) else v)
        elif isinstance(m, T.BlenderPrincipledMaterial):
            row[1], row[3], row[14] = texture(m.base_color), 1.0, float(m.ior)
            # its variants (materials/blender_principled.c, TR_BP_* flags in scene.h)
            row[15] = (0 if m.multiscatter else 1) | (2 if m.metal_fresnel == "constant" else 0) | \
                (4 if m.glass_tint == "color" else 0)
            for k, name in enumerate(BLENDER_PRINCIPLED_INPUTS):
                v = getattr(m, name)
                row[40 + k] = texture((float(v),) * 3 if isinstance(v, (int, float)) else v)
            for k in range(len(BLENDER_PRINCIPLED_INPUTS), len(PRINCIPLED_WEIGHTS) + 2):
                row[40 + k] = row[1]         # unused slots: any valid texture
        elif isinstance(m, T.BlendMaterial):
            row[31], row[32] = material(m.a), material(m.b)
            w = m.weight if not isinstance(m.weight, (int, float)) else (float(m.weight),) * 3
            row[33] = texture(w)
        elif isinstance(m, T.NormalMapMaterial):
            row = materials[material(m.material)].copy()
            row[34] = texture(m.normal_map) + 1     # 0: no normal map
        elif isinstance(m, T.BumpMapMaterial):
            row = materials[material(m.material)].copy()
            row[35], row[36] = texture(m.height) + 1, float(m.scale)     # 0: no bump map
        elif isinstance(m, T.MaskMaterial):
            row = materials[material(m.material)].copy()
            op = m.opacity if not isinstance(m.opacity, (int, float)) else (float(m.opacity),) * 3
            row[30] = texture(op) + 1          # 0: no mask
        materials.append(row)
        mat_index[id(m)] = len(materials) - 1
        return mat_index[id(m)]

    named = dict(scene.materials)
    named.setdefault("default", DEFAULT_MATERIAL)

    meshes: list = []
    mesh_index: dict[int, int] = {}
    sdfs: list = []
    heightfields: list = []
    objects = np.zeros((len(scene.objects), K_OBJECT))
    kinds: dict[str, int] = {}
    for i, o in enumerate(scene.objects):
        row = objects[i]
        m = named[o.material] if isinstance(o.material, str) else o.material
        row[1] = material(m)
        M = np.asarray(o.transform, float).reshape(4, 4)
        shape = o.shape
        kinds[shape.type] = kinds.get(shape.type, 0) + 1
        row[0] = SHAPE[shape.type]
        row[46] = 0.0 if o.camera_visible else 1.0
        row[18:30] = np.eye(4)[:3].ravel()
        row[30:42] = np.eye(4)[:3].ravel()
        if o.emitter is not None:
            row[42:45] = o.emitter.radiance
            row[47] = 1.0 if o.emitter.transparent else 0.0
            if o.emitter.texture is not None:
                if isinstance(shape, T.Sphere):
                    raise ValueError(f"objects[{i}]: a textured emitter must be a mesh or a disk (a sphere's "
                                     "emitted points carry no texture coordinates)")
                row[45] = texture(o.emitter.texture) + 1
        if isinstance(shape, T.Sphere):
            c = M @ np.array([*shape.center, 1.0])
            scale = float(np.cbrt(abs(np.linalg.det(M[:3, :3]))))
            row[4:7], row[7] = c[:3], shape.radius * scale
        elif isinstance(shape, T.Plane):
            p = (M @ np.array([*shape.point, 1.0]))[:3]
            n = _unit(inverse3(M[:3, :3]).T @ np.asarray(shape.normal, float))
            row[8:11], row[11] = n, -float(n @ p)
            a = np.array([0.0, 1.0, 0.0]) if abs(n[2]) > 0.999 else np.array([0.0, 0.0, 1.0])
            t = _unit(np.cross(a, n))
            row[12:15], row[15:18] = t, np.cross(n, t)
        elif isinstance(shape, T.Mesh):
            data = shape.data
            if data is None:
                raise ValueError(f"objects[{i}]: mesh has no data")
            if id(data) not in mesh_index:
                mesh_index[id(data)] = len(meshes)
                meshes.append(data)
            row[2] = mesh_index[id(data)]
            row[3] = (1 if shape.smooth else 0) | (2 if shape.intersection == "moller_trumbore" else 0)
            row[18:30] = M[:3].ravel()
            row[30:42] = affine_inverse(M)[:3].ravel()
        elif isinstance(shape, (T.Disk, T.Cylinder)):
            if o.emitter is not None and isinstance(shape, T.Cylinder):
                raise ValueError(f"objects[{i}]: a cylinder cannot be an area emitter yet (spheres, disks and "
                                 "meshes can)")
            h = shape.height if isinstance(shape, T.Cylinder) else 1.0
            W = M @ np.diag([shape.radius, shape.radius, h, 1.0])      # the unit shape placed
            if not abs(np.linalg.det(W[:3, :3])) > 0.0:
                raise ValueError(f"objects[{i}].transform: singular (the {shape.type} would be flat)")
            row[18:30] = W[:3].ravel()
            row[30:42] = affine_inverse(W)[:3].ravel()
        elif isinstance(shape, T.Sdf):
            from .sdf_program import pack_sdf
            row[2] = len(sdfs)
            sdfs.append(pack_sdf(shape))
            row[18:30] = M[:3].ravel()
            row[30:42] = affine_inverse(M)[:3].ravel()
        elif isinstance(shape, T.Heightfield):
            row[2] = len(heightfields)
            heightfields.append(pack_heightfield(shape))
            row[18:30] = M[:3].ravel()
            row[30:42] = affine_inverse(M)[:3].ravel()
    lights = np.zeros((len(scene.lights), K_LIGHT))
    for i, l in enumerate(scene.lights):
        row = lights[i]
        row[0] = LIGHT[l.type]
        row[1] = getattr(l, "samples", 1)
        row[2] = 1.0 if getattr(l, "falloff", "none") == "inverse_square" else 0.0
        if isinstance(l, T.DirectionalLight):
            row[3:6] = np.asarray(l.color) * l.irradiance
            row[9:12] = _unit(l.direction)
            row[26] = math.radians(l.angle) / 2.0          # the disk's angular radius
            continue
        row[3:6] = np.asarray(l.color) * l.intensity
        if isinstance(l, T.PointLight):
            row[6:9] = l.position
        elif isinstance(l, T.SpotLight):
            row[6:9] = l.position
            row[9:12] = _unit(np.asarray(l.look_at, float) - np.asarray(l.position, float))
            cutoff = math.radians(l.cutoff_angle)
            beam = math.radians(l.beam_width if l.beam_width is not None else 0.75 * l.cutoff_angle)
            row[19], row[20] = cutoff, min(beam, cutoff)
            row[24], row[25] = (1.0 if l.edge == "cycles" else 0.0), l.blend
            if l.texture is not None:
                fwd = row[9:12].copy()
                left = _unit(np.cross(np.asarray(l.up, float), fwd))
                row[12:15], row[15:18] = left, np.cross(fwd, left)
                row[21], row[22], row[23] = texture(l.texture) + 1, math.tan(cutoff), 1.0
        elif isinstance(l, T.RectLight):
            row[6:9], row[12:15], row[15:18] = l.corner, l.edge_u, l.edge_v
        elif isinstance(l, T.SphereLight):
            row[6:9], row[18] = l.center, l.radius
        elif isinstance(l, T.ProjectorLight):
            fwd = _unit(np.asarray(l.look_at, float) - np.asarray(l.position, float))
            left = _unit(np.cross(np.asarray(l.up, float), fwd))
            row[6:9], row[9:12], row[12:15], row[15:18] = l.position, fwd, left, np.cross(fwd, left)
            if not isinstance(l.irradiance, tuple):
                row[21] = texture(l.irradiance) + 1
            else:
                row[3:6] = np.asarray(row[3:6]) * np.asarray(l.irradiance)
            row[22], row[23] = math.tan(math.radians(l.fov) / 2), l.aspect
    bg = np.zeros(K_BACKGROUND)
    b = scene.background
    bg[0] = BACKGROUND[b.type]
    if isinstance(b, T.ConstantBackground):
        bg[1:4] = b.color
    elif isinstance(b, T.SkyBackground):
        bg[1:4], bg[4] = b.color, b.exponent
    elif isinstance(b, T.EnvmapBackground):
        if b.pixels is None:
            raise ValueError("envmap background has no pixels")
        a = math.radians(b.rotation)
        rz = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
        frame = np.asarray(b.to_world, float).reshape(4, 4)[:3, :3] @ rz
        bg[5], bg[6], bg[7] = image(b.pixels), b.strength, ENV_LAYOUT[b.layout]
        bg[8:17] = frame.ravel()
    if not materials:
        material(DEFAULT_MATERIAL)
    features = {
        "shapes": kinds,
        "lights": sorted({l.type for l in scene.lights}),
        "textures": sorted({{1: "checker", 2: "image", 3: "attribute"}[int(r[0])] for r in textures if r[0] != 0}),
        "background": b.type,
        "reflection": any(np.any(r[8:11] > 0) or r[0] in (3, 4, 5) for r in materials),
        "refraction": any(np.any(r[11:14] > 0) for r in materials),
        "area_emitters": sum(o.emitter is not None for o in scene.objects),
        "physically_based": all(r[0] >= 2 for r in materials) if materials else False,
        "soft_shadows": any(l.type in ("rect", "sphere") for l in scene.lights),
        "depth_of_field": isinstance(scene.camera, T.PerspectiveCamera) and scene.camera.aperture_radius > 0,
    }
    meshes = [(d.positions, d.faces, d.normals, d.uvs, _attribute_slots(d, attr_slots), _tangents(d))
              for d in meshes]
    return Packed(objects=np.ascontiguousarray(objects), meshes=meshes,
                  materials=np.ascontiguousarray(np.array(materials).reshape(-1, K_MATERIAL)),
                  textures=np.ascontiguousarray(np.array(textures).reshape(-1, K_TEXTURE)),
                  images=images, lights=np.ascontiguousarray(lights), background=bg,
                  ambient=np.asarray(scene.ambient, float), features=features, sdfs=sdfs,
                  heightfields=heightfields)


def pack_heightfield(h: T.Heightfield) -> tuple:
    """(grid float32 (ny, nx) or None, settings row).  Bounds and the Lipschitz bound L of
    |grad h| follow from the source: the grid's steepest bilinear cell, or the procedural
    function's derivative bounds (tracer/csrc/procedural.h)."""
    r = np.zeros(K_HEIGHTFIELD)
    grid = None
    sx, sy = h.size
    if h.data is not None:
        grid = np.ascontiguousarray(h.data, np.float32)
        ny, nx = grid.shape
        r[0], r[1], r[2] = HF_SOURCE["grid"], nx, ny
        g = grid.astype(np.float64) * h.height
        lx = np.abs(np.diff(g, axis=1)).max() / (sx / (nx - 1)) if nx > 1 else 0.0
        ly = np.abs(np.diff(g, axis=0)).max() / (sy / (ny - 1)) if ny > 1 else 0.0
        zmin, zmax = h.offset + g.min(), h.offset + g.max()
        lip = math.hypot(lx, ly)
    elif h.function == "fbm":
        r[0] = HF_SOURCE["fbm"]
        amp = abs(h.height) * sum(h.gain ** i for i in range(h.octaves))
        zmin, zmax = h.offset - amp, h.offset + amp
        lip = abs(h.height) * sum(h.gain ** i * 3 * math.sqrt(2) * h.frequency * h.lacunarity ** i
                                  for i in range(h.octaves))
    elif h.function == "sines":
        r[0] = HF_SOURCE["sines"]
        zmin, zmax = h.offset - abs(h.height), h.offset + abs(h.height)
        lip = abs(h.height) * h.frequency * math.sqrt(2)
    else:  # flat: a sines field of zero amplitude
        r[0] = HF_SOURCE["sines"]
        zmin = zmax = h.offset
        lip = 0.0
    pad = 1e-6 * max(1.0, abs(zmin), abs(zmax))
    r[3], r[4] = sx, sy
    r[5] = 0.0 if (h.data is None and h.function == "flat") else h.height
    r[6], r[7], r[8], r[9] = h.offset, h.frequency, h.gain, h.lacunarity
    r[10], r[11] = h.octaves, h.seed
    r[12], r[13], r[14] = zmin - pad, zmax + pad, lip
    r[15], r[16], r[17] = HF_METHOD[h.method], h.delt, h.mint
    r[18] = h.maxt if h.maxt is not None else np.inf
    r[19], r[20] = h.adaptive, 1.0 if h.interpolate else 0.0
    r[21], r[22], r[23] = h.epsilon_abs, h.epsilon, h.max_steps
    r[24], r[25] = h.normal_epsilon, h.normal_epsilon_rel
    r[26] = 1.0 if h.skip_empty else 0.0
    r[27] = h.over_relaxation
    return grid, r


def pack_camera(cam: T.Camera, width: int, height: int) -> np.ndarray:
    row = np.zeros(K_CAMERA)
    u, v, w = T.camera_basis(cam.position, cam.look_at, cam.up)
    row[0] = CAMERA[cam.type]
    row[1:4], row[4:7], row[7:10], row[10:13] = cam.position, u, v, w
    if isinstance(cam, T.PerspectiveCamera):
        row[13:15] = T.half_extents(cam.fov_axis, width, height, T.tan_half(cam.fov))
        row[15], row[16], row[17] = cam.aperture_radius, cam.focus_distance, APERTURE[cam.aperture_shape]
    else:
        row[13:15] = T.half_extents(cam.fov_axis, width, height, cam.size)
    row[18] = cam.near_clip
    # the shift is a fraction of the view's full extent along fov_axis (as Blender's is of the
    # fitted sensor dimension)
    ext = 2.0 * (row[13] if T.fitted_axis(cam.fov_axis, width, height) == "x" else row[14])
    row[19], row[20] = cam.shift[0] * ext, cam.shift[1] * ext
    return row

