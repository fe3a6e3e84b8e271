/* camera.h: eye rays (the lecture's "compute eye ray").
 *
 * Image coordinates: pixel (i, j) covers [i, i+1) x [j, j+1), row 0 at the
 * top; a sample at (i + sx, j + sy) maps to x = 2 (i + sx) / W - 1 in [-1, 1]
 * (left to right) and y = 1 - 2 (j + sy) / H (bottom to top).
 */
#ifndef TR_CAMERA_H
#define TR_CAMERA_H

#include "scene.h"

/* lens_u, lens_v in [0, 1)^2 pick the point on the aperture (thin lens).  A ray with tmax 0 is
 * none: the image point lies outside a panoramic projection's image (its sample is black and
 * transparent). */
tr_ray tr_camera_ray(const tr_camera *cam, double x, double y, double lens_u, double lens_v);

#endif
