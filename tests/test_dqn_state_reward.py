"""State, reward and terminal tests of turtlebot3_dqn against cases worked out by hand from the reference formulas."""
import math

import numpy as np
import pytest

from turtlebot3_dqn import state_reward as sr
from turtlebot3_dqn.env_core import Env
from turtlebot3_dqn.stages import STAGES, action_to_twist, get_stage


# ---------------------------------------------------------------- heading, distance
@pytest.mark.parametrize("pose,goal,expected", [
    ((0.0, 0.0, 0.0), (0.6, 0.0), 0.0),
    ((0.0, 0.0, 0.0), (0.0, 1.0), 1.57),            # goal to the left: +pi/2
    ((0.0, 0.0, 0.0), (0.0, -1.0), -1.57),
    ((0.0, 0.0, math.pi / 2), (1.0, 0.0), -1.57),    # facing +y, goal along +x is to the right
    ((0.0, 0.0, 3.0), (math.cos(-3.0), math.sin(-3.0)), 0.28),    # -3 - 3 = -6 -> -6 + 2pi = 0.2832
    ((0.0, 0.0, -3.0), (math.cos(3.0), math.sin(3.0)), -0.28),    # 6 - 2pi = -0.2832
    ((1.0, 1.0, 0.0), (0.0, 1.0), 3.14),            # straight behind: pi, rounded
])
def test_heading_wraps_once_and_rounds(pose, goal, expected):
    assert sr.heading_to_goal(*pose, *goal) == pytest.approx(expected, abs=1e-12)


def test_heading_is_rounded_to_two_decimals():
    h = sr.heading_to_goal(0.0, 0.0, 0.0, 1.0, 0.123)  # atan2(0.123, 1) = 0.12239
    assert h == 0.12


@pytest.mark.parametrize("pos,goal,expected,is_goal", [
    ((0.0, 0.0), (0.6, 0.0), 0.6, False),
    ((0.0, 0.0), (0.3, 0.4), 0.5, False),
    ((0.0, 0.0), (0.1949, 0.0), 0.19, True),
    ((0.0, 0.0), (0.196, 0.0), 0.2, False),   # true distance 0.196 rounds to 0.20: not < 0.2 (quirk 4)
])
def test_goal_distance_rounding_and_goal_test(pos, goal, expected, is_goal):
    d = sr.goal_distance(*pos, *goal)
    assert d == expected
    assert sr.is_goal(d) is is_goal


def test_yaw_from_quaternion():
    for yaw in (-3.0, -1.0, 0.0, 0.5, 2.9):
        q = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
        assert sr.yaw_from_quaternion(*q) == pytest.approx(yaw, abs=1e-12)


# ---------------------------------------------------------------- reward pieces
def test_yaw_reward_triangle_wave_hand_values():
    assert [sr.yaw_reward(0.0, i) for i in range(5)] == pytest.approx([0.5, 0.75, 1.0, 0.75, 0.5])
    assert sr.yaw_reward(math.pi / 4, 0) == pytest.approx(1.0)      # action 0's target angle is +pi/4
    assert sr.yaw_reward(-math.pi / 4, 4) == pytest.approx(1.0)
    assert sr.yaw_reward(math.pi / 2, 2) == pytest.approx(0.0)      # 90 degrees off: 0
    assert sr.yaw_reward(math.pi, 2) == pytest.approx(-1.0)         # facing away: -1
    assert sr.yaw_reward(-3.0, 0) == pytest.approx(1 - 2 * (2 * math.pi - 3.0 - math.pi / 4) / math.pi)  # wraps


def test_yaw_reward_equals_reference_expression():
    for h in np.round(np.linspace(-3.14, 3.14, 629), 2):
        for i in range(5):
            assert sr.yaw_reward(float(h), i) == pytest.approx(sr.reference_yaw_reward(float(h), i), abs=1e-12)


def test_distance_rate():
    assert sr.distance_rate(1.0, 1.0) == 2.0
    assert sr.distance_rate(0.0, 1.3) == 1.0
    assert sr.distance_rate(0.5, 1.0) == pytest.approx(math.sqrt(2))
    assert sr.distance_rate(2.0, 1.0) == 4.0     # grows without bound when moving away (quirk 3)


def _state(stage, beams=1.0, heading=0.0, distance=1.0):
    scan = np.full(24, beams)
    return sr.build_state(scan, heading, distance, get_stage(stage))


