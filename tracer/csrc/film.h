/* film.h: the film: pixel reconstruction filters and how a sample reaches the pixels.
 *
 * A pixel's value is the filter-weighted average of the radiance around its centre c,
 *
 *     I(c) = int f(x - c) L(x) dx / int f(x - c) dx        (over the image),
 *
 * f separable, f(x, y) = f(x) f(y).  The filters are Mitsuba 3's (src/rfilters/: box,
 * tent, gaussian, mitchell, catmullrom, lanczos) and Cycles' Blackman-Harris
 * (intern/cycles/scene/film.cpp: its window spans twice Blender's filter width).
 *
 * Two ways to estimate I(c), both into the same accumulators:
 *   splat:      samples spread uniformly over each pixel's area; each adds its radiance with
 *               weight f(c - x) to every pixel centre c within the radius (Mitsuba's
 *               ImageBlock::put); the pixel divides by the summed weights.
 *   importance: each sample's place is drawn from |f| around its own pixel's centre, confined
 *               to the image, and it counts only there, with weight f(x) / p(x) (filter
 *               importance sampling, pbrt-v4 8.8, Cycles' filter table): pixels stay
 *               independent, which adaptive sampling needs.
 * Either way the estimate is the ratio  V = sum w L / sum w.  Its variance is estimated by the
 * delta method, Var V ~ sum w^2 (L - V)^2 / (sum w)^2, times n_eff / (n_eff - 1) with
 * n_eff = (sum w)^2 / sum w^2 (Bessel's correction; for the box filter this is exactly
 * M2 / (n (n - 1))).  So each pixel keeps the sums below, in double: they add exactly (to
 * rounding) across tiles, sample ranges and machines, in any order (tracer/result.py).
 */
#ifndef TR_FILM_H
#define TR_FILM_H

#include "core.h"

/* The pixel filters (tracer.scene's RenderSettings.pixel_filter, by the same names). */
enum {
    TR_PIXEL_BOX = 0,
    TR_PIXEL_TENT = 1,
    TR_PIXEL_GAUSSIAN = 2,
    TR_PIXEL_MITCHELL = 3,
    TR_PIXEL_CATMULLROM = 4,
    TR_PIXEL_LANCZOS = 5,
    TR_PIXEL_BLACKMAN_HARRIS = 6,
    TR_PIXEL_KINDS = 7
};

/* One pixel's accumulators, TR_FILM_CHANNELS doubles (tracer/result.py FILM_CHANNELS). */
enum {
    TR_FILM_W = 0,    /* sum w */
    TR_FILM_WL = 1,   /* sum w L, 3 channels */
    TR_FILM_W2 = 4,   /* sum w^2 */
    TR_FILM_W2L = 5,  /* sum w^2 L, 3 channels */
    TR_FILM_W2L2 = 8, /* sum w^2 L^2, 3 channels */
    TR_FILM_WA = 11,  /* sum w a: a = 1 where the camera ray met a surface (the alpha), if asked */
    TR_FILM_CHANNELS = 12
};

typedef struct {
    int32_t kind;   /* TR_PIXEL_* */
    int32_t splat;  /* 1: splat; 0: importance (see above) */
    double radius;  /* support [-radius, radius] (px); box: 0.5 */
    double a, b;    /* gaussian: a = stddev; mitchell: a = B, b = C */
    double floor;   /* set by tr_pixel_filter_init: the Gaussian's value at the radius, which it subtracts */
} tr_pixel_filter;

/* Fill in the radius of a filter from its kind and parameters (the box: 0.5; tent, lanczos,
 * blackman_harris: the radius given, which must be > 0); 0 on success. */
int tr_pixel_filter_init(tr_pixel_filter *f);

/* f(x); 0 for |x| >= radius. */
double tr_pixel_filter_eval(const tr_pixel_filter *f, double x);

/* How many pixels beyond a sample's own a splat reaches on each side: ceil(radius - 0.5). */
int32_t tr_pixel_filter_border(const tr_pixel_filter *f);

/* Filter importance sampling: a piecewise-constant density p proportional to the mean |f| of
 * each of TR_FILTER_BINS bins over [-radius, radius]. */
#define TR_FILTER_BINS 512
typedef struct {
    tr_pixel_filter f;
    double cdf[TR_FILTER_BINS + 1]; /* cdf[0] = 0, cdf[BINS] = 1 */
} tr_filter_table;

void tr_filter_table_build(tr_filter_table *t, const tr_pixel_filter *f);

/* An offset from the pixel centre in [lo, hi] (within [-radius, radius], lo < hi) drawn from p
 * restricted there, from u in [0, 1); *weight = f(x) / p(x) (p normalised on [-radius, radius]:
 * the restriction's constant factor is the same for all of a pixel's samples and cancels). */
double tr_filter_table_sample(const tr_filter_table *t, double u, double lo, double hi, double *weight);

/* The image of n pixels' accumulators: V = sum w L / sum w (0 where sum w = 0), the M2 that gives
 * the variance estimate as M2 / (c (c - 1)) for the pixel's sample count c (counts[i], or count
 * for all when counts is NULL), and (alpha non-NULL) sum w a / sum w.  tracer/result.py's
 * develop() is the same in numpy (tested equal). */
void tr_film_develop(const double *film, int64_t n, double count, const int32_t *counts, float *image,
                     float *m2, float *alpha);

/* Add one weighted sample to a pixel's accumulators (a: its alpha, 0 or 1). */
static inline void tr_film_add(double *px, double w, vec3 L, double a) {
    double w2 = w * w, v[3] = {L.x, L.y, L.z};
    px[TR_FILM_W] += w;
    px[TR_FILM_WA] += w * a;
    px[TR_FILM_W2] += w2;
    for (int k = 0; k < 3; ++k) {
        px[TR_FILM_WL + k] += w * v[k];
        px[TR_FILM_W2L + k] += w2 * v[k];
        px[TR_FILM_W2L2 + k] += w2 * v[k] * v[k];
    }
}

#endif
