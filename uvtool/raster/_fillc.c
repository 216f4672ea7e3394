/* Filling runs of pixels into images: the inner loop of the rasterizers' consumers
 * (uvtool.raster.fill). Only the CPython API and the buffer protocol. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

/* the start, length and (for labels) value buffers, checked: int64 starts and lengths of equal
 * count, every run inside the image of n items */
static int runs_ok(Py_buffer *sb, Py_buffer *lb, Py_ssize_t n)
{
    if (sb->itemsize != 8 || lb->itemsize != 8 || sb->len != lb->len) {
        PyErr_SetString(PyExc_ValueError, "fill: starts and lengths must be int64 of one length");
        return 0;
    }
    const int64_t *s = sb->buf, *l = lb->buf;
    for (Py_ssize_t k = 0; k < sb->len / 8; k++)
        if (l[k] < 0 || s[k] < 0 || s[k] > n - l[k]) {
            PyErr_SetString(PyExc_ValueError, "fill: a run outside the image");
            return 0;
        }
    return 1;
}

/* The image (writable) and the starts and lengths of a call; 0 on success, -1 with the error
 * set and nothing held. */
static int get_image_runs(PyObject *io, PyObject *so, PyObject *lo, Py_buffer *ib, Py_buffer *sb, Py_buffer *lb)
{
    if (PyObject_GetBuffer(io, ib, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE | PyBUF_FORMAT) < 0)
        return -1;
    if (PyObject_GetBuffer(so, sb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyBuffer_Release(ib);
        return -1;
    }
    if (PyObject_GetBuffer(lo, lb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyBuffer_Release(sb);
        PyBuffer_Release(ib);
        return -1;
    }
    return 0;
}

static void release3(Py_buffer *a, Py_buffer *b, Py_buffer *c)
{
    PyBuffer_Release(a);
    PyBuffer_Release(b);
    PyBuffer_Release(c);
}

/* fill_set(image, starts, lengths): image[s:s + l] = 1 for each run (a bool or uint8 image). */
static PyObject *fill_set(PyObject *self, PyObject *args)
{
    PyObject *io, *so, *lo;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOO", &io, &so, &lo))
        return NULL;
    Py_buffer ib, sb, lb;
    if (get_image_runs(io, so, lo, &ib, &sb, &lb) < 0)
        return NULL;
    PyObject *res = NULL;
    if (ib.itemsize != 1)
        PyErr_SetString(PyExc_ValueError, "fill_set: the image must be bool or uint8");
    else if (runs_ok(&sb, &lb, ib.len)) {
        uint8_t *img = ib.buf;
        const int64_t *s = sb.buf, *l = lb.buf;
        for (Py_ssize_t k = 0; k < sb.len / 8; k++)
            memset(img + s[k], 1, (size_t)l[k]);
        Py_INCREF(Py_None);
        res = Py_None;
    }
    release3(&ib, &sb, &lb);
    return res;
}

#define FILL_LABELS(T)                                                                                                \
    do {                                                                                                              \
        T *img = ib.buf;                                                                                              \
        const T *lab = vb.buf, m = (T)multi;                                                                          \
        for (Py_ssize_t k = 0; k < sb.len / 8; k++) {                                                                 \
            const T c = lab[k];                                                                                       \
            T *p = img + s[k];                                                                                        \
            for (int64_t q = 0; q < l[k]; q++)                                                                        \
                p[q] = p[q] < 0 ? c : (p[q] == c ? c : m);                                                            \
        }                                                                                                             \
    } while (0)

/* fill_labels(image, starts, lengths, labels, multi): over each run, a pixel of no label (< 0)
 * takes the run's label, a pixel of another label becomes `multi` (int16 or int32 image and
 * labels, labels >= 0 and below multi). */
static PyObject *fill_labels(PyObject *self, PyObject *args)
{
    PyObject *io, *so, *lo, *vo;
    long multi;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOl", &io, &so, &lo, &vo, &multi))
        return NULL;
    Py_buffer ib, sb, lb, vb;
    if (get_image_runs(io, so, lo, &ib, &sb, &lb) < 0)
        return NULL;
    PyObject *res = NULL;
    if (PyObject_GetBuffer(vo, &vb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        release3(&ib, &sb, &lb);
        return NULL;
    }
    if ((ib.itemsize != 2 && ib.itemsize != 4) || vb.itemsize != ib.itemsize || vb.len / vb.itemsize != sb.len / 8)
        PyErr_SetString(PyExc_ValueError, "fill_labels: int16 or int32 image and one label per run of its type");
    else if (runs_ok(&sb, &lb, ib.len / ib.itemsize)) {
        const int64_t *s = sb.buf, *l = lb.buf;
        if (ib.itemsize == 2)
            FILL_LABELS(int16_t);
        else
            FILL_LABELS(int32_t);
        Py_INCREF(Py_None);
        res = Py_None;
    }
    PyBuffer_Release(&vb);
    release3(&ib, &sb, &lb);
    return res;
}

#define MAXOP(a, b) ((a) > (b) ? (a) : (b))
#define MINOP(a, b) ((a) < (b) ? (a) : (b))

/* Row operations of the proximity test, per label type (restrict: the compiler vectorizes
 * them): d[i] = op(a[i], b[i]) over n values, or in place a[i] = op(a[i], b[i]). */
#define ROW_OPS(T, S)                                                                                                 \
    static void max_##S(T *restrict d, const T *restrict a, const T *restrict b, Py_ssize_t n)                        \
    {                                                                                                                 \
        for (Py_ssize_t i = 0; i < n; i++)                                                                            \
            d[i] = MAXOP(a[i], b[i]);                                                                                 \
    }                                                                                                                 \
    static void min_##S(T *restrict d, const T *restrict a, const T *restrict b, Py_ssize_t n)                        \
    {                                                                                                                 \
        for (Py_ssize_t i = 0; i < n; i++)                                                                            \
            d[i] = MINOP(a[i], b[i]);                                                                                 \
    }                                                                                                                 \
    static void imax_##S(T *restrict a, const T *restrict b, Py_ssize_t n)                                           \
    {                                                                                                                 \
        for (Py_ssize_t i = 0; i < n; i++)                                                                            \
            a[i] = MAXOP(a[i], b[i]);                                                                                 \
    }                                                                                                                 \
    static void imin_##S(T *restrict a, const T *restrict b, Py_ssize_t n)                                           \
    {                                                                                                                 \
        for (Py_ssize_t i = 0; i < n; i++)                                                                            \
            a[i] = MINOP(a[i], b[i]);                                                                                 \
    }                                                                                                                 \
    /* pixels of row L (n) covered and with Hi = max(a, b) > Lo = min(c, d) */                                        \
    static Py_ssize_t count_##S(const T *restrict L, const T *restrict a, const T *restrict b, const T *restrict c,   \
                                const T *restrict d, Py_ssize_t n)                                                    \
    {                                                                                                                 \
        Py_ssize_t k = 0;                                                                                             \
        for (Py_ssize_t i = 0; i < n; i++)                                                                            \
            k += (L[i] >= 0) & (MAXOP(a[i], b[i]) > MINOP(c[i], d[i]));                                               \
        return k;                                                                                                     \
    }                                                                                                                 \
    /* columns c0 - p .. c0 + w + p - 1 of the row of labels L (R) into h (the largest label, none                    \
     * -1) and l (the smallest, none read as m and m as -1), columns outside the row as none;                         \
     * returns the covered pixels of columns c0 .. c0 + w - 1 */                                                      \
    static Py_ssize_t load_##S(T *restrict h, T *restrict l, const T *restrict L, Py_ssize_t R, Py_ssize_t c0,       \
                               Py_ssize_t w, Py_ssize_t p, T m)                                                       \
    {                                                                                                                 \
        Py_ssize_t a = c0 - p < 0 ? 0 : c0 - p, b = c0 + w + p > R ? R : c0 + w + p, k = 0;                          \
        for (Py_ssize_t i = 0; i < w + 2 * p; i++) {                                                                  \
            h[i] = (T)-1;                                                                                             \
            l[i] = m;                                                                                                 \
        }                                                                                                             \
        T *restrict hh = h + (a - (c0 - p)), *restrict ll = l + (a - (c0 - p));                                       \
        for (Py_ssize_t i = 0; i < b - a; i++) {                                                                      \
            T v = L[a + i];                                                                                           \
            hh[i] = v;                                                                                                \
            ll[i] = v < 0 ? m : (v == m ? (T)-1 : v);                                                                 \
        }                                                                                                             \
        for (Py_ssize_t i = c0; i < c0 + w; i++)                                                                      \
            k += L[i] >= 0;                                                                                           \
        return k;                                                                                                     \
    }
ROW_OPS(int16_t, i16)
ROW_OPS(int32_t, i32)

/* The proximity count of uvtool.raster.coverage.atlas_pixel_report on an R x R label image
 * (-1 no chart, 0 <= c < multi one chart, multi two or more): over each centred (2p+1)^2
 * window (outside: no chart), Hi the largest label and Lo the smallest with no chart read as
 * multi and multi as -1; a covered pixel counts when Hi > Lo. Windows by doubling: level k
 * holds the extremes of spans of 2^k values, a window is two overlapping spans of the largest
 * 2^K <= 2p + 1. Along each row between two buffers; down the columns streamed row by row
 * through rings of D rows per level (a few hundred kB: in cache), every operation a whole row. */
#define PROXIMITY(T, S)                                                                                               \
    do {                                                                                                              \
        const T *L = ib.buf, m = (T)multi;                                                                            \
        const Py_ssize_t size = 2 * p + 1, n = R + 2 * p, wv = pw(size), D = size + 1;                                \
        int K = 0;                                                                                                    \
        while (((Py_ssize_t)1 << K) < wv)                                                                             \
            K++;                                                                                                      \
        T *Hr = PyMem_Malloc(sizeof(T) * (size_t)((K + 1) * D * R + 1));                                              \
        T *Lr = PyMem_Malloc(sizeof(T) * (size_t)((K + 1) * D * R + 1));                                              \
        T *buf = PyMem_Malloc(sizeof(T) * (size_t)(4 * n));                                                           \
        if (!Hr || !Lr || !buf) {                                                                                     \
            PyMem_Free(Hr), PyMem_Free(Lr), PyMem_Free(buf);                                                          \
            PyErr_NoMemory();                                                                                         \
            break;                                                                                                    \
        }                                                                                                             \
        for (Py_ssize_t r = 0; r < n; r++) {                                                                          \
            T *hr = Hr + (r % D) * R, *lr = Lr + (r % D) * R;                                                         \
            const Py_ssize_t j = r - p;                                                                               \
            if (j >= 0 && j < R) { /* row j along its length */                                                      \
                T *h0 = buf, *h1 = buf + n, *l0 = buf + 2 * n, *l1 = buf + 3 * n, *t;                                 \
                covered += load_##S(h0, l0, L + j * R, R, 0, R, p, m);                                                \
                for (Py_ssize_t h = 1; 2 * h <= size; h *= 2) {                                                       \
                    max_##S(h1, h0, h0 + h, n - h);                                                                   \
                    min_##S(l1, l0, l0 + h, n - h);                                                                   \
                    t = h0, h0 = h1, h1 = t;                                                                          \
                    t = l0, l0 = l1, l1 = t;                                                                          \
                }                                                                                                     \
                max_##S(hr, h0, h0 + size - wv, R);                                                                   \
                min_##S(lr, l0, l0 + size - wv, R);                                                                   \
            } else { /* the p rows above and below: no chart */                                                       \
                for (Py_ssize_t i = 0; i < R; i++) {                                                                  \
                    hr[i] = (T)-1;                                                                                    \
                    lr[i] = m;                                                                                        \
                }                                                                                                     \
            }                                                                                                         \
            for (int k = 1; k <= K; k++) { /* level k at row r - 2^k + 1, from level k - 1 */                         \
                const Py_ssize_t q = r - ((Py_ssize_t)1 << k) + 1, e = q + ((Py_ssize_t)1 << (k - 1));                \
                if (q < 0)                                                                                            \
                    break;                                                                                            \
                max_##S(Hr + (k * D + q % D) * R, Hr + ((k - 1) * D + q % D) * R, Hr + ((k - 1) * D + e % D) * R, R); \
                min_##S(Lr + (k * D + q % D) * R, Lr + ((k - 1) * D + q % D) * R, Lr + ((k - 1) * D + e % D) * R, R); \
            }                                                                                                         \
            const Py_ssize_t o = r - size + 1, o2 = o + size - wv; /* output row o: spans at o and o2 */             \
            if (o >= 0)                                                                                               \
                overlapping += count_##S(L + o * R, Hr + (K * D + o % D) * R, Hr + (K * D + o2 % D) * R,             \
                                         Lr + (K * D + o % D) * R, Lr + (K * D + o2 % D) * R, R);                     \
        }                                                                                                             \
        PyMem_Free(Hr), PyMem_Free(Lr), PyMem_Free(buf);                                                              \
        ok = 1;                                                                                                       \
    } while (0)

