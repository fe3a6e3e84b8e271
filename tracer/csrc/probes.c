/* probes.c: the C core's test probes, one query at a time, for the tests and the validation
 * (tests/, validation/chi2.py, validation/stress.py, validation/bench_marching.py): the
 * lecture's optics (reflect, refract, Fresnel), the camera's rays, sphere tracing and height
 * field marching, the sampler's stratification, a light's and an environment's sampling and
 * pdfs, the light choice, a texture lookup, a BSDF's sample / eval / pdf, a pixel filter.  Each
 * probe calls the same core function the renderer calls; none is needed to render.
 */
#include "binding.h"
#include "rng.h"

static PyObject *py_filter_probe(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *spec, *xs, *out, *us = Py_None, *lohi = Py_None;
    if (!PyArg_ParseTuple(args, "OOO|OO", &spec, &xs, &out, &us, &lohi)) return NULL;
    tr_pixel_filter f;
    if (read_filter(spec, &f)) return NULL;
    buffer bx = {0}, bo = {0}, bu = {0}, bl = {0};
    int err = get_buffer(xs, &bx, 8, 0, 0, us != Py_None, "x");
    Py_ssize_t n = err ? 0 : n_items(&bx);
    if (!err) err = get_buffer(out, &bo, 8, n, 0, 1, "out");
    if (!err && us != Py_None) {
        /* sampling: x receives the offsets, out the weights */
        err = get_buffer(us, &bu, 8, n, 0, 0, "u");
        if (!err) err = get_buffer(lohi, &bl, 8, 2 * n, 0, 0, "lohi");
        if (!err) {
            tr_filter_table table;
            tr_filter_table_build(&table, &f);
            const double *u = bu.view.buf, *l = bl.view.buf;
            double *x = bx.view.buf, *w = bo.view.buf;
            for (Py_ssize_t i = 0; i < n; ++i) x[i] = tr_filter_table_sample(&table, u[i], l[2 * i], l[2 * i + 1], &w[i]);
        }
    } else if (!err) {
        const double *x = bx.view.buf;
        double *o = bo.view.buf;
        for (Py_ssize_t i = 0; i < n; ++i) o[i] = tr_pixel_filter_eval(&f, x[i]);
    }
    release(&bx);
    release(&bo);
    release(&bu);
    release(&bl);
    if (err) return NULL;
    return PyFloat_FromDouble(f.radius);
}

/* Scalar probes of the optics and the camera, for tests (no scene needed). */
static PyObject *py_reflect(PyObject *self, PyObject *args) {
    (void)self;
    double dx, dy, dz, nx, ny, nz;
    if (!PyArg_ParseTuple(args, "(ddd)(ddd)", &dx, &dy, &dz, &nx, &ny, &nz)) return NULL;
    vec3 r = tr_reflect(v3(dx, dy, dz), v3(nx, ny, nz));
    return Py_BuildValue("(ddd)", r.x, r.y, r.z);
}

static PyObject *py_refract(PyObject *self, PyObject *args) {
    (void)self;
    double dx, dy, dz, nx, ny, nz, eta;
    if (!PyArg_ParseTuple(args, "(ddd)(ddd)d", &dx, &dy, &dz, &nx, &ny, &nz, &eta)) return NULL;
    vec3 t;
    if (!tr_refract(v3(dx, dy, dz), v3(nx, ny, nz), eta, &t)) Py_RETURN_NONE;
    return Py_BuildValue("(ddd)", t.x, t.y, t.z);
}

static PyObject *py_sincos_turn(PyObject *self, PyObject *args) {
    (void)self;
    double u, sn, cs;
    if (!PyArg_ParseTuple(args, "d", &u)) return NULL;
    if (!(u >= 0.0 && u <= 1.0)) {
        PyErr_SetString(PyExc_ValueError, "sincos_turn: u must be in [0, 1]");
        return NULL;
    }
    tr_sincos_turn(u, &sn, &cs);
    return Py_BuildValue("(dd)", sn, cs);
}

static PyObject *py_fresnel(PyObject *self, PyObject *args) {
    (void)self;
    double cos_i, n1, n2;
    int exact;
    if (!PyArg_ParseTuple(args, "dddp", &cos_i, &n1, &n2, &exact)) return NULL;
    return PyFloat_FromDouble(exact ? tr_fresnel_dielectric(cos_i, n1, n2)
                                    : tr_fresnel_schlick(cos_i, n1, n2));
}

