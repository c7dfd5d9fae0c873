/*
 * kinframe._native: the few hot paths where a Python call per NumPy operation costs more than
 * the arithmetic (a closed-form IK solve is a handful of µs; each NumPy call is 0.3–1 µs).
 *
 *   BranchSelector  turns the raw branches of a closed-form solver (an n×k array of joint
 *                   angles) into its solutions: each angle wrapped into its joint's 2π window,
 *                   branches outside the joint limits rejected (round-off past a limit clipped
 *                   onto it), coinciding branches merged, the rest ordered nearest a reference
 *                   first and written into full configurations.
 *   pose_error      position [m] and rotation [rad] distance between two 4×4 poses.
 *   finite_vector   True for a 1-D float64 array of finite numbers (the hot-path q check).
 *
 * kinframe.ik.subproblem documents the conventions; tests/test_native.py checks every function
 * against a NumPy implementation of the same rules.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include <math.h>
#include <string.h>

#define TWO_PI 6.283185307179586476925286766559
#define SQRT8 2.8284271247461900976033774484194

/* ---------------------------------------------------------------------------------------- */
/* helpers                                                                                  */

/* A new reference to `obj` as a C-contiguous, aligned 1-D float64 array of length n (n < 0:
 * any length); NULL with a ValueError naming `what` otherwise. */
static PyArrayObject *
as_vector(PyObject *obj, npy_intp n, const char *what)
{
    if (PyArray_CheckExact(obj)) {
        PyArrayObject *v = (PyArrayObject *)obj;
        if (PyArray_TYPE(v) == NPY_DOUBLE && PyArray_NDIM(v) == 1 && PyArray_ISCARRAY_RO(v) &&
            (n < 0 || PyArray_DIM(v, 0) == n)) {
            Py_INCREF(obj); /* the usual case: no conversion */
            return v;
        }
    }
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, 1, 1, NPY_ARRAY_CARRAY_RO);
    if (a == NULL) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s must be a 1-D array of numbers", what);
        return NULL;
    }
    if (n >= 0 && PyArray_DIM(a, 0) != n) {
        PyErr_Format(PyExc_ValueError, "%s must have %zd entries, got %zd", what, (Py_ssize_t)n,
                     (Py_ssize_t)PyArray_DIM(a, 0));
        Py_DECREF(a);
        return NULL;
    }
    return a;
}

/* Copy a 1-D sequence of integers into a freshly allocated buffer of length *n. */
static Py_ssize_t *
as_indices(PyObject *obj, Py_ssize_t *n, const char *what)
{
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(obj, NPY_INTP, 1, 1, NPY_ARRAY_CARRAY_RO);
    if (a == NULL) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s must be a 1-D array of integers", what);
        return NULL;
    }
    *n = (Py_ssize_t)PyArray_DIM(a, 0);
    Py_ssize_t *out = PyMem_Malloc(sizeof(Py_ssize_t) * (*n > 0 ? *n : 1));
    if (out == NULL) {
        Py_DECREF(a);
        PyErr_NoMemory();
        return NULL;
    }
    const npy_intp *src = (const npy_intp *)PyArray_DATA(a);
    for (Py_ssize_t i = 0; i < *n; i++) out[i] = (Py_ssize_t)src[i];
    Py_DECREF(a);
    return out;
}

static double *
copy_doubles(PyArrayObject *a)
{
    npy_intp n = PyArray_DIM(a, 0);
    double *out = PyMem_Malloc(sizeof(double) * (n > 0 ? n : 1));
    if (out == NULL) {
        PyErr_NoMemory();
        return NULL;
    }
    memcpy(out, PyArray_DATA(a), sizeof(double) * n);
    return out;
}

/* NumPy's floor-style remainder (np.mod): the result has the sign of b, as in Python. */
static inline double
py_mod(double a, double b)
{
    double r = fmod(a, b);
    if (r != 0.0) {
        if ((b < 0.0) != (r < 0.0)) r += b;
    }
    else {
        r = copysign(0.0, b);
    }
    return r;
}

/* ---------------------------------------------------------------------------------------- */
/* BranchSelector                                                                           */

