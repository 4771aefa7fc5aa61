/* The sonar ring read of sonar_model.py as one C loop (optional: the numpy path runs without it).
 *
 * Why C: SonarModel.read is the simulation's innermost call. As numpy it is ~20 calls on 80-element
 * arrays whose per-call overhead dwarfs the work (~30-40 us a ring, a third of a simulated step); as
 * one loop it is ~1 us. numba would do the same but costs a 200 MB install and ~65 MB of resident
 * memory on import, which alone breaks the simulator's 200 MB peak-memory budget.
 *
 * Same bits as the numpy path: the same IEEE double operations in the same order (built with
 * -ffp-contract=off so no multiply-add is fused), truncation to an index as numpy's astype(intp),
 * the least ray per cone, then noise, then clip (lower bound first). tests/test_sim_ring_ext.py holds
 * the two paths to exact equality.
 *
 * Memory safety: the constructor checks every table size and offset, read() checks the heading bin
 * and each ray origin (an origin off the grid sees nothing, as in the numpy path), so no index can
 * leave its buffer whatever the caller passes.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>

typedef struct {
    PyObject_HEAD
    Py_buffer mf, boff, codes, dt, dk, gains;
    int have[6];
    Py_ssize_t n_bins, rays, n_sonars, width, height, n_gains;
    double lo, hi;
} Ring;

static const char *BUF_NAMES[6] = {"mf", "boff", "codes", "decode_t", "decode_k", "gains"};

static void Ring_dealloc(Ring *self) {
    Py_buffer *bufs[6] = {&self->mf, &self->boff, &self->codes, &self->dt, &self->dk, &self->gains};
    for (int i = 0; i < 6; i++)
        if (self->have[i]) PyBuffer_Release(bufs[i]);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* A C-contiguous buffer of `count` items of the struct format `fmt` ('d', 'q'/'l', 'H'). */
static int get_buf(PyObject *obj, Py_buffer *view, const char *name, char fmt, Py_ssize_t itemsize,
                   Py_ssize_t count) {
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return -1;
    const char *f = view->format ? view->format : "B";
    if (*f == '<' || *f == '=' || *f == '@') f++;
    int ok = view->itemsize == itemsize && f[1] == '\0' &&
             (f[0] == fmt || (fmt == 'q' && (f[0] == 'l' || f[0] == 'q') && itemsize == 8));
    if (!ok || (count >= 0 && view->len / itemsize != count)) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd C-contiguous items of format '%c' (%zd bytes), got format '%s', %zd bytes",
                     name, count, fmt, itemsize, view->format ? view->format : "B", view->len);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* Ring(mf, boff, codes, decode_t, decode_k, gains, n_bins, rays, n_sonars, width, height, lo, hi)
 * mf: float64 (n_bins, 2, n_sonars * rays) mount positions in cells per heading bin (x row, y row);
 * boff: int64 (n_bins, 2, n_sonars * rays) per ray its direction bin's table offset (row 0) and its
 * gains offset (row 1); codes: uint16 (n_bins * width * height); decode_t float64 (65536);
 * decode_k int64 (65536); gains float64 (3, n) g_x, g_y, extra; lo, hi: range limits (m). */
static int Ring_init(Ring *self, PyObject *args, PyObject *kwds) {
    PyObject *o[6];
    Py_ssize_t nb, k, ns, w, h;
    double lo, hi;
    if (!PyArg_ParseTuple(args, "OOOOOOnnnnndd", &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &nb, &k, &ns, &w,
                          &h, &lo, &hi))
        return -1;
    if (nb <= 0 || k <= 0 || ns <= 0 || w <= 0 || h <= 0) {
        PyErr_SetString(PyExc_ValueError, "n_bins, rays, n_sonars, width and height must be positive");
        return -1;
    }
    Py_ssize_t m = k * ns, cells = w * h;
    Py_buffer *bufs[6] = {&self->mf, &self->boff, &self->codes, &self->dt, &self->dk, &self->gains};
    char fmts[6] = {'d', 'q', 'H', 'd', 'q', 'd'};
    Py_ssize_t sizes[6] = {8, 8, 2, 8, 8, 8};
    Py_ssize_t counts[6] = {nb * 2 * m, nb * 2 * m, nb * cells, 65536, 65536, -1};
    for (int i = 0; i < 6; i++) {
        if (self->have[i]) { PyBuffer_Release(bufs[i]); self->have[i] = 0; }
        if (get_buf(o[i], bufs[i], BUF_NAMES[i], fmts[i], sizes[i], counts[i]) < 0) return -1;
        self->have[i] = 1;
    }
    Py_ssize_t ng = self->gains.len / 8;
    if (ng % 3) {
        PyErr_SetString(PyExc_ValueError, "gains: expected 3 rows");
        return -1;
    }
    ng /= 3;
    const int64_t *bo = (const int64_t *)self->boff.buf;
    const int64_t *dk = (const int64_t *)self->dk.buf;
    int64_t kmax = 0;
    for (Py_ssize_t i = 0; i < 65536; i++) {
        if (dk[i] < 0) { PyErr_SetString(PyExc_ValueError, "decode_k: negative entry"); return -1; }
        if (dk[i] > kmax) kmax = dk[i];
    }
    for (Py_ssize_t b = 0; b < nb; b++)
        for (Py_ssize_t j = 0; j < m; j++) {
            int64_t tab = bo[(b * 2) * m + j], gof = bo[(b * 2 + 1) * m + j];
            if (tab < 0 || tab + cells > nb * cells || gof < 0 || gof + kmax >= ng) {
                PyErr_Format(PyExc_ValueError, "boff: offset out of range at bin %zd, ray %zd", b, j);
                return -1;
            }
        }
    self->n_bins = nb; self->rays = k; self->n_sonars = ns; self->width = w; self->height = h;
    self->n_gains = ng; self->lo = lo; self->hi = hi;
    return 0;
}

