/* warp.h: maps of the unit square onto the shapes samples are drawn on.
 *
 * The concentric map (Shirley and Chiu 1997) takes the square to the unit disk by squares to
 * rings: it keeps areas in proportion and bends the square's strata far less than the polar map
 * (r = sqrt(u1), phi = 2 pi u2), whose strata at the centre are thin wedges, so a stratified or
 * low-discrepancy point set stays spread out on the disk (Mitsuba's square_to_cosine_hemisphere
 * and pbrt's SampleCosineHemisphere use it).  Lifting the disk to the hemisphere (Malley's method)
 * gives directions whose density is cos(theta) / pi.
 *
 * The BSDFs' cosine sampling keeps the polar map all the same: with our samplers its two numbers
 * are the cosine's square and the azimuth, each stratified alone (the correlated multi-jittered
 * pattern's N-rooks, Sobol's (0, 2) pairs).  Measured with the concentric map instead (16 spp, 32
 * seeds, relMSE): stratified point-diffuse 2.14e-3 -> 2.23e-3, cornell-pbr 2.51e-2 -> 2.56e-2,
 * blender-cornell 4.06e-2 -> 4.16e-2; the camera's lens and the coat tables' quadrature use it. */
#ifndef TR_WARP_H
#define TR_WARP_H

#include "core.h"

static inline void tr_concentric_disk(double u1, double u2, double *x, double *y) {
    double a = 2.0 * u1 - 1.0, b = 2.0 * u2 - 1.0;
    *x = *y = 0.0;
    if (a == 0.0 && b == 0.0) return;
    int q = fabs(a) < fabs(b);
    double r = q ? b : a, rp = q ? a : b, phi = 0.25 * TR_PI * rp / r;
    if (q) phi = 0.5 * TR_PI - phi;
    *x = r * cos(phi);
    *y = r * sin(phi);
}

/* a direction about +z with density z / pi, by the polar map (the BSDFs' cosine sampling, above):
 * u1 the square of the disk radius (1 - cos^2 theta), u2 the azimuth in turns */
static inline vec3 tr_cosine_hemisphere(double u1, double u2) {
    double r = sqrt(u1), sp, cp;
    tr_sincos_turn(u2, &sp, &cp);
    return v3(r * cp, r * sp, sqrt(tr_fmax(0.0, 1.0 - u1)));
}

#endif
