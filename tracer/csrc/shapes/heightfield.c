/* heightfield.c: ray marching of height fields (the lecture's castRay).
 *
 *   for (t = mint; t < maxt; t += delt)
 *       if (p.z < h(p.x, p.y)) return t - 0.5 delt;
 *
 * with the lecture's two optimisations, each switchable: interpolate between
 * the last two positions (the root of the line through the last two gaps
 * g = p.z - h), and a step that grows with the distance (adaptive:
 * delt_t = max(delt, k t)).  The ray is first clipped to the field's bounding
 * box.  A safe mode cannot miss a feature: the gap changes at most at the rate
 * |d.z| + L |d.xy| (L bounds |grad h|), so a step of |g| / that rate never
 * crosses the surface; it stops once |g| < eps(t).  Normals: the lecture's
 * central differences, n = (h(x-e,y) - h(x+e,y), h(x,y-e) - h(x,y+e), 2e).
 * Rays from below hit the underside (the field is two-sided).
 *
 * Skipping empty space (skip_empty, on by default): a min-max pyramid of the heights
 * (heightfield.h) is built once; before each sample the march asks it how far the ray
 * stays clear, on the side it started, of every cell it crosses (the highest level whose
 * cell is clear, cell after cell) and moves on without evaluating h there.  The fixed and
 * adaptive marches keep their own sequence of t (the skipped samples are stepped through
 * without evaluating h, the last one evaluated again when needed for interpolation), so
 * their hits are bit for bit the lecture's; the safe march jumps to the end of the clear
 * stretch, and a cell counts as clear only if the ray stays farther than the convergence
 * threshold from its bounds, so it stops where the march without the pyramid could.  The
 * safe march also steps by the slope bound of the finest cell it is in (kept by the pyramid)
 * while the step stays in that cell, and stretches its steps by the gap's slope over the last
 * one (over_relaxation), each stretched step checked the way Keinert et al. (2014) check
 * over-relaxed sphere tracing: the safe intervals about its two ends must meet.
 */
#include <stdlib.h>
#include <string.h>

#include "../heightfield.h"
#include "../march.h"

#include "../procedural.h"

/* level 0 of the pyramid: procedural fields have TR_HF_CELLS cells across the longer side;
 * grids one cell per grid cell, or per block of grid cells when they have more than
 * TR_HF_GRID_CELLS across */
#define TR_HF_CELLS 256
#define TR_HF_GRID_CELLS 512

double tr_heightfield_h(const tr_heightfield *hf, double x, double y) {
    switch (hf->source) {
        case TR_HF_GRID: {
            /* bilinear in the sample grid; samples sit at the corners of the covered area */
            double gx = (x / hf->size_x + 0.5) * (hf->nx - 1);
            double gy = (0.5 - y / hf->size_y) * (hf->ny - 1);
            gx = tr_clamp(gx, 0.0, hf->nx - 1);
            gy = tr_clamp(gy, 0.0, hf->ny - 1);
            int64_t ix = (int64_t)gx, iy = (int64_t)gy;
            if (ix > hf->nx - 2) ix = hf->nx - 2;
            if (iy > hf->ny - 2) iy = hf->ny - 2;
            if (ix < 0) ix = 0;
            if (iy < 0) iy = 0;
            double fx = gx - ix, fy = gy - iy;
            const float *r0 = hf->grid + iy * hf->nx, *r1 = r0 + (hf->ny > 1 ? hf->nx : 0);
            int64_t ix1 = hf->nx > 1 ? ix + 1 : ix;
            double v = (1 - fy) * ((1 - fx) * r0[ix] + fx * r0[ix1]) + fy * ((1 - fx) * r1[ix] + fx * r1[ix1]);
            return hf->offset + hf->height * v;
        }
        case TR_HF_FBM:
            return hf->offset + hf->height * tr_fbm2(x, y, hf->octaves, hf->frequency, hf->gain,
                                                     hf->lacunarity, hf->seed);
        case TR_HF_SINES:
            return hf->offset + hf->height * sin(hf->frequency * x) * sin(hf->frequency * y);
        default: return 0.0;
    }
}

