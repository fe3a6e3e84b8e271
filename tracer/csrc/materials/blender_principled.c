/* blender_principled.c: Blender's Principled BSDF as Cycles renders it (Principled v2 of
 * Blender 4 and 5: intern/cycles/kernel/svm/closure.h and closure/bsdf_microfacet.h), so that
 * a Blender material looks here as it does in Cycles.  Read in the local shading frame turned
 * to the viewer (lo.z > 0; from behind, lo and li are mirrored and the glass sees 1 / ior, as
 * Cycles flips the normal of a back face); eval returns f cos theta_li.
 *
 * The layers, top down, each scaling the weight W of those below (W starts at 1):
 *   coat       coat W x GGX reflection (alpha_c = coat_roughness^2, exact dielectric Fresnel of
 *              coat_ior); then W *= 1 - coat A_c(mu), A_c = F0 + (1 - F0) s_ior(r_c, mu, coat_ior),
 *              and W *= lerp(1, coat_tint^(1 / cos_t), coat), cos_t the refracted viewing cosine
 *   metallic   metallic W x GGX reflection with the F82-tint Fresnel (Kutz et al.): F0 = base,
 *              F(c) = F0 + (1 - F0)(1 - c)^5 - b c (1 - c)^6, b set so F(1/7) is Schlick's times
 *              min(specular_tint, 1); W *= 1 - metallic
 *   glass      transmission W x GGX glass: reflection F, transmission (1 - F) sqrt(base), where
 *              F = f0 + (1 - f0) s, f0 = F0(ior) specular_tint, s = (F_d - F0) / (1 - F0) of the
 *              exact dielectric F_d (Cycles' generalised Schlick with exponent -ior);
 *              W *= 1 - transmission
 *   specular   W x GGX reflection of index eta_s (ior, or from F0(ior) 2 specular_ior_level when the
 *              level is not 0.5), F as the glass's with f0 = F0(eta_s) specular_tint;
 *              W *= 1 - max(A_s(mu)), A_s = darkening (f0 + (1 - f0) s_ior(r, mu, eta_s))
 *   diffuse    base W / pi (Lambert)
 * GGX of alpha = roughness^2 (at least 1e-3: a mirror is a very narrow lobe here; the specular
 * and metallic lobes anisotropic as Cycles makes them, alpha_x = alpha / a along the tangent and
 * alpha_y = alpha a, a = sqrt(1 - 0.9 anisotropic), the tangent the texture's dp/du turned by
 * anisotropic_rotation turns about the normal) with
 * height-correlated Smith masking G2 = 1 / (1 + Lambda_o + Lambda_i), f = F D G2 / (4 cos_o cos_i)
 * and Walter's transmission (radiance scaled by 1 / eta^2, as the other dielectrics here; for a
 * closed object the same image as Cycles', which does not scale).  Every microfacet lobe but the
 * coat is multiplied by Cycles' multiple-scattering compensation 1 + F_ms (1 - E) / E,
 * F_ms = F_ss E_avg / (1 - F_ss (1 - E_avg)) (Kulla and Conty 2017), E the lobe's albedo at the
 * viewer's mu (tables in blender_principled_tables.h, their definitions in
 * tools/gen_principled_tables.py), F_ss its mean Fresnel; the darkening is that factor times E.
 *
 * Variants (tr_material.fresnel, scene.h): TR_BP_SINGLE_SCATTER drops the compensation (the
 * GGX distribution; the layering then uses the bare albedo estimates), TR_BP_METAL_CONSTANT makes
 * the metallic lobe's Fresnel the base colour at every angle (Cycles' Glossy BSDF), and
 * TR_BP_GLASS_COLOR tints the glass's reflection and transmission by the base colour, its f0
 * untinted (Cycles' Glass BSDF).
 *
 * Sampling: a lobe in proportion to its weight times its estimated albedo (as Cycles' sample
 * weights), the diffuse by the cosine, the microfacet lobes by the visible normals; the glass
 * reflects with probability clamp(F_d(lo.h), 1/8, 7/8); the pdf is the mixture's (one-sample MIS
 * between the lobes).  Sheen, subsurface and thin film are not modelled (the exporter warns).
 */
