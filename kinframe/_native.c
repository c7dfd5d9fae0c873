/*
 * kinframe._native: compiled twins of the pure array kernels of kinframe._accel, where a
 * Python call per NumPy operation costs more than the arithmetic.
 *
 *   BranchSelector  turns the raw branches of a closed-form solver (an n×k array of joint
 *                   angles) into its solutions: each angle wrapped into its joint's 2π window,
 *                   branches outside the joint limits rejected (round-off past a limit clipped
 *                   onto it), coinciding branches merged, the rest ordered nearest a reference
 *                   first and written into full configurations.
 *   pose_error      position [m] and rotation [rad] distance between two 4×4 poses.
 *   finite_vector   True for a 1-D float64 array of finite numbers (the hot-path q check).
 *
 * The module is optional: kinframe._accel holds a NumPy twin of each function with the same
 * signature, results and errors, and uses it when this module is not built (no compiler at
 * install time) or KINFRAME_PURE_PYTHON=1. Only arithmetic on arrays lives here: no Python
 * object of kinframe or of a solver backend is built or read. tests/test_native.py checks that
 * both agree; kinframe.ik.subproblem documents the conventions.
 *
 * The API is private but safe on any input (tests/test_native_safety.py fuzzes it and runs it
 * under AddressSanitizer and UBSan): a BranchSelector is usable only after a successful
 * __init__ (a ready flag every method checks), every index is range-checked at __init__
 * against the size it indexes and index arrays must have an integer dtype, and an array is
 * read only as an aligned float64 array in native byte order (anything else is converted by
 * PyArray_FROMANY or refused).
 */
/* Raised whenever the functions or their signatures change: kinframe._accel uses a build
 * only when its API_VERSION matches (a stale in-place build falls back to the twins). */
#define API_VERSION 2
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

/* A new reference to `obj` as an ndim-D float64 array in native byte order that meets
 * `requirements` (NPY_ARRAY_ALIGNED at least: every read below is a plain double load), or
 * NULL with NumPy's error. An array that already qualifies is taken as it is (no conversion,
 * the usual case); anything else goes through PyArray_FROMANY, which converts (byte-swapped
 * or other dtypes, sequences) or refuses. */
static PyArrayObject *
as_double_array(PyObject *obj, int ndim, int requirements)
{
    requirements |= NPY_ARRAY_ALIGNED | NPY_ARRAY_NOTSWAPPED;
    if (PyArray_Check(obj)) {
        PyArrayObject *a = (PyArrayObject *)obj;
        if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_NDIM(a) == ndim &&
            PyArray_ISNOTSWAPPED(a) && PyArray_CHKFLAGS(a, requirements & ~NPY_ARRAY_NOTSWAPPED)) {
            Py_INCREF(obj);
            return a;
        }
    }
    return (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, ndim, ndim, requirements);
}

/* A new reference to `obj` as a C-contiguous, aligned, native-order 1-D float64 array of
 * length n (n < 0: any length); NULL with a ValueError naming `what` otherwise. */
