"""A resumed training is the uninterrupted one, bit for bit: `train` to 3 episodes then `--resume` to 6 writes the
rows and weights of a straight 6-episode run (stages 1 and 3, D2QN and D3QN, default and --fast, a goal-ends-episode
list-sampler task and a wander task with exploration points); an interrupt mid-episode saves the last episode as it
ended; a sweep killed mid-trial and restarted gets the uninterrupted sweep's result. Checkpoints without a training
state resume as before, with a warning."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from tb3_sim_bullet.harness import WORKSPACE
from turtlebot3_dqn import train as train_cli
from turtlebot3_dqn.envs.inprocess import make_env
from turtlebot3_dqn.learning.config import TRAIN_OPTIONS, config_of_args, task_of_args
from turtlebot3_dqn.learning.replay import ReplayBuffer
from turtlebot3_dqn.learning.train_loop import make_agent, train

torch.set_num_threads(1)
QUIET = ["--no-tensorboard", "--quiet"]
NOT_THE_SAME = "not the run an uninterrupted training would have made"


def rows(save: Path) -> list:
    """training.csv's rows without wall_seconds."""
    return [line.split(",")[:8] for line in (save / "training.csv").read_text().splitlines()]


def files(save: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(save.glob("*.pt"))}


def assert_same_training(a: Path, b: Path) -> None:
    """The same rows (all but wall_seconds), checkpoint names and checkpoint bytes, training state included."""
    assert rows(a) == rows(b)
    fa, fb = files(a), files(b)
    assert sorted(fa) == sorted(fb)
    for name in fa:
        assert fa[name] == fb[name], name


def trained(save: Path, args: list, episodes: int, *more) -> None:
    assert train_cli.main([*args, *QUIET, "--episodes", str(episodes), "--save-dir", str(save), *more]) == 0


CASES = [(f"stage_{stage}", algo, fast) for stage in (1, 3) for algo in ("d2qn", "d3qn") for fast in (False, True)]
CASES += [("seed004", "d3qn", False), ("seed003_case3", "d3qn", True)]


@pytest.mark.parametrize("preset,algo,fast", CASES)
def test_three_episodes_and_a_resume_to_six_are_six_straight(preset, algo, fast, tmp_path, capsys):
    """seed004: the list sampler draws a goal at every reset (the goal ends the episode); seed003_case3: a wander
    task with exploration points. Lidar noise per reset (the default), so the simulator's reset count matters."""
    args = ["--preset", preset, "--algo", algo, "--seed", "4", "--save-every", "3", *(["--fast"] if fast else [])]
    straight, resumed = tmp_path / "straight", tmp_path / "resumed"
    trained(straight, args, 6)
    trained(resumed, args, 3)
    latest = resumed / f"{preset}_latest.pt"
    assert (resumed / f"{preset}_latest.state.pt").is_file() and not (resumed / f"{preset}_3.state.pt").exists()
    capsys.readouterr()
    trained(resumed, args, 6, "--resume", str(latest))
    assert "warning" not in capsys.readouterr().err
    assert "--resume" in json.loads((resumed / f"{preset}_6.json").read_text())["training_command"]
    assert_same_training(straight, resumed)


def interrupted(save: Path, argv: list, episode: int, step: int):
    """train() of `argv` (train.py's flags) stopped by a KeyboardInterrupt (what Ctrl-C raises) at step `step` of
    episode `episode`, after that step's update."""
    a = train_cli.parse_args([*argv, "--save-dir", str(save)])
    task = task_of_args(a, a.extra_terminal_rows)
    cfg = config_of_args(a, task, TRAIN_OPTIONS, "python -m turtlebot3_dqn.train (interrupted)")
    agent, first = make_agent(cfg)
    env = make_env(task, seed=cfg.seed, noise_seeding=cfg.noise_seeding)
    where = {"episode": first, "step": 0}

    def on_episode(score, max_q):
        where["episode"], where["step"] = where["episode"] + 1, 0

    def on_step(action, score, reward):
        where["step"] += 1
        if (where["episode"], where["step"]) == (episode, step):
            raise KeyboardInterrupt
    try:
        return train(env, agent, cfg, first, log=lambda m: None, on_step=on_step, on_episode=on_episode)
    finally:
        env.backend.close()


