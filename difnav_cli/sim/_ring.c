/* The simulator's two hot loops in C (optional: the numpy paths in raycast.py, grid.py and
 * sonar_model.py run without it and are the references this file must equal bit for bit).
 *
 * 1. edt(occ, h, w, out): the exact Euclidean distance transform (cells, centre to centre) of an
 *    occupancy grid, Meijster et al. (2000): a column pass, then per row the lower envelope of the
 *    parabolas (x - i)^2 + g(i)^2 in integer arithmetic. O(cells), where grid.distance_transform
 *    in numpy loops over every horizontal offset (O(cells x width): minutes on a 4 M-cell map).
 *    The squared distances are exact integers and sqrt is correctly rounded, so the result is
 *    the numpy one bit for bit.
 * 2. Ring: the sonar rays, marched along the clearance map (the EDT in metres, negative in
 *    obstacles; see raycast.py for why a step of D - sqrt(2) cells can never pass an obstacle).
 *    A ray sphere-steps through open space and walks the cells (Amanatides-Woo) once it is within
 *    ~2.4 cells of an obstacle; its range is the closed-form crossing of the face it enters, so
 *    it is the exact grid ray cast whatever the path taken.
 *
 * Why C: the ring read is the simulation's innermost call (80 rays a step) and the batched read is
 * for localisation (millions of rays a second); as numpy each march step is a dozen array calls.
 * numba would do the same but costs a 200 MB install and ~65 MB resident on import.
 *
 * Same bits as numpy: the same IEEE double operations in the same order (built with
 * -ffp-contract=off so no multiply-add is fused), truncation to an index as numpy's astype(intp),
 * the least ray per cone, then noise, then clip (lower bound first).
 *
 * Memory safety: every buffer's size is checked against the grid it claims; a ray reads a cell only
 * after checking it lies on the grid, so no index can leave its buffer whatever the caller passes.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

/* A step shorter than this (cells) is taken cell by cell instead (see raycast.py: SPHERE_MIN). */
#define SPHERE_MIN 1.0
/* Normal code of a cell with no surface orientation (always echoes). */
#define NO_NORMAL 255

/* A C-contiguous buffer of `count` items of the struct format `fmt`; 'q' accepts 'l' and 'q' of 8 bytes,
 * '?' accepts '?' and 'B'. writable: request a writable buffer. */
static int get_buf(PyObject *obj, Py_buffer *view, const char *name, char fmt, Py_ssize_t itemsize,
                   Py_ssize_t count, int writable) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0) return -1;
    const char *f = view->format ? view->format : "B";
    if (*f == '<' || *f == '=' || *f == '@') f++;
    int ok = view->itemsize == itemsize && f[0] != '\0' && f[1] == '\0' &&
             (f[0] == fmt || (fmt == 'q' && (f[0] == 'l' || f[0] == 'q') && itemsize == 8) ||
              (fmt == '?' && f[0] == 'B'));
    if (!ok || (count >= 0 && view->len / itemsize != count)) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd C-contiguous items of format '%c' (%zd bytes), got format '%s', %zd bytes",
                     name, count, fmt, itemsize, view->format ? view->format : "B", view->len);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* ---------------------------------------------------------------- exact EDT (Meijster) ---------- */

static inline int64_t floordiv(int64_t a, int64_t b) { /* b > 0 */
    int64_t q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}

/* edt(occ, h, w, out): occ bool (h*w), out float64 (h*w) receives the distance in cells from each cell
 * centre to the nearest occupied cell centre; h + w + 1 everywhere if nothing is occupied (as numpy). */
