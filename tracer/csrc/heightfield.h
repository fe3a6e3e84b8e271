/* heightfield.h: height fields z = h(x, y) in the shape's local frame (the
 * lecture's y = f(x, z) with our Z up), from a sample grid or a procedural
 * function, intersected by ray marching. */
#ifndef TR_HEIGHTFIELD_H
#define TR_HEIGHTFIELD_H

#include "core.h"

typedef enum { TR_HF_GRID = 0, TR_HF_FBM = 1, TR_HF_SINES = 2 } tr_heightfield_source;
typedef enum { TR_HF_FIXED = 0, TR_HF_ADAPTIVE = 1, TR_HF_SAFE = 2 } tr_heightfield_method;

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
    float *owned;
} tr_heightfield;

double tr_heightfield_h(const tr_heightfield *hf, double x, double y);
vec3 tr_heightfield_normal(const tr_heightfield *hf, double x, double y, double eps);
/* March the local ray o + t d over (t0, t1); 1 and *t_hit on a hit. */
int tr_heightfield_march(const tr_heightfield *hf, vec3 o, vec3 d, double t0, double t1,
                         int at_origin, double *t_hit, int64_t *evals);

#endif
