/* Grid A* and Dijkstra of search.py as C loops with a binary heap (optional: the Python path runs without it).
 *
 * Why C: a planner's search on a building-size grid (500,000 cells) relaxes millions of edges; as
 * Python (heapq over lists) that is seconds, here it is milliseconds, inside the 20 ms a replan may take
 * (benchmarks/bench_planner.py compares it with scipy.sparse.csgraph and scikit-image's MCP).
 *
 * Same results as the Python reference, bit for bit: the same graph (8-connected, step cost
 * (c[a] + c[b]) * half step, diagonals only past two non-lethal cells), the same visiting order of the
 * neighbours, a parent replaced only on strict improvement, closed cells skipped, and an open set
 * ordered by (key, cell index) - a total order, so this heap pops what heapq pops. Built with
 * -ffp-contract=off so no multiply-add is fused. tests/test_navigator_search.py holds the two to it.
 *
 * Memory safety: every buffer's format and size is checked against w * h and the start and goal
 * cells against the grid before any index is used.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    double key;
    int64_t idx;
} Entry;

typedef struct {
    Entry *a;
    size_t n, cap;
} Heap;

static inline int less(const Entry *x, const Entry *y) {
    return x->key < y->key || (x->key == y->key && x->idx < y->idx);
}

static int heap_push(Heap *h, double key, int64_t idx) {
    if (h->n == h->cap) {
        size_t cap = h->cap ? 2 * h->cap : 4096;
        Entry *a = (Entry *)realloc(h->a, cap * sizeof(Entry));
        if (!a) return -1;
        h->a = a;
        h->cap = cap;
    }
    size_t i = h->n++;
    Entry e = {key, idx};
    while (i > 0) {
        size_t p = (i - 1) / 2;
        if (!less(&e, &h->a[p])) break;
        h->a[i] = h->a[p];
        i = p;
    }
    h->a[i] = e;
    return 0;
}

static Entry heap_pop(Heap *h) {
    Entry top = h->a[0];
    Entry last = h->a[--h->n];
    size_t i = 0, n = h->n;
    for (;;) {
        size_t l = 2 * i + 1;
        if (l >= n) break;
        size_t m = (l + 1 < n && less(&h->a[l + 1], &h->a[l])) ? l + 1 : l;
        if (!less(&h->a[m], &last)) break;
        h->a[i] = h->a[m];
        i = m;
    }
    if (n) h->a[i] = last;
    return top;
}

/* The neighbour order of search._neighbours: E, W, N, S, NE, NW, SE, SW. */
static const int DX[8] = {1, -1, 0, 0, 1, -1, 1, -1};
static const int DY[8] = {0, 0, 1, -1, 1, 1, -1, -1};

static int get_buf(PyObject *obj, Py_buffer *view, const char *name, char fmt, Py_ssize_t count, int writable) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0) return -1;
    const char *f = view->format ? view->format : "B";
    if (*f == '<' || *f == '=' || *f == '@') f++;
    int ok = view->itemsize == 8 && f[1] == '\0' &&
             (f[0] == fmt || (fmt == 'q' && (f[0] == 'l' || f[0] == 'q')));
    if (!ok || view->len / 8 != count) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd C-contiguous 8-byte items of format '%c', got format '%s', %zd bytes",
                     name, count, fmt, view->format ? view->format : "B", view->len);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* One byte of flags per cell: EDGE on the grid's outer ring (only there do neighbours need a bounds
 * check, the Python path's bounds test), CLOSED once the cell's cost is final. */
enum { CLOSED = 1, EDGE = 2 };

static unsigned char *new_flags(Py_ssize_t w, Py_ssize_t h) {
    unsigned char *f = (unsigned char *)calloc((size_t)(w * h), 1);
    if (!f) return NULL;
    for (Py_ssize_t x = 0; x < w; x++) f[x] = f[(h - 1) * w + x] = EDGE;
    for (Py_ssize_t y = 0; y < h; y++) f[y * w] = f[y * w + w - 1] = EDGE;
    return f;
}

