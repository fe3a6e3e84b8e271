/* records.h: the one definition of every record that crosses from Python to the C core.
 *
 * tracer/scene/pack.py packs a scene into rows of float64, one row per object, material,
 * texture, light, the background, the camera, an SDF's settings and a height field's settings;
 * module.c reads them.  Each row's fields are listed here once, in order, with their widths:
 * the C side reads a field as r[TR_COL(MATERIAL, ior)], and the module exports the same lists
 * as tracer._core.RECORDS, {"material": {"ior": (14, 1), ...}}, which pack.py reads to write
 * the field by its name (tracer/scene/records.py).  A new field is one line here, the line in
 * module.c that reads it into the C struct, and the line in pack.py that writes it.
 *
 * Index fields ("... + 1") hold the index plus one, 0 meaning none.
 */
#ifndef TR_RECORDS_H
#define TR_RECORDS_H

/* objects (shape.h's tr_object) */
#define TR_OBJECT_RECORD(X, R)                                                                        \
    X(R, type, 1)              /* TR_SHAPE_* */                                                        \
    X(R, material, 1)          /* index into the materials */                                          \
    X(R, data, 1)              /* a mesh's, SDF's or height field's index */                           \
    X(R, flags, 1)             /* 1: smooth normals, 2: Moller-Trumbore instead of watertight */       \
    X(R, center, 3)            /* a sphere's, placed */                                                \
    X(R, radius, 1)                                                                                    \
    X(R, normal, 3)            /* a plane's n . p + d = 0, placed */                                   \
    X(R, d, 1)                                                                                         \
    X(R, tangent, 3)           /* a plane's texture axes */                                            \
    X(R, bitangent, 3)                                                                                 \
    X(R, to_world, 12)         /* 3 x 4, row-major */                                                  \
    X(R, to_object, 12)                                                                                \
    X(R, radiance, 3)          /* an area emitter's */                                                 \
    X(R, emit_texture, 1)      /* + 1 */                                                               \
    X(R, camera_hidden, 1)                                                                             \
    X(R, transparent_emitter, 1)                                                                       \
    X(R, spot_axis, 3)         /* an area emitter's spot cone (0, 0, 0: none) */                       \
    X(R, spot_cos_cutoff, 1)                                                                           \
    X(R, spot_blend, 1)                                                                                \
    X(R, absorption, 3)        /* the interior medium's absorption coefficient (1/m; 0: none) */

/* materials (scene.h's tr_material) */
#define TR_MATERIAL_RECORD(X, R)                                                                      \
    X(R, type, 1)              /* TR_MAT_* */                                                          \
    X(R, color_texture, 1)                                                                             \
    X(R, ambient, 1)                                                                                   \
    X(R, diffuse, 1)                                                                                   \
    X(R, specular, 3)                                                                                  \
    X(R, shininess, 1)                                                                                 \
    X(R, reflectivity, 3)                                                                              \
    X(R, transmissivity, 3)                                                                            \
    X(R, ior, 1)                                                                                       \
    X(R, fresnel, 1)           /* Phong's TR_FRESNEL_*; blender_principled's TR_BP_* variant flags */  \
    X(R, emission, 3)                                                                                  \
    X(R, eta, 3)                                                                                       \
    X(R, k, 3)                                                                                         \
    X(R, alpha, 1)                                                                                     \
    X(R, two_sided, 1)                                                                                 \
    X(R, distribution, 1)      /* TR_MF_* */                                                           \
    X(R, nonlinear, 1)                                                                                 \
    X(R, spec_weight, 1)                                                                               \
    X(R, opacity_texture, 1)   /* + 1 */                                                               \
    X(R, blend_a, 1)                                                                                   \
    X(R, blend_b, 1)                                                                                   \
    X(R, blend_weight, 1)      /* a texture */                                                         \
    X(R, normal_texture, 1)    /* + 1 */                                                               \
    X(R, bump_texture, 1)      /* + 1 */                                                               \
    X(R, bump_scale, 1)                                                                                \
    X(R, alpha_v, 1)                                                                                   \
    X(R, alpha_texture, 1)     /* + 1 */                                                               \
    X(R, alpha_v_texture, 1)   /* + 1 */                                                               \
    X(R, principled, 12)       /* textures: TR_PR_* or TR_BP_* slots (scene.h) */