void tr_heightfield_free(tr_heightfield *hf) {
    free(hf->owned);
    hf->owned = NULL;
    hf->grid = NULL;
    free(hf->pyramid.lohi);
    free(hf->pyramid.lip);
    memset(&hf->pyramid, 0, sizeof hf->pyramid);
}

/* A procedural field's height and gradient (the procedural sources only). */
static double height_grad(const tr_heightfield *hf, double x, double y, double *gx, double *gy) {
    if (hf->source == TR_HF_FBM) {
        double v = tr_fbm2_grad(x, y, hf->octaves, hf->frequency, hf->gain, hf->lacunarity, hf->seed, gx, gy);
        *gx *= hf->height;
        *gy *= hf->height;
        return hf->offset + hf->height * v;
    }
    double f = hf->frequency, sx = sin(f * x), sy = sin(f * y);
    *gx = hf->height * f * cos(f * x) * sy;
    *gy = hf->height * f * sx * cos(f * y);
    return hf->offset + hf->height * sx * sy;
}

/* A bound on the norm of a procedural field's Hessian (procedural.h; the sines' entries are
 * at most |height| f^2 each, Gershgorin: twice that). */
static double hessian_bound(const tr_heightfield *hf) {
    if (hf->source == TR_HF_FBM)
        return fabs(hf->height) * tr_fbm2_hessian_bound(hf->octaves, hf->frequency, hf->gain, hf->lacunarity);
    return 2.0 * fabs(hf->height) * hf->frequency * hf->frequency;
}

/* The bounds of level 0.  A grid's bilinear surface lies between the lowest and the highest
 * of a cell's samples.  A procedural one is bounded about the cell's centre c by Taylor's
 * theorem, h(c) +- (|h_x| hx + |h_y| hy + H (hx^2 + hy^2) / 2) (hx, hy half the cell, H a
 * bound on the Hessian's norm: the gradient is H-Lipschitz), or by L (hx^2 + hy^2)^(1/2) where
 * that is tighter (L bounds |grad h|).  Both are widened by L times a margin
 * of 1e-8 cells, so a point that rounding or the march's nudge past a wall puts just
 * outside its cell is still bounded, and by 1e-9 of the height scale for rounding. */
static tr_status pyramid_level0(tr_heightfield *hf, int64_t block) {
    tr_hf_pyramid *P = &hf->pyramid;
    int64_t nx = P->nx[0], ny = P->ny[0];
    double margin = 1e-8 * tr_fmax(P->cx[0], P->cy[0]);
    double pad = 1e-9 * (1.0 + fabs(hf->zmin) + fabs(hf->zmax)) + hf->lipschitz * margin;
    float *c = P->lohi;
    if (hf->source == TR_HF_GRID) {
        int64_t gx = hf->nx - 1, gy = hf->ny - 1;
        for (int64_t iy = 0; iy < ny; ++iy) {
            /* cell iy runs up from y = -size_y/2; grid row 0 is at +y */
            int64_t r1 = gy - iy * block, r0 = r1 - block < 0 ? 0 : r1 - block;
            for (int64_t ix = 0; ix < nx; ++ix, c += 2) {
                int64_t c0 = ix * block, c1 = c0 + block > gx ? gx : c0 + block;
                double lo = HUGE_VAL, hi = -HUGE_VAL, sx = 0.0, sy = 0.0;
                for (int64_t r = r0; r <= r1; ++r)
                    for (int64_t k = c0; k <= c1; ++k) {
                        double v = hf->offset + hf->height * hf->grid[r * hf->nx + k];
                        lo = tr_fmin(lo, v);
                        hi = tr_fmax(hi, v);
                        /* a bilinear cell's slopes lie between those of its edges */
                        if (k < c1) sx = tr_fmax(sx, fabs(hf->grid[r * hf->nx + k + 1] - hf->grid[r * hf->nx + k]));
                        if (r < r1) sy = tr_fmax(sy, fabs(hf->grid[(r + 1) * hf->nx + k] - hf->grid[r * hf->nx + k]));
                    }
                double lc = fabs(hf->height) * hypot(sx * gx / hf->size_x, sy * gy / hf->size_y);
                P->lip[(c - P->lohi) >> 1] = tr_float_up(tr_fmin(lc, hf->lipschitz));
                c[0] = tr_float_down(lo - pad);
                c[1] = tr_float_up(hi + pad);
            }
        }
        return TR_OK;
    }
    double x0 = -0.5 * hf->size_x, y0 = -0.5 * hf->size_y;
    double hx = 0.5 * P->cx[0] + margin, hy = 0.5 * P->cy[0] + margin; /* half the cell, and the margin */
    double r = sqrt(hx * hx + hy * hy), H = hessian_bound(hf);
    double lip = hf->lipschitz * r, curv = 0.5 * H * r * r;
    for (int64_t iy = 0; iy < ny; ++iy) {
        double y = y0 + (iy + 0.5) * P->cy[0];
        for (int64_t ix = 0; ix < nx; ++ix, c += 2) {
            double gx, gy, v = height_grad(hf, x0 + (ix + 0.5) * P->cx[0], y, &gx, &gy);
            /* Taylor about the centre, |h(p) - h(c) - grad . (p - c)| <= H |p - c|^2 / 2, or
             * the Lipschitz bound, whichever is tighter */
            double reach = tr_fmin(lip, fabs(gx) * hx + fabs(gy) * hy + curv) + pad;
            /* |grad h| <= |grad h(c)| + H |p - c| over the cell */
            P->lip[(c - P->lohi) >> 1] = tr_float_up(tr_fmin(hypot(gx, gy) + H * r, hf->lipschitz));
            c[0] = tr_float_down(v - reach);
            c[1] = tr_float_up(v + reach);
        }
    }
    return TR_OK;
}