#include "../bsdf.h"
#include "../microfacet.h"
#include "../texture.h"
#include "../warp.h"
#include "blender_principled_tables.h"
#include "lobes.h"

#define BP_CUTOFF 1e-5 /* Cycles' CLOSURE_WEIGHT_CUTOFF */
#define BP_ALPHA_MIN 1e-3

enum { BP_DIFFUSE = 0, BP_SPECULAR, BP_METAL, BP_GLASS, BP_COAT, BP_LOBES };

typedef struct {
    vec3 w[BP_LOBES];   /* each lobe's weight, the energy compensation included */
    double p[BP_LOBES]; /* the lobes' sampling odds */
    double ax, ay;      /* the specular and metallic lobes' alphas along the tangent and across */
    double alpha, alpha_c; /* the glass's and the coat's (isotropic) */
    double rot_c, rot_s; /* the tangent's turn about the normal: cos, sin */
    double eta_s;       /* the specular lobe's index (1: no lobe) */
    vec3 f0_s;
    double eta_g;       /* the glass seen from the viewer: ior, or 1 / ior from behind */
    vec3 f0_g, tint_g;  /* its F0 times the tint, its transmission tint sqrt(base) */
    vec3 rtint_g;       /* its reflection tint (1; the base colour for the Glass BSDF) */
    int metal_constant; /* the metallic lobe's Fresnel is f0_m itself */
    vec3 f0_m, b_m;     /* the metal's F82-tint Fresnel */
    double coat_ior;
} closure;

/* ---- the tables, linear between grid points of each axis (0 .. 1) ---- */
static inline void grid(double x, int n, int *i, int *j, double *t) {
    x = tr_clamp(x, 0.0, 1.0) * (n - 1);
    *i = (int)x;
    if (*i > n - 1) *i = n - 1;
    *j = *i + 1 < n ? *i + 1 : n - 1;
    *t = x - *i;
}

static double table1(const float *d, int n, double x) {
    int i, j;
    double t;
    grid(x, n, &i, &j, &t);
    return (1.0 - t) * d[i] + t * d[j];
}

static double table2(const float *d, int ny, int nx, double y, double x) {
    int i, j;
    double t;
    grid(y, ny, &i, &j, &t);
    return (1.0 - t) * table1(d + i * nx, nx, x) + t * table1(d + j * nx, nx, x);
}

static double table3(const float *d, int nz, int ny, int nx, double z, double y, double x) {
    int i, j;
    double t;
    grid(z, nz, &i, &j, &t);
    return (1.0 - t) * table2(d + i * ny * nx, ny, nx, y, x) + t * table2(d + j * ny * nx, ny, nx, y, x);
}

static inline double z_of(double eta) { return sqrt(fabs((eta - 1.0) / (eta + 1.0))); }

static double ggx_E(double r, double mu) { return table2(tr_bp_ggx_E, 32, 32, r, mu); }
static double ggx_Eavg(double r) { return table1(tr_bp_ggx_Eavg, 32, r); }
static double ior_s(double r, double mu, double eta) {
    return table3(tr_bp_ggx_ior_s, 16, 16, 16, z_of(eta), r, mu);
}

/* ---- Fresnel terms ---- */
static inline double F0_of(double eta) {
    double r = (eta - 1.0) / (eta + 1.0);
    return r * r;
}

/* the exact dielectric reflectance at the cosine c >= 0 of the viewer's side, eta = the other
 * side's index over the viewer's (1 at total internal reflection) */
static inline double fresnel_d(double c, double eta) { return tr_fresnel_signed(tr_fmax(c, 0.0), eta); }

/* Cycles' generalised Schlick with a negative exponent: f0 + (1 - f0) s, s the exact term's
 * place between its own F0 and 1 */
