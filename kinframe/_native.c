/*
 * kinframe._native: the few hot paths where a Python call per NumPy operation costs more than
 * the arithmetic (a closed-form IK solve is a handful of µs; each NumPy call is 0.3–1 µs).
 *
 *   BranchSelector  turns the raw branches of a closed-form solver (an n×k array of joint
 *                   angles) into its solutions: each angle wrapped into its joint's 2π window,
 *                   branches outside the joint limits rejected (round-off past a limit clipped
 *                   onto it), coinciding branches merged, the rest ordered nearest a reference
 *                   first and written into full configurations.
 *   ClosedFormPath  the usual case of a closed-form solve in one call: the backend, the
 *                   selection, Pinocchio's FK check of the best solution and the result; any
 *                   other case goes to the solver's general (Python) path.
 *   pose_error      position [m] and rotation [rad] distance between two 4×4 poses.
 *   finite_vector   True for a 1-D float64 array of finite numbers (the hot-path q check).
 *
 * kinframe.ik.subproblem documents the conventions; tests/test_native.py checks every function
 * against a NumPy implementation of the same rules.
 *
 * The API is private but safe on any input (tests/test_native_safety.py fuzzes it and runs it
 * under AddressSanitizer and UBSan): an object is usable only after a successful __init__ (a
 * ready flag every method checks), every index is range-checked at __init__ against the size
 * it indexes and index arrays must have an integer dtype, and an array is read only as an
 * aligned float64 array in native byte order (anything else is converted by PyArray_FROMANY or
 * refused). A ClosedFormPath refuses __init__ while one of its calls (which call back into
 * Python) runs, so no call sees its state replaced.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <structmember.h> /* T_OBJECT_EX: the slots of the result class */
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

/* True when x is a 1-D float64 array of n finite numbers, C-contiguous, aligned and in native
 * byte order (PyArray_ISCARRAY_RO checks all three): the array is read in place. */
static int
is_finite_vector(PyObject *x, npy_intp n)
{
    if (!PyArray_Check(x)) return 0;
    PyArrayObject *a = (PyArrayObject *)x;
    if (PyArray_TYPE(a) != NPY_DOUBLE || PyArray_NDIM(a) != 1 || !PyArray_ISCARRAY_RO(a))
        return 0;
    if (n >= 0 && PyArray_DIM(a, 0) != n) return 0;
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

/* A BranchSelector is immutable once initialised (a ClosedFormPath relies on its sizes), so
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
        if (lo_obj == NULL || hi_obj == NULL) {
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
 * base: nq values; ref: k values or NULL (the origin); skip: NULL or one byte per row, rows
 * with a nonzero byte are left out (and not counted). */
static PyObject *
select_rows(BranchSelector *self, PyArrayObject *Qa, const double *base, const double *ref,
            const unsigned char *skip, Py_ssize_t *n_rejected, Py_ssize_t *n_dropped)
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
        if (skip != NULL && skip[i]) continue;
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
                                ref == NULL ? NULL : (const double *)PyArray_DATA(ref), NULL,
                                &rejected, &dropped);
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
/* ClosedFormPath                                                                           */

typedef struct {
    PyObject_HEAD
    int ready;              /* set by a successful __init__ only; every method checks it */
    Py_ssize_t busy;        /* calls running (they call back into Python): no __init__ then */
    BranchSelector *selector;
    /* the FK check: forward_kinematics(model, data, q); frame_placement(model, data,
     * frame_id).homogeneous against the target, within tol */
    PyObject *forward_kinematics, *frame_placement, *model, *data, *frame_id;
    double tol;             /* an exact branch reproduces the target to this [m and rad] */
    double tol_near;        /* a flagged branch farther than this [m] from the target is dropped */
    PyObject *result_type;  /* the class of the result: a class with __slots__ */
    Py_ssize_t field_offset[7]; /* where its fields live in an instance (RESULT_FIELDS) */
    PyObject *method;       /* the result's method string */
    PyObject *details;      /* template of the result's details dict (copied per result) */
    /* solve(): backend(T) → an answer with the branch and flag attributes */
    PyObject *backend, *branches_attr, *flags_attr;
    PyObject *fallback;     /* fallback(target, q_ref, answer or None) → result */
    PyArrayObject *neutral; /* the base configuration when q_ref is None */
    PyArrayObject *neutral_ref; /* its chain angles, or NULL when they are all zero */
} ClosedFormPath;