typedef struct {
    const double *c; /* cost per metre, inf = lethal */
    Py_ssize_t w, h;
    double hs, hd; /* half step lengths: straight, diagonal (m) */
    int64_t off[8];
} Grid;

static Grid make_grid(const double *c, Py_ssize_t w, Py_ssize_t h, double hs, double hd) {
    Grid G = {c, w, h, hs, hd, {0}};
    for (int j = 0; j < 8; j++) G.off[j] = DX[j] + DY[j] * (int64_t)w;
    return G;
}

/* Relax the neighbours of closed cell cur in the fixed order; the improved ones go to nbr/nd.
 * A closed neighbour is skipped as in the Python path (its cost is final: no step could lower it).
 * The four straight neighbours' costs are read once and reused for the diagonals' corner test (a
 * diagonal is only tried where both straight cells it passes are in the grid and not lethal). */
static inline int expand(const Grid *G, int64_t cur, double *D, int64_t *link, const unsigned char *flags,
                         int64_t nbr[8], double nd_out[8]) {
    const double *P = G->c;
    const double d = D[cur], cc = P[cur];
    const int64_t w = G->w;
    double orth[4];
    int m = 0;
    if (flags[cur] & EDGE) {
        const int64_t x = cur % w, y = cur / w;
        orth[0] = x + 1 < w ? P[cur + 1] : INFINITY;
        orth[1] = x > 0 ? P[cur - 1] : INFINITY;
        orth[2] = y + 1 < G->h ? P[cur + w] : INFINITY;
        orth[3] = y > 0 ? P[cur - w] : INFINITY;
    } else {
        orth[0] = P[cur + 1];
        orth[1] = P[cur - 1];
        orth[2] = P[cur + w];
        orth[3] = P[cur - w];
    }
    for (int j = 0; j < 4; j++) {
        double cn = orth[j];
        int64_t n = cur + G->off[j];
        if (cn == INFINITY || (flags[n] & CLOSED)) continue;
        double nd = d + (cc + cn) * G->hs;
        if (nd < D[n]) { D[n] = nd; link[n] = cur; nbr[m] = n; nd_out[m] = nd; m++; }
    }
    /* diagonal j: the straight cells it passes, E/W (index 0/1) and N/S (index 2/3) */
    static const int SIDE_X[8] = {0, 0, 0, 0, 0, 1, 0, 1}, SIDE_Y[8] = {0, 0, 0, 0, 2, 2, 3, 3};
    for (int j = 4; j < 8; j++) {
        if (orth[SIDE_X[j]] == INFINITY || orth[SIDE_Y[j]] == INFINITY) continue;
        int64_t n = cur + G->off[j];
        double cn = P[n];
        if (cn == INFINITY || (flags[n] & CLOSED)) continue;
        double nd = d + (cc + cn) * G->hd;
        if (nd < D[n]) { D[n] = nd; link[n] = cur; nbr[m] = n; nd_out[m] = nd; m++; }
    }
    return m;
}

/* The binary-heap search from src. goal >= 0: A* (stops when goal is closed), heuristic
 * hw * (max(dx, dy) + k * min(dx, dy)); goal < 0: Dijkstra over everything reachable.
 * D, link: inf and -1 on entry. Returns 0, or -1 on memory exhaustion. */
static int heap_search(const Grid *G, int64_t src, int64_t goal, double hw, double k, double *D, int64_t *link,
                       unsigned char *flags) {
    const int astar = goal >= 0;
    const int64_t w = G->w, gx = astar ? goal % w : 0, gy = astar ? goal / w : 0;
    Heap heap = {NULL, 0, 0};
    int64_t nbr[8];
    double nd[8];
    D[src] = 0.0;
    double key0 = 0.0;
    if (astar) {
        int64_t dx = llabs(src % w - gx), dy = llabs(src / w - gy);
        int64_t mx = dx >= dy ? dx : dy, mn = dx >= dy ? dy : dx;
        key0 = hw * ((double)mx + k * (double)mn);
    }
    if (heap_push(&heap, key0, src) < 0) return -1;
    while (heap.n) {
        int64_t cur = heap_pop(&heap).idx;
        if (flags[cur] & CLOSED) continue;
        flags[cur] |= CLOSED;
        if (cur == goal) break;
        int m = expand(G, cur, D, link, flags, nbr, nd);
        for (int i = 0; i < m; i++) {
            double key = nd[i];
            if (astar) {
                int64_t dx = llabs(nbr[i] % w - gx), dy = llabs(nbr[i] / w - gy);
                int64_t mx = dx >= dy ? dx : dy, mn = dx >= dy ? dy : dx;
                key = nd[i] + hw * ((double)mx + k * (double)mn);
            }
            if (heap_push(&heap, key, nbr[i]) < 0) { free(heap.a); return -1; }
        }
    }
    free(heap.a);
    return 0;
}

