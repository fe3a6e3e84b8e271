/* world_mesh.c: the mesh objects of a scene flattened into one world-space BVH.
 *
 * A ray that meets a mesh instance walks the top-level tree, takes itself into
 * the mesh's object space (a 3x4 transform), sets up its slab test again and
 * walks the mesh's tree.  For the common scene (a few dozen meshes, each used
 * once: the Cornell box is eight) that per-object work costs more than the
 * triangles.  So every mesh object that is the only user of its mesh is
 * transformed into the world once, when the scene is committed, and all their
 * triangles go behind one BVH (scene.h says which objects qualify).
 *
 * The world vertices are the object-space ones taken through to_world in double
 * and rounded to float (tr_world_vertex); the intersection, the hit point, its
 * error bound and the geometric normal all use these same rounded vertices
 * (tr_mesh_surface recomputes them bit for bit), so the surface a ray hits and
 * the one its spawned rays leave from are the same surface.  Shading normals,
 * uvs and attributes still come from the object-space mesh.
 */
#include <stdlib.h>
#include <string.h>

#include "../shape.h"

tr_status tr_world_mesh_build(tr_scene *s) {
    tr_world_mesh *w = &s->world;
    memset(w, 0, sizeof *w);
    int64_t n = 0;
    for (int32_t i = 0; i < s->n_meshes; ++i) {
        free(s->meshes[i].world);
        s->meshes[i].world = NULL;
    }
    for (int32_t i = 0; i < s->n_objects; ++i)
        if (s->objects[i].flat) n += s->meshes[s->objects[i].mesh].n_faces;
    if (n == 0) return TR_OK;
    /* each flattened mesh's world vertices, once (a flattened mesh has exactly one object) */
    for (int32_t i = 0; i < s->n_objects; ++i) {
        const tr_object *o = &s->objects[i];
        if (!o->flat) continue;
        tr_mesh *m = &s->meshes[o->mesh];
        float *wv = malloc(sizeof(float) * 3 * (size_t)(m->n_vertices > 0 ? m->n_vertices : 1));
        if (!wv) return TR_ERR_NOMEM; /* the meshes' world arrays made so far: freed with the scene */
        for (int64_t v = 0; v < m->n_vertices; ++v) {
            vec3 p = tr_world_vertex(m, o, (uint32_t)v); /* m->world is still NULL: computed */
            wv[3 * v] = (float)p.x;
            wv[3 * v + 1] = (float)p.y;
            wv[3 * v + 2] = (float)p.z;
        }
        m->world = wv;
    }
    if (n > INT32_MAX / 2) return TR_ERR_INVALID;
    float *tris = malloc(sizeof(float) * 9 * (size_t)n), *boxes = malloc(sizeof(float) * 6 * (size_t)n);
    int32_t *object = malloc(sizeof(int32_t) * (size_t)n), *face = malloc(sizeof(int32_t) * (size_t)n);
    if (!tris || !boxes || !object || !face) {
        free(tris);
        free(boxes);
        free(object);
        free(face);
        return TR_ERR_NOMEM;
    }
    int64_t k = 0;
    for (int32_t i = 0; i < s->n_objects; ++i) {
        const tr_object *o = &s->objects[i];
        if (!o->flat) continue;
        const tr_mesh *m = &s->meshes[o->mesh];
        for (int64_t f = 0; f < m->n_faces; ++f, ++k) {
            float *t = tris + 9 * k, *b = boxes + 6 * k;
            for (int c = 0; c < 3; ++c) {
                vec3 v = tr_world_vertex(m, o, m->faces[3 * f + c]); /* floats: exact both ways */
                t[3 * c] = (float)v.x;
                t[3 * c + 1] = (float)v.y;
                t[3 * c + 2] = (float)v.z;
            }
            for (int a = 0; a < 3; ++a) {
                float lo = t[a], hi = t[a];
                for (int c = 1; c < 3; ++c) {
                    lo = t[3 * c + a] < lo ? t[3 * c + a] : lo;
                    hi = t[3 * c + a] > hi ? t[3 * c + a] : hi;
                }
                b[a] = lo;
                b[a + 3] = hi;
            }
            object[k] = i;
            face[k] = (int32_t)f;
        }
    }
    tr_status st = tr_bvh_build(&w->bvh, boxes, n, 4);
    free(boxes);
    w->tris = tr_alloc_large(sizeof(float) * 9 * (size_t)n);
    w->object = malloc(sizeof(int32_t) * (size_t)n);
    w->face = malloc(sizeof(int32_t) * (size_t)n);
    if (st == TR_OK && (!w->tris || !w->object || !w->face)) st = TR_ERR_NOMEM;
    if (st == TR_OK) {
        /* into leaf order, so a leaf's triangles lie side by side */
        for (int64_t j = 0; j < n; ++j) {
            int32_t src = w->bvh.order[j];
            memcpy(w->tris + 9 * j, tris + 9 * (int64_t)src, sizeof(float) * 9);
            w->object[j] = object[src];
            w->face[j] = face[src];
        }
        free(w->bvh.order);
        w->bvh.order = NULL;
        w->n = n;
    }
    free(tris);
    free(object);
    free(face);
    if (st != TR_OK) tr_world_mesh_free(w);
    return st;
}

