"""Seed 003's wander task: the sector state, each reward term, the exploration points, the free space they are drawn
from, the task's checks, and wander episodes end to end (in-process training and evaluation into a run folder)."""
import math
import textwrap

import numpy as np
import pytest

from tb3_sim_bullet.free_space import FreeSpace, obstacle_distance
from turtlebot3_dqn.tasks import state as sr
from turtlebot3_dqn.tasks.rewards import StepInfo, step_reward
from turtlebot3_dqn.tasks.preset import TaskError, load_task

ROOM = {"boxes": [  # a closed 2 x 2 m room (inner faces at +-1), walls 0.1 thick
    {"center": [0.0, 1.05], "size": [2.2, 0.1], "yaw": 0.0}, {"center": [0.0, -1.05], "size": [2.2, 0.1], "yaw": 0.0},
    {"center": [1.05, 0.0], "size": [0.1, 2.2], "yaw": 0.0}, {"center": [-1.05, 0.0], "size": [0.1, 2.2], "yaw": 0.0}],
    "cylinders": []}


def case(n):
    return load_task(f"seed003_case{n}")


# ---------------------------------------------------------------- the presets
def test_the_three_cases_are_the_reports_tables():
    c1, c2, c3 = case(1), case(2), case(3)
    for t in (c1, c2, c3):
        assert t.objective == "wander" and not t.has_goal and t.robot == "waffle_pi"
        assert t.lidar.beams == 360 and t.state.kind == "sectors" and t.state_size == 8 and t.action_size == 6
        assert t.collision_range == 0.2 and t.reward.collision == -100.0
        assert t.network.hidden == (32, 32) and t.network.activation == "elu"
        L = t.learning
        assert (L.optimizer.name, L.optimizer.lr, L.discount, L.batch_size, L.memory_size) == ("adam", 1e-3, 0.8, 64,
                                                                                               20000)
        assert (L.epsilon.start, L.epsilon.decay, L.epsilon.min) == (1.0, 0.998, 0.3)
        assert L.target.copy_every_episodes == 10
    assert c1.reward.action_rewards == (0.5,) * 6  # Table 5.1
    assert c2.reward.action_rewards == (0.5, 0.25, 0.25, -0.25, -0.25, -0.5) == c3.reward.action_rewards  # 5.2, 5.3
    assert c1.reward.exploration_points == c2.reward.exploration_points == 0
    assert (c3.reward.exploration_points, c3.reward.exploration_reward) == (40, 10.0)
    assert [a for a, _w in c1.actions] == [0.26, 0.1, 0.1, 0.0, 0.0, 0.0]  # forward capped at the Waffle Pi's max



@pytest.mark.parametrize("n", [1, 2, 3])
def test_a_wandering_case_is_its_case_with_fast_rotations_and_discount_099_only(n):
    """seed003_caseN_wander differs from seed003_caseN in the rotations (+-1.5 rad/s) and the discount alone;
    case 3's is the task the fixes experiment trained as seed003_case3_fast_rotation_gamma099."""
    printed, wander = load_task(f"seed003_case{n}").to_dict(), load_task(f"seed003_case{n}_wander").to_dict()
    changed = {k for k in printed if printed[k] != wander[k]}
    assert changed == {"name", "description", "actions", "learning"}
    assert [w for _v, w in wander["actions"]] == [0.0, 0.1, -0.1, 1.5, -1.5, 0.0]
    assert [v for v, _w in wander["actions"]] == [v for v, _w in printed["actions"]]
    assert wander["learning"] == {**printed["learning"], "discount": 0.99}
    if n == 3:
        fixes = load_task("seed003_case3_fast_rotation_gamma099").to_dict()
        assert {k for k in fixes if fixes[k] != wander[k]} == {"name", "description"}

@pytest.mark.parametrize("body,message", [
    ("state: {extras: [heading]}\n", "state.extras: must not hold heading or distance: a wander task has no goal"),
    ("reward: {action_rewards: [0.5, 0.5]}\n", "reward.action_rewards: must give one number per action (6)"),
    ("state: {sectors: 7}\n", "state.sectors: must divide lidar.beams (360) into equal sectors"),
    ("objective: explore\n", "objective: must be one of goal, wander"),
    ("reward: {name: reference}\n", "reward.name: must be seed003 (the wander reward) for objective wander"),
    ("reward: {exploration_radius: 0}\n", "reward.exploration_radius: must be > 0"),
])
def test_bad_wander_fields_are_named(tmp_path, body, message):
    f = tmp_path / "bad.yaml"
    f.write_text("extends: seed003_case3\n" + textwrap.dedent(body))
    with pytest.raises(TaskError) as e:
        load_task(f)
    assert str(e.value).startswith(f"{f}: ") and message in str(e.value), str(e.value)


