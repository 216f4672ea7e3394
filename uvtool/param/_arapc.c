/* ARAP parameterization of a small chart, LSCM start included (uvtool.param.arap).
 *
 * The atlas flattens hundreds of charts of a few to a hundred vertices each; for those the numpy
 * path costs about 2 ms a chart in call overhead (some 700 numpy calls) for microseconds of
 * arithmetic. This is the same computation on dense matrices: the face frames and hat-function
 * gradients of uvtool.geometry.local_gradients, the cotangent stiffness, LSCM's Hermitian
 * conformal energy with uvtool.param.conformal.default_pins, and the local/global iteration of
 * uvtool.param.arap with its stopping rules. Only the CPython API and the buffer protocol.
 *
 * arap_small(V, F, iterations, tol, init) -> (UV, energies) or None
 *   V (n, 3) float64, F (m, 3) int64, init None or (n, 2) float64. None asks the caller to run
 *   the numpy path: no start and not one simple boundary loop (no boundary, several loops, a
 *   pinch vertex, an edge used twice the same way), a matrix that is not positive definite, or
 *   non-finite values; the numpy path then decides (and raises) exactly as before. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

/* charts up to this many vertices (dense n x n matrices, O(n^3) factorizations) */
#define MAX_N 160

typedef struct {
    double re, im;
} cplx;

/* The boundary loop of a disk as uvtool.topology.boundary_loops gives it (the half-edges used by
 * one face, followed in the faces' orientation from the smallest vertex): its length, or -1 when
 * the boundary is not one simple loop. loop (n,), work (4n + 3m + 1 int64). */
static Py_ssize_t disk_loop(const int64_t *F, Py_ssize_t m, Py_ssize_t n, int64_t *loop, int64_t *work)
{
    int64_t *start = work, *out = work + n + 1, *nxt = out + 3 * m, *cnt = nxt + n;
    memset(start, 0, sizeof(int64_t) * (size_t)(n + 1));
    for (Py_ssize_t h = 0; h < 3 * m; h++)
        start[F[h] + 1]++;
    for (Py_ssize_t v = 0; v < n; v++)
        start[v + 1] += start[v];
    memcpy(cnt, start, sizeof(int64_t) * (size_t)n);
    for (Py_ssize_t f = 0; f < m; f++)
        for (int k = 0; k < 3; k++)
            out[cnt[F[3 * f + k]]++] = F[3 * f + (k + 1) % 3];
    for (Py_ssize_t v = 0; v < n; v++)
        nxt[v] = -1;
    Py_ssize_t nb = 0;
    for (Py_ssize_t i = 0; i < n; i++)
        for (int64_t h = start[i]; h < start[i + 1]; h++) {
            int64_t j = out[h], uses = 0;
            for (int64_t g = start[i]; g < start[i + 1]; g++)
                uses += out[g] == j;
            if (uses > 1)
                return -1; /* the same half-edge twice: not a consistently oriented disk */
            for (int64_t g = start[j]; g < start[j + 1]; g++)
                uses += out[g] == i;
            if (uses == 1) {
                if (nxt[i] >= 0)
                    return -1; /* a pinch vertex */
                nxt[i] = j;
                nb++;
            }
        }
    if (nb < 3)
        return -1;
    int64_t s = 0;
    while (nxt[s] < 0)
        s++;
    Py_ssize_t len = 0;
    int64_t v = s;
    do {
        if (len >= nb)
            return -1;
        loop[len++] = v;
        v = nxt[v];
    } while (v != s && v >= 0);
    return (v == s && len == nb) ? len : -1;
}

/* The position in loop (len vertices) of the first vertex farthest from vertex v (argmax). */
static Py_ssize_t farthest(const double *V, const int64_t *loop, Py_ssize_t len, int64_t v)
{
    const double *P0 = V + 3 * v;
    Py_ssize_t best_k = 0;
    double best = -1.0;
    for (Py_ssize_t k = 0; k < len; k++) {
        const double *P = V + 3 * loop[k];
        double dx = P[0] - P0[0], dy = P[1] - P0[1], dz = P[2] - P0[2], dist = sqrt(dx * dx + dy * dy + dz * dz);
        if (dist > best) {
            best = dist;
            best_k = k;
        }
    }
    return best_k;
}