static vec3 gen_schlick(double c, double eta, vec3 f0) {
    double F0 = F0_of(eta), s = F0 < 1.0 ? tr_clamp((fresnel_d(c, eta) - F0) / (1.0 - F0), 0.0, 1.0) : 1.0;
    return v3(f0.x + (1.0 - f0.x) * s, f0.y + (1.0 - f0.y) * s, f0.z + (1.0 - f0.z) * s);
}

static vec3 f82_tint(double c, vec3 f0, vec3 b) {
    c = tr_clamp(c, 0.0, 1.0);
    double m = 1.0 - c, m5 = m * m * m * m * m, k = c * m5 * m;
    return v3(f0.x + (1.0 - f0.x) * m5 - b.x * k, f0.y + (1.0 - f0.y) * m5 - b.y * k,
              f0.z + (1.0 - f0.z) * m5 - b.z * k);
}

/* the hemispherical mean 2 int F(c) c dc of the exact dielectric term (Kulla and Conty's fit,
 * as Cycles uses it) */
static double real_Fss(double eta) {
    if (eta < 1.0) return 0.997118 + eta * (0.1014 - eta * (0.965241 + eta * 0.130607));
    return (eta - 1.0) / (4.08567 + 1.00071 * eta);
}

/* Cycles' microfacet_ggx_preserve_energy: the factor 1 + F_ms (1 - E) / E on the lobe */
static vec3 compensation(double E, double Eavg, vec3 Fss) {
    E = tr_fmax(E, 1e-6);
    double missing = (1.0 - E) / E;
    double c[3] = {Fss.x, Fss.y, Fss.z}, o[3];
    for (int k = 0; k < 3; ++k) {
        double fms = c[k] * Eavg / tr_fmax(1.0 - c[k] * (1.0 - Eavg), 1e-12);
        o[k] = 1.0 + fms * missing;
    }
    return v3(o[0], o[1], o[2]);
}

static inline vec3 v3_lerp1(vec3 f0, double s) {
    return v3(f0.x + (1.0 - f0.x) * s, f0.y + (1.0 - f0.y) * s, f0.z + (1.0 - f0.z) * s);
}
static inline double mean3(vec3 a) { return (a.x + a.y + a.z) / 3.0; }
static inline vec3 v3_clamp01(vec3 a) {
    return v3(tr_clamp(a.x, 0.0, 1.0), tr_clamp(a.y, 0.0, 1.0), tr_clamp(a.z, 0.0, 1.0));
}
static inline double luminance(vec3 c) { return tr_luminance(c); }

static double input(const tr_scene *sc, const tr_material *m, int slot, const tr_hit *hit) {
    return luminance(tr_texture_eval_hit(sc, m->principled[slot], hit));
}

/* The layers at the hit for the viewer's cosine mu (lo in the turned frame); back: seen from
 * behind. */
