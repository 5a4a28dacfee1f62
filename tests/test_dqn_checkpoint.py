"""Checkpoints: round trip, resume, and every bad input giving one clear error and no half-written files."""
import json

import numpy as np
import pytest
import torch

from turtlebot3_dqn.learning.agent import Agent
from turtlebot3_dqn.learning.checkpoint import CheckpointError, load_checkpoint, read_checkpoint, save_checkpoint
from turtlebot3_dqn.tasks.preset import load_task
from turtlebot3_dqn.learning.train_loop import TrainConfig, make_agent

torch.set_num_threads(1)


def trained_agent(algorithm="d3qn", task=load_task("stage_1")):
    agent = Agent(task, algorithm=algorithm, seed=4)
    size = agent.state_size
    rng = np.random.default_rng(0)
    for _ in range(64):
        agent.remember(rng.uniform(0, 3, size), int(rng.integers(5)), float(rng.normal()), rng.uniform(0, 3, size),
                       False)
    agent.train_step()
    agent.epsilon, agent.global_step = 0.4321, 2345
    return agent


@pytest.mark.parametrize("algorithm", ["dqn", "d2qn", "d3qn", "dueling_dqn"])
def test_round_trip(tmp_path, algorithm):
    agent = trained_agent(algorithm)
    pt = save_checkpoint(agent, tmp_path / "stage_1_20", episode=20, training_command="python -m x")
    assert pt == tmp_path / "stage_1_20.pt" and (tmp_path / "stage_1_20.json").is_file()
    meta = json.loads((tmp_path / "stage_1_20.json").read_text())
    for key in ("format", "algorithm", "preset", "stage", "state_size", "action_size", "epsilon", "episode",
                "global_step", "seed", "training_command", "created", "task"):
        assert key in meta
    assert meta["format"] == "turtlebot3_dqn/2"
    assert (meta["algorithm"], meta["preset"], meta["stage"], meta["state_size"], meta["episode"]) == (
        algorithm, "stage_1", 1, 26, 20)
    assert meta["task"] == load_task("stage_1").to_dict()   # the resolved task, network included
    assert meta["task"]["network"]["hidden"] == [64, 64] and meta["task"]["network"]["dropout"] == 0.2
    for path in (tmp_path / "stage_1_20", pt, tmp_path / "stage_1_20.json"):
        loaded, m = load_checkpoint(path, task=load_task("stage_1"))
        assert loaded.algorithm == algorithm and loaded.epsilon == 0.4321 and loaded.global_step == 2345
        assert loaded.task == agent.task and loaded.episodes_done == 20
        s = np.random.default_rng(1).uniform(0, 3, 26)
        assert np.array_equal(loaded.q_values(s), agent.q_values(s))
        assert all(torch.equal(a, b) for a, b in zip(loaded.target.state_dict().values(),
                                                     agent.online.state_dict().values()))
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]   # no temp files left


def test_resume_restores_weights_epsilon_episode(tmp_path):
    agent = trained_agent("d2qn")
    save_checkpoint(agent, tmp_path / "stage_1_30", 30)
    resumed, first = make_agent(TrainConfig(task=load_task("stage_1"), algorithm="d2qn", resume=str(tmp_path / "stage_1_30.pt")))
    assert first == 31 and resumed.epsilon == 0.4321 and resumed.global_step == 2345
    for a, b in zip(resumed.online.state_dict().values(), agent.online.state_dict().values()):
        assert torch.equal(a, b)


def test_task_size_mismatch(tmp_path):
    save_checkpoint(trained_agent(task=load_task("stage_1")), tmp_path / "m", 1)
    with pytest.raises(CheckpointError, match=r"made on task stage_1 \(26 state values, 5 actions\), which does not "
                                              r"fit task stage_2 \(28 state values"):
        load_checkpoint(tmp_path / "m", task=load_task("stage_2"))
    with pytest.raises(CheckpointError, match="does not fit task stage_3"):
        make_agent(TrainConfig(task=load_task("stage_3"), algorithm="d3qn", resume=str(tmp_path / "m.pt")))
    with pytest.raises(TypeError, match=r"read_checkpoint: task must be a resolved Task \(tasks\.preset\.load_task"):
        load_checkpoint(tmp_path / "m", task="stage_2")   # a name is resolved where it comes in, not here


def test_loaded_agent_keeps_its_own_task(tmp_path):
    """A model runs with the task it was trained on: a fitting task asked for does not replace the recorded one."""
    own = load_task("stage_2", overrides={"reward.collision": -99.0})
    save_checkpoint(trained_agent(task=own), tmp_path / "m", 1)
    agent, meta = load_checkpoint(tmp_path / "m", task=load_task("stage_3"))   # same sizes: fits
    assert agent.task == own and agent.task.reward.collision == -99.0
    _meta, _sd, task = read_checkpoint(tmp_path / "m")
    assert task == own and meta["stage"] == 2 and meta["preset"] == "stage_2"


