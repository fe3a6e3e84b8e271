"""The scene format's types: one dataclass per JSON object.

These dataclasses are the single source of truth for the format: the loader
(loader.py) validates JSON against them, the writer (writer.py) serialises
them, the JSON Schema (schema.py) and the reference page
(docs/scene-format.md) are generated from them.  Every field declares its
default, unit and constraint next to it.

Conventions: world units are metres; right-handed, Z up (as in Blender);
colours are linear RGB; angles in the format are degrees.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, is_dataclass
from typing import Any, Literal, Optional, Union

import numpy as np

FORMAT_NAME = "tracer-scene"
FORMAT_VERSION = 1

Vec3 = tuple[float, float, float]
Vec2 = tuple[float, float]
Color = tuple[float, float, float]
Matrix4 = tuple[float, ...]  # 16 floats, row-major, object -> world

IDENTITY: Matrix4 = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)


def param(default: Any, doc: str, *, unit: str | None = None, ge: float | None = None,
          gt: float | None = None, le: float | None = None, lt: float | None = None,
          nonzero: bool = False, kind: str | None = None) -> Any:
    """A documented field: default, unit and bounds live beside the declaration."""
    meta = {"doc": doc, "unit": unit, "ge": ge, "gt": gt, "le": le, "lt": lt,
            "nonzero": nonzero, "kind": kind}
    if isinstance(default, (list, dict)) or is_dataclass(default):
        return field(default_factory=lambda d=default: copy.deepcopy(d), metadata=meta)
    return field(default=default, metadata=meta)


def required(doc: str, **kw: Any) -> Any:
    meta = {"doc": doc, "unit": kw.get("unit"), "ge": kw.get("ge"), "gt": kw.get("gt"),
            "le": kw.get("le"), "lt": kw.get("lt"), "nonzero": kw.get("nonzero", False),
            "kind": kw.get("kind"), "required": True}
    return field(metadata=meta)


# --------------------------------------------------------------------------- cameras

@dataclass
class PerspectiveCamera:
    """Pinhole or thin-lens perspective camera (the lecture's eye ray).

    The eye ray through image point (x, y) in [-1, 1]^2 is
    r = normalize(x tan(fov_x/2) u + y tan(fov_y/2) v + w), with u right, v up and
    w = normalize(look_at - position).  `fov` spans the axis named by `fov_axis`;
    the other angle follows from the image's aspect ratio.  With aperture_radius > 0
    the camera is a thin lens focused on the plane at focus_distance along w.
    """
    type: Literal["perspective"] = param("perspective", "camera kind")
    position: Vec3 = param((0.0, -5.0, 1.0), "eye position e", unit="m")
    look_at: Vec3 = param((0.0, 0.0, 0.0), "point the camera looks at", unit="m")
    up: Vec3 = param((0.0, 0.0, 1.0), "up hint; must not be parallel to the view direction")
    fov: float = param(40.0, "field of view along fov_axis", unit="deg", gt=0.0, lt=180.0)
    fov_axis: Literal["x", "y", "larger", "smaller"] = param(
        "x", "image axis that fov spans (larger/smaller: the longer/shorter side, as Blender's sensor fit)")
    aperture_radius: float = param(0.0, "lens radius (disk) or half side (square); 0 = pinhole", unit="m", ge=0.0)
    focus_distance: float = param(1.0, "distance of the plane of focus along the view direction", unit="m", gt=0.0)
    aperture_shape: Literal["disk", "square"] = param("disk", "shape of the aperture (the business card uses a square)")
    near_clip: float = param(0.0, "eye rays start at this distance along the view axis", unit="m", ge=0.0)


@dataclass
class OrthographicCamera:
    """Orthographic camera (the lecture's o = e + x size u + y size v, P(t) = o + t w).

    `size` is the half extent of the view along fov_axis; the other half extent follows
    from the aspect ratio.
    """
    type: Literal["orthographic"] = param("orthographic", "camera kind")
    position: Vec3 = param((0.0, -5.0, 1.0), "centre of the view rectangle e", unit="m")
    look_at: Vec3 = param((0.0, 0.0, 0.0), "point the camera looks at", unit="m")
    up: Vec3 = param((0.0, 0.0, 1.0), "up hint; must not be parallel to the view direction")
    size: float = param(1.0, "half extent of the view along fov_axis", unit="m", gt=0.0)
    fov_axis: Literal["x", "y", "larger", "smaller"] = param("x", "image axis that size spans")
    near_clip: float = param(0.0, "rays start this far along the view direction", unit="m", ge=0.0)


Camera = Union[PerspectiveCamera, OrthographicCamera]


# --------------------------------------------------------------------------- textures

@dataclass
class CheckerTexture:
    """Two-colour checkerboard in texture space: color1 where floor(u') + floor(v') is odd.

    (u', v') = (u, v) * scale + offset.  Planes use their in-plane coordinates in metres
    as (u, v), spheres longitude/latitude in [0, 1], meshes their PLY texture coordinates.
    """
    type: Literal["checker"] = param("checker", "texture kind")
    color0: Color = param((0.8, 0.8, 0.8), "colour of the even squares", kind="color")
    color1: Color = param((0.2, 0.2, 0.2), "colour of the odd squares", kind="color")
    scale: Vec2 = param((1.0, 1.0), "texture-coordinate scale (squares per unit)")
    offset: Vec2 = param((0.0, 0.0), "texture-coordinate offset")


@dataclass
class ImageTexture:
    """An image file read through OpenImageIO, sampled bilinearly, repeating.

    8-bit and sRGB-tagged files are decoded with the exact sRGB transfer function;
    float files (EXR, HDR) are taken as linear.  In the Python API `pixels` may hold an
    (H, W, 3) float array instead of a file.
    """
    type: Literal["image"] = param("image", "texture kind")
    file: str = param("", "image path, relative to the scene file")
    colorspace: Literal["auto", "srgb", "linear"] = param("auto", "how to decode the file's values")
    scale: Vec2 = param((1.0, 1.0), "texture-coordinate scale")
    offset: Vec2 = param((0.0, 0.0), "texture-coordinate offset")
    pixels: Optional[np.ndarray] = field(default=None, repr=False, compare=False,
                                         metadata={"doc": "API only: in-memory linear RGB pixels", "api_only": True})


Texture = Union[CheckerTexture, ImageTexture]


# --------------------------------------------------------------------------- materials

@dataclass
class PhongMaterial:
    """The classic material of Whitted ray tracing (ambient + diffuse + specular).

        ambient  = ka * color * La                      (La: the scene's `ambient`)
        diffuse  = kd * color * E * max(0, n.l)         (E: light intensity at the point)
        specular = ks * E * max(0, r.v)^shininess       (phong; r = reflect(-l, n))
                 = ks * E * max(0, n.h)^shininess       (blinn_phong; h = half vector)
        color   += kr * trace(reflected) + kt * trace(refracted)

    An empirical model (no 1/pi, not energy conserving).  With fresnel "schlick" or
    "exact", kt is split by the Fresnel reflectance F into kt F (added to reflection) and
    kt (1 - F); total internal reflection sends all of kt to the reflected ray.
    """
    type: Literal["phong", "blinn_phong"] = param("phong", "specular lobe: phong (r.v) or blinn_phong (n.h)")
    color: Union[Color, Texture] = param((0.8, 0.8, 0.8), "base colour (RGB or a texture)", kind="color")
    ambient: float = param(0.0, "ka, weight of the base colour under ambient light", ge=0.0)
    diffuse: float = param(1.0, "kd, weight of the base colour under direct light", ge=0.0)
    specular: Color = param((0.0, 0.0, 0.0), "ks, specular colour", kind="color")
    shininess: float = param(32.0, "specular exponent", ge=0.0)
    reflectivity: Color = param((0.0, 0.0, 0.0), "kr, weight of the mirror-reflected ray", kind="color")
    transmissivity: Color = param((0.0, 0.0, 0.0), "kt, weight of the refracted ray", kind="color")
    ior: float = param(1.5, "index of refraction inside the surface (outside is 1)", ge=1.0)
    fresnel: Literal["none", "schlick", "exact"] = param("none", "Fresnel weighting of kt")
    emission: Color = param((0.0, 0.0, 0.0), "self-emitted colour, added unshadowed", kind="color")


Material = PhongMaterial


# --------------------------------------------------------------------------- shapes

@dataclass
class Sphere:
    """Sphere |P - center| = radius (the lecture's ray-sphere intersection)."""
    type: Literal["sphere"] = param("sphere", "shape kind")
    center: Vec3 = param((0.0, 0.0, 0.0), "centre", unit="m")
    radius: float = param(1.0, "radius", unit="m", gt=0.0)


@dataclass
class Plane:
    """Infinite plane n.P + D = 0 through `point` (the lecture's ray-plane intersection).

    Texture coordinates are in-plane distances in metres from `point` along two fixed
    axes (for normal +Z: u = x, v = y).
    """
    type: Literal["plane"] = param("plane", "shape kind")
    point: Vec3 = param((0.0, 0.0, 0.0), "a point of the plane", unit="m")
    normal: Vec3 = param((0.0, 0.0, 1.0), "plane normal n (normalised on load)", nonzero=True)


@dataclass
class TriangleMesh:
    """In-memory triangle mesh (Python API): what a PLY file holds."""
    positions: np.ndarray  # (N, 3) float32
    faces: np.ndarray      # (M, 3) uint32
    normals: Optional[np.ndarray] = None  # (N, 3) float32
    uvs: Optional[np.ndarray] = None      # (N, 2) float32
    source: str = ""                      # the PLY file it came from, if any

    def __post_init__(self) -> None:
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float32).reshape(-1, 3)
        self.faces = np.ascontiguousarray(self.faces, dtype=np.uint32).reshape(-1, 3)
        if self.normals is not None:
            self.normals = np.ascontiguousarray(self.normals, dtype=np.float32).reshape(-1, 3)
        if self.uvs is not None:
            self.uvs = np.ascontiguousarray(self.uvs, dtype=np.float32).reshape(-1, 2)


@dataclass
class Mesh:
    """A triangle mesh from a binary or ASCII PLY file, Möller–Trumbore behind a BVH.

    Objects that name the same file share one loaded mesh (instancing).  Polygons are
    fan-triangulated.  smooth: interpolate the file's vertex normals (flat when absent).
    """
    type: Literal["mesh"] = param("mesh", "shape kind")
    file: str = param("", "PLY path, relative to the scene file")
    smooth: bool = param(True, "interpolate vertex normals (when the file has them)")
    data: Optional[TriangleMesh] = field(default=None, repr=False, compare=False,
                                         metadata={"doc": "API only: in-memory mesh", "api_only": True})


Shape = Union[Sphere, Plane, Mesh]


@dataclass
class Object:
    """A shape with a material, placed in the world by `transform`."""
    shape: Shape = required("the geometry")
    material: Union[str, Material] = param("default", "a name from `materials`, or an inline material")
    transform: Matrix4 = param(IDENTITY, "object -> world, 16 numbers, row-major 4x4; "
                               "spheres accept only similarity transforms", kind="matrix")
    name: str = param("", "label shown by `tracer info` and in error messages")


# --------------------------------------------------------------------------- lights

Falloff = Literal["inverse_square", "none"]


@dataclass
class PointLight:
    """Point light: intensity E = color * intensity / r^2 (or without the 1/r^2)."""
    type: Literal["point"] = param("point", "light kind")
    position: Vec3 = param((0.0, 0.0, 5.0), "position", unit="m")
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "intensity (W/sr with inverse_square falloff)", ge=0.0)
    falloff: Falloff = param("inverse_square", "distance falloff")


@dataclass
class SpotLight:
    """Spot light with Mitsuba's conventions: cutoff_angle is the cone's half angle; full
    intensity inside beam_width, falling linearly in angle to zero at cutoff_angle."""
    type: Literal["spot"] = param("spot", "light kind")
    position: Vec3 = param((0.0, 0.0, 5.0), "position", unit="m")
    look_at: Vec3 = param((0.0, 0.0, 0.0), "point on the cone's axis", unit="m")
    cutoff_angle: float = param(20.0, "half angle of the cone", unit="deg", gt=0.0, le=90.0)
    beam_width: Optional[float] = param(None, "half angle of full intensity (default 3/4 cutoff_angle)",
                                        unit="deg", ge=0.0)
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "on-axis intensity (W/sr with inverse_square falloff)", ge=0.0)
    falloff: Falloff = param("inverse_square", "distance falloff")


@dataclass
class DirectionalLight:
    """Distant light; `direction` is the direction the light travels (Mitsuba)."""
    type: Literal["directional"] = param("directional", "light kind")
    direction: Vec3 = param((0.0, 0.0, -1.0), "direction of travel (normalised on load)", nonzero=True)
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    irradiance: float = param(1.0, "irradiance on a surface facing the light (W/m^2)", ge=0.0)


@dataclass
class RectLight:
    """Parallelogram area light corner + a edge_u + b edge_v, sampled uniformly for soft
    shadows (the business card's jittered light); each sample acts as a point light."""
    type: Literal["rect"] = param("rect", "light kind")
    corner: Vec3 = param((-0.5, -0.5, 5.0), "one corner", unit="m")
    edge_u: Vec3 = param((1.0, 0.0, 0.0), "first edge", unit="m")
    edge_v: Vec3 = param((0.0, 1.0, 0.0), "second edge", unit="m")
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "intensity of each sample point", ge=0.0)
    falloff: Falloff = param("inverse_square", "distance falloff")
    samples: int = param(1, "shadow rays per shading point", ge=1, le=4096)


