"""Experience replay: a ring buffer of (s, a, r, s', done) in numpy arrays, sampled uniformly without replacement.

The reference used a `deque(maxlen=1_000_000)` and `random.sample`. Arrays grow by doubling up to the capacity, so a
short run does not allocate the full 1e6 rows; states are stored as float32 (the network's input type).
"""
from __future__ import annotations

import numpy as np


class ReplayBuffer:
    states: np.ndarray
    next_states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray

    def __init__(self, state_size: int, capacity: int = 1_000_000, initial: int = 4096):
        self.state_size = int(state_size)
        self.capacity = int(capacity)
        self.size = 0
        self.next = 0  # write position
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