# ---------------------------------------------------------------- state and reward
def test_the_state_is_the_minimum_of_each_45_degree_sector():
    t = case(1)
    scan = np.full(360, np.inf)
    scan[10], scan[44], scan[45] = 1.0, 0.5, 2.0  # sector 0 holds beams 0-44, sector 1 starts at beam 45
    scan[359] = 0.7  # the last beam belongs to the last sector
    ranges = sr.preprocess_scan(scan, 0.12, clip=t.state.clip)
    state = sr.build_state(ranges, {}, t)
    assert state.tolist() == [0.5, 2.0, 6.0, 6.0, 6.0, 6.0, 6.0, 0.7]  # +inf reads as 6 m (Table 4.2)


def info(action, l_min, explored=0):
    return StepInfo(action, 0.0, 0.0, 0.0, (0.0, 0.0), l_min, explored)


def test_each_reward_term():
    c1, c2, c3 = case(1), case(2), case(3)
    r_l = lambda l: 0.127 * l - 0.0345  # noqa: E731 - Eq. 4.11
    # r_a: case 1 pays 0.5 for everything, cases 2 and 3 rank forward > turn > rotate > stop
    assert step_reward(c1, info(5, 6.0), False, False) == pytest.approx(0.5 + r_l(6.0))
    for a, r_a in enumerate((0.5, 0.25, 0.25, -0.25, -0.25, -0.5)):
        assert step_reward(c2, info(a, 2.0), False, False) == pytest.approx(r_a + r_l(2.0))
    # r_l at the report's own points: 0.7275 at 6 m, -0.0345 at 0
    assert step_reward(c2, info(0, 6.0), False, False) - 0.5 == pytest.approx(0.7275)
    assert step_reward(c2, info(0, 0.0), False, False) - 0.5 == pytest.approx(-0.0345)
    # r_e: +10 per point reached on this step (case 3's exploration term)
    assert step_reward(c3, info(0, 2.0, explored=2), False, False) == pytest.approx(0.5 + r_l(2.0) + 20.0)
    # r_c: -100 on the collision's step, added to the other terms (Eq. 4.9 is a sum)
    assert step_reward(c3, info(0, 0.15), True, False) == pytest.approx(0.5 + r_l(0.15) - 100.0)


# ---------------------------------------------------------------- free space and exploration points
def test_free_space_of_a_closed_room():
    space = FreeSpace(ROOM, start=(0.0, 0.0), clearance=0.2)
    assert space.area == pytest.approx(1.6 * 1.6, rel=0.08)  # the 2 x 2 m room shrunk by 0.2 m on each side
    assert np.all(obstacle_distance(space.cells, ROOM) > 0.2)
    pts = space.sample(np.random.default_rng(0), 500)
    assert np.all(np.abs(pts) < 0.85)
    again = space.sample(np.random.default_rng(0), 500)
    assert np.array_equal(pts, again)


def test_free_space_keeps_to_the_start_points_side_and_refuses_open_or_blocked_starts():
    walled = {"boxes": ROOM["boxes"] + [{"center": [0.0, 0.0], "size": [0.1, 2.0], "yaw": 0.0}], "cylinders": []}
    left = FreeSpace(walled, start=(-0.5, 0.0), clearance=0.1)
    assert np.all(left.cells[:, 0] < 0)  # the right half is not reachable
    with pytest.raises(ValueError, match="not enclosed"):
        FreeSpace({"boxes": ROOM["boxes"][:3], "cylinders": []}, start=(0.0, 0.0), clearance=0.1)
    with pytest.raises(ValueError, match="within 0.1 m of an obstacle"):
        FreeSpace(walled, start=(0.0, 0.0), clearance=0.1)


