"""The reference Env through the in-process simulator (no ROS): reset, step, collision, goal respawn, timeout;
and short training runs of train.py that write checkpoints and the CSV, and resume."""
import csv
import json
import math

import numpy as np
import pytest
import torch

from turtlebot3_dqn import train as train_cli
from turtlebot3_dqn.learning.agent import Agent
from turtlebot3_dqn.envs.inprocess import make_env
from turtlebot3_dqn.tasks.preset import load_task
from turtlebot3_dqn.learning.train_loop import CSV_COLUMNS, run_episode


def spawn_pose(stage):
    from tb3_sim_bullet.world import load_world
    r = load_world(load_task(f"stage_{stage}").world).robot
    return r.x, r.y, r.yaw


def goal_of(env):
    return env.goal_x, env.goal_y

torch.set_num_threads(1)


@pytest.fixture
def env1():
    env = make_env(load_task("stage_1"), seed=0)
    yield env
    env.backend.close()


def test_reset_state(env1):
    s = env1.reset()
    assert s.shape == (26,)
    assert goal_of(env1) == (0.6, 0.0) and env1.goal_distance == 0.6
    assert env1.position == (0.0, 0.0) and env1.stamp == 0.0
    assert s[-2:].tolist() == [0.0, 0.6]
    # arena walls 1.85 from the centre, lidar 3.2 cm behind: forward beam ~1.88, noise 0.01
    assert s[0] == pytest.approx(1.882, abs=0.05) and s[12] == pytest.approx(1.818, abs=0.05)
    assert env1.backend.sim.has_model("goal")


def test_step_moves_one_scan_period(env1):
    env1.reset()
    s, r, done = env1.step(2)
    assert not done and env1.stamp == pytest.approx(0.2)
    assert env1.position[0] == pytest.approx(0.15 * 0.2, abs=1e-3) and abs(env1.position[1]) < 1e-9
    assert s[-1] == 0.57 and s[-2] == 0.0
    assert r == pytest.approx(5.0 * 2 ** (0.57 / 0.6))
    s, r, done = env1.step(0)   # left turn: heading to the goal becomes negative (goal to the right)
    assert env1.yaw == pytest.approx(1.5 * 0.2, abs=1e-6) and s[-2] < 0


def test_goal_respawns_and_episode_continues_then_collision_ends_it(env1):
    env1.reset()
    events = []
    for t in range(200):
        s, r, done = env1.step(2)   # straight ahead along +x: over the first goal (0.6, 0), into the wall
        if env1.last_event:
            events.append((t, env1.last_event, r, done))
        if done:
            break
    assert [e[1] for e in events] == ["goal", "collision"]
    t_goal, _, r_goal, done_goal = events[0]
    assert r_goal == 200.0 and not done_goal
    assert goal_of(env1) != (0.6, 0.0)
    assert env1.goals_reached == 1
    assert env1.backend.sim.has_model("goal")
    t_col, _, r_col, done_col = events[1]
    assert r_col == -200.0 and done_col and t_col > t_goal
    assert env1.ended and env1.outcome == "collision" and env1.steps == t_col + 1
    assert 1.6 < env1.position[0] < 1.85   # the robot's front is at the wall (inner face 1.85)
    # reset: robot back at the spawn, the goal stays where it was respawned
    goal = goal_of(env1)
    s = env1.reset()
    assert env1.position == (0.0, 0.0) and goal_of(env1) == goal and env1.stamp == 0.0
    assert not env1.ended and env1.steps == 0 and env1.goals_reached == 0


class FixedActionAgent(Agent):
    def __init__(self, action, *a, **kw):
        super().__init__(*a, **kw)
        self.fixed = action

    def act(self, state):
        self.q_value = self.q_values(state)
        return self.fixed


@pytest.mark.parametrize("stage,expected_steps", [(1, 501), (2, 502)])
def test_timeout_after_the_task_step_limit(stage, expected_steps):
    task = load_task(f"stage_{stage}")
    assert task.termination.max_steps == expected_steps
    env = make_env(task, seed=0)
    try:
        agent = FixedActionAgent(0, task)   # tight left circle: no goal, no collision
        row = run_episode(env, agent)
    finally:
        env.backend.close()
    assert row["outcome"] == "timeout" and row["steps"] == expected_steps and row["goals"] == 0
    assert row["sim_seconds"] == pytest.approx(0.2 * expected_steps)
    assert agent.global_step == expected_steps - 1     # not counted on the last step (reference)
    assert not agent.memory.dones[:len(agent.memory)].any()   # the timeout step stays non-terminal (quirk 8)