@pytest.mark.parametrize("stage", [1, 2, 3])
def test_shaped_reward_heading_zero(stage):
    state = _state(stage, distance=1.0)
    rewards = [sr.shaped_reward(state, a, 1.0, get_stage(stage)) for a in range(5)]
    assert rewards == pytest.approx([5.0, 7.5, 10.0, 7.5, 5.0])   # [2.5, 3.75, 5, 3.75, 2.5] * 2^(1/1)


def test_shaped_reward_rounds_yaw_term_before_rate():
    # heading 0.1: yaw_2 = 1 - 0.2/pi = 0.936338 -> 5 * yaw = 4.68169 -> 4.68; rate 2^(0.5/1) = 1.41421
    state = _state(1, heading=0.1, distance=0.5)
    assert sr.shaped_reward(state, 2, 1.0, get_stage(1)) == pytest.approx(4.68 * math.sqrt(2), abs=1e-12)


def test_stage4_proximity_penalty():
    st4 = get_stage(4)
    near = _state(4, beams=0.45)   # obstacle_min_range 0.45 < 0.5
    far = _state(4, beams=0.5)
    assert sr.shaped_reward(far, 2, 1.0, st4) == pytest.approx(10.0)
    assert sr.shaped_reward(near, 2, 1.0, st4) == pytest.approx(10.0 - 5.0)
    assert sr.shaped_reward(near, 2, 1.0, get_stage(2)) == pytest.approx(10.0)  # stage 2 has none


# ---------------------------------------------------------------- scan, state, collision
def test_state_layout_stage1_and_obstacle_features():
    scan = np.linspace(0.5, 2.8, 24)
    scan[7] = 0.333
    s1 = sr.build_state(scan, 0.25, 1.5, get_stage(1))
    assert s1.shape == (26,) and s1.dtype == np.float64
    assert list(s1[-2:]) == [0.25, 1.5]
    s2 = sr.build_state(scan, 0.25, 1.5, get_stage(2))
    assert s2.shape == (28,)
    assert list(s2[-4:]) == [0.25, 1.5, 0.33, 7.0]   # min rounded to 2 dp, obstacle_angle = index of the min


def test_scan_preprocessing():
    raw = np.array([np.inf, 1.0, np.nan, -np.inf] + [2.0] * 20, dtype=np.float32)
    fixed = sr.preprocess_scan(raw, range_min=0.12)
    assert fixed[0] == 3.5 and fixed[1] == 1.0 and fixed[2] == 0.12 and fixed[3] == 0.12
    ref = sr.preprocess_scan(raw, reference=True)
    assert ref[0] == 3.5 and ref[2] == 0.0 and ref[3] == -np.inf


@pytest.mark.parametrize("bad", [-np.inf, np.nan])
def test_minus_inf_and_nan_never_hide_a_collision(bad):
    raw = np.full(24, 1.0, dtype=np.float32)
    raw[5] = bad
    assert sr.is_collision(sr.preprocess_scan(raw))                     # the fix: counts as a collision reading
    assert not sr.is_collision(sr.preprocess_scan(raw, reference=True))  # the reference missed it


def test_minus_inf_does_not_hide_a_real_collision_elsewhere():
    raw = np.full(24, 1.0, dtype=np.float32)
    raw[3], raw[10] = -np.inf, 0.125
    assert sr.is_collision(sr.preprocess_scan(raw))
    assert not sr.is_collision(sr.preprocess_scan(raw, reference=True))  # min = -inf disabled the test


@pytest.mark.parametrize("value,collision", [(0.12, True), (0.1299, True), (0.13, False), (3.5, False)])
def test_collision_threshold(value, collision):
    scan = np.full(24, 2.0)
    scan[0] = value
    assert sr.is_collision(scan) is collision


# ---------------------------------------------------------------- stage table
def test_stage_table():
    assert [STAGES[n].state_size for n in (1, 2, 3, 4)] == [26, 28, 28, 28]
    assert [(STAGES[n].collision_reward, STAGES[n].goal_reward) for n in (1, 2, 3, 4)] == [
        (-200, 200), (-150, 200), (-150, 200), (-500, 1000)]
    assert [STAGES[n].respawn for n in (1, 2, 3, 4)] == ["grid", "grid", "grid", "list"]
    assert STAGES[4].spawn_pose == (-0.7, 0.0, 0.0) and STAGES[1].spawn_pose == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("stage,t,timeout", [(1, 499, False), (1, 500, True), (2, 500, False), (2, 501, True),
                                             (3, 500, True), (4, 500, True)])
def test_timeout_rule(stage, t, timeout):
    assert get_stage(stage).is_timeout(t) is timeout