/* The field's box, its float bounds stepped two ulps outward. */
static void field_box(const tr_heightfield *hf, float b[6]) {
    b[0] = (float)(-0.5 * hf->size_x);
    b[1] = (float)(-0.5 * hf->size_y);
    b[2] = (float)hf->zmin;
    b[3] = (float)(0.5 * hf->size_x);
    b[4] = (float)(0.5 * hf->size_y);
    b[5] = (float)hf->zmax;
    for (int i = 0; i < 3; ++i) {
        b[i] = nextafterf(nextafterf(b[i], -HUGE_VALF), -HUGE_VALF);
        b[i + 3] = nextafterf(nextafterf(b[i + 3], HUGE_VALF), HUGE_VALF);
    }
}

tr_status tr_heightfield_commit(tr_heightfield *hf) {
    field_box(hf, hf->box);
    tr_hf_pyramid *P = &hf->pyramid;
    free(P->lohi);
    free(P->lip);
    memset(P, 0, sizeof *P);
    if (!hf->skip_empty || !(hf->size_x > 0.0 && hf->size_y > 0.0) || !isfinite(hf->lipschitz)) return TR_OK;
    int64_t block = 1;
    if (hf->source == TR_HF_GRID) {
        if (hf->nx < 2 || hf->ny < 2 || !hf->grid) return TR_OK;
        int64_t gx = hf->nx - 1, gy = hf->ny - 1, m = gx > gy ? gx : gy;
        block = (m + TR_HF_GRID_CELLS - 1) / TR_HF_GRID_CELLS;
        P->nx[0] = (int32_t)((gx + block - 1) / block);
        P->ny[0] = (int32_t)((gy + block - 1) / block);
        P->cx[0] = hf->size_x * (double)block / (double)gx;
        P->cy[0] = hf->size_y * (double)block / (double)gy;
    } else {
        double c = tr_fmax(hf->size_x, hf->size_y) / TR_HF_CELLS;
        P->nx[0] = (int32_t)tr_fmax(1.0, ceil(hf->size_x / c - 1e-9));
        P->ny[0] = (int32_t)tr_fmax(1.0, ceil(hf->size_y / c - 1e-9));
        P->cx[0] = hf->size_x / P->nx[0];
        P->cy[0] = hf->size_y / P->ny[0];
    }
    int64_t total = 0;
    int k = 0;
    for (;; ++k) {
        if (k > 0) {
            P->nx[k] = (P->nx[k - 1] + 1) / 2;
            P->ny[k] = (P->ny[k - 1] + 1) / 2;
            P->cx[k] = 2.0 * P->cx[k - 1];
            P->cy[k] = 2.0 * P->cy[k - 1];
        }
        P->inv_cx[k] = 1.0 / P->cx[k];
        P->inv_cy[k] = 1.0 / P->cy[k];
        P->first[k] = total;
        total += (int64_t)P->nx[k] * P->ny[k];
        if ((P->nx[k] == 1 && P->ny[k] == 1) || k + 1 == TR_HF_LEVELS) break;
    }
    P->levels = k + 1;
    P->lohi = malloc(sizeof(float) * 2 * (size_t)total);
    P->lip = malloc(sizeof(float) * (size_t)P->nx[0] * (size_t)P->ny[0]);
    if (!P->lohi || !P->lip) {
        free(P->lohi);
        free(P->lip);
        memset(P, 0, sizeof *P);
        return TR_ERR_NOMEM;
    }
    if (pyramid_level0(hf, block) != TR_OK) {
        free(P->lohi);
        free(P->lip);
        memset(P, 0, sizeof *P);
        return TR_ERR_NOMEM;
    }
    for (k = 1; k < P->levels; ++k) {
        const float *child = P->lohi + 2 * P->first[k - 1];
        float *c = P->lohi + 2 * P->first[k];
        int64_t cnx = P->nx[k - 1], cny = P->ny[k - 1];
        for (int64_t iy = 0; iy < P->ny[k]; ++iy)
            for (int64_t ix = 0; ix < P->nx[k]; ++ix, c += 2) {
                float lo = HUGE_VALF, hi = -HUGE_VALF;
                for (int64_t y = 2 * iy; y < 2 * iy + 2 && y < cny; ++y)
                    for (int64_t x = 2 * ix; x < 2 * ix + 2 && x < cnx; ++x) {
                        const float *q = child + 2 * (y * cnx + x);
                        lo = q[0] < lo ? q[0] : lo;
                        hi = q[1] > hi ? q[1] : hi;
                    }
                c[0] = lo;
                c[1] = hi;
            }
    }
    return TR_OK;
}

