"""kinframe._accel's kernels, the compiled ``kinframe._native`` and its NumPy twins: each on the
rules, and the two against each other (bit for bit) on many seeded random inputs."""

from __future__ import annotations

import ast
import json
import math
import os
import subprocess
import sys
import textwrap
import types
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from kinframe import _accel
from kinframe.ik.subproblem import backend_available

ROOT = Path(__file__).resolve().parents[1]
COMPILED = _accel.compiled()
requires_compiled = pytest.mark.skipif(
    COMPILED is None, reason="kinframe._native is not built (no C compiler at install time)"
)
TWINS = _accel.TWINS


@pytest.fixture(
    params=[
        pytest.param(TWINS, id="numpy"),
        pytest.param(COMPILED, id="compiled", marks=requires_compiled),
    ]
)
def kernels(request):
    """Each implementation of the kernels in turn."""
    return request.param


# -- the selector's rules ---------------------------------------------------------------------
def test_select_wraps_limits_merges_and_orders(kernels):
    # A 5-joint robot whose chain is joints 4, 0, 2; joint 0 limited to [-1, 2], joint 2 to [0, 3].
    selector = kernels.BranchSelector(
        5,
        [4, 0, 2],
        [-math.pi, -1.0, 0.0],
        [1, 2],
        [-1.0, 0.0],
        [2.0, 3.0],
        tol_limit=1e-9,
        tol_dedup=1e-6,
    )
    base = np.array([0.5, -0.25, 0.125, 7.0, 9.0])
    Q = np.array(
        [
            [0.5, 0.5, 1.0],  # kept
            [0.5 + 2 * math.pi, 0.5, 1.0 + 1e-8],  # the first once wrapped: merged into it
            [0.1, 2.5, 1.0],  # joint 0 past its upper limit: rejected
            [np.nan, 0.0, 1.0],  # dropped
            [-0.2, 2.0 + 5e-10, 2.0],  # past the limit by round-off: clipped onto it
            [0.0, 0.0, 0.0],  # nearest the origin: first
        ]
    )
    solutions, rejected, dropped = selector.select(Q, base)
    assert (rejected, dropped) == (1, 1)
    want = [[0.0, -0.25, 0.0, 7.0, 0.0], [0.5, -0.25, 1.0, 7.0, 0.5], [2.0, -0.25, 2.0, 7.0, -0.2]]
    np.testing.assert_allclose(solutions, want, rtol=0, atol=1e-15)  # wrapping rounds
    by_ref = selector.select(Q, base, np.array([-0.2, 2.0, 2.0]))[0]
    np.testing.assert_allclose(by_ref, [want[2], want[1], want[0]], rtol=0, atol=1e-15)


def test_select_reads_any_memory_layout_and_copies_out(kernels):
    Q = np.asfortranarray(np.array([[0.3, 0.2, 0.1], [0.1, 0.2, 0.35], [0.0, 0.0, 0.05]]))
    Q.flags.writeable = False  # a backend's read-only buffer
    selector = kernels.BranchSelector(3, [0, 1, 2])
    solutions, rejected, dropped = selector.select(Q, np.zeros(3))
    assert (rejected, dropped) == (0, 0)
    np.testing.assert_array_equal(solutions, [Q[2], Q[0], Q[1]])  # nearest the origin first
    solutions[0][0] = 99.0  # every solution is its own writable array
    assert Q[2, 0] == 0.0 and solutions[1][0] == 0.3
    by_ref, _, _ = selector.select(Q[::-1], np.zeros(3), np.array([0.3, 0.2, 0.1]))
    np.testing.assert_array_equal(by_ref[0], Q[0])


def test_equal_distances_keep_the_row_order(kernels):
    Q = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    solutions, _, _ = kernels.BranchSelector(2, [0, 1]).select(Q, np.zeros(2))
    np.testing.assert_array_equal(solutions, Q)


def test_rows_past_a_limit_by_round_off_are_clipped_onto_it(kernels):
    selector = kernels.BranchSelector(2, [0, 1], None, [0], [-1.0], [1.0], tol_limit=1e-9)
    Q = np.array([[1.0 + 1e-10, 0.0], [1.1, 0.0]])
    solutions, rejected, _ = selector.select(Q, np.zeros(2))
    assert rejected == 1
    assert solutions[0][0] == 1.0


