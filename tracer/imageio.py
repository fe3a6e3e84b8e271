"""Image files through OpenImageIO: linear float EXR, display-encoded PNG, texture input.

Output is written atomically (temporary file + rename) with metadata (spp,
integrator, render time, scene hash).  PNG and JPEG are encoded by the scene's colour
management (display_encode): by default the exact sRGB transfer function (IEC 61966-2-1, not a
2.2 gamma, Blender's Standard view); Blender's other views and looks (AgX, Filmic, ...) through
Blender's own OpenColorIO configuration, as Blender encodes a render it saves.
"""
from __future__ import annotations

import glob
import importlib.util
import os
import warnings
from typing import Any, Mapping, Optional

import numpy as np

from .atomic import atomic_path


class ImageError(ValueError):
    pass


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """Linear -> sRGB-encoded values in [0, 1] (exact piecewise curve)."""
    x = np.clip(np.nan_to_num(linear, nan=0.0, posinf=1.0, neginf=0.0), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def srgb_decode(encoded: np.ndarray) -> np.ndarray:
    """sRGB-encoded values in [0, 1] -> linear."""
    x = np.asarray(encoded, np.float64)
    return np.where(x <= 0.04045, x / 12.92, np.power((x + 0.055) / 1.055, 2.4))


def _oiio():
    import OpenImageIO as oiio
    return oiio


def _encoded_srgb(cs: str, is_float: bool) -> bool:
    """Whether pixels OpenImageIO labels with colour space cs hold the sRGB curve: a linear label
    (OpenImageIO 3's lin_srgb / lin_rec709 for Radiance HDR and EXR files, 'linear', scene_linear) says
    no, an sRGB one yes, and without either a byte image is sRGB, a float one linear."""
    linear = cs.startswith("lin") or "linear" in cs or cs in ("acescg", "aces2065-1")
    if linear:
        return False
    return "srgb" in cs or not is_float


def read_image(path: str, colorspace: str = "auto", allow_nonfinite: bool = False) -> np.ndarray:
    """Read an image as (H, W, 3) float32 linear RGB.  Non-finite pixels are an error unless
    allow_nonfinite (a depth AOV is +inf where the ray escapes)."""
    oiio = _oiio()
    if not os.path.exists(path):
        raise ImageError("file not found")
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise ImageError(f"cannot open image: {oiio.geterror() or 'unknown format'}")
    try:
        spec = inp.spec()
        if spec.width <= 0 or spec.height <= 0 or spec.nchannels <= 0:
            raise ImageError("image has no pixels")
        if spec.width * spec.height > (1 << 28):
            raise ImageError(f"image too large ({spec.width}x{spec.height})")
        px = inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
        if px is None:
            raise ImageError(f"cannot read pixels: {inp.geterror()}")
        cs = spec.get_string_attribute("oiio:ColorSpace", "").lower()
        is_float = spec.format.basetype in (oiio.FLOAT, oiio.HALF, oiio.DOUBLE)
    finally:
        inp.close()
    px = np.asarray(px, np.float32).reshape(spec.height, spec.width, spec.nchannels)
    if spec.nchannels >= 3:
        rgb = px[..., :3]
    else:
        rgb = np.repeat(px[..., :1], 3, axis=2)
    decode = colorspace == "srgb" or (colorspace == "auto" and _encoded_srgb(cs, is_float))
    if decode:
        rgb = srgb_decode(rgb)
    rgb = np.ascontiguousarray(rgb, np.float32)
    if not allow_nonfinite and not np.isfinite(rgb).all():
        raise ImageError("image has non-finite pixels")
    return rgb


def _write(path: str, pixels: np.ndarray, fmt: Any, metadata: Optional[Mapping[str, Any]],
           channel_names: Optional[list[str]] = None) -> None:
    oiio = _oiio()
    pixels = np.ascontiguousarray(pixels)
    h, w = pixels.shape[:2]
    c = 1 if pixels.ndim == 2 else pixels.shape[2]
    spec = oiio.ImageSpec(w, h, c, fmt)
    if channel_names:
        spec.channelnames = tuple(channel_names)
    spec.attribute("Software", "tracer")
    for k, v in (metadata or {}).items():
        if isinstance(v, bool):
            v = int(v)
        if isinstance(v, (int, np.integer)):
            spec.attribute(f"tracer:{k}", int(v))
        elif isinstance(v, (float, np.floating)):
            spec.attribute(f"tracer:{k}", float(v))
        else:
            spec.attribute(f"tracer:{k}", str(v))
    with atomic_path(path) as tmp:
        out = oiio.ImageOutput.create(tmp)
        if out is None:
            raise ImageError(f"{path}: no writer for this extension ({oiio.geterror()})")
        if not out.open(tmp, spec):
            raise ImageError(f"{path}: cannot write: {out.geterror()}")
        ok = out.write_image(pixels)
        out.close()
        if not ok:
            raise ImageError(f"{path}: write failed")


def write_exr(path: str, image: np.ndarray, metadata: Optional[Mapping[str, Any]] = None,
              channel_names: Optional[list[str]] = None) -> None:
    """Linear float32 OpenEXR."""
    oiio = _oiio()
    _write(path, np.asarray(image, np.float32), oiio.FLOAT, metadata, channel_names)


def to_srgb8(image: np.ndarray) -> np.ndarray:
    return (srgb_encode(np.asarray(image, np.float64)) * 255.0 + 0.5).astype(np.uint8)


def ocio_config() -> Optional[str]:
    """Blender's OpenColorIO configuration: $TRACER_OCIO, else the one the bpy package ships (found
    without importing bpy), else $OCIO; None when there is none."""
    p = os.environ.get("TRACER_OCIO")
    if p and os.path.isfile(p):
        return p
    spec = importlib.util.find_spec("bpy")
    for d in (spec.submodule_search_locations or []) if spec else []:
        hits = sorted(glob.glob(os.path.join(d, "*", "datafiles", "colormanagement", "config.ocio")))
        if hits:
            return hits[-1]
    p = os.environ.get("OCIO")
    return p if p and os.path.isfile(p) else None


def _is_plain_srgb(cm: Any) -> bool:
    return cm.display == "sRGB" and cm.view == "Standard" and cm.look in ("None", "")


def display_encode(image: np.ndarray, cm: Any = None, path: str = "") -> np.ndarray:
    """A linear RGB image as 8-bit display values by the colour management cm (the scene format's
    ColorManagement; None: plain sRGB), in Blender's order: times 2^exposure, the look, the display's
    view transform, the encoded values to the power 1 / gamma, rounded.  A view or look other than
    Standard / None without Blender's OCIO configuration is written as Standard, with a warning."""
    x = np.asarray(image, np.float64)
    if cm is None:
        return to_srgb8(x)
    x = x * 2.0 ** cm.exposure
    if _is_plain_srgb(cm):
        enc = srgb_encode(x)
    else:
        cfg = cm.config if cm.config and os.path.isfile(cm.config) else ocio_config()
        if cfg is None:
            warnings.warn(f"{path or 'image'}: render.color_management view {cm.view!r}, look {cm.look!r} need "
                          "Blender's OpenColorIO configuration (pip install bpy, or set TRACER_OCIO to its "
                          "config.ocio); written with the Standard view", stacklevel=2)
            enc = srgb_encode(x)
        else:
            enc = _ocio_display(x, cm, cfg, path)
    if cm.gamma != 1.0:
        enc = np.power(np.clip(enc, 0.0, 1.0), 1.0 / cm.gamma)
    return (np.clip(np.nan_to_num(enc, nan=0.0), 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def _ocio_display(x: np.ndarray, cm: Any, cfg: str, path: str) -> np.ndarray:
    """Blender's look (in its own process space) and view transform of the scene-linear image x,
    through OpenImageIO's OpenColorIO with Blender's configuration cfg."""
    oiio = _oiio()
    conf = oiio.ColorConfig(cfg)
    where = f"{path or 'image'}: render.color_management"
    if cm.display not in conf.getDisplayNames():
        raise ImageError(f"{where}.display: {cm.display!r} is not a display of {cfg} "
                         f"(displays: {', '.join(conf.getDisplayNames())})")
    if cm.view not in conf.getViewNames(cm.display):
        raise ImageError(f"{where}.view: {cm.view!r} is not a view of display {cm.display!r} in {cfg} "
                         f"(views: {', '.join(conf.getViewNames(cm.display))})")
    linear = "scene_linear"
    h, w = x.shape[:2]
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, 3, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(), np.ascontiguousarray(np.nan_to_num(x[..., :3], nan=0.0), np.float32))
    if cm.look not in ("None", ""):
        if cm.look not in conf.getLookNames():
            raise ImageError(f"{where}.look: {cm.look!r} is not a look of {cfg}")
        buf = oiio.ImageBufAlgo.ociolook(buf, cm.look, linear, linear, colorconfig=cfg)
    out = oiio.ImageBufAlgo.ociodisplay(buf, cm.display, cm.view, fromspace=linear, colorconfig=cfg)
    if out.has_error:
        raise ImageError(f"{where}: OpenColorIO failed: {out.geterror()}")
    return out.get_pixels(oiio.FLOAT).astype(np.float64)


def write_png(path: str, image: np.ndarray, metadata: Optional[Mapping[str, Any]] = None,
              color_management: Any = None) -> None:
    """8-bit PNG (or JPEG) of a linear image, encoded by color_management (display_encode;
    None: the sRGB curve)."""
    oiio = _oiio()
    _write(path, display_encode(image, color_management, path), oiio.UINT8, metadata)


def write_image(path: str, image: np.ndarray, metadata: Optional[Mapping[str, Any]] = None,
                color_management: Any = None) -> None:
    """Pick the encoding from the extension: .exr (linear float), .png/.jpg (8-bit, encoded by
    color_management: the scene's render.color_management, None for plain sRGB)."""
    ext = os.path.splitext(path)[1].lower()
    if ext in (".exr", ".hdr", ".tif", ".tiff"):
        write_exr(path, image, metadata)
    elif ext in (".png", ".jpg", ".jpeg"):
        write_png(path, image, metadata, color_management)
    else:
        raise ImageError(f"{path}: unsupported output extension {ext!r} (use .exr, .png or .jpg)")
