/* light_tree.c: the light choice's importance and the tree over many lights (light_tree.h). */
#include "../light_tree.h"

#include <stdlib.h>
#include <string.h>

/* ---- one light's importance ---------------------------------------------------------------- */

/* The orientation bound at a point of normal n (unit, or zero: none) of a light in the sphere
 * (c, r) at offset d = p - c, |d|^2 = d2: cos(max(0, theta - alpha)) clamped to [0, 1], theta
 * the angle between n and the direction to c, alpha the angle the sphere subtends (Conty &
 * Kulla 2018's cos theta', the bound Cycles' light tree weighs by); 1 inside the sphere. */
static double facing_bound(vec3 n, vec3 d, double d2, double r) {
    if (n.x == 0.0 && n.y == 0.0 && n.z == 0.0) return 1.0;
    double r2 = r * r;
    if (!(d2 > r2)) return 1.0;
    double inv = 1.0 / sqrt(d2);
    double cos_t = -v3_dot(n, d) * inv, sin_a = r * inv, cos_a = sqrt(1.0 - sin_a * sin_a);
    if (cos_t >= cos_a) return 1.0;                             /* the normal points into the sphere */
    double sin_t = sqrt(tr_fmax(0.0, 1.0 - cos_t * cos_t));
    return tr_fmax(0.0, cos_t * cos_a + sin_t * sin_a);         /* cos(theta - alpha) */
}

double tr_light_importance(const tr_light_bound *b, vec3 p, vec3 n) {
    if (b->kind == TR_LB_INFINITE) return b->imp;
    vec3 d = v3_sub(p, b->c);
    double d2 = v3_dot(d, d);
    if (b->kind == TR_LB_PLANE && !(v3_dot(b->axis, p) > b->plane_d)) return 0.0;
    if (b->kind == TR_LB_CONE && !(v3_dot(b->axis, d) > b->cos_cut * sqrt(d2))) return 0.0;
    if (b->kind == TR_LB_OMNI && b->r > 0.0 && d2 < b->r * b->r * (1.0 - 1e-9)) return 0.0; /* inside a sphere */
    /* the bound widened by 1e-7 of the radius (and a zero radius by 1e-9 of d): rounding must
     * never weigh 0 a light that lights the point (a little noise the other way is harmless) */
    double f = facing_bound(n, d, d2, b->r * (1.0 + 1e-7) + 1e-9 * sqrt(d2));
    return f > 0.0 ? f * b->imp / tr_fmax(d2, tr_fmax(b->r * b->r, 1e-30)) : 0.0;
}

/* ---- a node's importance --------------------------------------------------------------------- */

/* cos(max(0, a - b)) and sin(max(0, a - b)) from the sines and cosines of angles a, b in [0, pi] */
static inline double cos_sub_clamped(double sin_a, double cos_a, double sin_b, double cos_b) {
    return cos_a > cos_b ? 1.0 : cos_a * cos_b + sin_a * sin_b;
}
static inline double sin_sub_clamped(double sin_a, double cos_a, double sin_b, double cos_b) {
    return cos_a > cos_b ? 0.0 : sin_a * cos_b - cos_a * sin_b;
}

