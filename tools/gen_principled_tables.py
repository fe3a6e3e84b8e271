"""Generate tracer/csrc/materials/blender_principled_tables.h: the GGX albedo tables Blender's
Principled BSDF needs (materials/blender_principled.c), integrated here from their definitions.

Cycles ships precomputed tables of the same quantities (intern/cycles/scene/shader.tables);
these are ours, computed from the definitions below by a stratified quadrature over the visible
normals of the viewing direction (64 x 64 midpoints per cell), on the grids Cycles uses
(roughness r = sqrt(alpha), cos theta of the viewer mu, and z = sqrt(|eta - 1| / (eta + 1)),
each axis 1e-4 .. 1 in equal steps; z clipped to 0.99):

  ggx_E[r][mu]          albedo of a white GGX reflection, height-correlated Smith masking:
                        E = E_h[G2(wi, wr) / G1(wi)] over the visible normals h of wi (wr the
                        reflection of wi about h; 0 where wr is below the horizon)
  ggx_Eavg[r]           2 int E mu dmu
  ggx_glass_E[z][r][mu] albedo of a GGX glass interface (reflection F and transmission 1 - F,
                        counted as energy), eta > 1 (entering) ...
  ggx_glass_inv_E       ... and 1 / eta (leaving)
  ggx_glass_Eavg[z][r], ggx_glass_inv_Eavg[z][r]   their 2 int E mu dmu
  ggx_ior_s[z][r][mu]   the mean over the visible normals (with wr above the horizon) of
                        (F(wi.h) - F0) / (1 - F0), F the exact dielectric Fresnel term: the
                        Principled layering's interpolation factor between F0 and 1
  ggx_schlick5_s[r][mu] the same mean of (1 - wi.h)^5 (the metallic lobe's)

Run `python tools/gen_principled_tables.py` to rewrite the header; tests/test_blender_principled.py
recomputes cells and checks them against it.
"""
from __future__ import annotations

import os
import sys

import numpy as np

N_STRAT = 64
HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "tracer", "csrc", "materials", "blender_principled_tables.h")


def axis(n: int) -> np.ndarray:
    return np.linspace(1e-4, 1.0, n)


def eta_of_z(z: float) -> float:
    """The index whose normal-incidence reflectance is z^4 (z^2 = (eta - 1) / (eta + 1))."""
    z2 = float(np.clip(z, 1e-4, 0.99)) ** 2
    return (1.0 + z2) / (1.0 - z2)


def _lambda(cz: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    c2 = np.clip(cz * cz, 1e-12, 1.0)
    return 0.5 * (np.sqrt(1.0 + alpha * alpha * (1.0 - c2) / c2) - 1.0)


def _fresnel(c: np.ndarray, eta: float) -> np.ndarray:
    """Exact dielectric Fresnel reflectance for the cosine c > 0 on the incident side, eta = n_t / n_i."""
    g2 = eta * eta - 1.0 + c * c
    g = np.sqrt(np.maximum(g2, 0.0))
    a = (g - c) / (g + c)
    b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0)
    return np.where(g2 > 0.0, 0.5 * a * a * (1.0 + b * b), 1.0)


def _samples(r: np.ndarray, mu: np.ndarray):
    """The visible normals of wi = (sqrt(1 - mu^2), 0, mu) for GGX of alpha = r^2: arrays of
    shape (cells, N_STRAT^2) for every (r, mu) pair (broadcast), Heitz 2018."""
    u = (np.arange(N_STRAT) + 0.5) / N_STRAT
    u1, u2 = [a.ravel() for a in np.meshgrid(u, u, indexing="ij")]
    alpha = np.maximum(r * r, 1e-8)[:, None]
    mu = mu[:, None]
    wi = np.stack(np.broadcast_arrays(np.sqrt(1.0 - mu * mu), 0.0 * mu, mu), -1)
    vh = np.stack(np.broadcast_arrays(alpha * wi[..., 0], alpha * wi[..., 1], wi[..., 2]), -1)
    vh /= np.linalg.norm(vh, axis=-1, keepdims=True)
    lensq = vh[..., 0] ** 2 + vh[..., 1] ** 2
    inv = np.where(lensq > 1e-14, 1.0 / np.sqrt(np.maximum(lensq, 1e-300)), 0.0)
    T1 = np.stack([np.where(lensq > 1e-14, -vh[..., 1] * inv, 1.0), np.where(lensq > 1e-14, vh[..., 0] * inv, 0.0),
                   np.zeros_like(lensq)], -1)
    T2 = np.cross(vh, T1)
    rr, phi = np.sqrt(u1), 2.0 * np.pi * u2
    t1, t2 = rr * np.cos(phi), rr * np.sin(phi)
    s = 0.5 * (1.0 + vh[..., 2])
    t2 = (1.0 - s) * np.sqrt(np.maximum(1.0 - t1 * t1, 0.0)) + s * t2
    t3 = np.sqrt(np.maximum(1.0 - t1 * t1 - t2 * t2, 0.0))
    nh = t1[..., None] * T1 + t2[..., None] * T2 + t3[..., None] * vh
    h = np.stack([alpha * nh[..., 0], alpha * nh[..., 1], np.maximum(nh[..., 2], 0.0)], -1)
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    return wi, h, alpha


def _reflect(wi, h):
    c = np.sum(wi * h, -1, keepdims=True)
    return 2.0 * c * h - wi, c[..., 0]