static void closure_at(const tr_scene *sc, const tr_material *m, const tr_hit *hit, double mu, int back,
                       closure *c) {
    vec3 base = tr_texture_eval_hit(sc, m->color_texture, hit);
    base = v3(tr_fmax(base.x, 0.0), tr_fmax(base.y, 0.0), tr_fmax(base.z, 0.0));
    vec3 cbase = v3_clamp01(base);
    double metallic = tr_clamp(input(sc, m, TR_BP_METALLIC, hit), 0.0, 1.0);
    double rough = tr_clamp(input(sc, m, TR_BP_ROUGHNESS, hit), 0.0, 1.0);
    double level = tr_fmax(input(sc, m, TR_BP_SPEC_LEVEL, hit), 0.0);
    vec3 tint = tr_texture_eval_hit(sc, m->principled[TR_BP_SPEC_TINT], hit);
    tint = v3(tr_fmax(tint.x, 0.0), tr_fmax(tint.y, 0.0), tr_fmax(tint.z, 0.0));
    double trans = tr_clamp(input(sc, m, TR_BP_TRANSMISSION, hit), 0.0, 1.0);
    double coat = tr_fmax(input(sc, m, TR_BP_COAT, hit), 0.0);
    double ior = tr_fmax(m->ior, 1e-5);
    mu = tr_clamp(mu, 0.0, 1.0);
    c->alpha = tr_fmax(rough * rough, BP_ALPHA_MIN);
    double r = sqrt(c->alpha);
    double aniso = tr_clamp(input(sc, m, TR_BP_ANISOTROPIC, hit), 0.0, 1.0);
    c->ax = c->ay = c->alpha;
    c->rot_c = 1.0;
    c->rot_s = 0.0;
    if (aniso > 0.0) {
        double a = sqrt(1.0 - 0.9 * aniso);
        c->ax = tr_fmin(c->alpha / a, 1.0);
        c->ay = tr_fmax(c->alpha * a, BP_ALPHA_MIN);
        tr_sincos_turn(input(sc, m, TR_BP_ANISO_ROTATION, hit) - floor(input(sc, m, TR_BP_ANISO_ROTATION, hit)),
                       &c->rot_s, &c->rot_c);
    }
    double E = ggx_E(r, mu), Eavg = ggx_Eavg(r);
    int multi = !(m->fresnel & TR_BP_SINGLE_SCATTER);
    c->metal_constant = (m->fresnel & TR_BP_METAL_CONSTANT) != 0;
    vec3 W = v3(1, 1, 1);
    double sw[BP_LOBES] = {0};
    for (int k = 0; k < BP_LOBES; ++k) c->w[k] = v3(0, 0, 0);
    c->eta_s = 1.0;
    if (coat > BP_CUTOFF) {
        double cr = tr_clamp(input(sc, m, TR_BP_COAT_ROUGHNESS, hit), 0.0, 1.0);
        c->coat_ior = tr_fmax(input(sc, m, TR_BP_COAT_IOR, hit), 1.0);
        c->alpha_c = tr_fmax(cr * cr, BP_ALPHA_MIN);
        double F0 = F0_of(c->coat_ior);
        double est = c->coat_ior > 1.0 ? F0 + (1.0 - F0) * ior_s(sqrt(c->alpha_c), mu, c->coat_ior) : 0.0;
        c->w[BP_COAT] = v3_scale(W, coat);
        sw[BP_COAT] = mean3(c->w[BP_COAT]) * est;
        W = v3_scale(W, tr_clamp(1.0 - coat * est, 0.0, 1.0));
        vec3 ct = tr_texture_eval_hit(sc, m->principled[TR_BP_COAT_TINT], hit);
        if (ct.x != 1.0 || ct.y != 1.0 || ct.z != 1.0) {
            double k = 1.0 / (c->coat_ior * c->coat_ior);
            double depth = 1.0 / sqrt(tr_fmax(1.0 - k * (1.0 - mu * mu), 1e-12));
            double q = tr_fmin(coat, 1.0);
            W = v3_mul(W, v3(1.0 + (pow(tr_fmax(ct.x, 0.0), depth) - 1.0) * q, 1.0 + (pow(tr_fmax(ct.y, 0.0), depth) - 1.0) * q,
                             1.0 + (pow(tr_fmax(ct.z, 0.0), depth) - 1.0) * q));
        }
    }
    if (metallic > BP_CUTOFF) {
        vec3 f82 = v3(tr_fmin(tint.x, 1.0), tr_fmin(tint.y, 1.0), tr_fmin(tint.z, 1.0));
        double f = 6.0 / 7.0, f5 = f * f * f * f * f;
        vec3 schlick = v3_lerp1(cbase, f5);
        c->f0_m = cbase;
        c->b_m = v3_mul(v3_scale(schlick, 7.0 / (f5 * f)), v3_sub(v3(1, 1, 1), f82));
        vec3 Fss = c->metal_constant ? cbase
                                     : v3_clamp01(v3_sub(v3_lerp1(cbase, 1.0 / 21.0), v3_scale(c->b_m, 1.0 / 126.0)));
        vec3 comp = multi ? compensation(E, Eavg, Fss) : v3(1, 1, 1);
        c->w[BP_METAL] = v3_mul(v3_scale(W, metallic), comp);
        double s5 = table2(tr_bp_ggx_schlick5_s, 16, 16, r, mu);
        vec3 est = c->metal_constant ? cbase : v3_lerp1(cbase, s5);
        sw[BP_METAL] = metallic * mean3(W) * mean3(est) * (multi ? mean3(comp) * E : 1.0);
        W = v3_scale(W, 1.0 - metallic);
    }
    if (trans > BP_CUTOFF) {
        c->eta_g = back ? 1.0 / ior : ior;
        int color_glass = (m->fresnel & TR_BP_GLASS_COLOR) != 0;
        c->f0_g = color_glass ? v3(F0_of(ior), F0_of(ior), F0_of(ior)) : v3_scale(tint, F0_of(ior));
        c->tint_g = color_glass ? cbase : v3(sqrt(cbase.x), sqrt(cbase.y), sqrt(cbase.z));
        c->rtint_g = color_glass ? cbase : v3(1, 1, 1);
        double eg = c->eta_g >= 1.0 ? c->eta_g : 1.0 / c->eta_g, z = z_of(eg);
        const float *tE = c->eta_g >= 1.0 ? tr_bp_ggx_glass_E : tr_bp_ggx_glass_inv_E;
        const float *tA = c->eta_g >= 1.0 ? tr_bp_ggx_glass_Eavg : tr_bp_ggx_glass_inv_Eavg;
        double Eg = table3(tE, 16, 16, 16, z, r, mu), Egavg = table2(tA, 16, 16, z, r);
        vec3 comp = multi ? compensation(Eg, Egavg, c->tint_g) : v3(1, 1, 1);
        c->w[BP_GLASS] = v3_mul(v3_scale(W, trans), comp);
        vec3 Fm = gen_schlick(mu, c->eta_g, c->f0_g);
        vec3 est = v3_add(v3_mul(Fm, c->rtint_g), v3_mul(v3_sub(v3(1, 1, 1), Fm), c->tint_g));
        sw[BP_GLASS] = trans * mean3(W) * mean3(est) * (multi ? mean3(comp) * Eg : 1.0);
        W = v3_scale(W, 1.0 - trans);
    }
    double eta = ior, f0 = F0_of(ior);
    if (level != 0.5) {
        f0 *= 2.0 * level;
        double sf = sqrt(tr_clamp(f0, 0.0, 1.0 - 1e-9));
        eta = (1.0 + sf) / (1.0 - sf);
        if (ior < 1.0) eta = 1.0 / eta;
    }
    if (eta != 1.0 && mean3(W) > 0.0) {
        c->eta_s = eta;
        c->f0_s = v3_scale(tint, f0);
        double F0r = F0_of(eta);
        double s = F0r < 1.0 ? tr_clamp((real_Fss(eta) - F0r) / (1.0 - F0r), 0.0, 1.0) : 1.0;
        vec3 comp = multi ? compensation(E, Eavg, v3_lerp1(c->f0_s, s)) : v3(1, 1, 1);
        c->w[BP_SPECULAR] = v3_mul(W, comp);
        vec3 dark = multi ? v3_scale(comp, E) : v3(1, 1, 1);
        vec3 albedo = v3_mul(dark, v3_lerp1(c->f0_s, ior_s(r, mu, eta)));
        sw[BP_SPECULAR] = mean3(W) * mean3(albedo);
        W = v3_scale(W, tr_clamp(1.0 - v3_max_comp(albedo), 0.0, 1.0));
    }
    c->w[BP_DIFFUSE] = v3_mul(base, W);
    sw[BP_DIFFUSE] = mean3(c->w[BP_DIFFUSE]);
    double sum = 0.0;
    for (int k = 0; k < BP_LOBES; ++k) sum += sw[k] = tr_fmax(sw[k], 0.0);
    if (!(sum > 0.0)) { /* nothing reflects: sample the lobes that exist evenly */
        for (int k = 0; k < BP_LOBES; ++k) sum += sw[k] = v3_is_zero(c->w[k]) ? 0.0 : 1.0;
    }
    for (int k = 0; k < BP_LOBES; ++k) c->p[k] = sum > 0.0 ? sw[k] / sum : 0.0;
}

