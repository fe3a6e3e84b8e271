/* shape.c: the shape kinds' table (shape.h), and the scene-level ray queries.
 *
 * intersectScene of the lecture: unbounded shapes (planes, unbounded SDFs) are tested one by
 * one, bounded ones through a top-level BVH over their world boxes.  Only the
 * closest hit gets its surface (point, normals, uv) computed.
 */
#include <stdlib.h>
#include <string.h>

#include "bsdf.h"
#include "emitter.h"
#include "shape.h"

#include "background.h"
#include "texture.h"

/* one line per kind, indexed by tr_object.type */
static const tr_shape_kind *const kinds[] = {
    [TR_SHAPE_PLANE] = &tr_plane_shape,
    [TR_SHAPE_SPHERE] = &tr_sphere_shape,
    [TR_SHAPE_MESH] = &tr_mesh_shape,
    [TR_SHAPE_SDF] = &tr_sdf_shape,
    [TR_SHAPE_HEIGHTFIELD] = &tr_heightfield_shape,
    [TR_SHAPE_DISK] = &tr_disk_shape,
    [TR_SHAPE_CYLINDER] = &tr_cylinder_shape,
    [TR_SHAPE_FACING_DISK] = &tr_facing_disk_shape,
};

const tr_shape_kind *tr_shape_kind_of(const tr_object *obj) {
    if (obj->type < 0 || obj->type >= (int32_t)(sizeof kinds / sizeof kinds[0])) return NULL;
    return kinds[obj->type];
}

/* every object's type has a kind: the binding refuses the others (module.c) */
static inline int object_intersect(const tr_scene *s, const tr_object *obj, const tr_ray *ray,
                                   tr_hit *hit, int any_hit) {
    return kinds[obj->type]->intersect(s, obj, ray, hit, any_hit);
}

static inline void object_surface(const tr_scene *s, const tr_object *obj, const tr_ray *ray,
                                  tr_hit *hit) {
    kinds[obj->type]->surface(s, obj, ray, hit);
}

typedef struct {
    const tr_scene *s;
    tr_ray *ray;
    tr_hit *hit;
    int any_hit;
} object_query;

static TR_ALWAYS_INLINE int object_leaf(void *ctx, int32_t first, int32_t count, double *tmax) {
    object_query *q = ctx;
    int found = 0;
    for (int32_t i = first; i < first + count; ++i) {
        int32_t oi = q->s->bounded[i];
        if (q->any_hit && q->s->objects[oi].light) continue; /* lights cast no shadow */
        tr_hit h;
        q->ray->tmax = *tmax;
        if (object_intersect(q->s, &q->s->objects[oi], q->ray, &h, q->any_hit)) {
            found = 1;
            if (q->any_hit) return 1;
            h.object = oi;
            *q->hit = h;
            *tmax = h.t;
        }
    }
    return found;
}

/* The bounded objects through the top-level BVH (ray's tmax lowered to the hit). */
static int traverse_top(const tr_scene *s, tr_ray *ray, tr_hit *hit, int any_hit) {
    object_query q = {s, ray, hit, any_hit};
    double tmax = ray->tmax;
    int found = tr_bvh_traverse(&s->top, ray->o, ray->d, ray->tmin, &tmax, any_hit, object_leaf, &q);
    ray->tmax = tmax;
    return found;
}

/* The world mesh, then the bounded objects through the top-level BVH; any_hit
 * stops at the first hit.  A handful of objects are tested one by one instead:
 * each has its own bounds test (a mesh's root node, a sphere's quadratic), and
 * the walk would cost more. */
static int traverse_objects(const tr_scene *s, tr_ray *ray, tr_hit *hit, int any_hit) {
    int found = 0;
    if (s->world.n > 0) { /* the flattened meshes first: usually most of the scene */
        found = tr_world_mesh_intersect(&s->world, s->objects, ray, hit, any_hit);
        if (found && any_hit) return 1;
    }
    if (s->n_bounded == 0) return found;
    if (s->n_bounded > s->direct_limit) return found | traverse_top(s, ray, hit, any_hit);
    object_query q = {s, ray, hit, any_hit};
    double tmax = ray->tmax;
    found |= object_leaf(&q, 0, s->n_bounded, &tmax);
    ray->tmax = tmax;
    return found;
}

