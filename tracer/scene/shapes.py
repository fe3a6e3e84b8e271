"""Shapes of the scene format: analytic (sphere, plane, disk, cylinder), meshes, and the
marched ones (signed distance fields and their operators, height fields)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Optional, Union

import numpy as np

from .fields import IDENTITY, Matrix4, Vec2, Vec3, param, required
from .textures import Texture


# --------------------------------------------------------------------------- shapes

@dataclass
class Sphere:
    """Sphere |P - center| = radius (the lecture's ray-sphere intersection)."""
    type: Literal["sphere"] = param("sphere", "shape kind")
    center: Vec3 = param((0.0, 0.0, 0.0), "centre", unit="m")
    radius: float = param(1.0, "radius", unit="m", gt=0.0)


@dataclass
class FacingDisk:
    """A disk of `radius` about `center` that turns to face the origin of every ray that meets it and
    every point it lights: Cycles' point light with Soft Falloff (a point at distance d on its axis
    receives pi L r^2 / (d^2 + r^2), where a sphere gives pi L r^2 / d^2).  Meant as a transparent
    emitter; it has no texture coordinates and no Mitsuba counterpart."""
    type: Literal["facing_disk"] = param("facing_disk", "shape kind")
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
    # extra per-vertex ("vertex_<name>", (N, k)) and per-triangle ("face_<name>", (M, k))
    # values, such as PLY colour properties (Mitsuba's names: vertex_color, face_weight, ...).
    # "vertex_tangent" (N, 4), PLY properties tangent_0..3: a tangent (xyz, object space) and
    # the bitangent sign, as Blender's MikkTSpace gives them; tangent-space normal maps then use
    # the frame (T, sign N x T, N), as Cycles does, instead of the triangle's dp/du (Mitsuba's).
    attributes: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float32).reshape(-1, 3)
        self.faces = np.ascontiguousarray(self.faces, dtype=np.uint32).reshape(-1, 3)
        if self.normals is not None:
            self.normals = np.ascontiguousarray(self.normals, dtype=np.float32).reshape(-1, 3)
        if self.uvs is not None:
            self.uvs = np.ascontiguousarray(self.uvs, dtype=np.float32).reshape(-1, 2)
        for k, a in list(self.attributes.items()):
            a = np.asarray(a, dtype=np.float32)
            self.attributes[k] = np.ascontiguousarray(a.reshape(len(a), -1))


@dataclass
class Mesh:
    """A triangle mesh from a binary or ASCII PLY file, behind a BVH.

    Objects that name the same file share one loaded mesh (instancing).  Polygons are
    fan-triangulated.  smooth: interpolate the file's vertex normals (flat when absent).
    """
    type: Literal["mesh"] = param("mesh", "shape kind")
    file: str = param("", "PLY path, relative to the scene file")
    smooth: bool = param(True, "interpolate vertex normals (when the file has them)")
    intersection: Literal["watertight", "moller_trumbore"] = param(
        "watertight", "ray-triangle test: watertight (Woop et al. 2013, no leaks through shared edges "
        "and vertices) or the lecture's Möller–Trumbore (for comparison)")
    data: Optional[TriangleMesh] = field(default=None, repr=False, compare=False,
                                         metadata={"doc": "API only: in-memory mesh", "api_only": True})


# --------------------------------------------------------------------------- implicit surfaces

@dataclass
class SdSphere:
    """SDF primitive: sphere at the origin (exact): length(p) - radius."""
    type: Literal["sphere"] = param("sphere", "node kind")
    radius: float = param(0.5, "radius", unit="m", gt=0.0)


@dataclass
class SdBox:
    """SDF primitive: axis-aligned box centred at the origin (exact)."""
    type: Literal["box"] = param("box", "node kind")
    half_size: Vec3 = param((0.5, 0.5, 0.5), "half extents", unit="m")