class StillBackend:
    """A hand-made backend: the robot at a pose the test sets, a scan with the nearest wall at `near` m."""

    def __init__(self, near=2.0):
        self.pose, self.near = (0.0, 0.0, 0.0), near
        self.range_min = 0.12
        self.commands = []

    def reset_simulation(self):
        self.pose = (0.0, 0.0, 0.0)

    def send_cmd(self, v, w):
        self.commands.append((v, w))

    def wait_observation(self):
        return np.full(360, self.near), self.pose, 0.0

    def world_layout(self):
        return ROOM, (0.0, 0.0)

    def spawn_goal(self, x, y):
        raise AssertionError("a wander task spawns no goal")

    delete_goal = spawn_goal


def test_exploration_points_pay_once_within_the_radius():
    from turtlebot3_dqn.envs.engine import Env
    backend = StillBackend()
    env = Env(case(3), backend, seed=0)
    env.reset()
    pts = env.exploration_points.copy()
    assert pts.shape == (40, 2) and np.all(np.abs(pts) < 1.0)
    target = pts[0]
    near = np.hypot(pts[:, 0] - target[0], pts[:, 1] - target[1]) < 0.3
    backend.pose = (float(target[0]), float(target[1]), 0.0)
    _s, r, done = env.step(0)
    assert not done and env.explored == int(near.sum()) >= 1
    assert r == pytest.approx(0.5 + 0.127 * 2.0 - 0.0345 + 10.0 * near.sum())
    _s, r, _done = env.step(0)  # the same place again: nothing more to collect
    assert r == pytest.approx(0.5 + 0.127 * 2.0 - 0.0345)
    assert len(env.exploration_points) == 40 - near.sum()
    env.reset()  # a new episode draws 40 new points
    assert len(env.exploration_points) == 40 and not np.array_equal(env.exploration_points, pts)
    assert Env(case(3), StillBackend(), seed=0).reset() is not None  # same seed: same first points
    env2 = Env(case(3), StillBackend(), seed=0)
    env2.reset()
    assert np.array_equal(env2.exploration_points, pts)


def test_a_wander_episode_ends_by_collision_or_step_limit():
    from turtlebot3_dqn.envs.engine import Env
    backend = StillBackend(near=1.0)
    env = Env(load_task("seed003_case1", {"termination.max_steps": 5}), backend, seed=0)
    env.reset()
    for _ in range(5):
        assert not env.ended
        env.step(1)
    assert env.ended and env.outcome == "timeout" and env.goals_reached == 0
    backend.near = 0.15  # within the 0.2 m collision range
    env.reset()
    _s, r, done = env.step(0)
    assert done and env.ended and env.outcome == "collision" and r < -99


