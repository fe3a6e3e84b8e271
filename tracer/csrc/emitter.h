/* emitter.h: lights for the physically based integrators, in Mitsuba 3's units.
 *
 *   point        intensity I (W/sr): radiance arriving I / r^2 (a delta light)
 *   spot         the same, times Mitsuba's angular falloff (lights/spot.c)
 *   directional  irradiance E (W/m^2) from a fixed direction (delta)
 *   area         radiance L (W/m^2/sr) on any bounded shape, one-sided: emitted only
 *                toward the side the shape's normal points to; a sphere seen from outside
 *                sampled by the cone of directions it subtends, a mesh of up to eight
 *                triangles by their solid angle, others uniformly by area
 *   environment  the constant or image background as radiance from every direction,
 *                an image sampled by its luminance x sin(theta) table (background.c); a
 *                constant is not light-sampled by the path tracer (BSDF sampling finds it)
 *                and sampled uniformly over the sphere by Whitted's direct light
 * The path tracer chooses one light per next-event estimate by estimated power
 * (tr_light_selection_commit, emitter.c).
 */
#ifndef TR_EMITTER_H
#define TR_EMITTER_H

#include "scene.h"

typedef struct {
    vec3 wi;       /* unit direction to the light */
    double dist;   /* distance to the sampled point (inf for directional / environment) */
    vec3 L;        /* radiance (or radiance / pdf for delta lights, see `delta`) */
    double pdf;    /* solid-angle pdf of this sample, including the light selection */
    int delta;     /* 1: delta light, L already divided by the pdf */
} tr_emitter_sample;

/* Number of lights the path integrator samples among. */
int32_t tr_emitter_count(const tr_scene *s);
/* One light chosen by the selection (by u1, reused for the point on it; u0 is not read) and
 * sampled at p; pdf and L include the choice.  n: the
 * shading normal turned toward the viewer where the material reflects only (tr_material's
 * reflect_only: lights wholly behind it are weighed 0), else the zero vector. */
int tr_emitter_sample_at(const tr_scene *s, vec3 p, vec3 n, double u0, double u1, double u2, tr_emitter_sample *out);
/* Light k of the n_sampled, sampled at p without the choice (a mesh emitter's triangle by u1,
 * reused; u0 is not read). */
int tr_emitter_sample_light(const tr_scene *s, int32_t k, vec3 p, double u0, double u1, double u2,
                            tr_emitter_sample *out);
/* Which of tr_emitter_sample_at's numbers the scene's emitters read (TR_READS_U0 | TR_READS_U12,
 * scene.h): never u0; a lone point, spot or projector light neither; after tr_emitters_commit
 * and tr_envmap_commit. */
int tr_emitter_sample_reads(const tr_scene *s);
/* Radiance leaving an emitter hit toward -d, and the pdf NEE would have sampled it with. */
vec3 tr_area_radiance(const tr_scene *s, const tr_hit *hit, vec3 d);
double tr_area_pdf(const tr_scene *s, const tr_hit *hit, vec3 origin, vec3 n);
vec3 tr_environment(const tr_scene *s, vec3 d);
/* solid-angle pdf with which next-event estimation at p (normal n as tr_emitter_sample_at's)
 * samples direction d of the environment */
double tr_environment_pdf(const tr_scene *s, vec3 p, vec3 n, vec3 d);
/* The choice of light at p (normal n) by u0 in [0, 1): the light's index (of the n_sampled; -1:
 * none reaches p), *prob = tr_light_choice of it, *u_re u0 stretched back over [0, 1). */
int32_t tr_light_pick(const tr_scene *s, vec3 p, vec3 n, double u0, double *u_re, double *prob);
/* the probability that next-event estimation at p (normal n) chooses light k (of the n_sampled) */
double tr_light_choice(const tr_scene *s, vec3 p, vec3 n, int32_t k);
int tr_has_environment(const tr_scene *s);

tr_status tr_emitters_commit(tr_scene *s);
/* The path tracer's light selection (scene.h light_pmf), after tr_emitters_commit and
 * tr_envmap_commit and once every object's bounds are set. */
tr_status tr_light_selection_commit(tr_scene *s);

#endif