def test_nan_rows_are_dropped_not_returned(kernels):
    Q = np.array([[np.nan, 0.0], [0.5, np.inf], [0.1, 0.2]])
    solutions, rejected, dropped = kernels.BranchSelector(2, [0, 1]).select(Q, np.zeros(2))
    assert (len(solutions), rejected, dropped) == (1, 0, 2)


def test_an_empty_answer_gives_no_solution(kernels):
    selector = kernels.BranchSelector(6, range(6))
    assert selector.select(np.zeros((0, 0)), np.zeros(6)) == ([], 0, 0)


def test_a_selector_is_usable_only_once_initialised(kernels):
    selector = kernels.BranchSelector.__new__(kernels.BranchSelector)
    assert repr(selector) == "BranchSelector(not initialised)"
    with pytest.raises(ValueError, match="is not an index"):
        selector.__init__(3, [0, 3])
    with pytest.raises(RuntimeError, match="not initialised"):
        selector.select(np.zeros((1, 2)), np.zeros(3))
    selector.__init__(3, [2, 0])
    assert repr(selector) == "BranchSelector(nq=3, chain joints=2, wrap=False, limited=0)"
    with pytest.raises(RuntimeError, match="already initialised"):
        selector.__init__(3, [0, 1])


SELECTOR_ERRORS = [
    ((3, [0, 5]), {}, "idx_q"),
    ((3, [0, 1], [0.0]), {}, "window_low must have 2 entries"),
    ((3, [0, 1], None, [2], [0.0], [1.0]), {}, "limited"),
    ((3, [0, 1], None, [1]), {}, "lower and upper"),
    ((3, [0, 1], None, [1], None, [1.0]), {}, "lower and upper"),
    ((3, [0, 1]), {"tol_dedup": -1.0}, ">= 0"),
    ((3, [0, 1]), {"tol_limit": math.nan}, ">= 0"),
    ((-1, []), {}, "nq must be >= 0"),
    ((3, [0.0, 1.0]), {}, "must hold integers, got dtype float64"),
    ((3, [True, False]), {}, "must hold integers, got dtype bool"),
    ((3, [[0, 1]]), {}, "1-D array of integers"),
    ((3, [0, 1], "ab"), {}, "window_low must be a 1-D array of numbers"),
    ((3, [0, 1], None, [1], [0.0, 1.0], [1.0]), {}, "lower must have 1 entries"),
]


@pytest.mark.parametrize(("args", "kwargs", "problem"), SELECTOR_ERRORS)
def test_a_wrong_selector_is_refused(kernels, args, kwargs, problem):
    with pytest.raises(ValueError, match=problem):
        kernels.BranchSelector(*args, **kwargs)


SELECT_ERRORS = [
    (np.zeros((2, 3)), np.zeros(3), None, "2 columns"),
    (np.zeros(2), np.zeros(3), None, "2-D"),
    (np.zeros((2, 2)), np.zeros(4), None, "base must have 3 entries"),
    (np.zeros((2, 2)), np.zeros(3), np.zeros(3), "ref must have 2 entries"),
    (np.zeros((2, 2)), "abc", None, "base"),
    (np.zeros((2, 2), complex), np.zeros(3), None, "2-D array of joint angles"),
    ([[0.0, 1.0], [2.0]], np.zeros(3), None, "2-D array of joint angles"),
]


@pytest.mark.parametrize(("Q", "base", "ref", "problem"), SELECT_ERRORS)
def test_wrong_branches_are_refused(kernels, Q, base, ref, problem):
    with pytest.raises(ValueError, match=problem):
        kernels.BranchSelector(3, [0, 1]).select(Q, base, ref)


@requires_compiled
@pytest.mark.parametrize("case", range(len(SELECTOR_ERRORS) + len(SELECT_ERRORS)))
def test_both_refuse_with_the_same_error(case):
    def error(module):
        try:
            if case < len(SELECTOR_ERRORS):
                args, kwargs, _ = SELECTOR_ERRORS[case]
                module.BranchSelector(*args, **kwargs)
            else:
                Q, base, ref, _ = SELECT_ERRORS[case - len(SELECTOR_ERRORS)]
                module.BranchSelector(3, [0, 1]).select(Q, base, ref)
        except Exception as exc:
            return type(exc), str(exc)
        return None

    assert error(TWINS) == error(COMPILED) is not None


