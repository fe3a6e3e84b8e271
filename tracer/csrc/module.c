/* module.c: the binding between Python and the C core, its API half: compiled scenes, renders,
 * films, ray queries, statistics (probes.c has the test probes; binding.h what both share).
 *
 * Built against CPython's stable ABI (Py_LIMITED_API = 3.11), so one compiled
 * module serves Python 3.11, 3.12, 3.13 and later: Blender 5.0's 3.11 and
 * Blender 5.1's 3.13 alike.  Arrays arrive through the buffer protocol (no
 * copies on the way in for outputs); the GIL is released around BVH builds,
 * renders and ray queries.  C status codes become Python exceptions here and
 * nowhere else.
 *
 * The packed rows' layouts (float64 rows; tracer/scene/pack.py writes them) are defined once,
 * in records.h, and exported to Python as RECORDS; the enums' names as ENUMS.
 */
#include "binding.h"

static const char *CAPSULE = "tracer._core.Scene";

/* Take a C-contiguous buffer of `itemsize`-byte items holding at least
 * `min_items` items (a multiple of `row` when row > 0).  The item type is
 * checked too: 'f' float32, 'd' float64, 'i'/'I' (u)int32, 'B' uint8, so a
 * float array passed where indices are expected is rejected before C reads it. */
int get_buffer_fmt(PyObject *obj, buffer *b, Py_ssize_t itemsize, Py_ssize_t min_items,
                          Py_ssize_t row, int writable, const char *name, const char *types) {
    b->held = 0;
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, &b->view, flags) != 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError, "%s: expected a contiguous%s array", name,
                     writable ? " writable" : "");
        return -1;
    }
    b->held = 1;
    const char *f = b->view.format ? b->view.format : "B";
    while (*f == '@' || *f == '=' || *f == '<' || *f == '!') ++f;
    int type_ok = f[0] != 0 && f[1] == 0 && strchr(types, f[0]) != NULL;
    if (!type_ok || b->view.itemsize != itemsize || b->view.len % itemsize != 0) {
        PyErr_Format(PyExc_TypeError, "%s: expected items of type '%s' (%zd bytes), got '%s' (%zd bytes)",
                     name, types, itemsize, b->view.format ? b->view.format : "?", b->view.itemsize);
        PyBuffer_Release(&b->view);
        b->held = 0;
        return -1;
    }
    Py_ssize_t n = b->view.len / itemsize;
    if (n < min_items || (row > 0 && n % row != 0)) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd items%s, got %zd", name, min_items,
                     row > 0 ? " (whole rows)" : "", n);
        PyBuffer_Release(&b->view);
        b->held = 0;
        return -1;
    }
    return 0;
}

/* atomically adds v to *p and returns the value before (the tile queue) */
static int32_t tr_atomic_add(int32_t *p, int32_t v) {
#if defined(_MSC_VER)
    return _InterlockedExchangeAdd((volatile long *)p, v);
#else
    return __atomic_fetch_add(p, v, __ATOMIC_RELAXED);
#endif
}

int get_buffer(PyObject *obj, buffer *b, Py_ssize_t itemsize, Py_ssize_t min_items,
                      Py_ssize_t row, int writable, const char *name) {
    const char *types = itemsize == 8 ? "d" : (itemsize == 1 ? "B?" : "f");
    return get_buffer_fmt(obj, b, itemsize, min_items, row, writable, name, types);
}

void release(buffer *b) {
    if (b->held) PyBuffer_Release(&b->view);
    b->held = 0;
}

static void scene_capsule_free(PyObject *cap) {
    tr_scene *s = PyCapsule_GetPointer(cap, CAPSULE);
    if (s) {
        PyObject *base = (PyObject *)s->base; /* the capsule whose geometry it shares (a reference held) */
        tr_scene_free(s);
        free(s);
        Py_XDECREF(base);
    }
}

tr_scene *scene_from(PyObject *cap) {
    tr_scene *s = PyCapsule_GetPointer(cap, CAPSULE);
    if (!s) PyErr_SetString(PyExc_TypeError, "expected a compiled scene (tracer._core.scene)");
    return s;
}

/* calloc room for the items of seq, at least one so that an empty scene still has
 * an array; returns their number, or -1 with the exception set. */
static Py_ssize_t alloc_items(PyObject *seq, size_t item_size, void **items) {
    Py_ssize_t n = PySequence_Size(seq);
    if (n < 0) return -1;
    *items = calloc((size_t)(n > 0 ? n : 1), item_size);
    if (!*items) {
        PyErr_NoMemory();
        return -1;
    }
    return n;
}

static int check_index(double v, int32_t n, const char *what, Py_ssize_t row) {
    if (!(v >= 0 && v < n) || v != floor(v)) {
        PyErr_Format(PyExc_ValueError, "%s of row %zd is out of range", what, row);
        return -1;
    }
    return 0;
}

/* a mesh's attribute slots: a sequence of (n_faces, 3, 3) float32 arrays (corner RGB) or None */
static int fill_attributes(tr_mesh *m, PyObject *attrs, Py_ssize_t nf, Py_ssize_t mesh) {
    Py_ssize_t n = PySequence_Size(attrs);
    if (n < 0) return -1;
    m->attrs = calloc((size_t)(n > 0 ? n : 1), sizeof(float *));
    if (!m->attrs) {
        PyErr_NoMemory();
        return -1;
    }
    m->n_attrs = (int32_t)n;
    for (Py_ssize_t k = 0; k < n; ++k) {
        PyObject *a = PySequence_GetItem(attrs, k);
        if (!a) return -1;
        if (a != Py_None) {
            buffer b = {0};
            if (get_buffer(a, &b, 4, 9 * nf, 9, 0, "mesh attribute")) {
                Py_DECREF(a);
                return -1;
            }
            if (n_items(&b) != 9 * nf) {
                PyErr_Format(PyExc_ValueError, "mesh %zd: attribute %zd has %zd values, not 9 per face", mesh, k,
                             n_items(&b));
                release(&b);
                Py_DECREF(a);
                return -1;
            }
            m->attrs[k] = malloc(sizeof(float) * 9 * (size_t)(nf > 0 ? nf : 1));
            if (!m->attrs[k]) {
                release(&b);
                Py_DECREF(a);
                PyErr_NoMemory();
                return -1;
            }
            memcpy(m->attrs[k], b.view.buf, sizeof(float) * 9 * (size_t)nf);
            release(&b);
        }
        Py_DECREF(a);
    }
    return 0;
}

static int fill_meshes(tr_scene *s, PyObject *meshes) {
    void *items;
    Py_ssize_t n = alloc_items(meshes, sizeof(tr_mesh), &items);
    if (n < 0) return -1;
    s->meshes = items;
    s->n_meshes = (int32_t)n;
    for (Py_ssize_t i = 0; i < n; ++i) {
        PyObject *t = PySequence_GetItem(meshes, i);
        if (!t) return -1;
        PyObject *pos = NULL, *faces = NULL, *nrm = NULL, *uv = NULL, *attrs = NULL, *tan = Py_None;
        if (!PyArg_ParseTuple(t, "OOOO|OO", &pos, &faces, &nrm, &uv, &attrs, &tan)) {
            Py_DECREF(t);
            return -1;
        }
        buffer bp = {0}, bf = {0}, bn = {0}, bu = {0}, bt = {0};
        int err = get_buffer(pos, &bp, 4, 0, 3, 0, "mesh positions");
        if (!err) err = get_buffer_fmt(faces, &bf, 4, 0, 3, 0, "mesh faces", "Ii");
        Py_ssize_t nv = err ? 0 : n_items(&bp) / 3, nf = err ? 0 : n_items(&bf) / 3;
        if (!err && nrm != Py_None) err = get_buffer(nrm, &bn, 4, 3 * nv, 3, 0, "mesh normals");
        if (!err && uv != Py_None) err = get_buffer(uv, &bu, 4, 2 * nv, 2, 0, "mesh uvs");
        if (!err && tan != Py_None) err = get_buffer(tan, &bt, 4, 4 * nv, 4, 0, "mesh tangents");
        if (!err) {
            const uint32_t *f = bf.view.buf;
            for (Py_ssize_t k = 0; k < 3 * nf; ++k)
                if (f[k] >= (uint64_t)nv) {
                    PyErr_Format(PyExc_ValueError, "mesh %zd: face %zd refers to vertex %u of %zd",
                                 i, k / 3, f[k], nv);
                    err = -1;
                    break;
                }
        }
        if (!err) {
            tr_mesh *m = &s->meshes[i];
            size_t floats = 3 * (size_t)nv + (bn.held ? 3 * (size_t)nv : 0) +
                            (bu.held ? 2 * (size_t)nv : 0) + (bt.held ? 4 * (size_t)nv : 0);
            m->owned = tr_alloc_large(sizeof(float) * floats); /* alloc.h: a large mesh on huge pages */
            m->faces = tr_alloc_large(sizeof(uint32_t) * 3 * (size_t)nf);
            if (!m->owned || !m->faces) {
                PyErr_NoMemory();
                err = -1;
            } else {
                float *w = m->owned;
                memcpy(w, bp.view.buf, sizeof(float) * 3 * (size_t)nv);
                m->positions = w;
                w += 3 * nv;
                if (bn.held) {
                    memcpy(w, bn.view.buf, sizeof(float) * 3 * (size_t)nv);
                    m->normals = w;
                    w += 3 * nv;
                }
                if (bu.held) {
                    memcpy(w, bu.view.buf, sizeof(float) * 2 * (size_t)nv);
                    m->uvs = w;
                    w += 2 * nv;
                }
                if (bt.held) {
                    memcpy(w, bt.view.buf, sizeof(float) * 4 * (size_t)nv);
                    m->tangents = w;
                }
                memcpy(m->faces, bf.view.buf, sizeof(uint32_t) * 3 * (size_t)nf);
                m->n_vertices = nv;
                m->n_faces = nf;
            }
        }
        if (!err && attrs && attrs != Py_None) err = fill_attributes(&s->meshes[i], attrs, nf, i);
        release(&bp);
        release(&bf);
        release(&bn);
        release(&bu);
        release(&bt);
        Py_DECREF(t);
        if (err) return -1;
    }
    return 0;
}

static int fill_images(tr_scene *s, PyObject *images) {
    void *items;
    Py_ssize_t n = alloc_items(images, sizeof(tr_image), &items);
    if (n < 0) return -1;
    s->images = items;
    size_t total = 0;
    for (int pass = 0; pass < 2; ++pass) {
        size_t at = 0;
        for (Py_ssize_t i = 0; i < n; ++i) {
            PyObject *t = PySequence_GetItem(images, i);
            if (!t) return -1;
            PyObject *px = NULL;
            int w = 0, h = 0;
            if (!PyArg_ParseTuple(t, "Oii", &px, &w, &h)) {
                Py_DECREF(t);
                return -1;
            }
            buffer b = {0};
            if (w <= 0 || h <= 0) {
                PyErr_Format(PyExc_ValueError, "image %zd: bad size %dx%d", i, w, h);
                Py_DECREF(t);
                return -1;
            }
            if (get_buffer(px, &b, 4, 3 * (Py_ssize_t)w * h, 0, 0, "image pixels")) {
                Py_DECREF(t);
                return -1;
            }
            size_t cnt = 3 * (size_t)w * (size_t)h;
            if (pass == 1) {
                memcpy(s->image_store + at, b.view.buf, sizeof(float) * cnt);
                s->images[i].pixels = s->image_store + at;
                s->images[i].width = w;
                s->images[i].height = h;
            }
            at += cnt;
            release(&b);
            Py_DECREF(t);
        }
        if (pass == 0) {
            total = at;
            s->image_store = malloc(sizeof(float) * (total > 0 ? total : 1));
            if (!s->image_store) {
                PyErr_NoMemory();
                return -1;
            }
        }
    }
    s->n_images = (int32_t)n;
    return 0;
}