@dataclass
class SdRoundBox:
    """SDF primitive: box with rounded edges, the box's distance minus `radius` (exact;
    signed, it equals the lecture's unsigned udRoundBox outside)."""
    type: Literal["round_box"] = param("round_box", "node kind")
    half_size: Vec3 = param((0.4, 0.4, 0.4), "half extents before rounding", unit="m")
    radius: float = param(0.1, "rounding radius", unit="m", ge=0.0)


@dataclass
class SdTorus:
    """SDF primitive: torus around the z axis (exact)."""
    type: Literal["torus"] = param("torus", "node kind")
    major_radius: float = param(0.5, "radius of the ring", unit="m", gt=0.0)
    minor_radius: float = param(0.15, "radius of the tube", unit="m", gt=0.0)


@dataclass
class SdCone:
    """SDF primitive: the lecture's infinite cone, apex at the origin, opening along +z,
    dot(c, (|p.xy|, p.z)) with c = (cos angle, -sin angle) (a bound; unbounded)."""
    type: Literal["cone"] = param("cone", "node kind")
    angle: float = param(30.0, "half angle of the opening", unit="deg", gt=0.0, lt=90.0)


@dataclass
class SdPlane:
    """SDF primitive: the lecture's plane dot(p, n) + offset (exact; unbounded)."""
    type: Literal["plane"] = param("plane", "node kind")
    normal: Vec3 = param((0.0, 0.0, 1.0), "normal (normalised on load)", nonzero=True)
    offset: float = param(0.0, "signed offset h of dot(p, n) + h", unit="m")


@dataclass
class SdCapsule:
    """SDF primitive: segment a-b swept by a sphere (exact)."""
    type: Literal["capsule"] = param("capsule", "node kind")
    a: Vec3 = param((0.0, 0.0, -0.4), "first end", unit="m")
    b: Vec3 = param((0.0, 0.0, 0.4), "second end", unit="m")
    radius: float = param(0.2, "radius", unit="m", gt=0.0)


@dataclass
class SdCylinder:
    """SDF primitive: capped cylinder around the z axis (exact)."""
    type: Literal["cylinder"] = param("cylinder", "node kind")
    radius: float = param(0.4, "radius", unit="m", gt=0.0)
    half_height: float = param(0.5, "half height", unit="m", gt=0.0)


@dataclass
class SdCappedCone:
    """SDF primitive: cone frustum around the z axis (exact)."""
    type: Literal["capped_cone"] = param("capped_cone", "node kind")
    half_height: float = param(0.5, "half height", unit="m", gt=0.0)
    radius_bottom: float = param(0.5, "radius at z = -half_height", unit="m", ge=0.0)
    radius_top: float = param(0.1, "radius at z = +half_height", unit="m", ge=0.0)


@dataclass
class SdEllipsoid:
    """SDF primitive: ellipsoid, (|p / radii| - 1) min(radii) (a bound, exact for a sphere)."""
    type: Literal["ellipsoid"] = param("ellipsoid", "node kind")
    radii: Vec3 = param((0.6, 0.4, 0.3), "semi-axes", unit="m")


@dataclass
class SdOctahedron:
    """SDF primitive: regular octahedron, (|x| + |y| + |z| - size) / sqrt(3) (a bound)."""
    type: Literal["octahedron"] = param("octahedron", "node kind")
    size: float = param(0.5, "distance from the centre to a vertex", unit="m", gt=0.0)


@dataclass
class SdHexPrism:
    """SDF primitive: hexagonal prism along the z axis (exact)."""
    type: Literal["hex_prism"] = param("hex_prism", "node kind")
    radius: float = param(0.4, "distance from the axis to a side (apothem)", unit="m", gt=0.0)
    half_length: float = param(0.5, "half length along z", unit="m", gt=0.0)


@dataclass
class SdUnion:
    """Distance operation: union, min over the children (the lecture's opU)."""
    type: Literal["union"] = param("union", "node kind")
    children: list[SdfNode] = param([], "at least one node")