/* the closure at the hit, from the shading point's cache when the integrator keeps one (bsdf.h) */
_Static_assert(sizeof(closure) <= TR_CLOSURE_BYTES, "the closure fits a tr_shading slot");
static const closure *closure_of(const tr_scene *sc, const tr_material *m, const tr_hit *hit, double mu, int back,
                                 closure *local) {
    int fresh = 1;
    closure *c = tr_closure_slot_for(hit, m, mu, back, &fresh);
    if (!c) c = local;
    if (fresh) closure_at(sc, m, hit, mu, back, c);
    return c;
}

/* ---- GGX, height-correlated, alpha_x along x (the tangent) and alpha_y along y ---- */
static inline double lambda(vec3 v, double ax, double ay) {
    double z2 = tr_fmax(v.z * v.z, 1e-300);
    return 0.5 * (sqrt(1.0 + (ax * ax * v.x * v.x + ay * ay * v.y * v.y) / z2) - 1.0);
}
static inline double ggx_d(vec3 h, double ax, double ay) {
    if (!(h.z > 0.0)) return 0.0;
    double x = h.x / ax, y = h.y / ay, q = x * x + y * y + h.z * h.z;
    return 1.0 / (TR_PI * ax * ay * q * q);
}
static inline tr_microfacet ggx(double ax, double ay) {
    tr_microfacet d = {TR_MF_GGX, ax, ay, 0};
    return d;
}
static inline double g2(vec3 lo, vec3 li, double ax, double ay) {
    return 1.0 / (1.0 + lambda(lo, ax, ay) + lambda(li, ax, ay));
}
/* v in the frame of the turned tangent (sign -1: back) */
static inline vec3 spin(vec3 v, const closure *c, double sign) {
    double s = sign * c->rot_s;
    return v3(c->rot_c * v.x + s * v.y, -s * v.x + c->rot_c * v.y, v.z);
}
/* the glass's odds of reflecting at the microfacet (Cycles' defensive clamp) */
static inline double reflect_odds(double F) { return F >= 1.0 ? 1.0 : tr_clamp(F, 0.125, 0.875); }