/* one texture row (pack.py) into t; n_images bounds its image index */
int texture_from_row(const double *r, tr_texture *t, int32_t n_images, Py_ssize_t i) {
    int err = 0;
    t->type = (int32_t)r[TR_COL(TEXTURE, type)];
    t->color0 = row3(r + TR_COL(TEXTURE, color0));
    t->color1 = row3(r + TR_COL(TEXTURE, color1));
    t->scale_u = r[TR_COL(TEXTURE, scale)];
    t->scale_v = r[TR_COL(TEXTURE, scale) + 1];
    t->skew_u = r[TR_COL(TEXTURE, skew)];
    t->skew_v = r[TR_COL(TEXTURE, skew) + 1];
    t->offset_u = r[TR_COL(TEXTURE, offset)];
    t->offset_v = r[TR_COL(TEXTURE, offset) + 1];
    t->image = (int32_t)r[TR_COL(TEXTURE, image)];
    t->wrap = (int32_t)r[TR_COL(TEXTURE, wrap)];
    t->filter = (int32_t)r[TR_COL(TEXTURE, filter)];
    t->first = (int32_t)r[TR_COL(TEXTURE, program)];
    t->count = (int32_t)r[TR_COL(TEXTURE, program) + 1];
    if (t->type == TR_TEX_IMAGE) err = check_index(r[TR_COL(TEXTURE, image)], n_images, "texture image", i);
    if (!err && (t->type < TR_TEX_CONSTANT || t->type > TR_TEX_NODES)) {
        PyErr_Format(PyExc_ValueError, "textures[%d]: unknown type", (int)i);
        err = -1;
    }
    if (!err && (t->wrap < TR_WRAP_REPEAT || t->wrap > TR_WRAP_CLAMP || t->filter < TR_FILTER_BILINEAR ||
                 t->filter > TR_FILTER_NEAREST)) {
        PyErr_Format(PyExc_ValueError, "textures[%d]: bad wrap or filter mode", (int)i);
        err = -1;
    }
    return err;
}

/* one material row (pack.py) into m, its texture indices checked against n_textures (a
 * blend's materials are checked by the caller, which has the table) */
int material_from_row(const double *r, tr_material *m, int32_t n_textures, Py_ssize_t i) {
    int err = 0;
    m->type = (int32_t)r[TR_COL(MATERIAL, type)];
    err = check_index(r[TR_COL(MATERIAL, color_texture)], n_textures, "material texture", i);
    m->color_texture = (int32_t)r[TR_COL(MATERIAL, color_texture)];
    m->ambient = r[TR_COL(MATERIAL, ambient)];
    m->diffuse = r[TR_COL(MATERIAL, diffuse)];
    m->specular = row3(r + TR_COL(MATERIAL, specular));
    m->shininess = r[TR_COL(MATERIAL, shininess)];
    m->reflectivity = row3(r + TR_COL(MATERIAL, reflectivity));
    m->transmissivity = row3(r + TR_COL(MATERIAL, transmissivity));
    m->ior = r[TR_COL(MATERIAL, ior)];
    m->fresnel = (int32_t)r[TR_COL(MATERIAL, fresnel)];
    m->emission = row3(r + TR_COL(MATERIAL, emission));
    m->eta = row3(r + TR_COL(MATERIAL, eta));
    m->k = row3(r + TR_COL(MATERIAL, k));
    m->alpha = r[TR_COL(MATERIAL, alpha)];
    m->two_sided = r[TR_COL(MATERIAL, two_sided)] != 0.0;
    m->distribution = (int32_t)r[TR_COL(MATERIAL, distribution)];
    m->nonlinear = r[TR_COL(MATERIAL, nonlinear)] != 0.0;
    m->spec_weight = r[TR_COL(MATERIAL, spec_weight)];
    m->opacity_texture = (int32_t)r[TR_COL(MATERIAL, opacity_texture)] - 1;
    m->normal_texture = (int32_t)r[TR_COL(MATERIAL, normal_texture)] - 1;
    m->bump_texture = (int32_t)r[TR_COL(MATERIAL, bump_texture)] - 1;
    m->bump_scale = r[TR_COL(MATERIAL, bump_scale)];
    m->alpha_v = r[TR_COL(MATERIAL, alpha_v)];
    m->alpha_texture = (int32_t)r[TR_COL(MATERIAL, alpha_texture)] - 1;
    m->alpha_v_texture = (int32_t)r[TR_COL(MATERIAL, alpha_v_texture)] - 1;
    if (!err && m->alpha_texture >= 0) err = check_index(r[TR_COL(MATERIAL, alpha_texture)] - 1, n_textures, "material alpha texture", i);
    if (!err && m->alpha_v_texture >= 0) err = check_index(r[TR_COL(MATERIAL, alpha_v_texture)] - 1, n_textures, "material alpha_v texture", i);
    if (!err && m->bump_texture >= 0) err = check_index(r[TR_COL(MATERIAL, bump_texture)] - 1, n_textures, "material bump map", i);
    if (!err && m->normal_texture >= 0) err = check_index(r[TR_COL(MATERIAL, normal_texture)] - 1, n_textures, "material normal map", i);
    if (!err && m->opacity_texture >= 0) err = check_index(r[TR_COL(MATERIAL, opacity_texture)] - 1, n_textures, "material opacity texture", i);
    if (!err && (m->type == TR_MAT_PRINCIPLED || m->type == TR_MAT_PRINCIPLED_THIN || m->type == TR_MAT_BLENDER_PRINCIPLED))
        for (int k = 0; !err && k < TR_PR_COUNT; ++k) {
            err = check_index(r[TR_COL(MATERIAL, principled) + k], n_textures, "principled weight texture", i);
            m->principled[k] = (int32_t)r[TR_COL(MATERIAL, principled) + k];
        }
    return err;
}

/* The K_SDF settings row into an SDF's marching parameters. */
static void read_sdf_settings(const double *r, tr_sdf *f) {
    f->method = (int32_t)r[TR_COL(SDF, method)];
    f->epsilon_abs = r[TR_COL(SDF, epsilon_abs)];
    f->epsilon_rel = r[TR_COL(SDF, epsilon_rel)];
    f->step = r[TR_COL(SDF, step)];
    f->interpolate = r[TR_COL(SDF, interpolate)] != 0.0;
    f->max_distance = r[TR_COL(SDF, max_distance)];
    f->max_steps = (int32_t)r[TR_COL(SDF, max_steps)];
    f->omega = r[TR_COL(SDF, omega)];
    f->normal_method = (int32_t)r[TR_COL(SDF, normal_method)];
    f->normal_eps_abs = r[TR_COL(SDF, normal_eps_abs)];
    f->normal_eps_rel = r[TR_COL(SDF, normal_eps_rel)];
    f->bounded = r[TR_COL(SDF, bounded)] != 0.0;
    for (int k = 0; k < 6; ++k) f->bounds[k] = (float)r[TR_COL(SDF, bounds) + k];
}

static int fill_sdfs(tr_scene *s, PyObject *sdfs) {
    void *items;
    Py_ssize_t n = alloc_items(sdfs, sizeof(tr_sdf), &items);
    if (n < 0) return -1;
    s->sdfs = items;
    s->n_sdfs = (int32_t)n;
    for (Py_ssize_t i = 0; i < n; ++i) {
        PyObject *t = PySequence_GetItem(sdfs, i);
        if (!t) return -1;
        PyObject *ops, *params, *set;
        if (!PyArg_ParseTuple(t, "OOO", &ops, &params, &set)) {
            Py_DECREF(t);
            return -1;
        }
        buffer bo = {0}, bp = {0}, bs = {0};
        int err = get_buffer_fmt(ops, &bo, 4, 2, 2, 0, "sdf ops", "i");
        if (!err) {
            err = get_buffer(params, &bp, 8, 0, 0, 0, "sdf params");
            if (err) release(&bo);
        }
        if (!err) {
            err = get_buffer(set, &bs, 8, K_SDF, 0, 0, "sdf settings");
            if (err) {
                release(&bo);
                release(&bp);
            }
        }
        Py_DECREF(t);
        if (err) return -1;
        tr_sdf *f = &s->sdfs[i];
        f->n_ops = (int32_t)(n_items(&bo) / 2);
        f->n_params = (int32_t)n_items(&bp);
        f->ops = malloc(sizeof(int32_t) * 2 * (size_t)f->n_ops);
        f->params = malloc(sizeof(double) * (size_t)(f->n_params > 0 ? f->n_params : 1));
        if (!f->ops || !f->params) {
            release(&bo);
            release(&bp);
            release(&bs);
            PyErr_NoMemory();
            return -1;
        }
        memcpy(f->ops, bo.view.buf, sizeof(int32_t) * 2 * (size_t)f->n_ops);
        memcpy(f->params, bp.view.buf, sizeof(double) * (size_t)f->n_params);
        read_sdf_settings(bs.view.buf, f);
        release(&bo);
        release(&bp);
        release(&bs);
        if (tr_sdf_check(f) != 0 || !(f->max_steps > 0) || !(f->max_distance > 0.0)) {
            PyErr_Format(PyExc_ValueError, "sdf %zd: malformed program or settings", i);
            return -1;
        }
    }
    return 0;
}

int fill_heightfields(tr_scene *s, PyObject *hfs) {
    void *items;
    Py_ssize_t n = alloc_items(hfs, sizeof(tr_heightfield), &items);
    if (n < 0) return -1;
    s->heightfields = items;
    s->n_heightfields = (int32_t)n;
    for (Py_ssize_t i = 0; i < n; ++i) {
        PyObject *t = PySequence_GetItem(hfs, i);
        if (!t) return -1;
        PyObject *grid, *set;
        if (!PyArg_ParseTuple(t, "OO", &grid, &set)) {
            Py_DECREF(t);
            return -1;
        }
        buffer bs = {0}, bg = {0};
        if (get_buffer(set, &bs, 8, K_HEIGHTFIELD, 0, 0, "heightfield settings")) {
            Py_DECREF(t);
            return -1;
        }
        const double *r = bs.view.buf;
        tr_heightfield *h = &s->heightfields[i];
        h->source = (int32_t)r[TR_COL(HEIGHTFIELD, source)];
        h->nx = (int32_t)r[TR_COL(HEIGHTFIELD, nx)];
        h->ny = (int32_t)r[TR_COL(HEIGHTFIELD, ny)];
        h->size_x = r[TR_COL(HEIGHTFIELD, size_x)];
        h->size_y = r[TR_COL(HEIGHTFIELD, size_y)];
        h->height = r[TR_COL(HEIGHTFIELD, height)];
        h->offset = r[TR_COL(HEIGHTFIELD, offset)];
        h->frequency = r[TR_COL(HEIGHTFIELD, frequency)];
        h->gain = r[TR_COL(HEIGHTFIELD, gain)];
        h->lacunarity = r[TR_COL(HEIGHTFIELD, lacunarity)];
        h->octaves = (int32_t)r[TR_COL(HEIGHTFIELD, octaves)];
        h->seed = (uint32_t)r[TR_COL(HEIGHTFIELD, seed)];
        h->zmin = r[TR_COL(HEIGHTFIELD, zmin)];
        h->zmax = r[TR_COL(HEIGHTFIELD, zmax)];
        h->lipschitz = r[TR_COL(HEIGHTFIELD, lipschitz)];
        h->method = (int32_t)r[TR_COL(HEIGHTFIELD, method)];
        h->delt = r[TR_COL(HEIGHTFIELD, delt)];
        h->mint = r[TR_COL(HEIGHTFIELD, mint)];
        h->maxt = r[TR_COL(HEIGHTFIELD, maxt)];
        h->adaptive = r[TR_COL(HEIGHTFIELD, adaptive)];
        h->interpolate = r[TR_COL(HEIGHTFIELD, interpolate)] != 0.0;
        h->epsilon_abs = r[TR_COL(HEIGHTFIELD, epsilon_abs)];
        h->epsilon_rel = r[TR_COL(HEIGHTFIELD, epsilon_rel)];
        h->max_steps = (int32_t)r[TR_COL(HEIGHTFIELD, max_steps)];
        h->normal_eps = r[TR_COL(HEIGHTFIELD, normal_eps)];
        h->normal_eps_rel = r[TR_COL(HEIGHTFIELD, normal_eps_rel)];
        h->skip_empty = r[TR_COL(HEIGHTFIELD, skip_empty)] != 0.0;
        h->over_relaxation = r[TR_COL(HEIGHTFIELD, over_relaxation)];
        release(&bs);
        int err = 0;
        if (h->source == TR_HF_GRID) {
            if (h->nx < 2 || h->ny < 2 || grid == Py_None) {
                PyErr_Format(PyExc_ValueError, "heightfield %zd: a grid needs at least 2x2 samples", i);
                err = -1;
            } else if (!(err = get_buffer(grid, &bg, 4, (Py_ssize_t)h->nx * h->ny, 0, 0, "heightfield grid"))) {
                h->owned = malloc(sizeof(float) * (size_t)h->nx * (size_t)h->ny);
                if (!h->owned) {
                    PyErr_NoMemory();
                    err = -1;
                } else {
                    memcpy(h->owned, bg.view.buf, sizeof(float) * (size_t)h->nx * (size_t)h->ny);
                    h->grid = h->owned;
                }
                release(&bg);
            }
        }
        Py_DECREF(t);
        if (err) return -1;
        if (!(h->size_x > 0 && h->size_y > 0) || !(h->max_steps > 0) || !(h->zmax >= h->zmin) ||
            h->source < 0 || h->source > TR_HF_SINES) {
            PyErr_Format(PyExc_ValueError, "heightfield %zd: bad settings", i);
            return -1;
        }
        if (tr_heightfield_commit(h) != TR_OK) {
            PyErr_NoMemory();
            return -1;
        }
    }
    return 0;
}

