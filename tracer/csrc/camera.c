/* camera.c: perspective, orthographic and thin-lens eye rays.
 *
 * Perspective (the lecture): r = normalize(x tan(fov_x/2) u + y tan(fov_y/2) v + w),
 *   P(t) = e + t r, with u right, v up, w forward.
 * Orthographic (the lecture): o = e + x size_x u + y size_y v, P(t) = o + t w.
 * A lens shift (Blender's, an off-axis view) adds (shift_x, shift_y) to the point on the
 * image plane (at distance 1 for perspective) before the ray is formed.
 * Thin lens (the business card's camera): the eye ray's point on the plane of
 * focus, at distance focus_distance along w, is kept; the origin moves to a
 * point of the aperture (a disk of radius aperture_radius, or the card's
 * square of half side aperture_radius) and the direction is renormalised.
 */
#include "camera.h"

/* Shirley-Chiu concentric map of the unit square to the unit disk. */
static void concentric_disk(double u, double v, double *dx, double *dy) {
    double a = 2.0 * u - 1.0, b = 2.0 * v - 1.0;
    if (a == 0.0 && b == 0.0) {
        *dx = *dy = 0.0;
        return;
    }
    double r, phi;
    if (fabs(a) > fabs(b)) {
        r = a;
        phi = (TR_PI / 4.0) * (b / a);
    } else {
        r = b;
        phi = (TR_PI / 2.0) - (TR_PI / 4.0) * (a / b);
    }
    *dx = r * cos(phi);
    *dy = r * sin(phi);
}

tr_ray tr_camera_ray(const tr_camera *cam, double x, double y, double lens_u, double lens_v) {
    tr_ray ray;
    ray.tmin = 0.0;
    ray.tmax = TR_INF;
    double px = x * cam->half_w + cam->shift_x, py = y * cam->half_h + cam->shift_y;
    if (cam->type == TR_CAM_ORTHOGRAPHIC) {
        ray.o = v3_add(cam->eye, v3_add(v3_scale(cam->u, px), v3_scale(cam->v, py)));
        ray.d = cam->w;
    } else {
        ray.o = cam->eye;
        ray.d = v3_normalize(v3_add(v3_add(v3_scale(cam->u, px), v3_scale(cam->v, py)), cam->w));
    }
    if (cam->aperture_radius > 0.0) {
        double lx, ly;
        if (cam->aperture_shape == TR_APERTURE_SQUARE) {
            lx = 2.0 * lens_u - 1.0;
            ly = 2.0 * lens_v - 1.0;
        } else {
            concentric_disk(lens_u, lens_v, &lx, &ly);
        }
        /* the point this ray would hit on the plane of focus */
        double t_focus = cam->focus_distance / v3_dot(ray.d, cam->w);
        vec3 focus = v3_madd(ray.o, ray.d, t_focus);
        vec3 offset = v3_add(v3_scale(cam->u, lx * cam->aperture_radius),
                             v3_scale(cam->v, ly * cam->aperture_radius));
        ray.o = v3_add(ray.o, offset);
        ray.d = v3_normalize(v3_sub(focus, ray.o));
    }
    if (cam->near_clip > 0.0) ray.tmin = cam->near_clip / v3_dot(ray.d, cam->w);
    return ray;
}