static PyObject *s_solutions, *s_reason, *s_position_error, *s_orientation_error,
    *s_iterations, *s_method, *s_details, *s_homogeneous, *s_backend_branches, *s_rejected,
    *s_dropped, *s_q_ref, *zero;

/* The fields of a result, in the order of field_offset. */
static const char *RESULT_FIELDS[7] = {"solutions", "reason",     "position_error",
                                       "orientation_error", "iterations", "method", "details"};
enum { F_SOLUTIONS, F_REASON, F_POSITION, F_ORIENTATION, F_ITERATIONS, F_METHOD, F_DETAILS };

/* The instance offsets of the result class's fields: each must be a __slots__ member of the
 * class itself or of one of its bases (an offset into its own layout), no two at one offset.
 * The class must be a plain Python class (object's __new__, no built-in base but object):
 * results are made by tp_alloc and filled in place, which is sound only for such a layout. */
static int
find_field_offsets(PyTypeObject *type, Py_ssize_t *offsets)
{
    int plain = type->tp_new == PyBaseObject_Type.tp_new && type->tp_itemsize == 0;
    for (PyTypeObject *t = type; plain && t != &PyBaseObject_Type; t = t->tp_base)
        plain = t != NULL && PyType_HasFeature(t, Py_TPFLAGS_HEAPTYPE) && t->tp_itemsize == 0;
    if (!plain) {
        PyErr_Format(PyExc_TypeError, "the result class %s must be a plain class with "
                     "__slots__ (no built-in base but object, no __new__ of its own)",
                     type->tp_name);
        return -1;
    }
    for (int f = 0; f < 7; f++) {
        PyObject *d = PyObject_GetAttrString((PyObject *)type, RESULT_FIELDS[f]);
        if (d == NULL) {
            if (!PyErr_ExceptionMatches(PyExc_AttributeError)) return -1;
            PyErr_Clear();
        }
        int ok = d != NULL && Py_IS_TYPE(d, &PyMemberDescr_Type) &&
                 ((PyMemberDescrObject *)d)->d_member->type == T_OBJECT_EX &&
                 PyType_IsSubtype(type, PyDescr_TYPE(d));
        if (ok) {
            Py_ssize_t offset = ((PyMemberDescrObject *)d)->d_member->offset;
            ok = offset >= (Py_ssize_t)sizeof(PyObject) &&
                 offset + (Py_ssize_t)sizeof(PyObject *) <= type->tp_basicsize;
            for (int g = 0; ok && g < f; g++) ok = offsets[g] != offset;
            offsets[f] = offset;
        }
        Py_XDECREF(d);
        if (!ok) {
            PyErr_Format(PyExc_TypeError, "the result class %s needs a __slots__ field %s",
                         type->tp_name, RESULT_FIELDS[f]);
            return -1;
        }
    }
    return 0;
}

static int
ClosedFormPath_traverse(ClosedFormPath *self, visitproc visit, void *arg)
{
    Py_VISIT(self->selector);
    Py_VISIT(self->forward_kinematics);
    Py_VISIT(self->frame_placement);
    Py_VISIT(self->model);
    Py_VISIT(self->data);
    Py_VISIT(self->frame_id);
    Py_VISIT(self->result_type);
    Py_VISIT(self->method);
    Py_VISIT(self->details);
    Py_VISIT(self->backend);
    Py_VISIT(self->branches_attr);
    Py_VISIT(self->flags_attr);
    Py_VISIT(self->fallback);
    Py_VISIT(self->neutral);
    Py_VISIT(self->neutral_ref);
    return 0;
}