/* The shader node programs' rows (records.h's NODE) into s->nodes; -1 with the error set. */
static int fill_nodes(tr_scene *s, PyObject *nodes) {
    buffer bn = {0};
    if (get_buffer(nodes, &bn, 8, 0, K_NODE, 0, "nodes")) return -1;
    int64_t n = n_items(&bn) / K_NODE;
    if (n > INT32_MAX / 2) {
        release(&bn);
        PyErr_SetString(PyExc_ValueError, "nodes: too many rows");
        return -1;
    }
    s->n_nodes = (int32_t)n;
    s->nodes = calloc((size_t)n + 1, sizeof(tr_node));
    if (!s->nodes) {
        release(&bn);
        PyErr_NoMemory();
        return -1;
    }
    int err = 0;
    for (int64_t i = 0; !err && i < n; ++i) {
        const double *r = (const double *)bn.view.buf + (size_t)i * K_NODE;
        tr_node *d = &s->nodes[i];
        double vals[8] = {r[TR_COL(NODE, op)], r[TR_COL(NODE, sub)], r[TR_COL(NODE, texture)]};
        for (int j = 0; j < 5; ++j) vals[3 + j] = r[TR_COL(NODE, inputs) + j];
        for (int j = 0; j < 8; ++j)
            if (!(fabs(vals[j]) < 1e9) || vals[j] != floor(vals[j])) {
                PyErr_Format(PyExc_ValueError, "nodes[%lld]: an op, variant, texture or input is not an integer",
                             (long long)i);
                err = -1;
                break;
            }
        if (err) break;
        d->op = (int32_t)vals[0];
        d->sub = (int32_t)vals[1];
        d->texture = (int32_t)vals[2];
        for (int j = 0; j < 5; ++j) d->in[j] = (int32_t)vals[3 + j];
        for (int j = 0; j < 16; ++j) d->p[j] = r[TR_COL(NODE, params) + j];
    }
    release(&bn);
    return err;
}

/* The scene's textures and materials from their packed rows (s->n_textures, s->n_materials and
 * s->n_images set, the arrays allocated; s->nodes filled); -1 with the error set. */
static int fill_materials(tr_scene *s, const buffer *bm, const buffer *bt) {
    int err = 0;
    for (int32_t i = 0; !err && i < s->n_textures; ++i)
        err = texture_from_row((const double *)bt->view.buf + (size_t)i * K_TEXTURE, &s->textures[i], s->n_images, i);
    for (int32_t i = 0; !err && i < s->n_textures; ++i) {
        const tr_texture *t = &s->textures[i];
        if (t->type != TR_TEX_NODES) continue;
        if (!(t->first >= 0 && t->count > 0 && t->first <= s->n_nodes - t->count)) {
            PyErr_Format(PyExc_ValueError, "textures[%d]: its node program is outside the nodes", (int)i);
            err = -1;
        } else {
            int32_t bad = tr_nodes_check(s->nodes, t->first, t->count, s->textures, s->n_textures);
            if (bad) {
                PyErr_Format(PyExc_ValueError, "textures[%d]: node program row %d is malformed", (int)i, (int)bad - 1);
                err = -1;
            }
        }
    }
    for (int32_t i = 0; !err && i < s->n_materials; ++i) {
        const double *r = (const double *)bm->view.buf + (size_t)i * K_MATERIAL;
        tr_material *m = &s->materials[i];
        err = material_from_row(r, m, s->n_textures, i);
        if (!err && m->type == TR_MAT_BLEND) {
            err = check_index(r[TR_COL(MATERIAL, blend_a)], s->n_materials, "blend material", i);
            if (!err) err = check_index(r[TR_COL(MATERIAL, blend_b)], s->n_materials, "blend material", i);
            if (!err) err = check_index(r[TR_COL(MATERIAL, blend_weight)], s->n_textures, "blend weight texture", i);
            if (!err) {
                m->blend_a = (int32_t)r[TR_COL(MATERIAL, blend_a)];
                m->blend_b = (int32_t)r[TR_COL(MATERIAL, blend_b)];
                m->blend_weight = (int32_t)r[TR_COL(MATERIAL, blend_weight)];
                const double *ra = (const double *)bm->view.buf + (size_t)m->blend_a * K_MATERIAL;
                const double *rb = (const double *)bm->view.buf + (size_t)m->blend_b * K_MATERIAL;
                double ta = ra[TR_COL(MATERIAL, type)], tb = rb[TR_COL(MATERIAL, type)];
                if (ta == TR_MAT_BLEND || tb == TR_MAT_BLEND || ta < TR_MAT_DIFFUSE || tb < TR_MAT_DIFFUSE) {
                    PyErr_Format(PyExc_ValueError, "material %d: a blend mixes two physically based, unblended materials", i);
                    err = -1;
                }
            }
        }
        if (!err && (m->type < TR_MAT_PHONG || m->type >= TR_MAT_COUNT)) {
            PyErr_Format(PyExc_ValueError, "material %d: unknown type %d", i, m->type);
            err = -1;
        }
        if (!err && (m->type == TR_MAT_ROUGH_CONDUCTOR || m->type == TR_MAT_ROUGH_DIELECTRIC ||
                     m->type == TR_MAT_ROUGH_PLASTIC) && !(m->alpha > 0.0)) {
            PyErr_Format(PyExc_ValueError, "material %d: roughness must be > 0", i);
            err = -1;
        }
        if (!err && (m->distribution < 0 || m->distribution > 1)) {
            PyErr_Format(PyExc_ValueError, "material %d: unknown microfacet distribution", i);
            err = -1;
        }
    }
    return err;
}

/* scene_materials(base, materials, textures) -> a compiled scene with these materials and
 * textures over base's geometry, lights, images and world (shared, not copied: the scene that
 * owns them stays alive as long as the new scene), for an edit that changed materials alone (tracer.render's
 * compile_materials checks that; the viewport's restart after a material edit skips the BVHs). */
static PyObject *py_scene_materials(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *base_cap, *materials, *textures, *nodes;
    if (!PyArg_ParseTuple(args, "OOOO", &base_cap, &materials, &textures, &nodes)) return NULL;
    tr_scene *old = scene_from(base_cap);
    if (!old) return NULL;
    buffer bm = {0}, bt = {0};
    int err = get_buffer(materials, &bm, 8, K_MATERIAL, K_MATERIAL, 0, "materials");
    if (!err) err = get_buffer(textures, &bt, 8, 0, K_TEXTURE, 0, "textures");
    if (!err && (int32_t)(n_items(&bm) / K_MATERIAL) != old->n_materials) {
        PyErr_Format(PyExc_ValueError, "scene_materials: %d materials, the base scene has %d",
                     (int)(n_items(&bm) / K_MATERIAL), (int)old->n_materials);
        err = -1;
    }
    tr_scene *s = err ? NULL : malloc(sizeof *s);
    if (!err && !s) {
        PyErr_NoMemory();
        err = -1;
    }
    /* the scene that owns the shared arrays: base itself, or the one base shares them with (so a
     * chain of edits holds the owner and its latest scene alone, not every scene in between) */
    PyObject *owner = old->base ? (PyObject *)old->base : base_cap;
    if (!err) {
        *s = *old;               /* every array the owner's, until replaced below */
        s->base = owner;
        s->n_textures = (int32_t)(n_items(&bt) / K_TEXTURE);
        s->materials = calloc((size_t)s->n_materials + 1, sizeof(tr_material));
        s->textures = calloc((size_t)s->n_textures + 1, sizeof(tr_texture));
        s->objects = malloc(sizeof(tr_object) * ((size_t)s->n_objects + 1));
        s->nodes = NULL;
        s->n_nodes = 0;
        if (!s->materials || !s->textures || !s->objects) {
            PyErr_NoMemory();
            err = -1;
        } else {
            memcpy(s->objects, old->objects, sizeof(tr_object) * (size_t)s->n_objects);
        }
    }
    if (!err) err = fill_nodes(s, nodes);     /* the textures' programs: the new scene's own */
    if (!err) err = fill_materials(s, &bm, &bt);
    for (int32_t i = 0; !err && i < s->n_objects; ++i) /* the base's objects name its textures */
        if (s->objects[i].emit_texture >= s->n_textures) {
            PyErr_Format(PyExc_ValueError, "scene_materials: objects[%d]'s emitter texture is past the textures", (int)i);
            err = -1;
        }
    release(&bm);
    release(&bt);
    if (!err) {
        tr_status st;
        Py_BEGIN_ALLOW_THREADS /* (a rough plastic's coat tables take a while: Blender's UI keeps running) */
        st = tr_scene_commit_materials(s);
        Py_END_ALLOW_THREADS
        if (st != TR_OK) {
            PyErr_NoMemory();
            err = -1;
        }
    }
    if (err) {
        if (s) {
            s->base = NULL;                 /* (not yet referenced) */
            free(s->objects);
            for (int32_t i = 0; s->materials && i < s->n_materials; ++i) tr_material_free(&s->materials[i]);
            free(s->materials);
            free(s->textures);
            free(s->nodes);
            free(s);
        }
        return NULL;
    }
    Py_INCREF(owner);
    PyObject *cap = PyCapsule_New(s, CAPSULE, scene_capsule_free);
    if (!cap) {
        tr_scene_free(s);
        free(s);
        Py_DECREF(owner);
    }
    return cap;
}

