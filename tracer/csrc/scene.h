/* scene.h: the flat, C-side scene the renderer reads.
 *
 * tracer/scene/pack.py turns a tracer.Scene into the arrays described here;
 * module.c copies them into these structs and builds the BVHs.  Every array
 * is owned by the tr_scene (freed by tr_scene_free).
 */
#ifndef TR_SCENE_H
#define TR_SCENE_H

#include "bvh.h"
#include "core.h"
#include "heightfield.h"
#include "sdf.h"

/* ---- shapes (shape.h lists their verbs) ---- */
typedef enum {
    TR_SHAPE_PLANE = 0,
    TR_SHAPE_SPHERE = 1,
    TR_SHAPE_MESH = 2,
    TR_SHAPE_SDF = 3,
    TR_SHAPE_HEIGHTFIELD = 4,
    TR_SHAPE_DISK = 5,
    TR_SHAPE_CYLINDER = 6,
    TR_SHAPE_FACING_DISK = 7
} tr_shape_type;

typedef struct {
    const float *positions; /* 3 per vertex */
    const float *normals;   /* 3 per vertex, or NULL */
    const float *uvs;       /* 2 per vertex, or NULL */
    const float *tangents;  /* 4 per vertex (MikkTSpace tangent xyz, bitangent sign), or NULL */
    uint32_t *faces;        /* 3 per triangle, reordered into BVH leaf order */
    uint32_t *face_ids;     /* original triangle index of each reordered face */
    int64_t n_vertices, n_faces;
    tr_bvh bvh;
    float *owned;           /* positions/normals/uvs storage */
    float *world;           /* a flattened mesh (its one object is in the world mesh): the world-space
                             * vertices, 3 per vertex (tr_world_vertex), made with the world mesh; else NULL */
    /* mesh attributes (vertex or face colours, weights): per original triangle its three
     * corners' RGB values (face attributes repeated), 9 floats a triangle, or NULL where
     * this mesh lacks the attribute; the slot is the attribute texture's `image` */
    float **attrs;
    int32_t n_attrs;
} tr_mesh;

typedef struct {
    int32_t type;     /* tr_shape_type */
    int32_t material; /* index into materials */
    int32_t mesh;     /* index into meshes, sdfs or heightfields, by type */
    int32_t smooth;   /* TR_SHAPE_MESH: interpolate vertex normals when present */
    int32_t watertight; /* TR_SHAPE_MESH: 1 Woop et al. (default), 0 Möller–Trumbore */
    /* sphere */
    vec3 center;
    double radius;
    /* plane: the points p with n.p + d = 0 (the lecture's Ax+By+Cz+D=0) */
    vec3 normal;
    double d;
    vec3 tangent, bitangent; /* texture axes of the plane; origin = -d n */
    /* meshes, SDFs, height fields, disks, cylinders: object -> world and its inverse */
    tr_xform to_world, to_object;
    float bounds[6]; /* world bounds (min xyz, max xyz); planes and some SDFs are unbounded */
    vec3 radiance;   /* area emitter on this shape (W/m^2/sr, one-sided, along the normal); 0: none */
    int32_t emitter; /* index into the scene's area emitters, -1 if none */
    int32_t emit_texture; /* textured radiance: radiance times this texture at the point, -1 none */
    /* a spot cone on the emission (a Blender spot light with a radius): the radiance toward w, from
     * the emitting point, times tr_spot_smoothstep(w . spot_axis, ...); spot_axis 0: none */
    vec3 spot_axis;
    double spot_cos_cutoff, spot_blend;
    int32_t flat; /* TR_SHAPE_MESH: its triangles live in the scene's world mesh, not behind its own BVH */
    int32_t camera_hidden; /* camera rays pass through it (tr_intersect_camera); other rays see it */
    int32_t light; /* a transparent emitter (Blender's lights): rays pass through it after collecting its
                    * emission (the integrators), shadow rays ignore it (tr_occluded) */
    int32_t uv; /* TR_SHAPE_SPHERE: its hits get uv and dp/du, dp/dv (set by tr_scene_commit: 1 when its
                 * material or emission reads them; 0 leaves them zero, tr_hit_uv fills them later) */
    vec3 absorption; /* its interior: a medium that absorbs sigma_a per metre (Beer-Lambert, path.c); 0: none */
} tr_object;

