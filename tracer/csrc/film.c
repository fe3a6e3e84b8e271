/* film.c: the pixel reconstruction filters and filter importance sampling (film.h). */
#include "film.h"

int tr_pixel_filter_init(tr_pixel_filter *f) {
    switch (f->kind) {
    case TR_PIXEL_BOX: f->radius = 0.5; return 0;
    case TR_PIXEL_GAUSSIAN:                     /* Mitsuba: cut off after 4 standard deviations */
        if (!(f->a > 0.0)) return 1;
        f->radius = 4.0 * f->a;
        f->floor = exp(-f->radius * f->radius / (2.0 * f->a * f->a));
        return 0;
    case TR_PIXEL_MITCHELL: f->radius = 2.0; return 0;
    case TR_PIXEL_CATMULLROM: f->radius = 2.0; f->a = 0.0; f->b = 0.5; return 0;
    case TR_PIXEL_TENT:
    case TR_PIXEL_LANCZOS:                      /* radius = the number of lobes */
    case TR_PIXEL_BLACKMAN_HARRIS: return !(f->radius > 0.0);
    default: return 1;
    }
}

/* Mitchell and Netravali's cubic (1988), |x| < 2; Catmull-Rom is B = 0, C = 1/2. */
static double mitchell(double x, double B, double C) {
    x = fabs(x);
    double x2 = x * x, x3 = x2 * x;
    if (x < 1.0) return ((12.0 - 9.0 * B - 6.0 * C) * x3 + (-18.0 + 12.0 * B + 6.0 * C) * x2 + (6.0 - 2.0 * B)) / 6.0;
    return ((-B - 6.0 * C) * x3 + (6.0 * B + 30.0 * C) * x2 + (-12.0 * B - 48.0 * C) * x + (8.0 * B + 24.0 * C)) / 6.0;
}

double tr_pixel_filter_eval(const tr_pixel_filter *f, double x) {
    double ax = fabs(x), r = f->radius;
    if (!(ax < r)) return 0.0;
    switch (f->kind) {
    case TR_PIXEL_BOX: return 1.0;
    case TR_PIXEL_TENT: return 1.0 - ax / r;
    case TR_PIXEL_GAUSSIAN: {
        /* Mitsuba's windowed Gaussian: shifted down to reach 0 at the radius */
        return tr_fmax(0.0, exp(-x * x / (2.0 * f->a * f->a)) - f->floor);
    }
    case TR_PIXEL_MITCHELL:
    case TR_PIXEL_CATMULLROM: return mitchell(ax, f->a, f->b);
    case TR_PIXEL_LANCZOS: {
        if (ax < 1e-7) return 1.0;
        double x1 = TR_PI * ax, x2 = x1 / r;
        return sin(x1) * sin(x2) / (x1 * x2);
    }
    case TR_PIXEL_BLACKMAN_HARRIS: {
        /* Cycles' window over [-r, r]: 0.35875 - 0.48829 cos t + 0.14128 cos 2t - 0.01168 cos 3t,
         * t = 2 pi (x / 2r + 1/2); with c = cos t (one turn polynomial, core.h, not three libm
         * cosines: a splatted sample evaluates the filter at every pixel it reaches),
         * cos 2t = 2c^2 - 1 and cos 3t = c (4c^2 - 3) */
        double s, c;
        tr_sincos_turn(x / (2.0 * r) + 0.5, &s, &c);
        double c2 = c * c;
        return 0.35875 - 0.48829 * c + 0.14128 * (2.0 * c2 - 1.0) - 0.01168 * c * (4.0 * c2 - 3.0);
    }
    default: return 0.0;
    }
}

int32_t tr_pixel_filter_border(const tr_pixel_filter *f) {
    int32_t b = (int32_t)ceil(f->radius - 0.5 - 1e-12);
    return b > 0 ? b : 0;
}

void tr_filter_table_build(tr_filter_table *t, const tr_pixel_filter *f) {
    enum { SUB = 16 };
    t->f = *f;
    double r = f->radius, h = 2.0 * r / TR_FILTER_BINS, sum = 0.0;
    t->cdf[0] = 0.0;
    for (int i = 0; i < TR_FILTER_BINS; ++i) {
        double m = 0.0;
        for (int k = 0; k < SUB; ++k) m += fabs(tr_pixel_filter_eval(f, -r + h * (i + (k + 0.5) / SUB)));
        sum += m / SUB;
        t->cdf[i + 1] = sum;
    }
    for (int i = 1; i <= TR_FILTER_BINS; ++i) t->cdf[i] /= sum;
    t->cdf[TR_FILTER_BINS] = 1.0;
}

static double table_cdf(const tr_filter_table *t, double x) {
    double r = t->f.radius, s = (x + r) / (2.0 * r) * TR_FILTER_BINS;
    if (s <= 0.0) return 0.0;
    if (s >= TR_FILTER_BINS) return 1.0;
    int i = (int)s;
    return t->cdf[i] + (s - i) * (t->cdf[i + 1] - t->cdf[i]);
}

double tr_filter_table_sample(const tr_filter_table *t, double u, double lo, double hi, double *weight) {
    double r = t->f.radius, h = 2.0 * r / TR_FILTER_BINS;
    double c0 = table_cdf(t, lo), c1 = table_cdf(t, hi);
    double target = c0 + u * (c1 - c0);
    /* the first bin j whose upper end exceeds the target: a bin of positive mass */
    int a = 0, b = TR_FILTER_BINS - 1;
    while (a < b) {
        int m = (a + b) / 2;
        if (t->cdf[m + 1] > target) b = m;
        else a = m + 1;
    }
    double mass = t->cdf[a + 1] - t->cdf[a];
    double x = -r + h * (a + (mass > 0.0 ? (target - t->cdf[a]) / mass : 0.5));
    x = tr_fmin(tr_fmax(x, lo), hi);
    double pdf = mass / h;
    *weight = pdf > 0.0 ? tr_pixel_filter_eval(&t->f, x) / pdf : 0.0;
    return x;
}

void tr_film_develop(const double *film, int64_t n, double count, const int32_t *counts, float *image,
                     float *m2, float *alpha) {
    for (int64_t i = 0; i < n; ++i) {
        const double *p = film + i * TR_FILM_CHANNELS;
        double w = p[TR_FILM_W], w2 = p[TR_FILM_W2], c = counts ? (double)counts[i] : count;
        double den = w * w - w2, inv = w != 0.0 ? 1.0 / w : 0.0;
        int ok = den > 1e-12 * w * w && w * w > 0.0;
        for (int k = 0; k < 3; ++k) {
            double v = p[TR_FILM_WL + k] * inv;
            double q = p[TR_FILM_W2L2 + k] - 2.0 * v * p[TR_FILM_W2L + k] + v * v * w2;
            image[3 * i + k] = (float)v;
            m2[3 * i + k] = ok && q > 0.0 ? (float)(q / den * c * tr_fmax(c - 1.0, 0.0)) : 0.0f;
        }
        if (alpha) alpha[i] = (float)(p[TR_FILM_WA] * inv);
    }
}