static PyObject *py_scene(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *objects, *meshes, *materials, *textures, *images, *lights, *background, *ambient;
    PyObject *sdfs, *heightfields, *nodes;
    int flatten = 1, direct_limit = TR_DIRECT_OBJECTS, skip_uv = 1, skip_unread = 1, estimator_off = 0;
    if (!PyArg_ParseTuple(args, "OOOOOOOOOOO|iippi", &objects, &meshes, &materials, &textures, &images, &lights,
                          &background, &ambient, &sdfs, &heightfields, &nodes, &flatten, &direct_limit, &skip_uv,
                          &skip_unread, &estimator_off))
        return NULL;
    if (flatten < 0 || flatten > 2) {
        PyErr_SetString(PyExc_ValueError, "flatten must be 0, 1 or 2");
        return NULL;
    }
    if (direct_limit < 0) {
        PyErr_SetString(PyExc_ValueError, "direct_limit must be >= 0");
        return NULL;
    }
    tr_scene *s = calloc(1, sizeof(tr_scene));
    if (!s) return PyErr_NoMemory();
    s->flatten = flatten;
    s->direct_limit = direct_limit;
    s->skip_uv = skip_uv;
    s->skip_unread = skip_unread;
    s->estimator_off = estimator_off;
    buffer bo = {0}, bm = {0}, bt = {0}, bl = {0}, bb = {0}, ba = {0};
    int err = get_buffer(objects, &bo, 8, 0, K_OBJECT, 0, "objects");
    if (!err) err = get_buffer(materials, &bm, 8, K_MATERIAL, K_MATERIAL, 0, "materials");
    if (!err) err = get_buffer(textures, &bt, 8, 0, K_TEXTURE, 0, "textures");
    if (!err) err = get_buffer(lights, &bl, 8, 0, K_LIGHT, 0, "lights");
    if (!err) err = get_buffer(background, &bb, 8, K_BACKGROUND, 0, 0, "background");
    if (!err) err = get_buffer(ambient, &ba, 8, 3, 0, 0, "ambient");
    if (!err) err = fill_meshes(s, meshes);
    if (!err) err = fill_images(s, images);
    if (!err) err = fill_sdfs(s, sdfs);
    if (!err) err = fill_heightfields(s, heightfields);
    if (!err) err = fill_nodes(s, nodes);
    if (!err) {
        s->n_materials = (int32_t)(n_items(&bm) / K_MATERIAL);
        s->n_textures = (int32_t)(n_items(&bt) / K_TEXTURE);
        s->n_objects = (int32_t)(n_items(&bo) / K_OBJECT);
        s->n_lights = (int32_t)(n_items(&bl) / K_LIGHT);
        s->materials = calloc((size_t)s->n_materials + 1, sizeof(tr_material));
        s->textures = calloc((size_t)s->n_textures + 1, sizeof(tr_texture));
        s->objects = calloc((size_t)s->n_objects + 1, sizeof(tr_object));
        s->lights = calloc((size_t)s->n_lights + 1, sizeof(tr_light));
        if (!s->materials || !s->textures || !s->objects || !s->lights) {
            PyErr_NoMemory();
            err = -1;
        }
    }
    if (!err) err = fill_materials(s, &bm, &bt);
    for (int32_t i = 0; !err && i < s->n_objects; ++i) {
        const double *r = (const double *)bo.view.buf + (size_t)i * K_OBJECT;
        tr_object *o = &s->objects[i];
        o->type = (int32_t)r[TR_COL(OBJECT, type)];
        if (!tr_shape_kind_of(o)) { /* the kind table is the one list of the shapes there are */
            PyErr_Format(PyExc_ValueError, "objects[%d]: unknown shape type %d", (int)i, (int)o->type);
            err = -1;
            break;
        }
        err = check_index(r[TR_COL(OBJECT, material)], s->n_materials, "object material", i);
        o->material = (int32_t)r[TR_COL(OBJECT, material)];
        if (!err && o->type == TR_SHAPE_MESH) err = check_index(r[TR_COL(OBJECT, data)], s->n_meshes, "object mesh", i);
        if (!err && o->type == TR_SHAPE_SDF) err = check_index(r[TR_COL(OBJECT, data)], s->n_sdfs, "object sdf", i);
        if (!err && o->type == TR_SHAPE_HEIGHTFIELD)
            err = check_index(r[TR_COL(OBJECT, data)], s->n_heightfields, "object heightfield", i);
        o->mesh = (int32_t)r[TR_COL(OBJECT, data)];
        o->smooth = ((int)r[TR_COL(OBJECT, flags)] & 1) != 0;
        o->watertight = ((int)r[TR_COL(OBJECT, flags)] & 2) == 0; /* bit 1 set: Möller–Trumbore */
        o->center = row3(r + TR_COL(OBJECT, center));
        o->radius = r[TR_COL(OBJECT, radius)];
        o->normal = row3(r + TR_COL(OBJECT, normal));
        o->d = r[TR_COL(OBJECT, d)];
        o->tangent = row3(r + TR_COL(OBJECT, tangent));
        o->bitangent = row3(r + TR_COL(OBJECT, bitangent));
        memcpy(o->to_world.m, r + TR_COL(OBJECT, to_world), sizeof(double) * 12);
        memcpy(o->to_object.m, r + TR_COL(OBJECT, to_object), sizeof(double) * 12);
        o->radiance = row3(r + TR_COL(OBJECT, radiance));
        o->emit_texture = (int32_t)r[TR_COL(OBJECT, emit_texture)] - 1;
        o->spot_axis = row3(r + TR_COL(OBJECT, spot_axis));
        o->spot_cos_cutoff = r[TR_COL(OBJECT, spot_cos_cutoff)];
        o->spot_blend = r[TR_COL(OBJECT, spot_blend)];
        o->absorption = row3(r + TR_COL(OBJECT, absorption));
        if (!err && !(o->absorption.x >= 0.0 && o->absorption.y >= 0.0 && o->absorption.z >= 0.0 &&
                      isfinite(o->absorption.x + o->absorption.y + o->absorption.z))) {
            PyErr_Format(PyExc_ValueError, "object %d: the interior's absorption must be finite and >= 0", i);
            err = -1;
        }
        o->camera_hidden = r[TR_COL(OBJECT, camera_hidden)] != 0.0;
        o->light = r[TR_COL(OBJECT, transparent_emitter)] != 0.0 && !v3_is_zero(o->radiance);
        s->n_camera_hidden += o->camera_hidden;
        if (!err && o->emit_texture >= 0) err = check_index(r[TR_COL(OBJECT, emit_texture)] - 1, s->n_textures, "emitter texture", i);
        if (!err && !v3_is_zero(o->radiance) && !tr_shape_kind_of(o)->emitter_point) {
            PyErr_Format(PyExc_ValueError, "object %d: only spheres, disks and meshes can be area emitters", i);
            err = -1;
        }
    }
    for (int32_t i = 0; !err && i < s->n_lights; ++i) {
        const double *r = (const double *)bl.view.buf + (size_t)i * K_LIGHT;
        tr_light *l = &s->lights[i];
        l->type = (int32_t)r[TR_COL(LIGHT, type)];
        l->samples = (int32_t)r[TR_COL(LIGHT, samples)];
        l->inverse_square = r[TR_COL(LIGHT, inverse_square)] != 0.0;
        l->intensity = row3(r + TR_COL(LIGHT, intensity));
        l->position = row3(r + TR_COL(LIGHT, position));
        l->direction = row3(r + TR_COL(LIGHT, direction));
        l->edge_u = row3(r + TR_COL(LIGHT, edge_u));
        l->edge_v = row3(r + TR_COL(LIGHT, edge_v));
        l->radius = r[TR_COL(LIGHT, radius)];
        l->cutoff = r[TR_COL(LIGHT, cutoff)];
        l->beam_width = r[TR_COL(LIGHT, beam_width)];
        l->cos_cutoff = cos(r[TR_COL(LIGHT, cutoff)]);
        l->texture = (int32_t)r[TR_COL(LIGHT, texture)] - 1;
        l->tan_half = r[TR_COL(LIGHT, tan_half)];
        l->aspect = r[TR_COL(LIGHT, aspect)];
        l->cycles_edge = r[TR_COL(LIGHT, cycles_edge)] != 0.0;
        l->blend = r[TR_COL(LIGHT, blend)];
        l->half_angle = r[TR_COL(LIGHT, half_angle)];
        if (!err && !tr_light_kind_of(l)) {
            PyErr_Format(PyExc_ValueError, "lights[%d]: unknown type %d", (int)i, l->type);
            err = -1;
        }
        if (!err && l->texture >= 0) err = check_index(r[TR_COL(LIGHT, texture)] - 1, s->n_textures, "projector texture", i);
        if (!err && l->type == TR_LIGHT_PROJECTOR && !(l->tan_half > 0.0 && l->aspect > 0.0)) {
            PyErr_Format(PyExc_ValueError, "lights[%d]: projector needs a positive fov and aspect", (int)i);
            err = -1;
        }
    }
    if (!err) {
        const double *r = bb.view.buf;
        s->background.type = (int32_t)r[TR_COL(BACKGROUND, type)];
        s->background.color = row3(r + TR_COL(BACKGROUND, color));
        s->background.exponent = r[TR_COL(BACKGROUND, exponent)];
        s->background.image = (int32_t)r[TR_COL(BACKGROUND, image)];
        s->background.strength = r[TR_COL(BACKGROUND, strength)];
        s->background.layout = (int32_t)r[TR_COL(BACKGROUND, layout)];
        for (int k = 0; k < 9; ++k) s->background.frame[k] = r[TR_COL(BACKGROUND, frame) + k];
        if (s->background.layout != TR_ENV_BLENDER && s->background.layout != TR_ENV_MITSUBA) {
            PyErr_SetString(PyExc_ValueError, "background: unknown envmap layout");
            err = -1;
        }
        if (!err && s->background.type == TR_BG_ENVMAP)
            err = check_index(r[TR_COL(BACKGROUND, image)], s->n_images, "background image", 0);
        s->ambient = row3(ba.view.buf);
    }
    release(&bo);
    release(&bm);
    release(&bt);
    release(&bl);
    release(&bb);
    release(&ba);
    if (err) {
        tr_scene_free(s);
        free(s);
        return NULL;
    }
    tr_status st;
    s->failed_object = -1;
    Py_BEGIN_ALLOW_THREADS
    st = tr_scene_commit(s);
    Py_END_ALLOW_THREADS
    if (st == TR_ERR_INVALID && s->failed_object >= 0) { /* an emitter (lights/emitter.c) */
        int32_t bad = s->failed_object;
        tr_scene_free(s);
        free(s);
        PyErr_Format(PyExc_ValueError, "objects[%d].emitter: the shape has zero area (a zero scale or collapsed "
                                       "triangles), so it cannot emit", (int)bad);
        return NULL;
    }
    if (st != TR_OK) {
        tr_scene_free(s);
        free(s);
        if (st == TR_ERR_NOMEM) return PyErr_NoMemory();
        PyErr_SetString(PyExc_ValueError, "scene could not be built (too many primitives?)");
        return NULL;
    }
    PyObject *cap = PyCapsule_New(s, CAPSULE, scene_capsule_free);
    if (!cap) {
        tr_scene_free(s);
        free(s);
    }
    return cap;
}

int read_camera(PyObject *obj, tr_camera *cam) {
    buffer b = {0};
    if (get_buffer(obj, &b, 8, K_CAMERA, 0, 0, "camera")) return -1;
    const double *r = b.view.buf;
    cam->type = (int32_t)r[TR_COL(CAMERA, type)];
    cam->eye = row3(r + TR_COL(CAMERA, eye));
    cam->u = row3(r + TR_COL(CAMERA, u));
    cam->v = row3(r + TR_COL(CAMERA, v));
    cam->w = row3(r + TR_COL(CAMERA, w));
    cam->half_w = r[TR_COL(CAMERA, half_w)];
    cam->half_h = r[TR_COL(CAMERA, half_h)];
    cam->aperture_radius = r[TR_COL(CAMERA, aperture_radius)];
    cam->focus_distance = r[TR_COL(CAMERA, focus_distance)];
    cam->aperture_shape = (int32_t)r[TR_COL(CAMERA, aperture_shape)];
    cam->near_clip = r[TR_COL(CAMERA, near_clip)];
    cam->far_clip = r[TR_COL(CAMERA, far_clip)];
    cam->shift_x = r[TR_COL(CAMERA, shift_x)];
    cam->shift_y = r[TR_COL(CAMERA, shift_y)];
    cam->projection = (int32_t)r[TR_COL(CAMERA, projection)];
    for (int i = 0; i < 9; ++i) cam->pano[i] = r[TR_COL(CAMERA, pano) + i];
    release(&b);
    return 0;
}

/* The pixel filter's f(x) at each x, and filter importance sampling's (x, weight) for each
 * (u, lo, hi) (tests: against Mitsuba's rfilters, and the table's density). */
int read_filter(PyObject *spec, tr_pixel_filter *f) {
    memset(f, 0, sizeof *f);
    if (!PyArg_ParseTuple(spec, "iiddd", &f->kind, &f->splat, &f->radius, &f->a, &f->b)) return -1;
    if (f->kind < 0 || f->kind >= TR_PIXEL_KINDS || tr_pixel_filter_init(f)) {
        PyErr_SetString(PyExc_ValueError, "bad pixel filter");
        return -1;
    }
    return 0;
}

