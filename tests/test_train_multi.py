"""train_multi: many seeds of one or several algorithms in one process, each seed's files those of `train --fast`,
with the plateau stop, SIGTERM and --resume (a resumed run is the uninterrupted one, training states included)."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from turtlebot3_dqn import train as train_cli
from turtlebot3_dqn.learning import multi_seed

ROOT = Path(__file__).resolve().parents[1]
# a short stage-1 training whose seeds stop by the plateau rule at different episodes (epsilon at its floor after one
# episode, a one-episode goal-rate window, two episodes without a gain): the batch loses rows as it goes
QUICK = ["--stage", "1", "--noise-seeding", "fixed", "--no-tensorboard", "--set", "learning.epsilon.decay=0.5",
         "--set", "learning.epsilon.min=0.5", "--plateau", "2", "--success-window", "1", "--save-every", "2"]


def first_columns(path, n=8):
    return [line.split(",")[:n] for line in Path(path).read_text().splitlines()]


def checkpoints(folder):
    return sorted(p.name for p in Path(folder).glob("*.pt"))


def assert_same_training(a, b):
    """Same rows (all but wall_seconds) and byte-identical checkpoints, the same checkpoint names."""
    assert first_columns(a / "training.csv") == first_columns(b / "training.csv")
    assert checkpoints(a) == checkpoints(b)
    for name in checkpoints(a):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_seeds_parse_ranges_and_refuse_what_is_not_a_seed():
    assert multi_seed.parse_seeds(["0-3", "7", "9,10"]) == [0, 1, 2, 3, 7, 9, 10]
    for bad, says in (("-1", "'-1' is not a seed"), ("a", "'a' is not a seed"), ("5-2", "runs backwards"),
                      ("1-2 2", "each seed once")):
        with pytest.raises(ValueError, match=says):
            multi_seed.parse_seeds(bad.split())


def test_bad_algorithm_is_refused_by_name(capsys, tmp_path):
    with pytest.raises(SystemExit):
        multi_seed.parse_args(["--seeds", "0", "--algos", "d3qn", "ppo", "--save-dir", str(tmp_path)])
    assert "'ppo' is not one of" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_two_algorithms_with_early_stops_equal_train_fast_seed_by_seed(tmp_path):
    """d2qn and d3qn, seeds 0 and 1, in one process; the plateau stops the seeds at different episodes, so later
    updates run on part of each batch. Every seed's CSV and checkpoints are `train --fast` of that seed alone."""
    multi = tmp_path / "multi"
    assert multi_seed.main([*QUICK, "--algos", "d2qn", "d3qn", "--seeds", "0-1", "--episodes", "8", "--quiet",
                            "--save-dir", str(multi)]) == 0
    stops = set()
    for algo in ("d2qn", "d3qn"):
        for seed in (0, 1):
            alone = tmp_path / f"{algo}_{seed}"
            assert train_cli.main([*QUICK, "--fast", "--algo", algo, "--seed", str(seed), "--episodes", "8",
                                   "--quiet", "--save-dir", str(alone)]) == 0
            lane = multi / algo / f"seed_{seed}"
            assert_same_training(lane, alone)
            meta = json.loads((lane / "stage_1_latest.json").read_text())
            assert meta["trainer"] == "train_multi" and meta["algorithm"] == algo and meta["seed"] == seed
            assert meta["stopped"] == "plateau"
            stops.add(len(first_columns(lane / "training.csv")))
    assert len(stops) > 1, "the seeds should stop at different episodes (the partial-batch path)"