def test_same_seed_same_actions_same_run():
    def run(seed):
        env = make_env(load_task("stage_3"), seed=seed)
        out = [env.reset()]
        rng = np.random.default_rng(1)
        for _ in range(60):
            s, r, d = env.step(int(rng.integers(5)))
            out.append(np.append(s, [r, d]))
            if d:
                out.append(env.reset())
        env.backend.close()
        return np.concatenate(out)
    a, b = run(0), run(0)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, run(1))


@pytest.mark.parametrize("stage", [2, 3, 4])
def test_other_stages_reset_and_step(stage):
    env = make_env(load_task(f"stage_{stage}"), seed=0)
    try:
        s = env.reset()
        spawn = spawn_pose(stage)
        assert s.shape == (28,) and env.position == spawn[:2]
        assert s[-3] == round(math.hypot(0.6 - spawn[0], 0.0), 2)
        assert s[-2] == round(float(np.min(s[:24])), 2) and s[-1] == float(np.argmin(s[:24]))
        s2, r, d = env.step(2)
        assert np.isfinite(r) and s2.shape == (28,)
    finally:
        env.backend.close()


def test_lidar_beams_come_from_the_task():
    from turtlebot3_dqn.envs.engine import Env
    from turtlebot3_dqn.envs.inprocess import InProcessBackend
    from turtlebot3_dqn.tasks.state import StateError
    task = load_task("stage_1", overrides={"lidar.beams": 36})
    env = make_env(task, seed=0)
    try:
        assert env.reset().shape == (38,) and env.step(2)[0].shape == (38,)
    finally:
        env.backend.close()
    backend = InProcessBackend("stage_1", lidar_beams=24)   # a simulator with other beams than the task's
    try:
        with pytest.raises(StateError, match="24 beams but task 'stage_1' states hold 36"):
            Env(task, backend, range_min=backend.range_min).reset()
    finally:
        backend.close()


def test_world_override():
    env = make_env(load_task("stage_1"), seed=0, world="stage_2")   # stage 1's task in stage 2's world: cylinders in the scan
    try:
        s = env.reset()
        assert s.shape == (26,) and env.backend.sim.has_model("obstacle")
        assert min(s[:24]) < 1.0   # a cylinder (0.6 m off on the diagonals) is nearer than any wall (1.85 m)
    finally:
        env.backend.close()


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_short_training_run_writes_checkpoints_csv_and_resumes(tmp_path, capsys):
    save = tmp_path / "run"
    rc = train_cli.main(["--stage", "1", "--algo", "d3qn", "--seed", "0", "--episodes", "3", "--save-dir", str(save),
                         "--save-every", "2"])
    assert rc == 0
    out = capsys.readouterr().out
    assert out.count("ep ") >= 3 and "ep 3/3" in out
    names = sorted(p.name for p in save.iterdir())
    assert names[0].startswith("events.out.tfevents.")  # TensorBoard's event file (tests/test_tensorboard.py)
    assert names[1:] == ["stage_1_2.json", "stage_1_2.pt", "stage_1_3.json", "stage_1_3.pt", "stage_1_latest.json",
                         "stage_1_latest.pt", "stage_1_latest.state.pt", "training.csv"]
    rows = read_csv(save / "training.csv")
    assert tuple(rows[0].keys()) == CSV_COLUMNS
    assert [int(r["episode"]) for r in rows] == [1, 2, 3]
    assert all(r["outcome"] in ("collision", "timeout") for r in rows)
    assert float(rows[0]["epsilon"]) == 1.0 and float(rows[1]["epsilon"]) == pytest.approx(0.99)
    meta = json.loads((save / "stage_1_3.json").read_text())
    assert meta["episode"] == 3 and meta["epsilon"] == pytest.approx(0.99 ** 3)
    assert meta["training_command"].startswith("python -m turtlebot3_dqn.train --stage 1 --algo d3qn")
    steps = sum(int(r["steps"]) for r in rows)
    assert meta["global_step"] == steps - 3

    rc = train_cli.main(["--stage", "1", "--algo", "d3qn", "--episodes", "5", "--save-dir", str(save),
                         "--resume", str(save / "stage_1_latest.pt")])
    assert rc == 0
    rows2 = read_csv(save / "training.csv")
    assert [int(r["episode"]) for r in rows2] == [1, 2, 3, 4, 5]
    assert rows2[:3] == rows
    assert float(rows2[3]["epsilon"]) == pytest.approx(0.99 ** 3)
    meta5 = json.loads((save / "stage_1_5.json").read_text())
    assert meta5["episode"] == 5 and "--resume" in meta5["training_command"]