/* film_develop(film, count, counts, image, m2[, alpha]): tr_film_develop over a whole film. */
static PyObject *py_film_develop(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *film, *counts, *image, *m2, *alpha = Py_None;
    double count;
    if (!PyArg_ParseTuple(args, "OdOOO|O", &film, &count, &counts, &image, &m2, &alpha)) return NULL;
    buffer bf = {0}, bc = {0}, bi = {0}, bm = {0}, ba = {0};
    int err = get_buffer(film, &bf, 8, 0, TR_FILM_CHANNELS, 0, "film");
    Py_ssize_t n = err ? 0 : n_items(&bf) / TR_FILM_CHANNELS;
    if (!err && counts != Py_None) err = get_buffer_fmt(counts, &bc, 4, n, 0, 0, "counts", "il");
    if (!err) err = get_buffer(image, &bi, 4, 3 * n, 0, 1, "image");
    if (!err) err = get_buffer(m2, &bm, 4, 3 * n, 0, 1, "m2");
    if (!err && alpha != Py_None) err = get_buffer(alpha, &ba, 4, n, 0, 1, "alpha");
    if (!err) {
        Py_BEGIN_ALLOW_THREADS
        tr_film_develop(bf.view.buf, n, count, bc.held ? bc.view.buf : NULL, bi.view.buf, bm.view.buf,
                        ba.held ? ba.view.buf : NULL);
        Py_END_ALLOW_THREADS
    }
    release(&bf);
    release(&bc);
    release(&bi);
    release(&bm);
    release(&ba);
    if (err) return NULL;
    Py_RETURN_NONE;
}

static PyObject *py_render_tile(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *cap, *camera, *film, *depth, *normal, *albedo, *object, *cancel, *mask = Py_None;
    PyObject *tiles = Py_None, *counter = Py_None, *emission = Py_None, *environment = Py_None, *lobes = Py_None;
    int alpha = 0;
    int lobe_limit[TR_LOBE_KINDS] = {-1, -1, -1, -1};
    double clamp_direct = 0.0, clamp_indirect = 0.0;
    int transparent_shadows = 0;
    tr_tile_job job;
    memset(&job, 0, sizeof job);
    unsigned long long seed;
    int integrator, max_depth, rr_depth = 1 << 30;
    double min_contribution;
    unsigned int spp, begin, end;
    job.filter.kind = TR_PIXEL_BOX;
    if (!PyArg_ParseTuple(args, "OOiiiiiiIIIKiidOOOOOO|i(iiddd)OOOp(iiiiddp)OOO", &cap, &camera, &job.width, &job.height,
                          &job.x0, &job.y0, &job.x1, &job.y1, &spp, &begin, &end, &seed,
                          &integrator, &max_depth, &min_contribution, &film, &depth, &normal,
                          &albedo, &object, &cancel, &rr_depth, &job.filter.kind, &job.filter.splat,
                          &job.filter.radius, &job.filter.a, &job.filter.b, &mask, &tiles, &counter, &alpha,
                          &lobe_limit[TR_LOBE_DIFFUSE], &lobe_limit[TR_LOBE_GLOSSY], &lobe_limit[TR_LOBE_TRANSMISSION],
                          &lobe_limit[TR_LOBE_TRANSPARENT], &clamp_direct, &clamp_indirect, &transparent_shadows,
                          &emission, &environment, &lobes))
        return NULL;
    if (!(clamp_direct >= 0.0) || !(clamp_indirect >= 0.0)) {
        PyErr_SetString(PyExc_ValueError, "render_tile: the clamps must be >= 0 (0: off)");
        return NULL;
    }
    if (job.filter.kind < 0 || job.filter.kind >= TR_PIXEL_KINDS || tr_pixel_filter_init(&job.filter) ||
        !(job.filter.radius <= TR_FILM_MAX_BORDER + 0.5) || !isfinite(job.filter.a) || !isfinite(job.filter.b)) {
        PyErr_Format(PyExc_ValueError, "render_tile: bad pixel filter (kind %d, radius %g: at most %g px)",
                     job.filter.kind, job.filter.radius, TR_FILM_MAX_BORDER + 0.5);
        return NULL;
    }
    tr_filter_table table;
    if (!job.filter.splat && job.filter.kind != TR_PIXEL_BOX) {
        tr_filter_table_build(&table, &job.filter);
        job.table = &table;
    }
    tr_scene *s = scene_from(cap);
    if (!s) return NULL;
    if (job.width <= 0 || job.height <= 0 || job.x0 < 0 || job.y0 < 0 || job.x1 > job.width ||
        job.y1 > job.height || job.x0 > job.x1 || job.y0 > job.y1 || spp == 0 || begin > end ||
        end > spp) {
        PyErr_SetString(PyExc_ValueError, "render_tile: bad tile, size or sample range");
        return NULL;
    }
    int sampler = (integrator >> 8) & 3; /* bits 8-9: 0 stratified, 1 independent, 2 sobol */
    int transparent = (integrator >> 10) & 1; /* bit 10: film transparent */
    int hide_emitters = (integrator >> 11) & 1; /* bit 11: camera rays collect no emission */
    if (sampler == 3) {
        PyErr_SetString(PyExc_ValueError, "render_tile: unknown sampler");
        return NULL;
    }
    integrator &= 0xFF;
    if (integrator != TR_INTEGRATOR_RAYCAST && integrator != TR_INTEGRATOR_WHITTED &&
        integrator != TR_INTEGRATOR_PATH) {
        PyErr_SetString(PyExc_ValueError, "render_tile: unknown integrator");
        return NULL;
    }
    tr_camera cam;
    if (read_camera(camera, &cam)) return NULL;
    job.spp = spp;
    job.sample_begin = begin;
    job.sample_end = end;
    job.seed = seed;
    job.settings.integrator = integrator;
    job.settings.independent = sampler == 1;
    job.settings.sobol = sampler == 2;
    job.settings.transparent = transparent;
    job.settings.hide_emitters = hide_emitters;
    job.settings.max_depth = max_depth;
    job.settings.min_contribution = min_contribution;
    job.settings.rr_depth = rr_depth;
    for (int k = 0; k < TR_LOBE_KINDS; ++k) job.settings.lobe_limit[k] = lobe_limit[k];
    job.settings.clamp_direct = clamp_direct;
    job.settings.clamp_indirect = clamp_indirect;
    job.settings.transparent_shadows = transparent_shadows;
    Py_ssize_t npx = (Py_ssize_t)job.width * job.height;
    buffer bfilm = {0}, bd = {0}, bn = {0}, ba = {0}, bo = {0}, bc = {0}, bk = {0}, be = {0}, bv = {0}, bl = {0};
    int err = get_buffer(film, &bfilm, 8, TR_FILM_CHANNELS * npx, 0, 1, "film");
    if (!err && depth != Py_None) err = get_buffer(depth, &bd, 4, npx, 0, 1, "depth");
    if (!err && normal != Py_None) err = get_buffer(normal, &bn, 4, 3 * npx, 0, 1, "normal");
    if (!err && albedo != Py_None) err = get_buffer(albedo, &ba, 4, 3 * npx, 0, 1, "albedo");
    if (!err && object != Py_None) err = get_buffer(object, &bo, 4, npx, 0, 1, "object");
    if (!err && emission != Py_None) err = get_buffer(emission, &be, 4, 3 * npx, 0, 1, "emission");
    if (!err && environment != Py_None) err = get_buffer(environment, &bv, 4, 3 * npx, 0, 1, "environment");
    if (!err && lobes != Py_None) err = get_buffer(lobes, &bl, 4, TR_LOBE_PASSES * npx, 0, 1, "lobes");
    if (!err) err = get_buffer_fmt(cancel, &bc, 4, 1, 0, 0, "cancel", "i");
    if (!err && mask != Py_None) err = get_buffer(mask, &bk, 1, npx, 0, 0, "mask");
    /* a tile queue: tiles (n x 4 int32: x0 y0 x1 y1) shared by the calling threads, each
     * taking the next one from counter[0] and counting it done in counter[1], so the
     * threads balance to the last small tile with no Python call per tile */
    buffer bt = {0}, bq = {0};
    Py_ssize_t n_tiles = 0;
    if (!err && (tiles != Py_None) != (counter != Py_None)) {
        PyErr_SetString(PyExc_ValueError, "render_tile: tiles and counter go together");
        err = 1;
    }
    if (!err && tiles != Py_None) err = get_buffer_fmt(tiles, &bt, 4, 0, 4, 0, "tiles", "il");
    if (!err && counter != Py_None) err = get_buffer_fmt(counter, &bq, 4, 2, 0, 1, "counter", "il");
    if (!err && tiles != Py_None) {
        n_tiles = n_items(&bt) / 4;
        const int32_t *t = bt.view.buf;
        for (Py_ssize_t i = 0; i < n_tiles && !err; ++i)
            if (t[4 * i] < 0 || t[4 * i + 1] < 0 || t[4 * i + 2] > job.width || t[4 * i + 3] > job.height ||
                t[4 * i] > t[4 * i + 2] || t[4 * i + 1] > t[4 * i + 3]) {
                PyErr_Format(PyExc_ValueError, "render_tile: tiles[%zd] is outside the %dx%d image", i, job.width,
                             job.height);
                err = 1;
            }
    }
    tr_status st = TR_OK;
    if (!err) {
        job.film = bfilm.view.buf;
        job.depth = bd.held ? bd.view.buf : NULL;
        job.normal = bn.held ? bn.view.buf : NULL;
        job.albedo = ba.held ? ba.view.buf : NULL;
        job.object = bo.held ? bo.view.buf : NULL;
        job.emission = be.held ? be.view.buf : NULL;
        job.environment = bv.held ? bv.view.buf : NULL;
        job.lobes = bl.held ? bl.view.buf : NULL;
        job.alpha = alpha;
        job.cancel = bc.view.buf;
        job.mask = bk.held ? bk.view.buf : NULL;
        const int queue = tiles != Py_None;
        const int32_t *t = queue ? bt.view.buf : NULL;
        int32_t *q = queue ? bq.view.buf : NULL;
        Py_BEGIN_ALLOW_THREADS
        if (!queue) {
            st = tr_render_tile(s, &cam, &job);
        } else {
            while (st == TR_OK && !*job.cancel) {
                int32_t i = tr_atomic_add(&q[0], 1);
                if (i >= n_tiles) break;
                job.x0 = t[4 * i];
                job.y0 = t[4 * i + 1];
                job.x1 = t[4 * i + 2];
                job.y1 = t[4 * i + 3];
                st = tr_render_tile(s, &cam, &job);
                if (st == TR_OK) tr_atomic_add(&q[1], 1);
            }
            if (*job.cancel) st = TR_ERR_CANCELLED;
        }
        Py_END_ALLOW_THREADS
    }
    release(&bfilm);
    release(&bd);
    release(&bn);
    release(&ba);
    release(&bo);
    release(&be);
    release(&bv);
    release(&bl);
    release(&bc);
    release(&bk);
    release(&bt);
    release(&bq);
    if (err) return NULL;
    if (st == TR_ERR_NOMEM) return PyErr_NoMemory();
    if (st == TR_ERR_INVALID) {
        PyErr_SetString(PyExc_ValueError, "render_tile: the filter's splat is wider than the film allows");
        return NULL;
    }
    return PyBool_FromLong(st == TR_ERR_CANCELLED);
}

/* Rays b .. b + m - 1 of a query's (n, 3) origin and direction arrays into rs, m = min(n - b,
 * TR_BATCH); returns m. */
static int batch_rays(tr_ray *rs, const double *o, const double *d, Py_ssize_t b, Py_ssize_t n, double tmin,
                      double tmax) {
    int m = n - b < TR_BATCH ? (int)(n - b) : TR_BATCH;
    for (int k = 0; k < m; ++k) {
        rs[k].o = row3(o + 3 * (b + k));
        rs[k].d = row3(d + 3 * (b + k));
        rs[k].tmin = tmin;
        rs[k].tmax = tmax;
    }
    return m;
}

