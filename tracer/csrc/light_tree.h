/* light_tree.h: choosing among many lights by what each can send to the shading point.
 *
 * The path tracer's light choice (emitter.c) weighs each light at the shading point p by an
 * importance: roughly 4 pi times the irradiance the light can send p at normal incidence, and 0
 * where it cannot reach p (tr_light_importance).  Up to TR_SPATIAL_LIGHTS lights every light is
 * weighed.  Past that, a binary tree over the bounded lights (Conty Estevez & Kulla 2018,
 * "Importance Sampling of Many Lights with Adaptive Tree Splitting"; the light trees of Cycles and
 * of pbrt-v4's BVHLightSampler): each node bounds its lights' positions by a sphere and their
 * emission directions by a cone, and a walk from the root picks one child at each node in
 * proportion to the node importances of the two, so a choice costs two importances per level
 * instead of one per light.  A node's importance is
 *     imp cos(theta') f_n / max(d^2, r^2 / 4),
 * imp the sum of its lights' imp, d the distance from p to the node's centre (no less than half
 * the radius r, as Cycles clamps it: at r itself a node about p is weighed as if its lights were
 * all r away: the second moment of the choice 5-9x the ideal odds' at r, 2.9x at r / 2, median
 * over points among a few thousand random lights), theta' =
 * max(0, theta_w - theta_o - theta_b) the smallest angle any of its lights' emission directions
 * can make with the direction to p (theta_w the angle between the cone's axis and the direction
 * from the centre to p, theta_o the cone's spread, theta_b the angle the bounding sphere subtends
 * at p), 0 where theta' >= theta_e (past every light's falloff), and f_n = cos(max(0, theta_i -
 * theta_b)) at a surface that only reflects (theta_i between the shading normal and the centre).
 * Each bound is conservative: a node weighs 0 only where none of its lights can reach p, so the
 * choice stays unbiased.  A leaf is weighed by its light's own tr_light_importance, as the flat
 * choice weighs it.  The tree is built top down, each split the one of 12 buckets along each axis
 * that minimises pbrt-v4's surface area orientation heuristic (power x the cone's solid-angle
 * measure x the box's area), by the median past depth 32 so that a light's way down the tree fits
 * 64 bits (tr_scene.light_trail). */
#ifndef TR_LIGHT_TREE_H
#define TR_LIGHT_TREE_H

#include "scene.h"

/* The choice's weight of one light at p (n: the shading normal turned toward the viewer where the
 * surface only reflects, else zero): imp / max(d^2, r^2) for a bounded light, times the facing
 * bound at n, 0 where it cannot reach p; imp for an unbounded one. */
double tr_light_importance(const tr_light_bound *b, vec3 p, vec3 n);

/* Build s->light_tree over the bounded lights with a positive light_pmf (after the light bounds). */
tr_status tr_light_tree_build(tr_scene *s);

/* The tree's weight at p beside the unbounded lights: its root's importance. */
double tr_light_tree_weight(const tr_scene *s, vec3 p, vec3 n);

/* Walk down from the root by *u (rescaled on each level to stay uniform for reuse): the light
 * reached (-1: none reaches p), *prob its probability given the tree. */
int32_t tr_light_tree_sample(const tr_scene *s, vec3 p, vec3 n, double *u, double *prob);

/* The probability that the walk at p reaches bounded light k. */
double tr_light_tree_prob(const tr_scene *s, vec3 p, vec3 n, int32_t k);

#endif