typedef struct {
    PyObject_HEAD
    Py_ssize_t nq;          /* size of a full configuration */
    Py_ssize_t k;           /* chain joints: columns of the branch array */
    Py_ssize_t *idx_q;      /* k configuration indices of the chain joints */
    double *window_low;     /* k lower ends of the 2π windows, or NULL: no wrapping */
    Py_ssize_t n_limited;   /* chain columns with a limit check */
    Py_ssize_t *limited;    /* their column indices */
    double *lower, *upper;  /* their limits [rad] */
    double tol_limit;       /* values this far past a limit are clipped, not rejected */
    double tol_dedup;       /* branches within this in every angle are one solution */
} BranchSelector;

static void
BranchSelector_dealloc(BranchSelector *self)
{
    PyMem_Free(self->idx_q);
    PyMem_Free(self->window_low);
    PyMem_Free(self->limited);
    PyMem_Free(self->lower);
    PyMem_Free(self->upper);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int
BranchSelector_init(BranchSelector *self, PyObject *args, PyObject *kwds)
{
    static char *keywords[] = {"nq",        "idx_q",     "window_low", "limited", "lower",
                               "upper",     "tol_limit", "tol_dedup",  NULL};
    Py_ssize_t nq;
    PyObject *idx_obj, *low_obj = Py_None, *lim_obj = NULL, *lo_obj = NULL, *hi_obj = NULL;
    double tol_limit = 0.0, tol_dedup = 0.0;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "nO|OOOOdd", keywords, &nq, &idx_obj, &low_obj,
                                     &lim_obj, &lo_obj, &hi_obj, &tol_limit, &tol_dedup))
        return -1;
    if (self->idx_q != NULL) {
        PyErr_SetString(PyExc_RuntimeError, "BranchSelector is already initialised");
        return -1;
    }
    if (!(tol_limit >= 0.0) || !(tol_dedup >= 0.0)) {
        PyErr_SetString(PyExc_ValueError, "tol_limit and tol_dedup must be >= 0");
        return -1;
    }
    self->nq = nq;
    self->tol_limit = tol_limit;
    self->tol_dedup = tol_dedup;
    self->idx_q = as_indices(idx_obj, &self->k, "idx_q");
    if (self->idx_q == NULL) return -1;
    for (Py_ssize_t c = 0; c < self->k; c++) {
        if (self->idx_q[c] < 0 || self->idx_q[c] >= nq) {
            PyErr_Format(PyExc_ValueError, "idx_q[%zd] = %zd is not an index of a configuration "
                         "of size %zd", c, self->idx_q[c], nq);
            return -1;
        }
    }
    if (low_obj != Py_None) {
        PyArrayObject *a = as_vector(low_obj, self->k, "window_low");
        if (a == NULL) return -1;
        self->window_low = copy_doubles(a);
        Py_DECREF(a);
        if (self->window_low == NULL) return -1;
    }
    if (lim_obj != NULL && lim_obj != Py_None) {
        self->limited = as_indices(lim_obj, &self->n_limited, "limited");
        if (self->limited == NULL) return -1;
        for (Py_ssize_t i = 0; i < self->n_limited; i++) {
            if (self->limited[i] < 0 || self->limited[i] >= self->k) {
                PyErr_Format(PyExc_ValueError, "limited[%zd] = %zd is not a chain column",
                             i, self->limited[i]);
                return -1;
            }
        }
        if (lo_obj == NULL || hi_obj == NULL) {
            PyErr_SetString(PyExc_ValueError, "limited columns need lower and upper limits");
            return -1;
        }
        PyArrayObject *lo = as_vector(lo_obj, self->n_limited, "lower");
        if (lo == NULL) return -1;
        self->lower = copy_doubles(lo);
        Py_DECREF(lo);
        PyArrayObject *hi = as_vector(hi_obj, self->n_limited, "upper");
        if (hi == NULL) return -1;
        self->upper = copy_doubles(hi);
        Py_DECREF(hi);
        if (self->lower == NULL || self->upper == NULL) return -1;
    }
    return 0;
}