/* Dijkstra with a circular bucket queue (Dial's algorithm) of nb buckets of width delta, from src.
 * delta is at most half the least step cost, so a step always lands two or more buckets on: every
 * cell of the bucket being emptied already has its final cost (none can improve another in the same
 * bucket), cells are taken in the order they were put in, and the costs are those of the heap
 * version (the same minimum over the same predecessors). nb exceeds the largest step / delta + 2, so
 * the ring never wraps onto the bucket being emptied. A cell's bucket is (int64)(cost * (1 / delta)),
 * as in the Python path. Returns 0, or -1 on memory exhaustion. */
typedef struct {
    int64_t *a;
    size_t n, cap;
} Bucket;

static int bucket_search(const Grid *G, int64_t src, double delta, Py_ssize_t nb, double *D, int64_t *link,
                         unsigned char *flags) {
    /* nb is a power of two (checked by the caller): the ring index is a mask, not a division */
    const int64_t mask = nb - 1;
    const double inv = 1.0 / delta;
    Bucket *B = (Bucket *)calloc((size_t)nb, sizeof(Bucket));
    if (!B) return -1;
    int rc = 0;
    size_t pending = 1;
    int64_t nbr[8];
    double nd[8];
    D[src] = 0.0;
    B[0].a = (int64_t *)malloc(sizeof(int64_t) * 64);
    if (!B[0].a) { free(B); return -1; }
    B[0].cap = 64;
    B[0].a[0] = src;
    B[0].n = 1;
    for (int64_t k = 0; pending && rc == 0; k++) {
        Bucket *bk = &B[k & mask];
        size_t count = bk->n;
        pending -= count;
        for (size_t q = 0; q < count && rc == 0; q++) {
            int64_t cur = bk->a[q];
            if (flags[cur] & CLOSED) continue;
            flags[cur] |= CLOSED;
            int m = expand(G, cur, D, link, flags, nbr, nd);
            for (int i = 0; i < m; i++) {
                Bucket *t = &B[(int64_t)(nd[i] * inv) & mask];
                if (t->n == t->cap) {
                    size_t cap = t->cap ? 2 * t->cap : 64;
                    int64_t *a = (int64_t *)realloc(t->a, cap * sizeof(int64_t));
                    if (!a) { rc = -1; break; }
                    t->a = a;
                    t->cap = cap;
                }
                t->a[t->n++] = nbr[i];
                pending++;
            }
        }
        bk->n = 0;
    }
    for (Py_ssize_t i = 0; i < nb; i++) free(B[i].a);
    free(B);
    return rc;
}

static int check_cell(const char *name, Py_ssize_t cell, Py_ssize_t n_cells) {
    if (cell < 0 || cell >= n_cells) {
        PyErr_Format(PyExc_ValueError, "%s cell %zd is outside the grid (%zd cells)", name, cell, n_cells);
        return -1;
    }
    return 0;
}

