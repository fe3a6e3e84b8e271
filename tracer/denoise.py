"""Denoising a render with Intel Open Image Denoise (the `pyoidn` package), as Cycles feeds it:
the noisy image with the first hit's albedo and normal (the albedo and normal AOVs), HDR, the
auxiliary images first denoised on their own by OIDN (they carry the pixel filter's, the lens' and
the first bounce's noise) and then given as clean: OIDN's recommended prefiltering, Cycles'
"Accurate" prefilter (measured on the Cornell box at 4 and 16 spp: relMSE 0.0020 and 0.00053,
against 0.0032 and 0.00067 with the noisy auxiliaries and 0.0026 and 0.00076 from the colour alone).

    result = tracer.render(scene, spp=16, aovs=tracer.denoise.AOVS)
    clean = tracer.denoise.denoise(result)       # a RenderResult: image denoised, aovs["noisy"] the input

A render meant for the denoiser draws each sample's place from the pixel filter, counting in its
own pixel (RenderSettings.film = "importance", Cycles' way), not splatted: OIDN is trained on
pixels whose noise is independent, and a splatted sample's noise spreads over its neighbours
(measured on Blender's factory scene at 160x90, 16 spp: denoised relMSE 1.9e-4 from the
importance film, 2.8e-4 from the splatted one, though the splatted noisy image's error is half the
other's).  FILM says so; the CLI and the Blender engine render so when they denoise.

Denoising trades variance for bias: a denoised image is not an estimate whose error the
validation's statistics can judge, so validation renders leave it off (RenderSettings.denoise,
False by default; the Blender engine turns it on for F12 as Cycles does).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .result import RenderResult

AOVS = ("albedo", "normal")     # what denoise() reads beside the image
FILM = "importance"             # the film a render for the denoiser uses (the module text)
QUALITIES = ("high", "balanced", "fast")


def _oidn():
    try:
        import pyoidn
    except ImportError as e:
        raise ImportError("denoising needs Intel Open Image Denoise's Python binding: pip install pyoidn "
                          "(make setup installs it)") from e
    return pyoidn


def denoise_image(image: np.ndarray, albedo: np.ndarray | None = None, normal: np.ndarray | None = None,
                  quality: str = "high") -> np.ndarray:
    """The (H, W, 3) linear HDR image denoised, guided by the albedo and normal images when
    given (both or neither: OIDN's RT filter takes the normal only with the albedo)."""
    if quality not in QUALITIES:
        raise ValueError(f"denoise quality {quality!r}: one of {', '.join(QUALITIES)}")
    image = np.asarray(image, np.float32)
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"denoise: the image must be (H, W, 3), got {image.shape}")
    if (albedo is None) != (normal is None):
        raise ValueError("denoise: give the albedo and the normal together (or neither)")
    color = np.ascontiguousarray(np.where(np.isfinite(image), np.maximum(image, 0.0), 0.0), np.float32)
    aux = {}
    if albedo is not None:
        aux["albedo"] = np.ascontiguousarray(np.clip(np.nan_to_num(albedo), 0.0, 1.0), np.float32)
        aux["normal"] = np.ascontiguousarray(np.clip(np.nan_to_num(normal), -1.0, 1.0), np.float32)
        for k, a in aux.items():
            if a.shape != color.shape:
                raise ValueError(f"denoise: the {k} image is {a.shape}, the image {color.shape}")
    oidn = _oidn()
    h, w = color.shape[:2]
    f3 = oidn.OIDN_FORMAT_FLOAT3
    mode = {"high": oidn.OIDN_QUALITY_HIGH, "balanced": oidn.OIDN_QUALITY_BALANCED, "fast": oidn.OIDN_QUALITY_FAST}[quality]
    dev = oidn.Device()
    dev.commit()

    def run(images: dict, **flags) -> np.ndarray:
        f = oidn.Filter(dev, "RT")
        out = np.empty_like(color)
        try:
            for name, img in images.items():
                f.set_image(name, img, f3, w, h)
            f.set_image("output", out, f3, w, h)
            for k, v in flags.items():
                f.set_bool(k, v)
            f.set_quality(mode)
            f.commit()
            f.execute()
        finally:
            f.release()
        return out
    try:
        if aux:
            aux = {k: run({k: a}) for k, a in aux.items()}     # the prefilter: each on its own
            return run({"color": color, **aux}, hdr=True, cleanAux=True)
        return run({"color": color}, hdr=True)
    finally:
        dev.release()


def denoise(result: RenderResult, quality: str = "high") -> RenderResult:
    """The result with its image denoised (its albedo and normal AOVs guiding, where it has
    them) and the noisy image kept as aovs["noisy"]."""
    have = all(a in result.aovs for a in AOVS)
    img = denoise_image(result.image, result.aovs.get("albedo") if have else None,
                        result.aovs.get("normal") if have else None, quality)
    return replace(result, image=img, aovs={**result.aovs, "noisy": result.image})