/* The world mesh (shapes/world_mesh.c): the triangles of every mesh object that
 * is the only user of its mesh, transformed into the world (rounded to float)
 * and put behind one BVH, so a ray walks one tree instead of a top-level tree
 * and a tree per mesh, each with its own transform and set-up (Embree and
 * Mitsuba build scenes the same way).  Instanced meshes and Möller–Trumbore
 * meshes keep their own BVH. */
typedef struct {
    float *tris;     /* 9 floats per triangle: its world-space vertices, in BVH leaf order */
    int32_t *object; /* per triangle: the object it belongs to */
    int32_t *face;   /* per triangle: its index in that object's mesh (the mesh's leaf order) */
    int64_t n;
    tr_bvh bvh;
} tr_world_mesh;

/* ---- textures ---- */
typedef enum {
    TR_TEX_CONSTANT = 0,
    TR_TEX_CHECKER = 1,
    TR_TEX_IMAGE = 2,
    TR_TEX_ATTRIBUTE = 3,
    TR_TEX_NODES = 4 /* a shader node program (nodes.h), its rows in the scene's nodes */
} tr_texture_type;

typedef struct {
    int32_t type;
    vec3 color0, color1; /* constant: color0; checker: the two colours */
    double scale_u, scale_v, skew_u, skew_v, offset_u, offset_v; /* u' = s_u u + k_u v + o_u, v' = k_v u + s_v v + o_v */
    int32_t image;  /* TR_TEX_IMAGE: index into images; TR_TEX_ATTRIBUTE: the mesh attribute slot */
    int32_t wrap;   /* TR_WRAP_*: how image texel indices outside the image map back */
    int32_t filter; /* TR_FILTER_*: bilinear between texel centres, or the nearest texel */
    int32_t first, count; /* TR_TEX_NODES: the program's rows in the scene's nodes */
} tr_texture;

/* one row of a shader node program (nodes.c evaluates them; records.h's NODE row) */
typedef struct {
    int32_t op, sub;
    int32_t in[5];   /* rows of the same program before this one */
    int32_t texture; /* TR_NODE_IMAGE and TR_NODE_TEXTURE: a texture index (not a node program) */
    double p[16];
} tr_node;

enum { TR_WRAP_REPEAT = 0, TR_WRAP_MIRROR = 1, TR_WRAP_CLAMP = 2 };
enum { TR_FILTER_BILINEAR = 0, TR_FILTER_NEAREST = 1 };

typedef struct {
    const float *pixels; /* linear RGB, row 0 at the top, 3 floats per pixel */
    int32_t width, height;
} tr_image;

/* ---- materials ---- */
typedef enum {
    TR_MAT_PHONG = 0,
    TR_MAT_BLINN_PHONG = 1,
    /* physically based (bsdf.h) */
    TR_MAT_DIFFUSE = 2,
    TR_MAT_CONDUCTOR = 3,
    TR_MAT_DIELECTRIC = 4,
    TR_MAT_ROUGH_CONDUCTOR = 5,
    TR_MAT_ROUGH_DIELECTRIC = 6,
    TR_MAT_PLASTIC = 7,
    TR_MAT_ROUGH_PLASTIC = 8,
    TR_MAT_BLEND = 9,
    TR_MAT_PRINCIPLED = 10,
    TR_MAT_PRINCIPLED_THIN = 11,
    TR_MAT_BLENDER_PRINCIPLED = 12, /* materials/blender_principled.c */
    TR_MAT_THIN_DIELECTRIC = 13, /* materials/thin_dielectric.c */
    TR_MAT_COUNT /* one past the last */
} tr_material_type;

/* Blender's Principled BSDF's inputs (materials/blender_principled.c), each a texture in
 * tr_material.principled: the tints as colours, the rest as luminance; ior is tr_material.ior */
enum {
    TR_BP_METALLIC = 0,
    TR_BP_ROUGHNESS,
    TR_BP_SPEC_LEVEL,
    TR_BP_SPEC_TINT,
    TR_BP_TRANSMISSION,
    TR_BP_COAT,
    TR_BP_COAT_ROUGHNESS,
    TR_BP_COAT_IOR,
    TR_BP_COAT_TINT,
    TR_BP_ANISOTROPIC,
    TR_BP_ANISO_ROTATION,
    TR_BP_COUNT
};
/* its variants, in tr_material.fresnel: Cycles' closures the Glossy and Glass BSDF nodes make
 * are the Principled's metal and glass lobes with other Fresnel set-ups */