void tr_world_mesh_free(tr_world_mesh *w) {
    tr_bvh_free(&w->bvh);
    tr_free_large(w->tris);
    free(w->object);
    free(w->face);
    memset(w, 0, sizeof *w);
}

int64_t tr_world_mesh_bytes(const tr_world_mesh *w) {
    return w->n * (9 * 4 + 4 + 4) + tr_bvh_bytes(&w->bvh); /* the meshes' world vertices: counted with the meshes */
}

typedef struct {
    const tr_world_mesh *w;
    const tr_object *objects;
    int any_hit;
    const tr_ray *r;
    tr_watertight_ray wt; /* set up at the first leaf */
    int wt_ready;
    tr_hit *hit;
} world_query;

static TR_ALWAYS_INLINE int world_leaf(void *ctx, int32_t first, int32_t count, double *tmax) {
    world_query *q = ctx;
    const tr_world_mesh *w = q->w;
    if (!q->wt_ready) {
        q->wt = tr_watertight_setup(q->r->o, q->r->d);
        q->wt_ready = 1;
    }
    int found = 0;
    for (int32_t i = first; i < first + count; ++i) {
        const float *t = w->tris + 9 * (int64_t)i;
        double th, b1, b2;
        if (tr_triangle_intersect_watertight(&q->wt, t, t + 3, t + 6, q->r->tmin, *tmax, &th, &b1, &b2)) {
            if (q->any_hit && q->objects[w->object[i]].light) continue; /* lights cast no shadow */
            *tmax = th;
            q->hit->t = th;
            q->hit->object = w->object[i];
            q->hit->prim = w->face[i]; /* the mesh's leaf order; surface() maps it back */
            q->hit->bu = b1;
            q->hit->bv = b2;
            found = 1;
        }
    }
    return found;
}

static inline void world_query_start(world_query *q, const tr_world_mesh *w, const tr_object *objects,
                                     tr_ray *ray, tr_hit *hit, int any_hit) {
    q->w = w;
    q->objects = objects;
    q->any_hit = any_hit;
    q->r = ray;
    q->wt_ready = 0;
    q->hit = hit;
}

int tr_world_mesh_intersect(const tr_world_mesh *w, const tr_object *objects, tr_ray *ray, tr_hit *hit,
                            int any_hit) {
    world_query q;
    world_query_start(&q, w, objects, ray, hit, any_hit);
    double tmax = ray->tmax;
    int found = tr_bvh_traverse(&w->bvh, ray->o, ray->d, ray->tmin, &tmax, any_hit, world_leaf, &q);
    ray->tmax = tmax;
    return found;
}

void tr_world_mesh_intersect_many(const tr_world_mesh *w, const tr_object *objects, tr_ray *rays, tr_hit *hits,
                                  int *found, int n, int any_hit) {
    world_query wq[TR_BATCH];
    tr_bvh_query bq[TR_BATCH];
    for (int i = 0; i < n; ++i) {
        world_query_start(&wq[i], w, objects, &rays[i], &hits[i], any_hit);
        bq[i] = (tr_bvh_query){rays[i].o, rays[i].d, rays[i].tmin, rays[i].tmax, &wq[i], 0};
    }
    tr_bvh_traverse_many(&w->bvh, bq, n, any_hit, world_leaf, (const char *)w->tris, 9 * sizeof(float));
    for (int i = 0; i < n; ++i) {
        rays[i].tmax = bq[i].tmax;
        found[i] = bq[i].found;
    }
}