/* Squared Euclidean distance of row q (k angles) to ref (NULL: the origin). */
static inline double
squared_distance(const double *q, const double *ref, Py_ssize_t k)
{
    double s = 0.0;
    for (Py_ssize_t c = 0; c < k; c++) {
        double d = ref == NULL ? q[c] : q[c] - ref[c];
        s += d * d;
    }
    return s;
}

PyDoc_STRVAR(select_doc,
"select(Q, base, ref=None, /) -> (solutions, rejected, dropped)\n"
"\n"
"Q: n×k branch angles [rad] (rows: branches, columns: the chain joints of idx_q).\n"
"base: the configuration (nq) the solutions start from (joints outside the chain).\n"
"ref: reference angles (k) of the chain joints; None: all zero.\n"
"\n"
"Each row is wrapped into the windows [window_low, window_low + 2π) (when given), rejected\n"
"when a limited column lies more than tol_limit outside [lower, upper] (else clipped onto\n"
"it), dropped when an angle is not finite, and merged into an earlier row whose angles all\n"
"lie within tol_dedup. The rest come back as new configurations (base with the chain\n"
"joints set), in increasing squared distance to ref (stable: ties keep the row order).\n"
"rejected counts rows outside the limits, dropped rows with non-finite angles.");

static PyObject *
BranchSelector_select(BranchSelector *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs < 2 || nargs > 3) {
        PyErr_SetString(PyExc_TypeError, "select takes (Q, base) or (Q, base, ref)");
        return NULL;
    }
    PyObject *Q_obj = args[0], *base_obj = args[1], *ref_obj = nargs == 3 ? args[2] : Py_None;
    if (self->idx_q == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "BranchSelector is not initialised");
        return NULL;
    }
    const Py_ssize_t k = self->k, nq = self->nq;
    PyArrayObject *Qa = NULL, *base = NULL, *refa = NULL;
    PyObject *out = NULL;
    double *work = NULL;
    /* Any strides (a backend's Eigen matrix comes column-major): read in place. */
    Qa = (PyArrayObject *)PyArray_FROMANY(Q_obj, NPY_DOUBLE, 2, 2, NPY_ARRAY_ALIGNED);
    if (Qa == NULL) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "Q must be a 2-D array of joint angles (branches × "
                        "chain joints)");
        goto done;
    }
    /* An empty backend answer may come as a 0×0 array. */
    const Py_ssize_t n = (Py_ssize_t)PyArray_DIM(Qa, 0);
    if (n > 0 && PyArray_DIM(Qa, 1) != k) {
        PyErr_Format(PyExc_ValueError, "Q must have %zd columns (one per chain joint), got %zd",
                     k, (Py_ssize_t)PyArray_DIM(Qa, 1));
        goto done;
    }
    const npy_intp row_stride = PyArray_STRIDE(Qa, 0), col_stride = PyArray_STRIDE(Qa, 1);
    base = as_vector(base_obj, nq, "base");
    if (base == NULL) goto done;
    const double *ref = NULL;
    if (ref_obj != Py_None) {
        refa = as_vector(ref_obj, k, "ref");
        if (refa == NULL) goto done;
        ref = (const double *)PyArray_DATA(refa);
    }
    /* Work: n×k angles, n distances, n kept-row indices. */
    work = PyMem_Malloc(sizeof(double) * (n * (k + 1) + 1) + sizeof(Py_ssize_t) * (n + 1));
    if (work == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    double *rows = work, *dist = work + n * k;
    Py_ssize_t *order = (Py_ssize_t *)(dist + n + 1);
    const char *src = (const char *)PyArray_DATA(Qa);
    const double tol_limit = self->tol_limit, tol_dedup = self->tol_dedup;
    Py_ssize_t m = 0, rejected = 0, dropped = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        double *q = rows + m * k;
        int finite = 1;
        for (Py_ssize_t c = 0; c < k; c++) {
            double v = *(const double *)(src + i * row_stride + c * col_stride);
            if (self->window_low != NULL) {
                double low = self->window_low[c];
                v = py_mod(v - low, TWO_PI) + low;
            }
            finite &= isfinite(v) != 0;
            q[c] = v;
        }
        if (!finite) {
            dropped++;
            continue;
        }
        int inside = 1;
        for (Py_ssize_t j = 0; j < self->n_limited; j++) {
            Py_ssize_t c = self->limited[j];
            double lo = self->lower[j], hi = self->upper[j];
            if (!(q[c] >= lo - tol_limit && q[c] <= hi + tol_limit)) {
                inside = 0;
                break;
            }
            q[c] = q[c] < lo ? lo : (q[c] > hi ? hi : q[c]); /* round-off past a limit */
        }
        if (!inside) {
            rejected++;
            continue;
        }
        /* One solution per posture: a row within tol_dedup of a kept one is that one. */
        int duplicate = 0;
        for (Py_ssize_t r = 0; r < m && !duplicate; r++) {
            const double *p = rows + r * k;
            duplicate = 1;
            for (Py_ssize_t c = 0; c < k; c++) {
                if (!(fabs(p[c] - q[c]) <= tol_dedup)) {
                    duplicate = 0;
                    break;
                }
            }
        }
        if (duplicate) continue;
        dist[m] = squared_distance(q, ref, k);
        /* Insertion into the order (stable: equal distances keep the row order). */
        Py_ssize_t pos = m;
        while (pos > 0 && dist[order[pos - 1]] > dist[m]) {
            order[pos] = order[pos - 1];
            pos--;
        }
        order[pos] = m;
        m++;
    }
    PyObject *solutions = PyList_New(m);
    if (solutions == NULL) goto done;
    const double *b = (const double *)PyArray_DATA(base);
    npy_intp dims[1] = {(npy_intp)nq};
    for (Py_ssize_t s = 0; s < m; s++) {
        PyArrayObject *q = (PyArrayObject *)PyArray_SimpleNew(1, dims, NPY_DOUBLE);
        if (q == NULL) {
            Py_DECREF(solutions);
            goto done;
        }
        double *dst = (double *)PyArray_DATA(q);
        memcpy(dst, b, sizeof(double) * nq);
        const double *row = rows + order[s] * k;
        for (Py_ssize_t c = 0; c < k; c++) dst[self->idx_q[c]] = row[c];
        PyList_SET_ITEM(solutions, s, (PyObject *)q);
    }
    out = Py_BuildValue("(Nnn)", solutions, rejected, dropped);