static PyObject *edt(PyObject *mod, PyObject *args) {
    PyObject *oo, *oout;
    Py_ssize_t h, w;
    if (!PyArg_ParseTuple(args, "OnnO", &oo, &h, &w, &oout)) return NULL;
    if (h <= 0 || w <= 0 || h > (1 << 24) || w > (1 << 24)) {
        PyErr_SetString(PyExc_ValueError, "edt: h and w must be in [1, 2^24]");
        return NULL;
    }
    Py_buffer occ, out;
    if (get_buf(oo, &occ, "occ", '?', 1, h * w, 0) < 0) return NULL;
    if (get_buf(oout, &out, "out", 'd', 8, h * w, 1) < 0) { PyBuffer_Release(&occ); return NULL; }
    const unsigned char *o = (const unsigned char *)occ.buf;
    double *d = (double *)out.buf;
    const int64_t inf = (int64_t)h + (int64_t)w + 1;
    int32_t *g = (int32_t *)malloc(sizeof(int32_t) * (size_t)(h * w));
    Py_ssize_t *s = (Py_ssize_t *)malloc(sizeof(Py_ssize_t) * (size_t)w);
    Py_ssize_t *t = (Py_ssize_t *)malloc(sizeof(Py_ssize_t) * (size_t)w);
    if (!g || !s || !t) {
        free(g); free(s); free(t);
        PyBuffer_Release(&occ); PyBuffer_Release(&out);
        return PyErr_NoMemory();
    }
    Py_BEGIN_ALLOW_THREADS
    /* column pass: g = distance to the nearest occupied cell in the same column, capped at inf */
    for (Py_ssize_t x = 0; x < w; x++) {
        int64_t run = o[x] ? 0 : inf;
        g[x] = (int32_t)run;
        for (Py_ssize_t y = 1; y < h; y++) {
            run = o[y * w + x] ? 0 : (run + 1 < inf ? run + 1 : inf);
            g[y * w + x] = (int32_t)run;
        }
        for (Py_ssize_t y = h - 2; y >= 0; y--)
            if (g[(y + 1) * w + x] < g[y * w + x]) g[y * w + x] = g[(y + 1) * w + x] + 1;
    }
    /* row pass: lower envelope of the parabolas f_i(x) = (x - i)^2 + g(i)^2 */
    for (Py_ssize_t y = 0; y < h; y++) {
        const int32_t *gr = g + y * w;
        Py_ssize_t q = 0;
        s[0] = 0;
        t[0] = 0;
        for (Py_ssize_t u = 1; u < w; u++) {
            int64_t gu = gr[u];
            while (q >= 0) {
                int64_t a = t[q] - s[q], b = t[q] - u, gs = gr[s[q]];
                if (a * a + gs * gs <= b * b + gu * gu) break;
                q--;
            }
            if (q < 0) {
                q = 0;
                s[0] = u;
            } else {
                int64_t i = s[q], gi = gr[i];
                int64_t sep = 1 + floordiv((int64_t)u * u - i * i + gu * gu - gi * gi, 2 * ((int64_t)u - i));
                if (sep < w) {
                    q++;
                    s[q] = u;
                    t[q] = (Py_ssize_t)sep;
                }
            }
        }
        for (Py_ssize_t u = w - 1; u >= 0; u--) {
            int64_t a = u - s[q], gs = gr[s[q]];
            double v = sqrt((double)(a * a + gs * gs));
            d[y * w + u] = v < (double)inf ? v : (double)inf;
            if (u == t[q]) q--;
        }
    }
    Py_END_ALLOW_THREADS
    free(g); free(s); free(t);
    PyBuffer_Release(&occ);
    PyBuffer_Release(&out);
    Py_RETURN_NONE;
}

/* ---------------------------------------------------------------- the ray march ----------------- */

typedef struct {
    const double *f;   /* clearance map (m), h*w, negative in obstacles */
    Py_ssize_t w, h;
    double inv_res, reach;
    double bias; /* safe step (cells) = clearance * inv_res + bias (raycast.py: STEP_BIAS) */
} Field;

/* The first occupied cell met by the ray o + t u (cells; |u| = 1) within t <= reach: returns t (cells)
 * at the face it enters (0 if o is in an obstacle) and sets *cell to its flat index, or returns
 * INFINITY (no obstacle within reach, or the ray leaves the grid first) with *cell = -1.
 * raycast.march is the numpy form of this function, operation for operation. */