/* Where the ray o + t d leaves cell (ix, iy) of level k through its walls (at most t1). */
static inline double wall_exit(const tr_hf_pyramid *P, int k, double x0, double y0, int64_t ix, int64_t iy, vec3 o,
                               vec3 d, double inv_dx, double inv_dy, double t1) {
    double e = t1;
    if (d.x > 0.0) e = tr_fmin(e, (x0 + (double)(ix + 1) * P->cx[k] - o.x) * inv_dx);
    else if (d.x < 0.0) e = tr_fmin(e, (x0 + (double)ix * P->cx[k] - o.x) * inv_dx);
    if (d.y > 0.0) e = tr_fmin(e, (y0 + (double)(iy + 1) * P->cy[k] - o.y) * inv_dy);
    else if (d.y < 0.0) e = tr_fmin(e, (y0 + (double)iy * P->cy[k] - o.y) * inv_dy);
    return e;
}

/* Level k's cell around (px, py): is the ray clear of it, on the side `side`, from t to where
 * it leaves the cell (*exit, at most t1; not past t: 0)?  *cell: its (lo, hi). */
static inline int cell_clear(const tr_hf_pyramid *P, int k, double x0, double y0, double px, double py, vec3 o,
                             vec3 d, double inv_dx, double inv_dy, double t, double t1, double side, double thr_abs,
                             double thr_rel, double *exit, const float **cell) {
    double fx = floor((px - x0) * P->inv_cx[k]), fy = floor((py - y0) * P->inv_cy[k]);
    int64_t ix = fx < 0.0 ? 0 : fx >= P->nx[k] ? P->nx[k] - 1 : (int64_t)fx;
    int64_t iy = fy < 0.0 ? 0 : fy >= P->ny[k] ? P->ny[k] - 1 : (int64_t)fy;
    double e = wall_exit(P, k, x0, y0, ix, iy, o, d, inv_dx, inv_dy, t1);
    *exit = e;
    *cell = NULL;
    if (!(e > t)) return 0;
    const float *c = P->lohi + 2 * (P->first[k] + iy * P->nx[k] + ix);
    *cell = c;
    double za = o.z + t * d.z, zb = o.z + e * d.z, thr = thr_abs + thr_rel * e;
    return side > 0.0 ? tr_fmin(za, zb) > c[1] + thr : tr_fmax(za, zb) < c[0] - thr;
}