/* astar(cost, w, h, start, goal, hs, hd, hw, k) -> (path: list of flat cells, cost) or None */
static PyObject *py_astar(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *co;
    Py_ssize_t w, h, s, g;
    double hs, hd, hw, k;
    if (!PyArg_ParseTuple(args, "Onnnndddd", &co, &w, &h, &s, &g, &hs, &hd, &hw, &k)) return NULL;
    if (w <= 0 || h <= 0) { PyErr_SetString(PyExc_ValueError, "width and height must be positive"); return NULL; }
    Py_ssize_t n_cells = w * h;
    if (check_cell("start", s, n_cells) < 0 || check_cell("goal", g, n_cells) < 0) return NULL;
    Py_buffer cb;
    if (get_buf(co, &cb, "cost", 'd', n_cells, 0) < 0) return NULL;
    double *D = (double *)malloc(sizeof(double) * n_cells);
    int64_t *link = (int64_t *)malloc(sizeof(int64_t) * n_cells);
    unsigned char *flags = new_flags(w, h);
    int rc = -1;
    if (D && link && flags) {
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t i = 0; i < n_cells; i++) { D[i] = INFINITY; link[i] = -1; }
        Grid G = make_grid((const double *)cb.buf, w, h, hs, hd);
        rc = heap_search(&G, s, g, hw, k, D, link, flags);
        Py_END_ALLOW_THREADS
    }
    PyBuffer_Release(&cb);
    PyObject *out = NULL;
    if (rc < 0) {
        PyErr_NoMemory();
    } else if (!(flags[g] & CLOSED)) {
        Py_INCREF(Py_None);
        out = Py_None;
    } else {
        Py_ssize_t len = 1;
        for (int64_t c = g; c != s; c = link[c]) len++;
        PyObject *path = PyList_New(len);
        if (path) {
            Py_ssize_t i = len - 1;
            for (int64_t c = g;; c = link[c], i--) {
                PyObject *v = PyLong_FromLongLong(c);
                if (!v) { Py_CLEAR(path); break; }
                PyList_SET_ITEM(path, i, v);
                if (c == s) break;
            }
        }
        if (path) out = Py_BuildValue("(Nd)", path, D[g]);
    }
    free(D);
    free(link);
    free(flags);
    return out;
}

/* dijkstra(cost, w, h, goal, hs, hd, delta, nb, dist_out, nxt_out) -> None; fills dist_out (float64) and
 * nxt_out (int64: the cell each was reached from, i.e. its next cell toward the goal). nb > 0: the
 * bucket queue of nb buckets of width delta; nb == 0: the heap. */
static PyObject *py_dijkstra(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *co, *do_, *no;
    Py_ssize_t w, h, g, n_buckets;
    double hs, hd, delta;
    if (!PyArg_ParseTuple(args, "OnnndddnOO", &co, &w, &h, &g, &hs, &hd, &delta, &n_buckets, &do_, &no)) return NULL;
    if (w <= 0 || h <= 0) { PyErr_SetString(PyExc_ValueError, "width and height must be positive"); return NULL; }
    if (n_buckets < 0 || (n_buckets & (n_buckets - 1)) || (n_buckets > 0 && !(delta > 0.0))) {
        PyErr_SetString(PyExc_ValueError, "buckets: expected nb = 0 or a power of two, and delta > 0");
        return NULL;
    }
    Py_ssize_t n_cells = w * h;
    if (check_cell("goal", g, n_cells) < 0) return NULL;
    Py_buffer cb, db, nb;
    if (get_buf(co, &cb, "cost", 'd', n_cells, 0) < 0) return NULL;
    if (get_buf(do_, &db, "dist", 'd', n_cells, 1) < 0) { PyBuffer_Release(&cb); return NULL; }
    if (get_buf(no, &nb, "nxt", 'q', n_cells, 1) < 0) { PyBuffer_Release(&cb); PyBuffer_Release(&db); return NULL; }
    unsigned char *flags = new_flags(w, h);
    int rc = -1;
    if (flags) {
        Py_BEGIN_ALLOW_THREADS
        double *D = (double *)db.buf;
        int64_t *link = (int64_t *)nb.buf;
        for (Py_ssize_t i = 0; i < n_cells; i++) { D[i] = INFINITY; link[i] = -1; }
        Grid G = make_grid((const double *)cb.buf, w, h, hs, hd);
        rc = n_buckets ? bucket_search(&G, g, delta, n_buckets, D, link, flags)
                       : heap_search(&G, g, -1, 0.0, 0.0, D, link, flags);
        Py_END_ALLOW_THREADS
    }
    free(flags);
    PyBuffer_Release(&cb);
    PyBuffer_Release(&db);
    PyBuffer_Release(&nb);
    if (rc < 0) return PyErr_NoMemory();
    Py_RETURN_NONE;
}