static double node_importance(const tr_light_node *nd, vec3 p, vec3 n) {
    vec3 d = v3_sub(p, nd->c);
    double d2 = v3_dot(d, d);
    double r = nd->r * (1.0 + 1e-7) + 1e-9 * sqrt(d2); /* widened as tr_light_importance's bound */
    double r2 = r * r;
    /* the distance no less than half the radius (Cycles' clamp): a node about p weighs as its
     * lights would at a quarter of its extent, not at all of it, which starved the near lights */
    double den = tr_fmax(tr_fmax(d2, 0.25 * r2), 1e-30);
    if (!(d2 > r2)) return nd->imp / den; /* p within the bounds: any direction */
    double inv = 1.0 / sqrt(d2);
    double sin_b = r * inv, cos_b = sqrt(tr_fmax(0.0, 1.0 - sin_b * sin_b));
    double f = 1.0;
    if (nd->cos_o > -1.0) { /* the emission cone: theta' = max(0, theta_w - theta_o - theta_b) */
        double cos_w = tr_clamp(v3_dot(nd->w, d) * inv, -1.0, 1.0), sin_w = sqrt(1.0 - cos_w * cos_w);
        double cos_x = cos_sub_clamped(sin_w, cos_w, nd->sin_o, nd->cos_o);
        double sin_x = sin_sub_clamped(sin_w, cos_w, nd->sin_o, nd->cos_o);
        f = cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
        if (!(f > nd->cos_e)) return 0.0;
    }
    if (!(n.x == 0.0 && n.y == 0.0 && n.z == 0.0)) { /* the surface's side: max(0, theta_i - theta_b) */
        double cos_i = tr_clamp(-v3_dot(n, d) * inv, -1.0, 1.0), sin_i = sqrt(1.0 - cos_i * cos_i);
        double g = cos_sub_clamped(sin_i, cos_i, sin_b, cos_b);
        if (!(g > 0.0)) return 0.0;
        f *= g;
    }
    return f * nd->imp / den;
}

static inline double child_importance(const tr_scene *s, int32_t i, vec3 p, vec3 n) {
    const tr_light_node *nd = &s->light_tree[i];
    return nd->light >= 0 ? tr_light_importance(&s->light_bounds[nd->light], p, n) : node_importance(nd, p, n);
}

double tr_light_tree_weight(const tr_scene *s, vec3 p, vec3 n) {
    return s->n_light_nodes > 0 ? child_importance(s, 0, p, n) : 0.0;
}

/* The odds of the right child at an interior node: its share of the two importances (an infinite
 * one, p at a point light: that child alone); -1 where neither reaches p. */
static double right_share(const tr_scene *s, int32_t node, vec3 p, vec3 n) {
    double a = child_importance(s, node + 1, p, n), b = child_importance(s, s->light_tree[node].right, p, n);
    double t = a + b;
    if (!isfinite(t)) {
        a = isfinite(a) ? 0.0 : 1.0;
        b = isfinite(b) ? 0.0 : 1.0;
        t = a + b;
    }
    return t > 0.0 ? b / t : -1.0;
}

int32_t tr_light_tree_sample(const tr_scene *s, vec3 p, vec3 n, double *u, double *prob) {
    if (s->n_light_nodes == 0) return -1;
    int32_t node = 0;
    double pr = 1.0, x = *u;
    while (s->light_tree[node].light < 0) {
        double q = right_share(s, node, p, n);
        if (q < 0.0) return -1;
        if (x < 1.0 - q) { /* left: x stretched over [0, 1 - q) */
            x = x / (1.0 - q);
            pr *= 1.0 - q;
            node = node + 1;
        } else {
            x = (x - (1.0 - q)) / q;
            pr *= q;
            node = s->light_tree[node].right;
        }
        x = tr_clamp(x, 0.0, 1.0 - 0x1p-53);
    }
    *u = x;
    *prob = pr;
    return s->light_tree[node].light;
}

double tr_light_tree_prob(const tr_scene *s, vec3 p, vec3 n, int32_t k) {
    if (s->n_light_nodes == 0 || k < 0 || k >= s->n_sampled) return 0.0;
    uint64_t trail = s->light_trail[k];
    int32_t node = 0;
    double pr = 1.0;
    for (int depth = 0; s->light_tree[node].light < 0; ++depth) {
        double q = right_share(s, node, p, n);
        if (q < 0.0) return 0.0;
        if ((trail >> depth) & 1u) {
            pr *= q;
            node = s->light_tree[node].right;
        } else {
            pr *= 1.0 - q;
            node = node + 1;
        }
    }
    return s->light_tree[node].light == k ? pr : 0.0;
}

/* ---- building the tree ------------------------------------------------------------------------- */

/* What a subtree's lights span while it is built: a box, a cone of emission directions (w within
 * theta_o, falling off over theta_e beyond it; theta_o = pi: every direction), the imp sum. */
