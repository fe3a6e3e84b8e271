/* mesh.c: triangle meshes behind a BVH, placed in the world by instances.
 *
 * A mesh lives in object space; every object that uses it (an instance)
 * carries a 4x4 object->world transform.  The ray is taken to object space
 * with the inverse transform and its direction is NOT renormalised, so the hit
 * distance t is the same in both spaces and instances compare directly.
 * Smooth shading interpolates vertex normals with the barycentrics (Phong
 * normal interpolation); flat shading uses the face normal.
 */
#include <stdlib.h>

#include "../shape.h"

static inline vec3 vertex(const tr_mesh *m, uint32_t i) {
    const float *p = m->positions + 3 * (int64_t)i;
    return v3(p[0], p[1], p[2]);
}

/* the faces' boxes (6 floats each) */
static float *face_boxes(const tr_mesh *m) {
    float *boxes = malloc(sizeof(float) * 6 * (size_t)(m->n_faces > 0 ? m->n_faces : 1));
    if (!boxes) return NULL;
    for (int64_t f = 0; f < m->n_faces; ++f) {
        const uint32_t *tri = m->faces + 3 * f;
        for (int k = 0; k < 3; ++k) {
            float lo = HUGE_VALF, hi = -HUGE_VALF;
            for (int j = 0; j < 3; ++j) {
                float c = m->positions[3 * (int64_t)tri[j] + k];
                lo = tr_fminf(lo, c);
                hi = tr_fmaxf(hi, c);
            }
            boxes[6 * f + k] = lo;
            boxes[6 * f + k + 3] = hi;
        }
    }
    return boxes;
}

void tr_mesh_bounds_commit(tr_mesh *m) {
    for (int a = 0; a < 3; ++a) {
        m->bvh.lo[a] = HUGE_VALF;
        m->bvh.hi[a] = -HUGE_VALF;
    }
    /* the union of the faces' boxes: the root box the BVH build would give (the positions are
     * finite; a face's box is never empty) */
    for (int64_t f = 0; f < m->n_faces; ++f) {
        const uint32_t *tri = m->faces + 3 * f;
        for (int j = 0; j < 3; ++j) {
            const float *p = m->positions + 3 * (int64_t)tri[j];
            for (int a = 0; a < 3; ++a) {
                m->bvh.lo[a] = p[a] < m->bvh.lo[a] ? p[a] : m->bvh.lo[a];
                m->bvh.hi[a] = p[a] > m->bvh.hi[a] ? p[a] : m->bvh.hi[a];
            }
        }
    }
}

tr_status tr_mesh_commit_unindexed(tr_mesh *m) {
    uint32_t *ids = tr_alloc_large(sizeof(uint32_t) * (size_t)(m->n_faces > 0 ? m->n_faces : 1));
    if (!ids) return TR_ERR_NOMEM;
    for (int64_t i = 0; i < m->n_faces; ++i) ids[i] = (uint32_t)i;
    tr_free_large(m->face_ids);
    m->face_ids = ids;
    return TR_OK;
}

tr_status tr_mesh_commit(tr_mesh *m) {
    float *boxes = face_boxes(m);
    if (!boxes) return TR_ERR_NOMEM;
    tr_status st = tr_bvh_build(&m->bvh, boxes, m->n_faces, 4);
    free(boxes);
    if (st != TR_OK) return st;
    /* reorder faces into leaf order so leaves index them directly */
    uint32_t *faces = tr_alloc_large(sizeof(uint32_t) * 3 * (size_t)m->n_faces);
    uint32_t *ids = tr_alloc_large(sizeof(uint32_t) * (size_t)m->n_faces);
    if (!faces || !ids) {
        tr_free_large(faces);
        tr_free_large(ids);
        return TR_ERR_NOMEM;
    }
    for (int64_t i = 0; i < m->n_faces; ++i) {
        int32_t src = m->bvh.order[i];
        faces[3 * i] = m->faces[3 * (int64_t)src];
        faces[3 * i + 1] = m->faces[3 * (int64_t)src + 1];
        faces[3 * i + 2] = m->faces[3 * (int64_t)src + 2];
        ids[i] = (uint32_t)src;
    }
    tr_free_large(m->faces);
    m->faces = faces;
    m->face_ids = ids;
    free(m->bvh.order); /* face_ids holds the same */
    m->bvh.order = NULL;
    return TR_OK;
}