@dataclass
class SphereLight:
    """Spherical area light, sampled on the disk it presents to the shading point."""
    type: Literal["sphere"] = param("sphere", "light kind")
    center: Vec3 = param((0.0, 0.0, 5.0), "centre", unit="m")
    radius: float = param(0.5, "radius", unit="m", ge=0.0)
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "intensity of each sample point", ge=0.0)
    falloff: Falloff = param("inverse_square", "distance falloff")
    samples: int = param(1, "shadow rays per shading point", ge=1, le=4096)


Light = Union[PointLight, SpotLight, DirectionalLight, RectLight, SphereLight]


# --------------------------------------------------------------------------- backgrounds

@dataclass
class ConstantBackground:
    """What rays that leave the scene see: one colour."""
    type: Literal["constant"] = param("constant", "background kind")
    color: Color = param((0.0, 0.0, 0.0), "colour", kind="color")


@dataclass
class SkyBackground:
    """The business card's sky: color * (1 - d.z)^exponent for the unit ray direction d."""
    type: Literal["sky"] = param("sky", "background kind")
    color: Color = param((0.7, 0.6, 1.0), "colour", kind="color")
    exponent: float = param(4.0, "falloff exponent", ge=0.0)


@dataclass
class EnvmapBackground:
    """Equirectangular environment image, Blender's convention for a Z-up world
    (u = 0.5 - atan2(d.y, d.x)/2pi, v = 0.5 + asin(d.z)/pi, top row = zenith)."""
    type: Literal["envmap"] = param("envmap", "background kind")
    file: str = param("", "image path, relative to the scene file")
    strength: float = param(1.0, "multiplier", ge=0.0)
    rotation: float = param(0.0, "rotation about +Z", unit="deg")
    pixels: Optional[np.ndarray] = field(default=None, repr=False, compare=False,
                                         metadata={"doc": "API only: in-memory linear RGB pixels", "api_only": True})


