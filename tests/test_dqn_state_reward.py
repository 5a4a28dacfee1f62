"""State, reward and terminal tests of turtlebot3_dqn against cases worked out by hand from the reference formulas."""
import math

import numpy as np
import pytest

from turtlebot3_dqn.tasks import state as sr
from turtlebot3_dqn.envs.engine import Env
from turtlebot3_dqn.tasks.rewards import SHAPED, StepInfo, step_reward
from turtlebot3_dqn.tasks.preset import load_task

TASKS = {n: load_task(f"stage_{n}") for n in (1, 2, 3, 4)}


def spawn_pose(stage):
    """The robot's spawn (x, y, yaw) after reset_simulation: the task's world file says it."""
    from tb3_sim_bullet.world import load_world
    r = load_world(TASKS[stage].world).robot
    return r.x, r.y, r.yaw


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
def yaw(heading, action, task=TASKS[1]):
    return sr.yaw_reward(heading, task.target_angle(action))


def test_target_angles_are_the_reference_ones():
    # reference: theta_a = (2 - a) * pi / 8, from w = (2 - a) * 0.75 rad/s over max |w| = 1.5
    for n, task in TASKS.items():
        assert [task.target_angle(a) for a in range(5)] == pytest.approx([(2 - a) * math.pi / 8 for a in range(5)])


def test_yaw_reward_triangle_wave_hand_values():
    assert [yaw(0.0, i) for i in range(5)] == pytest.approx([0.5, 0.75, 1.0, 0.75, 0.5])
    assert yaw(math.pi / 4, 0) == pytest.approx(1.0)      # action 0's target angle is +pi/4
    assert yaw(-math.pi / 4, 4) == pytest.approx(1.0)
    assert yaw(math.pi / 2, 2) == pytest.approx(0.0)      # 90 degrees off: 0
    assert yaw(math.pi, 2) == pytest.approx(-1.0)         # facing away: -1
    assert yaw(-3.0, 0) == pytest.approx(1 - 2 * (2 * math.pi - 3.0 - math.pi / 4) / math.pi)  # wraps
    assert sr.yaw_reward(0.3, 0.3) == pytest.approx(1.0)  # any target angle: +1 when heading on it


def test_yaw_reward_equals_reference_expression():
    for h in np.round(np.linspace(-3.14, 3.14, 629), 2):
        for i in range(5):
            assert yaw(float(h), i) == pytest.approx(sr.reference_yaw_reward(float(h), i), abs=1e-12)


def test_distance_rate():
    assert sr.distance_rate(1.0, 1.0) == 2.0
    assert sr.distance_rate(0.0, 1.3) == 1.0
    assert sr.distance_rate(0.5, 1.0) == pytest.approx(math.sqrt(2))
    assert sr.distance_rate(2.0, 1.0) == 4.0     # grows without bound when moving away (quirk 3)


def _info(stage, action=2, beams=1.0, heading=0.0, distance=1.0, d0=1.0):
    """The StepInfo of a step with every beam at `beams` (stage 2-4 states: obstacle_min_range = beams)."""
    scan = np.full(24, beams)
    feats = sr.features(scan, heading, distance)
    return StepInfo(action, feats["heading"], feats["distance"], d0, (0.6, 0.0), feats["obstacle_min_range"])


@pytest.mark.parametrize("stage", [1, 2, 3])
def test_shaped_reward_heading_zero(stage):
    task = TASKS[stage]
    assert task.reward.name == "reference"
    rewards = [step_reward(task, _info(stage, a, distance=1.0), False, False) for a in range(5)]
    assert rewards == pytest.approx([5.0, 7.5, 10.0, 7.5, 5.0])   # [2.5, 3.75, 5, 3.75, 2.5] * 2^(1/1)
    assert rewards == [SHAPED["reference"](task, _info(stage, a)) for a in range(5)]


def test_shaped_reward_rounds_yaw_term_before_rate():
    # heading 0.1: yaw_2 = 1 - 0.2/pi = 0.936338 -> 5 * yaw = 4.68169 -> 4.68; rate 2^(0.5/1) = 1.41421
    info = _info(1, 2, heading=0.1, distance=0.5)
    assert step_reward(TASKS[1], info, False, False) == pytest.approx(4.68 * math.sqrt(2), abs=1e-12)