def ggx_E(r: np.ndarray, mu: np.ndarray) -> np.ndarray:
    wi, h, alpha = _samples(r, mu)
    wr, _ = _reflect(wi, h)
    li = _lambda(wi[..., 2], alpha)
    w = np.where(wr[..., 2] > 0.0, (1.0 + li) / (1.0 + li + _lambda(wr[..., 2], alpha)), 0.0)
    return w.mean(-1)


def glass_E(r: np.ndarray, mu: np.ndarray, eta: float) -> np.ndarray:
    wi, h, alpha = _samples(r, mu)
    wr, c = _reflect(wi, h)
    li = _lambda(wi[..., 2], alpha)
    F = _fresnel(c, eta)
    w = np.where(wr[..., 2] > 0.0, F * (1.0 + li) / (1.0 + li + _lambda(wr[..., 2], alpha)), 0.0)
    ct2 = 1.0 - (1.0 - c * c) / (eta * eta)
    ct = np.sqrt(np.maximum(ct2, 0.0))
    wt = -wi / eta + ((c / eta) - ct)[..., None] * h
    ok = (ct2 > 0.0) & (wt[..., 2] < 0.0)
    w += np.where(ok, (1.0 - F) * (1.0 + li) / (1.0 + li + _lambda(wt[..., 2], alpha)), 0.0)
    return w.mean(-1)


def _mean_valid(wi, h, value):
    wr, _ = _reflect(wi, h)
    ok = wr[..., 2] > 0.0
    n = ok.sum(-1)
    return np.where(n > 0, np.where(ok, value, 0.0).sum(-1) / np.maximum(n, 1), 0.0)


def ior_s(r: np.ndarray, mu: np.ndarray, eta: float) -> np.ndarray:
    wi, h, _ = _samples(r, mu)
    c = np.sum(wi * h, -1)
    f0 = ((eta - 1.0) / (eta + 1.0)) ** 2
    return np.clip(_mean_valid(wi, h, (_fresnel(c, eta) - f0) / (1.0 - f0)), 0.0, 1.0)


def schlick5_s(r: np.ndarray, mu: np.ndarray) -> np.ndarray:
    wi, h, _ = _samples(r, mu)
    c = np.clip(np.sum(wi * h, -1), 0.0, 1.0)
    return np.clip(_mean_valid(wi, h, (1.0 - c) ** 5), 0.0, 1.0)


def _grid(f, nr: int, nmu: int, *extra) -> np.ndarray:
    """f over the (r, mu) grid, rows r, columns mu."""
    R, M = np.meshgrid(axis(nr), axis(nmu), indexing="ij")
    return np.clip(f(R.ravel(), M.ravel(), *extra).reshape(nr, nmu), 0.0, 1.0)


def _avg(f, nr: int, *extra) -> np.ndarray:
    """2 int_0^1 f(r, mu) mu dmu per r, midpoints in mu (64 of them)."""
    m = (np.arange(64) + 0.5) / 64
    R, M = np.meshgrid(axis(nr), m, indexing="ij")
    v = f(R.ravel(), M.ravel(), *extra).reshape(nr, 64)
    return np.clip(2.0 * (v * m).mean(-1), 0.0, 1.0)


def tables() -> dict[str, np.ndarray]:
    z = axis(16)
    return {
        "ggx_E": _grid(ggx_E, 32, 32),
        "ggx_Eavg": _avg(ggx_E, 32),
        "ggx_glass_E": np.stack([_grid(glass_E, 16, 16, eta_of_z(zz)) for zz in z]),
        "ggx_glass_Eavg": np.stack([_avg(glass_E, 16, eta_of_z(zz)) for zz in z]),
        "ggx_glass_inv_E": np.stack([_grid(glass_E, 16, 16, 1.0 / eta_of_z(zz)) for zz in z]),
        "ggx_glass_inv_Eavg": np.stack([_avg(glass_E, 16, 1.0 / eta_of_z(zz)) for zz in z]),
        "ggx_ior_s": np.stack([_grid(ior_s, 16, 16, eta_of_z(zz)) for zz in z]),
        "ggx_schlick5_s": _grid(schlick5_s, 16, 16),
    }


def _literal(v: float) -> str:
    s = f"{v if abs(v) >= 1e-30 else 0.0:.6g}"
    return s + ("f" if ("." in s or "e" in s) else ".0f")


def header(t: dict[str, np.ndarray]) -> str:
    lines = ["/* blender_principled_tables.h: generated by tools/gen_principled_tables.py (its docstring",
             " * defines every table); do not edit.  Layout: the last index runs fastest, in the order the",
             " * dimensions are named there. */",
             "#ifndef TR_BLENDER_PRINCIPLED_TABLES_H", "#define TR_BLENDER_PRINCIPLED_TABLES_H", ""]
    for name, a in t.items():
        dims = " * ".join(str(d) for d in a.shape)
        lines.append(f"static const float tr_bp_{name}[{dims}] = {{")
        flat = [_literal(v) for v in a.ravel()]
        for i in range(0, len(flat), 8):
            lines.append("    " + ", ".join(flat[i:i + 8]) + ",")
        lines.append("};")
    lines += ["", "#endif", ""]
    # the nested braces C wants for multi-dimensional arrays are optional for flat initialisers
    return "\n".join(lines)


def main() -> int:
    with open(OUT, "w") as f:
        f.write(header(tables()))
    print("wrote", os.path.relpath(OUT))
    return 0


if __name__ == "__main__":
    sys.exit(main())
