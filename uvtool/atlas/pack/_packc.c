/* The occupancy-grid placement of uvtool.atlas.pack.grid as a compiled loop.
 *
 * Same tables, same search, same result as the numpy `grid.Atlas` (tests/atlas/test_pack_compiled.py
 * compares them placement for placement): per column i of an R x R cell grid, nocc[i][j]
 * (j <= R) is the lowest occupied row >= j (R: the border), nfree[i][j] the lowest free row
 * >= j (NONE: none); ffit[i][k] the first row starting a free stretch of at least thr[k]
 * rows (a lower bound on where a run of that length can start); sky[i] the first row above
 * every occupied cell.
 *
 * `best` returns the candidate (orientation, column offset) whose lowest free row offset y
 * gives the lowest key y + kh (ties: lower offset, then first orientation), over the offsets
 * 0..R-w at a stride of max(1, w / 8) and then every offset around the winner, exactly as
 * `grid.place` does with `Atlas.lowest`. Each candidate climbs from its first-fit lower bound
 * past the occupied cells its runs meet; candidates are taken in the order of their bounds and
 * given up once their key passes the best one found. `put` occupies a footprint and rewrites
 * the tables of its columns from its top row down to where they no longer change.
 *
 * Only the buffer protocol is used (no numpy headers): runs come as int32 (a, 3) rows
 * (column, first row, last row) sorted by column, options as int32 rows
 * (first run, run count, width, height, key height).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define NONE (1 << 29)
#define STRIDE 8
#define FIT_CLASSES 4

typedef struct {
    PyObject_HEAD
    int R, K;
    int32_t *nocc, *nfree, *ffit, *thr, *lg, *sky;
    long top;
} Atlas;

typedef struct {
    int o, x;
    long kb, y0; /* lower bound on the key, on the row offset */
} Cand;

static void atlas_free_tables(Atlas *a)
{
    free(a->nocc);
    free(a->nfree);
    free(a->ffit);
    free(a->thr);
    free(a->lg);
    free(a->sky);
    a->nocc = a->nfree = a->ffit = a->thr = a->lg = a->sky = NULL;
}

static void Atlas_dealloc(Atlas *a)
{
    atlas_free_tables(a);
    Py_TYPE(a)->tp_free((PyObject *)a);
}

static int Atlas_init(Atlas *a, PyObject *args, PyObject *kw)
{
    int R;
    (void)kw;
    if (!PyArg_ParseTuple(args, "i", &R))
        return -1;
    if (R < 1 || R > (1 << 20)) {
        PyErr_SetString(PyExc_ValueError, "Atlas: R out of range");
        return -1;
    }
    atlas_free_tables(a);
    a->R = R;
    /* length classes: ceil(2^(k / FIT_CLASSES)), distinct, up to R (as grid.Atlas) */
    int bits = 0;
    while ((R >> bits) > 0)
        bits++;
    int cap = FIT_CLASSES * bits + 1;
    a->thr = malloc(sizeof(int32_t) * cap);
    size_t L = (size_t)R + 1;
    a->nocc = malloc(sizeof(int32_t) * L * R);
    a->nfree = malloc(sizeof(int32_t) * L * R);
    a->lg = malloc(sizeof(int32_t) * L);
    a->sky = calloc(R, sizeof(int32_t));
    if (!a->thr || !a->nocc || !a->nfree || !a->lg || !a->sky) {
        atlas_free_tables(a);
        PyErr_NoMemory();
        return -1;
    }
    int K = 0;
    for (int k = 0; k < FIT_CLASSES * bits; k++) {
        int t = (int)ceil(pow(2.0, (double)k / FIT_CLASSES) - 1e-9);
        if (t > R)
            break;
        if (K == 0 || t != a->thr[K - 1])
            a->thr[K++] = t;
    }
    a->K = K;
    for (int l = 0, k = -1; l <= R; l++) {
        while (k + 1 < K && a->thr[k + 1] <= l)
            k++;
        a->lg[l] = k;
    }
    a->ffit = calloc((size_t)R * K, sizeof(int32_t));
    if (!a->ffit) {
        atlas_free_tables(a);
        PyErr_NoMemory();
        return -1;
    }
    for (int i = 0; i < R; i++) {
        int32_t *no = a->nocc + (size_t)i * L, *nf = a->nfree + (size_t)i * L;
        for (int j = 0; j <= R; j++) {
            no[j] = R;
            nf[j] = j;
        }
        nf[R] = NONE;
    }
    a->top = 0;
    return 0;
}

/* Lowest row offset >= y at which every run of the footprint meets only free cells, given up
 * (-1) once the key passes `bound` or the footprint passes the top. */
static long climb(const Atlas *a, const int32_t *ru, int na, int x, long y, int h, int kh, long bound)
{
    const int R = a->R;
    const size_t L = (size_t)R + 1;
    if (y + kh > bound || y + h > R)
        return -1;
    for (;;) {
        int moved = 0;
        for (int r = 0; r < na; r++) {
            const int32_t *rr = ru + 3 * r;
            const size_t base = (size_t)(x + rr[0]) * L;
            const long len1 = rr[2] - rr[1];
            const long p = y + rr[1];
            const long o = a->nocc[base + p];
            if (o > p + len1)
                continue;
            /* the first free row above o starting a stretch longer than len1 */
            long j = a->nfree[base + o];
            while (j < R) {
                long nx = a->nocc[base + j];
                if (nx - j > len1)
                    break;
                j = a->nfree[base + nx];
            }
            if (j >= R)
                return -1;
            y = j - rr[1];
            moved = 1;
            if (y + kh > bound || y + h > R)
                return -1;
        }
        if (!moved)
            return y;
    }
}