typedef struct {
    double lo[3], hi[3];
    vec3 w;
    double theta_o, theta_e, imp;
    int empty;
} span;

static span empty_span(void) {
    span a;
    memset(&a, 0, sizeof a);
    for (int i = 0; i < 3; ++i) {
        a.lo[i] = TR_INF;
        a.hi[i] = -TR_INF;
    }
    a.w = v3(0, 0, 1);
    a.empty = 1;
    return a;
}

static span light_span(const tr_light_bound *b) {
    span a = empty_span();
    double c[3] = {b->c.x, b->c.y, b->c.z};
    for (int i = 0; i < 3; ++i) {
        a.lo[i] = c[i] - b->r;
        a.hi[i] = c[i] + b->r;
    }
    a.imp = b->imp;
    a.empty = 0;
    if (b->kind == TR_LB_PLANE) { /* a one-sided planar emitter: the half space in front, by cos */
        a.w = b->axis;
        a.theta_o = 0.0;
        a.theta_e = 0.5 * TR_PI;
    } else if (b->kind == TR_LB_CONE) { /* a spot or projector: its cone, sharp */
        a.w = b->axis;
        a.theta_o = acos(tr_clamp(b->cos_cut, -1.0, 1.0));
        a.theta_e = 1e-6;
    } else { /* every direction */
        a.theta_o = TR_PI;
        a.theta_e = 0.5 * TR_PI;
    }
    return a;
}

/* v turned by angle t about the unit axis k (Rodrigues) */
static vec3 rotate(vec3 v, vec3 k, double t) {
    double c = cos(t), sn = sin(t);
    return v3_add(v3_add(v3_scale(v, c), v3_scale(v3_cross(k, v), sn)), v3_scale(k, v3_dot(k, v) * (1.0 - c)));
}

static double angle_of(vec3 a, vec3 b) { /* the angle between unit vectors, accurate near 0 and pi */
    double d = v3_dot(a, b);
    if (d < 0.0) return TR_PI - 2.0 * asin(tr_fmin(1.0, 0.5 * v3_length(v3_add(a, b))));
    return 2.0 * asin(tr_fmin(1.0, 0.5 * v3_length(v3_sub(a, b))));
}

/* The smallest cone holding cones (a, ta) and (b, tb) (pbrt-v4's DirectionCone union) */
static void cone_union(vec3 a, double ta, vec3 b, double tb, vec3 *w, double *t) {
    if (ta >= TR_PI || tb >= TR_PI) {
        *w = a;
        *t = TR_PI;
        return;
    }
    double td = angle_of(a, b);
    if (tr_fmin(td + tb, TR_PI) <= ta) {
        *w = a;
        *t = ta;
        return;
    }
    if (tr_fmin(td + ta, TR_PI) <= tb) {
        *w = b;
        *t = tb;
        return;
    }
    double to = 0.5 * (ta + td + tb);
    vec3 k = v3_cross(a, b);
    double kk = v3_dot(k, k);
    if (to >= TR_PI || !(kk > 0.0)) {
        *w = a;
        *t = TR_PI;
        return;
    }
    *w = v3_normalize(rotate(a, v3_scale(k, 1.0 / sqrt(kk)), to - ta));
    *t = to;
}

static span span_union(span a, span b) {
    if (a.empty) return b;
    if (b.empty) return a;
    span u;
    for (int i = 0; i < 3; ++i) {
        u.lo[i] = tr_fmin(a.lo[i], b.lo[i]);
        u.hi[i] = tr_fmax(a.hi[i], b.hi[i]);
    }
    cone_union(a.w, a.theta_o, b.w, b.theta_o, &u.w, &u.theta_o);
    u.theta_e = tr_fmax(a.theta_e, b.theta_e);
    u.imp = a.imp + b.imp;
    u.empty = 0;
    return u;
}

/* pbrt-v4's surface area orientation heuristic of a span, kr its box's stretch along the split
 * axis: imp x M_omega (the cone's measure: its solid angle, the falloff's cosine-weighted) x area */
