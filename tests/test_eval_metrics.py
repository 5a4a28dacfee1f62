"""tb3_eval_gui.metrics on hand-made trajectories with known answers."""
import math

import numpy as np
import pytest

from tb3_eval_gui import metrics as M
from tb3_eval_gui.run_reader import Episode, Steps

PI = math.pi


def line(n=11, dx=1.0, dy=0.0):
    s = np.linspace(0, 1, n)
    return np.c_[s * dx, s * dy]


def test_straight_line():
    p = line()
    assert M.path_length(p) == pytest.approx(1.0)
    assert M.path_curvature(p) == pytest.approx(0.0, abs=1e-12)
    assert M.curvature_eq13_literal(p) == pytest.approx(0.0)
    t = np.arange(len(p)) * 0.2
    assert M.mean_speed(p, t) == pytest.approx(1.0 / 2.0)
    assert M.yaw_rate(p, t) == pytest.approx(0.0, abs=1e-12)
    assert M.yaw_accel(p, t) == pytest.approx(0.0, abs=1e-12)


def test_literal_eq13_measures_heading_not_turning():
    p = line(dx=0.0, dy=-2.0)  # straight south
    assert M.path_curvature(p) == pytest.approx(0.0, abs=1e-12)
    assert M.curvature_eq13_literal(p) == pytest.approx(PI / 2)


def test_right_angle():
    p = np.array([[0, 0], [1, 0], [1, 1]], float)
    assert M.path_length(p) == pytest.approx(2.0)
    assert M.path_curvature(p) == pytest.approx(PI / 2)
    assert M.curvature_eq13_literal(p) == pytest.approx(PI / 4)


def test_square():
    p = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], float)
    assert M.path_length(p) == pytest.approx(4.0)
    assert M.path_curvature(p) == pytest.approx(PI / 2)
    assert M.curvature_eq13_literal(p) == pytest.approx((0 + PI / 2 + PI + PI / 2) / 4)


def test_zigzag_and_its_smoothness_uses_dt():
    p = np.array([[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]], float)
    assert M.path_length(p) == pytest.approx(4 * math.sqrt(2))
    assert M.path_curvature(p) == pytest.approx(PI / 2)
    assert M.curvature_eq13_literal(p) == pytest.approx(PI / 4)
    t1 = np.arange(5.0)
    # rates -pi/2, +pi/2, -pi/2 rad/s one second apart -> |accel| = pi rad/s^2
    assert M.yaw_rate(p, t1) == pytest.approx(PI / 2)
    assert M.yaw_accel(p, t1) == pytest.approx(PI)
    t2 = 2 * t1  # twice the time: rates halve, accelerations quarter
    assert M.yaw_rate(p, t2) == pytest.approx(PI / 4)
    assert M.yaw_accel(p, t2) == pytest.approx(PI / 4)


def test_circle():
    n, r = 36, 0.5
    a = np.linspace(0, 2 * PI, n + 1)
    p = np.c_[r * np.cos(a), r * np.sin(a)]
    assert M.path_length(p) == pytest.approx(n * 2 * r * math.sin(PI / n))
    assert M.path_curvature(p) == pytest.approx(2 * PI / n)
    t = np.arange(n + 1) * 0.2
    assert M.yaw_rate(p, t) == pytest.approx(2 * PI / n / 0.2)
    assert M.yaw_accel(p, t) == pytest.approx(0.0, abs=1e-9)


def test_zero_length_steps_are_skipped():
    p = np.array([[0, 0], [0, 0], [1, 0], [1, 0], [1, 0], [1, 1], [1, 1]], float)
    assert M.path_length(p) == pytest.approx(2.0)
    assert M.path_curvature(p) == pytest.approx(PI / 2)
    # the literal variant averages over every segment, zero-length ones (atan2(0, 0) = 0) included
    assert M.curvature_eq13_literal(p) == pytest.approx((PI / 2) / 6)
    t = np.arange(len(p)) * 0.2
    w, _ = M.yaw_rates(p, t)
    # one turn of pi/2 between segment mid-times 0.3 and 0.9 s
    assert w == pytest.approx([PI / 2 / 0.6])


def test_heading_change_wraps():
    h1, h2 = math.radians(170), math.radians(-170)
    p = np.array([[0, 0], [math.cos(h1), math.sin(h1)]])
    p = np.vstack([p, p[-1] + [math.cos(h2), math.sin(h2)]])
    assert M.path_curvature(p) == pytest.approx(math.radians(20))


def test_degenerate_trajectories():
    assert M.path_length(np.zeros((0, 2))) == 0.0
    assert math.isnan(M.path_curvature(np.zeros((1, 2))))
    assert math.isnan(M.path_curvature(line(n=2)))  # one segment: no heading change to average
    assert math.isnan(M.path_curvature(np.zeros((5, 2))))  # standing still
    assert math.isnan(M.mean_speed(line(), None))
    assert math.isnan(M.yaw_accel(line(), None))
    with pytest.raises(ValueError):
        M.path_length(np.zeros((3, 3)))


def test_episode_metrics():
    ep = Episode(3, 1.0, 1.0, 2.0, True, "goal")
    p = np.array([[0, 0], [1, 0], [1, 0.9]], float)
    steps = Steps(p, np.zeros((3, 0, 2)), np.array([0.0, 1.0, 2.0]), ())
    m = M.episode_metrics(ep, steps)
    assert (m.episode, m.steps, m.outcome) == (3, 3, "goal")
    assert m.path_length == pytest.approx(1.9)
    assert m.path_curvature == pytest.approx(PI / 2)
    assert m.mean_speed == pytest.approx(0.95)
    assert m.final_goal_distance == pytest.approx(0.1)
    assert m.travel_time == 2.0
    missing = M.episode_metrics(ep, None)
    assert math.isnan(missing.path_length) and missing.travel_time == 2.0
    assert set(M.METRIC_BY_NAME) <= set(m.as_dict())