def test_cli_bad_inputs(tmp_path, capsys):
    save = tmp_path / "run"
    assert train_cli.main(["--stage", "2", "--algo", "dqn", "--episodes", "1", "--save-dir", str(save),
                           "--save-every", "1"]) == 0
    capsys.readouterr()
    # a stage-2 checkpoint (28 inputs) on stage 1 (26)
    assert train_cli.main(["--stage", "1", "--algo", "dqn", "--episodes", "2", "--save-dir", str(tmp_path / "x"),
                           "--resume", str(save / "stage_2_1.pt")]) == 2
    assert "does not fit task stage_1" in capsys.readouterr().err
    assert train_cli.main(["--stage", "2", "--algo", "dqn", "--episodes", "2", "--save-dir", str(tmp_path / "y"),
                           "--resume", str(save / "missing.pt")]) == 2
    assert "does not exist" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert train_cli.main(["--stage", "1", "--episodes", "1", "--save-dir", str(blocker / "sub")]) == 2
    assert "not writable" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        train_cli.main(["--stage", "1", "--algo", "a3c", "--save-dir", str(tmp_path)])
    assert not (tmp_path / "x").exists() or not any((tmp_path / "x").glob("*.pt"))


def test_stop_at_success(tmp_path):
    rc = train_cli.main(["--stage", "1", "--episodes", "50", "--save-dir", str(tmp_path), "--stop-at-success", "0",
                         "--success-window", "2", "--quiet"])
    assert rc == 0
    assert [int(r["episode"]) for r in read_csv(tmp_path / "training.csv")] == [1, 2]
    assert (tmp_path / "stage_1_2.pt").is_file()


def _plateau_run(tmp_path, epsilon, decay, plateau=3, episodes=40):
    from turtlebot3_dqn.envs.inprocess import make_env
    from turtlebot3_dqn.learning.train_loop import TrainConfig, make_agent, train
    # no learning (train_start out of reach): the goal rate stays flat, which is what a plateau is
    task = load_task("stage_1", overrides={"learning.epsilon.start": epsilon, "learning.epsilon.decay": decay,
                                           "learning.train_start": 10**9})
    cfg = TrainConfig(task=task, algorithm="d3qn", episodes=episodes, seed=0, save_dir=str(tmp_path), save_every=0,
                      success_window=2, plateau=plateau)
    agent, first = make_agent(cfg)
    assert agent.epsilon == epsilon and agent.config.train_start == 10**9
    env = make_env(task, seed=0)
    try:
        return train(env, agent, cfg, first, log=lambda m: None)
    finally:
        env.backend.close()


def test_plateau_stops_a_flat_run(tmp_path):
    result = _plateau_run(tmp_path, epsilon=0.05, decay=0.99)
    assert result.stopped == "plateau"
    assert result.last_episode == 2 + 3  # first full window at episode 2, then 3 episodes without a gain


def test_plateau_clock_waits_for_epsilon_to_decay(tmp_path):
    # epsilon 1.0 halves at each episode's end: 0.0625 after episode 4 (above the 0.05 floor), 0.031 after 5
    result = _plateau_run(tmp_path, epsilon=1.0, decay=0.5)
    assert result.stopped == "plateau"
    assert result.last_episode == 4 + 3


@pytest.mark.parametrize("stage,noise", [(2, "fixed"), (3, "per_reset")])
def test_training_is_reproducible_to_the_bit(tmp_path, stage, noise):
    """Two trainings with the same seed write byte-identical checkpoints (what lets a shipped model be re-made),
    also on stage 3's kicked group with per-reset noise (training's default)."""
    from turtlebot3_dqn.envs.inprocess import make_env
    from turtlebot3_dqn.learning.train_loop import TrainConfig, make_agent, train
    digests = []
    for run in ("a", "b"):
        cfg = TrainConfig(task=load_task(f"stage_{stage}"), algorithm="d3qn", episodes=3, seed=5, save_dir=str(tmp_path / run),
                          save_every=3)
        agent, first = make_agent(cfg)
        env = make_env(load_task(f"stage_{stage}"), seed=5, noise_seeding=noise)
        try:
            result = train(env, agent, cfg, first, log=lambda m: None)
        finally:
            env.backend.close()
        assert result.global_step > 64  # the network was trained, not only initialised
        digests.append((tmp_path / run / f"stage_{stage}_3.pt").read_bytes())
    assert digests[0] == digests[1]