/* Cholesky factor L (lower, row-major N x N, in place) of a symmetric positive definite matrix;
 * 0 when a pivot is not positive and finite. */
static int cholesky(double *A, Py_ssize_t N)
{
    for (Py_ssize_t j = 0; j < N; j++) {
        double d = A[j * N + j];
        for (Py_ssize_t k = 0; k < j; k++)
            d -= A[j * N + k] * A[j * N + k];
        if (!(d > 0) || !isfinite(d))
            return 0;
        d = sqrt(d);
        A[j * N + j] = d;
        for (Py_ssize_t i = j + 1; i < N; i++) {
            double s = A[i * N + j];
            for (Py_ssize_t k = 0; k < j; k++)
                s -= A[i * N + k] * A[j * N + k];
            A[i * N + j] = s / d;
        }
    }
    return 1;
}

/* Solve L L^T x = b in place for `cols` interleaved columns (b[i * cols + c]). */
static void chol_solve(const double *L, Py_ssize_t N, double *b, int cols)
{
    for (int c = 0; c < cols; c++) {
        for (Py_ssize_t i = 0; i < N; i++) {
            double s = b[i * cols + c];
            for (Py_ssize_t k = 0; k < i; k++)
                s -= L[i * N + k] * b[k * cols + c];
            b[i * cols + c] = s / L[i * N + i];
        }
        for (Py_ssize_t i = N - 1; i >= 0; i--) {
            double s = b[i * cols + c];
            for (Py_ssize_t k = i + 1; k < N; k++)
                s -= L[k * N + i] * b[k * cols + c];
            b[i * cols + c] = s / L[i * N + i];
        }
    }
}

/* The same for a Hermitian positive definite matrix: A = L L^H. */
static int cholesky_c(cplx *A, Py_ssize_t N)
{
    for (Py_ssize_t j = 0; j < N; j++) {
        double d = A[j * N + j].re;
        for (Py_ssize_t k = 0; k < j; k++) {
            cplx l = A[j * N + k];
            d -= l.re * l.re + l.im * l.im;
        }
        if (!(d > 0) || !isfinite(d))
            return 0;
        d = sqrt(d);
        A[j * N + j].re = d;
        A[j * N + j].im = 0.0;
        for (Py_ssize_t i = j + 1; i < N; i++) {
            cplx s = A[i * N + j];
            for (Py_ssize_t k = 0; k < j; k++) { /* s -= L[i,k] conj(L[j,k]) */
                cplx a = A[i * N + k], b = A[j * N + k];
                s.re -= a.re * b.re + a.im * b.im;
                s.im -= a.im * b.re - a.re * b.im;
            }
            A[i * N + j].re = s.re / d;
            A[i * N + j].im = s.im / d;
        }
    }
    return 1;
}

static void chol_solve_c(const cplx *L, Py_ssize_t N, cplx *b)
{
    for (Py_ssize_t i = 0; i < N; i++) { /* L y = b */
        cplx s = b[i];
        for (Py_ssize_t k = 0; k < i; k++) {
            cplx a = L[i * N + k], y = b[k];
            s.re -= a.re * y.re - a.im * y.im;
            s.im -= a.re * y.im + a.im * y.re;
        }
        double d = L[i * N + i].re;
        b[i].re = s.re / d;
        b[i].im = s.im / d;
    }
    for (Py_ssize_t i = N - 1; i >= 0; i--) { /* L^H x = y */
        cplx s = b[i];
        for (Py_ssize_t k = i + 1; k < N; k++) { /* s -= conj(L[k,i]) x_k */
            cplx a = L[k * N + i], x = b[k];
            s.re -= a.re * x.re + a.im * x.im;
            s.im -= a.re * x.im - a.im * x.re;
        }
        double d = L[i * N + i].re;
        b[i].re = s.re / d;
        b[i].im = s.im / d;
    }
}

/* Per face: hat-function gradients G (m, 3, 2) in the face's frame and areas A (m,), as
 * uvtool.geometry.local_gradients (degenerate faces: zeros). */
