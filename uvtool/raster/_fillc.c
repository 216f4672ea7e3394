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

static PyMethodDef methods[] = {
    {"fill_set", fill_set, METH_VARARGS, "fill_set(image, starts, lengths): image[s:s + l] = 1 for each run"},
    {"fill_labels", fill_labels, METH_VARARGS,
     "fill_labels(image, starts, lengths, labels, multi): the run's label where none, multi where another"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_fillc", "Compiled run fills of uvtool.raster.fill.", -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__fillc(void) { return PyModule_Create(&module); }