@pytest.mark.parametrize("fast", [False, True])
def test_an_interrupt_mid_episode_saves_the_episode_as_it_ended_and_resumes_as_if_not_stopped(fast, tmp_path):
    args = ["--stage", "1", "--algo", "d3qn", "--seed", "4", "--save-every", "0", *QUIET, *(["--fast"] * fast)]
    stopped = tmp_path / "stopped"
    result = interrupted(stopped, [*args, "--episodes", "6"], episode=4, step=20)
    assert result.stopped == "interrupted" and result.last_episode == 3
    # the saved episode 3 is the one a training of exactly 3 episodes leaves: its updates, replay and generators
    # from episode 4's first 20 steps were undone
    three = tmp_path / "three"
    trained(three, args, 3)
    assert files(stopped) == files(three)
    meta = [json.loads((d / "stage_1_3.json").read_text()) for d in (stopped, three)]
    assert meta[0]["global_step"] == meta[1]["global_step"] and meta[0]["epsilon"] == meta[1]["epsilon"]
    straight = tmp_path / "straight"
    trained(straight, args, 6)
    trained(stopped, args, 6, "--resume", str(stopped / "stage_1_latest.pt"))
    assert rows(stopped) == rows(straight)
    assert (stopped / "stage_1_6.pt").read_bytes() == (straight / "stage_1_6.pt").read_bytes()


def test_without_a_training_state_resume_warns_and_a_corrupt_one_is_refused_by_name(tmp_path, capsys):
    save = tmp_path / "s"
    args = lambda seed: ["--stage", "1", "--algo", "d3qn", "--seed", str(seed), "--save-every", "1"]  # noqa: E731
    latest = str(save / "stage_1_latest.pt")
    trained(save, args(4), 2)
    capsys.readouterr()
    # an <episode> checkpoint has no training state: resumed as before, and said so
    trained(save, args(4), 3, "--resume", str(save / "stage_1_1.pt"))
    err = capsys.readouterr().err
    assert "stage_1_1.pt: it has no training state (no stage_1_1.state.pt" in err and NOT_THE_SAME in err
    # another seed than the state's
    trained(save, args(5), 4, "--resume", latest)
    err = capsys.readouterr().err
    assert "its training state is of seed 4, and this training has seed 5" in err and NOT_THE_SAME in err
    # a state of another save (the .json is of episode 4, the state made to look like episode 3's)
    state = save / "stage_1_latest.state.pt"
    old = torch.load(state, weights_only=True)
    torch.save({**old, "episode": 3}, state)
    trained(save, args(5), 5, "--resume", latest)
    assert "is of episode 3 (global step" in capsys.readouterr().err
    state.write_bytes(b"not a training state")
    before = files(save)
    assert train_cli.main([*args(5), *QUIET, "--episodes", "6", "--save-dir", str(save), "--resume", latest]) == 2
    err = capsys.readouterr().err
    assert f"error: corrupt training state {state}: " in err and "delete it to resume without it" in err
    assert files(save) == before


def test_the_training_state_is_plain_data_and_only_in_the_latest_checkpoint(tmp_path):
    save = tmp_path / "s"
    trained(save, ["--stage", "1", "--algo", "d2qn", "--seed", "0", "--save-every", "1"], 2)
    assert sorted(p.name for p in save.glob("*.state.pt")) == ["stage_1_latest.state.pt"]
    state = torch.load(save / "stage_1_latest.state.pt", weights_only=True)
    memory = state["memory"]
    steps = sum(int(r[4]) for r in rows(save)[1:])
    assert memory["size"] == steps == len(memory["states"]) and memory["states"].dtype == torch.float32
    assert state["episode"] == 2 and state["agent"]["global_step"] == steps - 2
    assert state["env"]["backend"] == {"resets": 3}  # the constructor's reset and one per episode
    assert [r[0] for r in state["run"]["window"]] == [int(r[5]) for r in rows(save)[1:]]