typedef struct {
    const tr_mesh *m;
    const tr_ray *r; /* in object space */
    tr_watertight_ray wt; /* set up at the first leaf: most rays miss the mesh's box */
    int watertight, wt_ready;
    tr_hit *hit;
} mesh_query;

static TR_ALWAYS_INLINE int mesh_leaf(void *ctx, int32_t first, int32_t count, double *tmax) {
    mesh_query *q = ctx;
    const tr_mesh *m = q->m;
    int found = 0;
    if (q->watertight && !q->wt_ready) {
        q->wt = tr_watertight_setup(q->r->o, q->r->d);
        q->wt_ready = 1;
    }
    for (int32_t i = first; i < first + count; ++i) {
        const uint32_t *tri = m->faces + 3 * (int64_t)i;
        double t, b1, b2;
        int h = q->watertight ? tr_triangle_intersect_watertight(&q->wt, m->positions + 3 * (int64_t)tri[0],
                                                                 m->positions + 3 * (int64_t)tri[1],
                                                                 m->positions + 3 * (int64_t)tri[2], q->r->tmin,
                                                                 *tmax, &t, &b1, &b2)
                              : tr_triangle_intersect(q->r->o, q->r->d, vertex(m, tri[0]), vertex(m, tri[1]),
                                                      vertex(m, tri[2]), q->r->tmin, *tmax, &t, &b1, &b2);
        if (h) {
            *tmax = t;
            q->hit->t = t;
            q->hit->prim = i; /* reordered index; surface() maps it back */
            q->hit->bu = b1;
            q->hit->bv = b2;
            found = 1;
        }
    }
    return found;
}

/* The query of one ray: the ray taken to object space (r), the leaf's context (q). */
static inline void mesh_query_start(mesh_query *q, tr_ray *r, const tr_mesh *m, const tr_object *obj,
                                    const tr_ray *ray, tr_hit *hit) {
    r->o = xf_point(&obj->to_object, ray->o);
    r->d = xf_vector(&obj->to_object, ray->d);
    r->tmin = ray->tmin;
    r->tmax = ray->tmax;
    q->m = m;
    q->r = r;
    q->watertight = obj->watertight;
    q->wt_ready = 0;
    q->hit = hit;
}

static int tr_mesh_intersect(const tr_mesh *m, const tr_object *obj, const tr_ray *ray, tr_hit *hit,
                      int any_hit) {
    tr_ray r;
    mesh_query q;
    mesh_query_start(&q, &r, m, obj, ray, hit);
    double tmax = r.tmax;
    return tr_bvh_traverse(&m->bvh, r.o, r.d, r.tmin, &tmax, any_hit, mesh_leaf, &q);
}

void tr_mesh_intersect_many(const tr_mesh *m, const tr_object *obj, const tr_ray *rays, tr_hit *hits, int *found,
                            int n, int any_hit) {
    tr_ray r[TR_BATCH];
    mesh_query mq[TR_BATCH];
    tr_bvh_query bq[TR_BATCH];
    for (int i = 0; i < n; ++i) {
        mesh_query_start(&mq[i], &r[i], m, obj, &rays[i], &hits[i]);
        bq[i] = (tr_bvh_query){r[i].o, r[i].d, r[i].tmin, r[i].tmax, &mq[i], 0};
    }
    tr_bvh_traverse_many(&m->bvh, bq, n, any_hit, mesh_leaf, (const char *)m->faces, 3 * sizeof(uint32_t));
    for (int i = 0; i < n; ++i) found[i] = bq[i].found;
}