/* -- route following: line of sight and projection (route.py's numpy functions, the same float steps) -- */

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The cuts of one axis: parameters t where the segment p0 -> p1 crosses the grid lines o + r k. */
static Py_ssize_t axis_cuts(double p0, double p1, double o, double r, double *out) {
    if (p1 == p0) return 0;
    double k0 = (p0 - o) / r, k1 = (p1 - o) / r;
    if (k0 > k1) { double t = k0; k0 = k1; k1 = t; }
    Py_ssize_t n = 0;
    for (double k = floor(k0) + 1.0; k < ceil(k1); k += 1.0) out[n++] = ((o + r * k) - p0) / (p1 - p0);
    return n;
}

/* line_of_sight(lethal, blocked, w, h, ox, oy, res, ax, ay, bx, by, leave_limit) -> bool
 * lethal, blocked: uint8/bool (h * w). leave_limit < 0: no lethal cell on the segment; >= 0: the
 * "leaving" rule of route.line_of_sight (lethal cells only in a first stretch of at most leave_limit m,
 * no obstacle cell, nothing off the grid). The caller has made sure both ends lie within a cell of the
 * grid (route.py answers the rest), so the cut count is bounded by the grid's size. */
static PyObject *py_line_of_sight(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *lo, *bo;
    Py_ssize_t w, h;
    double ox, oy, r, ax, ay, bx, by, limit;
    if (!PyArg_ParseTuple(args, "OOnndddddddd", &lo, &bo, &w, &h, &ox, &oy, &r, &ax, &ay, &bx, &by, &limit))
        return NULL;
    if (w <= 0 || h <= 0 || !(r > 0.0)) { PyErr_SetString(PyExc_ValueError, "bad grid"); return NULL; }
    Py_buffer lb, bb;
    if (PyObject_GetBuffer(lo, &lb, PyBUF_C_CONTIGUOUS) < 0) return NULL;
    if (PyObject_GetBuffer(bo, &bb, PyBUF_C_CONTIGUOUS) < 0) { PyBuffer_Release(&lb); return NULL; }
    if (lb.len != w * h || bb.len != w * h || lb.itemsize != 1 || bb.itemsize != 1) {
        PyBuffer_Release(&lb);
        PyBuffer_Release(&bb);
        PyErr_SetString(PyExc_ValueError, "lethal, blocked: expected w * h one-byte cells");
        return NULL;
    }
    double span = fabs(bx - ax) / r + fabs(by - ay) / r;
    if (!(span < 4.0 * (double)(w + h) + 16.0)) {
        PyBuffer_Release(&lb);
        PyBuffer_Release(&bb);
        PyErr_SetString(PyExc_ValueError, "segment much longer than the grid");
        return NULL;
    }
    Py_ssize_t cap = (Py_ssize_t)span + 8;
    double *t = (double *)malloc(sizeof(double) * cap);
    if (!t) { PyBuffer_Release(&lb); PyBuffer_Release(&bb); return PyErr_NoMemory(); }
    Py_ssize_t n = 0;
    t[n++] = 0.0;
    t[n++] = 1.0;
    n += axis_cuts(ax, bx, ox, r, t + n);
    n += axis_cuts(ay, by, oy, r, t + n);
    qsort(t, (size_t)n, sizeof(double), cmp_double);
    const unsigned char *L = (const unsigned char *)lb.buf, *B = (const unsigned char *)bb.buf;
    double length = hypot(bx - ax, by - ay);
    int ok = 1, seen_free = 0;
    for (Py_ssize_t i = 0; i + 1 < n; i++) {
        double mid = 0.5 * (t[i] + t[i + 1]);
        double fx = floor((ax + mid * (bx - ax) - ox) / r), fy = floor((ay + mid * (by - ay) - oy) / r);
        if (!(fx >= 0.0 && fx < (double)w && fy >= 0.0 && fy < (double)h)) { ok = 0; break; }
        Py_ssize_t c = (Py_ssize_t)fy * w + (Py_ssize_t)fx;
        int lethal = L[c] != 0;
        if (limit < 0.0) {
            if (lethal) { ok = 0; break; }
            continue;
        }
        if (B[c]) { ok = 0; break; }
        if (!seen_free) {
            if (!lethal) {
                if (t[i] * length > limit) { ok = 0; break; }
                seen_free = 1;
            }
        } else if (lethal) {
            ok = 0;
            break;
        }
    }
    if (limit >= 0.0 && !seen_free) ok = 0;
    free(t);
    PyBuffer_Release(&lb);
    PyBuffer_Release(&bb);
    return PyBool_FromLong(ok);
}

