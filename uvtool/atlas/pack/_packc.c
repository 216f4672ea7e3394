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

static int cand_cmp(const void *p, const void *q)
{
    const Cand *a = p, *b = q;
    if (a->kb != b->kb)
        return a->kb < b->kb ? -1 : 1;
    if (a->x != b->x)
        return a->x < b->x ? -1 : 1;
    return a->o < b->o ? -1 : (a->o > b->o);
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
            for (int r = 0; r < na; r++) {
                const int c = x + rr[3 * r];
                const long j0 = rr[3 * r + 1];
                const long f = a->ffit[(size_t)c * K + a->lg[rr[3 * r + 2] - j0 + 1]] - j0;
                const long s = a->sky[c] - j0;
                if (f > lb)
                    lb = f;
                if (s > ys)
                    ys = s;
            }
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
    qsort(cs, m, sizeof(Cand), cand_cmp);
    int found = 0;
    for (size_t i = 0; i < m; i++) {
        if (cs[i].kb > bound)
            break;
        const int32_t *mo = meta + 5 * cs[i].o;
        long y = climb(a, ru + 3 * (size_t)mo[0], mo[1], cs[i].x, cs[i].y0, mo[3], mo[4], bound);
        if (y < 0)
            continue;
        long key = y + mo[4];
        if (!found || key < bound || (key == bound && (cs[i].x < *bx || (cs[i].x == *bx && cs[i].o < *bo)))) {
            found = 1;
            bound = key;
            *bo = cs[i].o;
            *bx = cs[i].x;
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

/* The first-fit entries of column base (flat offset) from its free stretches, bottom up. */
static void refit(Atlas *a, int c)
{
    const int R = a->R, K = a->K;
    const size_t base = (size_t)c * (R + 1);
    int32_t *ff = a->ffit + (size_t)c * K;
    int done = -1;
    long j = a->nfree[base];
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
    const size_t L = (size_t)R + 1;
    if (o < 0 || o >= n || check_options(a, ru, rb.len / 12, meta + 5 * o, 1) < 0 || x < 0 ||
        x + meta[5 * o + 2] > R || y < 0 || y + meta[5 * o + 3] > R) {
        PyBuffer_Release(&rb);
        PyBuffer_Release(&mb);
        PyErr_SetString(PyExc_ValueError, "Atlas.put: footprint outside the grid");
        return NULL;
    }
    const int32_t *rr = ru + 3 * (size_t)meta[5 * o];
    const int na = meta[5 * o + 1];
    Py_BEGIN_ALLOW_THREADS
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
        for (long j = hi; j >= 0; j--) {
            const int occ = no[j] == j;
            const int32_t vo = occ ? (int32_t)j : no[j + 1], vf = occ ? nf[j + 1] : (int32_t)j;
            if (j < lo && vo == no[j] && vf == nf[j])
                break;
            no[j] = vo;
            nf[j] = vf;
        }
        if (hi + 1 > a->sky[c])
            a->sky[c] = (int32_t)(hi + 1);
        refit(a, c);
        r0 = r1;
    }
    Py_END_ALLOW_THREADS
    if (y + meta[5 * o + 3] > a->top)
        a->top = y + meta[5 * o + 3];
    PyBuffer_Release(&rb);
    PyBuffer_Release(&mb);
    Py_RETURN_NONE;
}

static PyObject *Atlas_get_top(Atlas *a, void *closure)
{
    (void)closure;
    return PyLong_FromLong(a->top);
}

static PyMethodDef Atlas_methods[] = {
    {"best", (PyCFunction)Atlas_best, METH_VARARGS,
     "best(runs, options) -> (orientation, x, y) of the lowest key, or None when nothing fits"},
    {"put", (PyCFunction)Atlas_put, METH_VARARGS, "put(runs, options, orientation, x, y): occupy a footprint"},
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

/* Or of each value's neighbours within d along rows of `n` values at `step` apart, from src
 * into dst (both with `count` such rows at `pitch` apart): nearest set value before and after. */
static void dilate_lines(const uint8_t *src, uint8_t *dst, long count, long pitch, long n, long step, long d)
{
    for (long l = 0; l < count; l++) {
        const uint8_t *a = src + l * pitch;
        uint8_t *b = dst + l * pitch;
        long last = -(d + 1) - 1;
        for (long k = 0; k < n; k++) { /* set within d before (or at) k */
            if (a[k * step])
                last = k;
            b[k * step] = k - last <= d;
        }
        long next = n + d + 1;
        for (long k = n - 1; k >= 0; k--) { /* set within d after k */
            if (a[k * step])
                next = k;
            if (next - k <= d)
                b[k * step] = 1;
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
        if (d > 0) { /* vertical then horizontal, over the whole block; then clipped */
            dilate_lines(B, tmp, w, 1, h, w, d);
            dilate_lines(tmp, img, h, w, w, 1, d);
            memset(img, 0, w);
            memset(img + (h - 1) * w, 0, w);
            for (long j = 0; j < h; j++)
                img[j * w + w - 1] = 0;
        } else
            memcpy(img, B, area);
        for (long i = 0; i < w - 1; i++) /* vertical runs */
            for (long j = 1; j < h - 1; j++) {
                if (!img[j * w + i])
                    continue;
                long e = j;
                while (img[(e + 1) * w + i])
                    e++;
                if (vec_push3(&C, i, j - 1, e - 1) < 0)
                    goto nomem;
                j = e;
            }
        for (long j = 1; j < h - 1; j++) /* horizontal runs */
            for (long i = 0; i < w - 1; i++) {
                if (!img[j * w + i])
                    continue;
                long e = i;
                while (img[j * w + e + 1])
                    e++;
                if (vec_push3(&Rw, j - 1, i, e) < 0)
                    goto nomem;
                i = e;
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
    return res;
}

static PyMethodDef module_methods[] = {
    {"footprint_runs", footprint_runs, METH_VARARGS,
     "footprint_runs(canvas, base, H, W, which, d) -> (cols, col_offsets, rows, row_offsets) as int64 bytes"},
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
