"""Cameras of the scene format: perspective (pinhole or thin lens), orthographic and panoramic
(Cycles' projections), and the view geometry they share."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Union

import numpy as np

from .fields import Vec2, Vec3, param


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
    far_clip: float = param(0.0, "eye rays end at this distance along the view axis (beyond it: the background; "
                            "Blender's Clip End, Mitsuba's far_clip); 0: never", unit="m", ge=0.0)
    shift: Vec2 = param((0.0, 0.0), "lens shift (off-axis view): the view moves right and up by these fractions "
                                     "of its full extent along fov_axis (Blender's shift_x, shift_y)")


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
    far_clip: float = param(0.0, "rays end this far along the view direction; 0: never", unit="m", ge=0.0)
    shift: Vec2 = param((0.0, 0.0), "lens shift: the view moves right and up by these fractions of its full "
                                     "extent along fov_axis (Blender's shift_x, shift_y)")


@dataclass
class PanoramicCamera:
    """A panoramic camera: Cycles' projections of the whole view around `position`
    (intern/cycles/kernel/camera/projection.h), so a Blender panoramic camera renders as in Cycles.

    The image point (s, t) in [0, 1]^2 (left to right, bottom to top) maps to a direction in the
    frame (forward w, right u, up v) of camera_basis:
    - equirectangular: longitude mix(longitude, s) turning right from w, latitude mix(latitude, t);
    - fisheye_equidistant: the angle from w grows linearly to fisheye_fov / 2 at the ellipse that
      fills the image;
    - fisheye_equisolid: r = 2 fisheye_lens sin(theta / 2) on a sensor of sensor_size (mm) along
      fov_axis, cut at fisheye_fov;
    - fisheye_lens_polynomial: theta = -(k0 + k1 r + ... + k4 r^4) with r in mm on that sensor, cut
      at fisheye_fov;
    - mirrorball: the view in a mirror ball (Cycles' own orientation);
    - equiangular_cubemap_face: one face of an equi-angular cube map (90 degrees each way);
    - central_cylindrical: angle mix(cylinder_angle, s) turning right, height mix(cylinder_height, t)
      over cylinder_radius.
    Points outside a projection's image have no ray: black and transparent, as in Cycles.
    """
    type: Literal["panoramic"] = param("panoramic", "camera kind")
    position: Vec3 = param((0.0, -5.0, 1.0), "eye position e", unit="m")
    look_at: Vec3 = param((0.0, 0.0, 0.0), "point the camera looks at", unit="m")
    up: Vec3 = param((0.0, 0.0, 1.0), "up hint; must not be parallel to the view direction")
    projection: Literal["equirectangular", "equiangular_cubemap_face", "mirrorball", "fisheye_equidistant",
                        "fisheye_equisolid", "fisheye_lens_polynomial", "central_cylindrical"] = param(
        "equirectangular", "the projection (Cycles' panorama types)")
    longitude: Vec2 = param((-180.0, 180.0), "equirectangular: longitude at the image's left and right edges",
                            unit="deg")
    latitude: Vec2 = param((-90.0, 90.0), "equirectangular: latitude at the image's bottom and top edges", unit="deg")
    fisheye_fov: float = param(180.0, "fisheyes: field of view (the image circle's diameter)", unit="deg",
                               gt=0.0, le=360.0)
    fisheye_lens: float = param(10.5, "fisheye_equisolid: focal length", unit="mm", gt=0.0)
    sensor_size: float = param(36.0, "fisheye_equisolid, fisheye_lens_polynomial: sensor size along fov_axis",
                               unit="mm", gt=0.0)
    fov_axis: Literal["x", "y", "larger", "smaller"] = param(
        "larger", "image axis that sensor_size spans (Blender's sensor fit)")
    polynomial: tuple[float, float, float, float, float] = param(
        (-1.1735143743862864e-05, -0.019988736137747765, -3.3525323033245513e-06, 3.0992753181635635e-06,
         -2.60646473293491e-08), "fisheye_lens_polynomial: k0..k4 (radians, r in mm; Blender's defaults)")
    cylinder_angle: Vec2 = param((-180.0, 180.0), "central_cylindrical: angle at the image's left and right edges",
                                 unit="deg")
    cylinder_height: Vec2 = param((-1.0, 1.0), "central_cylindrical: height at the image's bottom and top edges",
                                  unit="m")
    cylinder_radius: float = param(1.0, "central_cylindrical: the cylinder's radius (heights are over it)",
                                   unit="m", gt=0.0)
    near_clip: float = param(0.0, "eye rays start this far along the ray", unit="m", ge=0.0)
    far_clip: float = param(0.0, "eye rays end this far along the ray; 0: never", unit="m", ge=0.0)


Camera = Union[PerspectiveCamera, OrthographicCamera, PanoramicCamera]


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


def fitted_axis(fov_axis: str, width: int, height: int) -> str:
    """The image axis (x or y) that fov_axis names for a width x height image."""
    if fov_axis == "larger":
        return "x" if width >= height else "y"
    if fov_axis == "smaller":
        return "x" if width <= height else "y"
    return fov_axis


def half_extents(fov_axis: str, width: int, height: int, extent: float) -> tuple[float, float]:
    """Half extents (x, y) of the view for `extent` spanning `fov_axis`."""
    aspect = height / width
    if fitted_axis(fov_axis, width, height) == "x":
        return extent, extent * aspect
    return extent / aspect, extent


def tan_half(fov_deg: float) -> float:
    return math.tan(math.radians(fov_deg) / 2.0)