static void tr_mesh_surface(const tr_mesh *m, const tr_object *obj, const tr_ray *ray, tr_hit *hit) {
    (void)ray;
    const uint32_t *tri = m->faces + 3 * (int64_t)hit->prim;
    double b1 = hit->bu, b2 = hit->bv, b0 = 1.0 - b1 - b2;
    /* the triangle as it was intersected: in object space, or (a flattened
     * object) the world mesh's rounded world-space vertices */
    const int flat = obj->flat;
    vec3 p0 = flat ? tr_world_vertex(m, obj, tri[0]) : vertex(m, tri[0]);
    vec3 p1 = flat ? tr_world_vertex(m, obj, tri[1]) : vertex(m, tri[1]);
    vec3 p2 = flat ? tr_world_vertex(m, obj, tri[2]) : vertex(m, tri[2]);
    /* the hit point from the barycentrics: its error is relative to the
     * triangle's coordinates, not to the ray's length */
    vec3 po = v3_add(v3_add(v3_scale(p0, b0), v3_scale(p1, b1)), v3_scale(p2, b2));
    hit->p = flat ? po : xf_point(&obj->to_world, po);
    /* the hit point's error: a few ulps of the coordinates that made it (pbrt's
     * gamma_7 sum |b_i p_i|), taken to the world through the transform */
    double mag = fabs(b0) * v3_max_abs(p0) + fabs(b1) * v3_max_abs(p1) + fabs(b2) * v3_max_abs(p2);
    if (flat) {
        hit->err = 1e-15 * 3.0 * mag;
    } else {
        vec3 tr = v3(obj->to_world.m[3], obj->to_world.m[7], obj->to_world.m[11]);
        double lin = 0.0;
        for (int k = 0; k < 12; ++k)
            if (k % 4 != 3) lin = tr_fmax(lin, fabs(obj->to_world.m[k]));
        hit->err = 1e-15 * (3.0 * lin * mag + v3_max_abs(tr));
    }
    vec3 cross = v3_cross(v3_sub(p1, p0), v3_sub(p2, p0));
    vec3 ng = v3_normalize(flat ? cross : xf_normal_by_inverse(&obj->to_object, cross));
    if (v3_is_zero(ng)) ng = v3(0, 0, 1); /* degenerate triangle: never hit, but be safe */
    vec3 ns = ng;
    if (obj->smooth && m->normals) {
        const float *n0 = m->normals + 3 * (int64_t)tri[0], *n1 = m->normals + 3 * (int64_t)tri[1],
                    *n2 = m->normals + 3 * (int64_t)tri[2];
        vec3 n = v3(b0 * n0[0] + b1 * n1[0] + b2 * n2[0], b0 * n0[1] + b1 * n1[1] + b2 * n2[1],
                    b0 * n0[2] + b1 * n1[2] + b2 * n2[2]);
        n = v3_normalize(xf_normal_by_inverse(&obj->to_object, n));
        /* zero or non-finite interpolated normals fall back to the face normal */
        if (!v3_is_zero(n) && isfinite(n.x + n.y + n.z)) {
            /* keep the shading normal on the geometric normal's side */
            ns = v3_dot(n, ng) < 0.0 ? v3_neg(n) : n;
        }
    }
    hit->ng = ng;
    hit->ns = ns;
    if (m->uvs) {
        const float *u0 = m->uvs + 2 * (int64_t)tri[0], *u1 = m->uvs + 2 * (int64_t)tri[1],
                    *u2 = m->uvs + 2 * (int64_t)tri[2];
        hit->u = b0 * u0[0] + b1 * u1[0] + b2 * u2[0];
        hit->v = b0 * u0[1] + b1 * u1[1] + b2 * u2[1];
        /* dp/du of the triangle's (u, v) parameterisation (a normal map's tangent) */
        double du0 = u1[0] - u0[0], dv0 = u1[1] - u0[1], du1 = u2[0] - u0[0], dv1 = u2[1] - u0[1];
        double det = du0 * dv1 - dv0 * du1;
        hit->dpdu = hit->dpdv = v3(0, 0, 0);
        if (det != 0.0) {
            vec3 e1 = v3_sub(p1, p0), e2 = v3_sub(p2, p0);
            vec3 dpdu = v3_scale(v3_sub(v3_scale(e1, dv1), v3_scale(e2, dv0)), 1.0 / det);
            vec3 dpdv = v3_scale(v3_sub(v3_scale(e2, du0), v3_scale(e1, du1)), 1.0 / det);
            hit->dpdu = flat ? dpdu : xf_vector(&obj->to_world, dpdu);
            hit->dpdv = flat ? dpdv : xf_vector(&obj->to_world, dpdv);
        }
    } else {
        hit->u = b1;
        hit->v = b2;
        hit->dpdu = hit->dpdv = v3(0, 0, 0);
    }
    if (m->tangents) {
        const float *t0 = m->tangents + 4 * (int64_t)tri[0], *t1 = m->tangents + 4 * (int64_t)tri[1],
                    *t2 = m->tangents + 4 * (int64_t)tri[2];
        vec3 t = v3(b0 * t0[0] + b1 * t1[0] + b2 * t2[0], b0 * t0[1] + b1 * t1[1] + b2 * t2[1],
                    b0 * t0[2] + b1 * t1[2] + b2 * t2[2]);
        hit->tangent = xf_vector(&obj->to_world, t); /* a tangent moves as a direction */
        hit->tangent_sign = t0[3] < 0.0f ? -1.0 : 1.0;  /* constant over a MikkTSpace face */
    }
    hit->prim = (int32_t)m->face_ids[hit->prim];
}

