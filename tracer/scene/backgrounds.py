"""Backgrounds of the scene format: what escaping rays see (constant, sky, environment map)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Optional, Union

import numpy as np

from .fields import Color, IDENTITY, Matrix4, param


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
    """Equirectangular (latitude-longitude) environment image, importance-sampled by the
    path tracer.  The direction d is looked up in the map's frame l = R^T d, where
    R = to_world (its rotation part) times the rotation about +Z, in one of two layouts:
    `blender`, Z up as Blender's world texture (u = 0.5 - atan2(l.y, l.x)/2pi,
    v = 0.5 + asin(l.z)/pi, top row = zenith, bilinear between texel centres), or
    `mitsuba`, Y up as Mitsuba 3's envmap (u = atan2(l.x, -l.z)/2pi, v = acos(l.y)/pi,
    top row = zenith, texel centres along u but rows at v = j/(H-1), as Mitsuba
    interpolates)."""
    type: Literal["envmap"] = param("envmap", "background kind")
    file: str = param("", "image path, relative to the scene file")
    strength: float = param(1.0, "multiplier", ge=0.0)
    rotation: float = param(0.0, "rotation about +Z", unit="deg")
    layout: Literal["blender", "mitsuba"] = param("blender", "the map's axes and interpolation (see above)")
    to_world: Matrix4 = param(IDENTITY, "map -> world rotation, 16 numbers row-major (translation ignored)",
                              kind="matrix")
    pixels: Optional[np.ndarray] = field(default=None, repr=False, compare=False,
                                         metadata={"doc": "API only: in-memory linear RGB pixels", "api_only": True})


Background = Union[ConstantBackground, SkyBackground, EnvmapBackground]
