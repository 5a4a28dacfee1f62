"""Agents: network shape and init, Eq. 10, batched targets == the reference per-sample loop, D2QN/D3QN by hand."""
import math

import numpy as np
import pytest
import torch
from torch import nn

from turtlebot3_dqn.learning.agent import (ALGORITHMS, Agent, QNetwork, build_network, check_algorithm, reference_targets,
                                  training_batch)
from turtlebot3_dqn.tasks.preset import Network, load_task

torch.set_num_threads(1)


def test_network_shape_and_lecun_uniform_init():
    torch.manual_seed(0)
    net = build_network("dqn", 28)
    linears = [m for m in net.modules() if isinstance(m, nn.Linear)]
    assert [(m.in_features, m.out_features) for m in linears] == [(28, 64), (64, 64), (64, 5)]
    assert any(isinstance(m, nn.Dropout) and m.p == 0.2 for m in net.modules())
    for m in linears:
        limit = math.sqrt(3.0 / m.in_features)
        assert float(m.weight.detach().abs().max()) <= limit
        assert float(m.weight.detach().abs().max()) > 0.8 * limit   # uniform over the full range, not a smaller init
        assert float(m.bias.detach().abs().max()) == 0.0


def test_dueling_head_is_eq10():
    torch.manual_seed(0)
    net = build_network("d3qn", 26)
    assert net.dueling and net.value.out_features == 1 and net.advantage.out_features == 5
    net.eval()
    x = torch.randn(7, 26)
    h = net.trunk(x)
    v, a = net.value(h), net.advantage(h)
    assert torch.allclose(net(x), v + a - a.mean(dim=1, keepdim=True), atol=1e-6)
    with torch.no_grad():   # hand-made heads: V = 2, A = [1..5] -> Q = 2 + A - 3
        for layer in (net.value, net.advantage):
            layer.weight.zero_()
        net.value.bias.fill_(2.0)
        net.advantage.bias.copy_(torch.tensor([1.0, 2, 3, 4, 5]))
    assert torch.allclose(net(x), torch.tensor([0.0, 1, 2, 3, 4]).expand(7, 5))


def test_unknown_algorithm():
    with pytest.raises(ValueError, match="unknown algorithm 'ddpg'"):
        check_algorithm("ddpg")
    with pytest.raises(ValueError):
        Agent(load_task("stage_1"), algorithm="ddpg")
    assert set(ALGORITHMS) == {"dqn", "d2qn", "d3qn", "dueling_dqn"}


@pytest.mark.parametrize("stage,size", [(1, 26), (2, 28), (3, 28), (4, 28)])
def test_agent_sizes_come_from_the_task(stage, size):
    agent = Agent(load_task(f"stage_{stage}"), algorithm="dqn")
    assert (agent.state_size, agent.action_size) == (size, 5) and agent.task.stage == stage
    assert agent.online.trunk[0].in_features == size and agent.memory.states.shape[1] == size


def test_optimizer_and_hyperparameters():
    agent = Agent(load_task("stage_1"), algorithm="dqn")
    group = agent.optimizer.param_groups[0]
    assert isinstance(agent.optimizer, torch.optim.RMSprop)
    assert (group["lr"], group["alpha"], group["eps"]) == (0.00025, 0.9, 1e-6)
    c = agent.config
    assert (c.discount, c.batch_size, c.train_start, c.memory_size, c.target.online_until_step) == (
        0.99, 64, 64, 1_000_000, 2000)
    assert c.target.copy_every_episodes == 1 and c.extra_terminal_rows is False
    assert (agent.epsilon, c.epsilon.decay, c.epsilon.min) == (1.0, 0.99, 0.05)


@pytest.mark.parametrize("name,cls,key,value", [("adam", torch.optim.Adam, "betas", (0.9, 0.999)),
                                                ("sgd", torch.optim.SGD, "momentum", 0.0)])