# -- the selector, compiled against the twin ----------------------------------------------------
def same_selection(a, b) -> bool:
    """Two select() answers, bit for bit."""
    return (
        a[1:] == b[1:]
        and len(a[0]) == len(b[0])
        and all(x.tobytes() == y.tobytes() for x, y in zip(a[0], b[0], strict=True))
    )


def random_case(rng: np.random.Generator):
    """Selector arguments and one select() call, drawn from ``rng``."""
    nq = int(rng.integers(1, 9))
    k = int(rng.integers(0, nq + 1))
    idx_q = rng.choice(nq, size=k, replace=bool(rng.integers(0, 4) == 0))  # repeats sometimes
    window_low = rng.uniform(-4.0, 2.0, k) if rng.integers(0, 2) else None
    limited = np.flatnonzero(rng.random(k) < 0.5)
    lower = rng.uniform(-3.0, 0.5, len(limited))
    upper = lower + rng.uniform(0.0, 4.0, len(limited))
    tol = {
        "tol_limit": float(rng.choice([0.0, 1e-9, 0.1])),
        "tol_dedup": float(rng.choice([0.0, 1e-6, 0.3])),
    }
    n = int(rng.integers(0, 12))
    Q = rng.uniform(-10.0, 10.0, (n, k)) * rng.choice([1.0, 1e-3, 1e3])
    if n > 1 and rng.integers(0, 2):
        Q[-1] = Q[0] + rng.uniform(-1e-6, 1e-6, k)  # a repeated branch
    if n and k and rng.integers(0, 3) == 0:
        Q[rng.integers(0, n), rng.integers(0, k)] = rng.choice([np.nan, np.inf, -np.inf])
    if n and limited.size and rng.integers(0, 2):  # a value just past a limit
        Q[rng.integers(0, n), limited[0]] = upper[0] + rng.uniform(0.0, 2e-9)
    base = rng.normal(size=nq)
    ref = rng.uniform(-3.0, 3.0, k) if rng.integers(0, 2) else None
    selector_args = (nq, idx_q, window_low, limited, lower, upper)
    return selector_args, tol, (Q, base) if ref is None else (Q, base, ref)


@requires_compiled
def test_the_twin_selects_what_the_compiled_selector_selects_on_seeded_random_inputs():
    rng = np.random.default_rng(20261216)
    kept = 0
    for _ in range(3000):
        selector_args, tol, call = random_case(rng)
        compiled = COMPILED.BranchSelector(*selector_args, **tol).select(*call)
        twin = TWINS.BranchSelector(*selector_args, **tol).select(*call)
        assert same_selection(compiled, twin), (selector_args, tol, call)
        kept += len(compiled[0])
    assert kept > 3000  # most cases keep solutions


angles = st.floats(-12.0, 12.0, allow_nan=False)


@requires_compiled
@settings(max_examples=300, deadline=None)
@given(
    Q=st.integers(0, 9).flatmap(lambda n: arrays(float, (n, 3), elements=angles)),
    wrap=st.booleans(),
    use_ref=st.booleans(),
    data=st.data(),
)
def test_the_twin_selects_what_the_compiled_selector_selects(Q, wrap, use_ref, data):
    # A 5-joint robot whose chain is joints 4, 0, 2; joint 0 limited to [-1, 2], joint 2 to [0, 3].
    args = (
        5,
        np.array([4, 0, 2]),
        np.array([-math.pi, -1.0, 0.0]) if wrap else None,
        np.array([1, 2]),
        np.array([-1.0, 0.0]),
        np.array([2.0, 3.0]),
    )
    base = np.array([0.5, -0.25, 0.125, 7.0, 9.0])
    ref = data.draw(arrays(float, 3, elements=angles)) if use_ref else None
    if len(Q) > 1 and data.draw(st.booleans()):
        Q[-1] = Q[0] + 1e-8  # a repeated branch
    tol = {"tol_limit": 1e-9, "tol_dedup": 1e-6}
    compiled = COMPILED.BranchSelector(*args, **tol).select(Q, base, ref)
    twin = TWINS.BranchSelector(*args, **tol).select(Q, base, ref)
    assert same_selection(compiled, twin)


