"""The fast training paths: `train --fast` (batched_q) and `train_multi` (K seeds in one process), and that the
default training is what it was before them."""
import csv
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from turtlebot3_dqn import train as train_cli
from turtlebot3_dqn.learning import multi_seed as train_multi
from turtlebot3_dqn.learning.agent import Agent
from turtlebot3_dqn.learning.batched_q import fast_path_refusal
from turtlebot3_dqn.learning.checkpoint import load_checkpoint
from turtlebot3_dqn.learning.fast_agent import FastAgent
from turtlebot3_dqn.tasks.preset import load_task

torch.set_num_threads(1)
DATA = Path(__file__).parent / "data"
STAGE_1 = ["--stage", "1", "--algo", "d3qn", "--noise-seeding", "fixed", "--quiet", "--no-tensorboard"]


def first_columns(path, n=8):
    with open(path, newline="") as f:
        return [row[:n] for row in csv.reader(f)]


def fill(agents, n=300):
    rng = np.random.default_rng(1)
    for _ in range(n):
        t = (rng.random(26).astype(np.float32), int(rng.integers(5)), float(rng.normal()),
             rng.random(26).astype(np.float32), bool(rng.random() < 0.1))
        for a in agents:
            a.remember(*t)


@pytest.mark.parametrize("algo,optimizer,more", [
    ("d3qn", "rmsprop", {}), ("dqn", "rmsprop", {}), ("d3qn", "adam", {}), ("d2qn", "sgd", {}),
    ("dueling_dqn", "rmsprop", {"network.activation": "elu", "network.dueling.aggregation": "sum"}),
    # seed 004's Table I shape: a trunk, then a hidden layer in each head (here of unequal widths)
    ("dueling_dqn", "rmsprop", {"network.dueling.trunk": [32], "network.dueling.value": [16],
                                "network.dueling.advantage": [24], "network.dueling.aggregation": "sum"}),
    ("d3qn", "adam", {"network.dueling.trunk": [32, 32], "network.dueling.value": [8],
                      "network.dueling.advantage": [8], "network.activation": "elu"})])
def test_fast_update_is_the_autograd_update(algo, optimizer, more):
    """Without dropout (the only randomness that differs) the hand-written update follows autograd + torch.optim
    to float rounding, before and after the switch to the target network."""
    task = load_task("stage_1", {"network.dropout": 0, "learning.optimizer.name": optimizer,
                                 "learning.optimizer.momentum": 0.9, **more})
    ref, fast = Agent(task, algo, 0), FastAgent(task, algo, 0)
    fill([ref, fast])
    for step in (0, 3000):
        ref.global_step = fast.global_step = step
        for _ in range(5):
            ref.train_step()
            fast.train_step()
        fast.update_target()
        ref.update_target()
    for (name, p), q in zip(ref.online.state_dict().items(), fast.online.state_dict().values()):
        assert torch.allclose(p, q, rtol=0, atol=1e-6), name
    assert ref.last_loss == pytest.approx(fast.last_loss, rel=1e-5)


def test_default_training_is_unchanged(tmp_path):
    """The first 10 episodes of the default stage-1 D3QN training, as the code before the fast paths wrote them
    (re-made with that code, commit b74a525, under the AVX2 kernels that turtlebot3_dqn/__init__.py pins: a file
    made with other kernels parts from it in max_q's fourth digit)."""
    assert torch.backends.cpu.get_cpu_capability() == "AVX2"
    assert train_cli.main([*STAGE_1, "--seed", "0", "--episodes", "10", "--save-every", "0",
                           "--save-dir", str(tmp_path)]) == 0
    assert first_columns(tmp_path / "training.csv") == first_columns(DATA / "train_default_stage1_d3qn_seed0_10ep.csv")
    assert "fast" not in json.loads((tmp_path / "stage_1_10.json").read_text())


def test_fast_training_checkpoint_loads_and_runs(tmp_path):
    assert train_cli.main([*STAGE_1, "--seed", "0", "--episodes", "3", "--save-every", "2", "--fast",
                           "--save-dir", str(tmp_path)]) == 0
    rows = first_columns(tmp_path / "training.csv")
    assert len(rows) == 4
    meta = json.loads((tmp_path / "stage_1_3.json").read_text())
    assert meta["fast"] is True and meta["episode"] == 3 and "--fast" in meta["training_command"]
    agent, _ = load_checkpoint(tmp_path / "stage_1_3.pt")
    assert type(agent) is Agent and 0 <= agent.greedy_action(np.zeros(26)) < 5
    # the saved tensors are the network's own (not views of the batched storage)
    state = torch.load(tmp_path / "stage_1_3.pt", weights_only=True)
    assert all(t.untyped_storage().nbytes() == t.numel() * 4 for t in state.values())


