/* nodes.h: shader node programs, Blender's node graphs flattened for the shading point.
 *
 * A program is a run of rows (records.h's NODE, tr_node); row k computes register k, an RGB
 * triple (a float is the triple (f, f, f)), from constants, the hit and the registers of rows
 * before it; the program's value is its last row's.  The formulas are Cycles' (its SVM nodes),
 * in double precision; the exporter (addon/node_program.py) compiles Blender's graphs into rows.
 * The loader checks every row (tracer/scene/textures.py's NODE_OPS); nodes.c's tr_nodes_check
 * checks them again where they enter the core.
 */
#ifndef TR_NODES_H
#define TR_NODES_H

#include "scene.h"

typedef enum {
    TR_NODE_DATA = 0,        /* a ramp's table, in the rows just before it: numbers, no value */
    TR_NODE_VALUE = 1,       /* p[0..2] */
    TR_NODE_INPUT = 2,       /* sub: TR_NODE_IN_* */
    TR_NODE_TEXTURE = 3,     /* texture `texture` at the hit */
    TR_NODE_IMAGE = 4,       /* image texture `texture` at (x, y) of in[0] (through its uv map) */
    TR_NODE_MATH = 5,        /* sub: TR_MATH_*, on in[0..2].x; p[0]: clamp to [0, 1] */
    TR_NODE_VECTOR_MATH = 6, /* sub: TR_VMATH_*, on in[0], in[1], in[2] (in[2].x: a scale) */
    TR_NODE_MIX = 7,         /* sub: TR_BLEND_*; factor in[0].x, in[1] and in[2]; p[0]: clamp the factor,
                                p[1]: clamp the result */
    TR_NODE_SEPARATE = 8,    /* component sub of in[0] */
    TR_NODE_COMBINE = 9,     /* (in[0].x, in[1].x, in[2].x) */
    TR_NODE_MAP_RANGE = 10,  /* sub: TR_RANGE_*; value, from min, from max, to min, to max; p[0] clamp,
                                p[1] steps */
    TR_NODE_CLAMP = 11,      /* value, min, max; sub 1: the range's ends in either order */
    TR_NODE_RAMP = 12,       /* Cycles' 256-entry ColorRamp table, RGBA, in the data rows before it;
                                sub 1: interpolated (else constant); p[0] 1: its alpha */
    TR_NODE_TRANSFORM = 13,  /* p[0..11] a 3x4 affine (row-major) on in[0]; sub: TR_XFORM_* */
    TR_NODE_CHECKER = 14,    /* vector in[0], colours in[1], in[2], scale in[3].x; sub 1: its factor */
    TR_NODE_GRADIENT = 15,   /* sub: TR_GRADIENT_* of in[0] */
    TR_NODE_RGB_TO_BW = 16,  /* the luminance of in[0] */
    TR_NODE_INVERT = 17,     /* factor in[0].x, colour in[1] */
    TR_NODE_NOISE = 18,      /* Blender's Noise Texture (fBM of Perlin noise, 3-D): vector in[0], scale,
                                detail, roughness, distortion in[1..4].x; p[0] lacunarity, p[1] normalize;
                                sub 1: its colour (else its factor) */
    TR_NODE_FRESNEL = 19,    /* Cycles' Fresnel node: ior in[0].x; p[0] 1: the normal in[1] (else the hit's) */
    TR_NODE_LAYER_WEIGHT = 20, /* Cycles' Layer Weight: blend in[0].x; sub 0 its Fresnel, 1 its Facing;
                                  p[0] 1: the normal in[1] (else the hit's) */
    TR_NODE_VORONOI = 21,    /* Blender's Voronoi Texture, 3-D F1 of one octave: vector in[0], scale in[1].x,
                                randomness in[2].x, exponent in[3].x; sub: TR_VORONOI_*; p[0] the metric
                                (TR_METRIC_*) */
    TR_NODE_WAVE = 22,       /* Blender's Wave Texture: vector in[0], scale, distortion, detail, detail scale in
                                in[1..4].x; sub: the profile (TR_WAVE_SINE, _SAW, _TRIANGLE); p[0] rings (else
                                bands), p[1] the direction (x, y, z, diagonal / spherical), p[2] the detail's
                                roughness, p[3] the phase */
    TR_NODE_MAGIC = 23,      /* Blender's Magic Texture: vector in[0], scale in[1].x, distortion in[2].x; p[0]
                                the depth (0-10); sub 1: its factor (the colour's mean), else its colour */
    TR_NODE_CURVES = 24,     /* Cycles' RGB Curves: factor in[0].x, colour in[1]; its 256-entry RGB table (the
                                combined curve through each channel's) in the data rows before it, as a
                                ramp's; p[0], p[1] the table's x range, p[2] 1: extrapolated past it */
    TR_NODE_BRICK = 25,      /* Blender's Brick Texture: vector in[0], colours 1 and 2 and the mortar's in[1..3];
                                p: scale, mortar size, mortar smooth, bias, brick width, row height, offset,
                                offset frequency, squash, squash frequency; sub 1: its factor (the mortar) */
    TR_NODE_HSV = 26,        /* Cycles' Hue/Saturation/Value: hue, saturation, value, factor in[0..3].x, colour
                                in[4] */
    TR_NODE_KINDS = 27
} tr_node_op;

typedef enum {
    TR_NODE_IN_UV = 0,       /* (u, v, 0) */
    TR_NODE_IN_POSITION = 1, /* the hit point in the world */
    TR_NODE_IN_OBJECT = 2,   /* the hit point in its object's space */
    TR_NODE_IN_NORMAL = 3,   /* the shading normal in the world */
    TR_NODE_IN_INCOMING = 4, /* toward the viewer: the ray's direction reversed, unit length */
    TR_NODE_INPUTS = 5
} tr_node_input;