static inline void turn(vec3 *lo, vec3 *li, int *back) {
    *back = lo->z < 0.0;
    if (*back) {
        lo->z = -lo->z;
        if (li) li->z = -li->z;
    }
}

static vec3 blender_principled_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li,
                                    vec3 *split) {
    int back;
    turn(&lo, &li, &back);
    if (!(lo.z > 0.0) || li.z == 0.0) return v3(0, 0, 0);
    closure local;
    const closure *c = closure_of(sc, m, hit, lo.z, back, &local);
    vec3 value = v3(0, 0, 0);
    if (li.z > 0.0) {
        vec3 h = v3_normalize(v3_add(lo, li));
        double lh = v3_dot(lo, h);
        if (!(lh > 0.0)) return value;
        tr_lobe_add(&value, split, TR_LOBE_DIFFUSE, v3_scale(c->w[BP_DIFFUSE], li.z * TR_INV_PI));
        vec3 hs = spin(h, c, 1.0), los = spin(lo, c, 1.0), lis = spin(li, c, 1.0);
        double DG = ggx_d(hs, c->ax, c->ay) * g2(los, lis, c->ax, c->ay) / (4.0 * lo.z);
        double DGg = c->ax == c->ay ? DG : ggx_d(h, c->alpha, c->alpha) * g2(lo, li, c->alpha, c->alpha) / (4.0 * lo.z);
        if (c->eta_s != 1.0)
            tr_lobe_add(&value, split, TR_LOBE_GLOSSY, v3_scale(v3_mul(c->w[BP_SPECULAR], gen_schlick(lh, c->eta_s, c->f0_s)), DG));
        if (!v3_is_zero(c->w[BP_METAL]))
            tr_lobe_add(&value, split, TR_LOBE_GLOSSY,
                        v3_scale(v3_mul(c->w[BP_METAL], c->metal_constant ? c->f0_m : f82_tint(lh, c->f0_m, c->b_m)), DG));
        if (!v3_is_zero(c->w[BP_GLASS]))
            tr_lobe_add(&value, split, TR_LOBE_GLOSSY,
                        v3_scale(v3_mul(v3_mul(c->w[BP_GLASS], c->rtint_g), gen_schlick(lh, c->eta_g, c->f0_g)), DGg));
        if (!v3_is_zero(c->w[BP_COAT])) {
            double F = fresnel_d(lh, c->coat_ior);
            double DGc = ggx_d(h, c->alpha_c, c->alpha_c) * g2(lo, li, c->alpha_c, c->alpha_c) / (4.0 * lo.z);
            tr_lobe_add(&value, split, TR_LOBE_GLOSSY, v3_scale(c->w[BP_COAT], F * DGc));
        }
        return value;
    }
    if (v3_is_zero(c->w[BP_GLASS])) return value;
    vec3 h = v3_normalize(v3_add(lo, v3_scale(li, c->eta_g)));
    if (h.z < 0.0) h = v3_neg(h);
    double lh = v3_dot(lo, h), hl = v3_dot(li, h), den = lh + c->eta_g * hl;
    if (!(lh > 0.0) || !(hl < 0.0) || den == 0.0) return value;
    vec3 T = v3_mul(v3_sub(v3(1, 1, 1), gen_schlick(lh, c->eta_g, c->f0_g)), c->tint_g);
    double t = ggx_d(h, c->alpha, c->alpha) * g2(lo, li, c->alpha, c->alpha) * fabs(lh * hl) / (lo.z * den * den);
    tr_lobe_add(&value, split, TR_LOBE_TRANSMISSION, v3_scale(v3_mul(c->w[BP_GLASS], T), t));
    return value;
}

