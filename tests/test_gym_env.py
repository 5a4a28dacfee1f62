"""The Gymnasium environment (envs/gym_env.TB3NavEnv), its vector forms (envs/gym_vector, envs/sb3_vec) and the
Stable-Baselines3 example: the real simulator, real gymnasium and SB3 checkers, real training."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from turtlebot3_dqn.envs.gym_env import NAV_ID, STAGE_IDS, ResetNeeded, TB3NavEnv, observation_bounds
from turtlebot3_dqn.envs.gym_vector import TB3VectorEnv
from turtlebot3_dqn.envs.inprocess import make_env
from turtlebot3_dqn.envs.sb3_vec import sb3_vec_env
from turtlebot3_dqn.tasks.preset import load_task, preset_names

ROOT = Path(__file__).resolve().parents[1]
PRESETS = preset_names()
SHORT = {"termination.max_steps": 12}


def _no_warnings(fn, *args, **kw):
    """Run fn and return the warnings it raised (gymnasium's and SB3's checkers report problems as warnings)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fn(*args, **kw)
    return [f"{w.category.__name__}: {w.message}" for w in caught]


@pytest.mark.parametrize("preset", PRESETS)
def test_gymnasium_and_sb3_checkers_pass_for_every_preset(preset):
    env = gym.make(NAV_ID, preset=preset, render_mode="rgb_array").unwrapped  # with its spec: every check runs
    assert isinstance(env, TB3NavEnv) and env.spec is not None and not env.spec.nondeterministic
    try:
        assert _no_warnings(check_env, env) == []
        assert _no_warnings(sb3_check_env, env, warn=True) == []
        task = load_task(preset)
        assert env.observation_space.shape == (task.state_size,)
        assert env.action_space.n == task.action_size
    finally:
        env.close()


@pytest.mark.parametrize("preset", PRESETS)
def test_observations_stay_within_the_bounds_on_a_random_walk(preset):
    env = TB3NavEnv(preset, {"termination.max_steps": 60})
    rng = np.random.default_rng(1)
    low, high = env.observation_space.low, env.observation_space.high
    try:
        obs, _ = env.reset(seed=3)
        seen_low, seen_high = obs.copy(), obs.copy()
        for _ in range(240):
            assert env.observation_space.contains(obs), (np.flatnonzero((obs < low) | (obs > high)), obs)
            obs, _r, terminated, truncated, _info = env.step(int(rng.integers(env.action_space.n)))
            seen_low, seen_high = np.minimum(seen_low, obs), np.maximum(seen_high, obs)
            if terminated or truncated:
                assert env.observation_space.contains(obs)
                obs, _ = env.reset()
    finally:
        env.close()
    if env.task.state.kind == "beams":  # a beam that sees nothing reads as the upper bound itself
        assert seen_high[:env.task.lidar.beams].max() == high[0]


def test_bounds_follow_the_state_code():
    low, high, names = observation_bounds(load_task("stage_2"))
    assert names[:2] == ["beam_0", "beam_1"] and names[24:] == ["heading", "distance", "obstacle_min_range",
                                                               "obstacle_angle"]
    assert low[0] == float(np.float32(0.12)) and high[0] == 3.5
    assert (low[24], high[24]) == (-np.pi, np.pi)
    assert low[25] == 0.0 and 5.6 < high[25] < 5.8  # the 4 x 4 m arena's walls: a diagonal of about 5.7 m
    assert (low[26], high[26], low[27], high[27]) == (0.12, 3.5, 0.0, 23.0)
    low, high, names = observation_bounds(load_task("seed003_case1"))  # 8 sectors, clip 6.0 above range_max 3.5
    assert names == [f"sector_{i}" for i in range(8)] and set(high) == {6.0}


def test_ids_are_made_through_gymnasium_without_importing_the_package_first():
    code = ("import gymnasium as gym, sys\n"
            "assert 'turtlebot3_dqn' not in sys.modules\n"
            "env = gym.make('turtlebot3_dqn.envs.gym_env:tb3/Stage3-v0')\n"
            "obs, info = env.reset(seed=0)\n"
            "print(env.unwrapped.task.name, obs.shape[0], env.spec.id)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT,
                         env=dict(os.environ))
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[-3:] == ["stage_3", "28", "tb3/Stage3-v0"]


def test_registered_ids_and_the_preset_argument():
    assert set(STAGE_IDS) | {NAV_ID} <= set(gym.registry)
    env = gym.make(NAV_ID, preset="stage_3", overrides=SHORT)
    try:
        assert env.unwrapped.task.name == "stage_3" and env.unwrapped.task.termination.max_steps == 12
        obs, _ = env.reset(seed=0)
        assert obs.shape == (28,)
    finally:
        env.close()
    vec = gym.make_vec("tb3/Stage1-v0", num_envs=2)
    try:
        assert isinstance(vec, TB3VectorEnv) and vec.num_envs == 2
    finally:
        vec.close()