/* The unbounded objects' closest hit (they come first in every closest-hit query). */
static int intersect_unbounded(const tr_scene *s, tr_ray *ray, tr_hit *hit) {
    int found = 0;
    for (int32_t i = 0; i < s->n_unbounded; ++i) {
        int32_t oi = s->unbounded[i];
        tr_hit h;
        if (object_intersect(s, &s->objects[oi], ray, &h, 0)) {
            h.object = oi;
            *hit = h;
            ray->tmax = h.t;
            found = 1;
        }
    }
    return found;
}

/* The closest hit's surface: point, normals, uv. */
static void finish_hit(const tr_scene *s, const tr_ray *ray, tr_hit *hit) {
    hit->err = 0.0; /* shapes that know their error set it */
    hit->shading = NULL;
    hit->tangent = v3(0, 0, 0); /* meshes with vertex tangents set it */
    hit->tangent_sign = 1.0;
    hit->dir = ray->d;
    object_surface(s, &s->objects[hit->object], ray, hit);
}

void tr_hit_uv(const tr_scene *s, tr_hit *hit) {
    const tr_object *o = &s->objects[hit->object];
    if (o->type == TR_SHAPE_SPHERE && !o->uv) tr_sphere_uv(o, hit);
}

int tr_intersect(const tr_scene *s, tr_ray *ray, tr_hit *hit) {
    int found = intersect_unbounded(s, ray, hit);
    found |= traverse_objects(s, ray, hit, 0);
    if (found) finish_hit(s, ray, hit);
    return found;
}

/* The unbounded objects' any hit (lights cast no shadow). */
static int occluded_unbounded(const tr_scene *s, const tr_ray *ray) {
    tr_ray r = *ray;
    tr_hit h;
    for (int32_t i = 0; i < s->n_unbounded; ++i)
        if (!s->objects[s->unbounded[i]].light && object_intersect(s, &s->objects[s->unbounded[i]], &r, &h, 1))
            return 1;
    return 0;
}

/* ---- the batch queries: traverse_objects for up to TR_BATCH rays at a time ----
 * Each ray meets the objects in the order traverse_objects gives it (the world
 * mesh, then the bounded objects in their order or through the top-level
 * tree), with its tmax lowered between them as there, so its hit is the same. */

/* Record object oi's hit h for ray i of the batch. */
static inline void take_hit(tr_ray *ray, tr_hit *hit, int *found, tr_hit h, int32_t oi) {
    h.object = oi;
    *hit = h;
    ray->tmax = h.t;
    *found = 1;
}

/* The closest hits of n <= TR_BATCH rays with the bounded objects. */
static void bounded_closest_many(const tr_scene *s, tr_ray *rays, tr_hit *hits, int *found, int n) {
    if (s->n_bounded > s->direct_limit) { /* the top-level tree: ray by ray */
        for (int i = 0; i < n; ++i) found[i] |= traverse_top(s, &rays[i], &hits[i], 0);
        return;
    }
    tr_hit h[TR_BATCH];
    int f[TR_BATCH];
    for (int32_t j = 0; j < s->n_bounded; ++j) {
        int32_t oi = s->bounded[j];
        const tr_object *obj = &s->objects[oi];
        if (obj->type == TR_SHAPE_MESH) {
            tr_mesh_intersect_many(&s->meshes[obj->mesh], obj, rays, h, f, n, 0);
            for (int i = 0; i < n; ++i)
                if (f[i]) take_hit(&rays[i], &hits[i], &found[i], h[i], oi);
        } else {
            for (int i = 0; i < n; ++i)
                if (object_intersect(s, obj, &rays[i], &h[i], 0)) take_hit(&rays[i], &hits[i], &found[i], h[i], oi);
        }
    }
}

/* Rays that share one origin (a pinhole camera's, a point light's) walk the same
 * nodes one after another, which stay in cache: side by side only costs them
 * (measured: 15 % on primary rays), so they go one at a time. */
static int one_origin(const tr_ray *r, int n) {
    for (int i = 1; i < n; ++i)
        if (r[i].o.x != r[0].o.x || r[i].o.y != r[0].o.y || r[i].o.z != r[0].o.z) return 0;
    return 1;
}