/* textures (scene.h's tr_texture) */
#define TR_TEXTURE_RECORD(X, R)                                                                       \
    X(R, type, 1)              /* TR_TEX_* */                                                          \
    X(R, color0, 3)                                                                                    \
    X(R, color1, 3)                                                                                    \
    X(R, scale, 2)             /* u, v: the uv map's diagonal */                                       \
    X(R, skew, 2)              /* its off-diagonal (a rotation): u' = s_u u + k_u v, v' = k_v u + s_v v */ \
    X(R, offset, 2)                                                                                    \
    X(R, image, 1)             /* an image's index, or an attribute texture's slot */                  \
    X(R, wrap, 1)              /* TR_WRAP_* */                                                         \
    X(R, filter, 1)            /* TR_FILTER_* */                                                       \
    X(R, program, 2)           /* a node program's first row in the scene's nodes and its row count */

/* shader node program rows (nodes.h's tr_node): register k of a program is its row k's value */
#define TR_NODE_RECORD(X, R)                                                                          \
    X(R, op, 1)                /* TR_NODE_* */                                                         \
    X(R, sub, 1)               /* the op's variant: a math operation, a blend mode, an input kind */   \
    X(R, inputs, 5)            /* earlier rows of the program whose values it reads */                 \
    X(R, texture, 1)           /* image and texture lookups: the texture's index */                    \
    X(R, params, 16)           /* the op's constants (a ramp's table: in the data rows after it) */

/* lights (scene.h's tr_light) */
#define TR_LIGHT_RECORD(X, R)                                                                         \
    X(R, type, 1)              /* TR_LIGHT_* */                                                        \
    X(R, samples, 1)                                                                                   \
    X(R, inverse_square, 1)                                                                            \
    X(R, intensity, 3)                                                                                 \
    X(R, position, 3)                                                                                  \
    X(R, direction, 3)                                                                                 \
    X(R, edge_u, 3)                                                                                    \
    X(R, edge_v, 3)                                                                                    \
    X(R, radius, 1)                                                                                    \
    X(R, cutoff, 1)            /* radians */                                                           \
    X(R, beam_width, 1)        /* radians */                                                           \
    X(R, texture, 1)           /* + 1 */                                                               \
    X(R, tan_half, 1)                                                                                  \
    X(R, aspect, 1)                                                                                    \
    X(R, cycles_edge, 1)                                                                               \
    X(R, blend, 1)                                                                                     \
    X(R, half_angle, 1)        /* radians: a sun's angular radius */

/* the background (scene.h's tr_background) */
#define TR_BACKGROUND_RECORD(X, R)                                                                    \
    X(R, type, 1)              /* TR_BG_* */                                                           \
    X(R, color, 3)                                                                                     \
    X(R, exponent, 1)                                                                                  \
    X(R, image, 1)                                                                                     \
    X(R, strength, 1)                                                                                  \
    X(R, layout, 1)            /* TR_ENV_* */                                                          \
    X(R, frame, 9)             /* row-major */                                                         \
    X(R, unused, 1)

/* the camera (scene.h's tr_camera) */
#define TR_CAMERA_RECORD(X, R)                                                                        \
    X(R, type, 1)              /* TR_CAM_* */                                                          \
    X(R, eye, 3)                                                                                       \
    X(R, u, 3)                                                                                         \
    X(R, v, 3)                                                                                         \
    X(R, w, 3)                                                                                         \
    X(R, half_w, 1)                                                                                    \
    X(R, half_h, 1)                                                                                    \
    X(R, aperture_radius, 1)                                                                           \
    X(R, focus_distance, 1)                                                                            \
    X(R, aperture_shape, 1)    /* TR_APERTURE_* */                                                     \
    X(R, near_clip, 1)                                                                                 \
    X(R, shift_x, 1)                                                                                   \
    X(R, shift_y, 1)                                                                                   \
    X(R, far_clip, 1)          /* 0: none */                                                           \
    X(R, projection, 1)        /* TR_PANO_* (panoramic cameras) */                                     \
    X(R, pano, 9)              /* the projection's parameters (camera.c says which) */

