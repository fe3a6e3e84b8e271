/* light.h: sampling the lights for direct illumination and shadow rays.
 *
 * Classic light units (the lecture's model): a light delivers an intensity E
 * (colour * intensity) at the shading point, divided by r^2 when the light's
 * falloff is "inverse_square" and left alone when it is "none" (the business
 * card's light).  Directional lights deliver E from a fixed direction.  Area
 * lights (rect, sphere) are sampled at a random point each time, which is then
 * treated as a point light of the same intensity: the business card's jittered
 * light, giving soft shadows when averaged over samples.  Lights are not
 * visible to camera rays.
 */
#ifndef TR_LIGHT_H
#define TR_LIGHT_H

#include "scene.h"

typedef struct {
    vec3 wi;      /* unit direction from the shading point to the light sample */
    double dist;  /* distance to the light sample (inf for directional) */
    vec3 E;       /* intensity arriving at the shading point */
} tr_light_sample;

/* One kind of light: what every light implements (its own file in lights/), registered once in
 * light.c's table.  The integrators and the light choice ask the kind, never the type. */
typedef struct {
    const char *name;
    /* the light arriving at p: direction, distance, intensity; u1, u2 place a point on an area
     * light or a direction in a sun's disk (the others ignore them); 0 when it cannot reach p
     * (outside a spot's cone, zero intensity, degenerate geometry) */
    int (*sample)(const tr_scene *s, const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out);
    /* The delta kinds (a point, spot, projector or sun) are the path tracer's lights, reached by
     * light sampling alone; the others (the business card's rectangle and sphere) have an extent,
     * and Whitted averages `samples` points of them.  For the delta kinds only: */
    int delta;
    /* the path tracer's light choice (emitter.c): the light's power b->phi and where it reaches
     * (b->kind, b->cos_cut), I its intensity's luminance, R the scene's bounding radius; b arrives
     * with c = position, axis = direction, kind TR_LB_OMNI and imp = 4 pi I */
    void (*bound)(const tr_light *l, double I, double R, tr_light_bound *b);
    /* which of (u1, u2) sample reads: TR_READS_U12 or 0 (NULL: none) */
    int (*reads)(const tr_light *l);
} tr_light_kind;

extern const tr_light_kind tr_point_light, tr_spot_light, tr_directional_light, tr_rect_light, tr_sphere_light,
    tr_projector_light;

/* The kind of l; NULL for an unknown type, which the binding refuses, so that the core's own
 * callers never meet one. */
const tr_light_kind *tr_light_kind_of(const tr_light *l);

/* l's kind's sample. */
int tr_light_sample_at(const tr_scene *s, const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out);

/* Cycles' spot edge: smoothstep of (cos theta - cos cutoff) / ((1 - cos cutoff) blend), 0 outside
 * the cone (spot lights, and the spot cone of an area emitter, lights/emitter.c). */
static inline double tr_spot_smoothstep(double cos_theta, double cos_cutoff, double blend) {
    if (cos_theta <= cos_cutoff) return 0.0;
    double ramp = (1.0 - cos_cutoff) * blend;
    double x = ramp > 0.0 ? tr_clamp((cos_theta - cos_cutoff) / ramp, 0.0, 1.0) : 1.0;
    return x * x * (3.0 - 2.0 * x);
}

/* Shared by the point-like lights: direction, distance and falloff to `pos`. */
int tr_light_toward(const tr_light *l, vec3 p, vec3 pos, tr_light_sample *out);

#endif