done:
    PyMem_Free(work);
    Py_XDECREF(Qa);
    Py_XDECREF(base);
    Py_XDECREF(refa);
    return out;
}

static PyObject *
BranchSelector_repr(BranchSelector *self)
{
    return PyUnicode_FromFormat("BranchSelector(nq=%zd, chain joints=%zd, wrap=%s, limited=%zd)",
                                self->nq, self->k, self->window_low ? "True" : "False",
                                self->n_limited);
}

static PyMethodDef BranchSelector_methods[] = {
    {"select", (PyCFunction)(void (*)(void))BranchSelector_select, METH_FASTCALL, select_doc},
    {NULL, NULL, 0, NULL},
};

PyDoc_STRVAR(BranchSelector_doc,
"BranchSelector(nq, idx_q, window_low=None, limited=None, lower=None, upper=None,\n"
"               tol_limit=0.0, tol_dedup=0.0)\n"
"\n"
"The solutions of a closed-form IK solver from its raw branches (see select()).\n"
"nq: configuration size; idx_q: configuration index of each chain joint; window_low: lower\n"
"end of each chain joint's 2π window [rad] (None: angles are used as they are); limited:\n"
"chain columns whose limits lower/upper [rad] are checked; tol_limit [rad]: values this far\n"
"past a limit are clipped onto it; tol_dedup [rad]: rows this close in every angle merge.");

static PyTypeObject BranchSelectorType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "kinframe._native.BranchSelector",
    .tp_basicsize = sizeof(BranchSelector),
    .tp_dealloc = (destructor)BranchSelector_dealloc,
    .tp_repr = (reprfunc)BranchSelector_repr,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = BranchSelector_doc,
    .tp_methods = BranchSelector_methods,
    .tp_init = (initproc)BranchSelector_init,
    .tp_new = PyType_GenericNew,
};

/* ---------------------------------------------------------------------------------------- */
/* pose_error, all_finite                                                                   */