#define TR_BP_SINGLE_SCATTER 1 /* the GGX distribution, not Multiscatter GGX: no energy compensation */
#define TR_BP_METAL_CONSTANT 2 /* the metallic lobe's Fresnel is the base colour itself (Glossy BSDF) */
#define TR_BP_GLASS_COLOR 4    /* the glass reflects and transmits tinted by the base colour (Glass BSDF) */

/* the principled materials' weights (materials/principled.c), each a texture */
enum {
    TR_PR_ROUGHNESS = 0,
    TR_PR_ANISOTROPIC,
    TR_PR_METALLIC,
    TR_PR_SPEC_TRANS,
    TR_PR_SPEC_TINT,
    TR_PR_SHEEN,
    TR_PR_SHEEN_TINT,
    TR_PR_FLATNESS,
    TR_PR_CLEARCOAT,
    TR_PR_CLEARCOAT_GLOSS,
    TR_PR_ETA,        /* principledthin only (principled's eta is ior) */
    TR_PR_DIFF_TRANS, /* principledthin only */
    TR_PR_COUNT
};

#define TR_ROUGH_TABLE 64 /* Mitsuba's MI_ROUGH_TRANSMITTANCE_RES */
typedef enum { TR_FRESNEL_NONE = 0, TR_FRESNEL_SCHLICK = 1, TR_FRESNEL_EXACT = 2 } tr_fresnel;

/* The kind of lobe a BSDF sample took (tr_bsdf_sample.kind), as Cycles labels its bounces for
 * its Light Paths limits: diffuse (Lambert, a principled diffuse, diffuse transmission), glossy
 * (microfacet or mirror reflection), transmission (refraction), transparent (a mask letting the
 * path through). */
enum { TR_LOBE_DIFFUSE = 0, TR_LOBE_GLOSSY = 1, TR_LOBE_TRANSMISSION = 2, TR_LOBE_TRANSPARENT = 3, TR_LOBE_KINDS = 4 };

/* Which of a sample's three numbers (u0; u1, u2) a consumer reads: tr_material_draw_reads (a
 * BSDF sample), tr_emitter_sample_reads (a light sample).  The path tracer does not form a
 * number nobody reads, but still draws its random numbers from the sample's stream, so every
 * other number, and the image, stays the same bits (integrators/path.c). */
#define TR_READS_U0 1
#define TR_READS_U12 2
#define TR_READS_ALL (TR_READS_U0 | TR_READS_U12)

/* The estimator's sampling choices, each of which tr_scene.estimator_off can switch back to the
 * plain strategy it replaced, so that the estimator benchmark shows each one's own gain
 * (validation/bench_estimator.py); every combination is unbiased. */
#define TR_EST_SPHERE_CONE 1   /* a sphere emitter by the cone it subtends (off: uniform by area) */
#define TR_EST_POWER_SELECT 2  /* the light by estimated power (off: uniformly) */
#define TR_EST_CONSTANT_BSDF 4 /* a constant environment beside other lights left to BSDF sampling (off: light-sampled) */
#define TR_EST_VISIBLE 8       /* GGX and Beckmann microfacets from the visible normals (off: D cos) */
#define TR_EST_LOBE_ALBEDO 16  /* principled's lobes by estimated albedo (off: Mitsuba's odds) */
#define TR_EST_SOLID_ANGLE 32  /* small mesh emitters by the solid angle of their triangles (off: by area) */
#define TR_EST_FACING 64       /* a reflecting surface's light choice skips lights behind it (off: not) */
#define TR_EST_ENV_SHARE 128   /* an environment map takes half of the light choice (off: by its power) */
#define TR_EST_LIGHT_TREE 256  /* past TR_SPATIAL_LIGHTS lights, the choice walks a light tree (off: by power) */

