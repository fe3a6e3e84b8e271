"""Lights of the scene format: point, spot, directional, rectangle, sphere, projector (area
emitters are objects: types.py)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Optional, Union

from .fields import Color, Vec3, param
from .textures import Texture


# --------------------------------------------------------------------------- lights

Falloff = Literal["inverse_square", "none"]


@dataclass
class PointLight:
    """Point light: intensity E = color * intensity / r^2 (or without the 1/r^2)."""
    type: Literal["point"] = param("point", "light kind")
    position: Vec3 = param((0.0, 0.0, 5.0), "position", unit="m")
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "intensity (W/sr with inverse_square falloff)", ge=0.0, le=1e30)
    falloff: Falloff = param("inverse_square", "distance falloff")


@dataclass
class SpotLight:
    """Spot light with Mitsuba's conventions: cutoff_angle is the cone's half angle; full
    intensity inside beam_width, falling linearly in angle to zero at cutoff_angle.  With
    edge = "cycles", Blender's instead: smoothstep((cos theta - cos cutoff) / ((1 - cos cutoff)
    blend)), from zero at the cutoff to full intensity (beam_width unused)."""
    type: Literal["spot"] = param("spot", "light kind")
    position: Vec3 = param((0.0, 0.0, 5.0), "position", unit="m")
    look_at: Vec3 = param((0.0, 0.0, 0.0), "point on the cone's axis", unit="m")
    cutoff_angle: float = param(20.0, "half angle of the cone", unit="deg", gt=0.0, le=90.0)
    beam_width: Optional[float] = param(None, "half angle of full intensity (default 3/4 cutoff_angle)",
                                        unit="deg", ge=0.0)
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "on-axis intensity (W/sr with inverse_square falloff)", ge=0.0, le=1e30)
    falloff: Falloff = param("inverse_square", "distance falloff")
    texture: Optional[Texture] = param(None, "modulates the beam: the value at u = 1/2 + x / (2 z tan cutoff), "
                                       "v likewise in y (v = 0 the image's top row; Mitsuba's spot texture)")
    up: Vec3 = param((0.0, 0.0, 1.0), "up direction of the texture (with a texture)")
    edge: Literal["mitsuba", "cycles"] = param("mitsuba", "the cone's edge: Mitsuba's linear ramp in angle "
                                               "over [beam_width, cutoff_angle], or Cycles' smoothstep in cosine")
    blend: float = param(0.15, "edge = cycles: Blender's Spot Blend, the ramp's share of 1 - cos cutoff",
                         ge=0.0, le=1.0)


@dataclass
class DirectionalLight:
    """Distant light; `direction` is the direction the light travels (Mitsuba)."""
    type: Literal["directional"] = param("directional", "light kind")
    direction: Vec3 = param((0.0, 0.0, -1.0), "direction of travel (normalised on load)", nonzero=True)
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    irradiance: float = param(1.0, "irradiance on a surface facing the light (W/m^2)", ge=0.0, le=1e30)
    angle: float = param(0.0, "angular diameter of the disk the light comes from (Blender's sun Angle): soft "
                         "shadows, the same irradiance; 0: a delta light", unit="deg", ge=0.0, le=90.0)


@dataclass
class RectLight:
    """Parallelogram area light corner + a edge_u + b edge_v, sampled uniformly for soft
    shadows (the business card's jittered light); each sample acts as a point light."""
    type: Literal["rect"] = param("rect", "light kind")
    corner: Vec3 = param((-0.5, -0.5, 5.0), "one corner", unit="m")
    edge_u: Vec3 = param((1.0, 0.0, 0.0), "first edge", unit="m")
    edge_v: Vec3 = param((0.0, 1.0, 0.0), "second edge", unit="m")
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "intensity of each sample point", ge=0.0, le=1e30)
    falloff: Falloff = param("inverse_square", "distance falloff")
    samples: int = param(1, "shadow rays per shading point", ge=1, le=4096)


@dataclass
class SphereLight:
    """Spherical area light, sampled on the disk it presents to the shading point."""
    type: Literal["sphere"] = param("sphere", "light kind")
    center: Vec3 = param((0.0, 0.0, 5.0), "centre", unit="m")
    radius: float = param(0.5, "radius", unit="m", ge=0.0)
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "intensity of each sample point", ge=0.0, le=1e30)
    falloff: Falloff = param("inverse_square", "distance falloff")
    samples: int = param(1, "shadow rays per shading point", ge=1, le=4096)


@dataclass
class ProjectorLight:
    """A projector (Mitsuba's `projector`, a reversed perspective camera): from `position`
    looking at `look_at` with `up`, an image of horizontal field of view `fov` (its height by
    `aspect`) is projected; the intensity toward image point (u, v) is
    pi * irradiance(u, v) * color * intensity / cos^3(theta), so a facing plane one unit away
    receives pi * irradiance (Mitsuba's scale, measured)."""
    type: Literal["projector"] = param("projector", "light kind")
    position: Vec3 = param((0.0, 0.0, 5.0), "position", unit="m")
    look_at: Vec3 = param((0.0, 0.0, 0.0), "point the projector aims at", unit="m")
    up: Vec3 = param((0.0, 1.0, 0.0), "up direction of the image")
    fov: float = param(90.0, "horizontal field of view", unit="deg", gt=0.0, lt=180.0)
    aspect: float = param(1.0, "image width / height", gt=0.0)
    irradiance: Union[Color, Texture] = param((1.0, 1.0, 1.0), "the projected image (RGB or a texture)", kind="color")
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "scale", ge=0.0, le=1e30)
    falloff: Falloff = param("inverse_square", "distance falloff")


Light = Union[PointLight, SpotLight, DirectionalLight, RectLight, SphereLight, ProjectorLight]