static double march(const Field *F, double ox, double oy, double ux, double uy, int64_t *cell) {
    const Py_ssize_t w = F->w, h = F->h;
    const double dw = (double)w, dh = (double)h, inv_res = F->inv_res, reach = F->reach, bias = F->bias;
    const double *f = F->f;
    *cell = -1;
    if (!(ox >= 0.0 && ox < dw && oy >= 0.0 && oy < dh)) return INFINITY;
    Py_ssize_t ix = (Py_ssize_t)ox, iy = (Py_ssize_t)oy;
    double v = f[iy * w + ix];
    if (v < 0.0) { *cell = iy * w + ix; return 0.0; }
    const int xfix = ux == 0.0, yfix = uy == 0.0;
    const Py_ssize_t sx = ux > 0.0 ? 1 : -1, sy = uy > 0.0 ? 1 : -1;
    const double bx = ux > 0.0 ? 1.0 : 0.0, by = uy > 0.0 ? 1.0 : 0.0;
    const double rx = 1.0 / ux, ry = 1.0 / uy;
    double t = 0.0;
    for (;;) {
        double s = v * inv_res + bias;
        if (s >= SPHERE_MIN) { /* open space: a step that cannot reach any obstacle */
            t = t + s;
            if (t > reach) return INFINITY;
            double px = ox + t * ux, py = oy + t * uy;
            if (!(px >= 0.0 && px < dw && py >= 0.0 && py < dh)) return INFINITY;
            ix = (Py_ssize_t)px;
            iy = (Py_ssize_t)py;
        } else { /* near an obstacle: to the next cell */
            double tx = xfix ? INFINITY : (((double)ix + bx) - ox) * rx;
            double ty = yfix ? INFINITY : (((double)iy + by) - oy) * ry;
            if (tx < ty) { t = tx; ix += sx; } else { t = ty; iy += sy; }
            if (t > reach) return INFINITY;
            if (!(ix >= 0 && ix < w && iy >= 0 && iy < h)) return INFINITY;
        }
        v = f[iy * w + ix];
        if (v < 0.0) { *cell = iy * w + ix; return t; }
    }
}

typedef struct {
    PyObject_HEAD
    Py_buffer field, codes, ntab, geom;
    int have[4];
    Field F;
    Py_ssize_t rays, n_sonars;
    double res, lo, hi, cos_spec; /* cos_spec < 0: no specular loss */
} Ring;

static const char *BUF_NAMES[4] = {"field", "codes", "normals", "geom"};