static int
ClosedFormPath_clear(ClosedFormPath *self)
{
    self->ready = 0;
    Py_CLEAR(self->selector);
    Py_CLEAR(self->forward_kinematics);
    Py_CLEAR(self->frame_placement);
    Py_CLEAR(self->model);
    Py_CLEAR(self->data);
    Py_CLEAR(self->frame_id);
    Py_CLEAR(self->result_type);
    Py_CLEAR(self->method);
    Py_CLEAR(self->details);
    Py_CLEAR(self->backend);
    Py_CLEAR(self->branches_attr);
    Py_CLEAR(self->flags_attr);
    Py_CLEAR(self->fallback);
    Py_CLEAR(self->neutral);
    Py_CLEAR(self->neutral_ref);
    return 0;
}

static void
ClosedFormPath_dealloc(ClosedFormPath *self)
{
    PyObject_GC_UnTrack(self);
    ClosedFormPath_clear(self);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* __init__ first releases whatever an earlier __init__ left (the object is then unusable), then
 * builds the new state in locals and stores it only when all of it is valid: a failed
 * __init__ leaves the object empty (no reference kept), a successful one fully replaced. */
static int
ClosedFormPath_init(ClosedFormPath *self, PyObject *args, PyObject *kwds)
{
    static char *keywords[] = {"selector", "check",    "result",  "backend", "fallback",
                               "neutral",  "neutral_ref", "branches", "flags", NULL};
    PyObject *selector, *check, *result, *backend = Py_None, *fallback = Py_None;
    PyObject *neutral = Py_None, *neutral_ref = Py_None;
    const char *branches = "Q", *flags = "is_LS";
    if (self->busy) {
        PyErr_SetString(PyExc_RuntimeError, "ClosedFormPath cannot be initialised again while "
                        "one of its calls is running");
        return -1;
    }
    ClosedFormPath_clear(self);
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O!O!O!|OOOOss", keywords, &BranchSelectorType,
                                     &selector, &PyTuple_Type, &check, &PyTuple_Type, &result,
                                     &backend, &fallback, &neutral, &neutral_ref, &branches,
                                     &flags))
        return -1;
    PyObject *fk, *placement, *model, *data, *frame_id, *result_type, *method, *details;
    double tol, tol_near;
    if (!PyArg_ParseTuple(check, "OOOOOdd;check is (forward_kinematics, frame_placement, model, "
                          "data, frame_id, tol, tol_near)", &fk, &placement, &model, &data,
                          &frame_id, &tol, &tol_near))
        return -1;
    if (!PyArg_ParseTuple(result, "O!UO!;result is (class, method, details template)",
                          &PyType_Type, &result_type, &method, &PyDict_Type, &details))
        return -1;
    BranchSelector *sel = (BranchSelector *)selector;
    if (!sel->ready) {
        PyErr_SetString(PyExc_ValueError, "the BranchSelector is not initialised");
        return -1;
    }
    Py_ssize_t field_offset[7];
    if (find_field_offsets((PyTypeObject *)result_type, field_offset) < 0) return -1;
    if (backend != Py_None && (fallback == Py_None || neutral == Py_None)) {
        PyErr_SetString(PyExc_ValueError, "solve() needs a backend, a fallback and the neutral "
                        "configuration");
        return -1;
    }
    PyArrayObject *neutral_a = NULL, *neutral_ref_a = NULL;
    PyObject *branches_attr = NULL, *flags_attr = NULL;
    if (neutral != Py_None) {
        neutral_a = as_vector(neutral, sel->nq, "neutral");
        if (neutral_a == NULL) goto fail;
    }
    if (neutral_ref != Py_None) {
        neutral_ref_a = as_vector(neutral_ref, sel->k, "neutral_ref");
        if (neutral_ref_a == NULL) goto fail;
    }
    branches_attr = PyUnicode_InternFromString(branches);
    flags_attr = PyUnicode_InternFromString(flags);
    if (branches_attr == NULL || flags_attr == NULL) goto fail;
    /* The conversions above may run Python code, which could have initialised this object
     * meanwhile: what is there is released after the new state is in place. */
    PyObject *old[15] = {
        (PyObject *)self->selector, self->forward_kinematics, self->frame_placement,
        self->model, self->data, self->frame_id, self->result_type, self->method, self->details,
        self->backend, self->branches_attr, self->flags_attr, self->fallback,
        (PyObject *)self->neutral, (PyObject *)self->neutral_ref};