static double blender_principled_pdf(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li) {
    int back;
    turn(&lo, &li, &back);
    if (!(lo.z > 0.0) || li.z == 0.0) return 0.0;
    closure local;
    const closure *c = closure_of(sc, m, hit, lo.z, back, &local);
    double pdf = 0.0;
    if (li.z > 0.0) {
        vec3 h = v3_normalize(v3_add(lo, li));
        double lh = v3_dot(lo, h);
        if (!(lh > 0.0)) return 0.0;
        pdf += c->p[BP_DIFFUSE] * li.z * TR_INV_PI;
        pdf += (c->p[BP_SPECULAR] + c->p[BP_METAL]) * tr_mf_pdf(ggx(c->ax, c->ay), spin(lo, c, 1.0), spin(h, c, 1.0)) /
               (4.0 * lh);
        if (c->p[BP_GLASS] > 0.0)
            pdf += c->p[BP_GLASS] * tr_mf_pdf(ggx(c->alpha, c->alpha), lo, h) / (4.0 * lh) *
                   reflect_odds(fresnel_d(lh, c->eta_g));
        if (c->p[BP_COAT] > 0.0) pdf += c->p[BP_COAT] * tr_mf_pdf(ggx(c->alpha_c, c->alpha_c), lo, h) / (4.0 * lh);
        return pdf;
    }
    if (!(c->p[BP_GLASS] > 0.0)) return 0.0;
    vec3 h = v3_normalize(v3_add(lo, v3_scale(li, c->eta_g)));
    if (h.z < 0.0) h = v3_neg(h);
    double lh = v3_dot(lo, h), hl = v3_dot(li, h), den = lh + c->eta_g * hl;
    if (!(lh > 0.0) || !(hl < 0.0) || den == 0.0) return 0.0;
    double dwh = c->eta_g * c->eta_g * fabs(hl) / (den * den);
    return c->p[BP_GLASS] * tr_mf_pdf(ggx(c->alpha, c->alpha), lo, h) * dwh * (1.0 - reflect_odds(fresnel_d(lh, c->eta_g)));
}

