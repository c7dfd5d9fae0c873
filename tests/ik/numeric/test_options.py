"""NumericOptions: every option checked once, when the options are built."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from kinframe.exceptions import KinframeError
from kinframe.ik.base import Target
from kinframe.ik.numeric import NumericIKError, NumericOptions, solve_numeric
from kinframe.ik.numeric.options import DEFAULT_OPTIONS, numeric_options

GOAL = Target(np.array([0.3, 0.2, 0.4]))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"method": "newton"}, "unknown IK method 'newton'; use one of dls, pinv, sr"),
        ({"max_iterations": 0}, "max_iterations must be a positive integer"),
        ({"max_iterations": 2.5}, "max_iterations must be a positive integer"),
        ({"restarts": -1}, "restarts must be an integer ≥ 0"),
        ({"tol_position": 0.0}, "tolerances must be positive"),
        ({"tol_orientation": -1.0}, "tolerances must be positive"),
        ({"method": "dls", "damping": 0.0}, "damping for method 'dls' must be finite and > 0"),
        ({"method": "sr", "damping": -1.0}, "damping for method 'sr' must be finite and ≥ 0"),
        ({"damping": float("inf")}, "damping"),
        ({"max_step": 0.0}, "max_step must be a positive step"),
        ({"time_budget": 0.0}, "time_budget must be a positive number of seconds or None"),
        ({"seed": -3}, "seed must be an integer ≥ 0"),
        ({"seed": "one"}, "seed must be an integer ≥ 0"),
        ({"nullspace_gain": -1.0}, "nullspace_gain must be ≥ 0"),
        ({"nullspace_tol": 0.0}, "nullspace_tol > 0"),
        ({"nullspace_gradient": 3.0}, "nullspace_gradient must be a function of q"),
        ({"n_solutions": 0}, "n_solutions must be a positive integer"),
        ({"distinct_tol": 0.0}, "distinct_tol must be a positive joint distance"),
        ({"locked_joints": [1, 2]}, "locked_joints must be joint names"),
    ],
)
def test_a_bad_option_is_refused_when_the_options_are_built(kwargs, message):
    with pytest.raises(NumericIKError, match=message) as caught:
        NumericOptions(**kwargs)
    assert isinstance(caught.value, KinframeError)
    assert "\n" not in str(caught.value)  # one line


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"method": "newton"}, "unknown IK method"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"restarts": -1}, "restarts"),
        ({"tol_position": 0.0}, "tolerances"),
        ({"method": "dls", "damping": 0.0}, "damping"),
        ({"method": "sr", "damping": -1.0}, "damping"),
        ({"time_budget": 0.0}, "time_budget"),
        ({"nullspace_gain": -1.0}, "nullspace_gain"),
        ({"n_solutions": 0}, "n_solutions"),
        ({"distinct_tol": 0.0}, "distinct_tol"),
    ],
)
def test_keyword_options_of_a_call_are_checked_the_same_way(ur5, kwargs, message):
    with pytest.raises(NumericIKError, match=message):
        solve_numeric(ur5, GOAL, **kwargs)


def test_an_unknown_option_name_is_refused_with_the_valid_names(ur5):
    with pytest.raises(NumericIKError, match=r"unknown numeric IK option 'restart'; options: "):
        solve_numeric(ur5, GOAL, restart=3)


def test_options_are_validated_once_not_on_every_call(ur5, monkeypatch):
    options = NumericOptions(restarts=3, seed=1)
    checks = []
    monkeypatch.setattr(NumericOptions, "_check_counts", lambda self: checks.append(self))
    for _ in range(3):
        assert solve_numeric(ur5, GOAL, options=options).success
    assert checks == []  # built and checked above, before the patch: never again
    solve_numeric(ur5, GOAL, options=options, restarts=4)  # an override builds new options
    assert len(checks) == 1


def test_keyword_overrides_apply_over_given_options():
    base = NumericOptions(method="sr", restarts=3)
    merged = numeric_options(base, {"restarts": 5})
    assert (merged.method, merged.restarts) == ("sr", 5)
    assert numeric_options(base, {}) is base
    assert numeric_options(None, {}) is DEFAULT_OPTIONS
    with pytest.raises(NumericIKError, match="restarts"):
        numeric_options(base, {"restarts": -2})


def test_the_defaults_are_deterministic_and_frozen():
    options = NumericOptions()
    assert options.seed == 0 and options.time_budget is None
    assert options.step_damping == 0.03
    assert NumericOptions(method="sr").step_damping == 1e-3
    assert NumericOptions(locked_joints="elbow_joint").locked_joints == ("elbow_joint",)
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.restarts = 3  # type: ignore[misc]