static PyObject *py_camera_ray(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *camera;
    double x, y, lu, lv;
    if (!PyArg_ParseTuple(args, "Odddd", &camera, &x, &y, &lu, &lv)) return NULL;
    tr_camera cam;
    if (read_camera(camera, &cam)) return NULL;
    tr_ray r = tr_camera_ray(&cam, x, y, lu, lv);
    return Py_BuildValue("((ddd)(ddd)d)", r.o.x, r.o.y, r.o.z, r.d.x, r.d.y, r.d.z, r.tmin);
}

/* sdf_march(ops, params, settings, o, d, t0, t1) -> (hit, t, evaluations) */
static PyObject *py_sdf_march(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *ops, *params, *set;
    double ox, oy, oz, dx, dy, dz, t0, t1;
    if (!PyArg_ParseTuple(args, "OOO(ddd)(ddd)dd", &ops, &params, &set, &ox, &oy, &oz, &dx, &dy, &dz,
                          &t0, &t1))
        return NULL;
    tr_sdf f;
    buffer bo = {0}, bp = {0};
    if (probe_sdf(ops, params, set, &f, &bo, &bp)) return NULL;
    double t = 0.0;
    int64_t evals = 0;
    int hit = tr_sdf_march(&f, v3(ox, oy, oz), v3(dx, dy, dz), t0, t1, 1, &t, &evals);
    release(&bo);
    release(&bp);
    return Py_BuildValue("(NdL)", PyBool_FromLong(hit), t, (long long)evals);
}

/* heightfield_march(grid_or_None, settings, rays (n, 8): o d t0 t1, out (n, 3)): marches each
 * ray (in the field's frame) and writes hit (0/1), t and the field evaluations it took; the
 * field (and its min-max pyramid) is set up once for all of them */
static PyObject *py_heightfield_march(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *grid, *set, *prays, *pout;
    if (!PyArg_ParseTuple(args, "OOOO", &grid, &set, &prays, &pout)) return NULL;
    buffer br = {0}, bo = {0};
    if (get_buffer(prays, &br, 8, 0, 8, 0, "rays")) return NULL;
    Py_ssize_t n = n_items(&br) / 8;
    if (get_buffer(pout, &bo, 8, 3 * n, 3, 1, "out")) {
        release(&br);
        return NULL;
    }
    tr_scene tmp;
    memset(&tmp, 0, sizeof tmp);
    PyObject *item = Py_BuildValue("[(OO)]", grid, set);
    int err = item ? fill_heightfields(&tmp, item) : -1;
    Py_XDECREF(item);
    if (!err) {
        const double *r = br.view.buf;
        double *out = bo.view.buf;
        for (Py_ssize_t i = 0; i < n; ++i, r += 8) {
            double t = 0.0;
            int64_t evals = 0;
            int hit = tr_heightfield_march(&tmp.heightfields[0], row3(r), row3(r + 3), r[6], r[7], 1, &t, &evals);
            out[3 * i] = hit;
            out[3 * i + 1] = hit ? t : HUGE_VAL;
            out[3 * i + 2] = (double)evals;
        }
    }
    tr_scene_free(&tmp);
    release(&br);
    release(&bo);
    if (err) return NULL;
    Py_RETURN_NONE;
}

/* The stratified sampler's 2-D numbers of one pixel (a test hook): for each of the count
 * samples, subcount points of dimension pair dim, as a render would draw them (the sample's
 * random stream from the seed, the pixel and the sample index, as render.c seeds it). */
static PyObject *py_stratified_2d(PyObject *self, PyObject *args) {
    (void)self;
    unsigned int count, subcount, dim;
    unsigned long long pixel, seed;
    int sobol = 0;
    if (!PyArg_ParseTuple(args, "IIIKK|p", &count, &subcount, &dim, &pixel, &seed, &sobol)) return NULL;
    if (count < 1 || subcount < 1 || (unsigned long long)count * subcount > (1u << 20)) {
        PyErr_SetString(PyExc_ValueError, "stratified_2d: count and subcount must be >= 1, their product <= 2^20");
        return NULL;
    }
    PyObject *out = PyList_New((Py_ssize_t)count * subcount);
    if (!out) return NULL;
    tr_sampler smp;
    tr_strata(count, &smp.nx, &smp.ny);
    smp.count = count;
    smp.inv_nx = 1.0 / smp.nx;
    smp.inv_ny = 1.0 / smp.ny;
    smp.inv_count = 1.0 / count;
    smp.pixel_key = tr_mix64(seed * 0x2545F4914F6CDD1Dull + pixel);
    smp.independent = 0;
    smp.sobol = sobol;
    for (unsigned int i = 0; i < count; ++i) {
        smp.rng = tr_rng_for_sample(seed, pixel, i);
        smp.index = i;
        for (unsigned int k = 0; k < subcount; ++k) {
            double u, v;
            tr_sampler_2d(&smp, dim, k, subcount, &u, &v);
            PyObject *t = Py_BuildValue("(dd)", u, v);
            if (!t) {
                Py_DECREF(out);
                return NULL;
            }
            PyList_SetItem(out, (Py_ssize_t)i * subcount + k, t);
        }
    }
    return out;
}

