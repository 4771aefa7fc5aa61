/* The simulator's two hot loops in C (optional: the numpy paths in raycast.py, grid.py and
 * sonar_model.py run without it and are the references this file must equal bit for bit).
 *
 * 1. edt(occ, h, w, out): the exact Euclidean distance transform (cells, centre to centre) of an
 *    occupancy grid, Meijster et al. (2000): a column pass, then per row the lower envelope of the
 *    parabolas (x - i)^2 + g(i)^2 in integer arithmetic. O(cells), where grid.distance_transform
 *    in numpy loops over every horizontal offset (O(cells x width): minutes on a 4 M-cell map).
 *    The squared distances are exact integers and sqrt is correctly rounded, so the result is
 *    the numpy one bit for bit.
 * 2. Ring: the sonar rays, marched along the grid's step map (one byte a cell: the EDT less sqrt(2)
 *    cells, floored; 255 in obstacles; see raycast.py for why such a step can never pass an obstacle).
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

/* Step map value of an occupied cell (raycast.py: OCCUPIED); 0 = take the next cell, 1..254 = a safe
 * step of that many cells. */
#define OCCUPIED 255
/* Rays of one ring at most (SonarNoise.rays <= 15 per cone, 16 sonars): the size of a Scratch. */
#define MAX_RAYS 256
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
    const unsigned char *f; /* step map, h*w (raycast.step_map) */
    Py_ssize_t w, h;
    double reach;
} Field;

/* One ray's march in progress: the state between two steps (cells). */
typedef struct {
    double ox, oy, ux, uy, rx, ry, bx, by, t;
    Py_ssize_t ix, iy, sx, sy;
    int xfix, yfix;
    unsigned char q; /* step map value of the current cell */
} Ray;

/* Starts the ray o + t u (cells; |u| = 1). Returns 1 when it is already decided (the origin is off
 * the grid: *t_out = INFINITY, *cell = -1; or in an obstacle: 0 and that cell), else 0. */
static inline int ray_start(const Field *F, Ray *r, double ox, double oy, double ux, double uy,
                            double *t_out, int64_t *cell) {
    const Py_ssize_t w = F->w, h = F->h;
    *t_out = INFINITY;
    *cell = -1;
    if (!(ox >= 0.0 && ox < (double)w && oy >= 0.0 && oy < (double)h)) return 1;
    Py_ssize_t ix = (Py_ssize_t)ox, iy = (Py_ssize_t)oy;
    unsigned char q = F->f[iy * w + ix];
    if (q == OCCUPIED) { *t_out = 0.0; *cell = iy * w + ix; return 1; }
    r->ox = ox; r->oy = oy; r->ux = ux; r->uy = uy;
    r->xfix = ux == 0.0;
    r->yfix = uy == 0.0;
    r->sx = ux > 0.0 ? 1 : -1;
    r->sy = uy > 0.0 ? 1 : -1;
    r->bx = ux > 0.0 ? 1.0 : 0.0;
    r->by = uy > 0.0 ? 1.0 : 0.0;
    r->rx = 1.0 / ux;
    r->ry = 1.0 / uy;
    r->t = 0.0;
    r->q = q;
    r->ix = ix;
    r->iy = iy;
    return 0;
}

/* One step of a started ray: returns 1 when it is decided (*t_out: t (cells) at the face of the
 * occupied cell it enters and *cell its flat index; or INFINITY and -1 when it passes reach or
 * leaves the grid), else 0. raycast.march is the numpy form of ray_start + ray_step, operation for
 * operation. */
