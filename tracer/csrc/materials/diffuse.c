/* diffuse.c: Mitsuba's diffuse BSDF, the Lambertian f = rho / pi (rho its reflectance texture),
 * sampled by the cosine: Malley's method, the unit disk's polar map lifted to the hemisphere
 * (pdf = cos / pi, so the sample's weight is rho). */
#include "../bsdf.h"
#include "../texture.h"
#include "../warp.h"

static vec3 eval(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    if (f->lo.z <= 0.0 || li.z <= 0.0) return v3(0, 0, 0);
    /* geometric guard: light must arrive on the viewer's side of the true surface */
    if (tr_bsdf_off_side(f, wi)) return v3(0, 0, 0);
    return v3_scale(tr_texture_eval_hit(f->sc, f->m->color_texture, f->hit), li.z * TR_INV_PI);
}

static double pdf(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    (void)wi;
    return (f->lo.z > 0.0 && li.z > 0.0) ? li.z * TR_INV_PI : 0.0;
}

static int sample(const tr_bsdf_frame *f, double u0, double u1, double u2, tr_bsdf_sample *out) {
    (void)u0;
    out->kind = TR_LOBE_DIFFUSE;
    if (f->lo.z <= 0.0) return 0;
    vec3 li = tr_cosine_hemisphere(u1, u2);
    out->wi = tr_bsdf_to_world(f, li);
    out->pdf = li.z * TR_INV_PI;
    if (!(out->pdf > 0.0) || tr_bsdf_off_side(f, out->wi)) return 0;
    out->weight = tr_texture_eval_hit(f->sc, f->m->color_texture, f->hit);
    return 1;
}

const tr_bsdf_kind tr_diffuse_bsdf = {
    .name = "diffuse", .eval = eval, .lobe = TR_LOBE_DIFFUSE, .pdf = pdf, .sample = sample, .reflects_only = tr_bsdf_always,
    .reads = TR_READS_U12,
};