static PyArrayObject *
as_vector(PyObject *obj, npy_intp n, const char *what)
{
    PyArrayObject *a = as_double_array(obj, 1, NPY_ARRAY_IN_ARRAY);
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

/* Copy a 1-D sequence of integers into a freshly allocated buffer of length *n; NULL with a
 * ValueError otherwise. Only integer dtypes are taken (a float index would be truncated, a
 * bool one is a mask, not an index); an empty sequence of any dtype is no index at all. */
static Py_ssize_t *
as_indices(PyObject *obj, Py_ssize_t *n, const char *what)
{
    PyArrayObject *raw = (PyArrayObject *)PyArray_FROM_O(obj);
    if (raw == NULL || PyArray_NDIM(raw) != 1) {
        Py_XDECREF(raw);
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s must be a 1-D array of integers", what);
        return NULL;
    }
    if (PyArray_SIZE(raw) > 0 && !PyArray_ISINTEGER(raw)) {
        PyErr_Format(PyExc_ValueError, "%s must hold integers, got dtype %S (convert with "
                     "np.asarray(%s, dtype=int) if the values are whole)", what,
                     (PyObject *)PyArray_DESCR(raw), what);
        Py_DECREF(raw);
        return NULL;
    }
    /* Integers of any width and order to native intp (values past intp wrap negative and
     * fail the callers' range checks). */
    PyArrayObject *a = (PyArrayObject *)PyArray_FROM_OTF((PyObject *)raw, NPY_INTP,
                                                         NPY_ARRAY_IN_ARRAY | NPY_ARRAY_FORCECAST);
    Py_DECREF(raw);
    if (a == NULL) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s must be a 1-D array of integers", what);
        return NULL;
    }
    *n = (Py_ssize_t)PyArray_DIM(a, 0);
    Py_ssize_t *out = PyMem_New(Py_ssize_t, *n > 0 ? *n : 1);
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

/* A new reference to `obj` as an aligned, native-order 4×4 float64 array (any strides: it is
 * read in place, so a pose in Fortran order needs no copy); NULL with a ValueError otherwise. */
static PyArrayObject *
as_pose(PyObject *obj, const char *what)
{
    PyArrayObject *a = as_double_array(obj, 2, NPY_ARRAY_ALIGNED);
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

/* The position and rotation distance of poses A and B; -1 with a ValueError if one is no 4×4. */
static int
pose_distance(PyObject *A_obj, PyObject *B_obj, double *position, double *orientation)
{
    PyArrayObject *A = as_pose(A_obj, "the first pose");
    if (A == NULL) return -1;
    PyArrayObject *B = as_pose(B_obj, "the second pose");
    if (B == NULL) {
        Py_DECREF(A);
        return -1;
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
    *position = sqrt(dx * dx + dy * dy + dz * dz);
    *orientation = 2.0 * asin(s);
    return 0;
}

/* True when x is a 1-D float64 array of finite numbers, C-contiguous, aligned and in native
 * byte order (PyArray_ISCARRAY_RO checks all three): the array is read in place. */
static int
is_finite_vector(PyObject *x)
{
    if (!PyArray_Check(x)) return 0;
    PyArrayObject *a = (PyArrayObject *)x;
    if (PyArray_TYPE(a) != NPY_DOUBLE || PyArray_NDIM(a) != 1 || !PyArray_ISCARRAY_RO(a))
        return 0;
    const double *v = (const double *)PyArray_DATA(a);
    const npy_intp size = PyArray_DIM(a, 0);
    /* x − x is 0 for finite x and NaN for NaN or ±inf: one test for the whole sum. */
    double s = 0.0;
    for (npy_intp i = 0; i < size; i++) s += v[i] - v[i];
    return s == 0.0;
}

/* ---------------------------------------------------------------------------------------- */
/* BranchSelector                                                                           */

typedef struct {
    PyObject_HEAD
    int ready;              /* set by a successful __init__ only; every method checks it */
    Py_ssize_t nq;          /* size of a full configuration */
    Py_ssize_t k;           /* chain joints: columns of the branch array */
    Py_ssize_t *idx_q;      /* k configuration indices of the chain joints, each in [0, nq) */
    double *window_low;     /* k lower ends of the 2π windows, or NULL: no wrapping */
    Py_ssize_t n_limited;   /* chain columns with a limit check */
    Py_ssize_t *limited;    /* their column indices, each in [0, k) */
    double *lower, *upper;  /* their limits [rad] (n_limited each) */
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

/* A BranchSelector is immutable once initialised (its callers rely on its sizes), so
 * __init__ builds everything in locals, checks it, and stores it only when all is valid: a
 * failed __init__ leaves the object as new (unusable, and free to try __init__ again). */
static int
BranchSelector_init(BranchSelector *self, PyObject *args, PyObject *kwds)
{
    static char *keywords[] = {"nq",    "idx_q",     "window_low", "limited",
                               "lower", "upper",     "tol_limit",  "tol_dedup", NULL};
    Py_ssize_t nq;
    PyObject *idx_obj, *low_obj = Py_None, *lim_obj = NULL, *lo_obj = NULL, *hi_obj = NULL;
    double tol_limit = 0.0, tol_dedup = 0.0;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "nO|OOOOdd", keywords, &nq, &idx_obj,
                                     &low_obj, &lim_obj, &lo_obj, &hi_obj, &tol_limit,
                                     &tol_dedup))
        return -1;
    if (self->ready) {
        PyErr_SetString(PyExc_RuntimeError, "BranchSelector is already initialised");
        return -1;
    }
    if (nq < 0) {
        PyErr_Format(PyExc_ValueError, "nq must be >= 0, got %zd", nq);
        return -1;
    }
    if (!(tol_limit >= 0.0) || !(tol_dedup >= 0.0)) {
        PyErr_SetString(PyExc_ValueError, "tol_limit and tol_dedup must be >= 0");
        return -1;
    }
    Py_ssize_t k = 0, n_limited = 0;
    Py_ssize_t *idx_q = NULL, *limited = NULL;
    double *window_low = NULL, *lower = NULL, *upper = NULL;
    idx_q = as_indices(idx_obj, &k, "idx_q");
    if (idx_q == NULL) goto fail;
    for (Py_ssize_t c = 0; c < k; c++) {
        if (idx_q[c] < 0 || idx_q[c] >= nq) {
            PyErr_Format(PyExc_ValueError, "idx_q[%zd] = %zd is not an index of a configuration "
                         "of size %zd", c, idx_q[c], nq);
            goto fail;
        }
    }
    if (low_obj != Py_None) {
        PyArrayObject *a = as_vector(low_obj, k, "window_low");
        if (a == NULL) goto fail;
        window_low = copy_doubles(a);
        Py_DECREF(a);
        if (window_low == NULL) goto fail;
    }
    if (lim_obj != NULL && lim_obj != Py_None) {
        limited = as_indices(lim_obj, &n_limited, "limited");
        if (limited == NULL) goto fail;
        for (Py_ssize_t i = 0; i < n_limited; i++) {
            if (limited[i] < 0 || limited[i] >= k) {
                PyErr_Format(PyExc_ValueError, "limited[%zd] = %zd is not a chain column",
                             i, limited[i]);
                goto fail;
            }
        }
        if (lo_obj == NULL || lo_obj == Py_None || hi_obj == NULL || hi_obj == Py_None) {
            PyErr_SetString(PyExc_ValueError, "limited columns need lower and upper limits");
            goto fail;
        }
        PyArrayObject *lo = as_vector(lo_obj, n_limited, "lower");
        if (lo == NULL) goto fail;
        lower = copy_doubles(lo);
        Py_DECREF(lo);
        if (lower == NULL) goto fail;
        PyArrayObject *hi = as_vector(hi_obj, n_limited, "upper");
        if (hi == NULL) goto fail;
        upper = copy_doubles(hi);
        Py_DECREF(hi);
        if (upper == NULL) goto fail;
    }
    /* The conversions above may run Python code (__array__, __index__), which could have
     * initialised this object meanwhile: never overwrite a ready selector. */
    if (self->ready) {
        PyErr_SetString(PyExc_RuntimeError, "BranchSelector is already initialised");
        goto fail;
    }
    self->nq = nq;
    self->k = k;
    self->idx_q = idx_q;
    self->window_low = window_low;
    self->n_limited = n_limited;
    self->limited = limited;
    self->lower = lower;
    self->upper = upper;
    self->tol_limit = tol_limit;
    self->tol_dedup = tol_dedup;
    self->ready = 1;
    return 0;
fail:
    PyMem_Free(idx_q);
    PyMem_Free(window_low);
    PyMem_Free(limited);
    PyMem_Free(lower);
    PyMem_Free(upper);
    return -1;
}

static int
selector_ready(BranchSelector *self)
{
    if (self->ready) return 1;
    PyErr_SetString(PyExc_RuntimeError, "BranchSelector is not initialised: call __init__ "
                    "with valid arguments first");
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

/* The branch array as an aligned, native-order 2-D float64 array (any strides: a backend's
 * Eigen matrix comes column-major and is read in place); NULL with a ValueError otherwise. */
static PyArrayObject *
as_branches(BranchSelector *self, PyObject *Q_obj)
{
    PyArrayObject *Qa = as_double_array(Q_obj, 2, NPY_ARRAY_ALIGNED);
    if (Qa == NULL) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "Q must be a 2-D array of joint angles "
                        "(branches × chain joints)");
        return NULL;
    }
    /* An empty backend answer may come as a 0×0 array. */
    if (PyArray_DIM(Qa, 0) > 0 && PyArray_DIM(Qa, 1) != self->k) {
        PyErr_Format(PyExc_ValueError, "Q must have %zd columns (one per chain joint), got %zd",
                     self->k, (Py_ssize_t)PyArray_DIM(Qa, 1));
        Py_DECREF(Qa);
        return NULL;
    }
    return Qa;
}

/* The work of select(): a new list of solutions (NULL on error). Qa: from as_branches();
 * base: nq values; ref: k values or NULL (the origin). */
static PyObject *
select_rows(BranchSelector *self, PyArrayObject *Qa, const double *base, const double *ref,
            Py_ssize_t *n_rejected, Py_ssize_t *n_dropped)
{
    const Py_ssize_t k = self->k, nq = self->nq;
    PyObject *solutions = NULL;
    const Py_ssize_t n = (Py_ssize_t)PyArray_DIM(Qa, 0);
    const npy_intp row_stride = PyArray_STRIDE(Qa, 0), col_stride = PyArray_STRIDE(Qa, 1);
    /* Work: n×k angles, n distances, n kept-row indices (on the stack for a usual answer). */
    double stack[16 * 8 + 16];
    Py_ssize_t stack_order[16];
    double *work = stack;
    Py_ssize_t *order = stack_order;
    if (n > 16 || k > 7) {
        /* n rows of k angles and a distance, sized without overflow (NumPy's own size limit
         * keeps n·(k + 1) in range today; this does not rely on it). */
        if (n > (PY_SSIZE_T_MAX / (Py_ssize_t)sizeof(double) - 1) / (k + 1)) {
            PyErr_NoMemory();
            return NULL;
        }
        work = PyMem_New(double, n * (k + 1) + 1);
        order = PyMem_New(Py_ssize_t, n + 1);
        if (work == NULL || order == NULL) {
            PyErr_NoMemory();
            goto done;
        }
    }
    double *rows = work, *dist = work + n * k;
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
    solutions = PyList_New(m);
    if (solutions == NULL) goto done;
    /* One m×nq block; the solutions are its rows (views: one allocation for all the data). */
    npy_intp block_dims[2] = {(npy_intp)m, (npy_intp)nq}, dims[1] = {(npy_intp)nq};
    PyArrayObject *block = (PyArrayObject *)PyArray_SimpleNew(2, block_dims, NPY_DOUBLE);
    if (block == NULL) {
        Py_CLEAR(solutions);
        goto done;
    }
    double *data = (double *)PyArray_DATA(block);
    for (Py_ssize_t s = 0; s < m; s++) {
        double *dst = data + s * nq;
        memcpy(dst, base, sizeof(double) * nq);
        const double *row = rows + order[s] * k;
        for (Py_ssize_t c = 0; c < k; c++) dst[self->idx_q[c]] = row[c];
        PyArray_Descr *descr = PyArray_DescrFromType(NPY_DOUBLE); /* stolen below */
        PyObject *q = PyArray_NewFromDescr(&PyArray_Type, descr, 1, dims, NULL, dst,
                                           NPY_ARRAY_CARRAY, NULL);
        if (q == NULL) {
            Py_DECREF(block);
            Py_CLEAR(solutions);
            goto done;
        }
        Py_INCREF(block);
        if (PyArray_SetBaseObject((PyArrayObject *)q, (PyObject *)block) < 0) {
            Py_DECREF(q);
            Py_DECREF(block);
            Py_CLEAR(solutions);
            goto done;
        }
        PyList_SET_ITEM(solutions, s, q);
    }
    Py_DECREF(block);
    *n_rejected = rejected;
    *n_dropped = dropped;
done:
    if (work != stack) PyMem_Free(work);
    if (order != stack_order) PyMem_Free(order);
    return solutions;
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
"joints set; writable rows of one new block), in increasing squared distance to ref\n"
"(stable: ties keep the row order).\n"
"rejected counts rows outside the limits, dropped rows with non-finite angles.");

/* base (nq values) and ref (k values, or NULL for None) as new references; -1 on error. */
static int
base_and_ref(BranchSelector *sel, PyObject *base_obj, PyObject *ref_obj, PyArrayObject **base,
             PyArrayObject **ref)
{
    *ref = NULL;
    *base = as_vector(base_obj, sel->nq, "base");
    if (*base == NULL) return -1;
    if (ref_obj != Py_None) {
        *ref = as_vector(ref_obj, sel->k, "ref");
        if (*ref == NULL) {
            Py_CLEAR(*base);
            return -1;
        }
    }
    return 0;
}

static PyObject *
BranchSelector_select(BranchSelector *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs < 2 || nargs > 3) {
        PyErr_SetString(PyExc_TypeError, "select takes (Q, base) or (Q, base, ref)");
        return NULL;
    }
    if (!selector_ready(self)) return NULL;
    PyArrayObject *base, *ref;
    if (base_and_ref(self, args[1], nargs == 3 ? args[2] : Py_None, &base, &ref) < 0) return NULL;
    PyArrayObject *Qa = as_branches(self, args[0]);
    PyObject *solutions = NULL;
    Py_ssize_t rejected, dropped;
    if (Qa != NULL) {
        solutions = select_rows(self, Qa, (const double *)PyArray_DATA(base),
                                ref == NULL ? NULL : (const double *)PyArray_DATA(ref), &rejected,
                                &dropped);
        Py_DECREF(Qa);
    }
    Py_DECREF(base);
    Py_XDECREF(ref);
    if (solutions == NULL) return NULL;
    return Py_BuildValue("(Nnn)", solutions, rejected, dropped);
}