static inline int ray_step(const Field *F, Ray *r, double *t_out, int64_t *cell) {
    const Py_ssize_t w = F->w, h = F->h;
    Py_ssize_t ix, iy;
    if (r->q >= 1) { /* open space: a step that cannot reach any obstacle */
        double t = r->t + (double)r->q;
        if (t > F->reach) return 1;
        double px = r->ox + t * r->ux, py = r->oy + t * r->uy;
        if (!(px >= 0.0 && px < (double)w && py >= 0.0 && py < (double)h)) return 1;
        r->t = t;
        ix = (Py_ssize_t)px;
        iy = (Py_ssize_t)py;
    } else { /* near an obstacle: to the next cell */
        double tx = r->xfix ? INFINITY : (((double)r->ix + r->bx) - r->ox) * r->rx;
        double ty = r->yfix ? INFINITY : (((double)r->iy + r->by) - r->oy) * r->ry;
        double t;
        ix = r->ix;
        iy = r->iy;
        if (tx < ty) { t = tx; ix += r->sx; } else { t = ty; iy += r->sy; }
        if (t > F->reach) return 1;
        if (!(ix >= 0 && ix < w && iy >= 0 && iy < h)) return 1;
        r->t = t;
    }
    unsigned char q = F->f[iy * w + ix];
    if (q == OCCUPIED) { *t_out = r->t; *cell = iy * w + ix; return 1; }
    r->q = q;
    r->ix = ix;
    r->iy = iy;
    return 0;
}

/* n rays marched together, one step of each in turn: their steps are independent, so the memory
 * reads of one ray's march overlap another's instead of waiting in a chain (1.2-2x faster than one
 * ray after the other on the 4 M-cell building of bench_maps, the same on the office, whose maps
 * sit in the cache anyway).
 * rays, active: scratch of n items. Results as ray_step's. */
