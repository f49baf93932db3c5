"""learned.frames: the periodic (folded-yaw) part of the per-label frame fit."""
import numpy as np
import pytest

from learned.frames import fit_periodic

PERIOD = 0.5  # the stacking encoding's yaw / pi, folded by quarter turns


def _wrap(x):
    return np.remainder(x + PERIOD / 2, PERIOD) - PERIOD / 2


def test_a_goal_yaw_that_follows_the_object_across_the_fold_is_fitted_to_the_object():
    rng = np.random.default_rng(0)
    obj = rng.uniform(-0.25, 0.25, 400)             # folded object yaws, many next to the fold's edges
    tool = rng.uniform(-0.25, 0.25, 400)
    goal = _wrap(-obj + 0.01 + rng.normal(0, 0.003, 400))   # the tool turns against the object, 0.01 off
    wt, wo, bias, resid = fit_periodic(goal, tool, obj, PERIOD)
    assert (wt, wo) == (0.0, -1.0)
    assert bias == pytest.approx(0.01, abs=2e-3) and resid < 0.005
    # least squares on the raw numbers would be thrown by the wrapped goals
    X = np.stack([obj, np.ones_like(obj)], axis=1)
    w = np.linalg.lstsq(X, goal, rcond=None)[0]
    assert np.abs(_wrap(goal - X @ w)).mean() > 4 * resid


def test_a_goal_yaw_that_keeps_the_tool_yaw_is_fitted_to_the_tool_and_none_without_the_object():
    rng = np.random.default_rng(1)
    tool = rng.uniform(-0.25, 0.25, 300)
    goal = _wrap(tool + rng.normal(0, 0.002, 300))
    wt, wo, bias, resid = fit_periodic(goal, tool, None, PERIOD)
    assert (wt, wo) == (1.0, 0.0) and abs(bias) < 2e-3 and resid < 0.004