static PyObject *py_intersect(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *cap, *origins, *dirs, *t_out, *obj_out, *prim_out, *uv_out, *n_out;
    PyObject *p_out = Py_None, *ng_out = Py_None, *err_out = Py_None;
    double tmin, tmax;
    int interleave = 0; /* one ray at a time unless asked (render.py says why) */
    if (!PyArg_ParseTuple(args, "OOOddOOOOO|OOOi", &cap, &origins, &dirs, &tmin, &tmax, &t_out,
                          &obj_out, &prim_out, &uv_out, &n_out, &p_out, &ng_out, &err_out, &interleave))
        return NULL;
    tr_scene *s = scene_from(cap);
    if (!s) return NULL;
    buffer bo = {0}, bd = {0}, bt = {0}, bi = {0}, bp = {0}, bu = {0}, bn = {0};
    buffer bhp = {0}, bng = {0}, ber = {0};
    int err = get_buffer(origins, &bo, 8, 0, 3, 0, "origins");
    Py_ssize_t n = err ? 0 : n_items(&bo) / 3;
    if (!err) err = get_buffer(dirs, &bd, 8, 3 * n, 3, 0, "directions");
    if (!err && n_items(&bd) != 3 * n) {
        PyErr_SetString(PyExc_ValueError, "origins and directions differ in length");
        err = -1;
    }
    if (!err) err = get_buffer(t_out, &bt, 8, n, 0, 1, "t");
    if (!err) err = get_buffer_fmt(obj_out, &bi, 4, n, 0, 1, "object", "i");
    if (!err) err = get_buffer_fmt(prim_out, &bp, 4, n, 0, 1, "prim", "i");
    if (!err) err = get_buffer(uv_out, &bu, 8, 2 * n, 0, 1, "uv");
    if (!err) err = get_buffer(n_out, &bn, 8, 3 * n, 0, 1, "normal");
    if (!err && p_out != Py_None) err = get_buffer(p_out, &bhp, 8, 3 * n, 0, 1, "p");
    if (!err && ng_out != Py_None) err = get_buffer(ng_out, &bng, 8, 3 * n, 0, 1, "ng");
    if (!err && err_out != Py_None) err = get_buffer(err_out, &ber, 8, n, 0, 1, "err");
    if (!err) {
        const double *o = bo.view.buf, *d = bd.view.buf;
        double *t = bt.view.buf, *uv = bu.view.buf, *nn = bn.view.buf;
        double *hp = bhp.held ? bhp.view.buf : NULL, *hg = bng.held ? bng.view.buf : NULL;
        double *he = ber.held ? ber.view.buf : NULL;
        int32_t *oi = bi.view.buf, *pi = bp.view.buf;
        Py_BEGIN_ALLOW_THREADS
        tr_ray rs[TR_BATCH];
        tr_hit hs[TR_BATCH];
        int fs[TR_BATCH];
        for (Py_ssize_t b = 0; b < n; b += TR_BATCH) {
            int m = batch_rays(rs, o, d, b, n, tmin, tmax);
            if (interleave)
                tr_intersect_many(s, rs, hs, fs, m);
            else
                for (int k = 0; k < m; ++k) fs[k] = tr_intersect(s, &rs[k], &hs[k]);
            for (int k = 0; k < m; ++k) {
                Py_ssize_t i = b + k;
                tr_hit *h = &hs[k];
                if (fs[k]) {
                    tr_hit_uv(s, h); /* a sphere no material reads the uv of skipped it */
                    t[i] = h->t;
                    oi[i] = h->object;
                    pi[i] = h->prim;
                    uv[2 * i] = h->u;
                    uv[2 * i + 1] = h->v;
                    nn[3 * i] = h->ns.x;
                    nn[3 * i + 1] = h->ns.y;
                    nn[3 * i + 2] = h->ns.z;
                    if (hp) {
                        hp[3 * i] = h->p.x;
                        hp[3 * i + 1] = h->p.y;
                        hp[3 * i + 2] = h->p.z;
                    }
                    if (hg) {
                        hg[3 * i] = h->ng.x;
                        hg[3 * i + 1] = h->ng.y;
                        hg[3 * i + 2] = h->ng.z;
                    }
                    if (he) he[i] = h->err;
                } else {
                    t[i] = TR_INF;
                    oi[i] = -1;
                    pi[i] = -1;
                    uv[2 * i] = uv[2 * i + 1] = 0.0;
                    nn[3 * i] = nn[3 * i + 1] = nn[3 * i + 2] = 0.0;
                    if (hp) hp[3 * i] = hp[3 * i + 1] = hp[3 * i + 2] = NAN;
                    if (hg) hg[3 * i] = hg[3 * i + 1] = hg[3 * i + 2] = 0.0;
                    if (he) he[i] = 0.0;
                }
            }
        }
        Py_END_ALLOW_THREADS
    }
    release(&bhp);
    release(&bng);
    release(&ber);
    release(&bo);
    release(&bd);
    release(&bt);
    release(&bi);
    release(&bp);
    release(&bu);
    release(&bn);
    if (err) return NULL;
    Py_RETURN_NONE;
}

static PyObject *py_occluded(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *cap, *origins, *dirs, *out;
    double tmin, tmax;
    int interleave = 0; /* one ray at a time unless asked (render.py says why) */
    if (!PyArg_ParseTuple(args, "OOOddO|i", &cap, &origins, &dirs, &tmin, &tmax, &out, &interleave)) return NULL;
    tr_scene *s = scene_from(cap);
    if (!s) return NULL;
    buffer bo = {0}, bd = {0}, bx = {0};
    int err = get_buffer(origins, &bo, 8, 0, 3, 0, "origins");
    Py_ssize_t n = err ? 0 : n_items(&bo) / 3;
    if (!err) err = get_buffer(dirs, &bd, 8, 3 * n, 3, 0, "directions");
    if (!err) err = get_buffer(out, &bx, 1, n, 0, 1, "out");
    if (!err) {
        const double *o = bo.view.buf, *d = bd.view.buf;
        uint8_t *x = bx.view.buf;
        Py_BEGIN_ALLOW_THREADS
        tr_ray rs[TR_BATCH];
        for (Py_ssize_t b = 0; b < n; b += TR_BATCH) {
            int m = batch_rays(rs, o, d, b, n, tmin, tmax);
            if (interleave)
                tr_occluded_many(s, rs, x + b, m);
            else
                for (int k = 0; k < m; ++k) x[b + k] = (uint8_t)tr_occluded(s, &rs[k]);
        }
        Py_END_ALLOW_THREADS
    }
    release(&bo);
    release(&bd);
    release(&bx);
    if (err) return NULL;
    Py_RETURN_NONE;
}

/* a Python list of n doubles (NULL with the error set) */
PyObject *float_list(const double *v, Py_ssize_t n) {
    PyObject *out = PyList_New(n);
    if (!out) return NULL;
    for (Py_ssize_t k = 0; k < n; ++k) {
        PyObject *x = PyFloat_FromDouble(v[k]);
        if (!x) {
            Py_DECREF(out);
            return NULL;
        }
        PyList_SetItem(out, k, x);
    }
    return out;
}

static PyObject *py_stats(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *cap;
    if (!PyArg_ParseTuple(args, "O", &cap)) return NULL;
    tr_scene *s = scene_from(cap);
    if (!s) return NULL;
    long long tris = 0, nodes = 0, bytes = 0;
    int mesh_bvhs = 0; /* meshes with a BVH of their own (not those only in the world mesh) */
    for (int32_t i = 0; i < s->n_meshes; ++i) {
        const tr_mesh *m = &s->meshes[i];
        tris += m->n_faces;
        nodes += m->bvh.n_nodes;
        mesh_bvhs += m->bvh.n_nodes > 0;
        bytes += (long long)m->n_vertices * 12 * (1 + (m->normals != NULL)) +
                 (long long)m->n_vertices * 8 * (m->uvs != NULL) + (long long)m->n_vertices * 12 * (m->world != NULL) +
                 m->n_faces * 16 + tr_bvh_bytes(&m->bvh);
    }
    nodes += s->world.bvh.n_nodes;
    bytes += tr_world_mesh_bytes(&s->world);
    int flat = 0, no_uv = 0, unread = 0; /* unread: objects whose material leaves a BSDF number unread */
    for (int32_t i = 0; i < s->n_objects; ++i) {
        const tr_object *o = &s->objects[i];
        flat += o->flat != 0;
        no_uv += o->type == TR_SHAPE_SPHERE && !o->uv;
        unread += o->material >= 0 && o->material < s->n_materials &&
                  s->materials[o->material].draw_reads != TR_READS_ALL;
    }
    /* the path tracer's light selection, in sampling order: delta lights, area emitters, environment */
    PyObject *pmf = float_list(s->light_pmf, s->n_sampled);
    if (!pmf) return NULL;
    /* the light tree's depth: the longest way down (its leaves' trails end where the walk does) */
    int depth = 0;
    for (int32_t k = 0; s->light_tree && k < s->n_sampled; ++k) {
        if (!(s->light_pmf[k] > 0.0) || s->light_bounds[k].kind == TR_LB_INFINITE) continue;
        int d = 0;
        for (int32_t node = 0; s->light_tree[node].light < 0; ++d)
            node = (s->light_trail[k] >> d) & 1u ? s->light_tree[node].right : node + 1;
        depth = d > depth ? d : depth;
    }
    return Py_BuildValue("{s:i,s:i,s:i,s:L,s:L,s:L,s:i,s:L,s:i,s:i,s:i,s:i,s:i,s:i,s:i,s:i,s:N,s:i,s:i,s:i}",
                         "objects", s->n_objects, "meshes", s->n_meshes, "mesh_bvhs", mesh_bvhs, "triangles", tris, "bvh_nodes", nodes, "mesh_bytes", bytes,
                         "lights", s->n_lights, "world_triangles", (long long)s->world.n, "world_objects", flat,
                         "bounded_objects", s->n_bounded, "unbounded_objects", s->n_unbounded,
                         "top_level_bvh", s->n_bounded > s->direct_limit, "uv_skipped", no_uv,
                         "light_reads_u0", (s->light_reads & TR_READS_U0) != 0,
                         "light_reads_u12", (s->light_reads & TR_READS_U12) != 0, "unread_bsdf_objects", unread,
                         "light_pmf", pmf, "light_choice", s->spatial, "light_tree_nodes", s->n_light_nodes,
                         "light_tree_depth", depth);
}

int probe_sdf(PyObject *ops, PyObject *params, PyObject *set, tr_sdf *f, buffer *bo, buffer *bp) {
    buffer bs = {0};
    memset(f, 0, sizeof *f);
    if (get_buffer_fmt(ops, bo, 4, 2, 2, 0, "sdf ops", "i")) return -1;
    if (get_buffer(params, bp, 8, 0, 0, 0, "sdf params")) {
        release(bo);
        return -1;
    }
    if (get_buffer(set, &bs, 8, K_SDF, 0, 0, "sdf settings")) {
        release(bo);
        release(bp);
        return -1;
    }
    f->ops = bo->view.buf;
    f->n_ops = (int32_t)(n_items(bo) / 2);
    f->params = bp->view.buf;
    f->n_params = (int32_t)n_items(bp);
    read_sdf_settings(bs.view.buf, f);
    release(&bs);
    if (tr_sdf_check(f) != 0) {
        release(bo);
        release(bp);
        PyErr_SetString(PyExc_ValueError, "malformed sdf program");
        return -1;
    }
    return 0;
}

/* sdf_eval(ops, params, settings, points (n,3)) -> distances (n): evaluates the program */
static PyObject *py_sdf_eval(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *ops, *params, *set, *pts, *out;
    if (!PyArg_ParseTuple(args, "OOOOO", &ops, &params, &set, &pts, &out)) return NULL;
    tr_sdf f;
    buffer bo = {0}, bp = {0}, bx = {0}, by = {0};
    if (probe_sdf(ops, params, set, &f, &bo, &bp)) return NULL;
    int err = get_buffer(pts, &bx, 8, 0, 3, 0, "points");
    Py_ssize_t n = err ? 0 : n_items(&bx) / 3;
    if (!err && get_buffer(out, &by, 8, n, 0, 1, "out")) {
        release(&bx);
        err = -1;
    }
    if (!err) {
        const double *p = bx.view.buf;
        double *o = by.view.buf;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t i = 0; i < n; ++i) o[i] = tr_sdf_eval(&f, v3(p[3 * i], p[3 * i + 1], p[3 * i + 2]));
        Py_END_ALLOW_THREADS
        release(&bx);
        release(&by);
    }
    release(&bo);
    release(&bp);
    if (err) return NULL;
    Py_RETURN_NONE;
}