static void tr_mesh_bounds(const tr_mesh *m, const tr_object *obj, float bounds[6]) {
    const float *lo = m->bvh.lo, *hi = m->bvh.hi;
    if (m->n_faces == 0 || !(lo[0] <= hi[0])) {
        for (int i = 0; i < 3; ++i) {
            bounds[i] = HUGE_VALF;
            bounds[i + 3] = -HUGE_VALF;
        }
        return;
    }
    double l[3] = {lo[0], lo[1], lo[2]}, h[3] = {hi[0], hi[1], hi[2]};
    tr_placed_box_bounds(obj, l, h, 1, bounds);
}

static int mesh_intersect(const tr_scene *s, const tr_object *o, const tr_ray *r, tr_hit *h, int any_hit) {
    return tr_mesh_intersect(&s->meshes[o->mesh], o, r, h, any_hit);
}

static void mesh_surface(const tr_scene *s, const tr_object *o, const tr_ray *r, tr_hit *h) {
    tr_mesh_surface(&s->meshes[o->mesh], o, r, h);
}

static int mesh_bounds(const tr_scene *s, const tr_object *o, float b[6]) {
    tr_mesh_bounds(&s->meshes[o->mesh], o, b);
    return 1;
}

/* ---- as an area emitter (lights/emitter.c also samples a few triangles by their solid angle) ---- */

/* a vertex in the world: for a flattened object the world mesh's rounded vertex, so sampled
 * points and areas are on the triangles rays hit */
static vec3 emitter_vertex(const tr_mesh *m, const tr_object *o, uint32_t v) {
    if (o->flat) return tr_world_vertex(m, o, v);
    const float *p = m->positions + 3 * (int64_t)v;
    return xf_point(&o->to_world, v3(p[0], p[1], p[2]));
}

void tr_mesh_emitter_triangle(const tr_scene *s, const tr_object *o, int64_t f, vec3 *a, vec3 *b, vec3 *c) {
    const tr_mesh *m = &s->meshes[o->mesh];
    const uint32_t *tri = m->faces + 3 * f;
    *a = emitter_vertex(m, o, tri[0]);
    *b = emitter_vertex(m, o, tri[1]);
    *c = emitter_vertex(m, o, tri[2]);
}

static double tri_area(vec3 a, vec3 b, vec3 c) { return 0.5 * v3_length(v3_cross(v3_sub(b, a), v3_sub(c, a))); }

static tr_status mesh_emitter_commit(const tr_scene *s, const tr_object *o, tr_area_emitter *e) {
    const tr_mesh *m = &s->meshes[o->mesh];
    e->n = m->n_faces;
    e->cdf = malloc(sizeof(double) * (size_t)(m->n_faces > 0 ? m->n_faces : 1));
    if (!e->cdf) return TR_ERR_NOMEM;
    double acc = 0.0;
    for (int64_t f = 0; f < m->n_faces; ++f) {
        vec3 a, b, c;
        tr_mesh_emitter_triangle(s, o, f, &a, &b, &c);
        acc += tri_area(a, b, c);
        e->cdf[f] = acc;
    }
    e->area = acc;
    return TR_OK;
}

/* a triangle by area, then a uniform point in it; u1 chooses the triangle and is stretched over
 * the chosen one's share again (Mitsuba's sample_reuse), so the (u1, u2) pattern stays stratified
 * over the whole emitter, not per triangle */
