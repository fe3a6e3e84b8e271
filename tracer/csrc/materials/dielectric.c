/* dielectric.c: Mitsuba's dielectric, smooth glass: the exact Fresnel F (material.h); reflect
 * with probability F, refract (Snell, in the local frame) otherwise, the transmitted radiance
 * scaled by 1 / eta^2 (eta = int / ext).  The rough one is rough_dielectric.c. */
#include "../bsdf.h"
#include "../material.h"

static int sample(const tr_bsdf_frame *f, double u0, double u1, double u2, tr_bsdf_sample *out) {
    (void)u1, (void)u2;
    const tr_material *m = f->m;
    vec3 lo = f->lo;
    double ci = lo.z;
    int entering = ci > 0.0;
    double eta = entering ? m->ior : 1.0 / m->ior; /* eta_t / eta_i */
    double ac = fabs(ci);
    double F = tr_fresnel_dielectric(ac, entering ? 1.0 : m->ior, entering ? m->ior : 1.0);
    out->delta = 1;
    out->pdf = 0.0;
    if (u0 < F) {
        out->wi = tr_bsdf_to_world(f, v3(-lo.x, -lo.y, lo.z));
        out->weight = m->specular; /* specular_reflectance */
        return 1;
    }
    /* refraction: Snell in the local frame, normal on the incident side */
    double inv = 1.0 / eta;
    double st2 = inv * inv * (1.0 - ac * ac);
    double ct = sqrt(tr_fmax(0.0, 1.0 - st2));
    vec3 li = v3(-inv * lo.x, -inv * lo.y, entering ? -ct : ct);
    out->wi = v3_normalize(tr_bsdf_to_world(f, li));
    out->weight = v3_scale(m->transmissivity, inv * inv); /* radiance scales by 1 / eta^2 */
    out->eta = eta;
    out->kind = TR_LOBE_TRANSMISSION;
    return 1;
}

/* Whitted: both branches, u0 picking each deterministically (below F reflects, above
 * refracts), weighted by F and 1 - F */
static void branches(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, tr_bsdf_branches *out) {
    double ci = v3_dot(wo, hit->ns);
    int entering = ci > 0.0;
    double F = tr_fresnel_dielectric(fabs(ci), entering ? 1.0 : m->ior, entering ? m->ior : 1.0);
    tr_bsdf_split_branches(sc, m, hit, wo, F, out);
}

const tr_bsdf_kind tr_dielectric_bsdf = {
    .name = "dielectric", .lobe = TR_LOBE_GLOSSY, .sample = sample, .branches = branches, .reads = TR_READS_U0, .interface = 1,
};