def test_optimizer_from_the_task(name, cls, key, value):
    agent = Agent(load_task("stage_1", overrides={"learning.optimizer.name": name, "learning.optimizer.lr": 0.001}))
    group = agent.optimizer.param_groups[0]
    assert isinstance(agent.optimizer, cls) and group["lr"] == 0.001 and group[key] == value


def test_learning_settings_from_overrides():
    agent = Agent(load_task("stage_1", overrides={"learning.epsilon.start": 0.5, "learning.epsilon.min": 0.2,
                                                  "learning.epsilon.decay": 0.5, "learning.memory_size": 100}))
    assert agent.epsilon == 0.5 and agent.memory.states.shape[0] == 100
    agent.decay_epsilon()
    assert agent.epsilon == 0.25
    agent.decay_epsilon()
    assert agent.epsilon == 0.125   # decays while above min, then stays
    agent.decay_epsilon()
    assert agent.epsilon == 0.125


def test_network_from_the_task():
    net = QNetwork(26, 5, Network(hidden=(32, 16, 8), activation="elu", dropout=0.0))
    linears = [m for m in net.modules() if isinstance(m, nn.Linear)]
    assert [(m.in_features, m.out_features) for m in linears] == [(26, 32), (32, 16), (16, 8), (8, 5)]
    assert any(isinstance(m, nn.ELU) for m in net.modules())
    assert not any(isinstance(m, nn.Dropout) for m in net.modules())
    task = load_task("stage_1", overrides={"network.dueling.value": [16], "network.dueling.advantage": [16],
                                           "network.dueling.aggregation": "sum"})
    d = Agent(task, algorithm="dueling_dqn").online
    assert d.dueling and d.aggregation == "sum"
    value_layers = [(m.in_features, m.out_features) for m in d.value.modules() if isinstance(m, nn.Linear)]
    assert value_layers == [(64, 16), (16, 1)]
    d.eval()
    x = torch.randn(3, 26)
    h = d.trunk(x)
    assert torch.allclose(d(x), d.value(h) + d.advantage(h), atol=1e-6)   # seed 004 Eq. 5: V + A


def test_target_copy_every_n_episodes():
    agent = Agent(load_task("stage_1", overrides={"learning.target.copy_every_episodes": 2}), algorithm="dqn", seed=0)
    for _ in range(64):
        agent.remember(np.ones(26), 1, 5.0, np.ones(26), False)
    agent.train_step()
    same = lambda: all(torch.equal(a, b) for a, b in zip(agent.online.state_dict().values(),  # noqa: E731
                                                         agent.target.state_dict().values()))
    agent.end_episode()
    assert not same()
    agent.end_episode()
    assert same()


def test_online_network_values_next_states_until_the_task_step(monkeypatch):
    import turtlebot3_dqn.learning.agent as agent_mod
    agent = Agent(load_task("stage_1", overrides={"learning.target.online_until_step": 10}), algorithm="dqn", seed=0)
    used = []
    orig = agent_mod.training_batch
    monkeypatch.setattr(agent_mod, "training_batch", lambda online, evaluator, *a, **k: (
        used.append(evaluator is online), orig(online, evaluator, *a, **k))[1])
    for _ in range(64):
        agent.remember(np.ones(26), 1, 5.0, np.ones(26), False)
    for step in (10, 11):   # the online net while global_step <= online_until_step, then the target net
        agent.global_step = step
        agent.train_step()
    assert used == [True, False]


def test_epsilon_schedule():
    agent = Agent(load_task("stage_1"))
    for _ in range(299):
        agent.decay_epsilon()
    assert agent.epsilon == pytest.approx(0.99 ** 299) and agent.epsilon < 0.05
    eps = agent.epsilon
    agent.decay_epsilon()
    assert agent.epsilon == eps   # stays at 0.0495 once below the minimum


def test_greedy_action_is_deterministic_and_dropout_free():
    agent = Agent(load_task("stage_2"), algorithm="d3qn", seed=1)
    agent.epsilon = 1.0
    s = np.random.default_rng(0).normal(size=28)
    q = agent.q_values(s)
    for _ in range(20):
        assert agent.greedy_action(s) == int(np.argmax(q))
        assert np.array_equal(agent.q_values(s), q)
    assert agent.online.training   # q_values() restores train mode for the fits