static int blender_principled_sample(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, double u0,
                                 double u1, double u2, vec3 *li, int *kind) {
    int back;
    turn(&lo, NULL, &back);
    if (!(lo.z > 0.0)) return 0;
    closure local;
    const closure *c = closure_of(sc, m, hit, lo.z, back, &local);
    int k = 0;
    double acc = 0.0;
    for (; k < BP_LOBES - 1; ++k) {
        if (u0 < acc + c->p[k]) break;
        acc += c->p[k];
    }
    if (!(c->p[k] > 0.0)) return 0;
    double uu = tr_clamp((u0 - acc) / c->p[k], 0.0, 1.0);
    *kind = k == BP_DIFFUSE ? TR_LOBE_DIFFUSE : TR_LOBE_GLOSSY; /* a refraction below: transmission */
    vec3 d;
    if (k == BP_DIFFUSE) {
        d = tr_cosine_hemisphere(u1, u2);
    } else {
        vec3 h;
        if (k == BP_SPECULAR || k == BP_METAL)
            h = spin(tr_mf_sample_visible(ggx(c->ax, c->ay), spin(lo, c, 1.0), u1, u2), c, -1.0);
        else
            h = tr_mf_sample_visible(ggx(k == BP_COAT ? c->alpha_c : c->alpha, k == BP_COAT ? c->alpha_c : c->alpha), lo, u1, u2);
        double lh = v3_dot(lo, h);
        if (!(lh > 0.0)) return 0;
        if (k == BP_GLASS && uu >= reflect_odds(fresnel_d(lh, c->eta_g))) {
            if (!tr_refract_mf(lo, h, c->eta_g, &d) || !(d.z < 0.0)) return 0;
            *kind = TR_LOBE_TRANSMISSION;
        } else {
            d = v3_sub(v3_scale(h, 2.0 * lh), lo);
            if (!(d.z > 0.0)) return 0;
        }
    }
    if (back) d.z = -d.z;
    *li = d;
    return 1;
}

_Static_assert((int)TR_BP_COUNT <= (int)TR_PR_COUNT, "the Principled inputs share tr_material.principled");

/* ---- the kind (bsdf.h) ---- */

static vec3 kind_eval(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    return tr_bsdf_interface_eval(f, wi, li, blender_principled_eval);
}

static vec3 kind_eval_split(const tr_bsdf_frame *f, vec3 wi, vec3 li, vec3 *split) {
    return tr_bsdf_interface_split(f, wi, li, blender_principled_eval, split);
}

static double kind_pdf(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    return tr_bsdf_interface_pdf(f, wi, li, blender_principled_pdf);
}

static int kind_sample(const tr_bsdf_frame *f, double u0, double u1, double u2, tr_bsdf_sample *out) {
    vec3 li;
    if (!blender_principled_sample(f->sc, f->m, f->hit, f->lo, u0, u1, u2, &li, &out->kind)) return 0;
    return tr_bsdf_interface_sample(f, li, blender_principled_eval, blender_principled_pdf, 1, out);
}

/* reflects only where its transmission is a constant zero */
static int reflects_only(const tr_scene *sc, const tr_material *m) {
    return tr_texture_is_zero(sc, m->principled[TR_BP_TRANSMISSION]);
}

/* isotropic: only its textures read uv */
static int reads_uv(const tr_scene *sc, const tr_material *m) {
    for (int k = 0; k < TR_BP_COUNT; ++k)
        if (tr_texture_reads_uv(sc, m->principled[k])) return 1;
    return 0;
}

const tr_bsdf_kind tr_blender_principled_bsdf = {
    .name = "blender_principled", .eval = kind_eval, .eval_split = kind_eval_split, .pdf = kind_pdf, .sample = kind_sample,
    .reflects_only = reflects_only, .reads_uv = reads_uv, .reads = TR_READS_ALL, .interface = 1,
    .tangent_frame = 1,
};