/* envmap_probe(scene, u (n, 2), wi_out (n, 3), pdf_out (n), at (m, 3), pdf_at_out (m)): the
 * environment's importance sampling (directions and their pdfs) and its pdf at given
 * directions, for the chi-square test; pdfs are 0 where the scene has no table. */
static PyObject *py_envmap_probe(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *cap, *pu, *pwi, *pp, *pa, *ppa;
    if (!PyArg_ParseTuple(args, "OOOOOO", &cap, &pu, &pwi, &pp, &pa, &ppa)) return NULL;
    tr_scene *s = scene_from(cap);
    if (!s) return NULL;
    buffer bu = {0}, bwi = {0}, bp = {0}, ba = {0}, bpa = {0};
    int err = get_buffer(pu, &bu, 8, 0, 2, 0, "u");
    Py_ssize_t n = err ? 0 : n_items(&bu) / 2;
    if (!err) err = get_buffer(pwi, &bwi, 8, 3 * n, 0, 1, "wi");
    if (!err) err = get_buffer(pp, &bp, 8, n, 0, 1, "pdf");
    if (!err) err = get_buffer(pa, &ba, 8, 0, 3, 0, "at");
    Py_ssize_t m = err ? 0 : n_items(&ba) / 3;
    if (!err) err = get_buffer(ppa, &bpa, 8, m, 0, 1, "pdf_at");
    if (!err) {
        const double *u = bu.view.buf, *a = ba.view.buf;
        double *wi = bwi.view.buf, *pdf = bp.view.buf, *pa_out = bpa.view.buf;
        for (Py_ssize_t i = 0; i < n; ++i) {
            vec3 d = v3(0, 0, 0);
            double q = 0.0;
            if (!tr_envmap_sample(s, u[2 * i], u[2 * i + 1], &d, &q)) q = 0.0;
            wi[3 * i] = d.x;
            wi[3 * i + 1] = d.y;
            wi[3 * i + 2] = d.z;
            pdf[i] = q;
        }
        for (Py_ssize_t i = 0; i < m; ++i) pa_out[i] = tr_envmap_pdf(s, v3_normalize(row3(a + 3 * i)));
    }
    release(&bu);
    release(&bwi);
    release(&bp);
    release(&ba);
    release(&bpa);
    if (err) return NULL;
    Py_RETURN_NONE;
}

/* light_probe(scene, p, u (n, 3), wi_out (n, 3), pdf_out (n), L_out (n, 3), at (m, 3), pdf_at_out (m)):
 * the path tracer's light sampling at the point p, the choice of light included (pdf -1 marks a
 * delta light, 0 no sample), and the density with which it draws each direction of `at`: that
 * of the emitter whose front the ray from p meets first (tr_area_pdf) or of the environment it
 * escapes to; for the chi-square tests of light sampling. */
