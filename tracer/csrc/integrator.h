/* integrator.h: from an eye ray to a colour.
 *
 * raycast: the lecture's ray casting: the eye ray's closest hit, shaded
 *          locally (ambient + diffuse + specular for every light), no shadow
 *          rays, no recursion.
 * whitted: the lecture's trace(): direct_illumination with one shadow ray per
 *          light sample, then reflection and refraction rays, recursively,
 *          stopped by the maximum depth AND by the ray's contribution (the
 *          product of the reflect/transmit weights along the path) falling
 *          to min_contribution or below.  On physically based materials the
 *          smooth lobes get direct light only and delta lobes recurse.
 * path:    physically based path tracing (path.c).
 */
#ifndef TR_INTEGRATOR_H
#define TR_INTEGRATOR_H

#include "rng.h"
#include "scene.h"

typedef enum { TR_INTEGRATOR_RAYCAST = 0, TR_INTEGRATOR_WHITTED = 1, TR_INTEGRATOR_PATH = 2 } tr_integrator_type;

typedef struct {
    int32_t integrator;
    int32_t independent;     /* sampler: 1 independent */
    int32_t sobol;           /* sampler: 1 Owen-scrambled Sobol' (0, 2) pairs (rng.h); neither: stratified */
    int32_t max_depth;       /* recursive bounces after the eye ray (0: none) */
    double min_contribution; /* stop a branch once its weight's max <= this */
    int32_t rr_depth;        /* path: Russian roulette from this depth on */
    int32_t transparent;     /* film transparent: camera rays that escape see no background (alpha 0) */
    int32_t hide_emitters;   /* path: camera rays collect no emission, the environment's or an emitter's
                              * (Mitsuba's hide_emitters); the surfaces hit still shade */
    /* path: Cycles' Light Paths: at most lobe_limit[k] bounces of each lobe kind (TR_LOBE_*; < 0:
     * no limit), and each contribution's channel sum clamped to clamp_direct (light reaching the
     * camera directly or after one bounce) or clamp_indirect (the rest); 0: no clamp */
    int32_t lobe_limit[TR_LOBE_KINDS];
    double clamp_direct, clamp_indirect;
    int32_t transparent_shadows; /* path: shadow rays pass masks, attenuated by 1 - opacity (Cycles' transparent
                                  * shadows; 0: a mask blocks them, as Mitsuba's path integrator) */
} tr_integrator_settings;

/* The sample's random numbers: stratified for the pixel, the lens, each classic
 * light's first sample, and the path tracer's light and BSDF samples and roulette of
 * every bounce (path.c); independent for the rest. */
typedef struct {
    tr_rng rng;
    uint32_t index, count;
    uint32_t nx, ny; /* the strata grid of `count` samples (tr_strata), computed once per tile */
    double inv_nx, inv_ny, inv_count; /* their reciprocals, likewise */
    uint64_t pixel_key;
    int independent; /* 1: i.i.d. uniform numbers, no strata */
    int sobol;       /* 1: Owen-scrambled Sobol' points instead of the multi-jittered strata */
} tr_sampler;

void tr_sampler_2d(tr_sampler *s, uint32_t dim, uint32_t sub, uint32_t subcount, double *u,
                   double *v);
/* one stratified number of dimension dim (the independent sampler: a uniform one) */
static inline double tr_sampler_1d(tr_sampler *s, uint32_t dim) {
    if (s->independent) return tr_rng_1d(&s->rng);
    if (s->sobol) return tr_sobol_1d(s->index, s->pixel_key, dim, &s->rng);
    return tr_sample_1d(s->index, s->count, s->inv_count, s->pixel_key, dim, &s->rng);
}

/* How many recursion depths of whitted's physically based direct light draw their light samples
 * from the stratified pattern; deeper ones draw independent numbers (the path tracer: every
 * bounce, path.c). */
#define TR_PATH_STRATA 8

/* First-hit arbitrary output variables. */
typedef struct {
    double depth; /* distance along the eye ray, +inf on a miss */
    vec3 normal;  /* world shading normal, 0 on a miss */
    vec3 albedo;  /* kd * base colour, 0 on a miss */
    vec3 emission;    /* path: the emission the camera ray collects directly (Cycles' Emit pass) */
    vec3 environment; /* path: the background the camera ray sees (Cycles' Env pass) */
    int32_t object; /* -1 on a miss */
    /* path, where split is set: Cycles' light passes.  light[k][0] is the light that reaches the
     * camera after one bounce off the first hit's lobes of kind k (TR_LOBE_DIFFUSE, _GLOSSY,
     * _TRANSMISSION), light[k][1] after more; color[k] that kind's share of the BSDF sample's
     * weight there (its albedo, in expectation).  Each contribution is split by the lobes' shares
     * of the BSDF at the first hit toward the light or the sampled direction (tr_bsdf_eval_split),
     * so the light passes sum with the emission and environment to the sample's radiance, but for
     * light through a mask's transparent part, which is in none of them. */
    int split;
    vec3 light[3][2];
    vec3 color[3];
} tr_aov;

/* Record the first hit's AOVs (raycast.c). */
void tr_fill_aov(const tr_scene *s, const tr_hit *hit, tr_aov *aov);

vec3 tr_direct_illumination(const tr_scene *s, const tr_hit *hit, vec3 wo, int shadows,
                            tr_sampler *smp, int first_hit);
/* transparent: a camera ray that escapes returns black (the film's alpha is 0 there) */
vec3 tr_raycast(const tr_scene *s, tr_ray ray, tr_sampler *smp, tr_aov *aov, int transparent);
vec3 tr_whitted(const tr_scene *s, tr_ray ray, const tr_integrator_settings *set, tr_sampler *smp,
                tr_aov *aov);
vec3 tr_path(const tr_scene *s, tr_ray ray, const tr_integrator_settings *set, tr_sampler *smp, tr_aov *aov);
/* Direct light at a physically based surface: every delta light, one sample of each area
 * emitter and of the environment, through shadow rays (used by whitted at recursion depth
 * `depth`; its samples are stratified for the first TR_PATH_STRATA depths). */
vec3 tr_direct_pbr(const tr_scene *s, const tr_hit *hit, vec3 wo, tr_sampler *smp, int depth);

#endif
