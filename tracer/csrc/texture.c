/* texture.c: procedural checker and image textures.
 *
 * Checker: colour1 where floor(u') + floor(v') is odd, colour0 where even,
 * with (u', v') = R(rotation) ((u, v) * scale) + offset (the record's scale and skew: its 2 x 2 matrix).  Images hold linear RGB (the loader
 * decodes sRGB files), are sampled bilinearly between texel centres or at the nearest
 * texel, and repeat, mirror or clamp outside [0, 1) (Mitsuba's bitmap modes).
 */
#include "texture.h"

#include <string.h>

#include "nodes.h"

/* a texel index outside [0, n) mapped back in: repeat, mirror (the image reflected about
 * its edges, edge texels repeated: -1 -> 0, n -> n - 1) or clamp */
static int64_t wrap_index(int64_t i, int64_t n, int wrap) {
    switch (wrap) {
        case TR_WRAP_CLAMP: return i < 0 ? 0 : (i >= n ? n - 1 : i);
        case TR_WRAP_MIRROR: {
            int64_t t = i % (2 * n);
            if (t < 0) t += 2 * n;
            return t < n ? t : 2 * n - 1 - t;
        }
        default: {
            int64_t t = i % n;
            return t < 0 ? t + n : t;
        }
    }
}

/* the four texels bilinear filtering blends at texel coordinates (x, y) (texel (i, j) covering
 * [i, i+1) x [j, j+1)), wrapped, and the weights of the second column and row */
typedef struct {
    int64_t x0, x1, y0, y1;
    double ax, ay;
} taps;

static taps bilinear_taps(double x, double y, int64_t w, int64_t h, int wrap_u, int wrap_v) {
    x -= 0.5;
    y -= 0.5;
    double fx = floor(x), fy = floor(y);
    taps t;
    t.ax = x - fx;
    t.ay = y - fy;
    t.x0 = wrap_index((int64_t)fx, w, wrap_u);
    t.x1 = wrap_index((int64_t)fx + 1, w, wrap_u);
    t.y0 = wrap_index((int64_t)fy, h, wrap_v);
    t.y1 = wrap_index((int64_t)fy + 1, h, wrap_v);
    return t;
}

vec3 tr_image_sample(const tr_image *img, double u, double v, int wrap_u, int wrap_v, int filter) {
    if (!img->pixels || img->width <= 0 || img->height <= 0) return v3(0, 0, 0);
    int64_t w = img->width, h = img->height;
    /* texel (i, j) covers [i, i+1) x [j, j+1) of (u W, (1 - v) H); row 0 is the top row */
    double x = u * (double)w, y = (1.0 - v) * (double)h;
    if (!(fabs(x) < 4e18 && fabs(y) < 4e18)) return v3(0, 0, 0);
    if (filter == TR_FILTER_NEAREST) {
        int64_t i = wrap_index((int64_t)floor(x), w, wrap_u), j = wrap_index((int64_t)floor(y), h, wrap_v);
        const float *p = img->pixels + 3 * (j * w + i);
        return v3(p[0], p[1], p[2]);
    }
    taps t = bilinear_taps(x, y, w, h, wrap_u, wrap_v);
    const float *p00 = img->pixels + 3 * (t.y0 * w + t.x0), *p10 = img->pixels + 3 * (t.y0 * w + t.x1),
                *p01 = img->pixels + 3 * (t.y1 * w + t.x0), *p11 = img->pixels + 3 * (t.y1 * w + t.x1);
    double c[3];
    for (int k = 0; k < 3; ++k)
        c[k] = (1 - t.ay) * ((1 - t.ax) * p00[k] + t.ax * p10[k]) + t.ay * ((1 - t.ax) * p01[k] + t.ax * p11[k]);
    return v3(c[0], c[1], c[2]);
}

vec3 tr_image_lookup(const tr_image *img, double u, double v, int wrap_v) {
    /* latitude does not wrap in an environment map: clamp rows at the poles */
    return tr_image_sample(img, u, v, TR_WRAP_REPEAT, wrap_v ? TR_WRAP_REPEAT : TR_WRAP_CLAMP, TR_FILTER_BILINEAR);
}

vec3 tr_texture_eval(const tr_scene *s, int32_t texture, double u, double v) {
    if (texture < 0 || texture >= s->n_textures) return v3(1, 1, 1);
    const tr_texture *t = &s->textures[texture];
    double uu = u * t->scale_u + v * t->skew_u + t->offset_u, vv = u * t->skew_v + v * t->scale_v + t->offset_v;
    switch (t->type) {
        case TR_TEX_CONSTANT: return t->color0;
        case TR_TEX_CHECKER: {
            double f = floor(uu) + floor(vv);
            if (!isfinite(f)) return t->color0;
            return fmod(fabs(f), 2.0) == 1.0 ? t->color1 : t->color0;
        }
        case TR_TEX_IMAGE: return tr_image_sample(&s->images[t->image], uu, vv, t->wrap, t->wrap, t->filter);
        case TR_TEX_NODES: { /* away from a hit (an emitter's texture by its uv): the uv alone */
            tr_hit h;
            memset(&h, 0, sizeof h);
            h.u = u;
            h.v = v;
            h.object = -1;
            h.prim = -1;
            return tr_nodes_eval(s, t->first, t->count, &h);
        }
        default: return v3(0, 0, 0);
    }
}