# -- pose_error ---------------------------------------------------------------------------------
@settings(max_examples=200, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.sampled_from([1e-12, 1e-7, 1e-3, 0.5, 2.0, math.pi - 1e-6, math.pi]),
    st.sampled_from([TWINS] if COMPILED is None else [TWINS, COMPILED]),
)
def test_pose_error_is_the_distance_and_the_rotation_angle(seed, angle, kernels):
    rng = np.random.default_rng(seed)  # all randomness from the drawn seed (replayable)
    A = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    offset = rng.normal(size=3)
    B = pin.SE3(A.rotation @ pin.exp3(angle * axis), A.translation + offset)
    position_error, orientation_error = kernels.pose_error(A.homogeneous, B.homogeneous)
    assert position_error == pytest.approx(np.linalg.norm(offset), rel=1e-12)
    assert orientation_error == pytest.approx(angle, rel=1e-7, abs=1e-15)


def test_pose_error_reads_any_layout_and_propagates_nan(kernels):
    A = pin.SE3(pin.exp3(np.array([0.3, -1.2, 0.7])), np.array([0.1, 0.2, -0.3])).homogeneous
    assert kernels.pose_error(np.asfortranarray(A), A[::1]) == (0.0, 0.0)
    assert kernels.pose_error(A.tolist(), A.astype(">f8")) == (0.0, 0.0)
    B = A.copy()
    B[1, 1] = np.nan
    assert math.isnan(kernels.pose_error(A, B)[1])
    with pytest.raises(ValueError, match="the first pose must be a 4×4"):
        kernels.pose_error(A[:3], A)
    with pytest.raises(ValueError, match="the second pose must be a 4×4"):
        kernels.pose_error(A, "pose")


def bits(values: tuple[float, float]) -> tuple[str, str]:
    return tuple(float(v).hex() for v in values)


@requires_compiled
def test_the_twin_measures_what_the_compiled_pose_error_measures_on_seeded_random_inputs():
    rng = np.random.default_rng(7)
    for i in range(5000):
        A = pin.SE3.Random().homogeneous if i % 2 else rng.normal(size=(4, 4))
        B = A.copy()
        kind = i % 5
        if kind == 0:
            B = pin.SE3.Random().homogeneous
        elif kind == 1:  # a small turn and shift
            B[:3, :3] = A[:3, :3] @ pin.exp3(rng.normal(size=3) * 10.0 ** rng.uniform(-12, 0))
            B[:3, 3] += rng.normal(size=3) * 10.0 ** rng.uniform(-12, 2)
        elif kind == 2:  # non-finite entries
            B[rng.integers(0, 3), rng.integers(0, 4)] = rng.choice([np.nan, np.inf, -np.inf])
        elif kind == 3:  # huge and tiny numbers
            B = B * 10.0 ** rng.uniform(-300, 300)
        a, b = COMPILED.pose_error(A, B), TWINS.pose_error(A, B)
        assert bits(a) == bits(b), (A, B, a, b)


# -- finite_vector ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("x", "finite"),
    [
        (np.zeros(6), True),
        (np.array([]), True),
        (np.array([1.0, -1e308, 1e308]), True),
        (np.array([0.0, np.nan]), False),
        (np.array([np.inf, 0.0]), False),
        (np.array([-np.inf]), False),
        (np.zeros(6, dtype=np.float32), False),  # not float64: the caller validates it
        (np.zeros(6).astype(">f8"), False),  # byte-swapped: likewise
        (np.zeros(12)[::2], False),  # not contiguous: likewise
        (np.zeros((2, 3)), False),  # not 1-D: likewise
        ([0.0, 1.0], False),  # not an array: likewise
    ],
)
def test_finite_vector(kernels, x, finite):
    assert kernels.finite_vector(x) is finite


@requires_compiled
def test_the_twin_checks_what_the_compiled_finite_vector_checks_on_seeded_random_inputs():
    rng = np.random.default_rng(3)
    for i in range(3000):
        x = rng.normal(size=int(rng.integers(0, 20))) * 10.0 ** rng.uniform(-300, 300)
        if x.size and i % 3 == 0:
            x[rng.integers(0, x.size)] = rng.choice([np.nan, np.inf, -np.inf])
        with np.errstate(over="ignore"):  # float32 overflows to inf: one more case
            x = [x, x.astype(np.float32), x[::2], x.astype(">f8"), x.tolist()][i % 5]
        assert COMPILED.finite_vector(x) is TWINS.finite_vector(x)


# -- how kinframe chooses -----------------------------------------------------------------------
def test_only_the_accelerator_module_imports_the_compiled_one():
    for path in sorted((ROOT / "kinframe").rglob("*.py")):
        if path.name == "_accel.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                module = node.module or ""
                names = [module] + [f"{module}.{alias.name}" for alias in node.names]
            assert not any(n.startswith("kinframe._native") for n in names), path


