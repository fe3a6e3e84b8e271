/* background.c: constant colour, the business card's sky, image environment map.
 *
 * sky:    color * (1 - d.z)^exponent for the unit direction d (the card uses
 *         (.7, .6, 1) and exponent 4).
 * envmap: an equirectangular (latitude-longitude) image, looked up in the local frame
 *         l = frame^T d (frame: the map's to_world rotation), times strength, in one of
 *         two layouts:
 *   blender  Z up (Blender's world texture): u = 0.5 - atan2(l.y, l.x) / (2 pi),
 *            v = 0.5 + asin(l.z) / pi (v = 1 the zenith, the top row), bilinear between
 *            texel centres, u wrapping, rows clamped;
 *   mitsuba  Y up (Mitsuba 3's envmap): u = atan2(l.x, -l.z) / (2 pi), v = acos(l.y) / pi
 *            (v = 0 the zenith, the top row), bilinear with texel centres along u
 *            (x = u W - 1/2, wrapping) but rows at v = j / (H - 1) (y = v (H - 1)); this was
 *            measured against Mitsuba's own envmap.eval (tests/test_mitsuba_suite.py).
 * In both, theta = pi t is the angle from the map's pole, with t = 1 - v (blender) or v
 * (mitsuba), and image row j spans t in [j / H, (j + 1) / H).
 *
 * Importance sampling: each texel is split into f x f cells (f up to 4, the table within 4M
 * cells), and cell (i, j) of the W x H grid over (u, t) gets the weight (the luminance of the
 * map as it is looked up, at the cell's centre, plus a thousandth of its texel's luminance
 * smoothed by a [1 2 1]^2 kernel, so that it is positive wherever the bilinear interpolant can
 * be; f = 1: the smoothed luminance alone) x sin(theta at the row centre).  The sub-cells let the
 * pdf follow the interpolant within a texel, as Mitsuba's piecewise-bilinear warp does: on the
 * validation's sun 1.5 texels wide, the light sample's variance at a diffuse point fell from
 * 1.50x Mitsuba's to 1.02x.  A cell is chosen from the marginal and conditional CDFs and the
 * point is uniform in it, so the solid-angle pdf is p_cell W H / (2 pi^2 sin theta).
 */
#include "background.h"

#include <stdlib.h>

#include "texture.h"

static vec3 to_local(const double *f, vec3 d) {
    return v3(f[0] * d.x + f[3] * d.y + f[6] * d.z, f[1] * d.x + f[4] * d.y + f[7] * d.z,
              f[2] * d.x + f[5] * d.y + f[8] * d.z);
}

static vec3 to_world(const double *f, vec3 l) {
    return v3(f[0] * l.x + f[1] * l.y + f[2] * l.z, f[3] * l.x + f[4] * l.y + f[5] * l.z,
              f[6] * l.x + f[7] * l.y + f[8] * l.z);
}

/* (u, t) of a local direction: t = theta / pi from the pole; returns sin(theta) */
static double envmap_ut(int layout, vec3 l, double *u, double *t) {
    if (layout == TR_ENV_MITSUBA) {
        double a = atan2(l.x, -l.z) * (0.5 * TR_INV_PI);
        *u = a < 0.0 ? a + 1.0 : a;
        *t = acos(tr_clamp(l.y, -1.0, 1.0)) * TR_INV_PI;
        return sqrt(tr_fmax(0.0, 1.0 - l.y * l.y));
    }
    *u = 0.5 - atan2(l.y, l.x) * (0.5 * TR_INV_PI);
    *t = 0.5 - asin(tr_clamp(l.z, -1.0, 1.0)) * TR_INV_PI;
    return sqrt(tr_fmax(0.0, 1.0 - l.z * l.z));
}

static vec3 envmap_dir(int layout, double u, double t) {
    double theta = TR_PI * t, st = sin(theta), ct = cos(theta);
    if (layout == TR_ENV_MITSUBA) {
        double phi = 2.0 * TR_PI * u;
        return v3(sin(phi) * st, ct, -cos(phi) * st);
    }
    double phi = 2.0 * TR_PI * (0.5 - u);
    return v3(cos(phi) * st, sin(phi) * st, ct);
}

static vec3 envmap_lookup(const tr_image *img, int layout, double u, double t) {
    if (layout == TR_ENV_MITSUBA) {
        /* rows at v = j / (H - 1): shift v so that tr_image_sample's texel centres land there */
        int64_t h = img->height;
        double y = t * (double)(h - 1) + 0.5; /* in texel units, top row 0 */
        return tr_image_sample(img, u, 1.0 - y / (double)h, TR_WRAP_REPEAT, TR_WRAP_CLAMP, TR_FILTER_BILINEAR);
    }
    return tr_image_lookup(img, u, 1.0 - t, 0);
}

vec3 tr_background_eval(const tr_scene *s, vec3 d) {
    const tr_background *bg = &s->background;
    switch (bg->type) {
        case TR_BG_CONSTANT: return bg->color;
        case TR_BG_SKY: {
            double base = 1.0 - d.z;
            return v3_scale(bg->color, pow(base > 0.0 ? base : 0.0, bg->exponent));
        }
        case TR_BG_ENVMAP: {
            if (bg->image < 0 || bg->image >= s->n_images) return v3(0, 0, 0);
            double u, t;
            envmap_ut(bg->layout, to_local(bg->frame, d), &u, &t);
            return v3_scale(envmap_lookup(&s->images[bg->image], bg->layout, u, t), bg->strength);
        }
        default: return v3(0, 0, 0);
    }
}

void tr_envmap_free(tr_background *bg) {
    free(bg->cdf);
    free(bg->row_cdf);
    bg->cdf = bg->row_cdf = NULL;
    bg->cdf_w = bg->cdf_h = 0;
}

