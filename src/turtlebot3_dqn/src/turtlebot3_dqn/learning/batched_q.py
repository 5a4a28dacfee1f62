"""K Q-networks of the same shape stacked in one tensor, with a hand-written update: the fast training path.

The default update (agent.Agent.train_step) spends ~90 % of a training step in PyTorch's per-call overhead
(nn.Module calls, autograd graph, the optimiser's per-parameter loop) for a 64-64 MLP and a batch of 64. Here the
K networks' parameters live in one flat tensor, layer by layer (layer i's weights of all K networks are one
contiguous [K, out, in] block, then its biases [K, out]; each agent's nn.Module parameters are views of its slices,
so checkpoints, `greedy_action` and evaluation see the live weights), and one update for all K is ~70 batched
tensor ops: the forward passes with `baddbmm`, the MSE gradient written out by hand (ReLU/ELU, dropout, the
dueling aggregation), and the optimiser applied to the whole flat tensor at once.

The update rule is agent.py's: targets from the dropout-free online network (evaluator: online while global_step <=
online_until_step, then the target network), the online Q row with the taken action's entry replaced by y, full-row
MSE, one optimiser step with dropout on; RMSprop / Adam / SGD with torch's formulas (Adam's bias correction from
each network's own step count: train_multi's seeds may start learning at different ticks). The numbers are not bit-
identical to the autograd path (other summation orders: a ~1e-7 relative difference per update), which is why this
path is opt-in (`train --fast`, `train_multi`). Dropout masks come from one torch.Generator per network, seeded with
the agent's seed, and every op works slice by slice, so network k's numbers do not depend on K.
Dueling heads with one hidden layer each (seed 004's Table I) are two stacked layers: the heads' hidden layers side
by side as one layer [K, h_v + h_a, H], then V and A as one block layer [K, 1 + A, h_v + h_a] whose off-block
entries are zero and get a zero gradient (so every optimiser leaves them exactly zero).
Not supported (ValueError): more than one hidden layer in a dueling head, or hidden layers in one head only;
`extra_terminal_rows`.
"""
from __future__ import annotations

import numpy as np
import torch
from torch import nn

from turtlebot3_dqn.learning.agent import ALGORITHMS

DROPOUT_STREAM = 7  # the dropout generator of seed s is default_rng([s, 7]), apart from the agent's own rng
NO_EXTRA_TERMINAL_ROWS = "the fast path does not support learning.extra_terminal_rows"


def _linears(module: nn.Module) -> list:
    return [m for m in module.modules() if isinstance(m, nn.Linear)]


def _layout(net) -> tuple[list, list, list]:
    """(trunk Linear layers, the heads' hidden Linear layers, their output Linear layers); the dueling heads are value
    then advantage, each list used as one layer."""
    trunk = _linears(net.trunk)
    if not net.dueling:
        return trunk, [], [net.head]
    value, advantage = _linears(net.value), _linears(net.advantage)
    if len(value) != len(advantage) or len(value) > 2:
        raise ValueError(f"the fast path supports dueling heads with no hidden layer or one each, got "
                         f"{len(value) - 1} in the value head and {len(advantage) - 1} in the advantage head")
    if len(value) == 1:
        return trunk, [], value + advantage
    return trunk, [value[0], advantage[0]], [value[1], advantage[1]]


def fast_path_refusal(task, algorithm: str) -> str | None:
    """Why the fast path cannot train `algorithm` on `task`, or None when it can: what BatchedQNetworks would refuse
    of the network, found before a training starts (a plan of many trials checks it once, at its spec)."""
    from turtlebot3_dqn.learning.agent import build_network
    if task.learning.extra_terminal_rows:
        return NO_EXTRA_TERMINAL_ROWS
    try:
        _layout(build_network(algorithm, task.state_size, task.action_size, task.network))
    except ValueError as e:
        return str(e)
    return None


class _Views:
    """Per-layer views of a flat tensor of K networks in the layer-major layout: (W [K, out, in], b [K, out],
    W^T [K, in, out], b [K, 1, out]) (the transposed and unsqueezed views are made once: they stay views of the live,
    in-place-updated tensor)."""

    def __init__(self, flat: torch.Tensor, shapes: list, k: int):
        self.flat = flat
        # BatchedQNetworks._q_layer's cache: (W_q, W_q^T, b_q) and the version of `flat` it was made from
        self.q_layer: tuple[torch.Tensor, torch.Tensor, torch.Tensor] | None = None
        self.q_version: int | None = None
        self.layers, o = [], 0
        for out, inp in shapes:
            w = flat[o:o + k * out * inp].view(k, out, inp)
            o += k * out * inp
            b = flat[o:o + k * out].view(k, out)
            o += k * out
            self.layers.append((w, b, w.transpose(1, 2), b.unsqueeze(1)))

    def tensors(self):
        for w, b, _, _ in self.layers:
            yield w
            yield b