#define KEEP(field, value) \
    Py_INCREF(value);      \
    self->field = value
    KEEP(selector, sel);
    KEEP(forward_kinematics, fk);
    KEEP(frame_placement, placement);
    KEEP(model, model);
    KEEP(data, data);
    KEEP(frame_id, frame_id);
    KEEP(result_type, result_type);
    KEEP(method, method);
    KEEP(details, details);
#undef KEEP
    self->backend = NULL;
    self->fallback = NULL;
    if (backend != Py_None) {
        Py_INCREF(backend);
        self->backend = backend;
        Py_INCREF(fallback);
        self->fallback = fallback;
    }
    self->neutral = neutral_a; /* the new references made above, kept */
    self->neutral_ref = neutral_ref_a;
    self->branches_attr = branches_attr;
    self->flags_attr = flags_attr;
    memcpy(self->field_offset, field_offset, sizeof(field_offset));
    self->tol = tol;
    self->tol_near = tol_near;
    self->ready = 1;
    for (int i = 0; i < 15; i++) Py_XDECREF(old[i]);
    return 0;
fail:
    Py_XDECREF(neutral_a);
    Py_XDECREF(neutral_ref_a);
    Py_XDECREF(branches_attr);
    Py_XDECREF(flags_attr);
    return -1;
}

/* The flags as a 1-D bool array (a new reference), NULL with a ValueError otherwise. */
static PyArrayObject *
as_flags(PyObject *flags, npy_intp n)
{
    PyArrayObject *a;
    if (PyArray_Check(flags) && PyArray_TYPE((PyArrayObject *)flags) == NPY_BOOL &&
        PyArray_NDIM((PyArrayObject *)flags) == 1) {
        Py_INCREF(flags);
        a = (PyArrayObject *)flags;
    }
    else {
        a = (PyArrayObject *)PyArray_FROMANY(flags, NPY_BOOL, 1, 1, NPY_ARRAY_ALIGNED);
        if (a == NULL) return NULL;
    }
    if (PyArray_DIM(a, 0) != n) {
        PyErr_Format(PyExc_ValueError, "flags must have one entry per branch (%zd), got %zd",
                     (Py_ssize_t)n, (Py_ssize_t)PyArray_DIM(a, 0));
        Py_DECREF(a);
        return NULL;
    }
    return a;
}

/* Pinocchio FK of configuration q against T: the position [m] and rotation [rad] errors. */
static int
fk_error(ClosedFormPath *self, PyObject *q, PyObject *T, double *position, double *orientation)
{
    PyObject *fk_args[3] = {self->model, self->data, q};
    PyObject *r = PyObject_Vectorcall(self->forward_kinematics, fk_args, 3, NULL);
    if (r == NULL) return -1;
    Py_DECREF(r);
    PyObject *placement_args[3] = {self->model, self->data, self->frame_id};
    PyObject *placement = PyObject_Vectorcall(self->frame_placement, placement_args, 3, NULL);
    if (placement == NULL) return -1;
    PyObject *homogeneous = PyObject_GetAttr(placement, s_homogeneous);
    Py_DECREF(placement);
    if (homogeneous == NULL) return -1;
    int failed = pose_distance(homogeneous, T, position, orientation);
    Py_DECREF(homogeneous);
    return failed;
}

#define MAX_SCREENED 16 /* more branches than this: the general path screens them */