/* the largest power of two <= s (s >= 1) */
static Py_ssize_t pw(Py_ssize_t s)
{
    Py_ssize_t w = 1;
    while (2 * w <= s)
        w *= 2;
    return w;
}

/* proximity(labels, R, p, multi) -> (overlapping, covered): the padding test of an atlas on its
 * R x R label image (int16 or int32, C-contiguous; see PROXIMITY) and its covered pixel count. */
static PyObject *proximity(PyObject *self, PyObject *args)
{
    PyObject *io;
    Py_ssize_t R, p;
    long multi;
    (void)self;
    if (!PyArg_ParseTuple(args, "Onnl", &io, &R, &p, &multi))
        return NULL;
    Py_buffer ib;
    if (PyObject_GetBuffer(io, &ib, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0)
        return NULL;
    long long overlapping = 0, covered = 0;
    int ok = 0;
    if ((ib.itemsize != 2 && ib.itemsize != 4) || R < 0 || p < 0 || p > (1 << 20) || ib.len != R * R * ib.itemsize)
        PyErr_SetString(PyExc_ValueError, "proximity: an int16 or int32 image of R x R labels and padding >= 0");
    else if (ib.itemsize == 2)
        PROXIMITY(int16_t, i16);
    else
        PROXIMITY(int32_t, i32);
    PyBuffer_Release(&ib);
    return ok ? Py_BuildValue("LL", overlapping, covered) : NULL;
}

static PyMethodDef methods[] = {
    {"fill_set", fill_set, METH_VARARGS, "fill_set(image, starts, lengths): image[s:s + l] = 1 for each run"},
    {"fill_labels", fill_labels, METH_VARARGS,
     "fill_labels(image, starts, lengths, labels, multi): the run's label where none, multi where another"},
    {"proximity", proximity, METH_VARARGS,
     "proximity(labels, R, p, multi) -> (overlapping, covered): the padding test of an atlas label image"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_fillc", "Compiled run fills of uvtool.raster.fill.", -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__fillc(void) { return PyModule_Create(&module); }