def test_the_kernels_in_use_are_the_compiled_ones_or_the_twins():
    chosen = _accel.native if _accel.NATIVE else TWINS
    for name in _accel.KERNELS:
        assert getattr(_accel, name) is getattr(chosen, name)
    forced = os.environ.get("KINFRAME_PURE_PYTHON", "").strip() not in ("", "0")
    assert _accel.NATIVE is (COMPILED is not None and not forced)


def test_a_stale_build_is_not_used(monkeypatch):
    stale = types.ModuleType("kinframe._native")
    stale.__file__ = "/somewhere/_native.so"
    stale.API_VERSION = _accel.API_VERSION - 1
    monkeypatch.setitem(sys.modules, "kinframe._native", stale)
    with pytest.warns(RuntimeWarning, match="another kinframe version"):
        assert _accel.compiled() is None


def run_python(code: str, cwd: Path, **env: str) -> subprocess.CompletedProcess:
    """``code`` in a fresh interpreter, started in ``cwd`` (not the checkout: the kinframe it
    imports is the installed one)."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, **env},
        cwd=cwd,
    )


# The UR5 closed form of seeded random targets, every solution's bits, as JSON.
UR5_SOLUTIONS = """
    import json
    import numpy as np
    import kinframe
    from kinframe import _accel
    ur5 = kinframe.load_robot("ur5")
    rng = np.random.default_rng(11)
    out = {"native": _accel.NATIVE, "kernels": _accel.BranchSelector.__module__, "results": []}
    for _ in range(200):
        q = ur5.random_configuration(rng)
        r = kinframe.solve_ik(ur5, ur5.fk(q).copy(), q0=q if rng.integers(0, 2) else None)
        out["results"].append([r.method, [[float(v).hex() for v in s] for s in r.solutions],
                               float(r.position_error).hex(), float(r.orientation_error).hex()])
    print(json.dumps(out))
"""


@pytest.mark.skipif(not backend_available(), reason="eaik (kinframe[fast-ik]) not installed")
def test_kinframe_pure_python_forces_the_twins_and_solves_the_same(tmp_path):
    pure = run_python(UR5_SOLUTIONS, tmp_path, KINFRAME_PURE_PYTHON="1")
    assert pure.returncode == 0, pure.stderr[-3000:]
    pure_out = json.loads(pure.stdout)
    assert pure_out["native"] is False and pure_out["kernels"] == "kinframe._accel"
    default = run_python(UR5_SOLUTIONS, tmp_path, KINFRAME_PURE_PYTHON="")
    assert default.returncode == 0, default.stderr[-3000:]
    default_out = json.loads(default.stdout)
    assert default_out["native"] is (COMPILED is not None)
    assert {r[0] for r in pure_out["results"]} == {"subproblem"}
    assert pure_out["results"] == default_out["results"]  # bit for bit


def test_kinframe_imports_and_solves_without_the_compiled_module(tmp_path):
    code = """
        import sys
        sys.modules["kinframe._native"] = None  # as if it were never built
        import numpy as np
        import kinframe
        from kinframe import _accel
        assert _accel.NATIVE is False and _accel.native is None
        robot = kinframe.load_robot("planar_2r")
        q = kinframe.solve_ik(robot, robot.fk(np.array([0.3, 0.4]))[:3, 3]).q
        print(_accel.NATIVE, robot.within_limits(q))
    """
    done = run_python(code, tmp_path, KINFRAME_PURE_PYTHON="")
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.split() == ["False", "True"]


def test_kinframe_version_says_which_path_runs_the_kernels(tmp_path):
    pure = subprocess.run(
        [sys.executable, "-m", "kinframe", "--version"],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "KINFRAME_PURE_PYTHON": "1"},
        cwd=tmp_path,
    )
    assert pure.returncode == 0, pure.stderr
    assert pure.stdout.strip().endswith("(NumPy path: KINFRAME_PURE_PYTHON is set)")
    plain = subprocess.run(
        [sys.executable, "-m", "kinframe", "--version"],
        capture_output=True,
        text=True,
        timeout=120,
        env={k: v for k, v in os.environ.items() if k != "KINFRAME_PURE_PYTHON"},
        cwd=tmp_path,
    )
    expected = "compiled accelerator in use" if _accel.compiled() else "is not built"
    assert expected in plain.stdout, plain.stdout
