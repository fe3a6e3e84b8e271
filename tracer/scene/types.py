"""The scene format's types: one dataclass per JSON object.

These dataclasses are the single source of truth for the format: the loader
(loader.py) validates JSON against them, the writer (writer.py) serialises
them, the JSON Schema (schema.py) and the reference page
(docs/scene-format.md) are generated from them.  Every field declares its
default, unit and constraint next to it.

Conventions: world units are metres; right-handed, Z up (as in Blender);
colours are linear RGB; angles in the format are degrees.

The families live one per module beside this one (cameras, textures, materials, shapes,
lights, backgrounds, render_settings; fields holds param and the vector types); this
module holds what ties them into a scene (AreaEmitter, Object, Scene) and re-exports
every family, so `types.X` names any type of the format.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Optional, Union

from .backgrounds import *  # noqa: F401,F403
from .cameras import *  # noqa: F401,F403
from .fields import *  # noqa: F401,F403
from .lights import *  # noqa: F401,F403
from .materials import *  # noqa: F401,F403
from .render_settings import *  # noqa: F401,F403
from .shapes import *  # noqa: F401,F403
from .textures import *  # noqa: F401,F403
from .backgrounds import Background, ConstantBackground
from .cameras import Camera, PerspectiveCamera
from .fields import FORMAT_NAME, FORMAT_VERSION, IDENTITY, MAX_INSTANCES, Color, Matrix4, param, required
from .lights import Light
from .materials import Material
from .render_settings import RenderSettings
from .shapes import Shape
from .textures import Texture


@dataclass
class EmitterSpot:
    """A spot cone on an area emitter's radiance (a Blender spot light with a radius, as Cycles lights
    it): the radiance sent along w from each emitting point is scaled by Cycles' spot edge,
    smoothstep((cos theta - cos cutoff) / ((1 - cos cutoff) blend)), theta the angle of w from
    `direction`, and is 0 outside the cone."""
    direction: Vec3 = param((0.0, 0.0, -1.0), "the cone's axis (normalised on load)", nonzero=True)
    cutoff_angle: float = param(45.0, "half angle of the cone (Blender's Spot Size / 2)", unit="deg", gt=0.0,
                                le=180.0)
    blend: float = param(0.15, "Blender's Spot Blend: the edge ramps over this share of the cone's cosines",
                         ge=0.0, le=1.0)


@dataclass
class AreaEmitter:
    """Makes a sphere or mesh an area light (Mitsuba's `area`): it emits `radiance`
    (W/m^2/sr) from its front side (along the shape's normal) only."""
    radiance: Color = param((1.0, 1.0, 1.0), "emitted radiance", unit="W/m^2/sr", kind="color")
    texture: Optional[Texture] = param(None, "textured radiance: radiance times this texture at the point "
                                       "(meshes: their texture coordinates)")
    transparent: bool = param(False, "a light rather than a surface (Blender's lights): rays pass through it "
                              "after collecting its emission, and it casts no shadow")
    spot: Optional[EmitterSpot] = param(None, "a spot cone on the emission (None: it emits alike in every "
                                        "direction of its front side)")


@dataclass
class AbsorbingMedium:
    """What fills an object's inside and absorbs light without scattering it (Cycles' Volume
    Absorption; Mitsuba's homogeneous medium of albedo 0): a path that crosses the object's surface
    into it keeps exp(-sigma_a t) of its light over each length t inside (the path integrator)."""
    sigma_a: Color = param((0.0, 0.0, 0.0), "absorption coefficient per channel", unit="1/m", kind="color", ge=0.0,
                           le=1e30)


@dataclass
class Object:
    """A shape with a material, placed in the world by `transform`."""
    shape: Shape = required("the geometry")
    material: Union[str, Material] = param("default", "a name from `materials`, or an inline material")
    emitter: Optional[AreaEmitter] = param(None, "makes this object an area light (physically based "
                                           "integrators; spheres and meshes only)")
    interior: Optional[AbsorbingMedium] = param(None, "what fills its inside (a closed mesh or a sphere; the path "
                                                "integrator, one interior at a time: entering another leaves it)")
    transform: Matrix4 = param(IDENTITY, "object -> world, 16 numbers, row-major 4x4; "
                               "spheres accept only similarity transforms", kind="matrix")
    camera_visible: bool = param(True, "seen by camera rays; when false, camera rays pass through it while it "
                                 "still casts shadows, emits and shows in reflections (Blender's Ray Visibility > "
                                 "Camera, off for lights)")
    name: str = param("", "label shown by `tracer info` and in error messages")
    pass_index: int = param(0, "an index the object carries to passes (Blender's Pass Index: its Object Index "
                            "pass is this index of the object each pixel sees, from the `object` AOV)", ge=0,
                            le=2**31 - 1)
    instances: Optional[list[Matrix4]] = param(None, "the object placed many times (Blender's instances, a "
                                               "Geometry Nodes scatter): one 4x4 object -> world matrix a "
                                               "placement (16 numbers, row-major), each applied after "
                                               "`transform` (world = instance x transform); the placements "
                                               "share everything else; null: placed once, by `transform`",
                                               kind="matrices", le=MAX_INSTANCES)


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