def test_replay_rewind_undoes_the_rows_a_full_ring_overwrote():
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(3, capacity=5, initial=2)

    def put(n):
        for _ in range(n):
            buf.append(rng.random(3), int(rng.integers(5)), float(rng.normal()), rng.random(3), bool(rng.random() < .5))
    put(7)  # full and wrapped
    buf.mark()
    before = buf.snapshot()
    put(8)  # more than the capacity: every row written over, some twice
    assert not torch.equal(buf.snapshot()["states"], before["states"])
    buf.rewind()
    after = buf.snapshot()
    assert after.keys() == before.keys()
    for k, v in before.items():
        assert torch.equal(after[k], v) if isinstance(v, torch.Tensor) else after[k] == v, k
    fresh = ReplayBuffer(3, capacity=5, initial=2)
    fresh.load(before)
    assert all(torch.equal(fresh.snapshot()[k], v) for k, v in before.items() if isinstance(v, torch.Tensor))


SWEEP = """\
name: resume
presets: [stage_1]
algorithms: [d3qn]
seeds: [4]
episodes: 16
save_every: 5
select: last
test_goals: 2
out: {out}
"""


def sweep(spec: Path, **kw):
    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen"}
    return subprocess.Popen([sys.executable, "-m", "tb3_studies.sweep", str(spec), "--runner", "local", "--jobs",
                             "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=WORKSPACE, env=env,
                            **kw)


def test_a_sweep_killed_mid_trial_and_restarted_has_the_uninterrupted_result(tmp_path):
    """The sweep's trials resume their training through train --resume (trial.train_step): Ctrl-C stops the trial
    (SIGTERM: it saves its last finished episode), the restart resumes it, and its training, chosen checkpoint and
    test run are the uninterrupted sweep's."""
    results = {}
    for kind in ("straight", "killed"):
        out = tmp_path / kind
        spec = tmp_path / f"{kind}.yaml"
        spec.write_text(SWEEP.format(out=out))
        if kind == "killed":
            proc = sweep(spec)
            csv = out / "stage_1-d3qn_s4" / "train" / "training.csv"
            deadline = time.monotonic() + 300
            try:
                while not (csv.exists() and len(csv.read_text().splitlines()) > 7):  # 7 episodes done
                    assert proc.poll() is None, proc.communicate()
                    assert time.monotonic() < deadline, "no 7 episodes within 300 s"
                    time.sleep(0.05)
                proc.send_signal(signal.SIGINT)
                out_text, err = proc.communicate(timeout=120)
            finally:
                if proc.poll() is None:
                    proc.kill()
            assert proc.returncode == 130, out_text + err
            meta = json.loads((csv.parent / "stage_1_latest.json").read_text())
            assert 7 <= meta["episode"] < 16, "the trial should have been stopped mid-training"
        proc = sweep(spec)
        out_text, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, out_text + err
        trial = out / "stage_1-d3qn_s4"
        log = (trial / "trial.log").read_text()
        assert NOT_THE_SAME not in log
        if kind == "killed":
            assert f"--resume {trial / 'train' / 'stage_1_latest.pt'}" in log
        result = json.loads((trial / "result.json").read_text())
        results[kind] = (trial, result)
    (a, ra), (b, rb) = results["straight"], results["killed"]
    assert rows(a / "train") == rows(b / "train")
    fa, fb = files(a / "train"), files(b / "train")
    extra = f"stage_1_{meta['episode']}.pt"  # the interrupted training's save of its last finished episode
    assert sorted(fb) == sorted({*fa, extra}) and all(fa[name] == fb[name] for name in fa)
    assert ra["checkpoint"]["episode"] == rb["checkpoint"]["episode"] == 16 and ra["trained_to"] == rb["trained_to"]
    keys = ("success", "goals", "collisions", "timeouts", "episodes", "goals_sha256")
    assert {k: ra["test"][k] for k in keys} == {k: rb["test"][k] for k in keys}
    episodes = [[line.split() for line in (t / "eval" / "episodes.txt").read_text().splitlines()
                 if line and not line.startswith("#")] for t in (a, b)]
    assert episodes[0] == episodes[1] and len(episodes[0]) == 2
