/* binding.h: what the two halves of the Python binding share: module.c (the tracer's API:
 * scenes, renders, ray queries) and probes.c (the test probes: single BSDF, light, texture,
 * filter, camera and marching queries that the tests and the validation check formulas with).
 * Only these two files include Python; the core knows nothing of it.
 */
#ifndef TR_BINDING_H
#define TR_BINDING_H

#define Py_LIMITED_API 0x030B0000
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#if defined(_MSC_VER)
#include <intrin.h>
#endif
#include <stdlib.h>
#include <string.h>

#include "background.h"
#include "bsdf.h"
#include "camera.h"
#include "light_tree.h"
#include "emitter.h"
#include "film.h"
#include "heightfield.h"
#include "integrator.h"
#include "light.h"
#include "material.h"
#include "microfacet.h"
#include "nodes.h"
#include "records.h"
#include "render.h"
#include "scene.h"
#include "sdf.h"
#include "shape.h"
#include "texture.h"

#define K_OBJECT TR_COLUMNS(OBJECT)
#define K_MATERIAL TR_COLUMNS(MATERIAL)
#define K_TEXTURE TR_COLUMNS(TEXTURE)
#define K_LIGHT TR_COLUMNS(LIGHT)
#define K_BACKGROUND TR_COLUMNS(BACKGROUND)
#define K_SDF TR_COLUMNS(SDF)
#define K_HEIGHTFIELD TR_COLUMNS(HEIGHTFIELD)
#define K_CAMERA TR_COLUMNS(CAMERA)
#define K_NODE TR_COLUMNS(NODE)

/* a held buffer-protocol view */
typedef struct {
    Py_buffer view;
    int held;
} buffer;

/* Take a C-contiguous buffer of `itemsize`-byte items, at least `min_items` of them (whole
 * rows of `row` when row > 0), of one of the struct-module `types` ('d', 'f', 'i', 'I', 'B');
 * -1 with the exception set (naming `name`) otherwise. */
int get_buffer_fmt(PyObject *obj, buffer *b, Py_ssize_t itemsize, Py_ssize_t min_items, Py_ssize_t row,
                   int writable, const char *name, const char *types);
/* the same with the type implied by the size: 8 'd', 4 'f', 1 'B' */
int get_buffer(PyObject *obj, buffer *b, Py_ssize_t itemsize, Py_ssize_t min_items, Py_ssize_t row,
               int writable, const char *name);
void release(buffer *b);
static inline Py_ssize_t n_items(const buffer *b) { return b->view.len / b->view.itemsize; }
static inline vec3 row3(const double *r) { return v3(r[0], r[1], r[2]); }
static inline void put3(double *r, vec3 c) { r[0] = c.x, r[1] = c.y, r[2] = c.z; }

/* the compiled scene in a capsule (NULL with TypeError otherwise) */
tr_scene *scene_from(PyObject *cap);
/* one packed row (records.h) into its C struct, indices checked; -1 with the exception set */
int texture_from_row(const double *r, tr_texture *t, int32_t n_images, Py_ssize_t i);
int material_from_row(const double *r, tr_material *m, int32_t n_textures, Py_ssize_t i);
int read_camera(PyObject *obj, tr_camera *cam);
int read_filter(PyObject *spec, tr_pixel_filter *f);
/* an SDF program borrowed from the arrays (views held in bo, bp: release both after) */
int probe_sdf(PyObject *ops, PyObject *params, PyObject *set, tr_sdf *f, buffer *bo, buffer *bp);

/* the scene's height fields from the Python sequence of (grid, settings row) */
int fill_heightfields(tr_scene *s, PyObject *hfs);
/* a Python list of n doubles (NULL with the error set) */
PyObject *float_list(const double *v, Py_ssize_t n);

/* probes.c's functions, added to the module at import */
extern PyMethodDef tr_probe_methods[];

#endif