/* How far the ray o + t d stays clear of the field from t on (at most to t1): on the side it
 * started (side > 0: above), farther than thr_abs + thr_rel t from every cell's bounds.
 * Returns t itself when it may be near the surface at t, and then in *hold where the ray
 * leaves that finest cell (asking again before is pointless).  Around o + t d, find the highest
 * level whose cell is clear (from the level of the last jump: up while the parent is clear,
 * else down; a clear cell's children are clear, its bounds and its stretch of the ray holding
 * theirs), jump to that cell's exit (nudged 1e-9 cells past its wall), repeat. */
static double clear_until(const tr_heightfield *hf, vec3 o, vec3 d, double inv_dx, double inv_dy, double t,
                          double t1, double side, double thr_abs, double thr_rel, double *hold) {
    const tr_hf_pyramid *P = &hf->pyramid;
    double x0 = -0.5 * hf->size_x, y0 = -0.5 * hf->size_y;
    double cells_per_t = tr_fmax(fabs(d.x) * P->inv_cx[0], fabs(d.y) * P->inv_cy[0]);
    double nudge = cells_per_t > 0.0 ? 1e-9 / cells_per_t : 0.0;
    /* where the ray leaves the field's rectangle: the pyramid bounds nothing beyond (a march
     * not clipped to the field's box) */
    if (d.x != 0.0) t1 = tr_fmin(t1, ((d.x > 0.0 ? -x0 : x0) - o.x) * inv_dx);
    if (d.y != 0.0) t1 = tr_fmin(t1, ((d.y > 0.0 ? -y0 : y0) - o.y) * inv_dy);
    int k = 0; /* the level to look at first: the last jump's (a clear cell's children are clear) */
    while (t < t1) {
        double px = o.x + t * d.x, py = o.y + t * d.y, best = -1.0, e;
        if (!(px >= x0 && px <= -x0 && py >= y0 && py <= -y0)) return t; /* off the field; NaN */
        *hold = t;
        const float *c;
        if (cell_clear(P, k, x0, y0, px, py, o, d, inv_dx, inv_dy, t, t1, side, thr_abs, thr_rel, &e, &c)) {
            best = e; /* climb while the parent is clear too */
            while (k + 1 < P->levels &&
                   cell_clear(P, k + 1, x0, y0, px, py, o, d, inv_dx, inv_dy, t, t1, side, thr_abs, thr_rel, &e, &c)) {
                ++k;
                best = e;
            }
        } else { /* descend to the first clear level */
            while (k > 0) {
                --k;
                if (cell_clear(P, k, x0, y0, px, py, o, d, inv_dx, inv_dy, t, t1, side, thr_abs, thr_rel, &e, &c)) {
                    best = e;
                    break;
                }
            }
            if (best < 0.0) { /* the finest cell (level 0, just tested) is not clear */
                if (!c) return t; /* on its wall */
                *hold = e;
                /* a ray entering the cell's band from the side it started is clear until it
                 * meets the band */
                double zc = side > 0.0 ? c[1] + thr_abs + thr_rel * e : c[0] - thr_abs - thr_rel * e;
                double za = o.z + t * d.z;
                if (side * (za - zc) > 0.0 && side * d.z < 0.0) {
                    double tc = (zc - o.z) / d.z;
                    if (tc > t) return tr_fmin(tc, e);
                }
                return t;
            }
        }
        if (best >= t1) return t1;
        double next = best + nudge;
        if (!(next > t)) return t;
        t = next;
    }
    return t1;
}

vec3 tr_heightfield_normal(const tr_heightfield *hf, double x, double y, double e) {
    vec3 n = v3(tr_heightfield_h(hf, x - e, y) - tr_heightfield_h(hf, x + e, y),
                tr_heightfield_h(hf, x, y - e) - tr_heightfield_h(hf, x, y + e), 2.0 * e);
    return v3_normalize(n);
}

/* the height of o + t d above the field (a tr_march_gap) */
static inline double gap(const void *hf, vec3 o, vec3 d, double t) {
    vec3 p = v3_madd(o, d, t);
    return p.z - tr_heightfield_h((const tr_heightfield *)hf, p.x, p.y);
}

/* The level-0 cell around o + t d: where the ray leaves it (> t) and the bound on |grad h| over
 * it; 0 off the field or on a wall (rounding may put the point in the cell it is leaving). */