static void gradients(const double *V, const int64_t *F, Py_ssize_t m, double *G, double *A)
{
    for (Py_ssize_t f = 0; f < m; f++) {
        const double *p0 = V + 3 * F[3 * f], *p1 = V + 3 * F[3 * f + 1], *p2 = V + 3 * F[3 * f + 2];
        double e1[3], e2[3], x[3] = {0, 0, 0}, h[3];
        for (int k = 0; k < 3; k++) {
            e1[k] = p1[k] - p0[k];
            e2[k] = p2[k] - p0[k];
        }
        double l1 = sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
        if (l1 > 0)
            for (int k = 0; k < 3; k++)
                x[k] = e1[k] / l1;
        double px = e2[0] * x[0] + e2[1] * x[1] + e2[2] * x[2];
        for (int k = 0; k < 3; k++)
            h[k] = e2[k] - px * x[k];
        double py = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
        double det = l1 * py, inv = det > 0 ? 1.0 / det : 0.0;
        double *g = G + 6 * f;
        g[2] = py * inv;
        g[3] = -px * inv;
        g[4] = 0.0;
        g[5] = l1 * inv;
        g[0] = -(g[2] + g[4]);
        g[1] = -(g[3] + g[5]);
        A[f] = 0.5 * det;
    }
}

/* LSCM with pins p (at 0) and q (at d on the u axis): UV (n, 2), 0 when not positive definite. */
static int lscm(const double *V, const int64_t *F, Py_ssize_t m, Py_ssize_t n, int64_t p, int64_t q, double d,
                cplx *H, cplx *Hu, int64_t *local, double *UV)
{
    memset(H, 0, sizeof(cplx) * (size_t)(n * n));
    for (Py_ssize_t f = 0; f < m; f++) {
        const int64_t *t = F + 3 * f;
        const double *P0 = V + 3 * t[0], *P1 = V + 3 * t[1], *P2 = V + 3 * t[2];
        double a[3], b[3], c[3];
        for (int k = 0; k < 3; k++) { /* the edges opposite corners 0, 1, 2 (operators.cotangent.corner_dots) */
            a[k] = P2[k] - P1[k];
            b[k] = P0[k] - P2[k];
            c[k] = P1[k] - P0[k];
        }
        double cx = b[1] * c[2] - b[2] * c[1], cy = b[2] * c[0] - b[0] * c[2], cz = b[0] * c[1] - b[1] * c[0];
        double dbl = sqrt(cx * cx + cy * cy + cz * cz), inv = dbl > 0 ? 1.0 / dbl : 0.0;
        double dots[3] = {-(b[0] * c[0] + b[1] * c[1] + b[2] * c[2]), -(c[0] * a[0] + c[1] * a[1] + c[2] * a[2]),
                          -(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])};
        double im = dbl > 0 ? 0.5 : 0.0;
        for (int k = 0; k < 3; k++) { /* half-edge i -> j opposite corner k: -w + i/2, its mirror -w - i/2 */
            int64_t i = t[(k + 1) % 3], j = t[(k + 2) % 3];
            double w = 0.5 * (dots[k] * inv);
            H[i * n + j].re -= w;
            H[i * n + j].im += im;
            H[j * n + i].re -= w;
            H[j * n + i].im -= im;
            H[i * n + i].re += w;
            H[j * n + j].re += w;
        }
    }
    Py_ssize_t N = 0;
    for (Py_ssize_t v = 0; v < n; v++)
        local[v] = (v == p || v == q) ? -1 : N++;
    cplx *rhs = Hu + N * N;
    for (Py_ssize_t v = 0; v < n; v++) {
        if (local[v] < 0)
            continue;
        for (Py_ssize_t u = 0; u < n; u++)
            if (local[u] >= 0)
                Hu[local[v] * N + local[u]] = H[v * n + u];
        rhs[local[v]].re = -H[v * n + q].re * d; /* -(H_uk z_k), z_p = 0, z_q = d */
        rhs[local[v]].im = -H[v * n + q].im * d;
    }
    for (Py_ssize_t k = 0; k < N * N; k++)
        if (!isfinite(Hu[k].re) || !isfinite(Hu[k].im))
            return 0;
    if (!cholesky_c(Hu, N))
        return 0;
    chol_solve_c(Hu, N, rhs);
    for (Py_ssize_t v = 0; v < n; v++) {
        if (local[v] >= 0) {
            UV[2 * v] = rhs[local[v]].re;
            UV[2 * v + 1] = rhs[local[v]].im;
        }
    }
    UV[2 * p] = UV[2 * p + 1] = 0.0;
    UV[2 * q] = d;
    UV[2 * q + 1] = 0.0;
    return 1;
}

