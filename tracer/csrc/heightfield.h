/* heightfield.h: height fields z = h(x, y) in the shape's local frame (the
 * lecture's y = f(x, z) with our Z up), from a sample grid or a procedural
 * function, intersected by ray marching. */
#ifndef TR_HEIGHTFIELD_H
#define TR_HEIGHTFIELD_H

#include "core.h"

typedef enum { TR_HF_GRID = 0, TR_HF_FBM = 1, TR_HF_SINES = 2 } tr_heightfield_source;
typedef enum { TR_HF_FIXED = 0, TR_HF_ADAPTIVE = 1, TR_HF_SAFE = 2 } tr_heightfield_method;

/* The min-max pyramid (Tevs, Ihrke and Seidel 2008's maximum mipmaps, with minima too: the
 * field is two-sided): level 0 splits the field into nx[0] x ny[0] cells, each level above
 * merges 2 x 2 cells; every cell keeps a lo and a hi that bound h over it (and a margin
 * around it), so a ray that passes above hi or below lo through a cell cannot meet the
 * surface there and is not marched through it. */
#define TR_HF_LEVELS 24
typedef struct {
    int32_t levels;                            /* 0: no pyramid */
    int32_t nx[TR_HF_LEVELS], ny[TR_HF_LEVELS]; /* cells per level */
    double inv_cx[TR_HF_LEVELS], inv_cy[TR_HF_LEVELS]; /* 1 / cell size */
    double cx[TR_HF_LEVELS], cy[TR_HF_LEVELS];
    int64_t first[TR_HF_LEVELS];               /* the level's first cell in lohi */
    float *lohi;                               /* (lo, hi) per cell */
    float *lip;                                /* level 0: a bound on |grad h| per cell */
} tr_hf_pyramid;

typedef struct {
    int32_t source;
    const float *grid; /* ny rows of nx samples, row 0 at +y; values times `height` */
    int32_t nx, ny;
    double size_x, size_y; /* the field covers [-size/2, size/2] in x and y */
    double height;         /* grid: metres per unit sample; procedural: amplitude */
    double offset;         /* added to every height */
    double frequency, gain, lacunarity; /* fbm; sines use frequency */
    int32_t octaves;
    uint32_t seed;
    double zmin, zmax;     /* bounds of h */
    double lipschitz;      /* bound on |grad h| */
    /* marching (the lecture's castRay and its optimisations) */
    int32_t method;
    double delt, mint, maxt; /* fixed step, first t, last t */
    double adaptive;       /* adaptive: step = max(delt, adaptive * t) */
    int32_t interpolate;   /* root of the line through the last two samples */
    double epsilon_abs, epsilon_rel; /* safe mode's convergence threshold */
    int32_t max_steps;
    double normal_eps, normal_eps_rel;
    int32_t skip_empty;    /* march only where the pyramid says the surface may be */
    double over_relaxation; /* safe: the most a step is stretched (checked; 1: plain steps) */
    tr_hf_pyramid pyramid;
    float box[6];          /* [-size/2, size/2] x [zmin, zmax], two float ulps wider */
    float *owned;
} tr_heightfield;

/* Once the settings are in: the box (hf->box) and the pyramid (none when skip_empty is off);
 * TR_ERR_NOMEM. */
tr_status tr_heightfield_commit(tr_heightfield *hf);
void tr_heightfield_free(tr_heightfield *hf);

double tr_heightfield_h(const tr_heightfield *hf, double x, double y);
vec3 tr_heightfield_normal(const tr_heightfield *hf, double x, double y, double eps);
/* March the local ray o + t d over (t0, t1); 1 and *t_hit on a hit. */
int tr_heightfield_march(const tr_heightfield *hf, vec3 o, vec3 d, double t0, double t1,
                         int at_origin, double *t_hit, int64_t *evals);

#endif