static PyObject *py_light_probe(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *cap, *pu, *pwi, *pp, *pl, *pa, *ppa;
    double px, py, pz;
    vec3 nrm = v3(0, 0, 0); /* the shading normal the light choice bounds by (none: zero) */
    if (!PyArg_ParseTuple(args, "O(ddd)OOOOOO|(ddd)", &cap, &px, &py, &pz, &pu, &pwi, &pp, &pl, &pa, &ppa, &nrm.x,
                          &nrm.y, &nrm.z))
        return NULL;
    tr_scene *s = scene_from(cap);
    if (!s) return NULL;
    buffer bu = {0}, bwi = {0}, bp = {0}, bl = {0}, ba = {0}, bpa = {0};
    int err = get_buffer(pu, &bu, 8, 0, 3, 0, "u");
    Py_ssize_t n = err ? 0 : n_items(&bu) / 3;
    if (!err) err = get_buffer(pwi, &bwi, 8, 3 * n, 0, 1, "wi");
    if (!err) err = get_buffer(pp, &bp, 8, n, 0, 1, "pdf");
    if (!err) err = get_buffer(pl, &bl, 8, 3 * n, 0, 1, "L");
    if (!err) err = get_buffer(pa, &ba, 8, 0, 3, 0, "at");
    Py_ssize_t m = err ? 0 : n_items(&ba) / 3;
    if (!err) err = get_buffer(ppa, &bpa, 8, m, 0, 1, "pdf_at");
    if (!err) {
        vec3 p = v3(px, py, pz);
        const double *u = bu.view.buf, *a = ba.view.buf;
        double *wi = bwi.view.buf, *pdf = bp.view.buf, *L = bl.view.buf, *pa_out = bpa.view.buf;
        for (Py_ssize_t i = 0; i < n; ++i) {
            tr_emitter_sample es;
            memset(&es, 0, sizeof es);
            int ok = tr_emitter_sample_at(s, p, nrm, u[3 * i], u[3 * i + 1], u[3 * i + 2], &es);
            wi[3 * i] = es.wi.x;
            wi[3 * i + 1] = es.wi.y;
            wi[3 * i + 2] = es.wi.z;
            L[3 * i] = es.L.x;
            L[3 * i + 1] = es.L.y;
            L[3 * i + 2] = es.L.z;
            pdf[i] = !ok ? 0.0 : (es.delta ? -1.0 : es.pdf);
        }
        for (Py_ssize_t i = 0; i < m; ++i) {
            tr_ray r;
            r.o = p;
            r.d = v3_normalize(row3(a + 3 * i));
            r.tmin = 0.0;
            r.tmax = TR_INF;
            tr_hit hit;
            if (tr_intersect(s, &r, &hit))
                pa_out[i] = v3_dot(hit.ng, r.d) < 0.0 ? tr_area_pdf(s, &hit, p, nrm) : 0.0;
            else
                pa_out[i] = tr_environment_pdf(s, p, nrm, r.d);
        }
    }
    release(&bu);
    release(&bwi);
    release(&bp);
    release(&bl);
    release(&ba);
    release(&bpa);
    if (err) return NULL;
    Py_RETURN_NONE;
}

/* [f(s, p, n, k) for each light k of the n_sampled] for the arguments (scene, p[, n]) */
static PyObject *per_light(PyObject *args, double (*f)(const tr_scene *, vec3, vec3, int32_t)) {
    PyObject *cap;
    double px, py, pz;
    vec3 nrm = v3(0, 0, 0);
    if (!PyArg_ParseTuple(args, "O(ddd)|(ddd)", &cap, &px, &py, &pz, &nrm.x, &nrm.y, &nrm.z)) return NULL;
    tr_scene *s = scene_from(cap);
    if (!s) return NULL;
    double *w = malloc(sizeof(double) * (size_t)(s->n_sampled > 0 ? s->n_sampled : 1));
    if (!w) return PyErr_NoMemory();
    for (int32_t k = 0; k < s->n_sampled; ++k) w[k] = f(s, v3(px, py, pz), nrm, k);
    PyObject *out = float_list(w, s->n_sampled);
    free(w);
    return out;
}

static double importance_of(const tr_scene *s, vec3 p, vec3 n, int32_t k) {
    return s->light_pmf[k] > 0.0 ? tr_light_importance(&s->light_bounds[k], p, n) : 0.0;
}

/* light_choice(scene, p[, n]) -> [probability of each light], in sampling order: the path
 * tracer's choice of light at p (tr_light_choice), for the tests. */
static PyObject *py_light_choice(PyObject *self, PyObject *args) {
    (void)self;
    return per_light(args, tr_light_choice);
}

/* light_importance(scene, p[, n]) -> [the choice's weight of each light at p]
 * (tr_light_importance), for the tests of the light tree's bounds. */
static PyObject *py_light_importance(PyObject *self, PyObject *args) {
    (void)self;
    return per_light(args, importance_of);
}

/* light_pick(scene, p, u (n), k_out (n), prob_out (n)[, normal]) -> None: the light choice at p
 * for each u (tr_light_pick: the index as a double, -1 none; its probability), for the tests. */
