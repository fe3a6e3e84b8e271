/* render.c: the per-pixel sample loop and the film's splats (render.h, film.h). */
#include "render.h"

#include <stdlib.h>
#include <string.h>

#include "camera.h"

static inline void add3(double acc[3], vec3 v) {
    acc[0] += v.x;
    acc[1] += v.y;
    acc[2] += v.z;
}

vec3 tr_render_sample(const tr_scene *s, const tr_camera *cam, const tr_tile_job *job, int32_t px,
                      int32_t py, uint32_t index, tr_aov *aov, double *xs, double *ys, double *w) {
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
    *w = 1.0;
    if (job->table) {
        /* filter importance sampling: the place around the pixel centre from |f|, inside the image */
        double r = job->table->f.radius, wx, wy;
        sx = 0.5 + tr_filter_table_sample(job->table, sx, tr_fmax(-r, -(px + 0.5)), tr_fmin(r, job->width - (px + 0.5)), &wx);
        sy = 0.5 + tr_filter_table_sample(job->table, sy, tr_fmax(-r, -(py + 0.5)), tr_fmin(r, job->height - (py + 0.5)), &wy);
        *w = wx * wy;
    }
    *xs = px + sx;
    *ys = py + sy;
    double x = 2.0 * (px + sx) / job->width - 1.0;
    double y = 1.0 - 2.0 * (py + sy) / job->height;
    tr_ray ray = tr_camera_ray(cam, x, y, lu, lv);
    if (aov) {
        aov->depth = TR_INF;
        aov->normal = v3(0, 0, 0);
        aov->albedo = v3(0, 0, 0);
        aov->emission = aov->environment = v3(0, 0, 0);
        aov->object = -1;
        aov->split = job->lobes != NULL;
        if (aov->split)
            for (int k = 0; k < 3; ++k) aov->light[k][0] = aov->light[k][1] = aov->color[k] = v3(0, 0, 0);
    }
    if (ray.tmax == 0.0) return v3(0, 0, 0); /* no ray: outside a panorama's image */
    if (job->settings.integrator == TR_INTEGRATOR_RAYCAST) return tr_raycast(s, ray, &smp, aov, job->settings.transparent);
    if (job->settings.integrator == TR_INTEGRATOR_PATH) return tr_path(s, ray, &job->settings, &smp, aov);
    return tr_whitted(s, ray, &job->settings, &smp, aov);
}

/* The passes that add up to the image, one sample's (render.h): emission, environment, then
 * the TR_LOBE_PASSES light passes */
enum { SUM_EMISSION = 0, SUM_ENVIRONMENT = 3, SUM_LOBES = 6, SUM_CHANNELS = 6 + TR_LOBE_PASSES };

static void sum_passes(const tr_aov *aov, double *v) {
    double *e = v + SUM_EMISSION, *n = v + SUM_ENVIRONMENT, *l = v + SUM_LOBES;
    e[0] = aov->emission.x, e[1] = aov->emission.y, e[2] = aov->emission.z;
    n[0] = aov->environment.x, n[1] = aov->environment.y, n[2] = aov->environment.z;
    for (int k = 0; k < 3; ++k) { /* per kind: direct, indirect, colour */
        const vec3 *q[3] = {&aov->light[k][0], &aov->light[k][1], &aov->color[k]};
        for (int j = 0; j < 3; ++j) {
            l[9 * k + 3 * j] = q[j]->x;
            l[9 * k + 3 * j + 1] = q[j]->y;
            l[9 * k + 3 * j + 2] = q[j]->z;
        }
    }
}

/* Splat a sample taken at (xs, ys) of pixel (px, py) into every pixel centre within the
 * filter's radius: into buf, which holds the pixels [bx0, bx0 + bw) x [by0, ...), and its passes
 * (sums: SUM_CHANNELS each, or NULL) into sbuf, laid out alike */
static void splat(const tr_tile_job *job, int32_t B, int32_t px, int32_t py, double xs, double ys, vec3 L,
                  double a, double *buf, const double *sums, double *sbuf, int32_t bx0, int32_t by0, int32_t bw) {
    double wx[2 * TR_FILM_MAX_BORDER + 1], wy[2 * TR_FILM_MAX_BORDER + 1];
    int32_t x0 = px - B > 0 ? px - B : 0, x1 = px + B < job->width - 1 ? px + B : job->width - 1;
    int32_t y0 = py - B > 0 ? py - B : 0, y1 = py + B < job->height - 1 ? py + B : job->height - 1;
    for (int32_t ix = x0; ix <= x1; ++ix) wx[ix - x0] = tr_pixel_filter_eval(&job->filter, ix + 0.5 - xs);
    for (int32_t iy = y0; iy <= y1; ++iy) wy[iy - y0] = tr_pixel_filter_eval(&job->filter, iy + 0.5 - ys);
    for (int32_t iy = y0; iy <= y1; ++iy) {
        if (wy[iy - y0] == 0.0) continue;
        int64_t row = (int64_t)(iy - by0) * bw - bx0;
        for (int32_t ix = x0; ix <= x1; ++ix) {
            double w = wx[ix - x0] * wy[iy - y0];
            if (w == 0.0) continue;
            tr_film_add(buf + (row + ix) * TR_FILM_CHANNELS, w, L, a);
            if (sums) {
                double *dst = sbuf + (row + ix) * SUM_CHANNELS;
                for (int k = 0; k < SUM_CHANNELS; ++k) dst[k] += w * sums[k];
            }
        }
    }
}