def test_actions():
    assert [action_to_twist(a) for a in range(5)] == [(0.15, 1.5), (0.15, 0.75), (0.15, 0.0), (0.15, -0.75),
                                                      (0.15, -1.5)]
    with pytest.raises(ValueError):
        action_to_twist(5)


# ---------------------------------------------------------------- Env logic over a scripted backend
class ScriptedBackend:
    """Plays back observations; records the calls. Pure logic test of env_core (the simulator has its own tests)."""

    def __init__(self, observations):
        self.observations = list(observations)
        self.calls = []

    def reset_simulation(self):
        self.calls.append(("reset",))

    def send_cmd(self, v, w):
        self.calls.append(("cmd", v, w))

    def wait_observation(self):
        return self.observations.pop(0)

    def spawn_goal(self, x, y):
        self.calls.append(("spawn", x, y))

    def delete_goal(self):
        self.calls.append(("delete",))


def _obs(x=0.0, y=0.0, yaw=0.0, beams=1.0, t=0.0):
    return np.full(24, beams, dtype=np.float32), (x, y, yaw), t


@pytest.mark.parametrize("stage", [1, 2, 3, 4])
def test_env_collision_reward_per_stage(stage):
    st = get_stage(stage)
    sx, sy, _ = st.spawn_pose
    backend = ScriptedBackend([_obs(sx, sy), _obs(sx + 0.03, sy, beams=0.125, t=0.2), _obs(sx + 0.03, sy, t=0.4)])
    env = Env(stage, backend, seed=0)
    env.reset()
    state, reward, done = env.step(2)
    assert done and reward == st.collision_reward and env.last_event == "collision"
    assert backend.calls[-1] == ("cmd", 0.0, 0.0)   # zero twist on collision
    assert state.shape == (st.state_size,)


@pytest.mark.parametrize("stage", [1, 2, 3, 4])
def test_env_goal_reward_respawn_and_continue(stage):
    st = get_stage(stage)
    sx, sy, _ = st.spawn_pose
    # first goal is (0.6, 0.0); reach it on the first step, stop there
    backend = ScriptedBackend([_obs(sx, sy), _obs(0.55, 0.0, t=0.2), _obs(0.56, 0.0, t=0.4)])
    env = Env(stage, backend, seed=3)
    env.reset()
    assert env.getGoal() == (0.6, 0.0)
    state, reward, done = env.step(2)
    assert not done and reward == st.goal_reward and env.last_event == "goal"
    assert env.getGoal() != (0.6, 0.0)                       # respawned
    assert [c[0] for c in backend.calls[-4:]] == ["cmd", "cmd", "delete", "spawn"]
    assert backend.calls[-3] == ("cmd", 0.0, 0.0)
    gx, gy = env.getGoal()
    assert env.goal_distance == sr.goal_distance(0.56, 0.0, gx, gy)   # d0 from the stopped pose
    # the returned state still refers to the old goal (quirk 7)
    heading, distance = sr.state_heading_distance(state, st)
    assert distance == 0.05


def test_env_goal_overrides_collision_and_ends_episode():
    backend = ScriptedBackend([_obs(), _obs(0.5, 0.0, beams=0.125, t=0.2), _obs(0.5, 0.0, t=0.4)])
    env = Env(1, backend)
    env.reset()
    _, reward, done = env.step(2)
    assert done and reward == 200.0


def test_env_reset_spawns_first_goal_once_and_keeps_it():
    backend = ScriptedBackend([_obs(), _obs()])
    env = Env(1, backend)
    s = env.reset()
    assert ("spawn", 0.6, 0.0) in backend.calls
    assert env.goal_distance == 0.6 and s[-1] == 0.6 and s[-2] == 0.0
    n_spawns = sum(c[0] == "spawn" for c in backend.calls)
    env.reset()
    assert sum(c[0] == "spawn" for c in backend.calls) == n_spawns


def test_env_shaped_reward_uses_d0_from_reset():
    backend = ScriptedBackend([_obs(), _obs(0.1, 0.0, t=0.2)])
    env = Env(1, backend)
    env.reset()                       # d0 = 0.6
    _, reward, done = env.step(2)     # heading 0, d = 0.5
    assert not done
    assert reward == pytest.approx(5.0 * 2 ** (0.5 / 0.6))


def test_env_nan_scan_does_not_crash_and_collides():
    scan = np.full(24, 1.0, dtype=np.float32)
    scan[4] = np.nan
    backend = ScriptedBackend([_obs(), (scan, (0.05, 0.0, 0.0), 0.2), _obs(t=0.4)])
    env = Env(1, backend)
    env.reset()
    state, reward, done = env.step(2)
    assert done and reward == -200.0 and np.all(np.isfinite(state))
