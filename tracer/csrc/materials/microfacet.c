/* microfacet.c: GGX and Beckmann distributions, Smith masking, the rough interface's
 * albedos (microfacet.h). */
#include "../warp.h"
#include "../microfacet.h"

#include "../material.h"

double tr_mf_d(tr_microfacet d, vec3 m) {
    double c = m.z;
    if (!(c > 0.0)) return 0.0;
    double au = d.alpha, av = d.alpha_v > 0.0 ? d.alpha_v : d.alpha;
    double a = m.x * m.x / (au * au) + m.y * m.y / (av * av); /* tan^2 theta / alpha(phi)^2 times cos^2 */
    if (d.type == TR_MF_BECKMANN) {
        double c2 = c * c;
        double r = exp(-a / c2) / (TR_PI * au * av * c2 * c2);
        return isfinite(r) ? r : 0.0;
    }
    double t = a + c * c;
    return 1.0 / (TR_PI * au * av * t * t);
}

double tr_mf_g1(tr_microfacet d, vec3 v, vec3 m) {
    if (!(v3_dot(v, m) * v.z > 0.0)) return 0.0;
    double au = d.alpha, av = d.alpha_v > 0.0 ? d.alpha_v : d.alpha;
    double xy2 = au * au * v.x * v.x + av * av * v.y * v.y;
    if (!(xy2 > 0.0)) return 1.0;
    double tan2a = xy2 / (v.z * v.z); /* alpha(phi)^2 tan^2 theta */
    if (d.type == TR_MF_BECKMANN) {
        double a = 1.0 / sqrt(tan2a);
        if (a >= 1.6) return 1.0;
        return (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a);
    }
    return 2.0 / (1.0 + sqrt(1.0 + tan2a));
}

vec3 tr_mf_sample(tr_microfacet d, double u1, double u2) {
    double au = d.alpha, av = d.alpha_v > 0.0 ? d.alpha_v : d.alpha;
    /* the azimuth phi = atan2(av sin 2 pi u2, au cos 2 pi u2), as its cosine and sine */
    double s2, c2;
    tr_sincos_turn(u2, &s2, &c2);
    double px = au * c2, py = av * s2, h = sqrt(px * px + py * py);
    double cp = px / h, sp = py / h;
    double a2 = 1.0 / (cp * cp / (au * au) + sp * sp / (av * av)); /* alpha(phi)^2 */
    double tan2 = d.type == TR_MF_BECKMANN ? -a2 * log1p(-tr_fmin(u1, 1.0 - 1e-16))
                                           : a2 * u1 / tr_fmax(1.0 - u1, 1e-300);
    double ch = 1.0 / sqrt(1.0 + tan2), sh = sqrt(tr_fmax(0.0, 1.0 - ch * ch));
    return v3(sh * cp, sh * sp, ch);
}

/* GGX's visible normals as a spherical cap (Dupuy & Benyoub 2023, "Sampling Visible GGX
 * Normals with Spherical Caps"): stretch v to the unit-roughness configuration (vh), draw c
 * uniformly on the cap of the unit sphere with z >= -vh.z, and m is vh + c unstretched.
 * Equivalent to Heitz 2018's disk-warping construction, fewer steps. */
static vec3 ggx_visible_cap(double au, double av, vec3 v, double u1, double u2) {
    vec3 vh = v3_normalize(v3(au * v.x, av * v.y, v.z));
    double z = (1.0 - u1) * (1.0 + vh.z) - vh.z, st = sqrt(tr_clamp(1.0 - z * z, 0.0, 1.0)), sp, cp;
    tr_sincos_turn(u2, &sp, &cp);
    vec3 h = v3(st * cp + vh.x, st * sp + vh.y, z + vh.z);
    return v3_normalize(v3(au * h.x, av * h.y, tr_fmax(0.0, h.z)));
}

/* The x of the unit-roughness Beckmann distribution's visible slopes seen from an angle theta
 * to the normal (c = cos theta, s = sin theta), or (c = 1, s = 0) its y: the slope density is
 * proportional to (c - s x) exp(-x^2) for x < cot theta (the facets that face the viewer), whose
 * cumulative integral is F(x) = c (sqrt(pi) / 2) erfc(-x) + (s / 2) exp(-x^2).  x solves
 * F(x) = u F(cot theta), by Newton steps kept inside a bracket that bisection shrinks (F grows
 * on it, F' = (c - s x) exp(-x^2) >= 0); |x| <= 8 holds every u >= 2^-53 (exp(-64)). */
