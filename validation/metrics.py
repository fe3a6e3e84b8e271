"""Image error metrics for the validation (every definition fixed and stated here).

  mse               mean over pixels and channels of (x - r)^2
  relmse            pbrt-v4's MRSE: mean of (x - r)^2 / (r + 0.01)^2 (epsilon 0.01)
  relmse_corrected  relmse with the reference's own variance of the mean subtracted from
                    each (x - r)^2 (E[(x - r^)^2] = (x - r)^2 + Var(r^)), so a noisy
                    reference does not count as our error
  mean_ratio        mean(x) / mean(r)
  flip              NVIDIA FLIP (flip-evaluator), HDR mode, default 67 pixels per degree
  ciede2000_mean / _p99
                    CIEDE2000 (colour-science) between the two images converted linear
                    sRGB -> XYZ -> CIELAB under D65, after dividing both by the reference's
                    99th-percentile luminance (Lab needs a white)
"""
from __future__ import annotations

import numpy as np

EPS_REL = 0.01


def metrics(x: np.ndarray, r: np.ndarray, var_r: np.ndarray | None = None) -> dict:
    x = np.asarray(x, np.float64)
    r = np.asarray(r, np.float64)
    d2 = (x - r) ** 2
    out = {"mse": float(d2.mean()), "relmse": float((d2 / (r + EPS_REL) ** 2).mean()),
           "mean_ratio": float(x.mean() / max(r.mean(), 1e-300))}
    if var_r is not None:
        out["relmse_corrected"] = float(((d2 - var_r) / (r + EPS_REL) ** 2).mean())
    try:
        import flip_evaluator as flip
        _, mean_flip, _ = flip.evaluate(r.astype(np.float32), x.astype(np.float32), "HDR")
        out["flip"] = float(mean_flip)
    except Exception as e:  # FLIP needs at least a few pixels; report why not
        out["flip"] = None
        out["flip_error"] = str(e)
    try:
        import colour
        M = colour.RGB_COLOURSPACES["sRGB"].matrix_RGB_to_XYZ   # linear Rec.709 primaries, D65 white
        lum = r @ M[1]
        white = max(float(np.percentile(lum, 99)), 1e-12)
        d65 = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
        lab_r = colour.XYZ_to_Lab((r / white) @ M.T, d65)
        lab_x = colour.XYZ_to_Lab((x / white) @ M.T, d65)
        de = colour.difference.delta_E_CIE2000(lab_r, lab_x)
        out["ciede2000_mean"] = float(np.mean(de))
        out["ciede2000_p99"] = float(np.percentile(de, 99))
    except Exception as e:
        out["ciede2000_mean"] = out["ciede2000_p99"] = None
        out["ciede2000_error"] = str(e)
    return out
