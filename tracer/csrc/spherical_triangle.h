/* spherical_triangle.h: the solid angle a triangle subtends and directions drawn uniformly
 * in it, for sampling small emitters by the directions they cover (lights/emitter.c).
 *
 *   solid angle  Van Oosterom & Strackee 1983: for unit vectors a, b, c from p to the vertices,
 *                tan(Omega / 2) = |a . (b x c)| / (1 + a.b + b.c + c.a)
 *   sampling     Arvo 1995, "Stratified sampling of spherical triangles" (as pbrt-v4's
 *                SampleSphericalTriangle writes it): u1 picks the sub-triangle of area
 *                u1 Omega, u2 the point along its arc; uniform in solid angle, pdf 1 / Omega.
 */
#ifndef TR_SPHERICAL_TRIANGLE_H
#define TR_SPHERICAL_TRIANGLE_H

#include "core.h"

/* Below this solid angle (sr) the sampling's arithmetic loses its digits; emitter.c samples
 * such triangles by area instead (pbrt-v4 uses the same bound). */
#define TR_MIN_SPHERICAL_AREA 3e-4
/* Above it (nearly a hemisphere) the triangle is better sampled by area too. */
#define TR_MAX_SPHERICAL_AREA 6.22

double tr_triangle_solid_angle(vec3 p, vec3 a, vec3 b, vec3 c);
/* a direction from p drawn uniformly over the triangle's solid angle omega (its
 * tr_triangle_solid_angle at p, which the caller has already); 0 for a degenerate one */
int tr_spherical_triangle_sample(vec3 p, vec3 a, vec3 b, vec3 c, double omega, double u1, double u2, vec3 *wi);

#endif