@dataclass
class SdIntersection:
    """Distance operation: intersection, max over the children (the lecture's opI; a bound)."""
    type: Literal["intersection"] = param("intersection", "node kind")
    children: list[SdfNode] = param([], "at least one node")


@dataclass
class SdSubtraction:
    """Distance operation: the first child minus the others, max(d0, -d1, ...) (the
    lecture's opS; a bound)."""
    type: Literal["subtraction"] = param("subtraction", "node kind")
    children: list[SdfNode] = param([], "the base, then what is cut away")


@dataclass
class SdSmoothUnion:
    """Distance operation: the lecture's blend, union with the polynomial smooth min
    smin(a, b, k) = mix(b, a, h) - k h (1 - h), h = clamp(0.5 + 0.5 (b - a) / k, 0, 1)."""
    type: Literal["smooth_union"] = param("smooth_union", "node kind")
    children: list[SdfNode] = param([], "at least one node")
    k: float = param(0.1, "blend radius", unit="m", ge=0.0)


@dataclass
class SdSmoothIntersection:
    """Distance operation: intersection with the smooth max -smin(-a, -b, k)."""
    type: Literal["smooth_intersection"] = param("smooth_intersection", "node kind")
    children: list[SdfNode] = param([], "at least one node")
    k: float = param(0.1, "blend radius", unit="m", ge=0.0)


@dataclass
class SdSmoothSubtraction:
    """Distance operation: smooth subtraction, smax(d0, -d1, k)."""
    type: Literal["smooth_subtraction"] = param("smooth_subtraction", "node kind")
    children: list[SdfNode] = param([], "the base, then what is cut away")
    k: float = param(0.1, "blend radius", unit="m", ge=0.0)


@dataclass
class SdTransform:
    """Domain operation: place the child by a 4x4 matrix (the lecture's opTx:
    primitive(invert(m) p)); distances are scaled by the matrix's smallest singular
    value, exact for rotations, translations and uniform scales."""
    type: Literal["transform"] = param("transform", "node kind")
    matrix: Matrix4 = param(IDENTITY, "child -> parent, 16 numbers row-major", kind="matrix")
    child: Optional[SdfNode] = required("the node placed")


@dataclass
class SdScale:
    """Domain operation: the lecture's opScale, primitive(p / s) * s (exact)."""
    type: Literal["scale"] = param("scale", "node kind")
    factor: float = param(1.0, "uniform scale", gt=0.0)
    child: Optional[SdfNode] = required("the node scaled")


@dataclass
class SdRepeat:
    """Domain operation: repetition with period c, p - c round(p / c) per axis (the
    lecture's opRep up to a shift of c/2, so the child stays at the origin).  With
    `count`, only copies -n..n exist along each axis (finite repetition).  Exact only when
    the child fits inside one cell."""
    type: Literal["repeat"] = param("repeat", "node kind")
    period: Vec3 = param((1.0, 1.0, 0.0), "period per axis (0: no repetition on that axis)", unit="m")
    count: Optional[Vec3] = param(None, "copies on each side per axis (null: infinite)")
    child: Optional[SdfNode] = required("the node repeated")


@dataclass
class SdTwist:
    """Domain deformation: the lecture's opTwist about our up axis z, rotating (x, y) by
    rate * z.  Divided by the local Lipschitz bound (a + sqrt(a^2 + 4)) / 2, a = rate rho."""
    type: Literal["twist"] = param("twist", "node kind")
    rate: float = param(2.0, "twist rate", unit="rad/m")
    child: Optional[SdfNode] = required("the node twisted")


@dataclass
class SdBend:
    """Domain deformation: cheap bend, rotating (x, z) by rate * x.  Divided by the local
    Lipschitz bound 1 + rate rho."""
    type: Literal["bend"] = param("bend", "node kind")
    rate: float = param(0.5, "bend rate (curvature)", unit="rad/m")
    child: Optional[SdfNode] = required("the node bent")