static double span_cost(const span *a, double kr) {
    if (a->empty) return 0.0;
    double to = tr_fmin(a->theta_o, TR_PI), tw = tr_fmin(to + a->theta_e, TR_PI);
    double co = cos(to), so = sin(to);
    double m = 2.0 * TR_PI * (1.0 - co) + 0.5 * TR_PI * (2.0 * tw * so - cos(to - 2.0 * tw) - 2.0 * to * so + co);
    double e[3] = {a->hi[0] - a->lo[0], a->hi[1] - a->lo[1], a->hi[2] - a->lo[2]};
    double area = 2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0]);
    area += 1e-3 * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]); /* lights on a line or at a point still split */
    return a->imp * m * kr * area;
}

typedef struct {
    tr_scene *s;
    const span *spans;
    const vec3 *centre;
    int32_t next;
} builder;

static double coord(vec3 v, int a) { return a == 0 ? v.x : a == 1 ? v.y : v.z; }

/* Reorder idx[0, n) so that its first n / 2 entries have keys no greater than the rest's (a
 * quickselect on the median; key[] moves with idx[]). */
static void split_at_median(int32_t *idx, double *key, int32_t n) {
    int32_t lo = 0, hi = n - 1, want = n / 2;
    while (lo < hi) {
        double pivot = key[lo + (hi - lo) / 2];
        int32_t i = lo, j = hi;
        while (i <= j) {
            while (key[i] < pivot) ++i;
            while (key[j] > pivot) --j;
            if (i <= j) {
                double tk = key[i];
                key[i] = key[j];
                key[j] = tk;
                int32_t ti = idx[i];
                idx[i] = idx[j];
                idx[j] = ti;
                ++i;
                --j;
            }
        }
        if (want <= j) hi = j;
        else if (want >= i) lo = i;
        else break;
    }
}

#define BUCKETS 12

/* The first index of the right half of idx[0, n), partitioned in place (0 < mid < n). */
static int32_t split(builder *B, int32_t *idx, int32_t n, const span *all, int depth) {
    double clo[3] = {TR_INF, TR_INF, TR_INF}, chi[3] = {-TR_INF, -TR_INF, -TR_INF};
    for (int32_t i = 0; i < n; ++i)
        for (int a = 0; a < 3; ++a) {
            double c = coord(B->centre[idx[i]], a);
            clo[a] = tr_fmin(clo[a], c);
            chi[a] = tr_fmax(chi[a], c);
        }
    double ext[3] = {all->hi[0] - all->lo[0], all->hi[1] - all->lo[1], all->hi[2] - all->lo[2]};
    double emax = tr_fmax(ext[0], tr_fmax(ext[1], ext[2]));
    int best_axis = -1, best_cut = 0;
    double best = TR_INF;
    if (depth < 32) {
        for (int a = 0; a < 3; ++a) {
            if (!(chi[a] > clo[a]) || !(ext[a] > 0.0)) continue;
            span bucket[BUCKETS];
            for (int k = 0; k < BUCKETS; ++k) bucket[k] = empty_span();
            double scale = BUCKETS / (chi[a] - clo[a]);
            for (int32_t i = 0; i < n; ++i) {
                int k = (int)((coord(B->centre[idx[i]], a) - clo[a]) * scale);
                k = k < 0 ? 0 : k >= BUCKETS ? BUCKETS - 1 : k;
                bucket[k] = span_union(bucket[k], B->spans[idx[i]]);
            }
            double kr = emax / ext[a];
            span below[BUCKETS];
            below[0] = bucket[0];
            for (int k = 1; k < BUCKETS; ++k) below[k] = span_union(below[k - 1], bucket[k]);
            span above = empty_span();
            for (int cut = BUCKETS - 1; cut >= 1; --cut) { /* buckets [0, cut) left, [cut, 12) right */
                above = span_union(above, bucket[cut]);
                if (below[cut - 1].empty || above.empty) continue;
                double c = span_cost(&below[cut - 1], kr) + span_cost(&above, kr);
                if (c < best) {
                    best = c;
                    best_axis = a;
                    best_cut = cut;
                }
            }
        }
    }
    if (best_axis >= 0) {
        int a = best_axis;
        double scale = BUCKETS / (chi[a] - clo[a]);
        int32_t mid = 0;
        for (int32_t i = 0; i < n; ++i) {
            int k = (int)((coord(B->centre[idx[i]], a) - clo[a]) * scale);
            k = k < 0 ? 0 : k >= BUCKETS ? BUCKETS - 1 : k;
            if (k < best_cut) {
                int32_t t = idx[i];
                idx[i] = idx[mid];
                idx[mid++] = t;
            }
        }
        if (mid > 0 && mid < n) return mid;
    }
    /* deep, or nothing to split by: the median along the centres' widest axis */
    int a = 0;
    for (int k = 1; k < 3; ++k)
        if (chi[k] - clo[k] > chi[a] - clo[a]) a = k;
    double *key = malloc(sizeof(double) * (size_t)n);
    if (key) { /* (without memory: the halves as they lie, still a valid tree) */
        for (int32_t i = 0; i < n; ++i) key[i] = coord(B->centre[idx[i]], a);
        split_at_median(idx, key, n);
        free(key);
    }
    return n / 2;
}