static PyObject *py_light_pick(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *cap, *pu, *pk, *pp;
    double px, py, pz;
    vec3 nrm = v3(0, 0, 0);
    if (!PyArg_ParseTuple(args, "O(ddd)OOO|(ddd)", &cap, &px, &py, &pz, &pu, &pk, &pp, &nrm.x, &nrm.y, &nrm.z))
        return NULL;
    tr_scene *s = scene_from(cap);
    if (!s) return NULL;
    buffer bu = {0}, bk = {0}, bp = {0};
    int err = get_buffer(pu, &bu, 8, 0, 0, 0, "u");
    Py_ssize_t n = err ? 0 : n_items(&bu);
    if (!err) err = get_buffer(pk, &bk, 8, n, 0, 1, "k");
    if (!err) err = get_buffer(pp, &bp, 8, n, 0, 1, "prob");
    if (!err) {
        const double *u = bu.view.buf;
        double *k = bk.view.buf, *prob = bp.view.buf;
        for (Py_ssize_t i = 0; i < n; ++i) {
            double u_re, pr = 0.0;
            int32_t j = tr_light_pick(s, v3(px, py, pz), nrm, u[i], &u_re, &pr);
            k[i] = j;
            prob[i] = j < 0 ? 0.0 : pr;
        }
    }
    release(&bu);
    release(&bk);
    release(&bp);
    if (err) return NULL;
    Py_RETURN_NONE;
}

/* texture_probe(textures_row, pixels (h, w, 3) float32, uv (n, 2), out (n, 3)): one texture
 * evaluated at given texture coordinates, for the tests of its conventions (wrap, filter). */
static PyObject *py_texture_probe(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *trow, *px, *puv, *pout;
    int width, height;
    if (!PyArg_ParseTuple(args, "OOiiOO", &trow, &px, &width, &height, &puv, &pout)) return NULL;
    buffer bt = {0}, bp = {0}, bu = {0}, bo = {0};
    int err = get_buffer(trow, &bt, 8, K_TEXTURE, 0, 0, "texture");
    if (!err && (width < 1 || height < 1)) {
        PyErr_SetString(PyExc_ValueError, "texture_probe: the image must have pixels");
        err = -1;
    }
    if (!err) err = get_buffer(px, &bp, 4, 3 * (Py_ssize_t)width * height, 0, 0, "pixels");
    if (!err) err = get_buffer(puv, &bu, 8, 0, 2, 0, "uv");
    Py_ssize_t n = err ? 0 : n_items(&bu) / 2;
    if (!err) err = get_buffer(pout, &bo, 8, 3 * n, 0, 1, "out");
    tr_texture t;
    memset(&t, 0, sizeof t);
    if (!err) {
        double r[K_TEXTURE];
        memcpy(r, bt.view.buf, sizeof r);
        r[TR_COL(TEXTURE, image)] = 0; /* the one image passed */
        err = texture_from_row(r, &t, 1, 0);
    }
    if (!err) {
        tr_image img = {bp.view.buf, width, height};
        tr_scene sc;
        memset(&sc, 0, sizeof sc);
        sc.textures = &t;
        sc.n_textures = 1;
        sc.images = &img;
        sc.n_images = 1;
        const double *uv = bu.view.buf;
        double *o = bo.view.buf;
        for (Py_ssize_t i = 0; i < n; ++i) {
            put3(o + 3 * i, tr_texture_eval(&sc, 0, uv[2 * i], uv[2 * i + 1]));
        }
    }
    release(&bt);
    release(&bp);
    release(&bu);
    release(&bo);
    if (err) return NULL;
    Py_RETURN_NONE;
}

/* surface_texture_probe(scene, object, p (n, 3), ns (n, 3), uv (n, 2), out (n, 3)): the colour
 * texture of an object's material at given hit points of it (position, shading normal, uv), for
 * the tests of the node programs (nodes.c) and of anything a texture reads off the hit. */
