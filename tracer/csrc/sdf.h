/* sdf.h: implicit surfaces as signed distance functions, compiled to a flat program.
 *
 * tracer/sdf.py compiles an SDF tree (primitives, distance operations, domain
 * operations, deformations) into postfix instructions; tr_sdf_eval runs them
 * with two small stacks: points (domain operations push a transformed point and
 * pop it back) and distances (primitives push, operations combine).  The
 * program is checked once (tr_sdf_check) so evaluation never over- or
 * underflows a stack.  Operations that do not preserve distance divide by
 * their Lipschitz bound so the result stays a distance bound (no overshoot).
 */
#ifndef TR_SDF_H
#define TR_SDF_H

#include "core.h"

enum {
    /* primitives: push a distance */
    TR_SD_SPHERE = 1,      /* r */
    TR_SD_BOX = 2,         /* bx by bz */
    TR_SD_ROUND_BOX = 3,   /* bx by bz r */
    TR_SD_TORUS = 4,       /* R r */
    TR_SD_CONE = 5,        /* c1 c2 (unit), the lecture's infinite cone */
    TR_SD_PLANE = 6,       /* nx ny nz h */
    TR_SD_CAPSULE = 7,     /* ax ay az bx by bz r */
    TR_SD_CYLINDER = 8,    /* r h */
    TR_SD_CAPPED_CONE = 9, /* h r1 r2 */
    TR_SD_ELLIPSOID = 10,  /* rx ry rz */
    TR_SD_OCTAHEDRON = 11, /* s */
    TR_SD_HEX_PRISM = 12,  /* r h */
    /* distance operations: pop two (a below b), push one */
    TR_OP_UNION = 32,
    TR_OP_SUBTRACT = 33,     /* a minus b: max(a, -b) (the lecture's opS(b, a)) */
    TR_OP_INTERSECT = 34,
    TR_OP_SMOOTH_UNION = 35, /* k */
    TR_OP_SMOOTH_SUBTRACT = 36,
    TR_OP_SMOOTH_INTERSECT = 37,
    /* domain operations: push / pop the current point */
    TR_OP_PUSH_TRANSFORM = 64, /* inverse 3x4 (12 numbers) */
    TR_OP_PUSH_REPEAT = 65,    /* cx cy cz nx ny nz (n < 0: infinite) */
    TR_OP_PUSH_TWIST = 66,     /* k */
    TR_OP_PUSH_BEND = 67,      /* k */
    TR_OP_POP = 68,            /* scale: d *= scale (Lipschitz or similarity factor) */
    TR_OP_POP_TWIST = 69,      /* k on: divide by the twist's local Lipschitz bound */
    TR_OP_POP_BEND = 70,       /* k on: divide by the bend's local Lipschitz bound */
    /* distance deformation: modify the top distance */
    TR_OP_DISPLACE = 96        /* kind amplitude frequency octaves gain lacunarity seed scale */
};

typedef enum { TR_MARCH_SPHERE = 0, TR_MARCH_FIXED = 1 } tr_march_method;
typedef enum { TR_NORMAL_CENTRAL = 0, TR_NORMAL_TETRAHEDRAL = 1 } tr_normal_method;

typedef struct {
    int32_t *ops;     /* 2 per instruction: opcode, offset into params */
    int32_t n_ops;
    double *params;
    int32_t n_params;
    int32_t method;   /* tr_march_method */
    double epsilon_abs, epsilon_rel; /* hit when |f| < (abs + rel t) */
    double step;          /* fixed-step marching: delta t */
    int32_t interpolate;  /* fixed step: linear interpolation of the crossing */
    double max_distance;
    int32_t max_steps;
    double omega;         /* over-relaxation factor (1: plain sphere tracing) */
    int32_t normal_method;
    double normal_eps_abs, normal_eps_rel;
    int32_t bounded;
    float bounds[6];      /* local bounds, when bounded */
} tr_sdf;

#define TR_SDF_STACK 32

/* 0 if the program is well formed (stack depths, parameter ranges). */
int tr_sdf_check(const tr_sdf *s);
double tr_sdf_eval(const tr_sdf *s, vec3 p);
vec3 tr_sdf_normal(const tr_sdf *s, vec3 p, double eps);

/* March the local ray o + t d for t in (t0, t1); returns 1 and *t_hit on a hit.
 * at_origin: t0 is where the ray starts (not a bounding-box entry), so a start on
 * the surface means a secondary ray leaving it.  Counts the evaluations in
 * *evals when not NULL. */
int tr_sdf_march(const tr_sdf *s, vec3 o, vec3 d, double t0, double t1, int at_origin,
                 double *t_hit, int64_t *evals);

#endif