void tr_intersect_many(const tr_scene *s, tr_ray *rays, tr_hit *hits, int *found, int64_t n) {
    for (int64_t b = 0; b < n; b += TR_BATCH) {
        int m = n - b < TR_BATCH ? (int)(n - b) : TR_BATCH;
        tr_ray *r = rays + b;
        tr_hit *h = hits + b;
        int *f = found + b;
        if (one_origin(r, m)) {
            for (int i = 0; i < m; ++i) f[i] = tr_intersect(s, &r[i], &h[i]);
            continue;
        }
        for (int i = 0; i < m; ++i) f[i] = intersect_unbounded(s, &r[i], &h[i]);
        if (s->world.n > 0) {
            int fw[TR_BATCH];
            tr_world_mesh_intersect_many(&s->world, s->objects, r, h, fw, m, 0);
            for (int i = 0; i < m; ++i) f[i] |= fw[i];
        }
        if (s->n_bounded > 0) bounded_closest_many(s, r, h, f, m);
        for (int i = 0; i < m; ++i)
            if (f[i]) finish_hit(s, &r[i], &h[i]);
    }
}

/* Keep the rays of the batch that found no hit (f[i] == 0), in order. */
static int keep_unoccluded(tr_ray *r, int64_t *idx, const int *f, int n) {
    int live = 0;
    for (int i = 0; i < n; ++i)
        if (!f[i]) {
            r[live] = r[i];
            idx[live++] = idx[i];
        }
    return live;
}

void tr_occluded_many(const tr_scene *s, const tr_ray *rays, uint8_t *occluded, int64_t n) {
    tr_ray r[TR_BATCH];
    tr_hit h[TR_BATCH];
    int64_t idx[TR_BATCH]; /* ray r[i] of the batch is rays[idx[i]] */
    int f[TR_BATCH];
    for (int64_t b = 0; b < n; b += TR_BATCH) {
        int m = n - b < TR_BATCH ? (int)(n - b) : TR_BATCH, live = 0;
        if (one_origin(rays + b, m)) {
            for (int i = 0; i < m; ++i) occluded[b + i] = (uint8_t)tr_occluded(s, &rays[b + i]);
            continue;
        }
        for (int i = 0; i < m; ++i) {
            occluded[b + i] = (uint8_t)occluded_unbounded(s, &rays[b + i]);
            if (!occluded[b + i]) {
                r[live] = rays[b + i];
                idx[live++] = b + i;
            }
        }
        if (live > 0 && s->world.n > 0) {
            tr_world_mesh_intersect_many(&s->world, s->objects, r, h, f, live, 1);
            for (int i = 0; i < live; ++i) occluded[idx[i]] = (uint8_t)f[i];
            live = keep_unoccluded(r, idx, f, live);
        }
        if (live == 0 || s->n_bounded == 0) continue;
        if (s->n_bounded > s->direct_limit) { /* the top-level tree: ray by ray */
            for (int i = 0; i < live; ++i) occluded[idx[i]] = (uint8_t)traverse_top(s, &r[i], &h[i], 1);
            continue;
        }
        for (int32_t j = 0; j < s->n_bounded && live > 0; ++j) {
            const tr_object *obj = &s->objects[s->bounded[j]];
            if (obj->light) continue; /* lights cast no shadow */
            if (obj->type == TR_SHAPE_MESH) {
                tr_mesh_intersect_many(&s->meshes[obj->mesh], obj, r, h, f, live, 1);
            } else {
                for (int i = 0; i < live; ++i) f[i] = object_intersect(s, obj, &r[i], &h[i], 1);
            }
            for (int i = 0; i < live; ++i) occluded[idx[i]] = (uint8_t)f[i];
            live = keep_unoccluded(r, idx, f, live);
        }
    }
}

void tr_pass_through(tr_ray *ray, const tr_hit *hit) {
    ray->o = tr_offset_origin(hit->p, hit->ng, ray->d, hit->err);
    ray->tmin = 0.0;
    ray->tmax = TR_INF;
}

int tr_intersect_camera(const tr_scene *s, tr_ray *ray, tr_hit *hit) {
    if (s->n_camera_hidden == 0) return tr_intersect(s, ray, hit);
    tr_ray r = *ray;
    for (int pass = 0; pass < TR_CAMERA_PASSES; ++pass) {
        if (!tr_intersect(s, &r, hit)) return 0;
        if (!s->objects[hit->object].camera_hidden) {
            hit->t = v3_dot(v3_sub(hit->p, ray->o), ray->d) / v3_dot(ray->d, ray->d);
            ray->tmax = hit->t;
            return 1;
        }
        /* through the hidden surface, on along the same line: the near clip (tmin) lies behind
         * the hidden hit already, and tmax is measured from the camera ray's own origin */
        r.o = tr_offset_origin(hit->p, hit->ng, r.d, hit->err);
        double along = v3_dot(v3_sub(r.o, ray->o), ray->d) / v3_dot(ray->d, ray->d);
        r.tmin = tr_fmax(ray->tmin - along, 0.0);
        r.tmax = ray->tmax - along;
    }
    return 0;
}

