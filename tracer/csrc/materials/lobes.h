/* lobes.h: what the materials' files share beyond bsdf.h: a material's microfacet distribution
 * and the rough plastic's coat tables.  Each kind's lobes (in the local shading frame, z the
 * normal, lo toward the viewer, li toward the light, eval returning f cos theta_i) stay private
 * to its file, behind its tr_bsdf_kind. */
#ifndef TR_LOBES_H
#define TR_LOBES_H

#include "../microfacet.h"
#include "../scene.h"

static inline tr_microfacet tr_mf_of(const tr_material *m) {
    tr_microfacet d = {m->distribution, m->alpha, m->alpha_v > 0.0 ? m->alpha_v : m->alpha, m->mf_dcos};
    return d;
}

/* plastic.c: the rough coat's tables, once per scene (bsdf.c's tr_material_commit), copied from
 * the first of the n_done materials done[] already committed that has the same coat */
int tr_plastic_commit(tr_material *m, const tr_material *done, int32_t n_done); /* -1: no memory */

#endif