/* candidate order: bound on the key, then offset, then orientation (a strict total order) */
static inline int cand_less(const Cand *a, const Cand *b)
{
    if (a->kb != b->kb)
        return a->kb < b->kb;
    if (a->x != b->x)
        return a->x < b->x;
    return a->o < b->o;
}

/* restore the min-heap property below position i of the m candidates */
static void sift_down(Cand *h, size_t m, size_t i)
{
    Cand c = h[i];
    for (;;) {
        size_t k = 2 * i + 1;
        if (k >= m)
            break;
        if (k + 1 < m && cand_less(&h[k + 1], &h[k]))
            k++;
        if (!cand_less(&h[k], &c))
            break;
        h[i] = h[k];
        i = k;
    }
    h[i] = c;
}

/* The winner over orientations `os` (n of them) and offsets x0[o]..x1[o] at stride st[o]; bound:
 * a key known to be reached (or LONG_MAX). Returns 0 and (bo, bx, by), 1 when nothing fits,
 * -1 on memory failure. */
static int search(const Atlas *a, const int32_t *ru, const int32_t *meta, int n, const int *x0, const int *x1,
                  const int *st, long bound, int *bo, int *bx, long *by)
{
    const int R = a->R, K = a->K;
    size_t nc = 0;
    for (int o = 0; o < n; o++)
        if (x1[o] >= x0[o])
            nc += (size_t)((x1[o] - x0[o]) / st[o] + 1);
    Cand *cs = malloc(sizeof(Cand) * (nc ? nc : 1));
    if (!cs)
        return -1;
    size_t m = 0;
    for (int o = 0; o < n; o++) {
        const int32_t *mo = meta + 5 * o;
        const int32_t *rr = ru + 3 * (size_t)mo[0];
        const int na = mo[1], h = mo[3], kh = mo[4];
        for (int x = x0[o]; x <= x1[o]; x += st[o]) {
            long lb = 0, ys = 0;
            int r = 0;
            for (; r < na; r++) {
                const int c = x + rr[3 * r];
                const long j0 = rr[3 * r + 1];
                const long f = a->ffit[(size_t)c * K + a->lg[rr[3 * r + 2] - j0 + 1]] - j0;
                const long s = a->sky[c] - j0;
                if (f > lb)
                    lb = f;
                if (s > ys)
                    ys = s;
                /* past the bound: no candidate, and (a first fit is never above the sky: lb <= ys)
                 * no better skyline key either */
                if (lb + kh > bound)
                    break;
            }
            if (r < na)
                continue;
            /* the skyline drop is free: a feasible key */
            if (ys + h <= R && ys + kh < bound)
                bound = ys + kh;
            if (lb + h > R)
                continue;
            cs[m].o = o;
            cs[m].x = x;
            cs[m].kb = lb + kh;
            cs[m].y0 = lb;
            m++;
        }
    }
    /* only the candidates whose bound can still reach the skyline's key, best bound first */
    size_t keep = 0;
    for (size_t i = 0; i < m; i++)
        if (cs[i].kb <= bound)
            cs[keep++] = cs[i];
    m = keep;
    /* taken in that order from a heap: the search usually stops after a few of them, so a full
     * sort would cost more than everything else */
    for (size_t i = m / 2; i-- > 0;)
        sift_down(cs, m, i);
    int found = 0;
    while (m > 0) {
        const Cand c = cs[0];
        cs[0] = cs[--m];
        sift_down(cs, m, 0);
        if (c.kb > bound)
            break;
        const int32_t *mo = meta + 5 * c.o;
        long y = climb(a, ru + 3 * (size_t)mo[0], mo[1], c.x, c.y0, mo[3], mo[4], bound);
        if (y < 0)
            continue;
        long key = y + mo[4];
        if (!found || key < bound || (key == bound && (c.x < *bx || (c.x == *bx && c.o < *bo)))) {
            found = 1;
            bound = key;
            *bo = c.o;
            *bx = c.x;
            *by = y;
        }
    }
    free(cs);
    return found ? 0 : 1;
}