static PyObject *
BranchSelector_repr(BranchSelector *self)
{
    if (!self->ready) return PyUnicode_FromString("BranchSelector(not initialised)");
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
"past a limit are clipped onto it; tol_dedup [rad]: rows this close in every angle merge.\n"
"idx_q and limited hold integers (any integer dtype; floats and bools are refused), each in\n"
"range. A selector is fixed once initialised (a second __init__ raises RuntimeError); one\n"
"whose __init__ failed refuses every call until an __init__ succeeds.");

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
/* pose_error, finite_vector                                                                */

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
    double position, orientation;
    if (pose_distance(args[0], args[1], &position, &orientation) < 0) return NULL;
    return Py_BuildValue("(dd)", position, orientation);
}

PyDoc_STRVAR(finite_vector_doc,
"finite_vector(x) -> bool\n"
"\n"
"True when x is a 1-D, C-contiguous, aligned float64 NumPy array in native byte order whose\n"
"entries are all finite (no NaN, no ±inf); False for anything else, so a caller can fall\n"
"back to its full validation.");

static PyObject *
finite_vector(PyObject *module, PyObject *x)
{
    return PyBool_FromLong(is_finite_vector(x));
}

static PyMethodDef native_methods[] = {
    {"pose_error", (PyCFunction)(void (*)(void))pose_error, METH_FASTCALL, pose_error_doc},
    {"finite_vector", finite_vector, METH_O, finite_vector_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef native_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "kinframe._native",
    .m_doc = "Compiled twins of kinframe._accel's array kernels (branch selection of closed-form "
             "IK, pose errors, finiteness checks).",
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
    if (PyModule_AddObjectRef(m, "BranchSelector", (PyObject *)&BranchSelectorType) < 0 ||
        PyModule_AddIntConstant(m, "API_VERSION", API_VERSION) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
