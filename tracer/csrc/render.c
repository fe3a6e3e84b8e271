/* render.c: the per-pixel sample loop (render.h). */
#include "render.h"

#include "camera.h"

/* Mitsuba's Gaussian pixel filter: f(x) = max(0, exp(-x^2 / 2 s^2) - exp(-r^2 / 2 s^2)) on
 * [-r, r], r = 4 s, separable.  Mitsuba splats samples spread uniformly over the image to
 * every pixel within r and divides by the summed weights, so a pixel's value is
 * int f(x - c) L(x) dx / int f(x - c) dx over the image; drawing x from f restricted to the
 * image (inverse CDF) and averaging L(x) has the same expectation. */
static double gauss_cdf(double x, double s, double r) {
    double k = s * sqrt(0.5 * TR_PI), bias = exp(-r * r / (2.0 * s * s)), q = 1.0 / (s * sqrt(2.0));
    return k * (erf(x * q) + erf(r * q)) - bias * (x + r);
}

static double gauss_pdf(double x, double s, double r) {
    return tr_fmax(0.0, exp(-x * x / (2.0 * s * s)) - exp(-r * r / (2.0 * s * s)));
}

/* offset from the pixel centre in [lo, hi] (inside [-r, r]) with density f, from u in [0, 1) */
static double filter_offset(double u, double s, double lo, double hi) {
    double r = 4.0 * s;
    double c0 = gauss_cdf(lo, s, r), c1 = gauss_cdf(hi, s, r);
    double target = c0 + u * (c1 - c0);
    double a = lo, b = hi, x = 0.5 * (lo + hi);
    for (int it = 0; it < 60; ++it) {
        double fx = gauss_cdf(x, s, r) - target;
        if (fx > 0.0) b = x;
        else a = x;
        double d = gauss_pdf(x, s, r);
        double nx = d > 0.0 ? x - fx / d : 0.5 * (a + b);
        if (!(nx > a && nx < b)) nx = 0.5 * (a + b); /* Newton, safeguarded by bisection */
        if (fabs(nx - x) < 1e-12) return nx;
        x = nx;
    }
    return x;
}

vec3 tr_render_sample(const tr_scene *s, const tr_camera *cam, const tr_tile_job *job, int32_t px,
                      int32_t py, uint32_t index, tr_aov *aov) {
    uint64_t pixel = (uint64_t)py * (uint64_t)job->width + (uint64_t)px;
    tr_sampler smp;
    smp.rng = tr_rng_for_sample(job->seed, pixel, index);
    smp.index = index;
    smp.count = job->spp;
    smp.nx = job->strata_x;
    smp.inv_nx = job->inv_strata_x;
    smp.inv_ny = job->inv_strata_y;
    smp.inv_count = job->inv_spp;
    smp.ny = job->strata_y;
    smp.pixel_key = tr_mix64(job->seed * 0x2545F4914F6CDD1Dull + pixel);
    smp.independent = job->settings.independent;
    smp.sobol = job->settings.sobol;
    double sx, sy, lu = 0.5, lv = 0.5;
    tr_sampler_2d(&smp, 0, 0, 1, &sx, &sy);
    if (cam->aperture_radius > 0.0) tr_sampler_2d(&smp, 1, 0, 1, &lu, &lv);
    double fs = job->settings.filter_stddev;
    if (fs > 0.0) {
        double r = 4.0 * fs;
        sx = 0.5 + filter_offset(sx, fs, tr_fmax(-r, -(px + 0.5)), tr_fmin(r, job->width - (px + 0.5)));
        sy = 0.5 + filter_offset(sy, fs, tr_fmax(-r, -(py + 0.5)), tr_fmin(r, job->height - (py + 0.5)));
    }
    double x = 2.0 * (px + sx) / job->width - 1.0;
    double y = 1.0 - 2.0 * (py + sy) / job->height;
    tr_ray ray = tr_camera_ray(cam, x, y, lu, lv);
    if (aov) {
        aov->depth = TR_INF;
        aov->normal = v3(0, 0, 0);
        aov->albedo = v3(0, 0, 0);
        aov->object = -1;
    }
    if (job->settings.integrator == TR_INTEGRATOR_RAYCAST) return tr_raycast(s, ray, &smp, aov, job->settings.transparent);
    if (job->settings.integrator == TR_INTEGRATOR_PATH) return tr_path(s, ray, &job->settings, &smp, aov);
    return tr_whitted(s, ray, &job->settings, &smp, aov);
}

tr_status tr_render_tile(const tr_scene *s, const tr_camera *cam, const tr_tile_job *job_in) {
    tr_tile_job tile = *job_in; /* the strata grid depends only on spp: compute it once here */
    tr_strata(tile.spp, &tile.strata_x, &tile.strata_y);
    tile.inv_strata_x = 1.0 / tile.strata_x;
    tile.inv_strata_y = 1.0 / tile.strata_y;
    tile.inv_spp = tile.spp > 0 ? 1.0 / tile.spp : 1.0;
    const tr_tile_job *job = &tile;
    int want_aov = job->depth || job->normal || job->albedo || job->object || job->alpha;
    for (int32_t py = job->y0; py < job->y1; ++py) {
        if (job->cancel && *job->cancel) return TR_ERR_CANCELLED;
        for (int32_t px = job->x0; px < job->x1; ++px) {
            if (job->cancel && *job->cancel) return TR_ERR_CANCELLED; /* per pixel: cancel latency */
            if (job->mask && !job->mask[(int64_t)py * job->width + px]) continue;
            double mean[3] = {0, 0, 0}, m2[3] = {0, 0, 0};
            double depth = TR_INF, nrm[3] = {0, 0, 0}, alb[3] = {0, 0, 0}, alpha = 0.0;
            int32_t object = -1;
            uint32_t n = 0;
            for (uint32_t i = job->sample_begin; i < job->sample_end; ++i) {
                tr_aov aov;
                vec3 c = tr_render_sample(s, cam, job, px, py, i, want_aov ? &aov : NULL);
                double v[3] = {c.x, c.y, c.z};
                ++n;
                for (int k = 0; k < 3; ++k) {
                    double delta = v[k] - mean[k];
                    mean[k] += delta / n;
                    m2[k] += delta * (v[k] - mean[k]);
                }
                if (want_aov) {
                    if (aov.depth < depth) depth = aov.depth;
                    alpha += aov.depth < TR_INF; /* the camera ray met a surface (lights pass) */
                    nrm[0] += aov.normal.x;
                    nrm[1] += aov.normal.y;
                    nrm[2] += aov.normal.z;
                    alb[0] += aov.albedo.x;
                    alb[1] += aov.albedo.y;
                    alb[2] += aov.albedo.z;
                    if (i == job->sample_begin) object = aov.object;
                }
            }
            int64_t idx = (int64_t)py * job->width + px;
            for (int k = 0; k < 3; ++k) {
                job->mean[3 * idx + k] = (float)mean[k];
                if (job->m2) job->m2[3 * idx + k] = (float)m2[k];
                if (job->normal) job->normal[3 * idx + k] = n ? (float)(nrm[k] / n) : 0.0f;
                if (job->albedo) job->albedo[3 * idx + k] = n ? (float)(alb[k] / n) : 0.0f;
            }
            if (job->depth) job->depth[idx] = (float)depth;
            if (job->object) job->object[idx] = (float)object;
            if (job->alpha) job->alpha[idx] = n ? (float)(alpha / n) : 0.0f;
        }
    }
    return TR_OK;
}