static void Ring_dealloc(Ring *self) {
    Py_buffer *bufs[4] = {&self->field, &self->codes, &self->ntab, &self->geom};
    for (int i = 0; i < 4; i++)
        if (self->have[i]) PyBuffer_Release(bufs[i]);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* Ring(field, codes, normals, geom, width, height, rays, n_sonars, res, reach, lo, hi, cos_spec, bias)
 * field: float64 (height * width) clearance map (m); codes: uint8 (height * width) surface-orientation
 * code per cell (NO_NORMAL: none); normals: float64 (2, 256) the unit normal of each code;
 * geom: float64 (4, n_sonars * rays): per ray its mount position (cells, robot frame: x row, y row)
 * and its direction (robot frame: cos row, sin row); res: cell size (m); reach: how far rays are
 * followed (cells); lo, hi: range limits (m); cos_spec: a ray meeting a surface with |n.u| below
 * this gets no echo (negative: never); bias: raycast.STEP_BIAS (in [-2, 0]). */
static int Ring_init(Ring *self, PyObject *args, PyObject *kwds) {
    PyObject *o[4];
    Py_ssize_t w, h, k, ns;
    double res, reach, lo, hi, cs, bias;
    if (!PyArg_ParseTuple(args, "OOOOnnnndddddd", &o[0], &o[1], &o[2], &o[3], &w, &h, &k, &ns, &res, &reach,
                          &lo, &hi, &cs, &bias))
        return -1;
    /* bias <= -sqrt(2) + 1/2 keeps every step short of the nearest obstacle; >= -2 keeps it moving */
    if (w <= 0 || h <= 0 || k <= 0 || ns <= 0 || !(res > 0.0) || !(reach >= 0.0) ||
        !(bias <= 0.5 - 1.4142135623730951 && bias >= -2.0)) {
        PyErr_SetString(PyExc_ValueError, "width, height, rays, n_sonars and res must be positive, reach >= 0, "
                                          "bias in [-2, 1/2 - sqrt(2)]");
        return -1;
    }
    Py_buffer *bufs[4] = {&self->field, &self->codes, &self->ntab, &self->geom};
    char fmts[4] = {'d', 'B', 'd', 'd'};
    Py_ssize_t sizes[4] = {8, 1, 8, 8};
    Py_ssize_t counts[4] = {w * h, w * h, 2 * 256, 4 * k * ns};
    for (int i = 0; i < 4; i++) {
        if (self->have[i]) { PyBuffer_Release(bufs[i]); self->have[i] = 0; }
        if (get_buf(o[i], bufs[i], BUF_NAMES[i], fmts[i], sizes[i], counts[i], 0) < 0) return -1;
        self->have[i] = 1;
    }
    self->F.f = (const double *)self->field.buf;
    self->F.w = w;
    self->F.h = h;
    self->F.inv_res = 1.0 / res;
    self->F.reach = reach;
    self->F.bias = bias;
    self->rays = k;
    self->n_sonars = ns;
    self->res = res;
    self->lo = lo;
    self->hi = hi;
    self->cos_spec = cs;
    return 0;
}

/* One sonar's reading before noise: the least range (m) over its rays, INFINITY if none echoes. */
static inline double cone(const Ring *self, Py_ssize_t i, double px, double py, double ct, double st) {
    const Py_ssize_t k = self->rays, m = k * self->n_sonars;
    const double *mx = (const double *)self->geom.buf, *my = mx + m, *dx = my + m, *dy = dx + m;
    const unsigned char *codes = (const unsigned char *)self->codes.buf;
    const double *nx = (const double *)self->ntab.buf, *ny = nx + 256;
    const double cs = self->cos_spec, res = self->res;
    double best = INFINITY;
    for (Py_ssize_t j = i * k; j < i * k + k; j++) {
        double ox = px + (ct * mx[j] - st * my[j]);
        double oy = py + (st * mx[j] + ct * my[j]);
        double ux = ct * dx[j] - st * dy[j];
        double uy = st * dx[j] + ct * dy[j];
        int64_t c;
        double t = march(&self->F, ox, oy, ux, uy, &c) * res;
        if (c >= 0 && cs >= 0.0 && t > 0.0) {
            unsigned char q = codes[c];
            if (q != NO_NORMAL && fabs(nx[q] * ux + ny[q] * uy) < cs) continue; /* reflected away */
        }
        if (t < best) best = t;
    }
    return best;
}

static inline double finish(const Ring *self, double r, const double *noise, Py_ssize_t i) {
    if (noise) r += noise[i];
    if (r < self->lo) r = self->lo;
    if (r > self->hi) r = self->hi;
    return r;
}

static int as_double(PyObject *o, double *v) {
    *v = PyFloat_AsDouble(o);
    return (*v == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

/* read(px, py, ct, st, noise) -> list of n_sonars floats (m).
 * px, py: the robot centre in cells from the grid origin; ct, st: cos and sin of its heading;
 * noise: None, or n_sonars float64 added to the readings before the clip. */
static PyObject *Ring_read(Ring *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 5) {
        PyErr_SetString(PyExc_TypeError, "read(px, py, ct, st, noise) takes 5 arguments");
        return NULL;
    }
    double px, py, ct, st;
    if (as_double(args[0], &px) || as_double(args[1], &py) || as_double(args[2], &ct) || as_double(args[3], &st))
        return NULL;
    const Py_ssize_t ns = self->n_sonars;
    const double *noise = NULL;
    Py_buffer nv;
    int have_noise = 0;
    if (args[4] != Py_None) {
        if (get_buf(args[4], &nv, "noise", 'd', 8, ns, 0) < 0) return NULL;
        noise = (const double *)nv.buf;
        have_noise = 1;
    }
    PyObject *out = PyList_New(ns);
    if (out == NULL) goto done;
    for (Py_ssize_t i = 0; i < ns; i++) {
        PyObject *f = PyFloat_FromDouble(finish(self, cone(self, i, px, py, ct, st), noise, i));
        if (f == NULL) { Py_CLEAR(out); goto done; }
        PyList_SET_ITEM(out, i, f);
    }
done:
    if (have_noise) PyBuffer_Release(&nv);
    return out;
}

/* read_many(px, py, ct, st, noise, out): N poses (float64 arrays of N: centre in cells, cos and sin of
 * the heading); noise None or float64 (N * n_sonars); out float64 (N * n_sonars), written. */
static PyObject *Ring_read_many(Ring *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "read_many(px, py, ct, st, noise, out) takes 6 arguments");
        return NULL;
    }
    Py_buffer b[6];
    int have[6] = {0, 0, 0, 0, 0, 0};
    PyObject *ret = NULL;
    const char *names[6] = {"px", "py", "ct", "st", "noise", "out"};
    if (get_buf(args[0], &b[0], names[0], 'd', 8, -1, 0) < 0) return NULL;
    have[0] = 1;
    const Py_ssize_t n = b[0].len / 8, ns = self->n_sonars;
    for (int i = 1; i < 6; i++) {
        if (i == 4 && args[4] == Py_None) continue;
        if (get_buf(args[i], &b[i], names[i], 'd', 8, i >= 4 ? n * ns : n, i == 5) < 0) goto done;
        have[i] = 1;
    }
    {
        const double *px = b[0].buf, *py = b[1].buf, *ct = b[2].buf, *st = b[3].buf;
        const double *noise = have[4] ? (const double *)b[4].buf : NULL;
        double *out = b[5].buf;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t p = 0; p < n; p++)
            for (Py_ssize_t i = 0; i < ns; i++)
                out[p * ns + i] = finish(self, cone(self, i, px[p], py[p], ct[p], st[p]), noise ? noise + p * ns : NULL, i);
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    ret = Py_None;
done:
    for (int i = 0; i < 6; i++)
        if (have[i]) PyBuffer_Release(&b[i]);
    return ret;
}