/* read(hb, px, py, noise) -> list of n_sonars floats (m).
 * hb: heading bin; px, py: the robot centre in cells from the grid origin; noise: None, or
 * n_sonars float64 added to the readings before the clip. */
static PyObject *Ring_read(Ring *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "read(hb, px, py, noise) takes 4 arguments");
        return NULL;
    }
    Py_ssize_t hb = PyLong_AsSsize_t(args[0]);
    if (hb == -1 && PyErr_Occurred()) return NULL;
    double px = PyFloat_AsDouble(args[1]);
    if (px == -1.0 && PyErr_Occurred()) return NULL;
    double py = PyFloat_AsDouble(args[2]);
    if (py == -1.0 && PyErr_Occurred()) return NULL;
    if (hb < 0 || hb >= self->n_bins) {
        PyErr_Format(PyExc_ValueError, "heading bin %zd outside [0, %zd)", hb, self->n_bins);
        return NULL;
    }
    const Py_ssize_t ns = self->n_sonars, k = self->rays, m = ns * k, w = self->width;
    const double dw = (double)w, dh = (double)self->height;
    const double *noise = NULL;
    Py_buffer nv;
    int have_noise = 0;
    if (args[3] != Py_None) {
        if (get_buf(args[3], &nv, "noise", 'd', 8, ns) < 0) return NULL;
        noise = (const double *)nv.buf;
        have_noise = 1;
    }
    const double *mfx = (const double *)self->mf.buf + (hb * 2) * m, *mfy = mfx + m;
    const int64_t *tab = (const int64_t *)self->boff.buf + (hb * 2) * m, *gof = tab + m;
    const uint16_t *codes = (const uint16_t *)self->codes.buf;
    const double *dt = (const double *)self->dt.buf;
    const int64_t *dk = (const int64_t *)self->dk.buf;
    const double *gx = (const double *)self->gains.buf, *gy = gx + self->n_gains, *ge = gy + self->n_gains;
    PyObject *out = PyList_New(ns);
    if (out == NULL) goto done;
    for (Py_ssize_t i = 0; i < ns; i++) {
        double best = INFINITY;
        for (Py_ssize_t j = i * k; j < i * k + k; j++) {
            double fx = mfx[j] + px, fy = mfy[j] + py;
            if (!(fx >= 0.0 && fx < dw && fy >= 0.0 && fy < dh)) continue; /* off the grid: no echo */
            Py_ssize_t ix = (Py_ssize_t)fx, iy = (Py_ssize_t)fy;
            fx -= (double)ix;
            fy -= (double)iy;
            uint16_t c = codes[iy * w + ix + tab[j]];
            int64_t gi = dk[c] + gof[j];
            double t = dt[c];
            t += gx[gi] * fx;
            t += gy[gi] * fy;
            t += ge[gi];
            if (t < best) best = t; /* no NaN can arise: decode_t and extra are finite or +inf */
        }
        if (noise) best += noise[i];
        if (best < self->lo) best = self->lo;
        if (best > self->hi) best = self->hi;
        PyObject *f = PyFloat_FromDouble(best);
        if (f == NULL) { Py_CLEAR(out); goto done; }
        PyList_SET_ITEM(out, i, f);
    }
done:
    if (have_noise) PyBuffer_Release(&nv);
    return out;
}

static PyMethodDef Ring_methods[] = {
    {"read", (PyCFunction)(void (*)(void))Ring_read, METH_FASTCALL,
     "read(hb, px, py, noise) -> list of the ring's readings (m)."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject RingType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "difnav_cli.sim._ring.Ring",
    .tp_basicsize = sizeof(Ring),
    .tp_dealloc = (destructor)Ring_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "A sonar ring over one RayTable (see sonar_model.py).",
    .tp_methods = Ring_methods,
    .tp_init = (initproc)Ring_init,
    .tp_new = PyType_GenericNew,
};

static struct PyModuleDef ringmodule = {
    PyModuleDef_HEAD_INIT, "_ring", "Compiled sonar ring read (optional; see sonar_model.py).", -1, NULL,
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