int tr_occluded(const tr_scene *s, const tr_ray *ray) {
    if (occluded_unbounded(s, ray)) return 1;
    tr_ray r = *ray;
    tr_hit h;
    return traverse_objects(s, &r, &h, 1);
}

/* Which mesh objects go into the world mesh: the only user of their mesh (an
 * instanced mesh would be copied once per instance), watertight (the
 * Möller–Trumbore option keeps its own path).  A lone mesh of more than
 * TR_FLAT_LONE_MAX triangles is tested directly, in its own space: its world copy
 * (44 bytes of leaf data per triangle against 18) made random rays on a 1M-triangle
 * mesh 15 % slower, while a small one (a floor quad) saves every ray its trip into
 * object space and back.  Area emitters qualify: their sampling reads the same
 * rounded world vertices (emitter.c). */
#define TR_FLAT_LONE_MAX 65536
/* A mesh far from the world's origin for its size (a 0.8 m object moved by 1e6 m) loses its shape when its
 * vertices are rounded to float in world space: float keeps 24 bits of the largest coordinate, so the
 * rounding relative to the object's size grows as max|p| / extent.  The object's own vertices have that
 * ratio in object space; an object whose ratio in the world is more than TR_FLAT_PRECISION times its
 * object-space ratio (or 1, whichever is larger) would lose more than ten of its bits and stays in its own
 * space, where the ray is taken to it in double.  A pure rotation or scale, or a translation within a
 * few hundred sizes, is flattened as before. */
#define TR_FLAT_PRECISION 1024.0
static double ratio_of(const float b[6]) {
    double mag = 0.0, ext = 0.0;
    for (int a = 0; a < 3; ++a) {
        mag = tr_fmax(mag, tr_fmax(fabs(b[a]), fabs(b[a + 3])));
        ext = tr_fmax(ext, (double)b[a + 3] - b[a]);
    }
    return ext > 0.0 ? mag / ext : INFINITY;
}
/* the ratios of the mesh's box (its BVH's root) and of that box placed in the world (the object's
 * bounds, as the mesh kind computes them) */
static int keeps_precision(const tr_scene *s, const tr_object *o) {
    const tr_bvh *bvh = &s->meshes[o->mesh].bvh;
    float own_box[6] = {bvh->lo[0], bvh->lo[1], bvh->lo[2], bvh->hi[0], bvh->hi[1], bvh->hi[2]}, world_box[6];
    kinds[TR_SHAPE_MESH]->bounds(s, o, world_box);
    double own = ratio_of(own_box), world = ratio_of(world_box);
    if (!isfinite(world)) return !isfinite(own); /* flat in every axis either way: as it was */
    return world <= TR_FLAT_PRECISION * tr_fmax(isfinite(own) ? own : 1.0, 1.0);
}
static void mark_flat(tr_scene *s) {
    for (int32_t i = 0; i < s->n_objects; ++i) s->objects[i].flat = 0;
    if (!s->flatten) return;
    int32_t *users = calloc((size_t)s->n_meshes + 1, sizeof(int32_t));
    if (!users) return; /* no flattening: a correct, slower scene */
    for (int32_t i = 0; i < s->n_objects; ++i)
        if (s->objects[i].type == TR_SHAPE_MESH) users[s->objects[i].mesh]++;
    int32_t count = 0;
    for (int32_t i = 0; i < s->n_objects; ++i) {
        tr_object *o = &s->objects[i];
        o->flat = o->type == TR_SHAPE_MESH && users[o->mesh] == 1 && o->watertight && s->meshes[o->mesh].n_faces > 0 &&
                  (s->flatten == 2 || keeps_precision(s, o));
        count += o->flat;
    }
    free(users);
    if (count == 1)
        for (int32_t i = 0; i < s->n_objects; ++i)
            if (s->objects[i].flat && s->meshes[s->objects[i].mesh].n_faces > TR_FLAT_LONE_MAX) s->objects[i].flat = 0;
}