static int cell_slope(const tr_heightfield *hf, vec3 o, vec3 d, double inv_dx, double inv_dy, double t,
                      double *exit, double *slope) {
    const tr_hf_pyramid *P = &hf->pyramid;
    double x0 = -0.5 * hf->size_x, y0 = -0.5 * hf->size_y;
    double fx = floor((o.x + t * d.x - x0) * P->inv_cx[0]), fy = floor((o.y + t * d.y - y0) * P->inv_cy[0]);
    if (!(fx >= 0.0 && fx < P->nx[0] && fy >= 0.0 && fy < P->ny[0])) return 0;
    int64_t ix = (int64_t)fx, iy = (int64_t)fy;
    double e = wall_exit(P, 0, x0, y0, ix, iy, o, d, inv_dx, inv_dy, HUGE_VAL);
    if (!(e > t)) return 0;
    *exit = e;
    *slope = P->lip[iy * P->nx[0] + ix];
    return 1;
}

/* The next step's stretch in the safe march: the slope of the gap over the last step, in units
 * of its bound (sigma in [-1, 1]), predicts the gap after a step of omega plain steps as
 * gs (1 + omega sigma); the two ends' safe intervals then still meet while
 * omega <= 2 / (1 - sigma).  Aim at 90 % of that, from 1 to omega_max, while the gap grows
 * (sigma > 0: a ray leaving the surface); towards the surface a stretched step mostly overshoots
 * the last stretch and costs an evaluation (measured: more evaluations than plain steps). */
static inline double relaxation(double gs, double gn, double dt, double rate, double omega_max) {
    double sigma = (gn - gs) / (dt * rate);
    double w = sigma <= 0.0 ? 1.0 : sigma < 1.0 ? 1.8 / (1.0 - sigma) : omega_max;
    return w < 1.0 ? 1.0 : (w > omega_max ? omega_max : w);
}