def test_stage4_proximity_penalty():
    st4 = TASKS[4]
    assert (st4.reward.proximity_penalty, st4.reward.proximity_range) == (-5.0, 0.5)
    near = _info(4, beams=0.45)   # obstacle_min_range 0.45 < 0.5
    far = _info(4, beams=0.5)
    assert step_reward(st4, far, False, False) == pytest.approx(10.0)
    assert step_reward(st4, near, False, False) == pytest.approx(10.0 - 5.0)
    assert step_reward(TASKS[2], near, False, False) == pytest.approx(10.0)  # stage 2 has none


@pytest.mark.parametrize("stage,goal,collision", [(1, 200, -200), (2, 200, -150), (3, 200, -150), (4, 1000, -500)])
def test_terminal_rewards_and_goal_wins_over_collision(stage, goal, collision):
    task, info = TASKS[stage], _info(stage)
    assert step_reward(task, info, collided=True, reached=False) == collision
    assert step_reward(task, info, collided=False, reached=True) == goal
    assert step_reward(task, info, collided=True, reached=True) == goal   # quirk 7


# ---------------------------------------------------------------- scan, state, collision
def test_state_layout_stage1_and_obstacle_features():
    scan = np.linspace(0.5, 2.8, 24)
    scan[7] = 0.333
    feats = sr.features(scan, 0.25, 1.5)
    assert feats == {"heading": 0.25, "distance": 1.5, "obstacle_min_range": 0.33, "obstacle_angle": 7.0}
    s1 = sr.build_state(scan, feats, TASKS[1])
    assert s1.shape == (26,) and s1.dtype == np.float64
    assert list(s1[:24]) == list(scan) and list(s1[-2:]) == [0.25, 1.5]
    s2 = sr.build_state(scan, feats, TASKS[2])
    assert s2.shape == (28,)
    assert list(s2[-4:]) == [0.25, 1.5, 0.33, 7.0]   # min rounded to 2 dp, obstacle_angle = index of the min


def test_state_with_a_wrong_beam_count_is_refused():
    scan = np.full(360, 1.0)
    with pytest.raises(sr.StateError, match="360 beams but task 'stage_1' states hold 24.*lidar_beams:=24"):
        sr.build_state(scan, sr.features(scan, 0.0, 1.0), TASKS[1])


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
    assert sr.is_collision(scan, TASKS[1].termination.collision_range) is collision


def test_thresholds_are_task_fields():
    scan = np.full(24, 2.0)
    scan[0] = 0.2
    assert not sr.is_collision(scan) and sr.is_collision(scan, collision_range=0.25)
    assert not sr.is_goal(0.3) and sr.is_goal(0.3, goal_range=0.35)
    assert sr.preprocess_scan([np.inf] * 3, clip=2.0).tolist() == [2.0] * 3


# ---------------------------------------------------------------- the reference stage presets
def test_stage_presets():
    assert [TASKS[n].state_size for n in (1, 2, 3, 4)] == [26, 28, 28, 28]
    assert [(TASKS[n].reward.collision, TASKS[n].reward.goal) for n in (1, 2, 3, 4)] == [
        (-200, 200), (-150, 200), (-150, 200), (-500, 1000)]
    assert [TASKS[n].goals.sampler for n in (1, 2, 3, 4)] == ["grid", "grid", "grid", "list"]
    assert [TASKS[n].stage for n in (1, 2, 3, 4)] == [1, 2, 3, 4]
    assert [TASKS[n].world for n in (1, 2, 3, 4)] == ["stage_1", "stage_2", "stage_3", "stage_4"]
    assert spawn_pose(4) == (-0.7, 0.0, 0.0) and spawn_pose(1) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("stage,max_steps", [(1, 501), (2, 502), (3, 501), (4, 501)])
def test_step_limit(stage, max_steps):
    # the reference's `t >= 500` after the 0-based step t (stage 2: `t > 500`)
    assert TASKS[stage].termination.max_steps == max_steps