static void march_many(const Field *F, Py_ssize_t n, const double *ox, const double *oy, const double *ux,
                       const double *uy, double *t, int64_t *cell, Ray *rays, Py_ssize_t *active) {
    Py_ssize_t na = 0;
    for (Py_ssize_t j = 0; j < n; j++)
        if (!ray_start(F, &rays[j], ox[j], oy[j], ux[j], uy[j], &t[j], &cell[j])) active[na++] = j;
    while (na) {
        Py_ssize_t k = 0;
        for (Py_ssize_t i = 0; i < na; i++) {
            Py_ssize_t j = active[i];
            if (!ray_step(F, &rays[j], &t[j], &cell[j])) active[k++] = j;
        }
        na = k;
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

static const char *BUF_NAMES[4] = {"steps", "codes", "normals", "geom"};

static void Ring_dealloc(Ring *self) {
    Py_buffer *bufs[4] = {&self->field, &self->codes, &self->ntab, &self->geom};
    for (int i = 0; i < 4; i++)
        if (self->have[i]) PyBuffer_Release(bufs[i]);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* Ring(steps, codes, normals, geom, width, height, rays, n_sonars, res, reach, lo, hi, cos_spec)
 * steps: uint8 (height * width) step map (raycast.step_map); codes: uint8 (height * width) surface-orientation
 * code per cell (NO_NORMAL: none); normals: float64 (2, 256) the unit normal of each code;
 * geom: float64 (4, n_sonars * rays): per ray its mount position (cells, robot frame: x row, y row)
 * and its direction (robot frame: cos row, sin row); res: cell size (m); reach: how far rays are
 * followed (cells); lo, hi: range limits (m); cos_spec: a ray meeting a surface with |n.u| below
 * this gets no echo (negative: never). */
static int Ring_init(Ring *self, PyObject *args, PyObject *kwds) {
    PyObject *o[4];
    Py_ssize_t w, h, k, ns;
    double res, reach, lo, hi, cs;
    if (!PyArg_ParseTuple(args, "OOOOnnnnddddd", &o[0], &o[1], &o[2], &o[3], &w, &h, &k, &ns, &res, &reach,
                          &lo, &hi, &cs))
        return -1;
    if (w <= 0 || h <= 0 || k <= 0 || ns <= 0 || k * ns > MAX_RAYS || !(res > 0.0) || !(reach >= 0.0)) {
        PyErr_SetString(PyExc_ValueError, "width, height, rays, n_sonars and res must be positive "
                                          "(rays x n_sonars <= 256), reach >= 0");
        return -1;
    }
    Py_buffer *bufs[4] = {&self->field, &self->codes, &self->ntab, &self->geom};
    char fmts[4] = {'B', 'B', 'd', 'd'};
    Py_ssize_t sizes[4] = {1, 1, 8, 8};
    Py_ssize_t counts[4] = {w * h, w * h, 2 * 256, 4 * k * ns};
    for (int i = 0; i < 4; i++) {
        if (self->have[i]) { PyBuffer_Release(bufs[i]); self->have[i] = 0; }
        if (get_buf(o[i], bufs[i], BUF_NAMES[i], fmts[i], sizes[i], counts[i], 0) < 0) return -1;
        self->have[i] = 1;
    }
    self->F.f = (const unsigned char *)self->field.buf;
    self->F.w = w;
    self->F.h = h;
    self->F.reach = reach;
    self->rays = k;
    self->n_sonars = ns;
    self->res = res;
    self->lo = lo;
    self->hi = hi;
    self->cos_spec = cs;
    return 0;
}

typedef struct {
    double ox[MAX_RAYS], oy[MAX_RAYS], ux[MAX_RAYS], uy[MAX_RAYS], t[MAX_RAYS];
    int64_t cell[MAX_RAYS];
    Ray rays[MAX_RAYS];
    Py_ssize_t active[MAX_RAYS];
} Scratch;

/* The ring's readings before noise at one pose: per sonar the least range (m) over its rays,
 * INFINITY if none echoes. px, py: the robot centre (cells); ct, st: cos and sin of its heading. */
static void ring(const Ring *self, Scratch *S, double px, double py, double ct, double st, double *best) {
    const Py_ssize_t k = self->rays, m = k * self->n_sonars;
    const double *mx = (const double *)self->geom.buf, *my = mx + m, *dx = my + m, *dy = dx + m;
    const unsigned char *codes = (const unsigned char *)self->codes.buf;
    const double *nx = (const double *)self->ntab.buf, *ny = nx + 256;
    const double cs = self->cos_spec, res = self->res;
    for (Py_ssize_t j = 0; j < m; j++) {
        S->ox[j] = px + (ct * mx[j] - st * my[j]);
        S->oy[j] = py + (st * mx[j] + ct * my[j]);
        S->ux[j] = ct * dx[j] - st * dy[j];
        S->uy[j] = st * dx[j] + ct * dy[j];
    }
    march_many(&self->F, m, S->ox, S->oy, S->ux, S->uy, S->t, S->cell, S->rays, S->active);
    for (Py_ssize_t i = 0; i < self->n_sonars; i++) {
        double b = INFINITY;
        for (Py_ssize_t j = i * k; j < i * k + k; j++) {
            double t = S->t[j] * res;
            int64_t c = S->cell[j];
            if (c >= 0 && cs >= 0.0 && t > 0.0) {
                unsigned char q = codes[c];
                if (q != NO_NORMAL && fabs(nx[q] * S->ux[j] + ny[q] * S->uy[j]) < cs) continue; /* reflected away */
            }
            if (t < b) b = t;
        }
        best[i] = b;
    }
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
    Scratch S;
    double best[MAX_RAYS];
    ring(self, &S, px, py, ct, st, best);
    PyObject *out = PyList_New(ns);
    if (out == NULL) goto done;
    for (Py_ssize_t i = 0; i < ns; i++) {
        PyObject *f = PyFloat_FromDouble(finish(self, best[i], noise, i));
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
        Scratch *S = (Scratch *)malloc(sizeof(Scratch));
        if (S == NULL) { PyErr_NoMemory(); goto done; }
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t p = 0; p < n; p++) {
            double *o = out + p * ns;
            ring(self, S, px[p], py[p], ct[p], st[p], o);
            for (Py_ssize_t i = 0; i < ns; i++) o[i] = finish(self, o[i], noise ? noise + p * ns : NULL, i);
        }
        Py_END_ALLOW_THREADS
        free(S);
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
        Scratch *S = (Scratch *)malloc(sizeof(Scratch));
        if (S == NULL) { PyErr_NoMemory(); goto done; }
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t p = 0; p < n; p += MAX_RAYS) { /* MAX_RAYS at a time: bounded scratch */
            Py_ssize_t c = n - p < MAX_RAYS ? n - p : MAX_RAYS;
            march_many(&self->F, c, ox + p, oy + p, ux + p, uy + p, t + p, cell + p, S->rays, S->active);
        }
        Py_END_ALLOW_THREADS
        free(S);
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