Background = Union[ConstantBackground, SkyBackground, EnvmapBackground]


# --------------------------------------------------------------------------- render settings

@dataclass
class RenderSettings:
    """How to render; every field can be overridden on the command line."""
    width: int = param(640, "image width", unit="px", ge=1, le=65536)
    height: int = param(480, "image height", unit="px", ge=1, le=65536)
    spp: int = param(16, "samples per pixel (stratified jitter, box filter)", ge=1, le=1 << 24)
    # "path" (physically based path tracing) is not implemented yet: see README, "Status".
    integrator: Literal["raycast", "whitted"] = param("whitted", "rendering algorithm")
    max_depth: int = param(8, "maximum recursive bounces after the eye ray", ge=0, le=1024)
    min_contribution: float = param(1e-3, "stop a ray branch once its weight is at most this", ge=0.0)
    seed: int = param(0, "random seed; the image is a function of it", ge=0, le=2**63 - 1)
    sampler: Literal["stratified", "independent"] = param(
        "stratified", "stratified: jittered strata per pixel, lens and light; independent: i.i.d. "
        "uniform samples (for statistical tests against references)")


@dataclass
class Scene:
    """A whole scene: what `tracer render` reads and `tracer.render` takes."""
    format: Literal["tracer-scene"] = param(FORMAT_NAME, "format name")
    version: int = param(FORMAT_VERSION, "format version", ge=1, le=FORMAT_VERSION)
    camera: Camera = param(PerspectiveCamera(), "the camera")
    render: RenderSettings = param(RenderSettings(), "render settings")
    background: Background = param(ConstantBackground(), "what escaping rays see")
    ambient: Color = param((0.0, 0.0, 0.0), "ambient light La (times each material's ambient)", kind="color")
    materials: dict[str, Material] = param({}, "named materials that objects refer to")
    objects: list[Object] = param([], "the geometry")
    lights: list[Light] = param([], "the lights")
    name: str = param("", "scene name (defaults to the file name)")


def camera_basis(position: Vec3, look_at: Vec3, up: Vec3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(u right, v up, w forward), orthonormal, right-handed: u = w x up."""
    w = np.asarray(look_at, float) - np.asarray(position, float)
    wl = np.linalg.norm(w)
    if not wl > 0:
        raise ValueError("camera.look_at equals camera.position")
    w /= wl
    u = np.cross(w, np.asarray(up, float))
    ul = np.linalg.norm(u)
    if not ul > 1e-12 * max(1.0, float(np.linalg.norm(up))):
        raise ValueError("camera.up is parallel to the view direction")
    u /= ul
    v = np.cross(u, w)
    return u, v, w


def half_extents(fov_axis: str, width: int, height: int, extent: float) -> tuple[float, float]:
    """Half extents (x, y) of the view for `extent` spanning `fov_axis`."""
    aspect = height / width
    axis = fov_axis
    if axis == "larger":
        axis = "x" if width >= height else "y"
    elif axis == "smaller":
        axis = "x" if width <= height else "y"
    if axis == "x":
        return extent, extent * aspect
    return extent / aspect, extent


def tan_half(fov_deg: float) -> float:
    return math.tan(math.radians(fov_deg) / 2.0)