def test_epsilon_greedy_explores_and_exploits():
    agent = Agent(load_task("stage_1"), seed=0)
    s = np.zeros(26)
    agent.epsilon = 0.0
    assert {agent.act(s) for _ in range(50)} == {int(np.argmax(agent.q_values(s)))}
    agent.epsilon = 1.0
    assert {agent.act(s) for _ in range(200)} == set(range(5))


def random_batch(n=64, size=26, seed=0, terminal_fraction=0.3):
    rng = np.random.default_rng(seed)
    return (rng.uniform(0, 3.5, (n, size)).astype(np.float32), rng.integers(0, 5, n),
            rng.normal(0, 50, n), rng.uniform(0, 3.5, (n, size)).astype(np.float32), rng.random(n) < terminal_fraction)


def predictor(net):
    net.eval()
    return lambda s: net(torch.as_tensor(np.asarray(s, np.float32)).unsqueeze(0))[0].detach().numpy()


@pytest.mark.parametrize("algorithm", ["dqn", "d2qn", "d3qn"])
@pytest.mark.parametrize("use_target", [False, True])
@pytest.mark.parametrize("extra_rows", [False, True])
def test_batched_targets_equal_reference_loop(algorithm, use_target, extra_rows):
    torch.manual_seed(3)
    online = build_network(algorithm, 26)
    target = build_network(algorithm, 26)   # different weights, as after some training
    batch = random_batch(seed=5)
    evaluator = target if use_target else online
    x, y = training_batch(online, evaluator, batch, algorithm, 0.99, extra_terminal_rows=extra_rows)
    with torch.no_grad():
        xr, yr = reference_targets(predictor(online), predictor(evaluator), batch, algorithm, 0.99,
                                   extra_terminal_rows=extra_rows)
    n_terminal = int(batch[4].sum())
    assert x.shape[0] == 64 + (n_terminal if extra_rows else 0)
    # the reference interleaves each terminal sample's extra row; the batched version appends them in order
    order = []
    extra = []
    i = 0
    for done in batch[4]:
        order.append(i)
        i += 1
        if done and extra_rows:
            extra.append(i)
            i += 1
    idx = order + extra
    assert np.allclose(x.numpy(), xr[idx], atol=1e-6)
    assert np.allclose(y.numpy(), yr[idx], rtol=1e-5, atol=1e-4)


class TableNet(nn.Module):
    """Q(s) = table[state id] for one-hot states: a hand-made network."""

    def __init__(self, table):
        super().__init__()
        self.table = torch.tensor(table, dtype=torch.float32)

    def forward(self, x):
        return x @ self.table


def hand_batch():
    # states are one-hot ids over 3 ids: s = id 0, s' = id 1 (non-terminal) / id 2 (terminal)
    eye = np.eye(3, dtype=np.float32)
    states = np.stack([eye[0], eye[0]])
    next_states = np.stack([eye[1], eye[2]])
    return states, np.array([3, 0]), np.array([10.0, -200.0]), next_states, np.array([False, True])


ONLINE = [[0.5, 0.1, 0.2, 0.3, 0.4],   # Q(s)
          [1.0, 5.0, 2.0, 0.0, 0.0],   # Q_online(s'): argmax = 1
          [9.0, 9.0, 9.0, 9.0, 9.0]]
TARGET = [[0.0] * 5,
          [10.0, 3.0, 7.0, 0.0, 0.0],  # Q_target(s'): max = 10, at the online argmax = 3
          [9.0] * 5]


@pytest.mark.parametrize("algorithm,expected", [("dqn", 10 + 0.99 * 10.0), ("d2qn", 10 + 0.99 * 3.0)])
def test_dqn_and_d2qn_targets_by_hand(algorithm, expected):
    x, y = training_batch(TableNet(ONLINE), TableNet(TARGET), hand_batch(), algorithm, 0.99)
    assert torch.allclose(y[0], torch.tensor([0.5, 0.1, 0.2, expected, 0.4]))
    assert torch.allclose(y[1], torch.tensor([-200.0, 0.1, 0.2, 0.3, 0.4]))   # terminal: y = r


