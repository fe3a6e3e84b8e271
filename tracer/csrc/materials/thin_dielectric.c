/* thin_dielectric.c: Mitsuba's thindielectric, a thin sheet of glass (a window pane): both faces
 * reflect by the exact Fresnel r of relative index eta = int / ext at |cos theta|, and the light
 * bouncing between them sums to the sheet's reflectance
 *   R = r + t r t + t r^3 t + ... = r + (1 - r)^2 r / (1 - r^2) = 2 r / (1 + r),   T = 1 - R.
 * It reflects specularly with probability R and otherwise passes straight through (the two
 * refractions cancel: no bending, no 1 / eta^2), each weighted by its factor alone: the
 * specular_reflectance and specular_transmittance colours. */
#include "../bsdf.h"
#include "../material.h"

static double sheet_reflectance(const tr_material *m, double cos_abs) {
    double r = tr_fresnel_dielectric(cos_abs, 1.0, m->ior);
    return 2.0 * r / (1.0 + r);
}

static int sample(const tr_bsdf_frame *f, double u0, double u1, double u2, tr_bsdf_sample *out) {
    (void)u1, (void)u2;
    const tr_material *m = f->m;
    vec3 lo = f->lo;
    double R = sheet_reflectance(m, fabs(lo.z));
    out->delta = 1;
    out->pdf = 0.0;
    if (u0 < R) {
        out->wi = tr_bsdf_to_world(f, v3(-lo.x, -lo.y, lo.z));
        out->weight = m->specular; /* specular_reflectance */
        return 1;
    }
    out->wi = tr_bsdf_to_world(f, v3_neg(lo));
    out->weight = m->transmissivity; /* specular_transmittance */
    out->kind = TR_LOBE_TRANSMISSION;
    return 1;
}

/* Whitted: both branches, weighted by R and 1 - R */
static void branches(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, tr_bsdf_branches *out) {
    tr_bsdf_split_branches(sc, m, hit, wo, sheet_reflectance(m, fabs(v3_dot(wo, hit->ns))), out);
}

const tr_bsdf_kind tr_thin_dielectric_bsdf = {
    .name = "thindielectric", .lobe = TR_LOBE_GLOSSY, .sample = sample, .branches = branches, .reads = TR_READS_U0, .interface = 1,
};