typedef struct {
    int32_t type;
    int32_t color_texture; /* base colour texture index */
    double ambient, diffuse; /* ka, kd: weights of the base colour */
    vec3 specular;            /* ks */
    double shininess;
    vec3 reflectivity;   /* kr */
    vec3 transmissivity; /* kt */
    double ior;
    int32_t fresnel;
    vec3 emission;
    /* physically based materials: color_texture is the reflectance, specular the
     * specular reflectance, transmissivity the specular transmittance, ior the
     * interior / exterior index ratio */
    vec3 eta, k;     /* conductor complex index */
    double alpha;    /* microfacet roughness (alpha_u, along the texture tangent when anisotropic) */
    double alpha_v;  /* anisotropic: along t = n x s; 0 or alpha: isotropic */
    int32_t alpha_texture, alpha_v_texture; /* textured roughness (luminance), -1: the constants above */
    int32_t two_sided;
    int32_t distribution; /* TR_MF_GGX or TR_MF_BECKMANN (microfacet.h) */
    int32_t mf_dcos;      /* draw microfacets from D cos, not the visible normals (set at commit
                           * from the scene's estimator_off, TR_EST_VISIBLE) */
    /* plastics (materials/plastic.c): Mitsuba's specular sampling weight, internal
     * scattering (fdr: F_dr of the smooth coat, or the rough coat's internal reflectance),
     * and the rough coat's external transmittance at cos theta = i / (TR_ROUGH_TABLE - 1) */
    int32_t nonlinear;
    double spec_weight, fdr;
    int32_t opacity_texture; /* mask: its opacity texture (luminance), -1 for an opaque surface */
    /* blend: (1 - w) blend_a + w blend_b, w the weight texture's luminance; blend_smooth is
     * set when the scene is committed (either part has a smooth lobe) */
    int32_t blend_a, blend_b, blend_weight, blend_smooth;
    /* which of tr_bsdf_draw's numbers the material reads (TR_READS_U0, TR_READS_U12),
     * set when the scene is committed; all of them when the scene's skip_unread is off */
    int32_t draw_reads;
    /* every lobe reflects (no transmission): a light wholly behind the shading normal, on the
     * side tr_bsdf_facing_normal says, cannot light the point, and the light choice weighs it 0
     * there (lights/emitter.c); set when the scene is committed */
    int32_t reflect_only;
    int32_t normal_texture; /* normal map (tangent-space RGB, 2 c - 1), -1 for none */
    int32_t bump_texture;   /* bump map (a height texture's luminance), -1 for none */
    double bump_scale;      /* the height's scale */
    int32_t principled[TR_PR_COUNT]; /* principled: its weights' textures (luminance); color_texture is
                                      * the base colour, ior its eta */
    double *ext_trans; /* TR_ROUGH_TABLE values, allocated for rough plastics only (tr_material_free) */
} tr_material;

/* ---- lights ---- */
typedef enum {
    TR_LIGHT_POINT = 0,
    TR_LIGHT_SPOT = 1,
    TR_LIGHT_DIRECTIONAL = 2,
    TR_LIGHT_RECT = 3,
    TR_LIGHT_SPHERE = 4,
    TR_LIGHT_PROJECTOR = 5
} tr_light_type;

typedef struct {
    int32_t type;
    int32_t samples;        /* shadow rays per shading point (area lights) */
    int32_t inverse_square; /* 1: intensity / r^2; 0: no distance falloff */
    vec3 intensity;         /* colour * intensity */
    vec3 position;          /* point, spot; rect corner; sphere centre */
    vec3 direction;         /* spot axis; directional: direction light travels */
    vec3 edge_u, edge_v;    /* rect */
    double radius;          /* sphere */
    double cos_cutoff, cutoff, beam_width; /* spot (radians) */
    int32_t cycles_edge; /* spot: Cycles' smoothstep edge in cosine instead of Mitsuba's linear one in angle */
    double blend;        /* spot, cycles_edge: Blender's Spot Blend */
    double half_angle;   /* directional: angular radius of the disk it comes from (0: a delta light) */
    /* projector: edge_u / edge_v its left / up axes, direction its forward axis, the image
     * spanning x / z in [-tan_half, tan_half] and y / z in [-tan_half / aspect, ...] */
    int32_t texture;        /* projector: its image; spot: its texture (tan_half = tan cutoff); -1 none */
    double tan_half, aspect;
} tr_light;

/* ---- background ---- */
typedef enum { TR_BG_CONSTANT = 0, TR_BG_SKY = 1, TR_BG_ENVMAP = 2 } tr_background_type;

typedef enum { TR_ENV_BLENDER = 0, TR_ENV_MITSUBA = 1 } tr_envmap_layout;