static int get_buffers(PyObject *ruo, PyObject *metao, Py_buffer *rb, Py_buffer *mb)
{
    if (PyObject_GetBuffer(ruo, rb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0)
        return -1;
    if (PyObject_GetBuffer(metao, mb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyBuffer_Release(rb);
        return -1;
    }
    if (rb->itemsize != 4 || mb->itemsize != 4 || rb->len % 12 || mb->len % 20) {
        PyBuffer_Release(rb);
        PyBuffer_Release(mb);
        PyErr_SetString(PyExc_ValueError, "Atlas: runs must be int32 (a, 3), options int32 (n, 5)");
        return -1;
    }
    return 0;
}

/* Checks that every option's runs stay inside its box and the grid (no read out of bounds). */
static int check_options(const Atlas *a, const int32_t *ru, Py_ssize_t nru, const int32_t *meta, int n)
{
    for (int o = 0; o < n; o++) {
        const int32_t *mo = meta + 5 * o;
        if (mo[0] < 0 || mo[1] < 1 || (Py_ssize_t)mo[0] + mo[1] > nru || mo[2] < 1 || mo[2] > a->R || mo[3] < 1 ||
            mo[3] > a->R)
            return -1;
        for (int r = 0; r < mo[1]; r++) {
            const int32_t *rr = ru + 3 * ((size_t)mo[0] + r);
            if (rr[0] < 0 || rr[0] >= mo[2] || rr[1] < 0 || rr[2] < rr[1] || rr[2] >= mo[3])
                return -1;
        }
    }
    return 0;
}

static PyObject *Atlas_best(Atlas *a, PyObject *args)
{
    PyObject *ruo, *metao;
    if (!PyArg_ParseTuple(args, "OO", &ruo, &metao))
        return NULL;
    Py_buffer rb, mb;
    if (get_buffers(ruo, metao, &rb, &mb) < 0)
        return NULL;
    const int32_t *ru = rb.buf, *meta = mb.buf;
    int n = (int)(mb.len / 20);
    PyObject *res = NULL;
    int *x0 = malloc(sizeof(int) * 3 * (n ? n : 1));
    if (!x0) {
        PyErr_NoMemory();
        goto done;
    }
    int *x1 = x0 + n, *st = x0 + 2 * n;
    if (check_options(a, ru, rb.len / 12, meta, n) < 0) {
        PyErr_SetString(PyExc_ValueError, "Atlas.best: runs outside their footprint or the grid");
        goto done;
    }
    for (int o = 0; o < n; o++) {
        x0[o] = 0;
        x1[o] = a->R - meta[5 * o + 2];
        st[o] = meta[5 * o + 2] / STRIDE > 1 ? meta[5 * o + 2] / STRIDE : 1;
    }
    int bo = 0, bx = 0, rc;
    long by = 0;
    Py_BEGIN_ALLOW_THREADS
    rc = search(a, ru, meta, n, x0, x1, st, LONG_MAX, &bo, &bx, &by);
    if (rc == 0 && st[bo] > 1) {
        /* every offset around the coarse winner, starting from its key */
        const int s = st[bo], w = meta[5 * bo + 2];
        const long known = by + meta[5 * bo + 4];
        int lo = bx - s + 1 > 0 ? bx - s + 1 : 0, hi = bx + s - 1 < a->R - w ? bx + s - 1 : a->R - w;
        int one = 1, o2 = 0;
        long y2 = 0;
        int x2 = 0;
        rc = search(a, ru, meta + 5 * bo, 1, &lo, &hi, &one, known, &o2, &x2, &y2);
        if (rc == 0) {
            bx = x2;
            by = y2;
        }
    }
    Py_END_ALLOW_THREADS
    if (rc < 0)
        PyErr_NoMemory();
    else if (rc == 1) {
        Py_INCREF(Py_None);
        res = Py_None;
    } else
        res = Py_BuildValue("iil", bo, bx, by);
done:
    free(x0);
    PyBuffer_Release(&rb);
    PyBuffer_Release(&mb);
    return res;
}

/* The first-fit entries of column c from row lo on (the tables changed from lo up): an entry
 * below lo points at a stretch that, with every stretch under it, is unchanged; the others are
 * found again by hopping up the free stretches from lo. */
static void refit(Atlas *a, int c, long lo)
{
    const int R = a->R, K = a->K;
    const size_t base = (size_t)c * (R + 1);
    int32_t *ff = a->ffit + (size_t)c * K;
    int done = -1;
    while (done + 1 < K && ff[done + 1] < lo)
        done++;
    long j = a->nfree[base + lo];
    while (j < R && done < K - 1) {
        long e = a->nocc[base + j];
        int k = a->lg[e - j];
        for (int q = done + 1; q <= k; q++)
            ff[q] = (int32_t)j;
        if (k > done)
            done = k;
        j = a->nfree[base + e];
    }
    for (int q = done + 1; q < K; q++)
        ff[q] = R;
}

/* Occupy the na runs rr (sorted by column) at offset (x, y), footprint height h. */
static void put_runs(Atlas *a, const int32_t *rr, int na, int x, long y, int h)
{
    const int R = a->R;
    const size_t L = (size_t)R + 1;
    for (int r0 = 0; r0 < na;) {
        int r1 = r0;
        while (r1 < na && rr[3 * r1] == rr[3 * r0])
            r1++;
        const int c = x + rr[3 * r0];
        const size_t base = (size_t)c * L;
        int32_t *no = a->nocc + base, *nf = a->nfree + base;
        long lo = R, hi = -1;
        for (int r = r0; r < r1; r++) { /* mark the new cells occupied (nocc[j] == j) */
            const long j0 = y + rr[3 * r + 1], j1 = y + rr[3 * r + 2];
            for (long j = j0; j <= j1; j++)
                no[j] = (int32_t)j;
            if (j0 < lo)
                lo = j0;
            if (j1 > hi)
                hi = j1;
        }
        /* suffix minima from the top new row down; below the lowest one, stop where nothing changes */
        long j = hi;
        for (; j >= 0; j--) {
            const int occ = no[j] == j;
            const int32_t vo = occ ? (int32_t)j : no[j + 1], vf = occ ? nf[j + 1] : (int32_t)j;
            if (j < lo && vo == no[j] && vf == nf[j])
                break;
            no[j] = vo;
            nf[j] = vf;
        }
        if (hi + 1 > a->sky[c])
            a->sky[c] = (int32_t)(hi + 1);
        refit(a, c, j + 1);
        r0 = r1;
    }
    if (y + h > a->top)
        a->top = y + h;
}

static PyObject *Atlas_put(Atlas *a, PyObject *args)
{
    PyObject *ruo, *metao;
    int o, x;
    long y;
    if (!PyArg_ParseTuple(args, "OOiil", &ruo, &metao, &o, &x, &y))
        return NULL;
    Py_buffer rb, mb;
    if (get_buffers(ruo, metao, &rb, &mb) < 0)
        return NULL;
    const int32_t *ru = rb.buf, *meta = mb.buf;
    const int n = (int)(mb.len / 20), R = a->R;
    if (o < 0 || o >= n || check_options(a, ru, rb.len / 12, meta + 5 * o, 1) < 0 || x < 0 ||
        x + meta[5 * o + 2] > R || y < 0 || y + meta[5 * o + 3] > R) {
        PyBuffer_Release(&rb);
        PyBuffer_Release(&mb);
        PyErr_SetString(PyExc_ValueError, "Atlas.put: footprint outside the grid");
        return NULL;
    }
    put_runs(a, ru + 3 * (size_t)meta[5 * o], meta[5 * o + 1], x, y, meta[5 * o + 3]);
    PyBuffer_Release(&rb);
    PyBuffer_Release(&mb);
    Py_RETURN_NONE;
}

/* The winner of `best` and, when there is one, its footprint occupied (one call per chart). */
static PyObject *Atlas_place(Atlas *a, PyObject *args)
{
    PyObject *res = Atlas_best(a, args);
    if (res == NULL || res == Py_None)
        return res;
    PyObject *ruo = PyTuple_GET_ITEM(args, 0), *metao = PyTuple_GET_ITEM(args, 1);
    int o, x;
    long y;
    if (!PyArg_ParseTuple(res, "iil", &o, &x, &y)) {
        Py_DECREF(res);
        return NULL;
    }
    Py_buffer rb, mb;
    if (get_buffers(ruo, metao, &rb, &mb) < 0) {
        Py_DECREF(res);
        return NULL;
    }
    const int32_t *meta = mb.buf;
    put_runs(a, (const int32_t *)rb.buf + 3 * (size_t)meta[5 * o], meta[5 * o + 1], x, y, meta[5 * o + 3]);
    PyBuffer_Release(&rb);
    PyBuffer_Release(&mb);
    return res;
}

static PyObject *Atlas_get_top(Atlas *a, void *closure)
{
    (void)closure;
    return PyLong_FromLong(a->top);
}

/* reset(): the empty grid again, rewriting only the columns' entries below their sky (put
 * changes no entry above a column's highest occupied row: the rest are as Atlas_init left
 * them); cheaper than a new Atlas, whose tables are fresh pages to fault in. */
static PyObject *Atlas_reset(Atlas *a, PyObject *noargs)
{
    (void)noargs;
    const int R = a->R, K = a->K;
    const size_t L = (size_t)R + 1;
    for (int i = 0; i < R; i++) {
        const int32_t s = a->sky[i];
        if (s <= 0)
            continue;
        int32_t *no = a->nocc + (size_t)i * L, *nf = a->nfree + (size_t)i * L;
        for (int32_t j = 0; j < s; j++) {
            no[j] = R;
            nf[j] = j;
        }
        memset(a->ffit + (size_t)i * K, 0, sizeof(int32_t) * (size_t)K);
        a->sky[i] = 0;
    }
    a->top = 0;
    Py_RETURN_NONE;
}

static PyMethodDef Atlas_methods[] = {
    {"reset", (PyCFunction)Atlas_reset, METH_NOARGS, "reset(): empty the grid (as a new Atlas of the same size)"},
    {"best", (PyCFunction)Atlas_best, METH_VARARGS,
     "best(runs, options) -> (orientation, x, y) of the lowest key, or None when nothing fits"},
    {"put", (PyCFunction)Atlas_put, METH_VARARGS, "put(runs, options, orientation, x, y): occupy a footprint"},
    {"place", (PyCFunction)Atlas_place, METH_VARARGS,
     "place(runs, options) -> best(runs, options), whose footprint is then occupied (None: nothing fits)"},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef Atlas_getset[] = {
    {"top", (getter)Atlas_get_top, NULL, "first row above every placed footprint", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject AtlasType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "uvtool.atlas.pack._packc.Atlas",
    .tp_doc = "Atlas(R): occupancy of an R x R cell grid (see uvtool.atlas.pack.grid)",
    .tp_basicsize = sizeof(Atlas),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Atlas_init,
    .tp_dealloc = (destructor)Atlas_dealloc,
    .tp_methods = Atlas_methods,
    .tp_getset = Atlas_getset,
};


/* ---- footprint runs (uvtool.atlas.pack.footprint.Charts.footprints) ---- */

typedef struct {
    int64_t *v;
    size_t n, cap;
} Vec;

static int vec_reserve(Vec *b, size_t more)
{
    if (b->n + more <= b->cap)
        return 0;
    size_t cap = b->cap ? b->cap : 3 * 1024;
    while (cap < b->n + more)
        cap *= 2;
    int64_t *v = realloc(b->v, sizeof(int64_t) * cap);
    if (!v)
        return -1;
    b->v = v;
    b->cap = cap;
    return 0;
}

static int vec_push3(Vec *b, int64_t a, int64_t c, int64_t d)
{
    if (b->n + 3 > b->cap) {
        size_t cap = b->cap ? 2 * b->cap : 3 * 1024;
        int64_t *v = realloc(b->v, sizeof(int64_t) * cap);
        if (!v)
            return -1;
        b->v = v;
        b->cap = cap;
    }
    b->v[b->n++] = a;
    b->v[b->n++] = c;
    b->v[b->n++] = d;
    return 0;
}

/* eight cells at once (bool bytes: 0 or 1), for skipping empty and full stretches of a row */
#define ONES8 0x0101010101010101ULL
static inline uint64_t load8(const uint8_t *p)
{
    uint64_t v;
    memcpy(&v, p, 8);
    return v;
}

/* The h x w block B dilated by d (a (2d + 1)^2 square, within the block) into out, by rows:
 * tmp's row j is the or of B's rows j - d .. j + d, out's value i the or of tmp's i - d .. i + d. */
static void dilate_block(const uint8_t *B, uint8_t *tmp, uint8_t *out, long h, long w, long d)
{
    for (long j = 0; j < h; j++) {
        uint8_t *t = tmp + j * w;
        const long a = j - d > 0 ? j - d : 0, b = j + d < h - 1 ? j + d : h - 1;
        memcpy(t, B + a * w, w);
        for (long q = a + 1; q <= b; q++) {
            const uint8_t *src = B + q * w;
            for (long i = 0; i < w; i++)
                t[i] |= src[i];
        }
    }
    for (long j = 0; j < h; j++) {
        const uint8_t *t = tmp + j * w;
        uint8_t *o = out + j * w;
        memcpy(o, t, w);
        for (long k = 1; k <= d && k < w; k++) {
            for (long i = k; i < w; i++)
                o[i] |= t[i - k];
            for (long i = 0; i + k < w; i++)
                o[i] |= t[i + k];
        }
    }
}

/* footprint_runs(canvas, base, H, W, which, d) -> (cols, col_offsets, rows, row_offsets):
 * per chart c of `which`, its block canvas[base[c]:] of (H[c] + 2) x (W[c] + 1) cells (first
 * and last rows and last column empty), dilated by d cells (a (2d + 1)^2 square) and clipped
 * to the block's inside; then its vertical runs (i, j0, j1) by column then row and its
 * horizontal runs (j, i0, i1) by row then column, rows counted from the block's second row
 * (as footprint._runs with p = 1). All int64; offsets (len(which) + 1,). */
static PyObject *footprint_runs(PyObject *self, PyObject *args)
{
    PyObject *co, *bo, *ho, *wo, *so;
    long d;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOOl", &co, &bo, &ho, &wo, &so, &d))
        return NULL;
    Py_buffer cb, bb, hb, wb, sb;
    Py_buffer *bufs[5] = {&cb, &bb, &hb, &wb, &sb};
    PyObject *objs[5] = {co, bo, ho, wo, so};
    int got = 0;
    PyObject *res = NULL;
    Vec C = {0}, Rw = {0};
    int64_t *coff = NULL, *roff = NULL;
    uint8_t *img = NULL, *tmp = NULL;
    size_t *colpos = NULL, ccap = 0;
    long *colstart = NULL;
    for (; got < 5; got++)
        if (PyObject_GetBuffer(objs[got], bufs[got], PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0)
            goto done;
    if (cb.itemsize != 1 || bb.itemsize != 8 || hb.itemsize != 8 || wb.itemsize != 8 || sb.itemsize != 8 ||
        hb.len != bb.len || wb.len != bb.len || d < 0) {
        PyErr_SetString(PyExc_ValueError, "footprint_runs: canvas uint8/bool, base, H, W, which int64");
        goto done;
    }
    const uint8_t *canvas = cb.buf;
    const int64_t *base = bb.buf, *H = hb.buf, *W = wb.buf, *which = sb.buf;
    const Py_ssize_t nch = bb.len / 8, nsel = sb.len / 8;
    coff = malloc(sizeof(int64_t) * (nsel + 1));
    roff = malloc(sizeof(int64_t) * (nsel + 1));
    if (!coff || !roff)
        goto nomem;
    size_t cap = 0;
    coff[0] = roff[0] = 0;
    for (Py_ssize_t q = 0; q < nsel; q++) {
        const int64_t c = which[q];
        if (c < 0 || c >= nch || H[c] < 0 || W[c] < 0 || base[c] < 0 ||
            base[c] + (H[c] + 2) * (W[c] + 1) > cb.len) {
            PyErr_SetString(PyExc_ValueError, "footprint_runs: block outside the canvas");
            goto done;
        }
        const long h = (long)H[c] + 2, w = (long)W[c] + 1;
        const size_t area = (size_t)h * w;
        if (area > cap) {
            free(img);
            free(tmp);
            img = malloc(area);
            tmp = malloc(area);
            cap = area;
            if (!img || !tmp)
                goto nomem;
        }
        const uint8_t *B = canvas + base[c];
        if (d > 0) { /* over the whole block; then clipped */
            dilate_block(B, tmp, img, h, w, d);
            memset(img, 0, w);
            memset(img + (h - 1) * w, 0, w);
            for (long j = 0; j < h; j++)
                img[j * w + w - 1] = 0;
        } else
            memcpy(img, B, area);
        /* vertical runs, by column then row, from two scans of the rows: the runs starting in
         * each column counted, then written at their column's place (rows 0 and h - 1 are empty) */
        if ((size_t)w > ccap) {
            free(colpos);
            free(colstart);
            ccap = (size_t)w;
            colpos = malloc(sizeof(size_t) * ccap);
            colstart = malloc(sizeof(long) * ccap);
            if (!colpos || !colstart)
                goto nomem;
        }
        memset(colpos, 0, sizeof(size_t) * w);
        size_t nrun = 0;
        for (long j = 1; j < h - 1; j++) {
            const uint8_t *row = img + j * w, *below = row - w;
            for (long i = 0; i < w; i += 8) {
                if (i + 8 <= w && !(load8(row + i) & ~load8(below + i)))
                    continue; /* no run starts in these 8 columns (the common case inside a chart) */
                for (long e = i + 8 < w ? i + 8 : w; i < e; i++)
                    if (row[i] && !below[i])
                        colpos[i]++, nrun++;
                i -= 8;
            }
        }
        if (vec_reserve(&C, 3 * nrun) < 0)
            goto nomem;
        for (long i = 0, acc = 0; i < w; i++) { /* counts to first places */
            const size_t n = colpos[i];
            colpos[i] = C.n / 3 + acc;
            acc += (long)n;
        }
        for (long j = 1; j < h - 1; j++) {
            const uint8_t *row = img + j * w, *below = row - w, *above = row + w;
            for (long i = 0; i < w; i += 8) {
                if (i + 8 <= w) {
                    const uint64_t r8 = load8(row + i);
                    if (!(r8 & ~load8(below + i)) && !(r8 & ~load8(above + i)))
                        continue; /* no run starts or ends here */
                }
                for (long e = i + 8 < w ? i + 8 : w; i < e; i++) {
                    if (!row[i])
                        continue;
                    if (!below[i])
                        colstart[i] = j;
                    if (!above[i]) {
                        int64_t *o = C.v + 3 * colpos[i]++;
                        o[0] = i, o[1] = colstart[i] - 1, o[2] = j - 1;
                    }
                }
                i -= 8;
            }
        }
        C.n += 3 * nrun;
        for (long j = 1; j < h - 1; j++) { /* horizontal runs (the last column is empty: every run ends) */
            const uint8_t *row = img + j * w;
            for (long i = 0; i < w - 1; i++) {
                while (i + 8 <= w && !load8(row + i))
                    i += 8;
                if (i >= w - 1)
                    break;
                if (!row[i])
                    continue;
                long e = i;
                while (e + 9 <= w && load8(row + e + 1) == ONES8)
                    e += 8;
                while (row[e + 1])
                    e++;
                if (vec_push3(&Rw, j - 1, i, e) < 0)
                    goto nomem;
                i = e;
            }
        }
        coff[q + 1] = (int64_t)(C.n / 3);
        roff[q + 1] = (int64_t)(Rw.n / 3);
    }
    res = Py_BuildValue("y#y#y#y#", (char *)C.v, (Py_ssize_t)(C.n * 8), (char *)coff, (Py_ssize_t)((nsel + 1) * 8),
                        (char *)Rw.v, (Py_ssize_t)(Rw.n * 8), (char *)roff, (Py_ssize_t)((nsel + 1) * 8));
    goto done;
nomem:
    PyErr_NoMemory();
done:
    for (int k = 0; k < got; k++)
        PyBuffer_Release(bufs[k]);
    free(C.v);
    free(Rw.v);
    free(coff);
    free(roff);
    free(img);
    free(tmp);
    free(colpos);
    free(colstart);
    return res;
}

/* ---- orientations (uvtool.atlas.pack.grid._orientations) ---- */

typedef struct {
    int32_t *v;
    size_t n, cap;
} Vec32;

static int vec32_reserve(Vec32 *b, size_t more)
{
    if (b->n + more <= b->cap)
        return 0;
    size_t cap = b->cap ? b->cap : 1024;
    while (cap < b->n + more)
        cap *= 2;
    int32_t *v = realloc(b->v, sizeof(int32_t) * cap);
    if (!v)
        return -1;
    b->v = v;
    b->cap = cap;
    return 0;
}

/* orientations(variants, R, kw) -> (runs, options, turns) as int32 bytes: for each variant
 * (v, cols, rows, W, H) (int64 vertical and horizontal runs of a W x H cell footprint) and
 * each quarter turn k (grid.turned_runs), the turned vertical runs when the turn fits the
 * R x R square and its cells differ from every earlier option's (grid._orientations); options
 * rows (first run, run count, w, h, key height: grid.key_height), turns rows (k, v). */
static PyObject *orientations(PyObject *self, PyObject *args)
{
    PyObject *vars;
    int R;
    double kw;
    (void)self;
    if (!PyArg_ParseTuple(args, "Oid", &vars, &R, &kw))
        return NULL;
    PyObject *seq = PySequence_Fast(vars, "orientations: variants must be a sequence");
    if (!seq)
        return NULL;
    Vec32 RU = {0}, ME = {0}, KV = {0};
    int32_t *tmp = NULL;
    size_t tcap = 0;
    PyObject *res = NULL;
    const Py_ssize_t nv = PySequence_Fast_GET_SIZE(seq);
    for (Py_ssize_t q = 0; q < nv; q++) {
        int v, W, H;
        PyObject *co, *ro;
        if (!PyArg_ParseTuple(PySequence_Fast_GET_ITEM(seq, q), "iOOii", &v, &co, &ro, &W, &H))
            goto done;
        Py_buffer cb, rb;
        if (PyObject_GetBuffer(co, &cb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0)
            goto done;
        if (PyObject_GetBuffer(ro, &rb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
            PyBuffer_Release(&cb);
            goto done;
        }
        int bad = cb.itemsize != 8 || rb.itemsize != 8 || cb.len % 24 || rb.len % 24;
        const int64_t *cols = cb.buf, *rows = rb.buf;
        const size_t na = cb.len / 24, nb = rb.len / 24, big = na > nb ? na : nb;
        if (!bad && big * 3 > tcap) {
            free(tmp);
            tcap = big * 3;
            tmp = malloc(sizeof(int32_t) * tcap);
            bad = tmp ? 0 : 2;
        }
        for (int k = 0; k < 4 && !bad; k++) {
            const size_t n = k % 2 ? nb : na;
            const int w = k % 2 ? H : W, h = k % 2 ? W : H;
            if (w > R || h > R || n == 0)
                continue;
            for (size_t t = 0; t < n; t++) {
                int32_t *o = tmp + 3 * t;
                if (k == 0) {
                    const int64_t *c = cols + 3 * t;
                    o[0] = (int32_t)c[0], o[1] = (int32_t)c[1], o[2] = (int32_t)c[2];
                } else if (k == 1) { /* rows reversed: (H - 1 - j, i0, i1) */
                    const int64_t *r = rows + 3 * (n - 1 - t);
                    o[0] = (int32_t)(H - 1 - r[0]), o[1] = (int32_t)r[1], o[2] = (int32_t)r[2];
                } else if (k == 2) { /* columns reversed: (W - 1 - i, H - 1 - j1, H - 1 - j0) */
                    const int64_t *c = cols + 3 * (n - 1 - t);
                    o[0] = (int32_t)(W - 1 - c[0]), o[1] = (int32_t)(H - 1 - c[2]), o[2] = (int32_t)(H - 1 - c[1]);
                } else { /* rows in order: (j, W - 1 - i1, W - 1 - i0) */
                    const int64_t *r = rows + 3 * t;
                    o[0] = (int32_t)r[0], o[1] = (int32_t)(W - 1 - r[2]), o[2] = (int32_t)(W - 1 - r[1]);
                }
            }
            int dup = 0; /* a turn whose cells equal an earlier option's never wins: not searched */
            for (size_t e = 0; e < ME.n && !dup; e += 5)
                dup = ME.v[e + 1] == (int32_t)n && ME.v[e + 2] == w && ME.v[e + 3] == h &&
                      !memcmp(RU.v + 3 * (size_t)ME.v[e], tmp, sizeof(int32_t) * 3 * n);
            if (dup)
                continue;
            /* key height: kw times the mean row of the cells plus (1 - kw) times the top, rounded
             * half to even as Python's round (kw is 0, 1/2 or 1: every product exact) */
            int64_t num = 0, den = 0;
            for (size_t t = 0; t < n; t++) {
                const int64_t ln = (int64_t)tmp[3 * t + 2] - tmp[3 * t + 1] + 1;
                num += ((int64_t)tmp[3 * t + 1] + tmp[3 * t + 2]) * ln;
                den += ln;
            }
            const double com = (double)num / (2.0 * (double)den);
            const long kh = (long)nearbyint(kw * com + (1.0 - kw) * h);
            if (vec32_reserve(&RU, 3 * n) < 0 || vec32_reserve(&ME, 5) < 0 || vec32_reserve(&KV, 2) < 0) {
                bad = 2;
                break;
            }
            ME.v[ME.n++] = (int32_t)(RU.n / 3);
            ME.v[ME.n++] = (int32_t)n;
            ME.v[ME.n++] = w;
            ME.v[ME.n++] = h;
            ME.v[ME.n++] = (int32_t)kh;
            memcpy(RU.v + RU.n, tmp, sizeof(int32_t) * 3 * n);
            RU.n += 3 * n;
            KV.v[KV.n++] = k;
            KV.v[KV.n++] = v;
        }
        PyBuffer_Release(&cb);
        PyBuffer_Release(&rb);
        if (bad == 1) {
            PyErr_SetString(PyExc_ValueError, "orientations: runs must be int64 (a, 3)");
            goto done;
        }
        if (bad == 2) {
            PyErr_NoMemory();
            goto done;
        }
    }
    res = Py_BuildValue("y#y#y#", RU.v ? (char *)RU.v : "", (Py_ssize_t)(RU.n * 4), ME.v ? (char *)ME.v : "",
                        (Py_ssize_t)(ME.n * 4), KV.v ? (char *)KV.v : "", (Py_ssize_t)(KV.n * 4));
done:
    Py_DECREF(seq);
    free(RU.v);
    free(ME.v);
    free(KV.v);
    free(tmp);
    return res;
}

/* segment_cells(canvas, A, B, seg_chart, base, st, W, H, eps, piece): the cells of boundary
 * segments, as uvtool.atlas.pack.footprint.segment_cells (the same float64 operations in the
 * same order: the same cells). canvas uint8 (written), A and B (s, 2) float64, seg_chart (s,),
 * base (n + 1,), st, W, H (n,) int64. */
static PyObject *segment_cells(PyObject *self, PyObject *args)
{
    PyObject *o[8];
    double eps, piece;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOOOOOdd", &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6], &o[7], &eps, &piece))
        return NULL;
    Py_buffer b[8];
    int got = 0;
    PyObject *res = NULL;
    for (; got < 8; got++)
        if (PyObject_GetBuffer(o[got], &b[got], PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (got ? 0 : PyBUF_WRITABLE)) < 0)
            goto done;
    const Py_ssize_t ns = b[1].len / 16, n = b[5].len / 8;
    if (b[0].itemsize != 1 || b[1].itemsize != 8 || b[2].itemsize != 8 || b[1].len != b[2].len || b[1].len % 16 ||
        b[3].itemsize != 8 || b[3].len != ns * 8 || b[4].itemsize != 8 || b[4].len != (n + 1) * 8 ||
        b[5].itemsize != 8 || b[6].itemsize != 8 || b[6].len != n * 8 || b[7].itemsize != 8 || b[7].len != n * 8 ||
        !(piece > 0) || !(eps >= 0) || !(eps < 0.25)) {
        PyErr_SetString(PyExc_ValueError, "segment_cells: canvas uint8, A, B (s, 2) float64, int64 charts and blocks");
        goto done;
    }
    uint8_t *canvas = b[0].buf;
    const double *A = b[1].buf, *B = b[2].buf;
    const int64_t *sc = b[3].buf, *base = b[4].buf, *st = b[5].buf, *W = b[6].buf, *H = b[7].buf;
    for (Py_ssize_t c = 0; c < n; c++)
        if (W[c] < 0 || H[c] < 0 || st[c] < W[c] || base[c] < 0 || base[c] + (H[c] + 2) * st[c] > b[0].len) {
            PyErr_SetString(PyExc_ValueError, "segment_cells: a block outside the canvas");
            goto done;
        }
    for (Py_ssize_t k = 0; k < ns; k++) {
        const int64_t c = sc[k];
        const double ax = A[2 * k], ay = A[2 * k + 1], dx = B[2 * k] - ax, dy = B[2 * k + 1] - ay;
        if (c < 0 || c >= n || !isfinite(ax) || !isfinite(ay) || !isfinite(dx) || !isfinite(dy) ||
            fabs(dx) > 1e15 || fabs(dy) > 1e15) {
            PyErr_SetString(PyExc_ValueError, "segment_cells: a segment of no chart or not finite");
            goto done;
        }
        double mm = fabs(dx) > fabs(dy) ? fabs(dx) : fabs(dy), cn = ceil(mm / piece);
        const int64_t npc = cn > 1 ? (int64_t)cn : 1;
        for (int64_t q = 0; q < npc; q++) {
            const double t0 = (double)q / (double)npc, t1 = (double)(q + 1) / (double)npc;
            const double p0x = ax + dx * t0, p0y = ay + dy * t0, p1x = ax + dx * t1, p1y = ay + dy * t1;
            const double lox = p0x < p1x ? p0x : p1x, hix = p0x < p1x ? p1x : p0x;
            const double loy = p0y < p1y ? p0y : p1y, hiy = p0y < p1y ? p1y : p0y;
            const int64_t i0 = (int64_t)ceil(lox - eps) - 1, i1 = (int64_t)floor(hix + eps);
            const int64_t j0 = (int64_t)ceil(loy - eps) - 1, j1 = (int64_t)floor(hiy + eps);
            const double nx = p0y - p1y, ny = p1x - p0x, rad = (0.5 + eps) * (fabs(nx) + fabs(ny));
            for (int64_t j = j0 < 0 ? 0 : j0; j <= j1 && j < H[c]; j++) {
                const double fj = (double)j;
                if (!(fj - eps <= hiy && fj + 1.0 + eps >= loy))
                    continue;
                for (int64_t i = i0 < 0 ? 0 : i0; i <= i1 && i < W[c]; i++) {
                    const double fi = (double)i, dist = nx * (fi + 0.5 - p0x) + ny * (fj + 0.5 - p0y);
                    if (fi - eps <= hix && fi + 1.0 + eps >= lox && fabs(dist) <= rad)
                        canvas[base[c] + (j + 1) * st[c] + i] = 1;
                }
            }
        }
    }
    Py_INCREF(Py_None);
    res = Py_None;
done:
    while (got > 0)
        PyBuffer_Release(&b[--got]);
    return res;
}

/* winding_fill(canvas, delta): canvas[i] |= (delta[0] + .. + delta[i] != 0), one pass (the
 * footprints' winding numbers at cell centres from their row crossings; delta int32) */
static PyObject *winding_fill(PyObject *self, PyObject *args)
{
    PyObject *co, *dlo;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO", &co, &dlo))
        return NULL;
    Py_buffer cb, db;
    if (PyObject_GetBuffer(co, &cb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0)
        return NULL;
    if (PyObject_GetBuffer(dlo, &db, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyBuffer_Release(&cb);
        return NULL;
    }
    PyObject *res = NULL;
    if (cb.itemsize != 1 || db.itemsize != 4 || db.len != 4 * cb.len)
        PyErr_SetString(PyExc_ValueError, "winding_fill: canvas uint8 and delta int32 of one length");
    else {
        uint8_t *c = cb.buf;
        const int32_t *d = db.buf;
        uint32_t run = 0; /* (unsigned: wraps as numpy's int32 sum does, without undefined overflow) */
        for (Py_ssize_t i = 0; i < cb.len; i++) {
            run += (uint32_t)d[i];
            c[i] |= run != 0;
        }
        Py_INCREF(Py_None);
        res = Py_None;
    }
    PyBuffer_Release(&db);
    PyBuffer_Release(&cb);
    return res;
}

static PyMethodDef module_methods[] = {
    {"orientations", orientations, METH_VARARGS,
     "orientations(variants, R, kw) -> (runs, options, turns): every distinct quarter turn that fits, as int32 bytes"},
    {"footprint_runs", footprint_runs, METH_VARARGS,
     "footprint_runs(canvas, base, H, W, which, d) -> (cols, col_offsets, rows, row_offsets) as int64 bytes"},
    {"segment_cells", segment_cells, METH_VARARGS,
     "segment_cells(canvas, A, B, seg_chart, base, st, W, H, eps, piece): the cells boundary segments touch"},
    {"winding_fill", winding_fill, METH_VARARGS, "winding_fill(canvas, delta): canvas |= cumsum(delta) != 0"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef packc_module = {
    PyModuleDef_HEAD_INIT, "_packc", "Compiled loops of uvtool.atlas.pack: grid placement, footprint runs.", -1,
    module_methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__packc(void)
{
    if (PyType_Ready(&AtlasType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&packc_module);
    if (!m)
        return NULL;
    Py_INCREF(&AtlasType);
    if (PyModule_AddObject(m, "Atlas", (PyObject *)&AtlasType) < 0) {
        Py_DECREF(&AtlasType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