/* Screen the flagged rows of Qa (approximate branches) by Pinocchio FK, as the general path
 * does: an exact one is kept, one farther than tol_near from the target position is marked
 * in skip, one in between (a wrist singularity that Newton steps finish) makes this return
 * 1 (the general path decides). 0 when done, -1 on error; *dropped counts the marked rows. */
static int
screen_flagged(ClosedFormPath *self, PyArrayObject *Qa, const npy_bool *flag, npy_intp flag_stride,
               PyObject *T, const double *base, unsigned char *skip, Py_ssize_t *dropped)
{
    BranchSelector *sel = self->selector;
    const Py_ssize_t n = (Py_ssize_t)PyArray_DIM(Qa, 0), nq = sel->nq;
    npy_intp dims[1] = {(npy_intp)nq};
    PyArrayObject *q = NULL;
    const char *src = (const char *)PyArray_DATA(Qa);
    const npy_intp row_stride = PyArray_STRIDE(Qa, 0), col_stride = PyArray_STRIDE(Qa, 1);
    int status = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (!*(const npy_bool *)((const char *)flag + i * flag_stride)) continue;
        if (q == NULL) {
            q = (PyArrayObject *)PyArray_SimpleNew(1, dims, NPY_DOUBLE);
            if (q == NULL) return -1;
        }
        double *values = (double *)PyArray_DATA(q);
        memcpy(values, base, sizeof(double) * nq);
        for (Py_ssize_t c = 0; c < sel->k; c++)
            values[sel->idx_q[c]] = *(const double *)(src + i * row_stride + c * col_stride);
        double position, orientation;
        if (fk_error(self, (PyObject *)q, T, &position, &orientation) < 0) {
            status = -1;
            break;
        }
        if (position <= self->tol && orientation <= self->tol) continue; /* exact: kept */
        if (!(position <= self->tol_near)) { /* out of this branch's reach (NaN too) */
            skip[i] = 1;
            (*dropped)++;
            continue;
        }
        status = 1; /* at the target position, not exact: Newton steps, in Python */
        break;
    }
    Py_XDECREF(q);
    return status;
}

static int
set_count(PyObject *dict, PyObject *key, Py_ssize_t count)
{
    PyObject *value = PyLong_FromSsize_t(count);
    if (value == NULL) return -1;
    int failed = PyDict_SetItem(dict, key, value);
    Py_DECREF(value);
    return failed;
}

