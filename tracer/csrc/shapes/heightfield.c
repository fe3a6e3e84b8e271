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
 */
#include "../heightfield.h"
#include "../march.h"

#include "../procedural.h"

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

int tr_heightfield_march(const tr_heightfield *hf, vec3 o, vec3 d, double t0, double t1,
                         int at_origin, double *t_hit, int64_t *evals) {
    double dl = v3_length(d);
    if (!(dl > 0.0)) return 0;
    /* the lecture's mint and maxt are distances along the (unit) ray */
    t0 = fmax(t0, hf->mint / dl);
    if (isfinite(hf->maxt)) t1 = fmin(t1, hf->maxt / dl);
    if (!(t1 > t0)) return 0;
    int64_t n = 0;
    double t = t0;
    double g = gap(hf, o, d, t);
    ++n;
    double thr = (hf->epsilon_abs + hf->epsilon_rel * t * dl);
    int32_t i = 0;
    int found = 0;
    if (hf->method == TR_HF_SAFE) {
        double rate = fabs(d.z) + hf->lipschitz * sqrt(d.x * d.x + d.y * d.y);
        if (!(rate > 0.0)) return 0;
        /* leave the surface a secondary ray starts on */
        while (at_origin && fabs(g) < 2.0 * thr && i < hf->max_steps && t <= t1) {
            t += fmax(fabs(g), thr) / rate;
            g = gap(hf, o, d, t);
            ++n;
            ++i;
            thr = (hf->epsilon_abs + hf->epsilon_rel * t * dl);
        }
        double sign = g < 0.0 ? -1.0 : 1.0;
        double tp = t, gp = sign * g;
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
            tp = t;
            gp = gs;
            t += gs / rate;
            g = gap(hf, o, d, t);
            ++n;
            thr = (hf->epsilon_abs + hf->epsilon_rel * t * dl);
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
        for (; i < hf->max_steps && t < t1; ++i) {
            double dt = step;
            if (hf->method == TR_HF_ADAPTIVE) dt = fmax(step, hf->adaptive * t);
            double tn = fmin(t + dt, t1);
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