static void mesh_emitter_point(const tr_scene *s, const tr_area_emitter *e, vec3 ref, double u0, double u1, double u2,
                               vec3 *p, vec3 *n, double *tu, double *tv) {
    (void)ref;
    (void)u0;
    const tr_object *o = &s->objects[e->object];
    const tr_mesh *m = &s->meshes[o->mesh];
    double target = u1 * e->area;
    int64_t lo = 0, hi = e->n - 1;
    while (lo < hi) {
        int64_t mid = (lo + hi) / 2;
        if (e->cdf[mid] < target) lo = mid + 1;
        else hi = mid;
    }
    double before = lo > 0 ? e->cdf[lo - 1] : 0.0, share = e->cdf[lo] - before;
    u1 = share > 0.0 ? tr_clamp((target - before) / share, 0.0, 1.0 - 0x1p-53) : 0.5;
    const uint32_t *tri = m->faces + 3 * lo;
    vec3 a, b, c;
    tr_mesh_emitter_triangle(s, o, lo, &a, &b, &c);
    double su = sqrt(u1);
    double b0 = 1.0 - su, b1 = u2 * su;
    *p = v3_add(v3_add(v3_scale(a, b0), v3_scale(b, b1)), v3_scale(c, 1.0 - b0 - b1));
    *n = v3_normalize(v3_cross(v3_sub(b, a), v3_sub(c, a)));
    if (m->uvs) {
        const float *t0 = m->uvs + 2 * (int64_t)tri[0], *t1 = m->uvs + 2 * (int64_t)tri[1],
                    *t2 = m->uvs + 2 * (int64_t)tri[2];
        double b2 = 1.0 - b0 - b1;
        *tu = b0 * t0[0] + b1 * t1[0] + b2 * t2[0];
        *tv = b0 * t0[1] + b1 * t1[1] + b2 * t2[1];
    }
}

/* a mesh emitter's plane, if every triangle lies in one and faces one way */
static int mesh_plane(const tr_scene *s, const tr_area_emitter *e, vec3 *n, double *d) {
    const tr_object *o = &s->objects[e->object];
    vec3 v0 = v3(0, 0, 0);
    double size = 0.0;
    for (int64_t f = 0; f < e->n; ++f) {
        vec3 a, b, c;
        tr_mesh_emitter_triangle(s, o, f, &a, &b, &c);
        vec3 nf = v3_cross(v3_sub(b, a), v3_sub(c, a));
        double len = v3_length(nf);
        if (!(len > 0.0)) continue; /* degenerate: emits nothing */
        nf = v3_scale(nf, 1.0 / len);
        if (size == 0.0) {
            *n = nf;
            v0 = a;
            size = 1.0;
        }
        if (!(v3_dot(nf, *n) > 1.0 - 1e-9)) return 0;
        double ext = tr_fmax(tr_fmax(v3_length(v3_sub(a, v0)), v3_length(v3_sub(b, v0))), v3_length(v3_sub(c, v0)));
        size = tr_fmax(size, ext);
        for (int j = 0; j < 3; ++j) {
            vec3 v = j == 0 ? a : (j == 1 ? b : c);
            if (fabs(v3_dot(*n, v3_sub(v, v0))) > 1e-9 * tr_fmax(size, v3_length(v0))) return 0;
        }
    }
    if (size == 0.0) return 0;
    /* the side a point must be on, with the plane's rounding: points a hair behind count as in
     * front (weighing a light that cannot reach p is only a little noise; missing one is bias) */
    *d = v3_dot(*n, v0) - 1e-7 * tr_fmax(size, v3_length(v0));
    return 1;
}

/* planar and one-sided if every triangle lies in one plane and faces one way; else the box's sphere */
static void mesh_emitter_bound(const tr_scene *s, const tr_area_emitter *e, tr_light_bound *b) {
    if (mesh_plane(s, e, &b->axis, &b->plane_d)) b->kind = TR_LB_PLANE;
}

const tr_shape_kind tr_mesh_shape = {
    .name = "mesh", .intersect = mesh_intersect, .surface = mesh_surface, .bounds = mesh_bounds,
    .emitter_commit = mesh_emitter_commit, .emitter_point = mesh_emitter_point, .emitter_bound = mesh_emitter_bound};