/* add a pixel's pass sums (SUM_CHANNELS) to the job's buffers that were asked for */
static void add_sums(const tr_tile_job *job, int64_t idx, const double *v) {
    if (job->emission)
        for (int k = 0; k < 3; ++k) job->emission[3 * idx + k] += (float)v[SUM_EMISSION + k];
    if (job->environment)
        for (int k = 0; k < 3; ++k) job->environment[3 * idx + k] += (float)v[SUM_ENVIRONMENT + k];
    if (job->lobes)
        for (int k = 0; k < TR_LOBE_PASSES; ++k) job->lobes[TR_LOBE_PASSES * idx + k] += (float)v[SUM_LOBES + k];
}

tr_status tr_render_tile(const tr_scene *s, const tr_camera *cam, const tr_tile_job *job_in) {
    tr_tile_job tile = *job_in; /* the strata grid depends only on spp: compute it once here */
    tr_strata(tile.spp, &tile.strata_x, &tile.strata_y);
    tile.inv_strata_x = 1.0 / tile.strata_x;
    tile.inv_strata_y = 1.0 / tile.strata_y;
    tile.inv_spp = tile.spp > 0 ? 1.0 / tile.spp : 1.0;
    const tr_tile_job *job = &tile;
    int want_aov = job->depth || job->normal || job->albedo || job->object || job->alpha || job->emission ||
                   job->environment || job->lobes;
    int want_alpha = job->alpha;
    /* splatting beyond the pixel goes to a buffer of the tile and its apron of B pixels, added
     * to the image at the end: the caller runs tiles whose aprons overlap one after another */
    int splats = job->filter.splat && !job->table && job->filter.kind != TR_PIXEL_BOX;
    int32_t B = splats ? tr_pixel_filter_border(&job->filter) : 0;
    int want_sums = job->emission || job->environment || job->lobes;
    int32_t bx0 = 0, by0 = 0, bw = job->width, bh = 0;
    double *buf = job->film, *sbuf = NULL;
    if (B > 0) {
        if (B > TR_FILM_MAX_BORDER) return TR_ERR_INVALID;
        bx0 = job->x0 - B > 0 ? job->x0 - B : 0;
        by0 = job->y0 - B > 0 ? job->y0 - B : 0;
        bw = (job->x1 + B < job->width ? job->x1 + B : job->width) - bx0;
        bh = (job->y1 + B < job->height ? job->y1 + B : job->height) - by0;
        buf = calloc((size_t)bw * (size_t)bh * TR_FILM_CHANNELS, sizeof(double));
        if (want_sums) sbuf = calloc((size_t)bw * (size_t)bh * SUM_CHANNELS, sizeof(double));
        if (!buf || (want_sums && !sbuf)) {
            free(buf);
            free(sbuf);
            return TR_ERR_NOMEM;
        }
    }
    tr_status st = TR_OK;
    for (int32_t py = job->y0; py < job->y1 && st == TR_OK; ++py) {
        for (int32_t px = job->x0; px < job->x1; ++px) {
            if (job->cancel && *job->cancel) { /* per pixel: cancel latency */
                st = TR_ERR_CANCELLED;
                break;
            }
            if (job->mask && !job->mask[(int64_t)py * job->width + px]) continue;
            double depth = TR_INF, nrm[3] = {0, 0, 0}, alb[3] = {0, 0, 0}, sums[SUM_CHANNELS] = {0};
            double one[SUM_CHANNELS];
            int32_t object = -1;
            uint32_t n = 0;
            int64_t idx = (int64_t)py * job->width + px;
            double *own = buf + ((int64_t)(py - by0) * bw + (px - bx0)) * TR_FILM_CHANNELS;
            for (uint32_t i = job->sample_begin; i < job->sample_end; ++i) {
                tr_aov aov;
                double xs, ys, w;
                vec3 c = tr_render_sample(s, cam, job, px, py, i, want_aov ? &aov : NULL, &xs, &ys, &w);
                ++n;
                double a = want_alpha && aov.depth < TR_INF; /* the camera ray met a surface (lights pass) */
                if (want_sums) sum_passes(&aov, one);
                if (splats) {
                    splat(job, B, px, py, xs, ys, c, a, buf, want_sums ? one : NULL, sbuf, bx0, by0, bw);
                } else { /* the box, or importance sampled: this pixel only */
                    tr_film_add(own, w, c, a);
                    if (want_sums)
                        for (int k = 0; k < SUM_CHANNELS; ++k) sums[k] += w * one[k];
                }
                if (want_aov) {
                    if (aov.depth < depth) depth = aov.depth;
                    add3(nrm, aov.normal);
                    add3(alb, aov.albedo);
                    if (i == job->sample_begin) object = aov.object;
                }
            }
            for (int k = 0; k < 3; ++k) {
                if (job->normal) job->normal[3 * idx + k] = n ? (float)(nrm[k] / n) : 0.0f;
                if (job->albedo) job->albedo[3 * idx + k] = n ? (float)(alb[k] / n) : 0.0f;
            }
            if (want_sums && !splats) add_sums(job, idx, sums);
            if (job->depth) job->depth[idx] = (float)depth;
            if (job->object) job->object[idx] = (float)object;
        }
    }
    if (B > 0) {
        if (st == TR_OK) /* a cancelled tile adds nothing: its pixels stay as they were */
            for (int32_t y = 0; y < bh; ++y) {
                const double *src = buf + (int64_t)y * bw * TR_FILM_CHANNELS;
                double *dst = job->film + ((int64_t)(by0 + y) * job->width + bx0) * TR_FILM_CHANNELS;
                for (int64_t k = 0; k < (int64_t)bw * TR_FILM_CHANNELS; ++k) dst[k] += src[k];
                if (sbuf)
                    for (int32_t x = 0; x < bw; ++x)
                        add_sums(job, (int64_t)(by0 + y) * job->width + bx0 + x, sbuf + ((int64_t)y * bw + x) * SUM_CHANNELS);
            }
        free(buf);
        free(sbuf);
    }
    return st;
}
