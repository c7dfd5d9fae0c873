"""Shared fixtures: every robot is loaded once per test session."""

from __future__ import annotations

import importlib.util
import os
import struct
import sys
from functools import cache
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

from kinframe import Robot, load_robot
from kinframe.metrics import manipulability

settings.register_profile(
    "kinframe",
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
    derandomize=True,
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "kinframe"))


@cache
def cached_robot(name: str, locked: tuple[str, ...] = (), floating_base: bool = False) -> Robot:
    """One Robot per (name, locked joints, floating base) for the whole session."""
    return load_robot(name, locked_joints=locked, floating_base=floating_base)


@pytest.fixture(scope="session")
def robot_named():
    """``robot_named(name, locked=(), floating_base=False)``: the session's robot (for tests
    parametrised by robot name)."""
    return cached_robot


BUNDLED_NAMES = [
    "planar_2r",
    "planar_3r",
    "one_dof",
    "two_dof",
    "utah_mit_finger",
    "finger_on_arm",
    "roger",
    "rhino_xr",
    "compound_frames",
]


@pytest.fixture
def rng() -> np.random.Generator:
    """The same seeded stream for every test: a test's draws never depend on which tests ran
    before it (the suite runs in random order)."""
    return np.random.default_rng(20261213)


@pytest.fixture(scope="session")
def planar_2r() -> Robot:
    return cached_robot("planar_2r")


@pytest.fixture(scope="session")
def planar_3r() -> Robot:
    return cached_robot("planar_3r")


@pytest.fixture(scope="session")
def rhino() -> Robot:
    return cached_robot("rhino_xr")


@pytest.fixture(scope="session")
def ur5() -> Robot:
    return cached_robot("ur5")


@pytest.fixture(scope="session")
def panda() -> Robot:
    """Panda with its two finger joints locked (7 arm joints)."""
    return cached_robot("panda", ("panda_finger_joint1", "panda_finger_joint2"))


@pytest.fixture(scope="session", params=BUNDLED_NAMES)
def bundled_robot(request) -> Robot:
    return cached_robot(request.param)


@pytest.fixture(scope="session")
def finger_optimum() -> tuple[float, float]:
    """(p*, r*): the Utah/MIT finger's largest manipulability and the fingertip radius [m] where
    it is, found through Pinocchio (p does not depend on θ1): a grid over (θ2, θ3), then grids
    zoomed 20× around the best point."""
    finger = cached_robot("utah_mit_finger")

    def p_of(a, b):
        return manipulability(finger.task_jacobian(np.array([0.0, a, b]), None, "planar"))

    centre, half = np.zeros(2), np.pi
    for _ in range(5):
        grid = np.linspace(-half, half, 41)
        best = max(
            ((a, b) for a in centre[0] + grid for b in centre[1] + grid), key=lambda ab: p_of(*ab)
        )
        centre, half = np.array(best), half / 20
    q = np.array([0.0, *centre])
    return p_of(*centre), float(np.linalg.norm(finger.fk(q)[:2, 3]))


def _helper_module(stem: str) -> ModuleType:
    """tests/_STEM.py, loaded once (the suite imports test files by path, not as a package)."""
    name = f"kinframe_test{stem}"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, Path(__file__).with_name(f"{stem}.py"))
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module  # dataclasses look their module up there
        spec.loader.exec_module(module)
    return sys.modules[name]


def pytest_generate_tests(metafunc):
    """A test that takes ``corpus_case`` runs once per robot of the corpus (tests/_corpus.py)."""
    if "corpus_case" in metafunc.fixturenames:
        corpus = _helper_module("_corpus")
        metafunc.parametrize("corpus_case", corpus.CORPUS, ids=corpus.IDS)


@pytest.fixture(scope="session")
def corpus() -> ModuleType:
    """The corpus module: ``CORPUS`` (every robot the corpus tests run on) and ``Case``."""
    return _helper_module("_corpus")


@pytest.fixture(scope="session")
def jacobian_check() -> ModuleType:
    """tests/_jacobian.py: Jacobians against finite differences of their error
    (``check_jacobian_finite_diff``, ``check_task_jacobian``, ``check_frame_jacobian``)."""
    return _helper_module("_jacobian")


def _write_cube_stl(path: Path, half: float) -> Path:
    """A binary STL of the cube [-half, half]³ [m] (12 triangles)."""
    v = np.array([[x, y, z] for x in (-half, half) for y in (-half, half) for z in (-half, half)])
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1)]
    faces += [(2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:
        f.write(b"\0" * 80 + struct.pack("<I", len(faces)))
        for a, b, c in faces:
            normal = np.cross(v[b] - v[a], v[c] - v[a])
            f.write(struct.pack("<12fH", *normal / np.linalg.norm(normal), *v[a], *v[b], *v[c], 0))
    return path


@pytest.fixture(scope="session")
def write_cube_stl():
    """``write_cube_stl(path, half)``: a mesh file for URDFs written by tests."""
    return _write_cube_stl
