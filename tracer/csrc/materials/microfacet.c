/* microfacet.c: GGX and Beckmann distributions, Smith masking, the rough interface's
 * albedos (microfacet.h). */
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
 * Equivalent to Heitz 2018's disk-warping construction (ggx_visible below), fewer steps. */
static vec3 ggx_visible_cap(double au, double av, vec3 v, double u1, double u2) {
    vec3 vh = v3_normalize(v3(au * v.x, av * v.y, v.z));
    double z = (1.0 - u1) * (1.0 + vh.z) - vh.z, st = sqrt(tr_clamp(1.0 - z * z, 0.0, 1.0)), sp, cp;
    tr_sincos_turn(u2, &sp, &cp);
    vec3 h = v3(st * cp + vh.x, st * sp + vh.y, z + vh.z);
    return v3_normalize(v3(au * h.x, av * h.y, tr_fmax(0.0, h.z)));
}

vec3 tr_mf_sample_visible(tr_microfacet d, vec3 v, double u1, double u2) {
    if (d.type != TR_MF_GGX || d.dcos) return tr_mf_sample(d, u1, u2);
    double av = d.alpha_v > 0.0 ? d.alpha_v : d.alpha;
    if (v.z < 0.0) v = v3_neg(v);
    return ggx_visible_cap(d.alpha, av, v, u1, u2);
}

double tr_mf_pdf(tr_microfacet d, vec3 v, vec3 m) {
    if (d.type != TR_MF_GGX || d.dcos) return tr_mf_d(d, m) * m.z;
    if (v.z < 0.0) v = v3_neg(v);
    if (!(v.z > 0.0)) return 0.0;
    double vm = v3_dot(v, m);
    if (!(vm > 0.0)) return 0.0;
    return tr_mf_g1(d, v, m) * vm * tr_mf_d(d, m) / v.z;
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

/* GGX visible normals of v (Heitz 2018, "Sampling the GGX distribution of visible normals"):
 * uniform (u1, u2) -> m with density G1(v, m) max(0, v.m) D(m) / cos theta_v */
static vec3 ggx_visible(double alpha, vec3 v, double u1, double u2) {
    vec3 vh = v3_normalize(v3(alpha * v.x, alpha * v.y, v.z));
    double len2 = vh.x * vh.x + vh.y * vh.y;
    vec3 t1 = len2 > 0.0 ? v3_scale(v3(-vh.y, vh.x, 0.0), 1.0 / sqrt(len2)) : v3(1, 0, 0);
    vec3 t2 = v3_cross(vh, t1);
    double r = sqrt(u1), sphi, cphi;
    tr_sincos_turn(u2, &sphi, &cphi);
    double p1 = r * cphi, p2 = r * sphi;
    double s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * sqrt(tr_fmax(0.0, 1.0 - p1 * p1)) + s * p2;
    vec3 nh = v3_add(v3_add(v3_scale(t1, p1), v3_scale(t2, p2)), v3_scale(vh, sqrt(tr_fmax(0.0, 1.0 - p1 * p1 - p2 * p2))));
    return v3_normalize(v3(alpha * nh.x, alpha * nh.y, tr_fmax(0.0, nh.z)));
}

/* E over the visible normals of wi of g(m) on a midpoint grid: for GGX drawn from the visible
 * normals directly; for Beckmann drawn from D(m) cos theta_m and reweighted by the
 * visible-normal density G1(wi, m) max(0, wi.m) / (cos theta_i cos theta_m) */
#define MF_GRID 128
static double visible_mean(tr_microfacet d, vec3 wi, double eta, int transmit) {
    double acc = 0.0;
    for (int a = 0; a < MF_GRID; ++a) {
        for (int b = 0; b < MF_GRID; ++b) {
            double u1 = (a + 0.5) / MF_GRID, u2 = (b + 0.5) / MF_GRID;
            vec3 m;
            double w = 1.0;
            if (d.type == TR_MF_GGX) {
                m = ggx_visible(d.alpha, wi, u1, u2);
            } else {
                m = tr_mf_sample(d, u1, u2);
                double dm0 = v3_dot(wi, m);
                w = dm0 > 0.0 ? tr_mf_g1(d, wi, m) * dm0 / (wi.z * m.z) : 0.0;
            }
            double dm = v3_dot(wi, m);
            if (!(dm > 0.0) || !(w > 0.0)) continue;
            double F = tr_fresnel_signed(dm, eta);
            if (!transmit) {
                vec3 wo = v3_sub(v3_scale(m, 2.0 * dm), wi);
                acc += w * F * tr_mf_g1(d, wo, m);
            } else {
                vec3 wt;
                if (!tr_refract_mf(wi, m, eta, &wt)) continue;
                acc += w * (1.0 - F) * tr_mf_g1(d, wt, m);
            }
        }
    }
    return acc / ((double)MF_GRID * MF_GRID);
}

double tr_mf_reflectance(tr_microfacet d, vec3 wi, double eta) { return visible_mean(d, wi, eta, 0); }
double tr_mf_transmittance(tr_microfacet d, vec3 wi, double eta) { return visible_mean(d, wi, eta, 1); }