int tr_heightfield_march(const tr_heightfield *hf, vec3 o, vec3 d, double t0, double t1,
                         int at_origin, double *t_hit, int64_t *evals) {
    double dl = v3_length(d);
    if (!(dl > 0.0)) return 0;
    /* the lecture's mint and maxt are distances along the (unit) ray */
    t0 = tr_fmax(t0, hf->mint / dl);
    if (isfinite(hf->maxt)) t1 = tr_fmin(t1, hf->maxt / dl);
    if (!(t1 > t0)) return 0;
    int64_t n = 0;
    double t = t0;
    double g = gap(hf, o, d, t);
    ++n;
    double thr = (hf->epsilon_abs + hf->epsilon_rel * t * dl);
    int32_t i = 0;
    int found = 0;
    int skip = hf->pyramid.levels > 0;
    double inv_dx = 1.0 / d.x, inv_dy = 1.0 / d.y;
    if (hf->method == TR_HF_SAFE) {
        double rate = fabs(d.z) + hf->lipschitz * sqrt(d.x * d.x + d.y * d.y);
        if (!(rate > 0.0)) return 0;
        /* leave the surface a secondary ray starts on */
        while (at_origin && fabs(g) < 2.0 * thr && i < hf->max_steps && t <= t1) {
            t += tr_fmax(fabs(g), thr) / rate;
            g = gap(hf, o, d, t);
            ++n;
            ++i;
            thr = (hf->epsilon_abs + hf->epsilon_rel * t * dl);
        }
        double sign = g < 0.0 ? -1.0 : 1.0;
        double tp = t, gp = sign * g;
        double hold = t; /* ask the pyramid again once t reaches this */
        double omega_max = hf->over_relaxation > 1.0 ? hf->over_relaxation : 1.0, omega = 1.0;
        /* the rate bound of the pyramid's level-0 cell around t (its own slope bound), valid
         * while the step stays in the cell: until limit */
        double dxy = sqrt(d.x * d.x + d.y * d.y), rate_c = rate, limit = HUGE_VAL, cell_exit = t;
        for (; i < hf->max_steps && t <= t1; ++i) {
            double gs = sign * g;
            if (gs < thr) {
                /* converged; refine with secant steps on the gap (exact where the field is
                 * locally planar), taking a second sample if this is the first */
                if (!(t > tp)) {
                    tp = t - 8.0 * thr / rate;
                    gp = sign * gap(hf, o, d, tp);
                    ++n;
                }
                *t_hit = tr_march_secant(gap, hf, o, d, sign, tp, gp, t, gs, 0.0,
                                         4.0 * thr / rate, &n);
                found = 1;
                break;
            }
            if (skip && t >= cell_exit) {
                double lc;
                if (cell_slope(hf, o, d, inv_dx, inv_dy, t, &cell_exit, &lc) && fabs(d.z) + lc * dxy > 0.0) {
                    rate_c = fabs(d.z) + lc * dxy;
                    limit = cell_exit;
                } else { /* off the field, on a wall: the global bound for one step */
                    rate_c = rate;
                    limit = HUGE_VAL;
                    cell_exit = t;
                }
            }
            double plain = t + tr_fmin(gs / rate_c, limit - t); /* the Lipschitz-safe step */
            if (skip && plain >= hold && plain <= t1) {
                double tc = clear_until(hf, o, d, inv_dx, inv_dy, plain, t1, sign, hf->epsilon_abs,
                                        hf->epsilon_rel * dl, &hold);
                if (tc >= t1) break; /* clear to the end */
                if (tc > plain) { /* a fresh pair for the secant step if it converges there */
                    tp = t = tc;
                    g = gap(hf, o, d, t);
                    ++n;
                    thr = (hf->epsilon_abs + hf->epsilon_rel * t * dl);
                    omega = 1.0;
                    continue;
                }
            }
            double tn = omega > 1.0 ? t + tr_fmin(omega * gs / rate_c, limit - t) : plain;
            double gn = sign * gap(hf, o, d, tn);
            ++n;
            double thr_n = (hf->epsilon_abs + hf->epsilon_rel * tn * dl);
            if (tn > plain) {
                if ((gs - thr_n) + (gn - thr_n) < (tn - t) * rate_c) {
                    /* the two ends' safe intervals leave a gap: the stretched step may have
                     * passed the surface (or come within thr of it); take the plain one */
                    tn = plain;
                    gn = sign * gap(hf, o, d, tn);
                    ++n;
                    thr_n = (hf->epsilon_abs + hf->epsilon_rel * tn * dl);
                    omega = 1.0;
                } else {
                    omega = relaxation(gs, gn, tn - t, rate_c, omega_max);
                }
            } else if (omega_max > 1.0) {
                omega = relaxation(gs, gn, tn - t, rate_c, omega_max);
            }
            tp = t;
            gp = gs;
            t = tn;
            g = sign * gn;
            thr = thr_n;
        }
    } else {
        double step = hf->delt / dl;
        if (!(step > 0.0)) return 0;
        while (at_origin && fabs(g) < 2.0 * thr && i < hf->max_steps && t <= t1) {
            t += step;
            g = gap(hf, o, d, t);
            ++n;
            ++i;
        }
        double sign = g < 0.0 ? -1.0 : 1.0;
        double prev = sign * g;
        double clear = t, hold = t; /* the ray is clear of the field on (t, clear); ask again at hold */
        int stale = 0;    /* prev is not yet the gap at t (t was stepped through unevaluated) */
        for (; i < hf->max_steps && t < t1; ++i) {
            double dt = step;
            if (hf->method == TR_HF_ADAPTIVE) dt = tr_fmax(step, hf->adaptive * t);
            double tn = tr_fmin(t + dt, t1);
            if (skip) {
                if (tn >= clear && tn >= hold) clear = clear_until(hf, o, d, inv_dx, inv_dy, tn, t1, sign, 0.0, 0.0, &hold);
                if (tn < clear) { /* the sample at tn lies on the ray's side: no hit there */
                    t = tn;
                    stale = 1;
                    continue;
                }
            }
            if (stale) {
                prev = sign * gap(hf, o, d, t);
                ++n;
                stale = 0;
            }
            double gn = sign * gap(hf, o, d, tn);
            ++n;
            if (gn <= 0.0) {
                double h = tn - t;
                *t_hit = hf->interpolate ? t + h * prev / (prev - gn) : tn - 0.5 * h;
                found = 1;
                break;
            }
            t = tn;
            prev = gn;
        }
    }
    if (evals) *evals += n;
    return found && *t_hit >= t0 && *t_hit <= t1;
}