static PyArrayObject *
as_pose(PyObject *obj, const char *what)
{
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, 2, 2, NPY_ARRAY_ALIGNED);
    if (a == NULL || PyArray_DIM(a, 0) != 4 || PyArray_DIM(a, 1) != 4) {
        PyErr_Clear();
        Py_XDECREF(a);
        PyErr_Format(PyExc_ValueError, "%s must be a %s homogeneous transform", what, "4×4");
        return NULL;
    }
    return a;
}

#define AT(a, i, j) \
    (*(const double *)((const char *)PyArray_DATA(a) + (i) * PyArray_STRIDE(a, 0) + \
                       (j) * PyArray_STRIDE(a, 1)))

PyDoc_STRVAR(pose_error_doc,
"pose_error(A, B) -> (position_error, orientation_error)\n"
"\n"
"Distance between two 4×4 poses: ‖p_A − p_B‖ [m] and the angle θ [rad] of R_Aᵀ R_B, from the\n"
"chord ‖R_A − R_B‖_F = √8 sin(θ/2) (exact near θ = 0, unlike the arccos of a trace). Only the\n"
"top three rows are read. NaN in either pose gives NaN.");

static PyObject *
pose_error(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "pose_error takes two 4×4 poses");
        return NULL;
    }
    PyArrayObject *A = as_pose(args[0], "the first pose");
    if (A == NULL) return NULL;
    PyArrayObject *B = as_pose(args[1], "the second pose");
    if (B == NULL) {
        Py_DECREF(A);
        return NULL;
    }
    double dx = AT(A, 0, 3) - AT(B, 0, 3), dy = AT(A, 1, 3) - AT(B, 1, 3),
           dz = AT(A, 2, 3) - AT(B, 2, 3);
    double chord2 = 0.0;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            double d = AT(A, i, j) - AT(B, i, j);
            chord2 += d * d;
        }
    }
    Py_DECREF(A);
    Py_DECREF(B);
    double s = sqrt(chord2) / SQRT8;
    if (s > 1.0) s = 1.0; /* NaN stays NaN */
    return Py_BuildValue("(dd)", sqrt(dx * dx + dy * dy + dz * dz), 2.0 * asin(s));
}

PyDoc_STRVAR(finite_vector_doc,
"finite_vector(x) -> bool\n"
"\n"
"True when x is a 1-D, C-contiguous float64 NumPy array whose entries are all finite (no NaN,\n"
"no ±inf); False for anything else, so a caller can fall back to its full validation.");

static PyObject *
finite_vector(PyObject *module, PyObject *x)
{
    if (!PyArray_Check(x)) Py_RETURN_FALSE;
    PyArrayObject *a = (PyArrayObject *)x;
    if (PyArray_TYPE(a) != NPY_DOUBLE || PyArray_NDIM(a) != 1 || !PyArray_ISCARRAY_RO(a))
        Py_RETURN_FALSE;
    const double *v = (const double *)PyArray_DATA(a);
    npy_intp n = PyArray_SIZE(a);
    /* x − x is 0 for finite x and NaN for NaN or ±inf: one test for the whole sum. */
    double s = 0.0;
    for (npy_intp i = 0; i < n; i++) s += v[i] - v[i];
    if (s == 0.0) Py_RETURN_TRUE;
    Py_RETURN_FALSE;
}

static PyMethodDef native_methods[] = {
    {"pose_error", (PyCFunction)(void (*)(void))pose_error, METH_FASTCALL, pose_error_doc},
    {"finite_vector", finite_vector, METH_O, finite_vector_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef native_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "kinframe._native",
    .m_doc = "Compiled hot paths of kinframe (closed-form IK post-processing, pose errors, "
             "finiteness checks).",
    .m_size = -1,
    .m_methods = native_methods,
};

PyMODINIT_FUNC
PyInit__native(void)
{
    import_array();
    if (PyType_Ready(&BranchSelectorType) < 0) return NULL;
    PyObject *m = PyModule_Create(&native_module);
    if (m == NULL) return NULL;
    Py_INCREF(&BranchSelectorType);
    if (PyModule_AddObject(m, "BranchSelector", (PyObject *)&BranchSelectorType) < 0) {
        Py_DECREF(&BranchSelectorType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
