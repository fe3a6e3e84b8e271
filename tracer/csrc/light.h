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

/* Returns 0 when the light cannot contribute at p (outside a spot cone,
 * zero intensity, degenerate geometry). */
int tr_light_sample_at(const tr_scene *s, const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out);

int tr_point_light_sample(const tr_light *l, vec3 p, tr_light_sample *out);
int tr_spot_light_sample(const tr_scene *s, const tr_light *l, vec3 p, tr_light_sample *out);
int tr_directional_light_sample(const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out);
int tr_rect_light_sample(const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out);
int tr_sphere_light_sample(const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out);
int tr_projector_light_sample(const tr_scene *s, const tr_light *l, vec3 p, tr_light_sample *out);

/* Shared by the point-like lights: direction, distance and falloff to `pos`. */
int tr_light_toward(const tr_light *l, vec3 p, vec3 pos, tr_light_sample *out);

#endif
