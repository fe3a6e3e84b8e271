/* background.h: what a ray that leaves the scene sees, and how to sample it. */
#ifndef TR_BACKGROUND_H
#define TR_BACKGROUND_H

#include "scene.h"

vec3 tr_background_eval(const tr_scene *s, vec3 d);

/* Envmap importance sampling: the density table (built once per scene), a direction drawn
 * from it with its solid-angle pdf, and the pdf of a given direction. */
tr_status tr_envmap_commit(tr_scene *s);
void tr_envmap_free(tr_background *bg);
int tr_envmap_sample(const tr_scene *s, double u1, double u2, vec3 *wi, double *pdf);
double tr_envmap_pdf(const tr_scene *s, vec3 d);

#endif
