"""Experience replay: a ring buffer of (s, a, r, s', done) in numpy arrays, sampled uniformly without replacement.

The reference used a `deque(maxlen=1_000_000)` and `random.sample`. Arrays grow by doubling up to the capacity, so a
short run does not allocate the full 1e6 rows; states are stored as float32 (the network's input type).

For a resumed training: `snapshot()` is the filled rows as tensors (a checkpoint's training state) and `load()` puts
them back; `mark()` remembers where the buffer stands (train_loop marks it at every episode end) and `rewind()` goes
back there, also over rows the ring overwrote since (it keeps their old contents once it is full), so a training
interrupted mid-episode saves the memory of its last finished episode.
"""
from __future__ import annotations

import numpy as np
import torch

COLUMNS = ("states", "actions", "rewards", "next_states", "dones")


class ReplayBuffer:
    states: np.ndarray
    next_states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray

    def __init__(self, state_size: int, capacity: int = 1_000_000, initial: int = 4096):
        self.state_size = int(state_size)
        self.capacity = int(capacity)
        self.initial = int(initial)
        self.size = 0
        self.next = 0  # write position
        self._mark: tuple[int, int] | None = None  # (size, next) at mark()
        self._overwritten: list = []  # (index, old row) of the rows written over since mark()
        self._alloc(min(initial, self.capacity))

    def _alloc(self, n: int) -> None:
        old = getattr(self, "states", None)
        states = np.zeros((n, self.state_size), np.float32)
        next_states = np.zeros((n, self.state_size), np.float32)
        actions = np.zeros(n, np.int64)
        rewards = np.zeros(n, np.float64)
        dones = np.zeros(n, np.bool_)
        if old is not None:
            k = self.size  # only grown before the ring wraps, so rows 0..size-1 are in order
            states[:k], next_states[:k] = self.states[:k], self.next_states[:k]
            actions[:k], rewards[:k], dones[:k] = self.actions[:k], self.rewards[:k], self.dones[:k]
        self.states, self.next_states, self.actions, self.rewards, self.dones = (
            states, next_states, actions, rewards, dones)

    def __len__(self) -> int:
        return self.size

    def append(self, state, action, reward, next_state, done) -> None:
        if self.next >= len(self.states) and len(self.states) < self.capacity:
            self._alloc(min(2 * len(self.states), self.capacity))
        i = self.next
        if self._mark is not None and self.size == self.capacity:
            self._overwritten.append((i, self._row(i)))
        self.states[i] = state
        self.actions[i] = action
        self.rewards[i] = reward
        self.next_states[i] = next_state
        self.dones[i] = done
        self.next = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator):
        """A uniform minibatch without replacement: (states, actions, rewards, next_states, dones) arrays."""
        if batch_size > self.size:
            raise ValueError(f"cannot sample {batch_size} from {self.size} transitions")
        idx = rng.choice(self.size, size=batch_size, replace=False)
        return (self.states[idx], self.actions[idx], self.rewards[idx], self.next_states[idx], self.dones[idx])

    # ---- resuming a training
    def _row(self, i: int) -> tuple:
        return tuple(getattr(self, c)[i].copy() for c in COLUMNS)

    def mark(self) -> None:
        self._mark, self._overwritten = (self.size, self.next), []

    def rewind(self) -> None:
        """Back to the last mark() (a no-op without one)."""
        if self._mark is None:
            return
        for i, row in reversed(self._overwritten):
            for column, value in zip(COLUMNS, row):
                getattr(self, column)[i] = value
        self.size, self.next = self._mark
        self._overwritten = []

    def snapshot(self) -> dict:
        """The filled rows (in their ring order) as tensors of their own, with the capacity and write position."""
        n = self.size
        rows = {c: torch.from_numpy(getattr(self, c)[:n].copy()) for c in COLUMNS}
        return {"capacity": self.capacity, "size": n, "next": self.next, **rows}

    def load(self, snap: dict) -> None:
        """Put back a snapshot() of a buffer of this state size and capacity (ValueError naming what differs)."""
        n, capacity = int(snap["size"]), int(snap["capacity"])
        if capacity != self.capacity:
            raise ValueError(f"replay memory: capacity {capacity}, expected {self.capacity} (learning.memory_size)")
        if not 0 <= n <= capacity or not 0 <= int(snap["next"]) < capacity or (n < capacity and snap["next"] != n):
            raise ValueError(f"replay memory: size {n} and write position {snap['next']} do not fit capacity "
                             f"{capacity}")
        for c in COLUMNS:
            t = snap[c]
            want = (n, self.state_size) if c in ("states", "next_states") else (n,)
            dtype = torch.from_numpy(getattr(self, c)[:0]).dtype
            if not isinstance(t, torch.Tensor) or tuple(t.shape) != want or t.dtype != dtype:
                raise ValueError(f"replay memory: {c} is {getattr(t, 'dtype', type(t).__name__)} of shape "
                                 f"{tuple(getattr(t, 'shape', ()))}, expected {dtype} of shape {want}")
        allocated = min(self.initial, capacity)
        while allocated < n:  # what the doubling would have allocated by now
            allocated = min(2 * allocated, capacity)
        self.size = self.next = 0
        self.states = None  # type: ignore[assignment]  # a fresh allocation, nothing to copy
        self._alloc(allocated)
        for c in COLUMNS:
            getattr(self, c)[:n] = snap[c].numpy()
        self.size, self.next = n, int(snap["next"])
        self._mark, self._overwritten = None, []