/* The result, Py_None (a new reference) when the general path must decide, NULL on error. */
static PyObject *
finish_core(ClosedFormPath *self, PyObject *Q, PyObject *flags, PyObject *T, const double *base,
            const double *ref)
{
    BranchSelector *sel = self->selector;
    PyArrayObject *Qa = as_branches(sel, Q);
    if (Qa == NULL) return NULL;
    const npy_intp n = PyArray_DIM(Qa, 0);
    PyArrayObject *fa = as_flags(flags, n);
    if (fa == NULL) {
        Py_DECREF(Qa);
        return NULL;
    }
    const npy_bool *flag = (const npy_bool *)PyArray_DATA(fa);
    const npy_intp flag_stride = PyArray_STRIDE(fa, 0);
    int flagged = 0;
    for (npy_intp i = 0; i < n && !flagged; i++)
        flagged = *(const npy_bool *)((const char *)flag + i * flag_stride) != 0;
    unsigned char skip[MAX_SCREENED] = {0};
    Py_ssize_t screened_out = 0;
    if (flagged) {
        int status = n > MAX_SCREENED ? 1
                                      : screen_flagged(self, Qa, flag, flag_stride, T, base, skip,
                                                       &screened_out);
        if (status != 0) {
            Py_DECREF(Qa);
            Py_DECREF(fa);
            if (status < 0) return NULL;
            Py_RETURN_NONE;
        }
    }
    Py_ssize_t rejected, dropped;
    PyObject *solutions =
        select_rows(sel, Qa, base, ref, flagged ? skip : NULL, &rejected, &dropped);
    Py_DECREF(Qa);
    Py_DECREF(fa);
    if (solutions == NULL) return NULL;
    dropped += screened_out;
    PyObject *result = NULL, *details = NULL;
    if (PyList_GET_SIZE(solutions) == 0) {
        Py_DECREF(solutions);
        Py_RETURN_NONE;
    }
    double position_error, orientation_error;
    if (fk_error(self, PyList_GET_ITEM(solutions, 0), T, &position_error, &orientation_error) < 0)
        goto done;
    if (!(position_error <= self->tol && orientation_error <= self->tol)) {
        result = Py_None; /* off target (or T no rigid transform): the general path decides */
        Py_INCREF(result);
        goto done;
    }
    details = PyDict_Copy(self->details);
    if (details == NULL || set_count(details, s_backend_branches, (Py_ssize_t)n) ||
        set_count(details, s_rejected, rejected) || set_count(details, s_dropped, dropped))
        goto done;
    PyTypeObject *type = (PyTypeObject *)self->result_type;
    PyObject *out = type->tp_alloc(type, 0); /* slots all NULL */
    if (out == NULL) goto done;
    PyObject *values[7] = {solutions, Py_None, PyFloat_FromDouble(position_error),
                           PyFloat_FromDouble(orientation_error), zero, self->method, details};
    if (values[F_POSITION] == NULL || values[F_ORIENTATION] == NULL) {
        Py_XDECREF(values[F_POSITION]);
        Py_XDECREF(values[F_ORIENTATION]);
        Py_DECREF(out);
        goto done;
    }
    Py_INCREF(solutions);
    Py_INCREF(Py_None);
    Py_INCREF(zero);
    Py_INCREF(self->method);
    Py_INCREF(details);
    for (int f = 0; f < 7; f++) *(PyObject **)((char *)out + self->field_offset[f]) = values[f];
    result = out;
done:
    Py_DECREF(solutions);
    Py_XDECREF(details);
    return result;
}

PyDoc_STRVAR(finish_doc,
"finish(Q, flags, T, base, ref=None, /) -> result or None\n"
"\n"
"The whole result of a closed-form solve when nothing needs attention, else None (the\n"
"caller's general path then handles the case): each flagged branch (flags: one bool per\n"
"row of Q, true for an approximate branch) either exact by the check (kept) or farther than\n"
"tol_near from the target position (dropped), at least one solution from the selector's\n"
"select(), and the best one reproducing the 4×4 target T within tol. The result is an\n"
"instance of the result class with the fields solutions, reason (None), position_error,\n"
"orientation_error (of the best solution), iterations (0), method and details (a copy of\n"
"the template with backend_branches, rejected and dropped set), set in its slots without\n"
"calling __init__.");

static int
path_ready(ClosedFormPath *self)
{
    if (self->ready) return 1;
    PyErr_SetString(PyExc_RuntimeError, "ClosedFormPath is not initialised: call __init__ with "
                    "valid arguments first");
    return 0;
}

static PyObject *
ClosedFormPath_finish(ClosedFormPath *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs < 4 || nargs > 5) {
        PyErr_SetString(PyExc_TypeError, "finish takes (Q, flags, T, base) or (Q, flags, T, "
                        "base, ref)");
        return NULL;
    }
    if (!path_ready(self)) return NULL;
    self->busy++; /* the conversions and the FK check call back into Python */
    PyArrayObject *base, *ref;
    PyObject *result = NULL;
    if (base_and_ref(self->selector, args[3], nargs == 5 ? args[4] : Py_None, &base, &ref) == 0) {
        result = finish_core(self, args[0], args[1], args[2], (const double *)PyArray_DATA(base),
                             ref == NULL ? NULL : (const double *)PyArray_DATA(ref));
        Py_DECREF(base);
        Py_XDECREF(ref);
    }
    self->busy--;
    return result;
}