/* offset_origin(p, ng, dirs, err, out): the integrators' spawned-ray origins, batched */
static PyObject *py_offset_origin(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *po, *pn, *pd, *pe, *pout;
    if (!PyArg_ParseTuple(args, "OOOOO", &po, &pn, &pd, &pe, &pout)) return NULL;
    buffer bp = {0}, bn = {0}, bd = {0}, be = {0}, bo = {0};
    if (get_buffer(po, &bp, 8, 0, 3, 0, "p")) return NULL;
    Py_ssize_t n = n_items(&bp) / 3;
    if (get_buffer(pn, &bn, 8, 3 * n, 3, 0, "ng")) {
        release(&bp);
        return NULL;
    }
    if (get_buffer(pd, &bd, 8, 3 * n, 3, 0, "dirs")) {
        release(&bp);
        release(&bn);
        return NULL;
    }
    if (get_buffer(pe, &be, 8, n, 0, 0, "err")) {
        release(&bp);
        release(&bn);
        release(&bd);
        return NULL;
    }
    if (get_buffer(pout, &bo, 8, 3 * n, 3, 1, "out")) {
        release(&bp);
        release(&bn);
        release(&bd);
        release(&be);
        return NULL;
    }
    const double *p = bp.view.buf, *g = bn.view.buf, *d = bd.view.buf, *e = be.view.buf;
    double *o = bo.view.buf;
    for (Py_ssize_t i = 0; i < n; ++i) {
        vec3 r = tr_offset_origin(row3(p + 3 * i), row3(g + 3 * i), row3(d + 3 * i), e[i]);
        o[3 * i] = r.x;
        o[3 * i + 1] = r.y;
        o[3 * i + 2] = r.z;
    }
    release(&bp);
    release(&bn);
    release(&bd);
    release(&be);
    release(&bo);
    Py_RETURN_NONE;
}

/* rays_valid(origins, dirs, limit): whether every ray is one a query takes (each
 * component within +-limit, which NaN is not; a nonzero direction), in one pass with
 * the GIL released; the Python side finds the offending ray and words the error only
 * when this says no (numpy's four passes over the rays cost a fifth of a query). */
static PyObject *py_rays_valid(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *po, *pd;
    double limit;
    if (!PyArg_ParseTuple(args, "OOd", &po, &pd, &limit)) return NULL;
    buffer bo = {0}, bd = {0};
    if (get_buffer(po, &bo, 8, 0, 3, 0, "origins")) return NULL;
    Py_ssize_t n = n_items(&bo) / 3;
    if (get_buffer(pd, &bd, 8, 3 * n, 3, 0, "directions")) {
        release(&bo);
        return NULL;
    }
    int ok = n_items(&bd) == 3 * n;
    if (ok) {
        const double *o = bo.view.buf, *d = bd.view.buf;
        Py_BEGIN_ALLOW_THREADS
        int bad = 0; /* accumulated without a branch per component */
        for (Py_ssize_t i = 0; i < 3 * n; i += 3) {
            for (int k = 0; k < 3; ++k) bad |= !(fabs(o[i + k]) <= limit) | !(fabs(d[i + k]) <= limit);
            bad |= d[i] == 0.0 && d[i + 1] == 0.0 && d[i + 2] == 0.0;
        }
        ok = !bad;
        Py_END_ALLOW_THREADS
    }
    release(&bo);
    release(&bd);
    return PyBool_FromLong(ok);
}

