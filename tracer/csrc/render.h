/* render.h: rendering one tile of one image over a range of sample indices.
 *
 * The Python layer splits an image into tiles and calls tr_render_tile from
 * several threads (the GIL released); tiles write disjoint pixels of shared
 * buffers.  Each sample goes to the film's accumulators (film.h): its own
 * pixel's, or by splatting every pixel's within the filter's radius, through
 * a buffer of the tile and an apron of tr_pixel_filter_border pixels that is
 * added to the image when the tile is done.  Tiles whose aprons overlap must
 * not run at the same time: tracer/render.py runs the tiles in four phases by
 * the parity of their column and row on a grid of tiles at least 2 borders
 * wide, so the sums are added in the same order whatever the thread count.
 * The accumulators add exactly across sample ranges (tracer/result.py).
 */
#ifndef TR_RENDER_H
#define TR_RENDER_H

#include "integrator.h"
#include "scene.h"
#include "film.h"

#define TR_LOBE_PASSES 27 /* 3 kinds x (direct, indirect, colour) x RGB */

/* the widest splat: a border of this many pixels (a radius up to 16.5 px) */
#define TR_FILM_MAX_BORDER 16

typedef struct {
    int32_t width, height;         /* whole image */
    int32_t x0, y0, x1, y1;        /* the tile: pixels [x0, x1) x [y0, y1) */
    uint32_t spp;                  /* samples per pixel of the whole render (sets strata) */
    uint32_t strata_x, strata_y;   /* tr_strata(spp), filled in by tr_render_tile */
    double inv_strata_x, inv_strata_y, inv_spp; /* their reciprocals, likewise */
    uint32_t sample_begin, sample_end; /* this call renders sample indices [begin, end) */
    uint64_t seed;
    tr_integrator_settings settings;
    tr_pixel_filter filter;        /* the pixel filter, tr_pixel_filter_init'ed */
    const tr_filter_table *table;  /* importance: the filter's table; NULL: box or splat */
    double *film;  /* width*height*TR_FILM_CHANNELS accumulators (film.h), added to */
    float *depth;  /* width*height: minimum over samples, or NULL */
    float *normal; /* width*height*3: mean over samples, or NULL */
    float *albedo; /* width*height*3: mean over samples, or NULL */
    /* The passes that add up to the image (path), filtered as the image is: each sample's value
     * times its film weight w, splatted as its radiance is, added to (divided by the film's sum w
     * afterwards, tracer/render.py), or NULL: */
    float *emission, *environment; /* width*height*3 */
    float *object; /* width*height: object id of the first sample, or NULL */
    float *lobes;  /* width*height*TR_LOBE_PASSES: the light passes (tr_aov), diffuse direct,
                    * indirect, colour, then glossy's, then transmission's */
    int32_t alpha; /* 1: the film's TR_FILM_WA sums each sample's alpha (its camera ray met a surface) */
    volatile const int32_t *cancel; /* nonzero: stop at the next pixel */
    const uint8_t *mask; /* width*height: only pixels where nonzero are rendered (adaptive
                          * sampling's passes), or NULL for all; others are left untouched */
} tr_tile_job;

tr_status tr_render_tile(const tr_scene *s, const tr_camera *cam, const tr_tile_job *job);

/* One sample of one pixel: its radiance; where in the image it was taken, (*xs, *ys) in
 * pixels; and its film weight *w (1, or f/p when the place was drawn from the filter). */
vec3 tr_render_sample(const tr_scene *s, const tr_camera *cam, const tr_tile_job *job, int32_t px,
                      int32_t py, uint32_t index, tr_aov *aov, double *xs, double *ys, double *w);

#endif