def _episodes(env: TB3NavEnv, seed: int, actions, episodes: int):
    """(obs, reward, terminated, truncated) of every reset and step of `episodes` episodes, as bytes."""
    out = []
    obs, info = env.reset(seed=seed)
    out.append((obs.tobytes(), info["goal"]))
    k = 0
    for _ in range(episodes):
        while True:
            obs, r, term, trunc, info = env.step(actions[k % len(actions)])
            k += 1
            out.append((obs.tobytes(), r, term, trunc, info["outcome"], info["pose"]))
            if term or trunc:
                break
        obs, info = env.reset()
        out.append((obs.tobytes(), info["goal"]))
    return out


def test_same_seed_same_episodes_bit_for_bit_and_other_seeds_differ():
    actions = [2, 2, 1, 2, 3, 0, 2, 4, 2, 2]
    env = TB3NavEnv("stage_3", {"termination.max_steps": 40})
    try:
        a = _episodes(env, 7, actions, 4)
        b = _episodes(env, 7, actions, 4)  # the same env, reseeded: rebuilt from the seed
        c = _episodes(env, 8, actions, 4)
    finally:
        env.close()
    fresh = TB3NavEnv("stage_3", {"termination.max_steps": 40})
    try:
        d = _episodes(fresh, 7, actions, 4)
    finally:
        fresh.close()
    assert a == b == d
    assert len(a) > 4 * 2 and a != c


def test_the_episodes_are_our_training_loops_env_bit_for_bit():
    """TB3NavEnv after reset(seed=s) is inprocess.make_env(task, seed=s) with its reset: the same states and
    rewards, across goals, collisions and resets."""
    task = load_task("stage_1")
    ours = make_env(task, seed=5, noise_seeding="per_reset")
    env = TB3NavEnv("stage_1")
    rng = np.random.default_rng(0)
    try:
        obs, _ = env.reset(seed=5)
        state = ours.reset()
        assert obs.tobytes() == state.tobytes()
        ends = 0
        for _ in range(400):
            a = int(rng.integers(5)) if rng.random() < 0.3 else 2
            obs, reward, terminated, truncated, _info = env.step(a)
            state, r, terminal = ours.step(a)
            assert (obs.tobytes(), reward, terminated) == (state.tobytes(), r, terminal)
            assert truncated == (ours.ended and not terminal)
            if ours.ended:
                ends += 1
                obs, _ = env.reset()
                assert obs.tobytes() == ours.reset().tobytes()
        assert ends >= 2
    finally:
        env.close()
        ours.backend.close()


def test_a_first_reset_without_a_seed_draws_one():
    env = TB3NavEnv("stage_1")
    try:
        env.reset()
        first = env.sim_seed
        assert isinstance(first, int)
        env.reset()
        assert env.sim_seed == first  # later resets go on with the same simulator
    finally:
        env.close()


def test_terminated_on_collision_not_on_a_respawned_goal():
    """Stage 1 straight ahead: through the first goal (0.6, 0), which respawns (not terminal), into the wall."""
    env = TB3NavEnv("stage_1")
    try:
        env.reset(seed=0)
        events = []
        while True:
            _obs, reward, terminated, truncated, info = env.step(2)
            events.append(info["event"])
            if terminated or truncated:
                break
        assert events.count("goal") >= 1 and events[-1] == "collision"
        assert (terminated, truncated, info["outcome"]) == (True, False, "collision")
        assert reward == -200.0 and info["goals_reached"] >= 1
        with pytest.raises(ResetNeeded, match="ended"):
            env.step(2)
    finally:
        env.close()


def test_terminated_on_a_goal_that_ends_the_episode():
    env = TB3NavEnv("stage_1", {"termination.goal_ends_episode": True})
    try:
        env.reset(seed=0)
        for _ in range(30):
            _obs, reward, terminated, truncated, info = env.step(2)
            if terminated or truncated:
                break
        assert (terminated, truncated, info["outcome"], info["goals_reached"]) == (True, False, "goal", 1)
        assert reward == 200.0
    finally:
        env.close()


def test_truncated_at_the_step_limit():
    env = TB3NavEnv("stage_1", {"termination.max_steps": 5})
    try:
        env.reset(seed=0)
        flags = [env.step(1)[2:4] for _ in range(5)]
        assert flags == [(False, False)] * 4 + [(False, True)]
        info = env._info()
        assert info["outcome"] == "timeout" and info["steps"] == 5
        assert info["sim_time"] == pytest.approx(1.0)
    finally:
        env.close()