def test_recorded_task_contradicting_the_sizes_is_refused(tmp_path):
    save_checkpoint(trained_agent(), tmp_path / "m", 1)
    meta = json.loads((tmp_path / "m.json").read_text())
    meta["task"]["state"]["extras"] += ["obstacle_min_range"]   # 27 values, weights of 26
    (tmp_path / "m.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="task stage_1 contradicts state_size 26"):
        read_checkpoint(tmp_path / "m")
    meta["task"]["state"]["extras"] = ["heading", "speed"]
    (tmp_path / "m.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match=r"m\.json: task: .*state\.extras\[1\]: must be one of"):
        read_checkpoint(tmp_path / "m")


def test_algorithm_mismatch_and_unknown(tmp_path):
    save_checkpoint(trained_agent("dqn"), tmp_path / "m", 1)
    with pytest.raises(CheckpointError, match="checkpoint is 'dqn', asked for 'd3qn'"):
        make_agent(TrainConfig(task=load_task("stage_1"), algorithm="d3qn", resume=str(tmp_path / "m")))
    meta = json.loads((tmp_path / "m.json").read_text())
    meta["algorithm"] = "rainbow"
    (tmp_path / "m.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="unknown algorithm 'rainbow'"):
        load_checkpoint(tmp_path / "m")


def test_missing_files(tmp_path):
    with pytest.raises(CheckpointError, match="does not exist"):
        load_checkpoint(tmp_path / "nothing.pt")
    save_checkpoint(trained_agent(), tmp_path / "m", 1)
    (tmp_path / "m.json").unlink()
    with pytest.raises(CheckpointError, match=r"m\.json does not exist"):
        load_checkpoint(tmp_path / "m.pt")


def test_corrupt_weights_and_metadata(tmp_path):
    save_checkpoint(trained_agent(), tmp_path / "m", 1)
    (tmp_path / "m.pt").write_bytes(b"\x80\x02garbage")
    with pytest.raises(CheckpointError, match="corrupt checkpoint weights"):
        load_checkpoint(tmp_path / "m")
    save_checkpoint(trained_agent(), tmp_path / "n", 1)
    (tmp_path / "n.json").write_text("{not json")
    with pytest.raises(CheckpointError, match="corrupt checkpoint metadata"):
        load_checkpoint(tmp_path / "n")
    (tmp_path / "n.json").write_text("{}")
    with pytest.raises(CheckpointError, match="lacks algorithm"):
        load_checkpoint(tmp_path / "n")


def test_weights_of_another_network(tmp_path):
    save_checkpoint(trained_agent("dqn"), tmp_path / "m", 1)
    meta = json.loads((tmp_path / "m.json").read_text())
    meta["algorithm"] = "d3qn"   # dueling keys missing from a plain state_dict
    (tmp_path / "m.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="does not fit the d3qn network of task stage_1"):
        read_checkpoint(tmp_path / "m")
    meta["algorithm"] = "dqn"
    meta["task"]["network"]["hidden"] = [32, 32]   # the recorded network is not the one of the weights
    (tmp_path / "m.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="does not fit the dqn network of task stage_1"):
        read_checkpoint(tmp_path / "m")


def test_pickled_object_is_refused(tmp_path):
    save_checkpoint(trained_agent(), tmp_path / "m", 1)
    torch.save({"x": object()}, tmp_path / "m.pt")   # weights_only=True refuses arbitrary objects
    with pytest.raises(CheckpointError, match=r"corrupt checkpoint weights .*m\.pt: refused by the tensors-only "
                       r"loader: Unsupported global: GLOBAL object was not an allowed global by default$") as e:
        read_checkpoint(tmp_path / "m")
    # torch's advice to load it with weights_only=False or to allowlist its globals (either would run the file's
    # code) is not passed on
    assert "weights_only" not in str(e.value) and "safe_globals" not in str(e.value) and "\n" not in str(e.value)


def test_unwritable_save_dir(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(CheckpointError, match="not writable"):
        save_checkpoint(trained_agent(), blocker / "sub" / "m", 1)


def test_failed_save_leaves_nothing(tmp_path, monkeypatch):
    agent = trained_agent()
    save_checkpoint(agent, tmp_path / "m", 1)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}

    def boom(*a, **k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(torch, "save", boom)
    agent.epsilon = 0.1
    with pytest.raises(CheckpointError, match="No space left"):
        save_checkpoint(agent, tmp_path / "m", 2)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before   # old checkpoint intact, no temp files