def test_train_multi_is_reproducible_and_writes_normal_save_dirs(tmp_path):
    args = [*STAGE_1, "--seeds", "0", "1", "--episodes", "3", "--save-every", "2"]
    for run in ("a", "b"):
        assert train_multi.main([*args, "--save-dir", str(tmp_path / run)]) == 0
    for seed in (0, 1):
        a, b = tmp_path / "a" / f"seed_{seed}", tmp_path / "b" / f"seed_{seed}"
        assert {p.name for p in a.iterdir()} >= {"training.csv", "stage_1_2.pt", "stage_1_2.json", "stage_1_3.pt",
                                                 "stage_1_3.json", "stage_1_latest.pt", "stage_1_latest.json"}
        assert first_columns(a / "training.csv") == first_columns(b / "training.csv")
        assert len(first_columns(a / "training.csv")) == 4
        assert (a / "stage_1_3.pt").read_bytes() == (b / "stage_1_3.pt").read_bytes()
        agent, meta = load_checkpoint(a / "stage_1_3.pt")
        assert meta["seed"] == seed and meta["fast"] is True and meta["trainer"] == "train_multi"
        assert 0 <= agent.greedy_action(np.zeros(26)) < 5
    # a seed's numbers do not depend on the other seeds: seed 0 of K = 2 is `train --fast --seed 0`
    assert train_cli.main([*STAGE_1, "--seed", "0", "--episodes", "3", "--save-every", "0", "--fast",
                           "--save-dir", str(tmp_path / "fast")]) == 0
    assert first_columns(tmp_path / "fast" / "training.csv") == first_columns(tmp_path / "a/seed_0/training.csv")
    assert (tmp_path / "fast/stage_1_3.pt").read_bytes() == (tmp_path / "a/seed_0/stage_1_3.pt").read_bytes()


def test_fast_path_refuses_what_it_does_not_implement():
    with pytest.raises(ValueError, match="extra_terminal_rows"):
        FastAgent(load_task("stage_1", {"learning.extra_terminal_rows": True}), "d3qn", 0)
    # what a spec checks before any trial starts: the same refusals, as text
    assert "extra_terminal_rows" in fast_path_refusal(load_task("stage_1", {"learning.extra_terminal_rows": True}),
                                                      "dqn")
    assert fast_path_refusal(load_task("seed004"), "dueling_dqn") is None
    with pytest.raises(ValueError, match="one each, got 2 in the value head and 1 in the advantage head"):
        FastAgent(load_task("seed004", {"network.dueling.value": [64, 32]}), "dueling_dqn", 0)
    with pytest.raises(ValueError, match="one each, got 1 in the value head and 0 in the advantage head"):
        FastAgent(load_task("stage_1", {"network.dueling.value": [16]}), "d3qn", 0)


def test_hidden_dueling_heads_keep_their_blocks_and_own_parameters():
    """With a hidden layer in each dueling head, V reads only the value head's hidden units and A only the
    advantage head's: after updates with dropout, the flat block layer's off-block entries are still exactly zero,
    and the agent's modules (what checkpoints save) hold the live weights."""
    task = load_task("seed004", {"network.dropout": 0.2, "network.dueling.value": [48]})  # 128 -> 48 + 64 units
    fast = FastAgent(task, "dueling_dqn", 3)
    rng = np.random.default_rng(2)
    for _ in range(200):
        fast.remember(rng.random(39).astype(np.float32), int(rng.integers(7)), float(rng.normal()),
                      rng.random(39).astype(np.float32), bool(rng.random() < 0.1))
    before = {k: v.clone() for k, v in fast.online.state_dict().items()}
    for _ in range(20):
        fast.train_step()
    net = fast.networks
    w = net.views.layers[-1][0][0]
    assert w.shape == (8, 112)
    assert torch.count_nonzero(w[:1, 48:]) == 0 and torch.count_nonzero(w[1:, :48]) == 0
    assert torch.equal(w[:1, :48], fast.online.value[2].weight) and torch.equal(w[1:, 48:],
                                                                                 fast.online.advantage[2].weight)
    after = fast.online.state_dict()
    assert all(not torch.equal(before[k], after[k]) for k in after), "every layer learns"
    x = torch.as_tensor(rng.random((1, 39)).astype(np.float32))
    fast.online.eval()
    assert np.allclose(net.q_rows(x.numpy()), fast.online(x).detach().numpy(), atol=1e-6)


def test_adam_lanes_at_different_steps_each_keep_their_own_bias_correction():
    """train_multi's seeds may start learning at different ticks (a goal ends one seed's episode sooner, a resume):
    an Adam update of networks at different step counts gives each network exactly the numbers it gets alone (the
    ROS 2 branch's preset, Adam, stopped a search with "Adam's bias correction needs the networks of one update at
    the same step")."""
    task = load_task("stage_1", {"network.dropout": 0, "learning.optimizer.name": "adam"})
    pair = FastAgent.group(task, "d2qn", [0, 1])
    alone = [FastAgent(task, "d2qn", 0), FastAgent(task, "d2qn", 1)]
    fill(pair + alone)
    batches = {}
    for a in pair + alone:
        a.global_step = 3000

    def batch(agent, key):  # the same minibatch for a network and its twin
        if key not in batches:
            batches[key] = agent.minibatch()
        return batches[key]
    nets = pair[0].networks
    for i in range(3):  # seed 0 alone learns for 3 updates first
        b, t = batch(pair[0], ("s0", i))
        nets.update([b], [t], [0])
        alone[0].networks.update([b], [t])
    for i in range(4):  # then both, at steps 4.. and 1..
        b0, t0 = batch(pair[0], ("s0", 3 + i))
        b1, t1 = batch(pair[1], ("s1", i))
        nets.update([b0, b1], [t0, t1])
        alone[0].networks.update([b0], [t0])
        alone[1].networks.update([b1], [t1])
    assert list(nets.steps) == [7, 4]
    for k in (0, 1):
        for (name, p), q in zip(pair[k].online.state_dict().items(), alone[k].online.state_dict().values()):
            assert torch.equal(p, q), (k, name)