def test_render_is_an_rgb_top_view_that_changes_when_the_robot_moves():
    env = TB3NavEnv("stage_3", render_mode="rgb_array", render_size=160)
    try:
        env.reset(seed=0)
        before = env.render()
        assert before.shape == (160, 160, 3) and before.dtype == np.uint8
        for _ in range(8):
            env.step(2)
        after = env.render()
        assert after.shape == before.shape and (before != after).any(axis=2).sum() > 20
        assert len(np.unique(after.reshape(-1, 3), axis=0)) >= 4  # floor, walls, goal, robot (and obstacles)
    finally:
        env.close()
    quiet = TB3NavEnv("stage_1")
    try:
        quiet.reset(seed=0)
        with pytest.warns(UserWarning, match="render_mode"):
            assert quiet.render() is None
    finally:
        quiet.close()


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_env_equals_sync_vector_env_of_tb3navenvs(mode):
    ours = TB3VectorEnv(3, "stage_2", SHORT, autoreset_mode=mode)
    ref = SyncVectorEnv([lambda: TB3NavEnv("stage_2", SHORT) for _ in range(3)], autoreset_mode=mode)
    assert ours.metadata["autoreset_mode"] == mode
    rng = np.random.default_rng(2)
    try:
        a, b = ours.reset(seed=11), ref.reset(seed=11)
        assert a[0].tobytes() == b[0].tobytes()
        ended = 0
        for _ in range(40):
            actions = rng.integers(0, 5, 3)
            a, b = ours.step(actions), ref.step(actions)
            for x, y in zip(a[:4], b[:4]):
                assert x.tobytes() == y.tobytes()
            assert sorted(a[4]) == sorted(b[4])
            if mode == AutoresetMode.SAME_STEP:
                for i in np.flatnonzero(a[4].get("_final_obs", [])):
                    assert a[4]["final_obs"][i].tobytes() == b[4]["final_obs"][i].tobytes()
            ended += int((a[2] | a[3]).sum())
        assert ended >= 6
    finally:
        ours.close()
        ref.close()


def test_vector_env_autoresets_next_step():
    venv = TB3VectorEnv(2, "stage_1", {"termination.max_steps": 3})
    try:
        first, _ = venv.reset(seed=0)
        for _ in range(3):
            obs, rewards, term, trunc, infos = venv.step(np.array([2, 2]))
        assert trunc.tolist() == [True, True] and term.tolist() == [False, False]
        assert list(infos["outcome"]) == ["timeout", "timeout"]
        obs, rewards, term, trunc, infos = venv.step(np.array([0, 4]))  # the reset step: actions ignored
        assert rewards.tolist() == [0.0, 0.0] and not term.any() and not trunc.any()
        assert list(infos["steps"]) == [0, 0]
        assert [tuple(p) for p in infos["pose"]] == [(0.0, 0.0, 0.0)] * 2  # back at the spawn pose
        obs, rewards, term, trunc, infos = venv.step(np.array([0, 4]))
        assert list(infos["steps"]) == [1, 1] and rewards[0] != 0.0
    finally:
        venv.close()


def test_sb3_vec_env_resets_in_the_step_and_marks_timeouts():
    venv = sb3_vec_env("stage_1", n_envs=2, seed=3, overrides={"termination.max_steps": 4})
    lone = TB3NavEnv("stage_1", {"termination.max_steps": 4})
    try:
        obs = venv.reset()
        assert obs.shape == (2, 26)
        assert obs[1].tobytes() == lone.reset(seed=4)[0].tobytes()  # env i is seeded seed + i
        for _ in range(4):
            obs, rewards, dones, infos = venv.step(np.array([2, 2]))
        assert dones.tolist() == [True, True]
        assert all(info["TimeLimit.truncated"] for info in infos)
        assert all(info["terminal_observation"].shape == (26,) for info in infos)
        assert infos[0]["episode"]["l"] == 4
    finally:
        venv.close()
        lone.close()


# ---- the SB3 example: one short training of stage 1, evaluated on the 99 test goals with our evaluation code

SB3_STEPS = 3000  # the smallest budget that reached >= 80 % in every seed tried was 2000 (docs/gym.md)