/* tr_material.reflect_only: as the material's kind says (a principled one with a constant spec_trans
 * of 0 reflects only); blends if both parts do, parts with a normal or bump map of their own left out (tr_bsdf_facing_normal
 * accounts for the material's own map only) */
static int reflects_only(const tr_scene *s, int32_t i, int depth) {
    const tr_material *m = &s->materials[i];
    if (depth > 16 || (depth > 0 && (m->normal_texture >= 0 || m->bump_texture >= 0))) return 0;
    if (m->type == TR_MAT_BLEND) return reflects_only(s, m->blend_a, depth + 1) && reflects_only(s, m->blend_b, depth + 1);
    const tr_bsdf_kind *k = tr_bsdf_kind_of(m);
    return k && k->reflects_only && k->reflects_only(s, m);
}

tr_status tr_scene_commit_materials(tr_scene *s) {
    for (int32_t i = 0; i < s->n_materials; ++i) {
        s->materials[i].mf_dcos = (s->estimator_off & TR_EST_VISIBLE) != 0;
        if (tr_material_commit(&s->materials[i], s->materials, i) != TR_OK) return TR_ERR_NOMEM;
    }
    for (int32_t i = 0; i < s->n_materials; ++i) {
        tr_material *m = &s->materials[i];
        if (m->type == TR_MAT_BLEND)
            m->blend_smooth = tr_bsdf_has_smooth(&s->materials[m->blend_a]) || tr_bsdf_has_smooth(&s->materials[m->blend_b]);
    }
    for (int32_t i = 0; i < s->n_materials; ++i) s->materials[i].reflect_only = reflects_only(s, i, 0);
    for (int32_t i = 0; i < s->n_materials; ++i) /* skip what no material reads: its unread numbers */
        s->materials[i].draw_reads = s->skip_unread ? tr_material_draw_reads(s, i) : TR_READS_ALL;
    for (int32_t i = 0; i < s->n_objects; ++i) { /* skip what no material reads: a sphere's uv */
        tr_object *o = &s->objects[i];
        o->uv = !s->skip_uv || tr_material_reads_uv(s, o->material) || tr_texture_reads_uv(s, o->emit_texture);
    }
    return TR_OK;
}

tr_status tr_scene_commit(tr_scene *s) {
    tr_status mst = tr_scene_commit_materials(s);
    if (mst != TR_OK) return mst;
    for (int32_t i = 0; i < s->n_meshes; ++i) tr_mesh_bounds_commit(&s->meshes[i]);
    int32_t n = s->n_objects;
    mark_flat(s);
    /* a BVH for each mesh an object walks on its own; none for a mesh whose every user is in
     * the world mesh (a Blender scene's meshes, each used once: their BVHs took half the build) */
    uint8_t *use = calloc((size_t)s->n_meshes + 1, 1); /* 1: used, 2: walked on its own */
    if (!use) return TR_ERR_NOMEM;
    for (int32_t i = 0; i < n; ++i)
        if (s->objects[i].type == TR_SHAPE_MESH) use[s->objects[i].mesh] |= s->objects[i].flat ? 1 : 2;
    tr_status mesh_st = TR_OK;
    for (int32_t i = 0; mesh_st == TR_OK && i < s->n_meshes; ++i)
        mesh_st = use[i] == 1 ? tr_mesh_commit_unindexed(&s->meshes[i]) : tr_mesh_commit(&s->meshes[i]);
    free(use);
    if (mesh_st != TR_OK) return mesh_st;
    tr_status wst = tr_world_mesh_build(s);
    if (wst != TR_OK) return wst;
    s->unbounded = malloc(sizeof(int32_t) * (size_t)(n > 0 ? n : 1));
    int32_t *bounded = malloc(sizeof(int32_t) * (size_t)(n > 0 ? n : 1));
    float *boxes = malloc(sizeof(float) * 6 * (size_t)(n > 0 ? n : 1));
    if (!s->unbounded || !bounded || !boxes) {
        free(bounded);
        free(boxes);
        return TR_ERR_NOMEM;
    }
    s->n_unbounded = 0;
    int32_t nb = 0;
    for (int32_t i = 0; i < n; ++i) {
        tr_object *o = &s->objects[i];
        const tr_shape_kind *k = kinds[o->type];
        if (!k->bounds || !k->bounds(s, o, o->bounds)) {
            s->unbounded[s->n_unbounded++] = i;
            continue;
        }
        if (o->flat) continue; /* a mesh in the world mesh (its bounds kept for its emitter) */
        memcpy(boxes + 6 * nb, o->bounds, sizeof o->bounds);
        bounded[nb++] = i;
    }
    tr_status est = tr_emitters_commit(s);
    if (est == TR_OK) est = tr_envmap_commit(s);
    if (est == TR_OK) est = tr_light_selection_commit(s);
    s->light_reads = s->skip_unread ? tr_emitter_sample_reads(s) : TR_READS_ALL;
    if (est != TR_OK) {
        free(bounded);
        free(boxes);
        return est;
    }
    tr_status st = tr_bvh_build(&s->top, boxes, nb, 2);
    free(boxes);
    if (st != TR_OK) {
        free(bounded);
        return st;
    }
    s->bounded = malloc(sizeof(int32_t) * (size_t)(nb > 0 ? nb : 1));
    if (!s->bounded) {
        free(bounded);
        return TR_ERR_NOMEM;
    }
    for (int32_t i = 0; i < nb; ++i) s->bounded[i] = bounded[s->top.order[i]];
    s->n_bounded = nb;
    free(bounded);
    return TR_OK;
}