typedef struct {
    int32_t type;
    vec3 color;
    double exponent;  /* sky: color * (1 - d.z)^exponent (the business card's sky) */
    int32_t image;    /* envmap */
    double strength;  /* envmap multiplier */
    int32_t layout;   /* envmap: TR_ENV_BLENDER (Z up) or TR_ENV_MITSUBA (Y up), background.c */
    double frame[9];  /* envmap: to_world rotation, row-major (world = frame * local) */
    /* envmap importance sampling, built at commit: a piecewise-constant density over the
     * W x H cells of (u, theta / pi); row r's cells have cdf[r * (W + 1) + 0..W] and the rows
     * the marginal row_cdf[0..H] (both unnormalised, starting at 0) */
    double *cdf, *row_cdf;
    int32_t cdf_w, cdf_h;
} tr_background;

/* ---- camera (camera.h) ---- */
typedef enum { TR_CAM_PERSPECTIVE = 0, TR_CAM_ORTHOGRAPHIC = 1, TR_CAM_PANORAMIC = 2 } tr_camera_type;
/* Cycles' panoramic projections (camera.c) */
typedef enum {
    TR_PANO_EQUIRECTANGULAR = 0,
    TR_PANO_EQUIANGULAR_CUBEMAP_FACE = 1,
    TR_PANO_MIRRORBALL = 2,
    TR_PANO_FISHEYE_EQUIDISTANT = 3,
    TR_PANO_FISHEYE_EQUISOLID = 4,
    TR_PANO_FISHEYE_LENS_POLYNOMIAL = 5,
    TR_PANO_CENTRAL_CYLINDRICAL = 6
} tr_panorama;
typedef enum { TR_APERTURE_DISK = 0, TR_APERTURE_SQUARE = 1 } tr_aperture_shape;

typedef struct {
    int32_t type;
    vec3 eye;
    vec3 u, v, w;     /* right, up, forward: orthonormal */
    double half_w, half_h; /* perspective: tan of the half angles; ortho: half extents (m) */
    double shift_x, shift_y; /* lens shift: the view's centre offset along u and v, in the units of
                              * half_w and half_h (0, 0: centred) */
    double aperture_radius; /* thin lens: 0 = pinhole */
    double focus_distance;  /* distance of the plane of focus along w */
    int32_t aperture_shape;
    double near_clip;
    double far_clip; /* eye rays end at this distance along w (panoramic: along the ray); 0: never */
    int32_t projection; /* TR_CAM_PANORAMIC: a TR_PANO_*, with its parameters pano[] (camera.c) */
    double pano[9];
} tr_camera;

/* What the light choice knows of one light (emitter.c): where it can send light from and to.
 * Bounded lights lie in the sphere (c, r) and reach only points p with
 * dot(axis, p) > plane_d (TR_LB_PLANE: a one-sided planar emitter) or
 * dot(axis, (p - c) / |p - c|) > cos_cut (TR_LB_CONE: a spot or projector at c); TR_LB_INFINITE
 * lights (directional, environment) reach everything. */
enum { TR_LB_OMNI = 0, TR_LB_PLANE = 1, TR_LB_CONE = 2, TR_LB_INFINITE = 3 };
typedef struct {
    int32_t kind;
    vec3 c, axis;
    double r, cos_cut;
    double plane_d; /* TR_LB_PLANE: the emitting side is dot(axis, p) > plane_d */
    double phi;     /* estimated power (0: never chosen) */
    double imp;     /* the choice's weight at a point: imp / max(d^2, r^2) for bounded lights, imp for
                     * infinite ones, 4 pi times the irradiance each sends at normal incidence */
} tr_light_bound;

/* An area emitter: an object with radiance (sampled as lights/emitter.c says: a sphere by its
 * cone, a mesh of few triangles by their solid angle, the rest uniformly by area). */
typedef struct {
    int32_t object;
    double area;     /* world-space area */
    double *cdf;     /* meshes: cumulative world area per triangle (n_faces entries) */
    int64_t n;
} tr_area_emitter;

/* A node of the light tree (light_tree.h): the lights below it lie in the sphere (c, r) and send
 * light only in directions within theta_o + theta_e of w (cos_o = cos theta_o, -1: every
 * direction); imp is the sum of their tr_light_bound.imp.  A leaf holds one light (`light`, of the
 * n_sampled); an interior node (light -1) has its children at index + 1 and `right`. */
