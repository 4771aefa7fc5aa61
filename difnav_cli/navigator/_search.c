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

/* One search. goal_stop >= 0: A* toward that cell (stops when it is closed), heuristic
 * hw * (max(dx, dy) + k * min(dx, dy)); goal_stop < 0: Dijkstra over everything reachable.
 * link[n] = the cell n was reached from. Returns 0, or -1 on memory exhaustion. */
static int run(const double *c, Py_ssize_t w, Py_ssize_t h, int64_t src, int64_t goal_stop, double hs, double hd,
               double hw, double k, double *dist, int64_t *link, unsigned char *closed) {
    Py_ssize_t n_cells = w * h;
    for (Py_ssize_t i = 0; i < n_cells; i++) { dist[i] = INFINITY; link[i] = -1; }
    memset(closed, 0, (size_t)n_cells);
    int astar = goal_stop >= 0;
    int64_t gx = astar ? goal_stop % w : 0, gy = astar ? goal_stop / w : 0;
    Heap heap = {NULL, 0, 0};
    dist[src] = 0.0;
    double h0 = 0.0;
    if (astar) {
        int64_t dx = llabs(src % w - gx), dy = llabs(src / w - gy);
        int64_t mx = dx >= dy ? dx : dy, mn = dx >= dy ? dy : dx;
        h0 = hw * ((double)mx + k * (double)mn);
    }
    if (heap_push(&heap, h0, src) < 0) return -1;
    while (heap.n) {
        Entry e = heap_pop(&heap);
        int64_t cur = e.idx;
        if (closed[cur]) continue;
        closed[cur] = 1;
        if (cur == goal_stop) break;
        double d = dist[cur], cc = c[cur];
        int64_t x = cur % w, y = cur / w;
        for (int j = 0; j < 8; j++) {
            int64_t nx = x + DX[j], ny = y + DY[j];
            if (nx < 0 || nx >= w || ny < 0 || ny >= h) continue;
            int64_t n = ny * w + nx;
            double cn = c[n];
            if (cn == INFINITY || closed[n]) continue;
            double nd;
            if (j >= 4) {
                if (c[cur + DX[j]] == INFINITY || c[cur + DY[j] * w] == INFINITY) continue;
                nd = d + (cc + cn) * hd;
            } else {
                nd = d + (cc + cn) * hs;
            }
            if (nd < dist[n]) {
                dist[n] = nd;
                link[n] = cur;
                double key = nd;
                if (astar) {
                    int64_t dx = llabs(nx - gx), dy = llabs(ny - gy);
                    int64_t mx = dx >= dy ? dx : dy, mn = dx >= dy ? dy : dx;
                    key = nd + hw * ((double)mx + k * (double)mn);
                }
                if (heap_push(&heap, key, n) < 0) { free(heap.a); return -1; }
            }
        }
    }
    free(heap.a);
    return 0;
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
    PyObject *co;
    Py_ssize_t w, h, s, g;
    double hs, hd, hw, k;
    if (!PyArg_ParseTuple(args, "Onnnndddd", &co, &w, &h, &s, &g, &hs, &hd, &hw, &k)) return NULL;
    if (w <= 0 || h <= 0) { PyErr_SetString(PyExc_ValueError, "width and height must be positive"); return NULL; }
    Py_ssize_t n_cells = w * h;
    if (check_cell("start", s, n_cells) < 0 || check_cell("goal", g, n_cells) < 0) return NULL;
    Py_buffer cb;
    if (get_buf(co, &cb, "cost", 'd', n_cells, 0) < 0) return NULL;
    double *dist = (double *)malloc(sizeof(double) * n_cells);
    int64_t *parent = (int64_t *)malloc(sizeof(int64_t) * n_cells);
    unsigned char *closed = (unsigned char *)malloc((size_t)n_cells);
    PyObject *out = NULL;
    int rc = -1;
    if (dist && parent && closed) {
        Py_BEGIN_ALLOW_THREADS
        rc = run((const double *)cb.buf, w, h, s, g, hs, hd, hw, k, dist, parent, closed);
        Py_END_ALLOW_THREADS
    }
    if (rc < 0) {
        PyErr_NoMemory();
    } else if (!closed[g]) {
        Py_INCREF(Py_None);
        out = Py_None;
    } else {
        Py_ssize_t len = 1;
        for (int64_t c = g; c != s; c = parent[c]) len++;
        PyObject *path = PyList_New(len);
        if (path) {
            Py_ssize_t i = len - 1;
            int64_t c = g;
            for (;;) {
                PyObject *v = PyLong_FromLongLong(c);
                if (!v) { Py_CLEAR(path); break; }
                PyList_SET_ITEM(path, i, v);
                if (c == s) break;
                c = parent[c];
                i--;
            }
        }
        if (path) out = Py_BuildValue("(Nd)", path, dist[g]);
    }
    free(dist);
    free(parent);
    free(closed);
    PyBuffer_Release(&cb);
    return out;
}

/* dijkstra(cost, w, h, goal, hs, hd, dist_out, nxt_out) -> None; fills dist_out (float64) and nxt_out (int64) */
static PyObject *py_dijkstra(PyObject *self, PyObject *args) {
    PyObject *co, *do_, *no;
    Py_ssize_t w, h, g;
    double hs, hd;
    if (!PyArg_ParseTuple(args, "OnnnddOO", &co, &w, &h, &g, &hs, &hd, &do_, &no)) return NULL;
    if (w <= 0 || h <= 0) { PyErr_SetString(PyExc_ValueError, "width and height must be positive"); return NULL; }
    Py_ssize_t n_cells = w * h;
    if (check_cell("goal", g, n_cells) < 0) return NULL;
    Py_buffer cb, db, nb;
    if (get_buf(co, &cb, "cost", 'd', n_cells, 0) < 0) return NULL;
    if (get_buf(do_, &db, "dist", 'd', n_cells, 1) < 0) { PyBuffer_Release(&cb); return NULL; }
    if (get_buf(no, &nb, "nxt", 'q', n_cells, 1) < 0) { PyBuffer_Release(&cb); PyBuffer_Release(&db); return NULL; }
    unsigned char *closed = (unsigned char *)malloc((size_t)n_cells);
    int rc = -1;
    if (closed) {
        Py_BEGIN_ALLOW_THREADS
        rc = run((const double *)cb.buf, w, h, g, -1, hs, hd, 0.0, 0.0, (double *)db.buf, (int64_t *)nb.buf, closed);
        Py_END_ALLOW_THREADS
    }
    free(closed);
    PyBuffer_Release(&cb);
    PyBuffer_Release(&db);
    PyBuffer_Release(&nb);
    if (rc < 0) return PyErr_NoMemory();
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"astar", py_astar, METH_VARARGS, "astar(cost, w, h, start, goal, hs, hd, hw, k) -> (cells, cost) | None"},
    {"dijkstra", py_dijkstra, METH_VARARGS, "dijkstra(cost, w, h, goal, hs, hd, dist_out, nxt_out) -> None"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_search", "Grid A* and Dijkstra (see search.py).", -1,
                                    methods};

PyMODINIT_FUNC PyInit__search(void) { return PyModule_Create(&module); }