/* cast(ox, oy, ux, uy, t, cell): N single rays in cells (float64 arrays of N); writes t (float64, cells,
 * inf = none) and cell (int64, flat index, -1 = none): the march alone, for tests and benchmarks. */
static PyObject *Ring_cast(Ring *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "cast(ox, oy, ux, uy, t, cell) takes 6 arguments");
        return NULL;
    }
    Py_buffer b[6];
    int have[6] = {0, 0, 0, 0, 0, 0};
    PyObject *ret = NULL;
    const char *names[6] = {"ox", "oy", "ux", "uy", "t", "cell"};
    if (get_buf(args[0], &b[0], names[0], 'd', 8, -1, 0) < 0) return NULL;
    have[0] = 1;
    const Py_ssize_t n = b[0].len / 8;
    for (int i = 1; i < 6; i++) {
        if (get_buf(args[i], &b[i], names[i], i == 5 ? 'q' : 'd', 8, n, i >= 4) < 0) goto done;
        have[i] = 1;
    }
    {
        const double *ox = b[0].buf, *oy = b[1].buf, *ux = b[2].buf, *uy = b[3].buf;
        double *t = b[4].buf;
        int64_t *cell = b[5].buf;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t p = 0; p < n; p++) t[p] = march(&self->F, ox[p], oy[p], ux[p], uy[p], &cell[p]);
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    ret = Py_None;
done:
    for (int i = 0; i < 6; i++)
        if (have[i]) PyBuffer_Release(&b[i]);
    return ret;
}

static PyMethodDef Ring_methods[] = {
    {"read", (PyCFunction)(void (*)(void))Ring_read, METH_FASTCALL,
     "read(px, py, ct, st, noise) -> list of the ring's readings (m)."},
    {"read_many", (PyCFunction)(void (*)(void))Ring_read_many, METH_FASTCALL,
     "read_many(px, py, ct, st, noise, out): the readings of N poses into out (N * n_sonars)."},
    {"cast", (PyCFunction)(void (*)(void))Ring_cast, METH_FASTCALL,
     "cast(ox, oy, ux, uy, t, cell): N rays marched (cells)."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject RingType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "difnav_cli.sim._ring.Ring",
    .tp_basicsize = sizeof(Ring),
    .tp_dealloc = (destructor)Ring_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "A sonar ring marched over one grid's clearance map (see sonar_model.py).",
    .tp_methods = Ring_methods,
    .tp_init = (initproc)Ring_init,
    .tp_new = PyType_GenericNew,
};

static PyMethodDef module_methods[] = {
    {"edt", edt, METH_VARARGS, "edt(occ, h, w, out): exact Euclidean distance transform (cells) into out."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef ringmodule = {
    PyModuleDef_HEAD_INIT, "_ring", "Compiled distance transform and sonar ray march (optional; see sonar_model.py).",
    -1, module_methods,
};

PyMODINIT_FUNC PyInit__ring(void) {
    if (PyType_Ready(&RingType) < 0) return NULL;
    PyObject *mod = PyModule_Create(&ringmodule);
    if (mod == NULL) return NULL;
    Py_INCREF(&RingType);
    if (PyModule_AddObject(mod, "Ring", (PyObject *)&RingType) < 0) {
        Py_DECREF(&RingType);
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