def test_actions():
    for task in TASKS.values():
        assert task.actions == ((0.15, 1.5), (0.15, 0.75), (0.15, 0.0), (0.15, -0.75), (0.15, -1.5))
        assert task.action_size == 5
    with pytest.raises(IndexError):
        TASKS[1].actions[5]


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


class EndlessBackend(ScriptedBackend):
    """The same free-space observation at every step, 0.2 s apart: neither a goal nor a collision ever."""

    def __init__(self, x=0.0, y=0.0):
        super().__init__([])
        self.x, self.y, self.t = x, y, 0.0

    def reset_simulation(self):
        super().reset_simulation()
        self.t = -0.2

    def wait_observation(self):
        self.t += 0.2
        return _obs(self.x, self.y, t=self.t)


def goal_of(env):
    return env.goal_x, env.goal_y


@pytest.mark.parametrize("stage", [1, 2, 3, 4])
def test_env_collision_reward_per_stage(stage):
    st = TASKS[stage]
    sx, sy, _ = spawn_pose(stage)
    backend = ScriptedBackend([_obs(sx, sy), _obs(sx + 0.03, sy, beams=0.125, t=0.2), _obs(sx + 0.03, sy, t=0.4)])
    env = Env(load_task(f"stage_{stage}"), backend, seed=0)
    env.reset()
    state, reward, done = env.step(2)
    assert done and reward == st.reward.collision and env.last_event == "collision"
    assert env.ended and env.outcome == "collision" and env.steps == 1
    assert backend.calls[-1] == ("cmd", 0.0, 0.0)   # zero twist on collision
    assert env.step_stamp == 0.2 and env.stamp == 0.4   # the step's own observation, then the stop's
    assert state.shape == (st.state_size,)


@pytest.mark.parametrize("stage", [1, 2, 3, 4])
def test_env_goal_reward_respawn_and_continue(stage):
    st = TASKS[stage]
    sx, sy, _ = spawn_pose(stage)
    # first goal is (0.6, 0.0); reach it on the first step, stop there
    backend = ScriptedBackend([_obs(sx, sy), _obs(0.55, 0.0, t=0.2), _obs(0.56, 0.0, t=0.4)])
    env = Env(st, backend, seed=3)
    env.reset()
    assert goal_of(env) == (0.6, 0.0)
    state, reward, done = env.step(2)
    assert not done and reward == st.reward.goal and env.last_event == "goal"
    assert not env.ended and env.outcome is None and env.goals_reached == 1
    assert goal_of(env) != (0.6, 0.0)                       # respawned
    assert [c[0] for c in backend.calls[-4:]] == ["cmd", "cmd", "delete", "spawn"]
    assert backend.calls[-3] == ("cmd", 0.0, 0.0)
    gx, gy = goal_of(env)
    assert backend.calls[-1] == ("spawn", gx, gy)
    assert env.goal_distance == sr.goal_distance(0.56, 0.0, gx, gy)   # d0 from the stopped pose
    # the returned state still refers to the old goal (quirk 7)
    distance = state[st.lidar.beams + st.state.extras.index("distance")]
    assert distance == 0.05


def test_env_goal_ends_the_episode_when_the_task_says_so():
    task = load_task("stage_1", overrides={"termination.goal_ends_episode": True})
    backend = ScriptedBackend([_obs(), _obs(0.55, 0.0, t=0.2), _obs(0.56, 0.0, t=0.4)])
    env = Env(task, backend)
    env.reset()
    _, reward, done = env.step(2)
    assert done and reward == 200.0 and env.ended and env.outcome == "goal"
    assert [c[0] for c in backend.calls].count("spawn") == 1   # no next goal
    assert backend.calls[-1] == ("cmd", 0.0, 0.0)              # the robot stops


def test_env_goal_overrides_collision_and_ends_episode():
    backend = ScriptedBackend([_obs(), _obs(0.5, 0.0, beams=0.125, t=0.2), _obs(0.5, 0.0, t=0.4)])
    env = Env(load_task("stage_1"), backend)
    env.reset()
    _, reward, done = env.step(2)
    assert done and reward == 200.0
    assert env.ended and env.outcome == "goal" and env.last_event == "goal"