PyDoc_STRVAR(solve_doc,
"solve(target, q_ref=None) -> result\n"
"\n"
"One closed-form solve: for a float64 4×4 target and a q_ref that is None or a float64\n"
"vector of nq finite values, backend(target), then finish() with base = q_ref (or the\n"
"neutral configuration) and ref = its chain angles. Any other input, and any answer that\n"
"finish() leaves to the general path, goes to fallback(target, q_ref, answer or None).");

static PyObject *solve_core(ClosedFormPath *self, PyObject *target, PyObject *q_ref);

static PyObject *
ClosedFormPath_solve(ClosedFormPath *self, PyObject *const *args, size_t nargsf,
                     PyObject *kwnames)
{
    Py_ssize_t nargs = PyVectorcall_NARGS(nargsf);
    PyObject *target = nargs > 0 ? args[0] : NULL, *q_ref = nargs > 1 ? args[1] : Py_None;
    if (kwnames != NULL) {
        for (Py_ssize_t i = 0; i < PyTuple_GET_SIZE(kwnames); i++) {
            PyObject *name = PyTuple_GET_ITEM(kwnames, i);
            if (nargs == 1 && PyUnicode_Compare(name, s_q_ref) == 0) {
                q_ref = args[nargs + i];
            }
            else {
                PyErr_Format(PyExc_TypeError, "solve() got an unexpected keyword argument %R",
                             name);
                return NULL;
            }
        }
    }
    if (target == NULL || nargs > 2) {
        PyErr_SetString(PyExc_TypeError, "solve takes (target, q_ref=None)");
        return NULL;
    }
    if (!path_ready(self)) return NULL;
    if (self->backend == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "solve needs a ClosedFormPath built with a backend");
        return NULL;
    }
    self->busy++; /* the backend, the FK check and the fallback are Python calls */
    PyObject *result = solve_core(self, target, q_ref);
    self->busy--;
    return result;
}

/* The work of solve() on a ready path with a backend. */
static PyObject *
solve_core(ClosedFormPath *self, PyObject *target, PyObject *q_ref)
{
    BranchSelector *sel = self->selector;
    PyArrayObject *T = (PyArrayObject *)target;
    /* A byte-swapped or unaligned target is not the usual case: the general path converts it
     * before the backend sees it. */
    int usual = PyArray_CheckExact(target) && PyArray_TYPE(T) == NPY_DOUBLE &&
                PyArray_NDIM(T) == 2 && PyArray_DIM(T, 0) == 4 && PyArray_DIM(T, 1) == 4 &&
                PyArray_ISNOTSWAPPED(T) && PyArray_ISALIGNED(T);
    const double *base = NULL, *ref = NULL;
    double ref_values[16];
    if (usual && q_ref == Py_None) {
        base = (const double *)PyArray_DATA(self->neutral);
        ref = self->neutral_ref == NULL ? NULL : (const double *)PyArray_DATA(self->neutral_ref);
    }
    else if (usual && sel->k <= 16 && is_finite_vector(q_ref, sel->nq)) {
        base = (const double *)PyArray_DATA((PyArrayObject *)q_ref);
        for (Py_ssize_t c = 0; c < sel->k; c++) ref_values[c] = base[sel->idx_q[c]];
        ref = ref_values;
    }
    PyObject *answer = NULL;
    if (base != NULL) {
        PyObject *backend_args[1] = {target};
        answer = PyObject_Vectorcall(self->backend, backend_args, 1, NULL);
        if (answer == NULL) return NULL;
        PyObject *Q = PyObject_GetAttr(answer, self->branches_attr);
        PyObject *flags = Q == NULL ? NULL : PyObject_GetAttr(answer, self->flags_attr);
        PyObject *result = flags == NULL ? NULL : finish_core(self, Q, flags, target, base, ref);
        Py_XDECREF(Q);
        Py_XDECREF(flags);
        if (result == NULL) {
            Py_DECREF(answer);
            return NULL;
        }
        if (result != Py_None) {
            Py_DECREF(answer);
            return result;
        }
        Py_DECREF(result);
    }
    PyObject *fallback_args[3] = {target, q_ref, answer == NULL ? Py_None : answer};
    PyObject *result = PyObject_Vectorcall(self->fallback, fallback_args, 3, NULL);
    Py_XDECREF(answer);
    return result;
}