static int32_t build(builder *B, int32_t *idx, int32_t n, int depth, uint64_t trail) {
    int32_t me = B->next++;
    span all = empty_span();
    for (int32_t i = 0; i < n; ++i) all = span_union(all, B->spans[idx[i]]);
    tr_light_node *nd = &B->s->light_tree[me];
    vec3 lo = v3(all.lo[0], all.lo[1], all.lo[2]), hi = v3(all.hi[0], all.hi[1], all.hi[2]);
    nd->c = v3_scale(v3_add(lo, hi), 0.5);
    nd->r = 0.5 * v3_length(v3_sub(hi, lo)) * (1.0 + 1e-9);
    nd->w = all.w;
    nd->cos_o = all.theta_o >= TR_PI ? -1.0 : cos(all.theta_o);
    nd->sin_o = all.theta_o >= TR_PI ? 0.0 : sin(all.theta_o);
    nd->cos_e = cos(tr_fmin(all.theta_e, 0.5 * TR_PI));
    nd->imp = all.imp;
    nd->right = -1;
    if (n == 1) {
        nd->light = idx[0];
        B->s->light_trail[idx[0]] = trail;
        return me;
    }
    nd->light = -1;
    int32_t mid = split(B, idx, n, &all, depth);
    build(B, idx, mid, depth + 1, trail);
    int32_t right = build(B, idx + mid, n - mid, depth + 1, trail | (1ull << depth));
    nd->right = right;
    return me;
}

tr_status tr_light_tree_build(tr_scene *s) {
    int32_t n = s->n_sampled, m = 0;
    for (int32_t k = 0; k < n; ++k) m += s->light_pmf[k] > 0.0 && s->light_bounds[k].kind != TR_LB_INFINITE;
    s->n_light_nodes = 0;
    if (m == 0) return TR_OK;
    s->light_tree = calloc((size_t)(2 * m - 1), sizeof(tr_light_node));
    s->light_trail = calloc((size_t)n, sizeof(uint64_t));
    int32_t *idx = malloc(sizeof(int32_t) * (size_t)m);
    span *spans = malloc(sizeof(span) * (size_t)n);
    vec3 *centre = malloc(sizeof(vec3) * (size_t)n);
    if (!s->light_tree || !s->light_trail || !idx || !spans || !centre) {
        free(idx);
        free(spans);
        free(centre);
        return TR_ERR_NOMEM;
    }
    m = 0;
    for (int32_t k = 0; k < n; ++k) {
        if (!(s->light_pmf[k] > 0.0 && s->light_bounds[k].kind != TR_LB_INFINITE)) continue;
        spans[k] = light_span(&s->light_bounds[k]);
        centre[k] = s->light_bounds[k].c;
        idx[m++] = k;
    }
    builder B = {s, spans, centre, 0};
    build(&B, idx, m, 0, 0);
    s->n_light_nodes = B.next;
    free(idx);
    free(spans);
    free(centre);
    return TR_OK;
}
