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


def block_means(img: np.ndarray, b: int = 4) -> np.ndarray:
    """The image's colour averaged over b x b blocks (the rows and columns that do not fill a block
    left out)."""
    h, w = img.shape[0] // b * b, img.shape[1] // b * b
    return img[:h, :w, :3].reshape(h // b, b, w // b, b, 3).mean((1, 3))


def same_blocks(renders_a, renders_b, b: int = 8) -> tuple[float, float]:
    """Welch's t-test that two sets of independent renders have the same expectation, on their
    b x b block means and their image means: (the smallest p over them, the Sidak-corrected 1 %
    level); the variances come from the renders themselves, hence Student's t with
    Welch-Satterthwaite's degrees of freedom."""
    from scipy import stats
    a = np.stack([block_means(x, b) for x in renders_a]).reshape(len(renders_a), -1)
    c = np.stack([block_means(x, b) for x in renders_b]).reshape(len(renders_b), -1)
    a, c = np.column_stack([a, a.mean(1)]), np.column_stack([c, c.mean(1)])
    na, nc = len(a), len(c)
    va, vc = a.var(0, ddof=1) / na, c.var(0, ddof=1) / nc
    t = (a.mean(0) - c.mean(0)) / np.sqrt(va + vc)
    dof = (va + vc) ** 2 / (va ** 2 / (na - 1) + vc ** 2 / (nc - 1))
    p = 2 * stats.t.sf(np.abs(t), dof)
    return float(p.min()), 1 - (1 - 0.01) ** (1 / t.size)