static PyObject *py_surface_texture_probe(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *cap, *pp, *pn, *puv, *pout;
    int object;
    if (!PyArg_ParseTuple(args, "OiOOOO", &cap, &object, &pp, &pn, &puv, &pout)) return NULL;
    const tr_scene *s = scene_from(cap);
    if (!s) return NULL;
    if (object < 0 || object >= s->n_objects) {
        PyErr_SetString(PyExc_ValueError, "surface_texture_probe: no such object");
        return NULL;
    }
    buffer bp = {0}, bn = {0}, bu = {0}, bo = {0};
    int err = get_buffer(pp, &bp, 8, 0, 3, 0, "p");
    Py_ssize_t n = err ? 0 : n_items(&bp) / 3;
    if (!err) err = get_buffer(pn, &bn, 8, 3 * n, 0, 0, "ns");
    if (!err) err = get_buffer(puv, &bu, 8, 2 * n, 0, 0, "uv");
    if (!err) err = get_buffer(pout, &bo, 8, 3 * n, 0, 1, "out");
    if (!err) {
        int32_t t = s->materials[s->objects[object].material].color_texture;
        const double *P = bp.view.buf, *N = bn.view.buf, *UV = bu.view.buf;
        double *o = bo.view.buf;
        for (Py_ssize_t i = 0; i < n; ++i) {
            tr_hit h;
            memset(&h, 0, sizeof h);
            h.p = v3(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
            h.ns = h.ng = v3(N[3 * i], N[3 * i + 1], N[3 * i + 2]);
            h.dir = v3_scale(h.ns, -1.0); /* seen head-on, from the side the normal faces */
            h.u = UV[2 * i];
            h.v = UV[2 * i + 1];
            h.object = object;
            h.prim = -1;
            put3(o + 3 * i, tr_texture_eval_hit(s, t, &h));
        }
    }
    release(&bp);
    release(&bn);
    release(&bu);
    release(&bo);
    if (err) return NULL;
    Py_RETURN_NONE;
}

/* bsdf_probe(materials_row, textures (k, K_TEXTURE), wo, u (n,3), wi_out (n,3), weight_out (n,3), pdf_out (n),
 *            eval_at (m,3), eval_out (m,3), pdf_at_out (m)[, estimator_off, cached]): samples and
 * densities of one material at a hit with normal +z, for the chi-square tests; cached: every
 * query shares one shading point's closure cache (bsdf.h), as the path tracer's do. */
static PyObject *py_bsdf_probe(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *mrow, *trow, *pu, *pwi, *pw, *pp, *pe, *peo, *ppo;
    double wx, wy, wz;
    int estimator_off = 0, cached = 0;
    if (!PyArg_ParseTuple(args, "OO(ddd)OOOOOOO|ip", &mrow, &trow, &wx, &wy, &wz, &pu, &pwi, &pw, &pp, &pe, &peo, &ppo,
                          &estimator_off, &cached))
        return NULL;
    buffer bm = {0}, bt = {0}, bu = {0}, bwi = {0}, bw = {0}, bp = {0}, be = {0}, beo = {0}, bpo = {0};
    int err = get_buffer(mrow, &bm, 8, K_MATERIAL, 0, 0, "material");
    if (!err) err = get_buffer(trow, &bt, 8, 0, K_TEXTURE, 0, "textures");
    if (!err) err = get_buffer(pu, &bu, 8, 0, 3, 0, "u");
    Py_ssize_t n = err ? 0 : n_items(&bu) / 3;
    if (!err) err = get_buffer(pwi, &bwi, 8, 3 * n, 0, 1, "wi");
    if (!err) err = get_buffer(pw, &bw, 8, 3 * n, 0, 1, "weight");
    if (!err) err = get_buffer(pp, &bp, 8, n, 0, 1, "pdf");
    if (!err) err = get_buffer(pe, &be, 8, 0, 3, 0, "eval_at");
    Py_ssize_t m = err ? 0 : n_items(&be) / 3;
    if (!err) err = get_buffer(peo, &beo, 8, 3 * m, 0, 1, "eval_out");
    if (!err) err = get_buffer(ppo, &bpo, 8, m, 0, 1, "pdf_at_out");
    if (!err) {
        const double *r = bm.view.buf;
        int32_t nt = (int32_t)(n_items(&bt) / K_TEXTURE);
        tr_material mat;
        memset(&mat, 0, sizeof mat);
        tr_texture *tex = calloc((size_t)(nt > 0 ? nt : 1), sizeof *tex);
        if (!tex) {
            PyErr_NoMemory();
            err = -1;
        }
        for (int32_t k = 0; !err && k < nt; ++k) err = texture_from_row((const double *)bt.view.buf + (size_t)k * K_TEXTURE, &tex[k], 0, k);
        if (!err) err = material_from_row(r, &mat, nt, 0);
        if (!err && (mat.type < TR_MAT_DIFFUSE || mat.type == TR_MAT_BLEND || mat.type >= TR_MAT_COUNT)) {
            PyErr_SetString(PyExc_ValueError, "bsdf_probe: one physically based, unblended material");
            err = -1;
        }
        mat.mf_dcos = (estimator_off & TR_EST_VISIBLE) != 0;
        if (!err && tr_material_commit(&mat, NULL, 0) != TR_OK) {
            PyErr_NoMemory();
            err = -1;
        }
        tr_scene sc;
        memset(&sc, 0, sizeof sc);
        sc.estimator_off = estimator_off;
        sc.textures = tex;
        sc.n_textures = nt;
        tr_hit hit;
        memset(&hit, 0, sizeof hit);
        hit.ng = hit.ns = v3(0, 0, 1);
        tr_shading shading;
        tr_shading_reset(&shading);
        if (cached) hit.shading = &shading;
        vec3 wo = v3_normalize(v3(wx, wy, wz));
        const double *u = bu.view.buf, *ea = be.view.buf;
        double *wi = bwi.view.buf, *w = bw.view.buf, *pdf = bp.view.buf, *eo = beo.view.buf, *po = bpo.view.buf;
        for (Py_ssize_t i = 0; !err && i < n; ++i) {
            tr_bsdf_sample bs;
            if (tr_bsdf_draw(&sc, &mat, &hit, wo, u[3 * i], u[3 * i + 1], u[3 * i + 2], &bs)) {
                wi[3 * i] = bs.wi.x;
                wi[3 * i + 1] = bs.wi.y;
                wi[3 * i + 2] = bs.wi.z;
                w[3 * i] = bs.weight.x;
                w[3 * i + 1] = bs.weight.y;
                w[3 * i + 2] = bs.weight.z;
                pdf[i] = bs.delta ? -1.0 : bs.pdf;
            } else {
                wi[3 * i] = wi[3 * i + 1] = wi[3 * i + 2] = 0.0;
                w[3 * i] = w[3 * i + 1] = w[3 * i + 2] = 0.0;
                pdf[i] = 0.0;
            }
        }
        for (Py_ssize_t i = 0; !err && i < m; ++i) {
            vec3 d = row3(ea + 3 * i);
            vec3 f = tr_bsdf_eval(&sc, &mat, &hit, wo, d);
            eo[3 * i] = f.x;
            eo[3 * i + 1] = f.y;
            eo[3 * i + 2] = f.z;
            po[i] = tr_bsdf_pdf(&sc, &mat, &hit, wo, d);
        }
        tr_material_free(&mat);
        free(tex);
    }
    release(&bm);
    release(&bt);
    release(&bu);
    release(&bwi);
    release(&bw);
    release(&bp);
    release(&be);
    release(&beo);
    release(&bpo);
    if (err) return NULL;
    Py_RETURN_NONE;
}

/* closure_cache_probe([(material, mu, back), ...]) -> [fresh, ...]: one shading point's closure
 * cache (bsdf.h) asked for each key in turn (material: a small index standing for a material);
 * fresh 1 where the caller would compute the closure, 0 where the cache holds it. */
static PyObject *py_closure_cache_probe(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *keys;
    if (!PyArg_ParseTuple(args, "O", &keys)) return NULL;
    Py_ssize_t n = PySequence_Size(keys);
    if (n < 0) return NULL;
    static const char materials[8] = {0};
    tr_hit hit;
    memset(&hit, 0, sizeof hit);
    tr_shading shading;
    tr_shading_reset(&shading);
    hit.shading = &shading;
    PyObject *out = PyList_New(n);
    for (Py_ssize_t i = 0; out && i < n; ++i) {
        PyObject *k = PySequence_GetItem(keys, i);
        int mat = 0, back = 0, fresh = 0;
        double mu = 0.0;
        int ok = k && PyArg_ParseTuple(k, "idp", &mat, &mu, &back);
        Py_XDECREF(k);
        if (ok && (mat < 0 || mat >= 8)) {
            PyErr_SetString(PyExc_ValueError, "closure_cache_probe: material index in [0, 8)");
            ok = 0;
        }
        if (!ok) {
            Py_CLEAR(out);
            break;
        }
        if (!tr_closure_slot_for(&hit, &materials[mat], mu, back, &fresh)) fresh = -1;
        PyList_SetItem(out, i, PyLong_FromLong(fresh));
    }
    return out;
}

/* kinds() -> {"material": {type: name}, "light": {type: name}, "shape": {type: name}}: what the
 * dispatch tables (bsdf.c, light.c, shape.c) register for each type number up to 63 (a test holds
 * them to the scene format's enums) */
static PyObject *py_kinds(PyObject *self, PyObject *args) {
    (void)self, (void)args;
    PyObject *mats = PyDict_New(), *lights = PyDict_New(), *shapes = PyDict_New();
    for (int32_t type = 0; shapes && type < 64; ++type) {
        tr_object o;
        memset(&o, 0, sizeof o);
        o.type = type;
        const tr_shape_kind *sk = tr_shape_kind_of(&o);
        PyObject *key = PyLong_FromLong(type), *name = sk ? PyUnicode_FromString(sk->name) : NULL;
        if (!key || (sk && (!name || PyDict_SetItem(shapes, key, name) < 0))) Py_CLEAR(shapes);
        Py_XDECREF(key);
        Py_XDECREF(name);
    }
    for (int32_t type = 0; mats && lights && type < 64; ++type) {
        tr_material m;
        memset(&m, 0, sizeof m);
        m.type = type;
        const tr_bsdf_kind *bk = tr_bsdf_kind_of(&m);
        tr_light l;
        memset(&l, 0, sizeof l);
        l.type = type;
        const tr_light_kind *lk = tr_light_kind_of(&l);
        PyObject *key = PyLong_FromLong(type), *a = bk ? PyUnicode_FromString(bk->name) : NULL,
                 *b = lk ? PyUnicode_FromString(lk->name) : NULL;
        if (!key || (bk && (!a || PyDict_SetItem(mats, key, a) < 0)) || (lk && (!b || PyDict_SetItem(lights, key, b) < 0))) {
            Py_CLEAR(mats);
        }
        Py_XDECREF(key);
        Py_XDECREF(a);
        Py_XDECREF(b);
    }
    PyObject *out = mats && lights && shapes
                        ? Py_BuildValue("{sOsOsO}", "material", mats, "light", lights, "shape", shapes)
                        : NULL;
    Py_XDECREF(mats);
    Py_XDECREF(lights);
    Py_XDECREF(shapes);
    return out;
}

PyMethodDef tr_probe_methods[] = {
    {"kinds", py_kinds, METH_NOARGS, "kinds() -> {'material': {type: name}, 'light': {type: name}, 'shape': {type: name}} as the dispatch tables register them"},
    {"closure_cache_probe", py_closure_cache_probe, METH_VARARGS,
     "closure_cache_probe([(material, mu, back)]) -> [fresh]: one shading point's closure cache asked in turn"},
    {"reflect", py_reflect, METH_VARARGS, "reflect(d, n) -> mirror direction"},
    {"refract", py_refract, METH_VARARGS, "refract(d, n, eta) -> direction, or None at total internal reflection"},
    {"fresnel", py_fresnel, METH_VARARGS, "fresnel(cos_i, n1, n2, exact) -> reflectance"},
    {"sincos_turn", py_sincos_turn, METH_VARARGS, "sincos_turn(u) -> (sin 2 pi u, cos 2 pi u), u in [0, 1]"},
    {"sdf_march", py_sdf_march, METH_VARARGS, "sdf_march(ops, params, settings, o, d, t0, t1) -> (hit, t, evals)"},
    {"heightfield_march", py_heightfield_march, METH_VARARGS,
     "heightfield_march(grid, settings, rays (n, 8): o d t0 t1, out (n, 3): hit t evals)"},
    {"stratified_2d", py_stratified_2d, METH_VARARGS,
     "stratified_2d(count, subcount, dim, pixel, seed) -> [(u, v)] of one pixel's samples"},
    {"envmap_probe", py_envmap_probe, METH_VARARGS, "envmap_probe(scene, u, wi, pdf, at, pdf_at)"},
    {"light_probe", py_light_probe, METH_VARARGS, "light_probe(scene, p, u, wi, pdf, L, at, pdf_at[, n]): n the shading normal the choice bounds by"},
    {"light_pick", py_light_pick, METH_VARARGS, "light_pick(scene, p, u, k, prob[, n]): the light chosen by each u"},
    {"light_importance", py_light_importance, METH_VARARGS, "light_importance(scene, p[, n]) -> each light's weight at p"},
    {"light_choice", py_light_choice, METH_VARARGS, "light_choice(scene, p[, n]) -> probability of each light at p (n: as light_probe)"},
    {"texture_probe", py_texture_probe, METH_VARARGS, "texture_probe(texture, pixels, width, height, uv, out)"},
    {"surface_texture_probe", py_surface_texture_probe, METH_VARARGS,
     "surface_texture_probe(scene, object, p, ns, uv, out): an object's colour texture at given hit points"},
    {"bsdf_probe", py_bsdf_probe, METH_VARARGS,
     "bsdf_probe(material, textures, wo, u, wi, weight, pdf, at, f, pdf_at[, estimator_off, cached])"},
    {"camera_ray", py_camera_ray, METH_VARARGS, "camera_ray(camera, x, y, lens_u, lens_v) -> (o, d, tmin)"},
    {"filter_probe", py_filter_probe, METH_VARARGS,
     "filter_probe((kind, splat, radius, a, b), x, out[, u, lohi]) -> radius: out = f(x); with u and lohi "
     "((n, 2): the interval), filter importance sampling's offsets into x and weights f/p into out"},
    {NULL, NULL, 0, NULL}};
