/* background.h: what a ray that leaves the scene sees. */
#ifndef TR_BACKGROUND_H
#define TR_BACKGROUND_H

#include "scene.h"

vec3 tr_background_eval(const tr_scene *s, vec3 d);

#endif
