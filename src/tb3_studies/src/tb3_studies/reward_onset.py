"""How much training a task needs, read from a trial's training.csv: the first episode at which the moving average of
the total episode reward turns positive (seed 002's "env 2 needs more training than env 1"), and the episode where
the training curve flattens (`flatten_episode`, the experiments' plateau).

The average is over ONSET_WINDOW episodes and defined from the window's last episode on (the average at episode e
is the mean of episodes e - window + 1 .. e, as `flatten_episode` counts), "positive" is > 0, and the
episode is the training.csv's `episode` number. A training whose average never turns positive is **censored**: its
value is the number of episodes the experiment trains (a lower bound of the true one) and `Onset.censored` says
so. The seed-level statistics take it as that value: P(better) is a rank statistic, so a censored seed ranks last
as it should, and the IQM cuts the highest quarter of the seeds, so it is unaffected while fewer than a quarter are
censored; the report counts them.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from turtlebot3_dqn.learning.curves import read_training_csv

ONSET_WINDOW = 50  # episodes in the moving average
# a difference smaller than one window is inside the smoothing of the measure itself: no practical difference
ONSET_PRACTICAL = 50.0
FLATTEN_WINDOW = 50  # episodes in the moving average whose rise `flatten_episode` measures
FLATTEN_SHARE = 0.9  # share of the moving average's rise after which the curve counts as flat


@dataclass(frozen=True)
class Onset:
    episode: int  # the first episode with a positive moving average; the episodes trained when censored
    censored: bool


def first_positive_episode(episodes, scores, window: int = ONSET_WINDOW) -> int | None:
    """The episode number at which the `window`-episode moving average of `scores` is first > 0; None when it never
    is (or there are fewer than `window` episodes)."""
    x = np.asarray(scores, dtype=float)
    if len(x) < window:
        return None
    ma = np.convolve(x, np.ones(window) / window, mode="valid")  # ma[k]: rows k .. k + window - 1
    hits = np.flatnonzero(ma > 0)
    return int(np.asarray(episodes)[hits[0] + window - 1]) if len(hits) else None


def _first_episodes(path, episodes: int):
    """(episode numbers, total rewards) of the first `episodes` episodes of the training.csv at `path`."""
    cols = read_training_csv(path)
    if len(cols["score"]) < episodes:
        raise ValueError(f"{Path(path)}: {len(cols['score'])} episodes, but the experiment trains {episodes}")
    return cols["episode"][:episodes], cols["score"][:episodes]


def episodes_to_positive_reward(path, episodes: int, window: int = ONSET_WINDOW) -> Onset:
    """The onset of a trial's training.csv at `path`, censored at `episodes` (the experiment's episode count).
    ValueError (naming the file) when it is not a training CSV or holds fewer episodes than that."""
    numbers, scores = _first_episodes(path, episodes)
    first = first_positive_episode(numbers, scores, window)
    return Onset(episodes, True) if first is None else Onset(first, False)


def flatten_episode(scores, window: int = FLATTEN_WINDOW, share: float = FLATTEN_SHARE) -> int | None:
    """The episode where the training curve flattens: the first episode at which the moving average of the reward
    over `window` episodes has made `share` of its rise from its first value (episode `window`) to its final value
    (the last episode). None when the curve does not rise (its final average is not above its first) or is shorter
    than two windows."""
    x = np.asarray(scores, dtype=float)
    if len(x) < 2 * window:
        return None
    ma = np.convolve(x, np.ones(window) / window, mode="valid")  # ma[k]: episodes k+1 .. k+window
    rise = ma[-1] - ma[0]
    if not rise > 0:
        return None
    return int(np.argmax(ma >= ma[0] + share * rise)) + window


def episodes_to_plateau(path, episodes: int) -> Onset:
    """Where a trial's training curve (training.csv at `path`, its first `episodes` episodes) flattens, by
    `flatten_episode`; censored at `episodes` when the curve does not rise (it never got anywhere to flatten at).
    ValueError (naming the file) as `episodes_to_positive_reward`."""
    numbers, scores = _first_episodes(path, episodes)
    found = flatten_episode(scores)
    return Onset(episodes, True) if found is None else Onset(int(numbers[found - 1]), False)