/* project(points, s, x, y, lo, hi) -> (s, d2): the nearest point of the route's segments whose arc
 * range meets [lo, hi] (lo <= hi, the caller clamps them), foot points clamped into the window; ties
 * to the first. points: float64 (n, 2), s: float64 (n,), n >= 2. */
static PyObject *py_project(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *po, *so;
    double x, y, lo, hi;
    if (!PyArg_ParseTuple(args, "OOdddd", &po, &so, &x, &y, &lo, &hi)) return NULL;
    Py_buffer pb, sb;
    if (PyObject_GetBuffer(so, &sb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return NULL;
    Py_ssize_t n = sb.len / 8;
    if (get_buf(po, &pb, "points", 'd', 2 * n, 0) < 0) { PyBuffer_Release(&sb); return NULL; }
    if (n < 2 || sb.itemsize != 8) {
        PyBuffer_Release(&pb);
        PyBuffer_Release(&sb);
        PyErr_SetString(PyExc_ValueError, "a route needs 2 or more float64 points");
        return NULL;
    }
    const double *P = (const double *)pb.buf, *S = (const double *)sb.buf;
    double best = INFINITY, best_s = S[0];
    for (Py_ssize_t i = 0; i + 1 < n; i++) {
        double s0 = S[i], s1 = S[i + 1];
        if (!(s1 >= lo && s0 <= hi)) continue;
        double ax = P[2 * i], ay = P[2 * i + 1];
        double abx = P[2 * i + 2] - ax, aby = P[2 * i + 3] - ay;
        double L2 = abx * abx + aby * aby;
        double t = L2 > 0 ? ((x - ax) * abx + (y - ay) * aby) / L2 : 0.0;
        t = fmin(fmax(t, 0.0), 1.0);
        double sp = s0 + t * (s1 - s0);
        sp = fmin(fmax(sp, fmax(s0, lo)), fmin(s1, hi));
        double seg = s1 - s0;
        double tt = seg > 0 ? (sp - s0) / seg : 0.0;
        double fx = ax + tt * abx, fy = ay + tt * aby;
        double d2 = (fx - x) * (fx - x) + (fy - y) * (fy - y);
        if (d2 < best) { best = d2; best_s = sp; }
    }
    PyBuffer_Release(&pb);
    PyBuffer_Release(&sb);
    return Py_BuildValue("(dd)", best_s, best);
}

static PyMethodDef methods[] = {
    {"astar", py_astar, METH_VARARGS, "astar(cost, w, h, start, goal, hs, hd, hw, k) -> (cells, cost) | None"},
    {"dijkstra", py_dijkstra, METH_VARARGS, "dijkstra(cost, w, h, goal, hs, hd, delta, nb, dist_out, nxt_out) -> None"},
    {"line_of_sight", py_line_of_sight, METH_VARARGS,
     "line_of_sight(lethal, blocked, w, h, ox, oy, res, ax, ay, bx, by, leave_limit) -> bool"},
    {"project", py_project, METH_VARARGS, "project(points, s, x, y, lo, hi) -> (s, d2)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_search", "Grid A* and Dijkstra (see search.py).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__search(void) { return PyModule_Create(&module); }
