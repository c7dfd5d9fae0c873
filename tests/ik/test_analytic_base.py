"""The analytic solver interface: solver selection, limit wrapping, deduplication, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinframe import FrameNotFoundError, UnreachableTargetError, load_robot
from kinframe.ik import REASONS, IKReason, IKResult, Target
from kinframe.ik.analytic import (
    AnalyticSolver,
    Branch,
    NoClosedFormError,
    PlanarSolver,
    RhinoXRSolver,
    RogerArmSolver,
    analytic_solver,
)
from kinframe.ik.analytic.base import ClosedForm, wrap_angle
from kinframe.ik.analytic.planar import planar_target
from kinframe.ik.analytic.rhino import rhino_target
from kinframe.ik.inputs import API_NAMES, IKInput
from kinframe.transforms import rotation_matrix

EXPECTED = {
    "planar_2r": PlanarSolver,
    "planar_3r": PlanarSolver,
    "one_dof": PlanarSolver,
    "two_dof": PlanarSolver,
    "utah_mit_finger": PlanarSolver,
    "finger_on_arm": None,
    "roger": RogerArmSolver,
    "rhino_xr": RhinoXRSolver,
    "compound_frames": None,
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_analytic_solver_picks_the_closed_form_of_each_chapter_robot(name):
    solver = analytic_solver(load_robot(name))
    expected = EXPECTED[name]
    if expected is None:
        assert solver is None
    else:
        assert type(solver) is expected
        assert isinstance(solver, AnalyticSolver)


def test_planar_structures_are_detected_from_the_model():
    found = {n: analytic_solver(load_robot(n)).structure for n in ("one_dof", "two_dof")}
    assert found == {"one_dof": "R", "two_dof": "RP"}
    assert analytic_solver(load_robot("utah_mit_finger")).structure == "RRR"


def test_roger_gets_a_solver_per_arm():
    roger = load_robot("roger")
    assert analytic_solver(roger, "right_hand").arm == "right"
    assert analytic_solver(roger, "left_eye") is None  # an eye is on its pan axis: no reach


def test_a_6r_arm_has_no_planar_closed_form(ur5):
    assert analytic_solver(ur5) is None
    with pytest.raises(NoClosedFormError, match="ur5") as info:
        PlanarSolver(ur5)
    assert info.value.frame == "tool0"
    assert "numeric" in str(info.value)


def test_analytic_solver_rejects_an_unknown_frame(planar_2r):
    with pytest.raises(FrameNotFoundError, match="tool"):
        analytic_solver(planar_2r, "tol")


@pytest.mark.parametrize(
    "theta, expected", [(0.0, 0.0), (3 * math.pi, math.pi), (-2.5 * math.pi, -0.5 * math.pi)]
)
def test_wrap_angle(theta, expected):
    assert abs(wrap_angle(theta)) <= math.pi
    assert math.cos(wrap_angle(theta)) == pytest.approx(math.cos(expected))
    assert math.sin(wrap_angle(theta)) == pytest.approx(math.sin(expected))


def test_angles_are_wrapped_into_asymmetric_limits():
    finger = load_robot("utah_mit_finger")  # finger_joint1 in [-0.35, 1.57]
    solver = PlanarSolver(finger)
    q = solver.wrap_into_limits(np.array([1.2 - 2 * math.pi, 0.5 + 4 * math.pi, -1e-12]))
    assert q == pytest.approx([1.2, 0.5, 0.0])
    assert q[2] == 0.0  # clipped exactly onto the limit


class _FixedBranches(PlanarSolver):
    """A planar solver returning given branches, to test the shared pipeline alone."""

    def __init__(self, robot, branches):
        super().__init__(robot)
        self._branches = branches

    def closed_form(self, target, q_ref):
        return ClosedForm(
            tuple(Branch(np.array(q, dtype=float), name) for q, name in self._branches)
        )


def test_branches_equal_modulo_two_pi_are_one_solution(planar_2r):
    q = (0.4, -1.0)
    solver = _FixedBranches(planar_2r, [(q, "a"), ((0.4 + 2 * math.pi, -1.0 + 1e-12), "b")])
    result = solver.solve(Target(planar_2r.position(np.array(q))))
    assert len(result.solutions) == 1 and result.details["branches"] == ["a"]


def test_out_of_limit_branches_are_rejected_with_the_violated_joint():
    finger = load_robot("utah_mit_finger")
    q = np.array([0.3, 2.0, 0.4])  # finger_joint2 limit is 1.75
    solver = _FixedBranches(finger, [(q, "only")])
    result = solver.solve(Target(finger.position(q)))
    assert result.reason is IKReason.OUTSIDE_LIMITS
    assert result.message.startswith("outside joint limits: nearest branch only")
    assert "finger_joint2=2 not in [0, 1.75]" in result.message
    assert result.details["violations"] == [["finger_joint2=2 not in [0, 1.75]"]]


def test_a_result_measures_its_errors_by_fk(planar_2r):
    q = np.array([0.4, -1.0])
    p = planar_2r.position(q) + np.array([1e-4, 0.0, 0.0])
    result = _FixedBranches(planar_2r, [(q, "off")]).solve(planar_target(p, 0.0))
    assert result.position_error == pytest.approx(1e-4)
    assert result.orientation_error == pytest.approx(abs(wrap_angle(-0.6)))


def test_an_empty_closed_form_is_out_of_reach(planar_2r):
    result = _FixedBranches(planar_2r, []).solve(Target([0.5, 0.5, 0.0]))
    assert result.reason is IKReason.OUT_OF_REACH and result.message == "out of reach"
    assert not result.success and result.best is None
    with pytest.raises(UnreachableTargetError, match="out of reach"):
        _ = result.q


@pytest.mark.parametrize(
    "name, target, reason",
    [
        ("planar_2r", Target([3.0, 0.0, 0.0]), IKReason.OUT_OF_REACH),
        ("planar_2r", Target([0.0, 0.0, 0.0]), IKReason.SINGULAR),
        ("planar_2r", planar_target([1.2, 0.5, 0.0], 2.0), IKReason.ORIENTATION_UNREACHABLE),
        ("planar_2r", Target([1.2, 0.5, 0.3]), IKReason.OUT_OF_REACH),
        ("planar_3r", Target([1.1, 0.9, 0.0]), IKReason.SINGULAR),
        ("planar_3r", planar_target([2.3, 0.0, 0.0], math.pi / 2), IKReason.OUT_OF_REACH),
        ("one_dof", Target([0.5, 0.0, 0.0]), IKReason.OUT_OF_REACH),
        ("two_dof", Target([0.1, 0.0, 0.0]), IKReason.OUT_OF_REACH),
        ("utah_mit_finger", planar_target([0.05, -0.06, 0.0], -1.0), IKReason.OUTSIDE_LIMITS),
        ("rhino_xr", rhino_target([2.0, 0.0, 0.3], 0.0, 0.0), IKReason.OUT_OF_REACH),
        ("rhino_xr", rhino_target([0.25, 0.1, 0.3], 0.3, 0.0), IKReason.OUTSIDE_LIMITS),
        ("rhino_xr", Target([0.3, 0.1, 0.2]), IKReason.SINGULAR),
        (
            "rhino_xr",
            Target([0.3, 0.1, 0.2], rotation=rotation_matrix("x", math.pi / 2)),
            IKReason.ORIENTATION_UNREACHABLE,
        ),
    ],
)
def test_every_failure_reason_is_one_of_the_shared_reasons(name, target, reason):
    result = analytic_solver(load_robot(name)).solve(target)
    assert not result.success and result.solutions == []
    assert result.reason is reason
    assert result.message.startswith(f"{reason.value}: ") and result.message.count("\n") == 0
    assert result.message.startswith(REASONS)
    assert result.position_error == math.inf


def test_a_result_reason_is_an_ikreason_never_text():
    with pytest.raises(TypeError, match="IKReason"):
        IKResult([], "out of reach")  # type: ignore[arg-type]
    result = IKResult([], IKReason.SINGULAR, "redundant", needs=IKInput.PITCH)
    assert (
        result.message == "singular: infinitely many: redundant; give rhino_target(position, pitch)"
    )
    assert result.describe({**API_NAMES, IKInput.PITCH: "--pitch"}).endswith("; give --pitch")
    assert IKResult([np.zeros(2)]).message == "" and IKResult([], IKReason.SINGULAR).message == (
        "singular: infinitely many"
    )


def test_no_closed_form_names_the_input_it_needs_in_each_front_ends_terms():
    error = NoClosedFormError("ur5", "tool0", "position only", needs=IKInput.ROTATION)
    assert str(error) == (
        "no closed-form IK for frame 'tool0' of ur5: position only; give a rotation; use a "
        "numeric method (dls, sr or pinv) instead"
    )
    assert error.needs is IKInput.ROTATION and error.problem == "position only"
    names = {IKInput.ROTATION: "--rpy", IKInput.NUMERIC_METHOD: "--method dls"}
    assert error.render(names).endswith("; give --rpy; use --method dls instead")