@dataclass
class SdDisplace:
    """Distance deformation: the lecture's opDisplace, d + amplitude f(p) with f the
    product of sines sin(wx) sin(wy) sin(wz) or fBm value noise; divided by the Lipschitz
    bound 1 + amplitude |grad f|max."""
    type: Literal["displace"] = param("displace", "node kind")
    function: Literal["sines", "noise"] = param("sines", "displacement function")
    amplitude: float = param(0.05, "amplitude", unit="m")
    frequency: float = param(10.0, "frequency w", unit="rad/m", gt=0.0)
    octaves: int = param(4, "noise: octaves", ge=1, le=16)
    gain: float = param(0.5, "noise: amplitude ratio between octaves", gt=0.0, le=1.0)
    lacunarity: float = param(2.0, "noise: frequency ratio between octaves", ge=1.0)
    seed: int = param(0, "noise: seed", ge=0, le=2**31 - 1)
    child: Optional[SdfNode] = required("the node displaced")


SdfNode = Union[SdSphere, SdBox, SdRoundBox, SdTorus, SdCone, SdPlane, SdCapsule, SdCylinder, SdCappedCone,
                SdEllipsoid, SdOctahedron, SdHexPrism, SdUnion, SdIntersection, SdSubtraction, SdSmoothUnion,
                SdSmoothIntersection, SdSmoothSubtraction, SdTransform, SdScale, SdRepeat, SdTwist, SdBend,
                SdDisplace]


@dataclass
class Sdf:
    """An implicit surface: a signed distance function tree, compiled once to a flat
    program the C core runs, intersected by sphere tracing (t += f until f < eps, the
    lecture's second algorithm) or the lecture's fixed-step ray marching."""
    type: Literal["sdf"] = param("sdf", "shape kind")
    root: Optional[SdfNode] = required("the distance function")
    method: Literal["sphere_tracing", "fixed_step"] = param("sphere_tracing", "marching algorithm")
    epsilon: float = param(1e-4, "hit when |f| < epsilon_abs + epsilon * t (relative: grows with t)", ge=0.0)
    epsilon_abs: float = param(1e-6, "absolute part of the hit threshold", unit="m", ge=0.0)
    step: float = param(0.01, "fixed_step: the step delta t", unit="m", gt=0.0)
    interpolate: bool = param(True, "fixed_step: interpolate the crossing linearly")
    max_steps: int = param(1024, "step cap per ray", ge=1, le=10_000_000)
    max_distance: float = param(100.0, "distance cap along a ray", unit="m", gt=0.0)
    over_relaxation: float = param(1.0, "sphere tracing step factor omega in [1, 2) (Keinert et al. "
                                   "2014, with their fallback); 1 = plain", ge=1.0, lt=2.0)
    normal: Literal["central", "tetrahedral"] = param("central", "normal by the lecture's 6-tap central "
                                                      "differences or the 4-tap tetrahedral form")
    normal_epsilon: float = param(1e-4, "normal difference step relative to the hit distance", ge=0.0)
    normal_epsilon_abs: float = param(1e-5, "absolute part of the normal difference step", unit="m", gt=0.0)
    lipschitz_correction: bool = param(True, "divide deformations by their Lipschitz bounds (off only to "
                                       "show the holes it prevents)")


