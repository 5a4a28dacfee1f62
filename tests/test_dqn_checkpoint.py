"""Checkpoints: round trip, resume, and every bad input giving one clear error and no half-written files."""
import json

import numpy as np
import pytest
import torch

from turtlebot3_dqn.agent import Agent
from turtlebot3_dqn.checkpoint import CheckpointError, load_checkpoint, read_checkpoint, save_checkpoint
from turtlebot3_dqn.train_loop import TrainConfig, make_agent

torch.set_num_threads(1)


def trained_agent(algorithm="d3qn", size=26):
    agent = Agent(size, algorithm=algorithm, seed=4)
    rng = np.random.default_rng(0)
    for _ in range(64):
        agent.remember(rng.uniform(0, 3, size), int(rng.integers(5)), float(rng.normal()), rng.uniform(0, 3, size),
                       False)
    agent.train_step()
    agent.epsilon, agent.global_step = 0.4321, 2345
    return agent


@pytest.mark.parametrize("algorithm", ["dqn", "d2qn", "d3qn"])
def test_round_trip(tmp_path, algorithm):
    agent = trained_agent(algorithm)
    pt = save_checkpoint(agent, tmp_path / "stage_1_20", stage=1, episode=20, training_command="python -m x")
    assert pt == tmp_path / "stage_1_20.pt" and (tmp_path / "stage_1_20.json").is_file()
    meta = json.loads((tmp_path / "stage_1_20.json").read_text())
    for key in ("algorithm", "stage", "state_size", "action_size", "hidden", "dropout", "epsilon", "episode",
                "global_step", "seed", "training_command", "created"):
        assert key in meta
    assert (meta["algorithm"], meta["state_size"], meta["hidden"], meta["episode"]) == (algorithm, 26, [64, 64], 20)
    for path in (tmp_path / "stage_1_20", pt, tmp_path / "stage_1_20.json"):
        loaded, m = load_checkpoint(path, stage=1)
        assert loaded.algorithm == algorithm and loaded.epsilon == 0.4321 and loaded.global_step == 2345
        s = np.random.default_rng(1).uniform(0, 3, 26)
        assert np.array_equal(loaded.q_values(s), agent.q_values(s))
        assert all(torch.equal(a, b) for a, b in zip(loaded.target.state_dict().values(),
                                                     agent.online.state_dict().values()))
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]   # no temp files left


def test_resume_restores_weights_epsilon_episode(tmp_path):
    agent = trained_agent("d2qn")
    save_checkpoint(agent, tmp_path / "stage_1_30", 1, 30)
    resumed, first = make_agent(TrainConfig(stage=1, algorithm="d2qn", resume=str(tmp_path / "stage_1_30.pt")))
    assert first == 31 and resumed.epsilon == 0.4321 and resumed.global_step == 2345
    for a, b in zip(resumed.online.state_dict().values(), agent.online.state_dict().values()):
        assert torch.equal(a, b)


def test_stage_size_mismatch(tmp_path):
    save_checkpoint(trained_agent(size=26), tmp_path / "m", 1, 1)
    with pytest.raises(CheckpointError, match="state_size 26 .* does not match stage 2, whose state has 28"):
        load_checkpoint(tmp_path / "m", stage=2)
    with pytest.raises(CheckpointError, match="state_size"):
        make_agent(TrainConfig(stage=3, algorithm="d3qn", resume=str(tmp_path / "m.pt")))


def test_algorithm_mismatch_and_unknown(tmp_path):
    save_checkpoint(trained_agent("dqn"), tmp_path / "m", 1, 1)
    with pytest.raises(CheckpointError, match="checkpoint is 'dqn', asked for 'd3qn'"):
        make_agent(TrainConfig(stage=1, algorithm="d3qn", resume=str(tmp_path / "m")))
    meta = json.loads((tmp_path / "m.json").read_text())
    meta["algorithm"] = "rainbow"
    (tmp_path / "m.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="unknown algorithm 'rainbow'"):
        load_checkpoint(tmp_path / "m")


def test_missing_files(tmp_path):
    with pytest.raises(CheckpointError, match="does not exist"):
        load_checkpoint(tmp_path / "nothing.pt")
    save_checkpoint(trained_agent(), tmp_path / "m", 1, 1)
    (tmp_path / "m.json").unlink()
    with pytest.raises(CheckpointError, match=r"m\.json does not exist"):
        load_checkpoint(tmp_path / "m.pt")


def test_corrupt_weights_and_metadata(tmp_path):
    save_checkpoint(trained_agent(), tmp_path / "m", 1, 1)
    (tmp_path / "m.pt").write_bytes(b"\x80\x02garbage")
    with pytest.raises(CheckpointError, match="corrupt checkpoint weights"):
        load_checkpoint(tmp_path / "m")
    save_checkpoint(trained_agent(), tmp_path / "n", 1, 1)
    (tmp_path / "n.json").write_text("{not json")
    with pytest.raises(CheckpointError, match="corrupt checkpoint metadata"):
        load_checkpoint(tmp_path / "n")
    (tmp_path / "n.json").write_text("{}")
    with pytest.raises(CheckpointError, match="lacks algorithm"):
        load_checkpoint(tmp_path / "n")


def test_weights_of_another_network(tmp_path):
    save_checkpoint(trained_agent("dqn"), tmp_path / "m", 1, 1)
    meta = json.loads((tmp_path / "m.json").read_text())
    meta["algorithm"] = "d3qn"   # dueling keys missing from a plain state_dict
    (tmp_path / "m.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="does not fit a d3qn network"):
        read_checkpoint(tmp_path / "m")


def test_pickled_object_is_refused(tmp_path):
    save_checkpoint(trained_agent(), tmp_path / "m", 1, 1)
    torch.save({"x": object()}, tmp_path / "m.pt")   # weights_only=True refuses arbitrary objects
    with pytest.raises(CheckpointError, match="corrupt checkpoint weights"):
        read_checkpoint(tmp_path / "m")


def test_unwritable_save_dir(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(CheckpointError, match="not writable"):
        save_checkpoint(trained_agent(), blocker / "sub" / "m", 1, 1)


def test_failed_save_leaves_nothing(tmp_path, monkeypatch):
    agent = trained_agent()
    save_checkpoint(agent, tmp_path / "m", 1, 1)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}

    def boom(*a, **k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(torch, "save", boom)
    agent.epsilon = 0.1
    with pytest.raises(CheckpointError, match="No space left"):
        save_checkpoint(agent, tmp_path / "m", 1, 2)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before   # old checkpoint intact, no temp files