/* an SDF's marching settings (sdf.h's tr_sdf) */
#define TR_SDF_RECORD(X, R)                                                                           \
    X(R, method, 1)                                                                                    \
    X(R, epsilon_abs, 1)                                                                               \
    X(R, epsilon_rel, 1)                                                                               \
    X(R, step, 1)                                                                                      \
    X(R, interpolate, 1)                                                                               \
    X(R, max_distance, 1)                                                                              \
    X(R, max_steps, 1)                                                                                 \
    X(R, omega, 1)                                                                                     \
    X(R, normal_method, 1)                                                                             \
    X(R, normal_eps_abs, 1)                                                                            \
    X(R, normal_eps_rel, 1)                                                                            \
    X(R, bounded, 1)                                                                                   \
    X(R, bounds, 6)

/* a height field's settings (heightfield.h's tr_heightfield) */
#define TR_HEIGHTFIELD_RECORD(X, R)                                                                   \
    X(R, source, 1)            /* TR_HF_GRID, _FBM, _SINES */                                          \
    X(R, nx, 1)                                                                                        \
    X(R, ny, 1)                                                                                        \
    X(R, size_x, 1)                                                                                    \
    X(R, size_y, 1)                                                                                    \
    X(R, height, 1)                                                                                    \
    X(R, offset, 1)                                                                                    \
    X(R, frequency, 1)                                                                                 \
    X(R, gain, 1)                                                                                      \
    X(R, lacunarity, 1)                                                                                \
    X(R, octaves, 1)                                                                                   \
    X(R, seed, 1)                                                                                      \
    X(R, zmin, 1)                                                                                      \
    X(R, zmax, 1)                                                                                      \
    X(R, lipschitz, 1)                                                                                 \
    X(R, method, 1)            /* TR_HF_FIXED, _ADAPTIVE, _SAFE */                                     \
    X(R, delt, 1)                                                                                      \
    X(R, mint, 1)                                                                                      \
    X(R, maxt, 1)                                                                                      \
    X(R, adaptive, 1)                                                                                  \
    X(R, interpolate, 1)                                                                               \
    X(R, epsilon_abs, 1)                                                                               \
    X(R, epsilon_rel, 1)                                                                               \
    X(R, max_steps, 1)                                                                                 \
    X(R, normal_eps, 1)                                                                                \
    X(R, normal_eps_rel, 1)                                                                            \
    X(R, skip_empty, 1)                                                                                \
    X(R, over_relaxation, 1)

/* Every record: its list and its name in tracer._core.RECORDS. */
#define TR_RECORDS(Y)                      \
    Y(OBJECT, TR_OBJECT_RECORD, object)    \
    Y(MATERIAL, TR_MATERIAL_RECORD, material) \
    Y(TEXTURE, TR_TEXTURE_RECORD, texture) \
    Y(LIGHT, TR_LIGHT_RECORD, light)       \
    Y(BACKGROUND, TR_BACKGROUND_RECORD, background) \
    Y(CAMERA, TR_CAMERA_RECORD, camera)    \
    Y(SDF, TR_SDF_RECORD, sdf)             \
    Y(HEIGHTFIELD, TR_HEIGHTFIELD_RECORD, heightfield) \
    Y(NODE, TR_NODE_RECORD, node)

/* TR_COL(MATERIAL, ior): the field's first column; TR_COLUMNS(MATERIAL): the row's length.
 * Each field's enumerator is followed by one for its last column, so the next field starts
 * after it. */
#define TR_COL(R, name) TR_COL_##R##_##name
#define TR_COLUMNS(R) TR_COLUMNS_##R
#define TR_COLUMN_ENUM_(R, name, n) TR_COL_##R##_##name, TR_COL_##R##_##name##_last_ = TR_COL_##R##_##name + (n) - 1,
#define TR_RECORD_ENUM_(R, LIST, py) enum { LIST(TR_COLUMN_ENUM_, R) TR_COLUMNS_##R };
TR_RECORDS(TR_RECORD_ENUM_)
#undef TR_RECORD_ENUM_

#endif