static double beckmann_visible_slope(double c, double s, double u) {
    const double half_sqrt_pi = 0.88622692545275801365;
    double lo = -8.0, hi = s > 0.0 && c < 8.0 * s ? c / s : 8.0;
    double target = u * (c * half_sqrt_pi * erfc(-hi) + 0.5 * s * exp(-hi * hi));
    double x = tr_clamp(0.0, lo, hi);
    for (int it = 0; it < 64; ++it) {
        double e = exp(-x * x);
        double f = c * half_sqrt_pi * erfc(-x) + 0.5 * s * e - target;
        if (f > 0.0) hi = x;
        else lo = x;
        double df = (c - s * x) * e, next = df > 0.0 ? x - f / df : 0.5 * (lo + hi);
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        if (fabs(next - x) <= 1e-12 * (1.0 + fabs(x))) return next;
        x = next;
    }
    return x;
}

/* Beckmann's visible normals (Heitz & d'Eon 2014, "Importance Sampling Microfacet-Based BSDFs
 * using the Distribution of Visible Normals"): stretch v to the unit-roughness configuration,
 * draw the slopes seen from it (x along the stretched v's azimuth, y across it: independent
 * because exp(-x^2 - y^2) factors), rotate them to v's azimuth, unstretch, and the normal is
 * (-slope, 1) normalised. */
static vec3 beckmann_visible(double au, double av, vec3 v, double u1, double u2) {
    vec3 vs = v3_normalize(v3(au * v.x, av * v.y, v.z));
    double sin_t = sqrt(tr_fmax(0.0, vs.x * vs.x + vs.y * vs.y)), cp = 1.0, sp = 0.0;
    if (sin_t > 0.0) {
        cp = vs.x / sin_t;
        sp = vs.y / sin_t;
    }
    double x = beckmann_visible_slope(vs.z, sin_t, u1), y = beckmann_visible_slope(1.0, 0.0, u2);
    double sx = au * (cp * x - sp * y), sy = av * (sp * x + cp * y);
    return v3_normalize(v3(-sx, -sy, 1.0));
}

/* Smith's exact G1 for Beckmann, 1 / (1 + Lambda(a)), Lambda(a) = (erf(a) - 1) / 2 +
 * exp(-a^2) / (2 a sqrt(pi)), a = 1 / (alpha(phi) tan theta_v): the normalisation of the visible
 * normals beckmann_visible draws (tr_mf_g1 is Walter's rational fit of it, Mitsuba's, within
 * 0.35 %, which the BSDFs' values keep: a pdf must be the sampler's own density) */
static double beckmann_g1_exact(double au, double av, vec3 v) {
    double xy2 = au * au * v.x * v.x + av * av * v.y * v.y;
    if (!(xy2 > 0.0)) return 1.0;
    double a = fabs(v.z) / sqrt(xy2);
    if (a > 26.0) return 1.0; /* erfc(26) and exp(-676) underflow: Lambda is 0 */
    double lambda = -0.5 * erfc(a) + exp(-a * a) / (2.0 * a * 1.77245385090551602730);
    return 1.0 / (1.0 + tr_fmax(0.0, lambda));
}

vec3 tr_mf_sample_visible(tr_microfacet d, vec3 v, double u1, double u2) {
    if (d.dcos) return tr_mf_sample(d, u1, u2);
    double av = d.alpha_v > 0.0 ? d.alpha_v : d.alpha;
    if (v.z < 0.0) v = v3_neg(v);
    if (d.type == TR_MF_BECKMANN) return beckmann_visible(d.alpha, av, v, u1, u2);
    return ggx_visible_cap(d.alpha, av, v, u1, u2);
}

double tr_mf_pdf(tr_microfacet d, vec3 v, vec3 m) {
    if (d.dcos) return tr_mf_d(d, m) * m.z;
    if (v.z < 0.0) v = v3_neg(v);
    if (!(v.z > 0.0)) return 0.0;
    double vm = v3_dot(v, m);
    if (!(vm > 0.0)) return 0.0;
    double g1 = d.type == TR_MF_BECKMANN ? beckmann_g1_exact(d.alpha, d.alpha_v > 0.0 ? d.alpha_v : d.alpha, v)
                                         : tr_mf_g1(d, v, m);
    return g1 * vm * tr_mf_d(d, m) / v.z;
}

