/* render.h: rendering one tile of one image over a range of sample indices.
 *
 * The Python layer splits an image into tiles and calls tr_render_tile from
 * several threads (the GIL released); tiles write disjoint pixels of shared
 * buffers.  Per pixel it accumulates the mean and the sum of squared
 * deviations M2 of the samples (Welford), so every render reports its own
 * noise: the per-sample variance is M2 / (n - 1) and the variance of the
 * pixel's mean M2 / (n (n - 1)).  Two ranges of samples merge exactly with the
 * parallel Welford formula (tracer/render.py).
 */
#ifndef TR_RENDER_H
#define TR_RENDER_H

#include "integrator.h"
#include "scene.h"

typedef struct {
    int32_t width, height;         /* whole image */
    int32_t x0, y0, x1, y1;        /* the tile: pixels [x0, x1) x [y0, y1) */
    uint32_t spp;                  /* samples per pixel of the whole render (sets strata) */
    uint32_t strata_x, strata_y;   /* tr_strata(spp), filled in by tr_render_tile */
    double inv_strata_x, inv_strata_y, inv_spp; /* their reciprocals, likewise */
    uint32_t sample_begin, sample_end; /* this call renders sample indices [begin, end) */
    uint64_t seed;
    tr_integrator_settings settings;
    float *mean;   /* width*height*3 */
    float *m2;     /* width*height*3, or NULL */
    float *depth;  /* width*height: minimum over samples, or NULL */
    float *normal; /* width*height*3: mean over samples, or NULL */
    float *albedo; /* width*height*3: mean over samples, or NULL */
    float *object; /* width*height: object id of the first sample, or NULL */
    float *alpha;  /* width*height: the fraction of camera rays that meet a surface, or NULL */
    volatile const int32_t *cancel; /* nonzero: stop at the next pixel */
    const uint8_t *mask; /* width*height: only pixels where nonzero are rendered (adaptive
                          * sampling's passes), or NULL for all; others are left untouched */
} tr_tile_job;

tr_status tr_render_tile(const tr_scene *s, const tr_camera *cam, const tr_tile_job *job);

/* One sample of one pixel (used by the tile loop and by tests). */
vec3 tr_render_sample(const tr_scene *s, const tr_camera *cam, const tr_tile_job *job, int32_t px,
                      int32_t py, uint32_t index, tr_aov *aov);

#endif