# ---------------------------------------------------------------- end to end, in process
def test_wander_training_and_evaluation_write_a_run_folder(tmp_path):
    import json
    import subprocess
    import sys
    save = tmp_path / "train"
    res = subprocess.run([sys.executable, "-m", "turtlebot3_dqn.train", "--preset", "seed003_case3", "--algo", "dqn",
                          "--seed", "0", "--episodes", "3", "--save-dir", str(save), "--quiet",
                          "--set", "termination.max_steps=60"], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    model = save / "seed003_case3_3.pt"
    assert model.is_file()
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "turtlebot3_dqn.evaluate", "--model", str(model), "--out", str(out),
           "--world", "wander_test", "--episodes", "3", "--max-steps", "40"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert "3 wander episodes: collision-free" in res.stdout
    lines = [l.split() for l in (out / "episodes.txt").read_text().splitlines() if not l.startswith("#")]
    assert len(lines) == 3 and all(l[1:3] == ["nan", "nan"] and l[5] in ("collision", "timeout") for l in lines)
    assert all((l[4] == "True") == (l[5] == "timeout") for l in lines)  # collision-free counts as succeeded
    info = json.loads((out / "run.json").read_text())
    assert info["task"]["objective"] == "wander" and info["task"]["world"] == "wander_test"
    assert info["goals"] == {"kind": "wander", "count": 3}
    assert info["settings"]["episodes"] == 3 and info["settings"]["noise_seeding"] == "per_reset"
    steps = (out / "0.txt").read_text().splitlines()
    assert steps[0].startswith("# robot_x robot_y") and len(steps) >= 2
    # a finished run resumes as complete; a goals file for a wander model is refused by name
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    other_world = subprocess.run([c if c != "wander_test" else "wander_train" for c in cmd], capture_output=True,
                                 text=True, timeout=600)  # the same folder, another world: not resumed into it
    assert other_world.returncode == 2 and "world" in other_world.stderr, other_world.stderr
    bad = subprocess.run(cmd[:-4] + ["--goals", "goals.txt"] + ["--out", str(tmp_path / "other")],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "is a wander task (no goals)" in bad.stderr
    assert math.isfinite(float(lines[0][3]))


def test_flatten_episode_of_a_training_curve():
    from tb3_studies.sweep_report import flatten_episode
    ramp = np.concatenate([np.linspace(0, 100, 200), np.full(300, 100.0)])  # rises for 200 episodes, then flat
    e = flatten_episode(ramp)
    assert 180 <= e <= 225, e  # the window ends there: the average lags the curve by up to a window
    assert flatten_episode(np.full(500, 3.0)) is None  # no rise
    assert flatten_episode(np.linspace(100, 0, 500)) is None  # falls
    assert flatten_episode(np.arange(60.0)) is None  # shorter than two windows


def test_a_wander_experiment_reports_coverage_and_the_plateau(tmp_path):
    import subprocess
    import sys
    spec = tmp_path / "wander_tiny.yaml"
    spec.write_text(textwrap.dedent("""\
        name: wander_tiny
        paper: "Autonomous Wandering of Mobile Robot using Deep Q Learning"
        claim: "case 3 covers more"
        claim_best: case3
        paper_numbers: "none"
        episodes: 3
        seeds: [0]
        test_world: wander_test
        test_episodes: 2
        plateau_reference: 355
        configs:
          - {label: case1, preset: seed003_case1, algorithm: dqn}
          - {label: case3, preset: seed003_case3, algorithm: dqn}
        """))
    work = tmp_path / "work"
    res = subprocess.run([sys.executable, "-m", "tb3_studies.experiment", str(spec), "--work", str(work), "--jobs",
                          "2"], capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "case3_s0: test coverage" in res.stdout and "collision-free" in res.stdout
    report = (work / "report" / "report.md").read_text()
    assert "## Wander test episodes" in report and "| case1 | 1 | 2 |" in report and "| case3 | 1 | 2 |" in report
    assert "**Plateau:** the paper's curve flattens after episode 355" in report
    assert "**Verdict: not testable at 1 seed (intervals need >= 5 per configuration; IQM of coverage: case1 " \
        in report and "## Test goals" not in report
    assert "Measure: **coverage**" in report and "practical threshold, 2 pp" in report
    assert "| case3 vs case1 | 1, 1 |" in report  # the claimed configuration first in its pairs
    import json
    result = json.loads((work / "case3_s0" / "result.json").read_text())
    assert result["test"]["objective"] == "wander" and result["test"]["world"] == "wander_test"
    assert 0.0 < result["test"]["coverage"] < 1.0 and result["test"]["episodes"] == 2


def test_tb3_drl_wander_run_over_ros_equals_the_in_process_run(tmp_path):
    """A wander model through ROS (a real master, the simulator in lockstep on wander_test with a 360-beam LDS and
    per-reset noise, the real tb3_drl.py node) writes byte for byte the run folder of the in-process evaluation."""
    import subprocess
    import sys
    from pathlib import Path
    from tb3_sim_bullet.harness import RosMaster, start_simulator, stop_process
    from turtlebot3_dqn.learning.agent import Agent
    from turtlebot3_dqn.learning.checkpoint import save_checkpoint
    model = save_checkpoint(Agent(load_task("seed003_case3"), "dqn", seed=5), tmp_path / "untrained", 0, "test")
    m = RosMaster().start()
    proc = None
    drl = ["rosrun", "turtlebot3_dqn", "tb3_drl.py", f"_model:={model}", "_world:=wander_test", "_episodes:=3",
           "_max_steps:=80"]
    try:
        # fixed noise (the simulator's default) would repeat every wander episode: refused, nothing written
        proc = start_simulator(m, world="wander_test", lidar_beams=360, log_name="sim_wander_fixed")
        res = subprocess.run(drl + [f"_out:={tmp_path / 'fixed'}"], env=m.env, capture_output=True, text=True,
                             timeout=300)
        assert res.returncode == 2 and "noise_seeding:=per_reset" in res.stdout + res.stderr, res.stderr[-2000:]
        assert not (tmp_path / "fixed" / "run.json").exists() and not (tmp_path / "fixed" / "episodes.txt").exists()
        stop_process(proc)
        proc = start_simulator(m, world="wander_test", lidar_beams=360, params={"noise_seeding": "per_reset"},
                               log_name="sim_wander")
        res = subprocess.run(drl + [f"_out:={tmp_path / 'ros'}"], env=m.env, capture_output=True, text=True,
                             timeout=300)
        assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    finally:
        if proc is not None:
            stop_process(proc)
        m.stop()
    res = subprocess.run([sys.executable, "-m", "turtlebot3_dqn.evaluate", "--model", str(model), "--out",
                          str(tmp_path / "inproc"), "--world", "wander_test", "--episodes", "3", "--max-steps", "80",
                          "--quiet"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr

    def files(path):
        return {p.name: p.read_bytes() for p in sorted(Path(path).glob("*.txt"))}
    ros, inproc = files(tmp_path / "ros"), files(tmp_path / "inproc")
    assert set(ros) == {"episodes.txt", "0.txt", "1.txt", "2.txt"} and ros == inproc
    import json
    for run in ("ros", "inproc"):  # both record the noise rule that makes the episodes from one spawn pose differ
        assert json.loads((tmp_path / run / "run.json").read_text())["settings"]["noise_seeding"] == "per_reset"


# ---------------------------------------------------------------- the progress line of a wander training
def test_travelled_is_the_path_the_steps_drove():
    from turtlebot3_dqn.envs.inprocess import make_env
    env = make_env(case(1), seed=0)
    try:
        env.reset()
        assert env.travelled == 0.0
        path, last = 0.0, env.position
        for _ in range(8):  # forward at 0.26 m/s, one 0.2 s scan period per step
            env.step(0)
            path += math.dist(last, env.position)
            last = env.position
        assert not env.ended or env.outcome != "collision"
        assert env.travelled == pytest.approx(path)
        assert env.travelled == pytest.approx(8 * 0.26 * 0.2, rel=0.15)
        for _ in range(5):  # turning on the spot adds (almost) nothing
            env.step(3)
        assert env.travelled == pytest.approx(path, abs=0.02)
        env.reset()
        assert env.travelled == 0.0
    finally:
        env.backend.close()


def _episode_lines(out):
    return [line for line in out.splitlines() if line.startswith("ep ")]


def test_wander_training_line_shows_distance_and_the_collision_free_rate(tmp_path, capsys):
    import csv

    from turtlebot3_dqn import train as train_cli
    from turtlebot3_dqn.learning.train_loop import CSV_COLUMNS
    save = tmp_path / "run"
    common = ["--preset", "seed003_case3", "--algo", "dqn", "--save-dir", str(save), "--success-window", "3",
              "--set", "termination.max_steps=100"]
    assert train_cli.main([*common, "--episodes", "2"]) == 0
    first = _episode_lines(capsys.readouterr().out)
    assert train_cli.main([*common, "--episodes", "4", "--resume", str(save / "seed003_case3_latest.pt")]) == 0
    lines = first + _episode_lines(capsys.readouterr().out)
    with open(save / "training.csv", newline="") as f:
        reader = csv.DictReader(f)
        assert tuple(reader.fieldnames) == CSV_COLUMNS  # the files are the same for every task
        rows = list(reader)
    assert [int(r["episode"]) for r in rows] == [1, 2, 3, 4]
    assert len(lines) == 4
    # the window across the resume holds both outcomes, so a window without the earlier rows would differ
    assert {r["outcome"] for r in rows[:2]} == {"collision", "timeout"}, rows
    for i, (line, row) in enumerate(zip(lines, rows)):
        assert line.startswith(f"ep {i + 1}/") and "goal" not in line, line  # no goals, no goal rate
        assert f" {row['outcome']} steps {row['steps']} distance " in line, line
        distance = float(line.split(" distance ")[1].split("m ")[0])
        assert 0.0 <= distance <= int(row["steps"]) * 0.26 * 0.2 + 0.05, line
        assert " explored " in line and line.split(" explored ")[1].split()[0].endswith("/40"), line
        # over the last 3 episodes, the resumed run's too (from the CSV rows it keeps)
        window = rows[max(0, i - 2):i + 1]
        free = sum(r["outcome"] != "collision" for r in window) / len(window)
        assert f" collision_free_rate {free:.2f} " in line, line
