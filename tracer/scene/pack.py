"""Pack a Scene into the flat arrays the C core reads (tracer/csrc/module.c).

Each item is a row of float64 whose fields are defined once, in tracer/csrc/records.h; this
module writes them by name through tracer/scene/records.py (``row[M.ior]``), and takes the
enums' values from the core too (records.ENUMS).  It knows the rows, not C.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from . import types as T
from .affine import SingularTransform, affine_inverses, det3, inverse3, placements, stacked_transforms
from .records import ENUMS
from .records import BACKGROUND as BG_
from .records import CAMERA as CAM_
from .records import HEIGHTFIELD as HF_
from .records import LIGHT as L_
from .records import MATERIAL as M_
from .records import NODE as N_
from .records import OBJECT as O_
from .records import TEXTURE as TX_

K_OBJECT, K_MATERIAL, K_TEXTURE, K_LIGHT = O_.width, M_.width, TX_.width, L_.width
K_BACKGROUND, K_CAMERA, K_HEIGHTFIELD = BG_.width, CAM_.width, HF_.width

SHAPE = ENUMS["shape"]
HF_SOURCE = ENUMS["heightfield_source"]
HF_METHOD = ENUMS["heightfield_method"]
TEXTURE = ENUMS["texture"]
NODE_OP = ENUMS["node_op"]
WRAP = ENUMS["wrap"]
ENV_LAYOUT = ENUMS["envmap_layout"]
FILTER = ENUMS["filter"]
MATERIAL = ENUMS["material"]
DISTRIBUTION = ENUMS["distribution"]
FRESNEL = ENUMS["fresnel"]
LIGHT = ENUMS["light"]
BACKGROUND = ENUMS["background"]
CAMERA = ENUMS["camera"]
PANORAMA = ENUMS["panorama"]
APERTURE = ENUMS["aperture"]
INTEGRATOR = ENUMS["integrator"]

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
    records: Optional[np.ndarray] = None     # each row of objects: its scene object (None: row i is object i)
    nodes: np.ndarray = field(default_factory=lambda: np.zeros((0, N_.width)))   # node programs' rows

    def args(self) -> tuple:
        return (self.objects, self.meshes, self.materials, self.textures, self.images, self.lights,
                self.background, self.ambient, self.sdfs, self.heightfields, self.nodes)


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


# the principled materials' weights, each a texture in the `principled` field's slots
# (materials/principled.c, TR_PR_* in scene.h), then the thin one's eta and diff_trans
PRINCIPLED_WEIGHTS = ("roughness", "anisotropic", "metallic", "spec_trans", "spec_tint", "sheen", "sheen_tint",
                      "flatness", "clearcoat", "clearcoat_gloss")

# Blender's Principled inputs in the same slots (materials/blender_principled.c, TR_BP_*)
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
    nodes: list[np.ndarray] = []        # the node programs' rows, one program after another
    attr_slots: dict[str, int] = {}     # attribute name -> slot in every mesh's attribute list

    def _uv_map(row, c) -> None:
        # the record's scale is the uv map's diagonal, its skew the off-diagonal (u's v, v's u)
        A = T.uv_matrix(c)
        row[TX_.scale], row[TX_.skew], row[TX_.offset] = (A[0, 0], A[1, 1]), (A[0, 1], A[1, 0]), c.offset

    def texture(c) -> int:
        row = TX_.row()
        row[TX_.scale] = 1.0
        if isinstance(c, T.CheckerTexture):
            row[TX_.type] = TEXTURE["checker"]
            row[TX_.color0], row[TX_.color1] = c.color0, c.color1
            _uv_map(row, c)
        elif isinstance(c, T.AttributeTexture):
            if not (c.name.startswith("vertex_") or c.name.startswith("face_")):
                raise ValueError(f"attribute texture {c.name!r}: the name must start with vertex_ or face_")
            row[TX_.type] = TEXTURE["attribute"]
            if c.name not in attr_slots:
                attr_slots[c.name] = len(attr_slots)
            row[TX_.image] = attr_slots[c.name]
        elif isinstance(c, T.NodeTexture):
            row[TX_.type] = TEXTURE["nodes"]
            row[TX_.program] = _pack_program(c, texture, nodes)
        elif isinstance(c, T.ImageTexture):
            if c.pixels is None:
                raise ValueError("image texture has no pixels (load the scene from a file or set pixels)")
            row[TX_.type] = TEXTURE["image"]
            _uv_map(row, c)
            row[TX_.image] = image(c.pixels)
            row[TX_.wrap], row[TX_.filter] = WRAP[c.wrap], FILTER[c.filter]
        else:
            row[TX_.type] = TEXTURE["constant"]
            row[TX_.color0] = c
        textures.append(row)
        return len(textures) - 1

    materials: list[np.ndarray] = []
    mat_index: dict[int, int] = {}

    def roughness(row, m) -> None:
        """A (rough) conductor's or dielectric's microfacet columns: alpha, distribution,
        alpha_v and the roughness textures (smooth ones leave them zero)."""
        row[M_.alpha] = getattr(m, "alpha", 0.0)
        row[M_.distribution] = DISTRIBUTION[getattr(m, "distribution", "ggx")]
        row[M_.alpha_v] = getattr(m, "alpha_v", None) or 0.0
        for col, name in ((M_.alpha_texture, "alpha_texture"), (M_.alpha_v_texture, "alpha_v_texture")):
            if getattr(m, name, None) is not None:
                row[col] = texture(getattr(m, name)) + 1

    def material(m) -> int:
        if id(m) in mat_index:
            return mat_index[id(m)]
        row = M_.row()
        row[M_.type] = MATERIAL.get(m.type, 0)
        slots = row[M_.principled]                   # a view: the principled weights' textures
        if isinstance(m, T.PhongMaterial):
            row[M_.color_texture] = texture(m.color)
            row[M_.ambient], row[M_.diffuse] = m.ambient, m.diffuse
            row[M_.specular], row[M_.shininess] = m.specular, m.shininess
            row[M_.reflectivity], row[M_.transmissivity] = m.reflectivity, m.transmissivity
            row[M_.ior], row[M_.fresnel] = m.ior, FRESNEL[m.fresnel]
            row[M_.emission] = m.emission
        elif isinstance(m, T.DiffuseMaterial):
            row[M_.color_texture], row[M_.diffuse] = texture(m.reflectance), 1.0
            row[M_.two_sided] = float(m.two_sided)
        elif isinstance(m, (T.ConductorMaterial, T.RoughConductorMaterial)):
            row[M_.color_texture] = texture((0.0, 0.0, 0.0))
            row[M_.specular], row[M_.eta], row[M_.k] = m.specular_reflectance, m.eta, m.k
            row[M_.two_sided] = float(m.two_sided)
            roughness(row, m)
        elif isinstance(m, (T.DielectricMaterial, T.ThinDielectricMaterial, T.RoughDielectricMaterial)):
            row[M_.color_texture] = texture((0.0, 0.0, 0.0))
            row[M_.specular], row[M_.transmissivity] = m.specular_reflectance, m.specular_transmittance
            row[M_.ior] = m.int_ior / m.ext_ior
            roughness(row, m)
        elif isinstance(m, (T.PlasticMaterial, T.RoughPlasticMaterial)):
            row[M_.color_texture], row[M_.diffuse] = texture(m.diffuse_reflectance), 1.0
            row[M_.specular], row[M_.ior] = m.specular_reflectance, m.int_ior / m.ext_ior
            row[M_.alpha], row[M_.two_sided] = getattr(m, "alpha", 0.0), float(m.two_sided)
            row[M_.distribution] = DISTRIBUTION[getattr(m, "distribution", "ggx")]
            row[M_.nonlinear] = float(m.nonlinear)
            # Mitsuba's specular sampling weight: mean specular / (mean diffuse + mean specular)
            d_mean, s_mean = _mean_color(m.diffuse_reflectance), float(np.mean(m.specular_reflectance))
            row[M_.spec_weight] = s_mean / (d_mean + s_mean) if d_mean + s_mean > 0 else 0.5
        elif isinstance(m, (T.PrincipledMaterial, T.PrincipledThinMaterial)):
            # (diffuse 1: the albedo AOV is the base colour)
            row[M_.color_texture], row[M_.diffuse] = texture(m.base_color), 1.0
            if isinstance(m, T.PrincipledMaterial):
                row[M_.ior] = principled_eta(m)
            for k, name in enumerate(PRINCIPLED_WEIGHTS + ("eta", "diff_trans")):
                v = getattr(m, name, 0.0)
                if isinstance(m, T.PrincipledMaterial) and name == "eta":
                    v = 0.0             # principled's eta is a constant (the ior field)
                slots[k] = texture((float(v),) * 3 if isinstance(v, (int, float)) else v)
        elif isinstance(m, T.BlenderPrincipledMaterial):
            row[M_.color_texture], row[M_.diffuse], row[M_.ior] = texture(m.base_color), 1.0, float(m.ior)
            # its variants (materials/blender_principled.c, TR_BP_* flags in scene.h)
            row[M_.fresnel] = (0 if m.multiscatter else 1) | (2 if m.metal_fresnel == "constant" else 0) | \
                (4 if m.glass_tint == "color" else 0)
            for k, name in enumerate(BLENDER_PRINCIPLED_INPUTS):
                v = getattr(m, name)
                slots[k] = texture((float(v),) * 3 if isinstance(v, (int, float)) else v)
            slots[len(BLENDER_PRINCIPLED_INPUTS):] = row[M_.color_texture]   # unused slots: any valid texture
        elif isinstance(m, T.BlendMaterial):
            row[M_.blend_a], row[M_.blend_b] = material(m.a), material(m.b)
            w = m.weight if not isinstance(m.weight, (int, float)) else (float(m.weight),) * 3
            row[M_.blend_weight] = texture(w)
        elif isinstance(m, T.NormalMapMaterial):
            row = materials[material(m.material)].copy()
            row[M_.normal_texture] = texture(m.normal_map) + 1     # 0: no normal map
        elif isinstance(m, T.BumpMapMaterial):
            row = materials[material(m.material)].copy()
            row[M_.bump_texture], row[M_.bump_scale] = texture(m.height) + 1, float(m.scale)     # 0: none
        elif isinstance(m, T.MaskMaterial):
            row = materials[material(m.material)].copy()
            op = m.opacity if not isinstance(m.opacity, (int, float)) else (float(m.opacity),) * 3
            row[M_.opacity_texture] = texture(op) + 1          # 0: no mask
        materials.append(row)
        mat_index[id(m)] = len(materials) - 1
        return mat_index[id(m)]

    named = dict(scene.materials)
    named.setdefault("default", DEFAULT_MATERIAL)

    meshes: list = []
    mesh_index: dict[int, int] = {}
    sdfs: list = []
    heightfields: list = []
    n_records = len(scene.objects)
    # an object with instances is one row of the C core's objects a placement (rows first[i] on);
    # records maps each row back to its object (the `object` AOV and intersect report objects)
    counts = [1 if o.instances is None else len(o.instances) for o in scene.objects]
    n_objects = sum(counts)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64) if n_records else np.zeros(0, np.int64)
    records = None if n_objects == n_records else np.repeat(np.arange(n_records, dtype=np.int32), counts)
    objects = O_.rows(n_objects)
    kinds: dict[str, int] = {}
    # every transform read once, and the placed shapes' to_world / to_object rows written together
    # after the loop (the inverses in one pass: affine_inverses), identity where a shape has none
    Ms = stacked_transforms(o.transform for o in scene.objects).reshape(n_records, 4, 4)
    objects[:, O_.to_world] = objects[:, O_.to_object] = np.eye(4)[:3].ravel()
    placed: list[int] = []          # records whose row's to_world is their transform (meshes, SDFs, height fields)
    placed_rows: list[int] = []     # ... and their rows
    scaled: list[tuple[int, np.ndarray]] = []   # rows whose to_world is a transform times a scale
    spread: list[tuple[np.ndarray, np.ndarray]] = []   # an instanced object's rows and their to_world
    shared: dict[int, int] = {}     # an SDF's or height field's program, by the shape
    for i, o in enumerate(scene.objects):
        r0 = int(first[i])
        row = objects[r0]
        m = named[o.material] if isinstance(o.material, str) else o.material
        row[O_.material] = material(m)
        M = Ms[i]
        Wk = None
        if o.instances is not None:
            Wk = placements(M, o.instances)      # every placement; the row itself is the first's
            M = Wk[0]
        shape = o.shape
        kinds[shape.type] = kinds.get(shape.type, 0) + counts[i]
        row[O_.type] = SHAPE[shape.type]
        row[O_.camera_hidden] = 0.0 if o.camera_visible else 1.0
        if o.interior is not None:
            row[O_.absorption] = o.interior.sigma_a
        if o.emitter is not None:
            row[O_.radiance] = o.emitter.radiance
            row[O_.transparent_emitter] = 1.0 if o.emitter.transparent else 0.0
            if o.emitter.spot is not None:
                sp = o.emitter.spot
                row[O_.spot_axis] = _unit(np.asarray(sp.direction, float))
                row[O_.spot_cos_cutoff], row[O_.spot_blend] = math.cos(math.radians(sp.cutoff_angle)), sp.blend
            if o.emitter.texture is not None:
                if isinstance(shape, (T.Sphere, T.FacingDisk)):
                    raise ValueError(f"objects[{i}]: a textured emitter must be a mesh or a disk (a {shape.type}'s "
                                     "emitted points carry no texture coordinates)")
                row[O_.emit_texture] = texture(o.emitter.texture) + 1
        if isinstance(shape, (T.Sphere, T.FacingDisk)):
            c = M @ np.array([*shape.center, 1.0])
            scale = float(np.cbrt(abs(np.linalg.det(M[:3, :3]))))
            row[O_.center], row[O_.radius] = c[:3], shape.radius * scale
            placed.append(i)         # (intersected in the world; its transform: the object space nodes read)
            placed_rows.append(r0)
        elif isinstance(shape, T.Plane):
            p = (M @ np.array([*shape.point, 1.0]))[:3]
            n = _unit(inverse3(M[:3, :3]).T @ np.asarray(shape.normal, float))
            row[O_.normal], row[O_.d] = n, -float(n @ p)
            a = np.array([0.0, 1.0, 0.0]) if abs(n[2]) > 0.999 else np.array([0.0, 0.0, 1.0])
            t = _unit(np.cross(a, n))
            row[O_.tangent], row[O_.bitangent] = t, np.cross(n, t)
        elif isinstance(shape, T.Mesh):
            data = shape.data
            if data is None:
                raise ValueError(f"objects[{i}]: mesh has no data")
            if id(data) not in mesh_index:
                mesh_index[id(data)] = len(meshes)
                meshes.append(data)
            row[O_.data] = mesh_index[id(data)]
            row[O_.flags] = (1 if shape.smooth else 0) | (2 if shape.intersection == "moller_trumbore" else 0)
            placed.append(i)
            placed_rows.append(r0)
        elif isinstance(shape, (T.Disk, T.Cylinder)):
            if o.emitter is not None and isinstance(shape, T.Cylinder):
                raise ValueError(f"objects[{i}]: a cylinder cannot be an area emitter yet (spheres, disks and "
                                 "meshes can)")
            h = shape.height if isinstance(shape, T.Cylinder) else 1.0
            W = M @ np.diag([shape.radius, shape.radius, h, 1.0])      # the unit shape placed
            if not abs(np.linalg.det(W[:3, :3])) > 0.0:
                raise ValueError(f"objects[{i}].transform: singular (the {shape.type} would be flat)")
            scaled.append((r0, W))
        elif isinstance(shape, T.Sdf):
            from .sdf_program import pack_sdf
            if id(shape) not in shared:          # objects that share an SDF share its program
                shared[id(shape)] = len(sdfs)
                sdfs.append(pack_sdf(shape))
            row[O_.data] = shared[id(shape)]
            placed.append(i)
            placed_rows.append(r0)
        elif isinstance(shape, T.Heightfield):
            if id(shape) not in shared:
                shared[id(shape)] = len(heightfields)
                heightfields.append(pack_heightfield(shape))
            row[O_.data] = shared[id(shape)]
            placed.append(i)
            placed_rows.append(r0)
        if Wk is not None:                  # the first placement's to_world comes with the others'
            if placed_rows and placed_rows[-1] == r0:
                placed.pop()
                placed_rows.pop()
            if scaled and scaled[-1][0] == r0:
                scaled.pop()
            objects[r0 + 1:r0 + counts[i]] = row
            _spread(objects, np.arange(r0, r0 + counts[i]), shape, Wk, spread)
    if placed or scaled or spread:
        rows = np.concatenate([np.asarray(placed_rows, np.int64), np.asarray([r for r, _ in scaled], np.int64)]
                              + [r for r, _ in spread])
        W = np.concatenate([Ms[placed].reshape(-1, 4, 4), np.asarray([w for _, w in scaled]).reshape(-1, 4, 4)]
                           + [w for _, w in spread])
        objects[rows, O_.to_world] = W[:, :3].reshape(len(rows), 12)
        try:
            objects[rows, O_.to_object] = affine_inverses(W)[:, :3].reshape(len(rows), 12)
        except SingularTransform as e:
            r = int(rows[e.index])
            i = r if records is None else int(records[r])
            where = f"objects[{i}].transform" if scene.objects[i].instances is None else \
                f"objects[{i}].instances[{r - int(first[i])}]"
            raise ValueError(f"{where}: singular (the shape would be flat)") from None
    lights = L_.rows(len(scene.lights))
    for i, l in enumerate(scene.lights):
        row = lights[i]
        row[L_.type] = LIGHT[l.type]
        row[L_.samples] = getattr(l, "samples", 1)
        row[L_.inverse_square] = 1.0 if getattr(l, "falloff", "none") == "inverse_square" else 0.0
        if isinstance(l, T.DirectionalLight):
            row[L_.intensity] = np.asarray(l.color) * l.irradiance
            row[L_.direction] = _unit(l.direction)
            row[L_.half_angle] = math.radians(l.angle) / 2.0          # the disk's angular radius
            continue
        row[L_.intensity] = np.asarray(l.color) * l.intensity
        if isinstance(l, T.PointLight):
            row[L_.position] = l.position
        elif isinstance(l, T.SpotLight):
            row[L_.position] = l.position
            row[L_.direction] = _unit(np.asarray(l.look_at, float) - np.asarray(l.position, float))
            cutoff = math.radians(l.cutoff_angle)
            beam = math.radians(l.beam_width if l.beam_width is not None else 0.75 * l.cutoff_angle)
            row[L_.cutoff], row[L_.beam_width] = cutoff, min(beam, cutoff)
            row[L_.cycles_edge], row[L_.blend] = (1.0 if l.edge == "cycles" else 0.0), l.blend
            if l.texture is not None:
                fwd = row[L_.direction].copy()
                left = _unit(np.cross(np.asarray(l.up, float), fwd))
                row[L_.edge_u], row[L_.edge_v] = left, np.cross(fwd, left)
                row[L_.texture], row[L_.tan_half], row[L_.aspect] = texture(l.texture) + 1, math.tan(cutoff), 1.0
        elif isinstance(l, T.RectLight):
            row[L_.position], row[L_.edge_u], row[L_.edge_v] = l.corner, l.edge_u, l.edge_v
        elif isinstance(l, T.SphereLight):
            row[L_.position], row[L_.radius] = l.center, l.radius
        elif isinstance(l, T.ProjectorLight):
            fwd = _unit(np.asarray(l.look_at, float) - np.asarray(l.position, float))
            left = _unit(np.cross(np.asarray(l.up, float), fwd))
            row[L_.position], row[L_.direction] = l.position, fwd
            row[L_.edge_u], row[L_.edge_v] = left, np.cross(fwd, left)
            if not isinstance(l.irradiance, tuple):
                row[L_.texture] = texture(l.irradiance) + 1
            else:
                row[L_.intensity] = np.asarray(row[L_.intensity]) * np.asarray(l.irradiance)
            row[L_.tan_half], row[L_.aspect] = math.tan(math.radians(l.fov) / 2), l.aspect
    bg = BG_.row()
    b = scene.background
    bg[BG_.type] = BACKGROUND[b.type]
    if isinstance(b, T.ConstantBackground):
        bg[BG_.color] = b.color
    elif isinstance(b, T.SkyBackground):
        bg[BG_.color], bg[BG_.exponent] = b.color, b.exponent
    elif isinstance(b, T.EnvmapBackground):
        if b.pixels is None:
            raise ValueError("envmap background has no pixels")
        a = math.radians(b.rotation)
        rz = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
        frame = np.asarray(b.to_world, float).reshape(4, 4)[:3, :3] @ rz
        bg[BG_.image], bg[BG_.strength], bg[BG_.layout] = image(b.pixels), b.strength, ENV_LAYOUT[b.layout]
        bg[BG_.frame] = frame.ravel()
    if not materials:
        material(DEFAULT_MATERIAL)
    features = {
        "shapes": kinds,
        "lights": sorted({l.type for l in scene.lights}),
        "textures": sorted({name for name, k in TEXTURE.items() if name != "constant"
                            for r in textures if r[TX_.type] == k}),
        "background": b.type,
        "reflection": any(np.any(r[M_.reflectivity] > 0) or r[M_.type] in (MATERIAL["conductor"], MATERIAL["dielectric"],
                                                                          MATERIAL["roughconductor"])
                          for r in materials),
        "refraction": any(np.any(r[M_.transmissivity] > 0) for r in materials),
        "area_emitters": sum(c for o, c in zip(scene.objects, counts) if o.emitter is not None),
        "physically_based": all(r[M_.type] >= MATERIAL["diffuse"] for r in materials) if materials else False,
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
                  heightfields=heightfields, records=records,
                  nodes=np.ascontiguousarray(np.array(nodes).reshape(-1, N_.width)))


def _pack_program(t: T.NodeTexture, texture, nodes: list) -> tuple[int, int]:
    """A node program's rows appended to `nodes` (a ramp's table: its data rows just before it;
    inputs become row indices within the program; looked-up textures packed by `texture`): its
    first row and its row count."""
    first = len(nodes)
    at: list[int] = []                  # each op's row, within the program
    for n in t.ops:
        if n.op in T.TABLE_OPS:
            table = np.asarray(n.table, float).reshape(-1, 16)
            for part in table:
                r = N_.row()
                r[N_.op] = NODE_OP["data"]
                r[N_.inputs] = -1
                r[N_.texture] = -1
                r[N_.params] = part
                nodes.append(r)
        r = N_.row()
        r[N_.op] = NODE_OP[n.op]
        variants = T.NODE_VARIANTS.get(n.op, ())
        r[N_.sub] = variants.index(n.variant) if n.variant else 0
        ins = np.full(5, -1.0)
        ins[:len(n.inputs)] = [at[i] for i in n.inputs]
        r[N_.inputs] = ins
        r[N_.texture] = texture(n.texture) if n.texture is not None else -1
        r[N_.params.start:N_.params.start + len(n.params)] = n.params
        at.append(len(nodes) - first)
        nodes.append(r)
    return first, len(nodes) - first


def _spread(objects: np.ndarray, rows: np.ndarray, shape, W: np.ndarray, spread: list) -> None:
    """An instanced object's rows (each a copy of its first) placed by their matrices W (n, 4, 4):
    the shape's world-space columns for each, as the loop gives one placement (spheres' centres
    and radii, planes' frames), or its rows and to_world added to `spread`."""
    if isinstance(shape, (T.Sphere, T.FacingDisk)):
        objects[rows, O_.center] = W[:, :3, :3] @ np.asarray(shape.center, float) + W[:, :3, 3]
        objects[rows, O_.radius] = shape.radius * np.cbrt(np.abs(det3(W[:, :3, :3])))
        spread.append((rows, W))
    elif isinstance(shape, T.Plane):
        inv = affine_inverses(W)[:, :3, :3]
        p = W[:, :3, :3] @ np.asarray(shape.point, float) + W[:, :3, 3]
        n = np.einsum("nji,j->ni", inv, np.asarray(shape.normal, float))     # inverse transpose times the normal
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        a = np.where(np.abs(n[:, 2:3]) > 0.999, [0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
        t = np.cross(a, n)
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        objects[rows, O_.normal], objects[rows, O_.d] = n, -np.einsum("ni,ni->n", n, p)
        objects[rows, O_.tangent], objects[rows, O_.bitangent] = t, np.cross(n, t)
    elif isinstance(shape, (T.Disk, T.Cylinder)):
        h = shape.height if isinstance(shape, T.Cylinder) else 1.0
        spread.append((rows, W @ np.diag([shape.radius, shape.radius, h, 1.0])))
    else:                                   # meshes, SDFs, height fields: placed by the matrix itself
        spread.append((rows, W))


def pack_heightfield(h: T.Heightfield) -> tuple:
    """(grid float32 (ny, nx) or None, settings row).  Bounds and the Lipschitz bound L of
    |grad h| follow from the source: the grid's steepest bilinear cell, or the procedural
    function's derivative bounds (tracer/csrc/procedural.h)."""
    r = HF_.row()
    grid = None
    sx, sy = h.size
    if h.data is not None:
        grid = np.ascontiguousarray(h.data, np.float32)
        ny, nx = grid.shape
        r[HF_.source], r[HF_.nx], r[HF_.ny] = HF_SOURCE["grid"], nx, ny
        g = grid.astype(np.float64) * h.height
        lx = np.abs(np.diff(g, axis=1)).max() / (sx / (nx - 1)) if nx > 1 else 0.0
        ly = np.abs(np.diff(g, axis=0)).max() / (sy / (ny - 1)) if ny > 1 else 0.0
        zmin, zmax = h.offset + g.min(), h.offset + g.max()
        lip = math.hypot(lx, ly)
    elif h.function == "fbm":
        r[HF_.source] = HF_SOURCE["fbm"]
        amp = abs(h.height) * sum(h.gain ** i for i in range(h.octaves))
        zmin, zmax = h.offset - amp, h.offset + amp
        lip = abs(h.height) * sum(h.gain ** i * 3 * math.sqrt(2) * h.frequency * h.lacunarity ** i
                                  for i in range(h.octaves))
    elif h.function == "sines":
        r[HF_.source] = HF_SOURCE["sines"]
        zmin, zmax = h.offset - abs(h.height), h.offset + abs(h.height)
        lip = abs(h.height) * h.frequency * math.sqrt(2)
    else:  # flat: a sines field of zero amplitude
        r[HF_.source] = HF_SOURCE["sines"]
        zmin = zmax = h.offset
        lip = 0.0
    pad = 1e-6 * max(1.0, abs(zmin), abs(zmax))
    r[HF_.size_x], r[HF_.size_y] = sx, sy
    r[HF_.height] = 0.0 if (h.data is None and h.function == "flat") else h.height
    r[HF_.offset], r[HF_.frequency], r[HF_.gain], r[HF_.lacunarity] = h.offset, h.frequency, h.gain, h.lacunarity
    r[HF_.octaves], r[HF_.seed] = h.octaves, h.seed
    r[HF_.zmin], r[HF_.zmax], r[HF_.lipschitz] = zmin - pad, zmax + pad, lip
    r[HF_.method], r[HF_.delt], r[HF_.mint] = HF_METHOD[h.method], h.delt, h.mint
    r[HF_.maxt] = h.maxt if h.maxt is not None else np.inf
    r[HF_.adaptive], r[HF_.interpolate] = h.adaptive, 1.0 if h.interpolate else 0.0
    r[HF_.epsilon_abs], r[HF_.epsilon_rel], r[HF_.max_steps] = h.epsilon_abs, h.epsilon, h.max_steps
    r[HF_.normal_eps], r[HF_.normal_eps_rel] = h.normal_epsilon, h.normal_epsilon_rel
    r[HF_.skip_empty] = 1.0 if h.skip_empty else 0.0
    r[HF_.over_relaxation] = h.over_relaxation
    return grid, r


def _panorama_parameters(cam: T.PanoramicCamera, width: int, height: int) -> list[float]:
    """The projection's nine parameters as camera.c reads them (panorama_direction)."""
    rad = math.radians
    out = [0.0] * 9
    if cam.projection in ("fisheye_equisolid", "fisheye_lens_polynomial"):
        sw, sh = T.half_extents(cam.fov_axis, width, height, cam.sensor_size)   # the sensor's full sides
        if cam.projection == "fisheye_equisolid":
            out[:4] = [cam.fisheye_lens, rad(cam.fisheye_fov), sw, sh]
        else:
            out[:8] = [*cam.polynomial, rad(cam.fisheye_fov), sw, sh]
    elif cam.projection == "equirectangular":
        out[:4] = [rad(cam.longitude[0]), rad(cam.longitude[1]), rad(cam.latitude[0]), rad(cam.latitude[1])]
    elif cam.projection == "fisheye_equidistant":
        out[0] = rad(cam.fisheye_fov)
    elif cam.projection == "central_cylindrical":
        out[:4] = [rad(cam.cylinder_angle[0]), rad(cam.cylinder_angle[1]),
                   cam.cylinder_height[0] / cam.cylinder_radius, cam.cylinder_height[1] / cam.cylinder_radius]
    return out


def pack_camera(cam: T.Camera, width: int, height: int) -> np.ndarray:
    C = CAM_
    row = C.row()
    u, v, w = T.camera_basis(cam.position, cam.look_at, cam.up)
    row[C.type] = CAMERA[cam.type]
    row[C.eye], row[C.u], row[C.v], row[C.w] = cam.position, u, v, w
    if isinstance(cam, T.PanoramicCamera):
        row[C.near_clip], row[C.far_clip] = cam.near_clip, cam.far_clip
        row[C.projection] = PANORAMA[cam.projection]
        row[C.pano] = _panorama_parameters(cam, width, height)
        return row
    if isinstance(cam, T.PerspectiveCamera):
        row[C.half_w], row[C.half_h] = T.half_extents(cam.fov_axis, width, height, T.tan_half(cam.fov))
        row[C.aperture_radius], row[C.focus_distance] = cam.aperture_radius, cam.focus_distance
        row[C.aperture_shape] = APERTURE[cam.aperture_shape]
    else:
        row[C.half_w], row[C.half_h] = T.half_extents(cam.fov_axis, width, height, cam.size)
    row[C.near_clip], row[C.far_clip] = cam.near_clip, cam.far_clip
    # the shift is a fraction of the view's full extent along fov_axis (as Blender's is of the
    # fitted sensor dimension)
    ext = 2.0 * (row[C.half_w] if T.fitted_axis(cam.fov_axis, width, height) == "x" else row[C.half_h])
    row[C.shift_x], row[C.shift_y] = cam.shift[0] * ext, cam.shift[1] * ext
    return row