@dataclass
class Heightfield:
    """A height field z = h(x, y) over [-size/2, size/2]^2 in the object's frame (the
    lecture's y = f(x, z), Z up), from a grayscale image (`file`), a numpy array (API:
    `data`), or a procedural function, intersected by the lecture's ray marching."""
    type: Literal["heightfield"] = param("heightfield", "shape kind")
    size: Vec2 = param((10.0, 10.0), "extent in x and y", unit="m")
    file: str = param("", "grayscale image of heights in [0, 1] (row 0 = +y); empty: procedural")
    function: Literal["fbm", "sines", "flat"] = param("fbm", "procedural height when there is no file "
                                                      "or data")
    height: float = param(1.0, "image: metres per unit value; procedural: amplitude", unit="m")
    offset: float = param(0.0, "added to every height", unit="m")
    frequency: float = param(0.5, "procedural: base frequency", unit="1/m", gt=0.0)
    octaves: int = param(5, "fbm: octaves", ge=1, le=16)
    gain: float = param(0.5, "fbm: amplitude ratio between octaves", gt=0.0, le=1.0)
    lacunarity: float = param(2.0, "fbm: frequency ratio between octaves", ge=1.0)
    seed: int = param(0, "fbm: seed", ge=0, le=2**31 - 1)
    method: Literal["fixed", "adaptive", "safe"] = param(
        "adaptive", "fixed: the lecture's constant delt; adaptive: delt grows with t; "
        "safe: Lipschitz-bounded steps that cannot miss features")
    delt: float = param(0.01, "step (fixed), minimum step (adaptive)", unit="m", gt=0.0)
    mint: float = param(0.001, "first distance marched", unit="m", ge=0.0)
    maxt: Optional[float] = param(None, "last distance marched (null: the bounding box decides)", unit="m", gt=0.0)
    adaptive: float = param(0.01, "adaptive: step = max(delt, adaptive * t)", ge=0.0)
    interpolate: bool = param(True, "interpolate between the last two positions")
    epsilon: float = param(1e-4, "safe: stop when the gap < epsilon_abs + epsilon * t", ge=0.0)
    epsilon_abs: float = param(1e-6, "safe: absolute part of the threshold", unit="m", ge=0.0)
    max_steps: int = param(100_000, "step cap per ray", ge=1, le=10_000_000)
    normal_epsilon: float = param(0.005, "central-difference step for normals", unit="m", gt=0.0)
    normal_epsilon_rel: float = param(1e-4, "added to normal_epsilon per metre of hit distance", ge=0.0)
    skip_empty: bool = param(True, "skip the stretches of a ray that pass above or below every height near "
                             "them (a min-max pyramid of the field, built once): fixed and adaptive hits are "
                             "unchanged bit for bit, safe hits stop within epsilon as before; off only to "
                             "measure it")
    over_relaxation: float = param(4.0, "safe: the most a step may be stretched beyond the Lipschitz-safe "
                                   "one while the gap grows (a ray leaving the surface), aimed by the gap's "
                                   "slope over the last step; every stretched step is checked (Keinert et al. "
                                   "2014) and taken plainly when it may have passed the surface; 1: plain "
                                   "steps", ge=1.0, le=16.0)
    data: Optional[np.ndarray] = field(default=None, repr=False, compare=False,
                                       metadata={"doc": "API only: (ny, nx) heights in [0, 1]", "api_only": True})


@dataclass
class Disk:
    """A flat disk (Mitsuba's `disk`): radius r about the origin of the object's frame, in its
    z = 0 plane, normal +z; uv = (distance from the centre / r, angle / 2 pi) as Mitsuba's
    (our v is 1 - that).  Placed by the object's transform (an ellipse under a non-uniform
    scale).  Can be an area emitter."""
    type: Literal["disk"] = param("disk", "shape kind")
    radius: float = param(1.0, "radius", unit="m", gt=0.0)


@dataclass
class Cylinder:
    """An open tube (Mitsuba's `cylinder`, no caps) of radius r about the object's z axis
    from z = 0 to z = height, normals outward; uv = (angle / 2 pi, z / height) as Mitsuba's
    (our v is 1 - that).  Placed by the object's transform."""
    type: Literal["cylinder"] = param("cylinder", "shape kind")
    radius: float = param(1.0, "radius", unit="m", gt=0.0)
    height: float = param(1.0, "length along z", unit="m", gt=0.0)


Shape = Union[Sphere, Plane, Mesh, Sdf, Heightfield, Disk, Cylinder, FacingDisk]