/* the sub-cells per texel along each axis of the importance table: up to TR_ENV_SUPER, while the
 * table stays within TR_ENV_CELLS cells */
#define TR_ENV_SUPER 4
#define TR_ENV_CELLS (1 << 22)

tr_status tr_envmap_commit(tr_scene *s) {
    tr_background *bg = &s->background;
    if (bg->type != TR_BG_ENVMAP || bg->image < 0 || bg->image >= s->n_images) return TR_OK;
    const tr_image *img = &s->images[bg->image];
    int64_t w = img->width, h = img->height;
    if (w <= 0 || h <= 0) return TR_OK;
    int64_t f = 1;
    while (f < TR_ENV_SUPER && (f + 1) * (f + 1) * w * h <= TR_ENV_CELLS) ++f;
    int64_t W = w * f, H = h * f;
    bg->cdf = malloc(sizeof(double) * (size_t)(H * (W + 1)));
    bg->row_cdf = malloc(sizeof(double) * (size_t)(H + 1));
    double *coarse = malloc(sizeof(double) * (size_t)(w * h));
    if (!bg->cdf || !bg->row_cdf || !coarse) {
        free(coarse);
        tr_envmap_free(bg);
        return TR_ERR_NOMEM;
    }
    /* each texel's luminance smoothed by a [1 2 1]^2 kernel: positive wherever the bilinear
     * interpolant can be, over the texel's cell */
    for (int64_t j = 0; j < h; ++j)
        for (int64_t i = 0; i < w; ++i) {
            double acc = 0.0;
            for (int dj = -1; dj <= 1; ++dj) {
                int64_t jj = j + dj < 0 ? 0 : (j + dj >= h ? h - 1 : j + dj);
                for (int di = -1; di <= 1; ++di) {
                    int64_t ii = ((i + di) % w + w) % w;
                    const float *p = img->pixels + 3 * (jj * w + ii);
                    double lum = TR_LUM_R * fabs(p[0]) + TR_LUM_G * fabs(p[1]) + TR_LUM_B * fabs(p[2]);
                    acc += (double)((2 - abs(di)) * (2 - abs(dj))) * (isfinite(lum) ? lum : 0.0);
                }
            }
            coarse[j * w + i] = acc / 16.0;
        }
    bg->cdf_w = (int32_t)W;
    bg->cdf_h = (int32_t)H;
    bg->row_cdf[0] = 0.0;
    for (int64_t j = 0; j < H; ++j) {
        double t = ((double)j + 0.5) / (double)H, st = sin(TR_PI * t);
        double *row = bg->cdf + j * (W + 1);
        row[0] = 0.0;
        for (int64_t i = 0; i < W; ++i) {
            /* the map as it is looked up, at the sub-cell's centre, so that the pdf follows the
             * interpolant within a texel (a sun a texel or two wide); a thousandth of the texel's
             * smoothed luminance keeps every sub-cell positive where the interpolant can be */
            double v = coarse[(j / f) * w + i / f];
            if (f > 1) v = fabs(tr_luminance(envmap_lookup(img, bg->layout, ((double)i + 0.5) / (double)W, t))) + 1e-3 * v;
            row[i + 1] = row[i] + (isfinite(v) ? v : 0.0) * st;
        }
        bg->row_cdf[j + 1] = bg->row_cdf[j] + row[W];
    }
    free(coarse);
    if (!(bg->row_cdf[H] > 0.0)) tr_envmap_free(bg); /* a black map: sampled uniformly */
    return TR_OK;
}

int tr_envmap_sample(const tr_scene *s, double u1, double u2, vec3 *wi, double *pdf) {
    const tr_background *bg = &s->background;
    if (!bg->cdf) return 0;
    int64_t w = bg->cdf_w, h = bg->cdf_h;
    double total = bg->row_cdf[h];
    double x = u1 * total;
    int64_t j = tr_find_interval(bg->row_cdf, h, x);
    double rw = bg->row_cdf[j + 1] - bg->row_cdf[j];
    if (!(rw > 0.0)) return 0;
    double fj = tr_clamp((x - bg->row_cdf[j]) / rw, 0.0, 1.0 - 1e-16);
    const double *row = bg->cdf + j * (w + 1);
    double y = u2 * row[w];
    int64_t i = tr_find_interval(row, w, y);
    double cw = row[i + 1] - row[i];
    if (!(cw > 0.0)) return 0;
    double fi = tr_clamp((y - row[i]) / cw, 0.0, 1.0 - 1e-16);
    double u = ((double)i + fi) / (double)w, t = ((double)j + fj) / (double)h;
    double st = sin(TR_PI * t);
    if (!(st > 0.0)) return 0;
    *wi = to_world(bg->frame, envmap_dir(bg->layout, u, t));
    *pdf = cw / total * (double)w * (double)h / (2.0 * TR_PI * TR_PI * st);
    return 1;
}

double tr_envmap_pdf(const tr_scene *s, vec3 d) {
    const tr_background *bg = &s->background;
    if (!bg->cdf) return 0.0;
    double u, t;
    double st = envmap_ut(bg->layout, to_local(bg->frame, d), &u, &t);
    if (!(st > 0.0)) return 0.0;
    int64_t w = bg->cdf_w, h = bg->cdf_h;
    int64_t i = (int64_t)(u * (double)w), j = (int64_t)(t * (double)h);
    i = i < 0 ? 0 : (i >= w ? w - 1 : i);
    j = j < 0 ? 0 : (j >= h ? h - 1 : j);
    const double *row = bg->cdf + j * (w + 1);
    return (row[i + 1] - row[i]) / bg->row_cdf[h] * (double)w * (double)h / (2.0 * TR_PI * TR_PI * st);
}
