"""Render settings of the scene format: image size, samples, integrator, sampler, filter, film."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Optional

from .fields import param


# --------------------------------------------------------------------------- render settings

@dataclass
class ColorManagement:
    """How an 8-bit image (PNG, JPEG) is encoded from the linear render: Blender's Color Management,
    applied as Blender applies it when it saves a render (the linear image times 2^exposure, the look,
    the display's view transform, then the encoded values to the power 1 / gamma).  The Standard view
    with no look is the sRGB curve and needs nothing more; any other view or look needs Blender's
    OpenColorIO configuration (tracer.imageio.ocio_config: $TRACER_OCIO, the bpy package's, or $OCIO).
    EXR output stays linear."""
    display: str = param("sRGB", "display device (Blender's Display Device)")
    view: str = param("Standard", "view transform (Blender's: Standard, AgX, Filmic, Khronos PBR Neutral, ...)")
    look: str = param("None", "look, by Blender's name (e.g. 'AgX - Punchy'); None for none")
    exposure: float = param(0.0, "exposure: the linear image is scaled by 2^exposure", unit="stops", ge=-32.0,
                            le=32.0)
    gamma: float = param(1.0, "gamma: the display-encoded values are raised to 1 / gamma", gt=0.0, le=5.0)
    config: str = param("", "the OpenColorIO configuration file these names come from (the Blender exporter "
                        "records Blender's); empty or missing: tracer.imageio.ocio_config's search")


@dataclass
class RenderSettings:
    """How to render; every field can be overridden on the command line."""
    width: int = param(640, "image width", unit="px", ge=1, le=65536)
    height: int = param(480, "image height", unit="px", ge=1, le=65536)
    spp: int = param(16, "samples per pixel", ge=1, le=1 << 24)
    integrator: Literal["raycast", "whitted", "path"] = param(
        "whitted", "rendering algorithm; path needs physically based materials and lights")
    max_depth: int = param(8, "whitted: maximum recursive bounces after the eye ray; path: Mitsuba's "
                           "max_depth (1: emitters only, 2: direct light, ...)", ge=0, le=1024)
    rr_depth: int = param(5, "path: Russian roulette from this depth on (Mitsuba's rr_depth; set above "
                          "max_depth to turn it off)", ge=1, le=1 << 20)
    min_contribution: float = param(1e-3, "stop a ray branch once its weight is at most this", ge=0.0)
    diffuse_bounces: int = param(-1, "path: at most this many diffuse bounces (Cycles' Light Paths > Max Bounces > "
                                 "Diffuse; -1: no limit but max_depth)", ge=-1, le=1 << 20)
    glossy_bounces: int = param(-1, "path: at most this many glossy (reflection) bounces (-1: no limit)", ge=-1,
                                le=1 << 20)
    transmission_bounces: int = param(-1, "path: at most this many refractions (-1: no limit)", ge=-1, le=1 << 20)
    transparent_bounces: int = param(-1, "path: at most this many passes through a mask (-1: no limit)", ge=-1,
                                     le=1 << 20)
    clamp_direct: float = param(0.0, "path: clamp each contribution of light reaching the camera directly or "
                                "after one bounce to this sum of its channels (Cycles' Clamping > Direct Light; "
                                "0: off; biased)", ge=0.0)
    clamp_indirect: float = param(0.0, "path: the same clamp for light after more bounces (Cycles' Clamping > "
                                  "Indirect Light; 0: off)", ge=0.0)
    transparent_shadows: bool = param(False, "path: shadow rays pass masks, their light scaled by 1 - opacity "
                                      "(Cycles' transparent shadows; the Blender exporter's choice); false: a mask "
                                      "blocks them, as in Mitsuba")
    seed: int = param(0, "random seed; the image is a function of it", ge=0, le=2**63 - 1)
    sampler: Literal["stratified", "independent", "sobol"] = param(
        "stratified", "stratified: correlated multi-jittered samples (one per cell and per 1/N strip of each "
        "axis) for the pixel, lens and light, and the light and BSDF samples and the roulette of every bounce (path) "
        "or of direct light on physically based surfaces (whitted); sobol: the same dimensions as Owen-scrambled "
        "Sobol' (0, 2) pairs, shuffled per pixel and pair (Burley 2020; Mitsuba's ldsampler is a (0, 2)-sequence "
        "too); independent: i.i.d. uniform samples (for statistical tests against references)")
    pixel_filter: Literal["box", "tent", "gaussian", "mitchell", "catmullrom", "lanczos", "blackman_harris"] = param(
        "box", "the pixel reconstruction filter, separable: box, each pixel averages its own area; tent (radius "
        "filter_radius), gaussian (Mitsuba's, stddev filter_stddev, cut off at 4 stddev and shifted to reach 0 "
        "there), mitchell (Mitchell-Netravali, B filter_b, C filter_c, radius 2), catmullrom (radius 2), lanczos "
        "(filter_lobes lobes, radius the same), as Mitsuba 3's rfilters; blackman_harris, Cycles' window over "
        "[-filter_radius, filter_radius] (Blender's Pixel Filter width)")
    filter_stddev: float = param(0.5, "gaussian: standard deviation", unit="px", gt=0.0, le=4.0)
    filter_radius: float = param(1.0, "tent and blackman_harris: the filter's radius", unit="px", gt=0.0, le=16.0)
    filter_lobes: int = param(3, "lanczos: the number of lobes (its radius in pixels)", ge=1, le=16)
    filter_b: float = param(1.0 / 3.0, "mitchell: the B parameter", ge=-10.0, le=10.0)
    filter_c: float = param(1.0 / 3.0, "mitchell: the C parameter", ge=-10.0, le=10.0)
    film: Literal["splat", "importance"] = param(
        "splat", "how a sample reaches the pixels, for filters other than the box: splat, taken uniformly over "
        "its pixel and added with its filter weight to every pixel within the radius, each pixel dividing by "
        "its summed weights (Mitsuba's film); importance, its place drawn from the filter around its own "
        "pixel's centre, counting there only (Cycles' and pbrt-v4's; pixels independent: adaptive sampling "
        "uses it).  The same image in expectation; splat's is less noisy per sample")
    denoise: bool = param(False, "denoise the final image with Intel Open Image Denoise, guided by the first hit's "
                          "albedo and normal (tracer.denoise; the CLI and the Blender engine apply it; biased, so "
                          "off for validation)")
    film_transparent: bool = param(False, "camera rays that escape see no background: black there, and the "
                                   "`alpha` AOV (the fraction of a pixel's camera rays that meet a surface) is 0 "
                                   "(Blender's Film > Transparent); the background still lights the scene")
    hide_emitters: bool = param(False, "path: camera rays collect no emission, the environment's or an emitter's "
                                "(Mitsuba's hide_emitters; the surfaces they hit still shade, the background still "
                                "lights the scene)")
    region: Optional[tuple[int, int, int, int]] = param(
        None, "render only this crop window (x0, y0, x1, y1) of the width x height image, x1 and y1 exclusive, "
        "row 0 at the top: the image is the window's size, its pixels those of the full render (Mitsuba's film "
        "crop_offset / crop_width / crop_height)")
    color_management: ColorManagement = param(ColorManagement(), "how PNG and JPEG output is encoded from the "
                                              "linear image (Blender's Color Management)")