typedef enum {
    TR_MATH_ADD, TR_MATH_SUBTRACT, TR_MATH_MULTIPLY, TR_MATH_DIVIDE, TR_MATH_MULTIPLY_ADD, TR_MATH_POWER,
    TR_MATH_LOGARITHM, TR_MATH_SQRT, TR_MATH_INVERSE_SQRT, TR_MATH_ABSOLUTE, TR_MATH_EXPONENT, TR_MATH_MINIMUM,
    TR_MATH_MAXIMUM, TR_MATH_LESS_THAN, TR_MATH_GREATER_THAN, TR_MATH_SIGN, TR_MATH_COMPARE, TR_MATH_SMOOTH_MIN,
    TR_MATH_SMOOTH_MAX, TR_MATH_ROUND, TR_MATH_FLOOR, TR_MATH_CEIL, TR_MATH_TRUNC, TR_MATH_FRACT, TR_MATH_MODULO,
    TR_MATH_FLOORED_MODULO, TR_MATH_WRAP, TR_MATH_SNAP, TR_MATH_PINGPONG, TR_MATH_SINE, TR_MATH_COSINE,
    TR_MATH_TANGENT, TR_MATH_ARCSINE, TR_MATH_ARCCOSINE, TR_MATH_ARCTANGENT, TR_MATH_ARCTAN2, TR_MATH_SINH,
    TR_MATH_COSH, TR_MATH_TANH, TR_MATH_RADIANS, TR_MATH_DEGREES, TR_MATH_KINDS
} tr_math_op;

typedef enum {
    TR_VMATH_ADD, TR_VMATH_SUBTRACT, TR_VMATH_MULTIPLY, TR_VMATH_DIVIDE, TR_VMATH_MULTIPLY_ADD, TR_VMATH_CROSS,
    TR_VMATH_PROJECT, TR_VMATH_REFLECT, TR_VMATH_DOT, TR_VMATH_DISTANCE, TR_VMATH_LENGTH, TR_VMATH_SCALE,
    TR_VMATH_NORMALIZE, TR_VMATH_SNAP, TR_VMATH_FLOOR, TR_VMATH_CEIL, TR_VMATH_MODULO, TR_VMATH_WRAP,
    TR_VMATH_FRACTION, TR_VMATH_ABSOLUTE, TR_VMATH_MINIMUM, TR_VMATH_MAXIMUM, TR_VMATH_SINE, TR_VMATH_COSINE,
    TR_VMATH_TANGENT, TR_VMATH_KINDS
} tr_vmath_op;

typedef enum {
    TR_BLEND_MIX, TR_BLEND_ADD, TR_BLEND_MULTIPLY, TR_BLEND_SUBTRACT, TR_BLEND_SCREEN, TR_BLEND_DIVIDE,
    TR_BLEND_DIFFERENCE, TR_BLEND_EXCLUSION, TR_BLEND_DARKEN, TR_BLEND_LIGHTEN, TR_BLEND_OVERLAY, TR_BLEND_DODGE,
    TR_BLEND_BURN, TR_BLEND_SOFT_LIGHT, TR_BLEND_LINEAR_LIGHT, TR_BLEND_HUE, TR_BLEND_SATURATION, TR_BLEND_VALUE,
    TR_BLEND_COLOR, TR_BLEND_KINDS
} tr_blend_mode;

typedef enum { TR_RANGE_LINEAR, TR_RANGE_STEPPED, TR_RANGE_SMOOTHSTEP, TR_RANGE_SMOOTHERSTEP, TR_RANGE_KINDS } tr_range_mode;
typedef enum { TR_XFORM_POINT, TR_XFORM_VECTOR, TR_XFORM_NORMAL, TR_XFORM_KINDS } tr_xform_mode;
typedef enum {
    TR_GRADIENT_LINEAR, TR_GRADIENT_QUADRATIC, TR_GRADIENT_EASING, TR_GRADIENT_DIAGONAL, TR_GRADIENT_RADIAL,
    TR_GRADIENT_QUADRATIC_SPHERE, TR_GRADIENT_SPHERICAL, TR_GRADIENT_KINDS
} tr_gradient_kind;

typedef enum { TR_WAVE_SINE, TR_WAVE_SAW, TR_WAVE_TRIANGLE, TR_WAVE_PROFILES } tr_wave_profile;
typedef enum { TR_VORONOI_DISTANCE, TR_VORONOI_COLOR, TR_VORONOI_POSITION, TR_VORONOI_OUTPUTS } tr_voronoi_output;
typedef enum { TR_METRIC_EUCLIDEAN, TR_METRIC_MANHATTAN, TR_METRIC_CHEBYSHEV, TR_METRIC_MINKOWSKI, TR_METRICS } tr_metric;

#define TR_NODE_MAX_ROWS 1024 /* a program's rows at most (its registers live on the stack) */
#define TR_NODE_RAMP_SIZE 256 /* Cycles' RAMP_TABLE_SIZE */
#define TR_NODE_RAMP_ROWS (TR_NODE_RAMP_SIZE * 4 / 16)

/* the value of the program in rows [first, first + count) of s->nodes at the hit */
vec3 tr_nodes_eval(const tr_scene *s, int32_t first, int32_t count, const tr_hit *hit);
/* 0 when rows [first, first + count) of nodes form a valid program over n_textures textures
 * (textures: their types, so that a lookup never names a node program); else the bad row's
 * index in the program plus one */
int32_t tr_nodes_check(const tr_node *nodes, int32_t first, int32_t count, const tr_texture *textures,
                       int32_t n_textures);

#endif