def _wait_for_rows(csv_path: Path, rows: int, proc, timeout: float = 600.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if csv_path.exists() and len(csv_path.read_text().splitlines()) > rows:
            return
        if proc.poll() is not None:
            raise AssertionError(f"train_multi ended early ({proc.returncode}): {proc.communicate()[1][-2000:]}")
        time.sleep(0.2)
    raise AssertionError(f"no {rows} rows in {csv_path} within {timeout} s")


def test_three_episodes_and_a_resume_to_six_are_six_straight(tmp_path):
    """Two algorithms x two seeds on stage 3 (its obstacles move), lidar noise per reset (the default, so each
    simulator's reset count matters): 3 episodes, then --resume to 6, is the straight 6-episode run seed by seed."""
    args = ["--stage", "3", "--algos", "d2qn", "d3qn", "--seeds", "0-1", "--save-every", "3", "--no-tensorboard",
            "--quiet"]
    straight, resumed = tmp_path / "straight", tmp_path / "resumed"
    assert multi_seed.main([*args, "--episodes", "6", "--save-dir", str(straight)]) == 0
    assert multi_seed.main([*args, "--episodes", "3", "--save-dir", str(resumed)]) == 0
    assert multi_seed.main([*args, "--episodes", "6", "--resume", "--save-dir", str(resumed)]) == 0
    for algo in ("d2qn", "d3qn"):
        for seed in (0, 1):
            lane = resumed / algo / f"seed_{seed}"
            assert "stage_3_latest.state.pt" in checkpoints(lane)
            assert_same_training(lane, straight / algo / f"seed_{seed}")


def test_a_resume_keeps_the_goal_rate_window_and_the_plateau_clock(tmp_path):
    """QUICK's seeds stop by the plateau rule after episode 2: resumed after it, they stop where the uninterrupted
    run's did (a fresh window and clock would stop them later)."""
    straight, resumed = tmp_path / "straight", tmp_path / "resumed"
    args = [*QUICK, "--algo", "d3qn", "--seeds", "0-1", "--quiet"]
    assert multi_seed.main([*args, "--episodes", "8", "--save-dir", str(straight)]) == 0
    assert multi_seed.main([*args, "--episodes", "2", "--save-dir", str(resumed)]) == 0
    assert multi_seed.main([*args, "--episodes", "8", "--resume", "--save-dir", str(resumed)]) == 0
    for seed in (0, 1):
        meta = json.loads((straight / f"seed_{seed}" / "stage_1_latest.json").read_text())
        assert meta["stopped"] == "plateau" and 2 < meta["episode"] < 8
        assert_same_training(resumed / f"seed_{seed}", straight / f"seed_{seed}")


def test_sigterm_keeps_every_seed_and_resume_goes_on_as_if_not_stopped(tmp_path):
    """--save-every 0: every seed saves its last finished episode at SIGTERM, rewound from the episode under way."""
    save = tmp_path / "m"
    cmd = [sys.executable, "-m", "turtlebot3_dqn.train_multi", "--stage", "1", "--algo", "d3qn", "--seeds", "0", "1",
           "--episodes", "400", "--save-every", "0", "--noise-seeding", "fixed", "--no-tensorboard", "--quiet",
           "--save-dir", str(save)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for_rows(save / "seed_1" / "training.csv", 3, proc)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "interrupted" in out and "--resume" in err
    for seed in (0, 1):
        lane = save / f"seed_{seed}"
        rows = first_columns(lane / "training.csv")
        meta = json.loads((lane / "stage_1_latest.json").read_text())
        assert meta["episode"] == int(rows[-1][0]), "the latest checkpoint is the CSV's last episode"
        assert (lane / f"stage_1_{meta['episode']}.pt").exists()
        assert not (lane / ".lock").exists() and not list(lane.glob(".*.tmp"))
    # the resumed seed 0 is `train --fast --resume` from the same checkpoint, and both are the uninterrupted run
    episode = json.loads((save / "seed_0" / "stage_1_latest.json").read_text())["episode"]
    alone = tmp_path / "alone"
    alone.mkdir()
    for name in ("training.csv", "stage_1_latest.pt", "stage_1_latest.json", "stage_1_latest.state.pt"):
        (alone / name).write_bytes((save / "seed_0" / name).read_bytes())
    last = episode + 2
    fast = ["--stage", "1", "--algo", "d3qn", "--seed", "0", "--fast", "--noise-seeding", "fixed", "--no-tensorboard",
            "--quiet", "--save-every", "1", "--episodes", str(last)]
    assert train_cli.main([*fast, "--resume", str(alone / "stage_1_latest.pt"), "--save-dir", str(alone)]) == 0
    assert multi_seed.main(["--stage", "1", "--algo", "d3qn", "--seeds", "0", "--episodes", str(last),
                            "--save-every", "1", "--noise-seeding", "fixed", "--no-tensorboard", "--quiet",
                            "--resume", "--save-dir", str(save)]) == 0
    straight = tmp_path / "straight"
    assert train_cli.main([*fast, "--save-dir", str(straight)]) == 0
    lane = save / "seed_0"
    for other in (alone, straight):
        assert first_columns(lane / "training.csv") == first_columns(other / "training.csv")
        assert (lane / f"stage_1_{last}.pt").read_bytes() == (other / f"stage_1_{last}.pt").read_bytes()
    assert int(first_columns(lane / "training.csv")[-1][0]) == last


def test_resume_leaves_stopped_seeds_and_refuses_a_missing_checkpoint(tmp_path, capsys):
    save = tmp_path / "m"
    assert multi_seed.main([*QUICK, "--algo", "d3qn", "--seeds", "0", "--episodes", "8", "--quiet",
                            "--save-dir", str(save)]) == 0
    before = {p.name: p.read_bytes() for p in (save / "seed_0").iterdir()}
    capsys.readouterr()
    assert multi_seed.main([*QUICK, "--algo", "d3qn", "--seeds", "0", "--episodes", "8", "--quiet", "--resume",
                            "--save-dir", str(save)]) == 0
    assert "stopped by plateau" in capsys.readouterr().out
    assert {p.name: p.read_bytes() for p in (save / "seed_0").iterdir()} == before
    assert multi_seed.main([*QUICK, "--algo", "d3qn", "--seeds", "0", "1", "--episodes", "8", "--quiet", "--resume",
                            "--save-dir", str(save)]) == 2
    err = capsys.readouterr().err
    assert "seed_1" in err and "does not exist" in err
    assert not (save / "seed_1").exists() or not any((save / "seed_1").iterdir())


def test_an_existing_training_is_refused_with_the_resume_hint(tmp_path, capsys):
    save = tmp_path / "m"
    args = ["--stage", "1", "--algo", "d3qn", "--seeds", "0", "--episodes", "1", "--no-tensorboard", "--quiet",
            "--save-dir", str(save)]
    assert multi_seed.main(args) == 0
    before = (save / "seed_0" / "training.csv").read_bytes()
    assert multi_seed.main(args) == 2
    err = capsys.readouterr().err
    assert "holds a training" in err and "--resume" in err
    assert (save / "seed_0" / "training.csv").read_bytes() == before
    assert os.path.exists(save / "seed_0" / "stage_1_latest.pt")
