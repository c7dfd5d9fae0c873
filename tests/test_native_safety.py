"""kinframe._native on any input: a right answer or a Python exception, never a crash.

The module is optional (kinframe._accel falls back to NumPy twins, tests/test_native.py checks
that both agree); this file skips when it is not built. Each defect found in the compiled
private API has a test here that fails (or crashes, in a
subprocess) on the code before the fix; a hypothesis fuzz then throws random shapes, dtypes,
byte orders, layouts and indices at every entry point, in a child process (it keeps using
objects whose __init__ failed, which crashed the interpreter before). The last test builds the
module with AddressSanitizer and UndefinedBehaviorSanitizer and runs this whole file against
that build in a subprocess: the sanitizers see the out-of-bounds reads and writes that a normal
build survives silently.

The module under test is ``kinframe._native``, or the build whose path is in the environment
variable ``KINFRAME_NATIVE_UNDER_TEST`` (set by the sanitizer test for its subprocess). The
file imports nothing else of kinframe, so the sanitized run loads only that build.
"""

from __future__ import annotations

import importlib.util
import math
import os
import shutil
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
UNDER_TEST = "KINFRAME_NATIVE_UNDER_TEST"


def _load_native():
    """The module under test: the build named in the environment, else the installed one."""
    path = os.environ.get(UNDER_TEST)
    if not path:
        try:
            import kinframe._native
        except ImportError:
            pytest.skip(
                "kinframe._native is not built (no C compiler at install time): kinframe runs "
                "on its NumPy twins and there is no compiled code to check",
                allow_module_level=True,
            )
        return kinframe._native
    spec = importlib.util.spec_from_file_location("kinframe._native", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


native = _load_native()
BranchSelector = native.BranchSelector


# A pose for the layout tests: q = (x, y, θ), the frame at (x, y, 0) turned θ about z.
def pose_of(q: np.ndarray) -> np.ndarray:
    c, s = math.cos(q[2]), math.sin(q[2])
    return np.array([[c, -s, 0, q[0]], [s, c, 0, q[1]], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=float)


# -- running code that may crash the interpreter ------------------------------------------------
def run_child(code: str, tmp_path: Path) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter that has the module under test as ``native``."""
    prelude = textwrap.dedent(
        f"""
        import importlib.util, math, sys
        import numpy as np
        spec = importlib.util.spec_from_file_location("kinframe._native", {native.__file__!r})
        native = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(native)
        BranchSelector = native.BranchSelector
        """
    )
    return subprocess.run(
        [sys.executable, "-c", prelude + textwrap.dedent(code)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )


def _use_after_failed_init(init_args: str, rows: int) -> str:
    """A selector whose ``__init__(init_args)`` failed, then asked to select ``rows`` rows."""
    return f"""
        s = BranchSelector.__new__(BranchSelector)
        try:
            s.__init__({init_args})
        except ValueError:
            pass
        s.select(np.zeros(({rows}, 2)), np.zeros(3))
        """


#: A failed ``__init__`` per defect: its arguments, and the rows selected afterwards.
FAILED_INITS = {
    "limited out of range": ("3, [0, 1], None, [5], [0.0], [1.0]", 1),
    "idx_q out of range": ("3, [0, 10**6]", 4),
    "lower of the wrong length": ("3, [0, 1], None, [0, 1], [0.0], [1.0, 1.0]", 1),
}

# Calls that crashed (or wrote past a buffer) before the fix; each must now end the child with
# the exception named (its traceback's last line, exit code 1), not a signal or a silent pass.
CRASHES = {
    f"selector used after a failed init ({why})": (
        _use_after_failed_init(*init),
        "RuntimeError: BranchSelector is not initialised",
    )
    for why, init in FAILED_INITS.items()
}


@pytest.mark.parametrize("case", list(CRASHES))
def test_calls_that_crashed_now_raise(case, tmp_path):
    code, error = CRASHES[case]
    done = run_child(code + "\n", tmp_path)
    assert done.returncode == 1, (done.returncode, done.stderr[-2000:])
    assert done.stderr.strip().splitlines()[-1].startswith(error), done.stderr[-2000:]


# -- each defect, in process (wrong answers rather than crashes) --------------------------------
def test_an_out_of_range_index_leaves_the_selector_unusable():
    selector = BranchSelector.__new__(BranchSelector)
    for idx_q in ([0, 3], [-1, 0], [0, 2**40]):
        with pytest.raises(ValueError, match="is not an index of a configuration of size 3"):
            selector.__init__(3, idx_q)
        with pytest.raises(RuntimeError, match="not initialised"):
            selector.select(np.zeros((2, 2)), np.zeros(3))
    assert repr(selector) == "BranchSelector(not initialised)"
    selector.__init__(3, [2, 0])  # a failed __init__ may be followed by a good one
    solutions, _, _ = selector.select(np.array([[1.0, 2.0]]), np.full(3, 7.0))
    np.testing.assert_array_equal(solutions, [[2.0, 7.0, 1.0]])
    with pytest.raises(RuntimeError, match="already initialised"):
        selector.__init__(3, [0, 1])  # then it is fixed: its callers rely on its sizes


def test_a_negative_configuration_size_is_refused():
    with pytest.raises(ValueError, match="nq must be >= 0"):
        BranchSelector(-1, [])


@pytest.mark.parametrize(
    ("idx_q", "limited"),
    [
        ([0.9, 1.7], None),
        (np.array([0.0, 1.0]), None),
        (np.array([0, 1], dtype=np.float32), None),
        (np.array([True, False]), None),
        ([0, 1], [0.5]),
        ([0, 1], np.array([1.0])),
    ],
)
def test_indices_that_are_not_integers_are_refused(idx_q, limited):
    with pytest.raises(ValueError, match="must hold integers, got dtype"):
        BranchSelector(3, idx_q, None, limited, [0.0], [1.0])


def test_indices_of_any_integer_dtype_and_order_are_taken():
    Q = np.array([[0.25, -0.5]])
    want, _, _ = BranchSelector(4, [3, 1]).select(Q, np.zeros(4))
    for idx_q in (np.array([3, 1], ">i8"), np.array([3, 1], np.uint8), (3, 1), range(3, 0, -2)):
        got, _, _ = BranchSelector(4, idx_q).select(Q, np.zeros(4))
        np.testing.assert_array_equal(got, want)
    empty = BranchSelector(2, [], None, [], [], [])  # no chain joint: each row is the base
    assert empty.select(np.zeros((1, 0)), np.ones(2))[0][0].tolist() == [1.0, 1.0]


def swapped(a: np.ndarray) -> np.ndarray:
    """The same numbers stored big-endian (on this little-endian machine: byte-swapped)."""
    return np.asarray(a, dtype=np.float64).astype(">f8")


def unaligned(a: np.ndarray) -> np.ndarray:
    """The same numbers in a buffer that starts one byte off a double's alignment."""
    a = np.asarray(a, dtype=np.float64)
    u = np.zeros(a.nbytes + 1, np.uint8)[1:].view(np.float64).reshape(a.shape)
    u[...] = a
    assert not u.flags.aligned
    return u


LAYOUTS = {
    "byte-swapped": swapped,
    "unaligned": unaligned,
    "Fortran": np.asfortranarray,
    "strided": lambda a: np.repeat(np.asarray(a), 2, axis=-1)[..., ::2],
    "list": lambda a: np.asarray(a).tolist(),
}


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_poses_are_read_as_their_numbers_in_any_layout(layout):
    A = pose_of(np.array([0.1, -0.2, 0.3]))
    B = pose_of(np.array([1.1, 0.2, -0.4]))
    want = native.pose_error(A, B)
    assert want[0] == pytest.approx(math.hypot(1.0, 0.4)) and want[1] == pytest.approx(0.7)
    to = LAYOUTS[layout]
    assert native.pose_error(to(A), to(B)) == want
    assert native.pose_error(A, to(B)) == want


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_branches_base_and_ref_are_read_as_their_numbers_in_any_layout(layout):
    selector = BranchSelector(4, [3, 0, 2], [-math.pi] * 3, [1], [-1.0], [1.0], tol_dedup=1e-9)
    Q = np.array([[0.5, 0.25, -0.75], [7.0, 0.5, 0.0], [0.1, 3.0, 0.2], [np.nan, 0.0, 0.0]])
    base, ref = np.array([1.0, 2.0, 3.0, 4.0]), np.array([0.4, 0.1, 0.0])
    want = selector.select(Q, base, ref)
    assert (len(want[0]), want[1], want[2]) == (2, 1, 1)
    to = LAYOUTS[layout]
    for args in ((to(Q), base, ref), (Q, to(base), ref), (Q, base, to(ref))):
        solutions, rejected, dropped = selector.select(*args)
        assert (rejected, dropped) == want[1:]
        for got, expected in zip(solutions, want[0], strict=True):
            assert got.tobytes() == expected.tobytes()  # bit for bit


def test_a_byte_swapped_vector_is_not_a_finite_float64_vector():
    # The caller's fallback validation converts it; the fast check must not read it raw.
    assert native.finite_vector(swapped([np.nan, 0.0])) is False
    assert native.finite_vector(swapped([1.0, 2.0])) is False
    assert native.finite_vector(unaligned([1.0, 2.0])) is False


# -- the fuzz -----------------------------------------------------------------------------------
VALUES = [0.0, -0.5, 1.0, 3.5, -7.0, 1e300, -1e-300, math.pi, math.nan, math.inf, -math.inf]
FLOAT_DTYPES = ["<f8", "<f8", ">f8", "<f4", ">f4", "<i8", ">i4"]  # converted to float64
ODD_DTYPES = ["?", "u1", "c16", "O", "U3"]  # refused, or converted by NumPy's rules
FUZZ_EXAMPLES = int(os.environ.get("KINFRAME_NATIVE_FUZZ_EXAMPLES", "200"))
FUZZ = settings(
    max_examples=FUZZ_EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=list(HealthCheck),
)


def _stored(draw, values: np.ndarray, dtypes: list[str]) -> np.ndarray:
    """values in a drawn dtype, byte order and memory layout."""
    with np.errstate(all="ignore"):
        a = values.astype(draw(st.sampled_from(dtypes)))
    layout = draw(st.sampled_from(["c", "c", "f", "strided", "unaligned", "readonly", "broadcast"]))
    if layout == "f":
        a = np.asfortranarray(a)
    elif layout == "strided" and a.ndim:
        a = np.repeat(a, 2, axis=-1)[..., ::2]
    elif layout == "unaligned" and a.dtype.kind in "fiuc" and a.dtype.itemsize > 1:
        u = np.zeros(a.nbytes + 1, np.uint8)[1:].view(a.dtype).reshape(a.shape)
        u[...] = a
        a = u
    elif layout == "readonly":
        a.flags.writeable = False
    elif layout == "broadcast" and a.ndim and a.size:
        a = np.broadcast_to(a[..., :1], a.shape)
    return a


@st.composite
def array_like(draw, shape: tuple[int, ...] | None = None):
    """Where an array of ``shape`` goes: mostly one (any float dtype, order, layout) or else
    anything."""
    if shape is not None and draw(st.integers(0, 6)):
        values = np.resize(np.array(draw(st.lists(st.sampled_from(VALUES), min_size=1))), shape)
        return _stored(draw, values, FLOAT_DTYPES)
    kind = draw(st.sampled_from(["array", "array", "list", "scalar", "none", "text", "ragged"]))
    if kind == "none":
        return None
    if kind == "scalar":
        return draw(st.sampled_from([*VALUES, 3, b"\x00", object()]))
    if kind == "text":
        return "abc"
    if kind == "ragged":
        return [[1.0, 2.0], [3.0]]
    any_shape = tuple(draw(st.lists(st.integers(0, 5), max_size=3)))
    values = np.resize(np.array(draw(st.lists(st.sampled_from(VALUES), min_size=1))), any_shape)
    if kind == "list":
        return values.tolist()
    return _stored(draw, values, FLOAT_DTYPES + ODD_DTYPES)


@st.composite
def index_like(draw, size: int):
    """Indices into ``size`` entries: mostly valid (any integer dtype), sometimes not."""
    kind = draw(st.sampled_from(["valid"] * 6 + ["out of range"] * 2 + ["not integers"] * 2))
    high = size - 1 if kind == "valid" else size + 2
    if high < 0:
        return []
    ints = draw(st.lists(st.integers(0 if kind == "valid" else -3, high), max_size=7))
    if kind == "not integers" and draw(st.booleans()):
        return draw(array_like())
    if kind == "not integers":
        dtypes = ["<f8", "<f4", "?", "O"]
    else:
        dtypes = ["<i8", ">i8", "<i4", "i2"] + (["u1", "u8"] if min(ints, default=0) >= 0 else [])
    if draw(st.integers(0, 3)) == 0:
        return ints
    with np.errstate(all="ignore"):
        return np.array(ints).astype(draw(st.sampled_from(dtypes)))


def _length(x: object, default: int) -> int:
    """len(x) when x is a 1-D sequence NumPy can read, else ``default``."""
    try:
        return len(x) if np.ndim(x) == 1 else default
    except (ValueError, TypeError):
        return default


ALLOWED = (ValueError, TypeError, RuntimeError, MemoryError, OverflowError)


REFUSED = "refused"


def attempt(call, *args, **kwargs):
    """call(*args, **kwargs), or REFUSED when it raised an error a caller can meet (SystemError,
    the sign of a C API misuse, is none of them and fails the test)."""
    try:
        return call(*args, **kwargs)
    except ALLOWED:
        return REFUSED


@st.composite
def selector_args(draw):
    nq = draw(st.integers(0, 8)) if draw(st.integers(0, 9)) else draw(st.integers(-3, -1))
    idx_q = draw(index_like(max(nq, 0)))
    k = _length(idx_q, 3)
    args = [nq, idx_q]
    n_optional = draw(st.integers(0, 4))
    if n_optional >= 1:
        args.append(draw(st.one_of(st.none(), array_like((k,)))))
    if n_optional >= 2:
        args.append(draw(st.one_of(st.none(), index_like(k))))
    if n_optional >= 3:
        m = _length(args[3], 1) if draw(st.integers(0, 3)) else draw(st.integers(0, 4))
        args += [draw(array_like((m,))), draw(array_like((m,)))]
    kwargs = {}
    if draw(st.integers(0, 2)) == 0:
        kwargs["tol_limit"] = draw(st.sampled_from([0.0, 1e-9, 0.5, math.inf, -1.0, math.nan]))
    if draw(st.integers(0, 2)) == 0:
        kwargs["tol_dedup"] = draw(st.sampled_from([0.0, 1e-6, 10.0, -0.0, -1e-9, math.nan]))
    return args, kwargs


def check_solutions(solutions: list, base: object, idx_q: object, nq: int) -> None:
    """Solutions of accepted input: nq float64 numbers each, base's numbers off the chain."""
    assert isinstance(solutions, list)
    off_chain = np.setdiff1d(np.arange(nq), np.asarray(idx_q, dtype=np.intp))
    want = np.asarray(base, dtype=np.float64)[off_chain]
    for q in solutions:
        assert q.dtype == np.float64 and q.shape == (nq,) and q.flags.writeable
        assert np.array_equal(q[off_chain], want, equal_nan=True)


@FUZZ
@given(args=selector_args(), data=st.data())
def fuzz_the_branch_selector(args, data):
    positional, keywords = args
    selector = BranchSelector.__new__(BranchSelector)
    attempt(selector.__init__, *positional, **keywords)  # when it fails, used all the same
    ready = repr(selector) != "BranchSelector(not initialised)"
    event(f"selector: {'ready' if ready else 'refused'}")
    nq, k = (positional[0], _length(positional[1], 0)) if ready else (3, 2)
    for _ in range(data.draw(st.integers(1, 3))):
        Q = data.draw(array_like((data.draw(st.integers(0, 20)), k)))
        base = data.draw(array_like((nq,)))
        call = [Q, base] if data.draw(st.booleans()) else [Q, base, data.draw(array_like((k,)))]
        if data.draw(st.integers(0, 9)) == 0:
            call = call[: data.draw(st.integers(0, 3))] + [None] * data.draw(st.integers(0, 2))
        out = attempt(selector.select, *call)
        event(f"select: {'refused' if out is REFUSED else 'answer'}")
        if out is not REFUSED:
            assert ready
            solutions, rejected, dropped = out
            check_solutions(solutions, base, positional[1], nq)
            assert len(solutions) + rejected + dropped <= len(np.asarray(Q))
    attempt(selector.__init__, *positional, **keywords)  # again: refused when it was ready


@FUZZ
@given(a=array_like(), b=st.one_of(array_like((4, 4)), array_like()))
def fuzz_pose_error_and_finite_vector(a, b):
    out = attempt(native.pose_error, a, b)
    if out is not REFUSED:
        assert np.shape(a) == (4, 4) and np.shape(b) == (4, 4)
    finite = native.finite_vector(a)
    assert finite is (
        isinstance(a, np.ndarray)
        and a.dtype == np.dtype("<f8")
        and a.ndim == 1
        and a.flags.c_contiguous
        and a.flags.aligned
        and bool(np.all(np.isfinite(a)))
    )


FUZZERS = ("fuzz_the_branch_selector", "fuzz_pose_error_and_finite_vector")


def test_the_fuzz_in_a_child_process(tmp_path):
    """The fuzz keeps using objects whose __init__ failed, which crashed the interpreter before
    the fix: in a child process a crash fails this test instead of ending the suite."""
    code = f"""
    import importlib.util
    spec = importlib.util.spec_from_file_location("test_native_safety", {__file__!r})
    tests = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tests)
    for name in {FUZZERS!r}:
        getattr(tests, name)()
        print(name, "passed", flush=True)
    """
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        cwd=tmp_path,
        env={**os.environ, UNDER_TEST: native.__file__},
        capture_output=True,
        text=True,
        timeout=600,
    )
    output = done.stdout + done.stderr
    assert done.returncode == 0, (done.returncode, output[-6000:])
    assert [line.split()[0] for line in done.stdout.splitlines()] == list(FUZZERS), output


# -- the same under the sanitizers --------------------------------------------------------------
SANITIZED = "KINFRAME_NATIVE_SANITIZED"  # set in the sanitized run: it does not start another
CHILD_PYTEST = ("-q", "-x", "--noconftest", "-p", "no:randomly", "-p", "no:cacheprovider")


def _sanitized_build(tmp_path: Path) -> Path:
    """kinframe/_native.c built with ASan and UBSan into tmp_path (gcc, as setup.py would)."""
    target = tmp_path / ("_native" + sysconfig.get_config_var("EXT_SUFFIX"))
    command = [
        "gcc",
        "-shared",
        "-fPIC",
        "-g",
        "-O1",
        "-fsanitize=address,undefined",
        "-fno-sanitize-recover=all",
        "-fno-omit-frame-pointer",
        "-I",
        sysconfig.get_paths()["include"],
        "-I",
        np.get_include(),
        str(ROOT / "kinframe" / "_native.c"),
        "-o",
        str(target),
    ]
    built = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert built.returncode == 0, built.stderr
    return target


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc to build the sanitized module")
@pytest.mark.skipif(SANITIZED in os.environ, reason="this is the sanitized run")
def test_every_case_above_under_address_and_undefined_behaviour_sanitizers(tmp_path):
    build = _sanitized_build(tmp_path)
    libasan = subprocess.run(
        ["gcc", "-print-file-name=libasan.so"], capture_output=True, text=True, check=True
    ).stdout.strip()
    env = {
        **os.environ,
        UNDER_TEST: str(build),
        SANITIZED: "1",
        "LD_PRELOAD": libasan,
        # CPython leaks at exit by design; a refused huge allocation is a MemoryError
        "ASAN_OPTIONS": "detect_leaks=0:allocator_may_return_null=1",
        "UBSAN_OPTIONS": "print_stacktrace=1",
        "KINFRAME_NATIVE_FUZZ_EXAMPLES": "150",
        "PYTHONDONTWRITEBYTECODE": "1",
    }
    done = subprocess.run(
        [sys.executable, "-m", "pytest", __file__, *CHILD_PYTEST],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    output = done.stdout + done.stderr
    for report in ("AddressSanitizer", "runtime error:", "LeakSanitizer", "Segmentation fault"):
        assert report not in output, output[-6000:]
    assert done.returncode == 0, output[-6000:]
    assert " passed" in done.stdout and "failed" not in done.stdout, done.stdout[-3000:]
