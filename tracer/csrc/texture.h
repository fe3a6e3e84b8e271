/* texture.h: colour lookups (constant, checker, image through OpenImageIO). */
#ifndef TR_TEXTURE_H
#define TR_TEXTURE_H

#include "scene.h"

vec3 tr_texture_eval(const tr_scene *s, int32_t texture, double u, double v);
/* At a hit: as tr_texture_eval at the hit's (u, v), and mesh attributes (TR_TEX_ATTRIBUTE:
 * the triangle's corner values interpolated by the barycentrics; 0 off meshes). */
vec3 tr_texture_eval_hit(const tr_scene *s, int32_t texture, const tr_hit *hit);
/* Texture index `texture` (-1: none) reads the hit's texture coordinates: anything but a constant
 * (an index out of range counts as reading them). */
int tr_texture_reads_uv(const tr_scene *s, int32_t texture);
/* Texture index `texture` is a constant black (-1 and out of range: no). */
int tr_texture_is_zero(const tr_scene *s, int32_t texture);
/* The gradient of an image texture's luminance in the hit's (u, v) (bilinear: its exact
 * derivative; nearest and constants: 0; a node program: central differences); returns 0 for
 * textures without one (checkers, attributes). */
int tr_texture_gradient(const tr_scene *s, int32_t texture, const tr_hit *hit, double *dh_du, double *dh_dv);
/* Bilinear lookup of an image at (u, v), v = 0 at the bottom row; u wraps, v wraps
 * when wrap_v is set (textures) and is clamped otherwise (environment maps). */
vec3 tr_image_lookup(const tr_image *img, double u, double v, int wrap_v);
/* The general lookup: wrap modes per axis (TR_WRAP_*) and filter (TR_FILTER_*). */
vec3 tr_image_sample(const tr_image *img, double u, double v, int wrap_u, int wrap_v, int filter);

#endif