static PyObject *arap_small(PyObject *self, PyObject *args)
{
    PyObject *vo, *fo, *io;
    int iterations;
    double tol;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOidO", &vo, &fo, &iterations, &tol, &io))
        return NULL;
    Py_buffer vb, fb, ib;
    int have_init = io != Py_None;
    if (PyObject_GetBuffer(vo, &vb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0)
        return NULL;
    if (PyObject_GetBuffer(fo, &fb, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyBuffer_Release(&vb);
        return NULL;
    }
    if (have_init && PyObject_GetBuffer(io, &ib, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyBuffer_Release(&fb);
        PyBuffer_Release(&vb);
        return NULL;
    }
    PyObject *res = NULL;
    void *mem = NULL;
    Py_ssize_t n = vb.len / 24, m = fb.len / 24;
    if (vb.itemsize != 8 || vb.len % 24 || fb.itemsize != 8 || fb.len % 24 || (have_init && ib.len != 16 * n)) {
        PyErr_SetString(PyExc_ValueError, "arap_small: V (n, 3) float64, F (m, 3) int64, init (n, 2) float64");
        goto done;
    }
    const double *V = vb.buf;
    const int64_t *F = fb.buf;
    for (Py_ssize_t k = 0; k < 3 * m; k++)
        if (F[k] < 0 || F[k] >= n) {
            PyErr_SetString(PyExc_ValueError, "arap_small: a face index out of range");
            goto done;
        }
    if (n < 3 || n > MAX_N || m < 1 || iterations < 0) {
        res = Py_None;
        Py_INCREF(res);
        goto done;
    }
    /* one block: S and its factor (n^2 each), H and its free block (complex n^2 + n), gradients, areas,
     * rotations, UV and right-hand sides, integer work */
    size_t doubles = (size_t)(2 * n * n + 6 * m + 3 * m + 4 * n) + 2 * (size_t)(n * n + n * n + n);
    size_t ints = (size_t)(2 * n + 4 * n + 3 * m + 1);
    mem = PyMem_Malloc(sizeof(double) * doubles + sizeof(int64_t) * ints);
    if (mem == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    double *S = mem, *L = S + n * n, *G = L + n * n, *A = G + 6 * m, *R = A + m, *UV = R + 2 * m, *rhs = UV + 2 * n;
    cplx *H = (cplx *)(rhs + 2 * n), *Hu = H + n * n;
    int64_t *loop = (int64_t *)(Hu + n * n + n), *local = loop + n, *work = local + n;

    if (have_init) {
        const double *init = ib.buf;
        memcpy(UV, init, sizeof(double) * (size_t)(2 * n));
    } else {
        Py_ssize_t len = disk_loop(F, m, n, loop, work);
        if (len < 0)
            goto fallback;
        /* default_pins: the loop vertex farthest from its first, then the one farthest from that */
        Py_ssize_t a = farthest(V, loop, len, loop[0]), b = farthest(V, loop, len, loop[a]);
        int64_t p = loop[a], q = loop[b];
        if (p == q)
            goto fallback;
        const double *Pp = V + 3 * p, *Pq = V + 3 * q;
        double dx = Pq[0] - Pp[0], dy = Pq[1] - Pp[1], dz = Pq[2] - Pp[2], d = sqrt(dx * dx + dy * dy + dz * dz);
        if (!lscm(V, F, m, n, p, q, d > 0 ? d : 1.0, H, Hu, local, UV))
            goto fallback;
    }

    gradients(V, F, m, G, A);
    double area = 0.0;
    for (Py_ssize_t f = 0; f < m; f++)
        area += A[f];
    /* the cotangent stiffness sum_f A_f G_f G_f^T, its free block (vertex F[0, 0] pinned) factored */
    memset(S, 0, sizeof(double) * (size_t)(n * n));
    for (Py_ssize_t f = 0; f < m; f++) {
        const double *g = G + 6 * f;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                S[F[3 * f + i] * n + F[3 * f + j]] += A[f] * (g[2 * i] * g[2 * j] + g[2 * i + 1] * g[2 * j + 1]);
    }
    int64_t pin = F[0];
    Py_ssize_t N = 0;
    for (Py_ssize_t v = 0; v < n; v++)
        local[v] = v == pin ? -1 : N++;
    for (Py_ssize_t v = 0; v < n; v++)
        for (Py_ssize_t u = 0; u < n; u++)
            if (local[v] >= 0 && local[u] >= 0)
                L[local[v] * N + local[u]] = S[v * n + u];
    for (Py_ssize_t k = 0; k < N * N; k++)
        if (!isfinite(L[k]))
            goto fallback;
    if (!cholesky(L, N))
        goto fallback;

    PyObject *energies = PyList_New(0);
    if (energies == NULL)
        goto done;
    double prev = 0.0;
    for (int it = 0; it < iterations; it++) {
        double E = 0.0;
        for (Py_ssize_t f = 0; f < m; f++) {
            const double *g = G + 6 * f;
            const int64_t *t = F + 3 * f;
            double a = 0, b = 0, c = 0, d = 0; /* J = [[a, b], [c, d]]: u and v differentiated along x, y */
            for (int k = 0; k < 3; k++) {
                double u = UV[2 * t[k]], v = UV[2 * t[k] + 1];
                a += u * g[2 * k];
                b += u * g[2 * k + 1];
                c += v * g[2 * k];
                d += v * g[2 * k + 1];
            }
            double x = a + d, y = c - b, r = hypot(x, y), cs = 1.0, sn = 0.0;
            if (r > 0) {
                cs = x / r;
                sn = y / r;
            }
            R[2 * f] = cs;
            R[2 * f + 1] = sn;
            E += A[f] * ((a - cs) * (a - cs) + (b + sn) * (b + sn) + (c - sn) * (c - sn) + (d - cs) * (d - cs));
        }
        PyObject *e = PyFloat_FromDouble(E);
        if (e == NULL || PyList_Append(energies, e) < 0) {
            Py_XDECREF(e);
            Py_DECREF(energies);
            goto done;
        }
        Py_DECREF(e);
        if (E <= 1e-12 * area) /* already an isometry */
            break;
        if (it > 0 && prev - E <= tol * prev)
            break;
        prev = E;
        /* global step: S u = sum_f A_f G_f R_f, the pinned vertex kept */
        memset(rhs, 0, sizeof(double) * (size_t)(2 * n));
        for (Py_ssize_t f = 0; f < m; f++) {
            const double *g = G + 6 * f;
            double acs = A[f] * R[2 * f], asn = A[f] * R[2 * f + 1];
            for (int k = 0; k < 3; k++) {
                int64_t v = F[3 * f + k];
                rhs[2 * v] += g[2 * k] * acs - g[2 * k + 1] * asn;
                rhs[2 * v + 1] += g[2 * k] * asn + g[2 * k + 1] * acs;
            }
        }
        double pu = UV[2 * pin], pv = UV[2 * pin + 1];
        double *b = (double *)Hu; /* the free right-hand sides, in the (now unused) LSCM block */
        for (Py_ssize_t v = 0; v < n; v++)
            if (local[v] >= 0) {
                b[2 * local[v]] = rhs[2 * v] - S[v * n + pin] * pu;
                b[2 * local[v] + 1] = rhs[2 * v + 1] - S[v * n + pin] * pv;
            }
        chol_solve(L, N, b, 2);
        for (Py_ssize_t v = 0; v < n; v++)
            if (local[v] >= 0) {
                UV[2 * v] = b[2 * local[v]];
                UV[2 * v + 1] = b[2 * local[v] + 1];
            }
    }
    PyObject *uv = PyByteArray_FromStringAndSize((const char *)UV, (Py_ssize_t)(sizeof(double) * 2 * n));
    if (uv == NULL) {
        Py_DECREF(energies);
        goto done;
    }
    res = Py_BuildValue("(NN)", uv, energies);
    goto done;
fallback:
    res = Py_None;
    Py_INCREF(res);
done:
    PyMem_Free(mem);
    if (have_init)
        PyBuffer_Release(&ib);
    PyBuffer_Release(&fb);
    PyBuffer_Release(&vb);
    return res;
}

static PyMethodDef methods[] = {
    {"arap_small", arap_small, METH_VARARGS,
     "arap_small(V, F, iterations, tol, init) -> (UV bytes, energies) or None: ARAP of a small chart"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_arapc", "Compiled ARAP of small charts for uvtool.param.arap.", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__arapc(void) { return PyModule_Create(&module); }