def test_env_reset_spawns_first_goal_once_and_keeps_it():
    backend = ScriptedBackend([_obs(), _obs()])
    env = Env(load_task("stage_1"), backend)
    s = env.reset()
    assert backend.calls[:3] == [("reset",), ("delete",), ("spawn", 0.6, 0.0)]   # a stale goal removed first
    assert env.goal_distance == 0.6 and s[-1] == 0.6 and s[-2] == 0.0
    n_spawns = sum(c[0] == "spawn" for c in backend.calls)
    env.reset()
    assert sum(c[0] == "spawn" for c in backend.calls) == n_spawns


def test_env_first_goal_is_a_task_field():
    backend = ScriptedBackend([_obs()])
    env = Env(load_task("stage_1", overrides={"goals.first": [0.0, 1.0]}), backend)
    s = env.reset()
    assert ("spawn", 0.0, 1.0) in backend.calls and goal_of(env) == (0.0, 1.0)
    assert s[-2:].tolist() == [1.57, 1.0]


def test_env_shaped_reward_uses_d0_from_reset():
    backend = ScriptedBackend([_obs(), _obs(0.1, 0.0, t=0.2)])
    env = Env(load_task("stage_1"), backend)
    env.reset()                       # d0 = 0.6
    _, reward, done = env.step(2)     # heading 0, d = 0.5
    assert not done
    assert reward == pytest.approx(5.0 * 2 ** (0.5 / 0.6))


def test_env_nan_scan_does_not_crash_and_collides():
    scan = np.full(24, 1.0, dtype=np.float32)
    scan[4] = np.nan
    backend = ScriptedBackend([_obs(), (scan, (0.05, 0.0, 0.0), 0.2), _obs(t=0.4)])
    env = Env(load_task("stage_1"), backend)
    env.reset()
    state, reward, done = env.step(2)
    assert done and reward == -200.0 and np.all(np.isfinite(state))


@pytest.mark.parametrize("stage,max_steps", [(1, 501), (2, 502), (3, 501), (4, 501)])
def test_env_times_out_after_the_task_step_limit(stage, max_steps):
    env = Env(load_task(f"stage_{stage}"), EndlessBackend(*spawn_pose(stage)[:2]))
    env.reset()
    for k in range(1, max_steps + 1):
        _, _, done = env.step(2 if k % 2 else 0)
        assert not done   # a timeout is not terminal for learning (quirk 8)
        assert env.ended == (k == max_steps), k
    assert env.outcome == "timeout" and env.steps == max_steps and env.last_event is None


def test_env_step_limit_override():
    env = Env(load_task("stage_1", overrides={"termination.max_steps": 7}), EndlessBackend())
    env.reset()
    while not env.ended:
        env.step(2)
    assert env.steps == 7 and env.outcome == "timeout"


def test_env_start_goal_is_one_episode_per_goal():
    """Inference: start_goal puts the marker and d0 from where the robot stands; a goal ends the episode."""
    backend = ScriptedBackend([_obs(), _obs(0.3, 0.0, t=0.2), _obs(0.45, 0.0, t=0.4), _obs(0.46, 0.0, t=0.6),
                               _obs(0.46, 0.0, t=0.8)])
    env = Env(load_task("stage_1"), backend, goal_ends_episode=True)
    env.restart()
    s = env.start_goal(0.6, 0.0)
    assert backend.calls[-2:] == [("delete",), ("spawn", 0.6, 0.0)] and env.goal_distance == 0.6
    assert s[-1] == 0.6 and not env.ended
    env.step(2)
    env.step(2)
    assert env.ended and env.outcome == "goal" and env.steps == 2
    assert env.step_pose[0] == 0.45 and env.step_stamp == pytest.approx(0.4)
    assert sum(c[0] == "spawn" for c in backend.calls) == 1   # no goal respawned
    # a goal already within range ends the next episode at once (0 steps)
    s = env.start_goal(0.5, 0.0)
    assert env.ended and env.outcome == "goal" and env.steps == 0
