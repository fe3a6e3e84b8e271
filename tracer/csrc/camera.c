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
 * Panoramic (Cycles' projections, intern/cycles/kernel/camera/projection.h): the image point
 * (s, t) = ((x + 1) / 2, (y + 1) / 2) in [0, 1]^2 maps to a direction written in the frame
 * (forward w, right u, up v); a point outside the projection's image (a fisheye's circle, the
 * mirror ball) has no ray (tmax 0), and its pixel stays black and transparent as in Cycles.
 */
#include "camera.h"
#include "warp.h"

/* cos(theta) forward plus sin(theta) along the image-plane direction (a, b) / r: a fisheye's ray
 * at angle theta from the axis */
static vec3 fisheye_direction(const tr_camera *cam, double theta, double a, double b, double r) {
    double st = sin(theta), ct = cos(theta);
    if (!(r > 0.0)) return cam->w;
    return v3_add(v3_scale(cam->w, ct), v3_scale(v3_add(v3_scale(cam->u, a), v3_scale(cam->v, b)), st / r));
}

/* The direction for image point (s, t) in [0, 1]^2 (t up), and 0 where the projection has none.
 * pano[] holds, by projection:
 *   equirectangular:     longitude min, max and latitude min, max (radians): longitude lon =
 *                        mix(min, max, s) turns right from w, latitude lat = mix(min, max, t) up;
 *                        d = cos lat (cos lon w + sin lon u) + sin lat v
 *   fisheye_equidistant: fov; (a, b) = (2 s - 1, 2 t - 1), r = |(a, b)| <= 1, theta = r fov / 2
 *   fisheye_equisolid:   lens, fov, sensor width, height (mm); (a, b) = ((s - 1/2) width,
 *                        (t - 1/2) height), r <= 2 lens sin(fov / 4), theta = 2 asin(r / (2 lens))
 *   fisheye_lens_polynomial: k0..k4, fov, sensor width, height; theta = -(k0 + k1 r + ... + k4 r^4),
 *                        |theta| <= fov / 2
 *   mirrorball:          the view in a mirror ball: in the disk (a, b) = (2 s - 1, 2 t - 1), |(a, b)| =
 *                        rho <= 1, the ball's normal leans asin(rho), so the ray leans theta =
 *                        2 asin(rho) from forward toward (a, b): the centre sees forward, the rim behind
 *   equiangular_cubemap_face: d = normalize(w + tan((s - 1/2) pi / 2) u + tan((t - 1/2) pi / 2) v)
 *   central_cylindrical: angle min, max (radians) and height min, max: a = mix(min, max, s)
 *                        turning right, h = mix(min, max, t); d = normalize(cos a w + sin a u + h v) */
static vec3 panorama_direction(const tr_camera *cam, double s, double t) {
    const double *k = cam->pano;
    switch (cam->projection) {
    case TR_PANO_EQUIRECTANGULAR: {
        double lon = k[0] + s * (k[1] - k[0]), lat = k[2] + t * (k[3] - k[2]);
        double cl = cos(lat);
        return v3_add(v3_add(v3_scale(cam->w, cl * cos(lon)), v3_scale(cam->u, cl * sin(lon))),
                      v3_scale(cam->v, sin(lat)));
    }
    case TR_PANO_FISHEYE_EQUIDISTANT: {
        double a = 2.0 * s - 1.0, b = 2.0 * t - 1.0, r = sqrt(a * a + b * b);
        if (r > 1.0) return v3(0, 0, 0);
        return fisheye_direction(cam, r * k[0] * 0.5, a, b, r);
    }
    case TR_PANO_FISHEYE_EQUISOLID: {
        double a = (s - 0.5) * k[2], b = (t - 0.5) * k[3], r = sqrt(a * a + b * b);
        if (r > 2.0 * k[0] * sin(k[1] * 0.25)) return v3(0, 0, 0);
        return fisheye_direction(cam, 2.0 * asin(tr_fmin(r / (2.0 * k[0]), 1.0)), a, b, r);
    }
    case TR_PANO_FISHEYE_LENS_POLYNOMIAL: {
        double a = (s - 0.5) * k[6], b = (t - 0.5) * k[7], r = sqrt(a * a + b * b);
        double theta = -(k[0] + r * (k[1] + r * (k[2] + r * (k[3] + r * k[4]))));
        if (fabs(theta) > 0.5 * k[5]) return v3(0, 0, 0);
        return fisheye_direction(cam, theta, a, b, r);
    }
    case TR_PANO_MIRRORBALL: {
        double a = 2.0 * s - 1.0, b = 2.0 * t - 1.0;
        if (a * a + b * b > 1.0) return v3(0, 0, 0);
        /* Cycles' ball: its point n = (a, c, b), c = -sqrt(1 - a^2 - b^2), reflects I = (0, -1, 0)
         * into D = 2 (n . I) n - I, whose (x, y, z) are our (u, -w, v): the ball's centre sees
         * forward, its rim behind (measured against Cycles' render of the same camera) */
        double c = -sqrt(tr_fmax(0.0, 1.0 - a * a - b * b));
        double nd = -2.0 * c; /* 2 n . I */
        double X = nd * a, Y = nd * c + 1.0, Z = nd * b;
        return v3_add(v3_add(v3_scale(cam->w, -Y), v3_scale(cam->u, X)), v3_scale(cam->v, Z));
    }
    case TR_PANO_EQUIANGULAR_CUBEMAP_FACE: {
        double a = tan((s - 0.5) * (0.5 * TR_PI)), b = tan((t - 0.5) * (0.5 * TR_PI));
        return v3_normalize(v3_add(v3_add(cam->w, v3_scale(cam->u, a)), v3_scale(cam->v, b)));
    }
    case TR_PANO_CENTRAL_CYLINDRICAL: {
        double a = k[0] + s * (k[1] - k[0]), h = k[2] + t * (k[3] - k[2]);
        return v3_normalize(v3_add(v3_add(v3_scale(cam->w, cos(a)), v3_scale(cam->u, sin(a))), v3_scale(cam->v, h)));
    }
    default:
        return v3(0, 0, 0);
    }
}

tr_ray tr_camera_ray(const tr_camera *cam, double x, double y, double lens_u, double lens_v) {
    tr_ray ray;
    ray.tmin = 0.0;
    ray.tmax = TR_INF;
    if (cam->type == TR_CAM_PANORAMIC) {
        ray.o = cam->eye;
        ray.d = panorama_direction(cam, 0.5 * (x + 1.0), 0.5 * (y + 1.0));
        if (v3_is_zero(ray.d)) {
            ray.tmax = 0.0; /* no ray: outside the projection's image */
            return ray;
        }
        ray.d = v3_normalize(ray.d);
        ray.tmin = cam->near_clip; /* along the ray, as Cycles clips a panorama */
        if (cam->far_clip > 0.0) ray.tmax = cam->far_clip;
        return ray;
    }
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
            tr_concentric_disk(lens_u, lens_v, &lx, &ly);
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
    if (cam->far_clip > 0.0) ray.tmax = cam->far_clip / v3_dot(ray.d, cam->w); /* the plane at far_clip */
    return ray;
}