def test_d2qn_with_online_evaluator_is_plain_max():
    online = TableNet(ONLINE)
    _, y = training_batch(online, online, hand_batch(), "d2qn", 0.99)
    assert float(y[0, 3]) == pytest.approx(10 + 0.99 * 5.0)


def test_d3qn_targets_by_hand():
    torch.manual_seed(0)
    online, target = build_network("d3qn", 3), build_network("d3qn", 3)
    with torch.no_grad():
        for net, v, a in ((online, 2.0, [1.0, 2, 3, 4, 5]), (target, 0.0, [5.0, 4, 3, 2, 1])):
            net.value.weight.zero_()
            net.advantage.weight.zero_()
            net.value.bias.fill_(v)
            net.advantage.bias.copy_(torch.tensor(a))
    # online Q = [0, 1, 2, 3, 4] everywhere (argmax 4); target Q = [2, 1, 0, -1, -2]
    _, y = training_batch(online, target, hand_batch(), "d3qn", 0.99)
    assert torch.allclose(y[0], torch.tensor([0.0, 1, 2, 10 + 0.99 * -2.0, 4]))
    assert torch.allclose(y[1], torch.tensor([-200.0, 1, 2, 3, 4]))
    _, y_dqn_rule = training_batch(online, target, hand_batch(), "dqn", 0.99)
    assert float(y_dqn_rule[0, 3]) == pytest.approx(10 + 0.99 * 2.0)


def test_train_step_fits_targets_and_target_switch():
    agent = Agent(load_task("stage_1"), algorithm="d2qn", seed=0)
    rng = np.random.default_rng(0)
    s = rng.uniform(0, 3, 26)
    for _ in range(64):
        agent.remember(s, 2, 1.0, s, True)   # Q(s, 2) -> 1
    q0 = agent.q_values(s)[2]
    losses = [agent.train_step() for _ in range(300)]
    assert losses[-1] < losses[0]
    assert abs(agent.q_values(s)[2] - 1.0) < abs(q0 - 1.0) / 2
    # before 64 transitions there is no update
    fresh = Agent(load_task("stage_1"), seed=0)
    fresh.remember(s, 0, 0.0, s, False)
    assert fresh.train_step() is None


def test_target_network_copied_at_episode_end():
    agent = Agent(load_task("stage_1"), algorithm="dqn", seed=0)
    for _ in range(64):
        agent.remember(np.ones(26), 1, 5.0, np.ones(26), False)
    agent.train_step()
    diff = [not torch.equal(a, b) for a, b in zip(agent.online.state_dict().values(), agent.target.state_dict().values())]
    assert any(diff)
    agent.end_episode()
    assert all(torch.equal(a, b) for a, b in zip(agent.online.state_dict().values(), agent.target.state_dict().values()))
    assert agent.epsilon == pytest.approx(0.99)


def test_extra_terminal_rows_makes_two_steps_when_more_than_64_rows():
    agent = Agent(load_task("stage_1", overrides={"learning.extra_terminal_rows": True}), seed=0)
    steps = []
    orig = agent.optimizer.step
    agent.optimizer.step = lambda *a, **k: (steps.append(1), orig(*a, **k))
    for i in range(64):
        agent.remember(np.full(26, i / 64), 0, -1.0, np.zeros(26), True)
    agent.train_step()
    assert len(steps) == 2   # 128 rows -> 64 + 64
    plain = Agent(load_task("stage_1"), seed=0)
    steps.clear()
    orig = plain.optimizer.step
    plain.optimizer.step = lambda *a, **k: (steps.append(1), orig(*a, **k))
    for i in range(64):
        plain.remember(np.full(26, i / 64), 0, -1.0, np.zeros(26), True)
    plain.train_step()
    assert len(steps) == 1   # off by default: 64 rows, one step