static PyMethodDef ClosedFormPath_methods[] = {
    {"finish", (PyCFunction)(void (*)(void))ClosedFormPath_finish, METH_FASTCALL, finish_doc},
    {"solve", (PyCFunction)(void (*)(void))ClosedFormPath_solve, METH_FASTCALL | METH_KEYWORDS,
     solve_doc},
    {NULL, NULL, 0, NULL},
};

PyDoc_STRVAR(ClosedFormPath_doc,
"ClosedFormPath(selector, check, result, backend=None, fallback=None, neutral=None,\n"
"               neutral_ref=None, branches='Q', flags='is_LS')\n"
"\n"
"The usual case of a closed-form IK solve in one compiled call (see finish() and solve()).\n"
"selector: the BranchSelector of the solver; check: (forward_kinematics, frame_placement,\n"
"model, data, frame_id, tol, tol_near), the FK check (Pinocchio's functions) of flagged\n"
"branches and of the best solution;\n"
"result: (class with __slots__ for those fields, method, details template). For solve():\n"
"backend, the compiled solver\n"
"(a 4×4 pose → an answer whose attributes `branches` and `flags` hold the n×k branch angles\n"
"and one approximate-branch flag per row), fallback(target, q_ref, answer or None), the\n"
"general path, and the neutral configuration with its chain angles (None: all zero).\n"
"__init__ may be called again (not from inside one of the path's own calls): it first\n"
"releases everything the path held, so a failed one leaves it unusable until an __init__\n"
"succeeds. The result class must be a plain class with those __slots__ fields.");

static PyTypeObject ClosedFormPathType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "kinframe._native.ClosedFormPath",
    .tp_basicsize = sizeof(ClosedFormPath),
    .tp_dealloc = (destructor)ClosedFormPath_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_doc = ClosedFormPath_doc,
    .tp_traverse = (traverseproc)ClosedFormPath_traverse,
    .tp_clear = (inquiry)ClosedFormPath_clear,
    .tp_methods = ClosedFormPath_methods,
    .tp_init = (initproc)ClosedFormPath_init,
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
"True when x is a 1-D, C-contiguous float64 NumPy array whose entries are all finite (no NaN,\n"
"no ±inf); False for anything else, so a caller can fall back to its full validation.");

static PyObject *
finite_vector(PyObject *module, PyObject *x)
{
    return PyBool_FromLong(is_finite_vector(x, -1));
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
#define INTERN(var, text) \
    if ((var = PyUnicode_InternFromString(text)) == NULL) return NULL
    INTERN(s_solutions, "solutions");
    INTERN(s_reason, "reason");
    INTERN(s_position_error, "position_error");
    INTERN(s_orientation_error, "orientation_error");
    INTERN(s_iterations, "iterations");
    INTERN(s_method, "method");
    INTERN(s_details, "details");
    INTERN(s_homogeneous, "homogeneous");
    INTERN(s_backend_branches, "backend_branches");
    INTERN(s_rejected, "rejected");
    INTERN(s_dropped, "dropped");
    INTERN(s_q_ref, "q_ref");
#undef INTERN
    if ((zero = PyLong_FromLong(0)) == NULL) return NULL;
    if (PyType_Ready(&BranchSelectorType) < 0 || PyType_Ready(&ClosedFormPathType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&native_module);
    if (m == NULL) return NULL;
    if (PyModule_AddObjectRef(m, "BranchSelector", (PyObject *)&BranchSelectorType) < 0 ||
        PyModule_AddObjectRef(m, "ClosedFormPath", (PyObject *)&ClosedFormPathType) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