int tr_texture_is_zero(const tr_scene *s, int32_t t) {
    if (t < 0 || t >= s->n_textures) return 0;
    const tr_texture *x = &s->textures[t];
    return x->type == TR_TEX_CONSTANT && x->color0.x == 0.0 && x->color0.y == 0.0 && x->color0.z == 0.0;
}

int tr_texture_reads_uv(const tr_scene *s, int32_t texture) {
    return texture >= 0 && (texture >= s->n_textures || s->textures[texture].type != TR_TEX_CONSTANT);
}

vec3 tr_texture_eval_hit(const tr_scene *s, int32_t texture, const tr_hit *hit) {
    if (texture >= 0 && texture < s->n_textures && s->textures[texture].type == TR_TEX_ATTRIBUTE) {
        const tr_object *o = &s->objects[hit->object];
        if (o->type != TR_SHAPE_MESH || hit->prim < 0) return v3(0, 0, 0);
        const tr_mesh *m = &s->meshes[o->mesh];
        int32_t slot = s->textures[texture].image;
        if (slot < 0 || slot >= m->n_attrs || !m->attrs[slot] || hit->prim >= m->n_faces) return v3(0, 0, 0);
        const float *c = m->attrs[slot] + 9 * (int64_t)hit->prim;
        double b1 = hit->bu, b2 = hit->bv, b0 = 1.0 - b1 - b2;
        return v3(b0 * c[0] + b1 * c[3] + b2 * c[6], b0 * c[1] + b1 * c[4] + b2 * c[7],
                  b0 * c[2] + b1 * c[5] + b2 * c[8]);
    }
    if (texture >= 0 && texture < s->n_textures && s->textures[texture].type == TR_TEX_NODES)
        return tr_nodes_eval(s, s->textures[texture].first, s->textures[texture].count, hit);
    return tr_texture_eval(s, texture, hit->u, hit->v);
}

/* luminance of a texel */
static double texel_lum(const tr_image *img, int64_t i, int64_t j) {
    const float *p = img->pixels + 3 * (j * img->width + i);
    return TR_LUM_R * p[0] + TR_LUM_G * p[1] + TR_LUM_B * p[2];
}

int tr_texture_gradient(const tr_scene *s, int32_t texture, const tr_hit *hit, double *dh_du, double *dh_dv) {
    *dh_du = *dh_dv = 0.0;
    if (texture < 0 || texture >= s->n_textures) return 0;
    const tr_texture *t = &s->textures[texture];
    if (t->type == TR_TEX_NODES) {
        /* a node program: central differences of its luminance along u and v, the hit moved with
         * them (p by dp/du, dp/dv: what a program reads of the position changes with it too) */
        const double e = 1e-4;
        tr_hit h = *hit;
        double f[4];
        for (int k = 0; k < 4; ++k) {
            double du = k == 0 ? e : (k == 1 ? -e : 0.0), dv = k == 2 ? e : (k == 3 ? -e : 0.0);
            h.u = hit->u + du;
            h.v = hit->v + dv;
            h.p = v3_add(hit->p, v3_add(v3_scale(hit->dpdu, du), v3_scale(hit->dpdv, dv)));
            f[k] = tr_luminance(tr_nodes_eval(s, t->first, t->count, &h));
        }
        *dh_du = (f[0] - f[1]) / (2.0 * e);
        *dh_dv = (f[2] - f[3]) / (2.0 * e);
        return isfinite(*dh_du) && isfinite(*dh_dv);
    }
    if (t->type != TR_TEX_IMAGE) return t->type == TR_TEX_CONSTANT; /* constant: flat; others: unsupported */
    const tr_image *img = &s->images[t->image];
    if (!img->pixels || img->width <= 0 || img->height <= 0) return 0;
    int64_t w = img->width, h = img->height;
    double uu = hit->u * t->scale_u + hit->v * t->skew_u + t->offset_u;
    double vv = hit->u * t->skew_v + hit->v * t->scale_v + t->offset_v;
    double x = uu * (double)w, y = (1.0 - vv) * (double)h;
    if (!(fabs(x) < 4e18 && fabs(y) < 4e18)) return 0;
    if (t->filter == TR_FILTER_NEAREST) return 1; /* piecewise constant: zero gradient */
    taps b = bilinear_taps(x, y, w, h, t->wrap, t->wrap);
    double f00 = texel_lum(img, b.x0, b.y0), f10 = texel_lum(img, b.x1, b.y0), f01 = texel_lum(img, b.x0, b.y1),
           f11 = texel_lum(img, b.x1, b.y1);
    double dfdx = (f10 - f00) * (1.0 - b.ay) + (f11 - f01) * b.ay;
    double dfdy = (f01 - f00) * (1.0 - b.ax) + (f11 - f10) * b.ax;
    /* x = (s_u u + k_u v + o_u) W - 1/2, y = (1 - (k_v u + s_v v + o_v)) H - 1/2 */
    *dh_du = dfdx * (double)w * t->scale_u - dfdy * (double)h * t->skew_v;
    *dh_dv = dfdx * (double)w * t->skew_u - dfdy * (double)h * t->scale_v;
    return 1;
}