typedef struct {
    vec3 c, w;
    double r, cos_o, sin_o, cos_e;
    double imp;
    int32_t light, right;
} tr_light_node;

#define TR_DIRECT_OBJECTS 4 /* the default direct_limit */
#define TR_SPATIAL_LIGHTS 64 /* up to this many lights, the choice weighs each at the shading point */

typedef struct {
    tr_object *objects;
    int32_t n_objects;
    int32_t failed_object; /* the object a commit's TR_ERR_INVALID is about (-1: none) */
    int32_t *unbounded; /* indices of unbounded objects (planes, unbounded SDFs), tested one by one */
    int32_t n_unbounded;
    int32_t *bounded; /* indices of bounded objects, in top-level BVH order */
    int32_t n_bounded;
    tr_bvh top; /* over the bounded objects (not walked when there are direct_limit or fewer) */
    tr_world_mesh world; /* the flattened mesh objects (not in `bounded`) */
    int32_t flatten;     /* build the world mesh (1, the default; 0 to compare; 2 also flattens the meshes
                            shape.c's precision rule keeps in their own space, to measure that rule) */
    int32_t direct_limit; /* this many bounded objects or fewer are tested one by one (0: always the tree) */
    int32_t skip_uv;      /* spheres whose material reads no uv skip it (tr_object.uv; on by default) */
    int32_t estimator_off; /* TR_EST_* bits: the sampling improvements switched off (benchmarks) */
    int32_t skip_unread;  /* the path's stratified numbers that no material or light reads are not
                           * formed (tr_material.draw_reads, light_reads; on by default) */
    int32_t light_reads;  /* which of tr_emitter_sample_at's numbers the scene's lights read */
    int32_t n_camera_hidden; /* objects camera rays pass through */
    tr_mesh *meshes;
    int32_t n_meshes;
    tr_sdf *sdfs;
    int32_t n_sdfs;
    tr_heightfield *heightfields;
    int32_t n_heightfields;
    tr_material *materials;
    int32_t n_materials;
    tr_texture *textures;
    int32_t n_textures;
    tr_node *nodes;  /* every node program's rows, one after another (textures name their runs) */
    int32_t n_nodes;
    tr_image *images;
    int32_t n_images;
    float *image_store;
    tr_light *lights;
    int32_t n_lights;
    tr_background background;
    vec3 ambient; /* scene ambient light La, times each material's ka */
    tr_area_emitter *emitters;
    int32_t n_emitters;
    int32_t *delta_lights;  /* indices of the point, spot and directional lights */
    int32_t n_delta_lights;
    int32_t n_sampled;      /* lights next-event estimation chooses among (emitter.h) */
    /* the path tracer's light selection (emitter.h): the probability of each of the n_sampled
     * lights (estimated power over the total; 0 for a constant environment, which BSDF sampling
     * finds) and its running sum, n_sampled + 1 entries from 0 */
    double *light_pmf, *light_cdf;
    int32_t n_chosen; /* lights whose probability is > 0 */
    tr_light_bound *light_bounds; /* n_sampled: what the choice at a point weighs */
    int32_t spatial;    /* the choice depends on the shading point: 1 weighs every light (n_sampled <=
                         * TR_SPATIAL_LIGHTS), 2 walks the light tree (more lights); 0: by power alone */
    tr_light_node *light_tree; /* spatial 2: the bounded lights' tree, root first (light_tree.h) */
    int32_t n_light_nodes;
    uint64_t *light_trail; /* spatial 2, n_sampled: a bounded light's way down the tree (bit d set:
                            * the right child at depth d) */
    int32_t *light_top;    /* spatial 2: the unbounded lights with a positive light_pmf, chosen beside
                            * the tree's root */
    int32_t n_light_top;
    int32_t env_share;  /* the environment map's index among them when it takes half the choice; -1: none */

    tr_camera camera;
    const void *base; /* set: the geometry, lights and images are another scene's (tr_scene_commit_materials) */
} tr_scene;

/* Build the acceleration structures once all arrays are filled. */
tr_status tr_scene_commit(tr_scene *s);
/* What tr_scene_commit derives from the materials alone (their tables and flags, the objects' uv
 * flags); a scene whose `base` is set shares everything else with another scene's commit and owns
 * only its objects, materials and textures (tr_scene_free frees those alone). */
tr_status tr_scene_commit_materials(tr_scene *s);
void tr_scene_free(tr_scene *s);

#endif