class BatchedQNetworks:
    """The online and target networks of K agents (agent.Agent, same task and algorithm) and their optimiser."""

    def __init__(self, agents):
        a0 = agents[0]
        c = a0.config
        if c.extra_terminal_rows:
            raise ValueError(NO_EXTRA_TERMINAL_ROWS)
        self.k = len(agents)
        self.double = ALGORITHMS[a0.algorithm][0] == "double"
        self.dueling = a0.online.dueling
        self.mean_aggregation = a0.online.aggregation != "sum"
        self.activation = a0.task.network.activation
        self.keep = 1.0 - a0.task.network.dropout
        self.discount = c.discount
        self.opt = c.optimizer
        trunk, hidden, heads = _layout(a0.online)
        self.shapes = [(m.out_features, m.in_features) for m in trunk]
        self.n_trunk = len(trunk)
        self.head_mask = None  # the block layer's 0/1 pattern: V reads the value hidden units only
        if hidden:  # the heads' hidden layers side by side, then the block layer
            self.shapes.append((sum(m.out_features for m in hidden), hidden[0].in_features))
            self.shapes.append((sum(h.out_features for h in heads), sum(h.in_features for h in heads)))
            self.head_mask = torch.zeros(self.shapes[-1])
            self.head_mask[:1, :hidden[0].out_features] = 1.0
            self.head_mask[1:, hidden[0].out_features:] = 1.0
        else:
            self.shapes.append((sum(h.out_features for h in heads), heads[0].in_features))
        self.size = sum(o * i + o for o, i in self.shapes)  # parameters per network
        self.params, self.target, self.grad = (torch.zeros(self.k * self.size) for _ in range(3))
        self.views = _Views(self.params, self.shapes, self.k)
        self.target_views = _Views(self.target, self.shapes, self.k)
        self.grad_views = _Views(self.grad, self.shapes, self.k)
        for row, agent in enumerate(agents):
            self._adopt(agent.online, self.views, row)
            self._adopt(agent.target, self.target_views, row)
        # dropout masks: a numpy generator per network (PCG64 is ~2x faster here than torch's CPU generator)
        self.generators = [np.random.default_rng([int(agent.seed), DROPOUT_STREAM]) for agent in agents]
        self.state = {name: torch.zeros_like(self.params) for name in ("square_avg", "exp_avg", "exp_avg_sq")}
        self.steps = np.zeros(self.k, np.int64)  # optimiser steps per network (Adam's bias correction)
        self.last_diff = None  # Q - target of the last update, [K', B, A] (the loss, on demand)
        self.last_lanes = None
        self.lane_cache: dict[int, torch.Tensor] = {}  # _lane_of's maps, by number of networks

    @staticmethod
    def _adopt(net: nn.Module, views: _Views, row: int) -> None:
        """Copy net's weights into network `row` of `views` and make its parameters views of them."""
        trunk, hidden, heads = _layout(net)
        groups = [[m] for m in trunk] + ([hidden] if hidden else []) + [heads]  # value then advantage rows
        for layer, (group, (w, b, _, _)) in enumerate(zip(groups, views.layers)):
            block = bool(hidden) and layer == len(groups) - 1  # V and A each read their own hidden units
            if block:
                w[row] = 0.0
            o = c = 0
            for m in group:
                n, cols = m.out_features, (slice(c, c + m.in_features) if block else slice(None))
                w[row, o:o + n, cols] = m.weight.detach()
                b[row, o:o + n] = m.bias.detach()
                m.weight.data, m.bias.data = w[row, o:o + n, cols], b[row, o:o + n]
                o += n
                c += m.in_features

    def _gather(self, views: _Views, idx) -> torch.Tensor:
        """A flat tensor of the networks `idx` (in the same layout) from `views`."""
        return torch.cat([t[idx].reshape(-1) for t in views.tensors()])

    def _scatter(self, views: _Views, idx, flat: torch.Tensor) -> None:
        for t, part in zip(views.tensors(), _Views(flat, self.shapes, len(idx)).tensors()):
            t[idx] = part

    # ---- a network's optimiser state (a resumed training's)
    def row_state(self, row: int) -> dict:
        """Copies of network `row`'s slices of the optimiser's running averages, its step count and its dropout
        generator's state (load_row_state puts them back)."""
        idx = torch.tensor([row])
        state = {name: self._gather(_Views(t, self.shapes, self.k), idx) for name, t in self.state.items()}
        return {**state, "steps": int(self.steps[row]), "dropout_rng": self.generators[row].bit_generator.state}

    def load_row_state(self, row: int, state: dict) -> None:
        """Put a row_state() of a network of this shape into row `row` (ValueError when it does not fit)."""
        for name in self.state:
            t = state[name]
            if not isinstance(t, torch.Tensor) or tuple(t.shape) != (self.size,) or t.dtype != self.params.dtype:
                raise ValueError(f"optimizer.{name}: expected {self.params.dtype} of shape ({self.size},), got "
                                 f"{getattr(t, 'dtype', type(t).__name__)} of shape {tuple(getattr(t, 'shape', ()))}")
        idx = torch.tensor([row])
        for name, t in self.state.items():
            self._scatter(_Views(t, self.shapes, self.k), idx, state[name])
        self.steps[row] = int(state["steps"])
        self.generators[row].bit_generator.state = state["dropout_rng"]

    # ---- forward passes
    def _act(self, z):
        return torch.relu(z) if self.activation == "relu" else torch.nn.functional.elu(z)

    def _act_backward(self, g, h):
        """The gradient at an activation's input from the one at its output h (both derivatives are functions of h:
        z > 0 exactly when h > 0)."""
        if self.activation == "relu":
            return g * h.sign()  # h = relu(z) >= 0: sign is the 0/1 derivative (cheaper than where(z > 0, ...))
        return g * torch.where(h > 0, 1.0, h + 1.0)  # elu (alpha 1): d/dz = exp(z) = h + 1 for z <= 0

    def _trunk(self, views, x, cache=None, layers=None):
        """Trunk output [K, B, H] of inputs x [K, B, n]; `cache` collects (input, output) per layer. `layers`: other
        hidden layers to run (the heads' hidden layer)."""
        h = x
        for _, _, w_t, b_row in (views.layers[:self.n_trunk] if layers is None else layers):
            a = self._act(torch.baddbmm(b_row, h, w_t))
            if cache is not None:
                cache.append((h, a))
            h = a
        return h

    def _aggregate(self, x):
        """The dueling aggregation over the last dim of (V, A_1..A_n) values: V + A - mean(A) (or V + A)."""
        adv = x[..., 1:]
        if self.mean_aggregation:
            adv = adv - adv.mean(dim=-1, keepdim=True)
        return x[..., :1] + adv

    def _q_layer(self, views: _Views):
        """(W_q [K, A, H], W_q^T, b_q [K, 1, A]): the head layer with the dueling aggregation folded in (Q is linear
        in the head's outputs, so the aggregation of the weight rows and biases gives Q in one baddbmm). Cached
        until the flat tensor changes (its version counter)."""
        if views.q_version != views.flat._version:
            w, b, w_t, b_row = views.layers[-1]
            if self.dueling:
                w = self._aggregate(w.transpose(1, 2)).transpose(1, 2)
                w_t, b_row = w.transpose(1, 2), self._aggregate(b_row)
            views.q_layer = (w, w_t, b_row)
            views.q_version = views.flat._version
        return views.q_layer

    def _head(self, views, h, cache=None):
        """Q [K, B, A] from trunk outputs h [K, B, H] (through the heads' hidden layer, if any, caching its input and
        output in `cache`)."""
        if self.head_mask is not None:
            h = self._trunk(views, h, cache, views.layers[self.n_trunk:-1])
        _, w_t, b_row = self._q_layer(views)
        return torch.baddbmm(b_row, h, w_t)

    def _forward(self, views, x):
        return self._head(views, self._trunk(views, x))

    def q_rows(self, states) -> np.ndarray:
        """Dropout-free online Q rows [K, A] (float64) of one state per network, states [K, n]."""
        x = torch.as_tensor(np.asarray(states, np.float32)).unsqueeze(1)
        return self._forward(self.views, x)[:, 0].numpy().astype(np.float64)

    # ---- learning
    def copy_target(self, row: int) -> None:
        for t, p in zip(self.target_views.tensors(), self.views.tensors()):
            t[row].copy_(p[row])

    def loss(self, row: int) -> float | None:
        """The last update's MSE of network `row` (None if it was not in that update)."""
        if self.last_diff is None or row not in self.last_lanes:
            return None
        diff = self.last_diff[self.last_lanes.index(row)]
        return float((diff * diff).mean())

    def update(self, batches, use_target, lanes=None) -> None:
        """One gradient step for networks `lanes` (default all), batches[i] = (s, a, r, s', done) arrays of lane
        i's minibatch, use_target[i]: value s' with the target network (else the online one).

        Runs with denormals flushed to zero: RMSprop's running squares of near-zero gradients (dead units) fall
        into float32's denormal range, where each op is ~10x slower; flushing only changes values below 1.2e-38."""
        torch.set_flush_denormal(True)
        try:
            self._update(batches, use_target, lanes)  # no tensor here requires grad: no autograd, no no_grad
        finally:
            torch.set_flush_denormal(False)

    @staticmethod
    def _stack(batches):
        """Tensors [K, 2B, n] (s then s'), [K, B] actions, float32 rewards and dones from K minibatches."""
        if len(batches) == 1:
            s, a, r, s2, d = batches[0]
            return (torch.from_numpy(np.concatenate((s, s2))[None]), torch.from_numpy(a[None]),
                    torch.from_numpy(r.astype(np.float32)[None]), torch.from_numpy(d[None]))
        s, a, r, s2, d = (np.stack(col) for col in zip(*batches))
        return (torch.from_numpy(np.concatenate((s, s2), 1)), torch.from_numpy(a),
                torch.from_numpy(r.astype(np.float32)), torch.from_numpy(d))

    def _update(self, batches, use_target, lanes) -> None:
        lanes = list(range(self.k)) if lanes is None else list(lanes)
        full = len(lanes) == self.k
        s_both, a, r, d = self._stack(batches)
        if full:
            params, grad = self.params, self.grad
            views, tviews, gviews = self.views, self.target_views, self.grad_views
        else:
            idx = torch.tensor(lanes)
            params, grad = self._gather(self.views, idx), torch.empty(len(lanes) * self.size)
            views, gviews = _Views(params, self.shapes, len(lanes)), _Views(grad, self.shapes, len(lanes))
            tviews = _Views(self._gather(self.target_views, idx), self.shapes, len(lanes))
        n = a.shape[1]
        masks = None
        if self.keep < 1.0:  # inverted dropout, as torch: keep with probability `keep`, scale by 1 / keep
            width = self.shapes[self.n_trunk - 1][0] if self.n_trunk else self.shapes[0][1]  # the trunk's
            scale = np.float32(1.0 / self.keep)
            masks = torch.from_numpy(np.stack([np.multiply(self.generators[lane].random((n, width), np.float32)
                                                           < self.keep, scale, dtype=np.float32) for lane in lanes]))
        # One trunk pass over s and s' serves the targets and the fit: dropout only follows the trunk, so the
        # dropout-free pass of s and the training pass share it; the head then sees s, s' and dropped-out s.
        cache: list[tuple[torch.Tensor, torch.Tensor]] = []
        h = self._trunk(views, s_both, cache)
        h_fit = h[:, :n] * masks if masks is not None else h[:, :n]
        head_cache: list[tuple[torch.Tensor, torch.Tensor]] = []
        q_all = self._head(views, torch.cat([h, h_fit], 1), head_cache)
        q, q_next_online, q_fit = q_all[:, :n], q_all[:, n:2 * n], q_all[:, 2 * n:]
        q_next = q_next_online
        if any(use_target):
            q_next_target = self._forward(tviews, s_both[:, n:])
            q_next = q_next_target if all(use_target) else torch.where(
                torch.tensor(use_target).view(-1, 1, 1), q_next_target, q_next_online)
        if self.double:
            next_value = q_next.gather(2, q_next_online.argmax(dim=2, keepdim=True)).squeeze(2)
        else:
            next_value = q_next.amax(dim=2)
        y = torch.where(d, r, r + self.discount * next_value)
        target = q.clone()
        target.scatter_(2, a.unsqueeze(2), y.unsqueeze(2))

        # backward pass of mean((Q_fit - target)^2), written into the flat gradient's views
        diff = q_fit - target
        g = diff * (2.0 / (diff.shape[1] * diff.shape[2]))
        g_w, g_b = gviews.layers[-1][:2]
        gh = torch.bmm(g, self._q_layer(views)[0])
        if self.dueling:  # dQ -> d(V, A), the head layer's outputs
            g_adv = g - g.mean(dim=2, keepdim=True) if self.mean_aggregation else g
            g = torch.cat([g.sum(dim=2, keepdim=True), g_adv], 2)
        head_in = h_fit
        if self.head_mask is not None:  # the block layer reads the fit part of the heads' hidden layer
            head_in = head_cache[0][1][:, 2 * n:]
        torch.bmm(g.transpose(1, 2), head_in, out=g_w)
        torch.sum(g, 1, out=g_b)
        if self.head_mask is not None:
            g_w.mul_(self.head_mask)  # the off-block weights stay exactly zero
            gz = self._act_backward(gh, head_in)
            g_w, g_b = gviews.layers[-2][:2]
            torch.bmm(gz.transpose(1, 2), h_fit, out=g_w)
            torch.sum(gz, 1, out=g_b)
            gh = torch.bmm(gz, views.layers[-2][0])
        if masks is not None:
            gh.mul_(masks)
        for i in range(len(cache) - 1, -1, -1):
            x_in, act = cache[i]
            gz = self._act_backward(gh, act[:, :n])
            g_w, g_b = gviews.layers[i][:2]
            torch.bmm(gz.transpose(1, 2), x_in[:, :n], out=g_w)
            torch.sum(gz, 1, out=g_b)
            if i:
                gh = torch.bmm(gz, views.layers[i][0])
        self._step(params, grad, lanes, None if full else idx)
        if not full:
            self._scatter(self.views, idx, params)
        self.last_diff, self.last_lanes = diff, lanes

    def _lane_of(self, k: int) -> torch.Tensor:
        """The network (0..k-1) of each entry of a flat tensor of k networks in the layer-major layout."""
        cache = self.lane_cache
        if k not in cache:
            lanes = torch.arange(k)
            cache[k] = torch.cat([part for out, inp in self.shapes for part in
                                  (lanes.repeat_interleave(out * inp), lanes.repeat_interleave(out))])
        return cache[k]

    def _step(self, params, grad, lanes, idx) -> None:
        """torch.optim's RMSprop / Adam / SGD (single-tensor) formulas on the flat parameters of networks `lanes`
        (idx: their indices when not all)."""
        o = self.opt
        self.steps[lanes] += 1
        names = {"rmsprop": ("square_avg",), "adam": ("exp_avg", "exp_avg_sq"), "sgd": ("exp_avg",)}[o.name]
        state = [self.state[n] if idx is None else self._gather(_Views(self.state[n], self.shapes, self.k), idx)
                 for n in names]
        if o.name == "rmsprop":
            sq, = state
            sq.mul_(o.alpha).addcmul_(grad, grad, value=1 - o.alpha)
            params.addcdiv_(grad, sq.sqrt().add_(o.eps), value=-o.lr)
        elif o.name == "adam":
            m, v = state
            b1, b2 = o.betas
            m.lerp_(grad, 1 - b1)
            v.mul_(b2).addcmul_(grad, grad, value=1 - b2)
            steps = self.steps[lanes]
            if (steps == steps[0]).all():
                denom = (v.sqrt() / (1 - b2 ** int(steps[0])) ** 0.5).add_(o.eps)
                params.addcdiv_(m, denom, value=-o.lr / (1 - b1 ** int(steps[0])))
            else:  # seeds that started learning at different ticks (a goal-ended episode, a resume): each its own
                lane_of = self._lane_of(len(lanes))  # bias correction, with the very ops of the shared case
                for step in np.unique(steps):
                    denom = (v.sqrt() / (1 - b2 ** int(step)) ** 0.5).add_(o.eps)
                    mine = torch.isin(lane_of, torch.from_numpy(np.flatnonzero(steps == step)))
                    params.copy_(torch.where(mine, torch.addcdiv(params, m, denom, value=-o.lr / (1 - b1 ** int(step))),
                                             params))
        else:
            buf, = state
            if o.momentum:
                buf.mul_(o.momentum).add_(grad)
                grad = buf
            params.add_(grad, alpha=-o.lr)
        if idx is not None:
            for n, t in zip(names, state):
                self._scatter(_Views(self.state[n], self.shapes, self.k), idx, t)