static PyMethodDef methods[] = {
    {"sdf_eval", py_sdf_eval, METH_VARARGS, "sdf_eval(ops, params, settings, points, out)"},
    {"offset_origin", py_offset_origin, METH_VARARGS, "offset_origin(p, ng, dirs, err, out)"},
    {"scene", py_scene, METH_VARARGS,
     "scene(objects, meshes, materials, textures, images, lights, background, ambient, sdfs, "
     "heightfields[, flatten, direct_limit]) -> compiled scene (BVHs built; flatten=0 keeps every mesh "
     "behind its own BVH, 2 flattens even the meshes too far from the origin for their size; direct_limit: at most this many bounded objects are tested without the top-level tree)"},
    {"film_develop", py_film_develop, METH_VARARGS,
     "film_develop(film, count, counts, image, m2[, alpha]): a film's image, M2 and alpha (film.h)"},
    {"render_tile", py_render_tile, METH_VARARGS,
     "render_tile(scene, camera, w, h, x0, y0, x1, y1, spp, begin, end, seed, integrator, "
     "max_depth, min_contribution, film, depth, normal, albedo, object, cancel[, rr_depth, "
     "(filter kind, splat, radius, a, b), mask, tiles, counter, alpha, (diffuse, glossy, transmission, "
     "transparent bounce limits (-1: none), clamp_direct, clamp_indirect (0: none), transparent_shadows)]) -> "
     "cancelled; alpha: "
     "sum it into the film; film: float64 "
     "accumulators (film.h), added to; with tiles (n x 4 int32) and counter (2 int32: next, done) the "
     "call renders tiles from that shared queue until none is left (x0..y1 unused); tiles whose splat "
     "aprons overlap must not be in one call's queue"},
    {"intersect", py_intersect, METH_VARARGS,
     "intersect(scene, origins, dirs, tmin, tmax, t, object, prim, uv, normal[, p, ng, err, interleave]): "
     "interleave=0 walks the rays one at a time (the same hits)"},
    {"rays_valid", py_rays_valid, METH_VARARGS, "rays_valid(origins, dirs, limit) -> bool"},
    {"occluded", py_occluded, METH_VARARGS, "occluded(scene, origins, dirs, tmin, tmax, out[, interleave])"},
    {"stats", py_stats, METH_VARARGS, "stats(scene) -> dict"},
    {"scene_materials", py_scene_materials, METH_VARARGS,
     "scene_materials(base, materials, textures, nodes) -> a scene with these materials over base's geometry"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_core",
                                    "C core of the tracer (stable ABI).", -1, methods,
                                    NULL, NULL, NULL, NULL};

/* the film's record and the pixel filters' names, in film.h's order: the one definition the
 * Python side reads (tracer/render.py checks tracer/result.py's layout against it) */
static const char *const pixel_filter_names[TR_PIXEL_KINDS] = {
    "box", "tent", "gaussian", "mitchell", "catmullrom", "lanczos", "blackman_harris"};

/* RECORDS: {record: {field: (first column, width)}}, from records.h */
typedef struct {
    const char *name;
    int column, width;
} column;
#define TR_COLUMN_ENTRY_(R, name, n) {#name, TR_COL(R, name), n},
#define TR_RECORD_TABLE_(R, LIST, py) static const column py##_columns[] = {LIST(TR_COLUMN_ENTRY_, R){NULL, 0, 0}};
TR_RECORDS(TR_RECORD_TABLE_)
#undef TR_RECORD_TABLE_
typedef struct {
    const char *name;
    const column *columns;
    int width;
} record;
#define TR_RECORD_ENTRY_(R, LIST, py) {#py, py##_columns, TR_COLUMNS(R)},
static const record records[] = {TR_RECORDS(TR_RECORD_ENTRY_){NULL, NULL, 0}};
#undef TR_RECORD_ENTRY_

/* ENUMS: {enum: {name: value}}, the values the rows' type fields take (scene.h) */
typedef struct {
    const char *name;
    int value;
} enum_value;
static const enum_value shape_enum[] = {{"plane", TR_SHAPE_PLANE}, {"sphere", TR_SHAPE_SPHERE}, {"mesh", TR_SHAPE_MESH},
                                        {"sdf", TR_SHAPE_SDF}, {"heightfield", TR_SHAPE_HEIGHTFIELD},
                                        {"disk", TR_SHAPE_DISK}, {"cylinder", TR_SHAPE_CYLINDER},
                                        {"facing_disk", TR_SHAPE_FACING_DISK}, {NULL, 0}};
static const enum_value material_enum[] = {
    {"phong", TR_MAT_PHONG}, {"blinn_phong", TR_MAT_BLINN_PHONG}, {"diffuse", TR_MAT_DIFFUSE},
    {"conductor", TR_MAT_CONDUCTOR}, {"dielectric", TR_MAT_DIELECTRIC}, {"roughconductor", TR_MAT_ROUGH_CONDUCTOR},
    {"thindielectric", TR_MAT_THIN_DIELECTRIC}, {"roughdielectric", TR_MAT_ROUGH_DIELECTRIC}, {"plastic", TR_MAT_PLASTIC}, {"roughplastic", TR_MAT_ROUGH_PLASTIC},
    {"blend", TR_MAT_BLEND}, {"principled", TR_MAT_PRINCIPLED}, {"principledthin", TR_MAT_PRINCIPLED_THIN},
    {"blender_principled", TR_MAT_BLENDER_PRINCIPLED}, {NULL, 0}};
static const enum_value texture_enum[] = {{"constant", TR_TEX_CONSTANT}, {"checker", TR_TEX_CHECKER},
                                          {"image", TR_TEX_IMAGE}, {"attribute", TR_TEX_ATTRIBUTE},
                                          {"nodes", TR_TEX_NODES}, {NULL, 0}};
/* shader node programs (nodes.h): the ops and their variants, by the scene format's names */
static const enum_value node_op_enum[] = {
    {"data", TR_NODE_DATA}, {"value", TR_NODE_VALUE}, {"input", TR_NODE_INPUT}, {"texture", TR_NODE_TEXTURE},
    {"image", TR_NODE_IMAGE}, {"math", TR_NODE_MATH}, {"vector_math", TR_NODE_VECTOR_MATH}, {"mix", TR_NODE_MIX},
    {"separate", TR_NODE_SEPARATE}, {"combine", TR_NODE_COMBINE}, {"map_range", TR_NODE_MAP_RANGE},
    {"clamp", TR_NODE_CLAMP}, {"ramp", TR_NODE_RAMP}, {"transform", TR_NODE_TRANSFORM}, {"checker", TR_NODE_CHECKER},
    {"gradient", TR_NODE_GRADIENT}, {"rgb_to_bw", TR_NODE_RGB_TO_BW}, {"invert", TR_NODE_INVERT},
    {"noise", TR_NODE_NOISE}, {"fresnel", TR_NODE_FRESNEL}, {"layer_weight", TR_NODE_LAYER_WEIGHT},
    {"voronoi", TR_NODE_VORONOI}, {"wave", TR_NODE_WAVE}, {"magic", TR_NODE_MAGIC}, {"curves", TR_NODE_CURVES}, {"brick", TR_NODE_BRICK}, {"hsv", TR_NODE_HSV}, {NULL, 0}};
static const enum_value node_input_enum[] = {{"uv", TR_NODE_IN_UV}, {"position", TR_NODE_IN_POSITION},
                                             {"object", TR_NODE_IN_OBJECT}, {"normal", TR_NODE_IN_NORMAL},
                                             {"incoming", TR_NODE_IN_INCOMING}, {NULL, 0}};
static const enum_value math_enum[] = {
    {"add", TR_MATH_ADD}, {"subtract", TR_MATH_SUBTRACT}, {"multiply", TR_MATH_MULTIPLY}, {"divide", TR_MATH_DIVIDE},
    {"multiply_add", TR_MATH_MULTIPLY_ADD}, {"power", TR_MATH_POWER}, {"logarithm", TR_MATH_LOGARITHM},
    {"sqrt", TR_MATH_SQRT}, {"inverse_sqrt", TR_MATH_INVERSE_SQRT}, {"absolute", TR_MATH_ABSOLUTE},
    {"exponent", TR_MATH_EXPONENT}, {"minimum", TR_MATH_MINIMUM}, {"maximum", TR_MATH_MAXIMUM},
    {"less_than", TR_MATH_LESS_THAN}, {"greater_than", TR_MATH_GREATER_THAN}, {"sign", TR_MATH_SIGN},
    {"compare", TR_MATH_COMPARE}, {"smooth_min", TR_MATH_SMOOTH_MIN}, {"smooth_max", TR_MATH_SMOOTH_MAX},
    {"round", TR_MATH_ROUND}, {"floor", TR_MATH_FLOOR}, {"ceil", TR_MATH_CEIL}, {"trunc", TR_MATH_TRUNC},
    {"fract", TR_MATH_FRACT}, {"modulo", TR_MATH_MODULO}, {"floored_modulo", TR_MATH_FLOORED_MODULO},
    {"wrap", TR_MATH_WRAP}, {"snap", TR_MATH_SNAP}, {"pingpong", TR_MATH_PINGPONG}, {"sine", TR_MATH_SINE},
    {"cosine", TR_MATH_COSINE}, {"tangent", TR_MATH_TANGENT}, {"arcsine", TR_MATH_ARCSINE},
    {"arccosine", TR_MATH_ARCCOSINE}, {"arctangent", TR_MATH_ARCTANGENT}, {"arctan2", TR_MATH_ARCTAN2},
    {"sinh", TR_MATH_SINH}, {"cosh", TR_MATH_COSH}, {"tanh", TR_MATH_TANH}, {"radians", TR_MATH_RADIANS},
    {"degrees", TR_MATH_DEGREES}, {NULL, 0}};
static const enum_value vector_math_enum[] = {
    {"add", TR_VMATH_ADD}, {"subtract", TR_VMATH_SUBTRACT}, {"multiply", TR_VMATH_MULTIPLY},
    {"divide", TR_VMATH_DIVIDE}, {"multiply_add", TR_VMATH_MULTIPLY_ADD}, {"cross_product", TR_VMATH_CROSS},
    {"project", TR_VMATH_PROJECT}, {"reflect", TR_VMATH_REFLECT}, {"dot_product", TR_VMATH_DOT},
    {"distance", TR_VMATH_DISTANCE}, {"length", TR_VMATH_LENGTH}, {"scale", TR_VMATH_SCALE},
    {"normalize", TR_VMATH_NORMALIZE}, {"snap", TR_VMATH_SNAP}, {"floor", TR_VMATH_FLOOR}, {"ceil", TR_VMATH_CEIL},
    {"modulo", TR_VMATH_MODULO}, {"wrap", TR_VMATH_WRAP}, {"fraction", TR_VMATH_FRACTION},
    {"absolute", TR_VMATH_ABSOLUTE}, {"minimum", TR_VMATH_MINIMUM}, {"maximum", TR_VMATH_MAXIMUM},
    {"sine", TR_VMATH_SINE}, {"cosine", TR_VMATH_COSINE}, {"tangent", TR_VMATH_TANGENT}, {NULL, 0}};
static const enum_value blend_enum[] = {
    {"mix", TR_BLEND_MIX}, {"add", TR_BLEND_ADD}, {"multiply", TR_BLEND_MULTIPLY}, {"subtract", TR_BLEND_SUBTRACT},
    {"screen", TR_BLEND_SCREEN}, {"divide", TR_BLEND_DIVIDE}, {"difference", TR_BLEND_DIFFERENCE},
    {"exclusion", TR_BLEND_EXCLUSION}, {"darken", TR_BLEND_DARKEN}, {"lighten", TR_BLEND_LIGHTEN},
    {"overlay", TR_BLEND_OVERLAY}, {"dodge", TR_BLEND_DODGE}, {"burn", TR_BLEND_BURN},
    {"soft_light", TR_BLEND_SOFT_LIGHT}, {"linear_light", TR_BLEND_LINEAR_LIGHT}, {"hue", TR_BLEND_HUE},
    {"saturation", TR_BLEND_SATURATION}, {"value", TR_BLEND_VALUE}, {"color", TR_BLEND_COLOR}, {NULL, 0}};
static const enum_value map_range_enum[] = {{"linear", TR_RANGE_LINEAR}, {"stepped", TR_RANGE_STEPPED},
                                            {"smoothstep", TR_RANGE_SMOOTHSTEP},
                                            {"smootherstep", TR_RANGE_SMOOTHERSTEP}, {NULL, 0}};
static const enum_value node_transform_enum[] = {{"point", TR_XFORM_POINT}, {"vector", TR_XFORM_VECTOR},
                                                 {"normal", TR_XFORM_NORMAL}, {NULL, 0}};
static const enum_value gradient_enum[] = {
    {"linear", TR_GRADIENT_LINEAR}, {"quadratic", TR_GRADIENT_QUADRATIC}, {"easing", TR_GRADIENT_EASING},
    {"diagonal", TR_GRADIENT_DIAGONAL}, {"radial", TR_GRADIENT_RADIAL},
    {"quadratic_sphere", TR_GRADIENT_QUADRATIC_SPHERE}, {"spherical", TR_GRADIENT_SPHERICAL}, {NULL, 0}};
static const enum_value wrap_enum[] = {{"repeat", TR_WRAP_REPEAT}, {"mirror", TR_WRAP_MIRROR}, {"clamp", TR_WRAP_CLAMP}, {NULL, 0}};
static const enum_value filter_enum[] = {{"bilinear", TR_FILTER_BILINEAR}, {"nearest", TR_FILTER_NEAREST}, {NULL, 0}};
static const enum_value distribution_enum[] = {{"ggx", TR_MF_GGX}, {"beckmann", TR_MF_BECKMANN}, {NULL, 0}};
static const enum_value fresnel_enum[] = {{"none", TR_FRESNEL_NONE}, {"schlick", TR_FRESNEL_SCHLICK},
                                          {"exact", TR_FRESNEL_EXACT}, {NULL, 0}};
static const enum_value light_enum[] = {{"point", TR_LIGHT_POINT}, {"spot", TR_LIGHT_SPOT},
                                        {"directional", TR_LIGHT_DIRECTIONAL}, {"rect", TR_LIGHT_RECT},
                                        {"sphere", TR_LIGHT_SPHERE}, {"projector", TR_LIGHT_PROJECTOR}, {NULL, 0}};
static const enum_value background_enum[] = {{"constant", TR_BG_CONSTANT}, {"sky", TR_BG_SKY}, {"envmap", TR_BG_ENVMAP}, {NULL, 0}};
static const enum_value layout_enum[] = {{"blender", TR_ENV_BLENDER}, {"mitsuba", TR_ENV_MITSUBA}, {NULL, 0}};
static const enum_value camera_enum[] = {{"perspective", TR_CAM_PERSPECTIVE}, {"orthographic", TR_CAM_ORTHOGRAPHIC},
                                         {"panoramic", TR_CAM_PANORAMIC}, {NULL, 0}};
static const enum_value panorama_enum[] = {{"equirectangular", TR_PANO_EQUIRECTANGULAR},
                                           {"equiangular_cubemap_face", TR_PANO_EQUIANGULAR_CUBEMAP_FACE},
                                           {"mirrorball", TR_PANO_MIRRORBALL},
                                           {"fisheye_equidistant", TR_PANO_FISHEYE_EQUIDISTANT},
                                           {"fisheye_equisolid", TR_PANO_FISHEYE_EQUISOLID},
                                           {"fisheye_lens_polynomial", TR_PANO_FISHEYE_LENS_POLYNOMIAL},
                                           {"central_cylindrical", TR_PANO_CENTRAL_CYLINDRICAL},
                                           {NULL, 0}};
static const enum_value aperture_enum[] = {{"disk", TR_APERTURE_DISK}, {"square", TR_APERTURE_SQUARE}, {NULL, 0}};
static const enum_value hf_source_enum[] = {{"grid", TR_HF_GRID}, {"fbm", TR_HF_FBM}, {"sines", TR_HF_SINES}, {NULL, 0}};
static const enum_value hf_method_enum[] = {{"fixed", TR_HF_FIXED}, {"adaptive", TR_HF_ADAPTIVE}, {"safe", TR_HF_SAFE}, {NULL, 0}};
static const enum_value march_enum[] = {{"sphere_tracing", TR_MARCH_SPHERE}, {"fixed_step", TR_MARCH_FIXED}, {NULL, 0}};
static const enum_value sdf_normal_enum[] = {{"central", TR_NORMAL_CENTRAL}, {"tetrahedral", TR_NORMAL_TETRAHEDRAL}, {NULL, 0}};
static const enum_value integrator_enum[] = {{"raycast", TR_INTEGRATOR_RAYCAST}, {"whitted", TR_INTEGRATOR_WHITTED},
                                             {"path", TR_INTEGRATOR_PATH}, {NULL, 0}};
static const struct {
    const char *name;
    const enum_value *values;
} enums[] = {{"shape", shape_enum}, {"material", material_enum}, {"texture", texture_enum}, {"wrap", wrap_enum},
             {"filter", filter_enum}, {"distribution", distribution_enum}, {"fresnel", fresnel_enum},
             {"light", light_enum}, {"background", background_enum}, {"envmap_layout", layout_enum},
             {"camera", camera_enum}, {"panorama", panorama_enum}, {"aperture", aperture_enum}, {"heightfield_source", hf_source_enum},
             {"heightfield_method", hf_method_enum}, {"sdf_method", march_enum}, {"sdf_normal", sdf_normal_enum},
             {"integrator", integrator_enum}, {"node_op", node_op_enum}, {"node_input", node_input_enum},
             {"math", math_enum}, {"vector_math", vector_math_enum}, {"blend", blend_enum},
             {"map_range", map_range_enum}, {"node_transform", node_transform_enum}, {"gradient", gradient_enum},
             {NULL, NULL}};

/* d[key] = value, value's reference stolen; -1 on error */
static int set_item(PyObject *d, const char *key, PyObject *value) {
    if (!value) return -1;
    int r = PyDict_SetItemString(d, key, value);
    Py_DECREF(value);
    return r;
}

static PyObject *records_dict(void) {
    PyObject *out = PyDict_New();
    for (int i = 0; out && records[i].name; ++i) {
        PyObject *fields = PyDict_New();
        for (const column *c = records[i].columns; fields && c->name; ++c)
            if (set_item(fields, c->name, Py_BuildValue("(ii)", c->column, c->width))) Py_CLEAR(fields);
        if (!fields || set_item(fields, "__width__", PyLong_FromLong(records[i].width)) ||
            set_item(out, records[i].name, fields))
            Py_CLEAR(out);
    }
    return out;
}

static PyObject *enums_dict(void) {
    PyObject *out = PyDict_New();
    for (int i = 0; out && enums[i].name; ++i) {
        PyObject *values = PyDict_New();
        for (const enum_value *v = enums[i].values; values && v->name; ++v)
            if (set_item(values, v->name, PyLong_FromLong(v->value))) Py_CLEAR(values);
        if (!values || set_item(out, enums[i].name, values)) Py_CLEAR(out);
    }
    return out;
}

PyMODINIT_FUNC PyInit__core(void) {
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    if (PyModule_AddFunctions(m, tr_probe_methods)) {
        Py_DECREF(m);
        return NULL;
    }
    PyObject *names = PyTuple_New(TR_PIXEL_KINDS);
    for (int i = 0; names && i < TR_PIXEL_KINDS; ++i) {
        PyObject *n = PyUnicode_FromString(pixel_filter_names[i]);
        if (!n || PyTuple_SetItem(names, i, n)) {
            Py_CLEAR(names);
            break;
        }
    }
    if (names && PyModule_AddObject(m, "PIXEL_FILTERS", names)) Py_CLEAR(names); /* stolen on success */
    PyObject *recs = records_dict(), *enum_names = recs ? enums_dict() : NULL;
    if (recs && PyModule_AddObject(m, "RECORDS", recs)) Py_CLEAR(recs);
    if (enum_names && PyModule_AddObject(m, "ENUMS", enum_names)) Py_CLEAR(enum_names);
    if (!names || !recs || !enum_names || PyModule_AddIntConstant(m, "FILM_CHANNELS", TR_FILM_CHANNELS) ||
        PyModule_AddIntConstant(m, "FILM_MAX_BORDER", TR_FILM_MAX_BORDER) ||
        PyModule_AddIntConstant(m, "LOBE_PASSES", TR_LOBE_PASSES)) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
