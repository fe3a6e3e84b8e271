"""Image files through OpenImageIO: linear float EXR, sRGB PNG, texture input.

Output is written atomically (temporary file + rename) with metadata (spp,
integrator, render time, scene hash).  PNG uses the exact sRGB transfer
function (IEC 61966-2-1), not a 2.2 gamma.
"""
from __future__ import annotations

import os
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
    decode = colorspace == "srgb" or (colorspace == "auto" and (not is_float or "srgb" in cs) and "linear" not in cs)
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


def write_png(path: str, image: np.ndarray, metadata: Optional[Mapping[str, Any]] = None) -> None:
    """8-bit sRGB PNG of a linear image (clipped to [0, 1])."""
    oiio = _oiio()
    _write(path, to_srgb8(image), oiio.UINT8, metadata)


def write_image(path: str, image: np.ndarray, metadata: Optional[Mapping[str, Any]] = None) -> None:
    """Pick the encoding from the extension: .exr (linear float), .png/.jpg (sRGB 8-bit)."""
    ext = os.path.splitext(path)[1].lower()
    if ext in (".exr", ".hdr", ".tif", ".tiff"):
        write_exr(path, image, metadata)
    elif ext in (".png", ".jpg", ".jpeg"):
        write_png(path, image, metadata)
    else:
        raise ImageError(f"{path}: unsupported output extension {ext!r} (use .exr, .png or .jpg)")