double tr_fresnel_signed(double cos_i, double eta) {
    if (eta == 1.0) return 0.0;
    return cos_i >= 0.0 ? tr_fresnel_dielectric(cos_i, 1.0, eta) : tr_fresnel_dielectric(-cos_i, eta, 1.0);
}

int tr_refract_mf(vec3 wi, vec3 m, double eta, vec3 *out) {
    double c = v3_dot(wi, m);
    double inv = c > 0.0 ? 1.0 / eta : eta; /* eta_i / eta_t */
    double st2 = inv * inv * (1.0 - c * c);
    if (st2 >= 1.0) return 0;
    double ct = sqrt(1.0 - st2);
    *out = v3_normalize(v3_add(v3_scale(wi, -inv), v3_scale(m, inv * c - copysign(ct, c))));
    return 1;
}

/* Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre recurrence) */
static void gauss_legendre(int n, double *x, double *w) {
    for (int i = 0; i < n; ++i) {
        double z = cos(TR_PI * (i + 0.75) / (n + 0.5)), dp = 1.0;
        for (int it = 0; it < 100; ++it) {
            double p0 = 1.0, p1 = z;
            for (int k = 2; k <= n; ++k) {
                double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (z * p1 - p0) / (z * z - 1.0);
            double dz = p1 / dp;
            z -= dz;
            if (fabs(dz) < 1e-15) break;
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
}

/* erf^-1(y) for |y| < 1: Giles' approximation ("Approximating the erfinv function", 2010), then
 * two Newton steps on erf(x) = y to double precision */
static double erf_inverse(double y) {
    double w = -log((1.0 - y) * (1.0 + y)), p;
    if (w < 5.0) {
        w -= 2.5;
        p = 2.81022636e-08;
        p = 3.43273939e-07 + p * w;
        p = -3.5233877e-06 + p * w;
        p = -4.39150654e-06 + p * w;
        p = 0.00021858087 + p * w;
        p = -0.00125372503 + p * w;
        p = -0.00417768164 + p * w;
        p = 0.246640727 + p * w;
        p = 1.50140941 + p * w;
    } else {
        w = sqrt(w) - 3.0;
        p = -0.000200214257;
        p = 0.000100950558 + p * w;
        p = 0.00134934322 + p * w;
        p = -0.00367342844 + p * w;
        p = 0.00573950773 + p * w;
        p = -0.0076224613 + p * w;
        p = 0.00943887047 + p * w;
        p = 1.00167406 + p * w;
        p = 2.83297682 + p * w;
    }
    double x = p * y;
    for (int i = 0; i < 2; ++i) x -= (erf(x) - y) / (1.12837916709551257390 * exp(-x * x));
    return x;
}

/* The map Mitsuba 3 draws visible normals with, on which its quadrature's nodes land (Heitz and
 * d'Eon 2014's slope space): wi stretched to unit roughness (cos theta ct, azimuth cp, sp), the
 * slopes of the unit-roughness distribution seen from it drawn, rotated to its azimuth and
 * unstretched, and the normal is (-slope, 1) normalised. */
typedef struct {
    double au, av, cp, sp, ct, st;
} stretched_view;

static stretched_view stretch(tr_microfacet d, vec3 wi) {
    stretched_view s;
    s.au = tr_fmax(d.alpha, 1e-4);
    s.av = tr_fmax(d.alpha_v > 0.0 ? d.alpha_v : d.alpha, 1e-4);
    vec3 v = v3_normalize(v3(s.au * wi.x, s.av * wi.y, wi.z));
    double s2 = v.x * v.x + v.y * v.y;
    s.sp = 0.0;
    s.cp = 1.0;
    if (s2 > 0.0) {
        double r = 1.0 / sqrt(s2);
        s.sp = tr_clamp(v.y * r, -1.0, 1.0);
        s.cp = tr_clamp(v.x * r, -1.0, 1.0);
    }
    s.ct = v.z;
    s.st = sqrt(tr_fmax(0.0, 1.0 - v.z * v.z));
    return s;
}

static vec3 unstretch(const stretched_view *s, double sx, double sy) {
    double mx = (s->cp * sx - s->sp * sy) * s->au, my = (s->sp * sx + s->cp * sy) * s->av;
    return v3_normalize(v3(-mx, -my, 1.0));
}

/* GGX's slopes: a concentric disk point, squeezed toward the visible half and projected */
static void ggx_slopes_11(const stretched_view *s, double u1, double u2, double *sx, double *sy) {
    double px, py;
    tr_concentric_disk(u1, u2, &px, &py);
    double sh = 0.5 * (1.0 + s->ct);
    py = (1.0 - sh) * sqrt(tr_fmax(0.0, 1.0 - px * px)) + sh * py;
    double pz = sqrt(tr_fmax(0.0, 1.0 - px * px - py * py));
    double norm = 1.0 / (s->st * py + s->ct * pz);
    *sx = (s->ct * py - s->st * pz) * norm;
    *sy = px * norm;
}

/* Beckmann's slope along the view's azimuth (its sample_visible_11): x in the erf domain from the
 * grazing case's closed form, then three Newton steps on the normalised cumulative
 * 1 + x + tan theta exp(-erfinv(x)^2) / sqrt(pi) = u (1 + erf(cot theta) + tan theta exp(-cot^2 theta) / sqrt(pi)),
 * Mitsuba's three (eight agree with Mitsuba's values no better: the map, not the steps, decides).  The slope across the
 * azimuth is erfinv(2 u - 1); the two are independent, so a grid of nodes needs each once. */
static double beckmann_slope_x_11(double ct, double u) {
    const double inv_sqrt_pi = 0.56418958354775628695;
    double tan_t = sqrt(tr_fmax(0.0, 1.0 - ct * ct)) / ct, cot_t = 1.0 / tan_t;
    double maxval = erf(cot_t);
    u = tr_clamp(u, 1e-6, 1.0 - 1e-6);
    double x = maxval - (maxval + 1.0) * erf(sqrt(-log(u)));
    u *= 1.0 + maxval + inv_sqrt_pi * tan_t * exp(-cot_t * cot_t);
    for (int i = 0; i < 3; ++i) {
        double slope = erf_inverse(x);
        x -= (1.0 + x + inv_sqrt_pi * tan_t * exp(-slope * slope) - u) / (1.0 - slope * tan_t);
    }
    return erf_inverse(x);
}

static double beckmann_slope_y_11(double u) { return erf_inverse(2.0 * tr_clamp(u, 1e-6, 1.0 - 1e-6) - 1.0); }

/* E over the visible normals of wi of F G1(wo) (reflect) or (1 - F) G1(wt) (transmit) by a tensor
 * Gauss-Legendre rule of 32^2 nodes when eta > 1, else 128^2, on Mitsuba's map: Mitsuba 3's rule
 * (its eval_reflectance and eval_transmittance, which rough plastic's tables are built from) */
static double visible_mean_gl(tr_microfacet d, vec3 wi, double eta, int transmit) {
    int n = eta > 1.0 ? 32 : 128;
    double x[128], w[128], bx[128], by[128];
    gauss_legendre(n, x, w);
    stretched_view s = stretch(d, wi);
    if (d.type == TR_MF_BECKMANN)
        for (int a = 0; a < n; ++a) {
            bx[a] = beckmann_slope_x_11(s.ct, 0.5 * x[a] + 0.5);
            by[a] = beckmann_slope_y_11(0.5 * x[a] + 0.5);
        }
    double acc = 0.0;
    for (int a = 0; a < n; ++a) {
        for (int b = 0; b < n; ++b) {
            double sx = bx[a], sy = by[b];
            if (d.type != TR_MF_BECKMANN) ggx_slopes_11(&s, 0.5 * x[a] + 0.5, 0.5 * x[b] + 0.5, &sx, &sy);
            vec3 m = unstretch(&s, sx, sy);
            double dm = v3_dot(wi, m), F = tr_fresnel_signed(dm, eta), g;
            if (!transmit) {
                vec3 wo = v3_sub(v3_scale(m, 2.0 * dm), wi);
                if (!(wo.z > 0.0) || !(wi.z > 0.0)) continue;
                g = F * tr_mf_g1(d, wo, m);
            } else {
                vec3 wt;
                if (!tr_refract_mf(wi, m, eta, &wt) || !(wt.z * wi.z < 0.0)) continue;
                g = (1.0 - F) * tr_mf_g1(d, wt, m);
            }
            acc += 0.25 * w[a] * w[b] * g;
        }
    }
    return acc;
}

double tr_mf_reflectance(tr_microfacet d, vec3 wi, double eta) { return visible_mean_gl(d, wi, eta, 0); }
double tr_mf_transmittance(tr_microfacet d, vec3 wi, double eta) { return visible_mean_gl(d, wi, eta, 1); }