@pytest.fixture(scope="module")
def sb3_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sb3") / "stage1"
    res = subprocess.run([sys.executable, str(ROOT / "examples" / "sb3_dqn_stage1.py"), "--out", str(out),
                          "--steps", str(SB3_STEPS), "--seed", "0", "--quiet"],
                         capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    return out, res.stdout


def test_sb3_example_writes_a_valid_run_folder(sb3_run):
    from stable_baselines3 import DQN

    from tb3_eval_gui.run_reader import read_run
    from turtlebot3_dqn.runs.folder import sha256_of

    out, stdout = sb3_run
    zip_path = out / "sb3_dqn_stage_1.zip"
    run = read_run(out / "eval")
    info = json.loads((out / "eval" / "run.json").read_text())
    assert info["format"] == "tb3_run/1" and info["finished"] and info["label"] == "sb3_dqn"
    assert info["model"]["algorithm"] == "sb3_dqn" and info["model"]["sha256"] == sha256_of(zip_path)
    assert info["model"]["steps"] == SB3_STEPS and info["task"]["name"] == "stage_1" and info["stage"] == 1
    assert len(run.episodes) == 99 and run.warnings == []
    assert all((out / "eval" / f"{i}.txt").is_file() for i in range(99))
    rows = (out / "training.csv").read_text().splitlines()
    assert rows[0].startswith("episode,steps,total_steps") and len(rows) >= 3
    assert "summary: 99 episodes" in stdout
    model = DQN.load(zip_path, device="cpu")  # the saved model is SB3's own and loads back
    env = TB3NavEnv("stage_1")
    try:
        obs, _ = env.reset(seed=0)
        assert 0 <= int(model.predict(obs, deterministic=True)[0]) < 5
    finally:
        env.close()


def test_sb3_dqn_learns_stage_1_to_80_percent_in_3000_steps(sb3_run):
    out, _stdout = sb3_run
    outcomes = [line.split()[5] for line in (out / "eval" / "episodes.txt").read_text().splitlines()
                if line.strip() and not line.startswith("#")]
    assert len(outcomes) == 99
    assert outcomes.count("goal") / len(outcomes) >= 0.8, outcomes


def test_sb3_study_on_a_tiny_budget(tmp_path):
    goals = tmp_path / "goals.txt"
    goals.write_text("0.6 0.0\n-0.8 0.9\n")
    work = tmp_path / "study"
    cmd = [sys.executable, str(ROOT / "tools" / "sb3_study.py"), "--work", str(work), "--seeds", "0",
           "--episodes", "3", "--goals", str(goals), "--no-report"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    study = json.loads((work / "study.json").read_text())
    row = study["seeds"][0]
    steps = sum(int(line.split(",")[4]) for line in (work / "ours_s0" / "train" / "training.csv").read_text()
                .splitlines()[1:])
    assert row["steps"] == row["sb3_steps"] == steps > 0  # SB3 got as many env steps as ours took
    assert row["test_episodes"] == 2 and 0.0 <= row["ours_success"] <= 1.0 and 0.0 <= row["sb3_success"] <= 1.0
    for folder in (work / "ours_s0" / "eval", work / "sb3_s0" / "eval"):
        assert json.loads((folder / "run.json").read_text())["finished"]
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=ROOT)  # finished steps skipped
    assert again.returncode == 0 and "$ " not in again.stdout


def test_bench_gym_api_runs_and_reports_the_overhead(tmp_path):
    out = tmp_path / "gym_api.json"
    res = subprocess.run([sys.executable, str(ROOT / "bench" / "bench_gym_api.py"), "--steps", "300", "--rounds", "1",
                          "--out", str(out)], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    result = json.loads(out.read_text())
    assert result["same_episodes"] and set(result["us_per_step"]) == {"ours", "gym", "gym_make"}
    assert result["overhead_us_per_step"]["gym"] == pytest.approx(result["us_per_step"]["gym"]
                                                                 - result["us_per_step"]["ours"])


def test_the_examples_mse_loss_is_the_squared_td_error_of_the_batch():
    """`--loss mse` (MSEDQN): one update's loss is the mean squared TD error of its batch, Huber's is not (the batch
    is drawn with the same numpy and torch seeds for both, dropout off so that the forward passes are comparable)."""
    import importlib.util

    import torch
    spec = importlib.util.spec_from_file_location("sb3_example", ROOT / "examples" / "sb3_dqn_stage1.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    task = load_task("stage_1", {"network.dropout": 0.0})
    losses = {}
    for loss in ("mse", "huber"):
        venv = sb3_vec_env("stage_1", n_envs=1, seed=0, overrides={"network.dropout": 0.0})
        model = example.make_model(task, venv, 0, 0.3, 500, loss)
        assert type(model) is example.LOSSES[loss]
        model.learn(total_timesteps=300)  # fills the replay buffer (and trains, which the check below does not need)
        np.random.seed(0)
        batch = model.replay_buffer.sample(64)
        with torch.no_grad():
            nxt, _ = model.q_net_target(batch.next_observations).max(dim=1)
            target = batch.rewards + (1 - batch.dones) * model.gamma * nxt.reshape(-1, 1)
            q = torch.gather(model.q_net(batch.observations), 1, batch.actions.long())
            expected = float(torch.mean((q - target) ** 2))
        np.random.seed(0)
        model.train(gradient_steps=1, batch_size=64)
        losses[loss] = (model.logger.name_to_value["train/loss"], expected)
        venv.close()
    assert losses["mse"][0] == pytest.approx(losses["mse"][1], rel=1e-5)
    assert losses["huber"][0] != pytest.approx(losses["huber"][1], rel=1e-2)  # SB3's own loss is another one