void tr_scene_free(tr_scene *s) {
    if (s->base) { /* a scene of tr_scene_commit_materials over another's geometry: only its own parts */
        free(s->objects);
        for (int32_t i = 0; s->materials && i < s->n_materials; ++i) tr_material_free(&s->materials[i]);
        free(s->materials);
        free(s->textures);
        free(s->nodes);
        memset(s, 0, sizeof *s);
        return;
    }
    for (int32_t i = 0; i < s->n_meshes; ++i) {
        tr_bvh_free(&s->meshes[i].bvh);
        tr_free_large(s->meshes[i].faces);
        tr_free_large(s->meshes[i].face_ids);
        tr_free_large(s->meshes[i].owned);
        free(s->meshes[i].world);
        for (int32_t k = 0; k < s->meshes[i].n_attrs; ++k) free(s->meshes[i].attrs[k]);
        free(s->meshes[i].attrs);
    }
    free(s->meshes);
    free(s->objects);
    free(s->unbounded);
    for (int32_t i = 0; i < s->n_sdfs; ++i) {
        free(s->sdfs[i].ops);
        free(s->sdfs[i].params);
    }
    free(s->sdfs);
    for (int32_t i = 0; s->heightfields && i < s->n_heightfields; ++i) tr_heightfield_free(&s->heightfields[i]);
    free(s->heightfields);
    free(s->bounded);
    tr_bvh_free(&s->top);
    tr_world_mesh_free(&s->world);
    for (int32_t i = 0; i < s->n_emitters; ++i) free(s->emitters[i].cdf);
    free(s->emitters);
    free(s->delta_lights);
    free(s->light_pmf);
    free(s->light_cdf);
    free(s->light_bounds);
    free(s->light_tree);
    free(s->light_trail);
    free(s->light_top);
    for (int32_t i = 0; s->materials && i < s->n_materials; ++i) tr_material_free(&s->materials[i]);
    free(s->materials);
    free(s->textures);
    free(s->nodes);
    free(s->images);
    free(s->image_store);
    free(s->lights);
    tr_envmap_free(&s->background);
    memset(s, 0, sizeof *s);
}

void tr_placed_box_bounds(const tr_object *obj, const double lo[3], const double hi[3], int ulps, float bounds[6]) {
    double wlo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, whi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (int c = 0; c < 8; ++c) {
        vec3 w = xf_point(&obj->to_world, v3((c & 1) ? hi[0] : lo[0], (c & 2) ? hi[1] : lo[1], (c & 4) ? hi[2] : lo[2]));
        double wc[3] = {w.x, w.y, w.z};
        for (int i = 0; i < 3; ++i) {
            wlo[i] = wc[i] < wlo[i] ? wc[i] : wlo[i];
            whi[i] = wc[i] > whi[i] ? wc[i] : whi[i];
        }
    }
    /* rounding to float and stepping outward are monotonic: the extreme corners' steps are the
     * extremes of every corner's (six nextafterf a step, not 48) */
    for (int i = 0; i < 3; ++i) {
        float down = (float)wlo[i], up = (float)whi[i];
        for (int k = 0; k < ulps; ++k) {
            down = nextafterf(down, -HUGE_VALF);
            up = nextafterf(up, HUGE_VALF);
        }
        bounds[i] = down;
        bounds[i + 3] = up;
    }
}
