"""Runs -> per-episode metrics -> per-run aggregates and paired comparisons of two runs (the building blocks of
`seedstats`, shared by the window and the report).

Aggregates of the path metrics are taken over the episodes that reached their goal (`subset="success"`, default:
a collision's path length says little) or over all episodes (`subset="all"`). Paired comparisons use the goals that
both models reached. Episodes are paired by number when both runs have the same goal list; otherwise by goal
coordinates (rounded to 1 mm), with a warning, on the common goals only.

A wander run (`Run.is_wander`: no goals) also gets its wander metrics (`Model.wander`, `wander.py`); the goal
statistics and comparisons are for goal runs (`seedstats`, `tables` keep wander runs out of them).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import stats
from .metrics import METRICS, EpisodeMetrics, episode_metrics
from .run_reader import Run, RunFormatError, read_run
from .wander import WanderRun, wander_metrics

SUBSETS = ("success", "all")


@dataclass
class Model:
    """One run with its display label and the metrics of each episode (file order)."""
    run: Run
    label: str
    metrics: list[EpisodeMetrics]
    warnings: list[str] = field(default_factory=list)
    wander: WanderRun | None = None  # wander runs only

    @property
    def is_wander(self) -> bool:
        return self.run.is_wander

    def wander_run(self) -> WanderRun:
        """The wander data of a wander run; ValueError naming the run folder for a goal run."""
        if self.wander is None:
            raise ValueError(f"{self.run.path}: not a wander run (it has goals)")
        return self.wander

    def by_episode(self) -> dict[int, EpisodeMetrics]:
        return {m.episode: m for m in self.metrics}

    def values(self, name: str, subset: str = "success") -> np.ndarray:
        rows = [m for m in self.metrics if subset == "all" or m.succeeded]
        return np.array([getattr(m, name) for m in rows], dtype=float)


@dataclass
class Aggregate:
    label: str
    episodes: int
    success: stats.Proportion
    collisions: int
    timeouts: int
    subset: str
    metrics: dict[str, stats.Summary]


@dataclass
class Comparison:
    a: str
    b: str
    common: int
    both_reached: int
    success: tuple[int, int, float]  # a only, b only, McNemar p
    metrics: dict[str, stats.Paired]
    warning: str | None = None
    pairs: list = field(default_factory=list, repr=False)  # (a, b) EpisodeMetrics on the same goal


def measure(run: Run, label: str | None = None) -> Model:
    """Metrics of every episode. An unreadable, empty or header-only step file gives NaN path metrics (the episode
    is left out of the path statistics, whose n shows it) and a warning, not an error and not a 0 m path. Warnings
    are summarised per run (the first few files named, then a count)."""
    out, warns, unreadable, empty = [], list(run.warnings), [], []
    for ep in run.episodes:
        try:
            steps = run.steps(ep.number)
        except RunFormatError as exc:
            where = run.step_file(ep.number).name + (f":{exc.line}" if exc.line is not None else "")
            unreadable.append(f"{where}: {exc.reason}")
            steps = None
        if steps is not None and len(steps) == 0:
            empty.append(run.step_file(ep.number).name)
            steps = None
        out.append(episode_metrics(ep, steps))
    n = len(run.episodes)
    if unreadable:
        more = f"; and {len(unreadable) - 3} more" if len(unreadable) > 3 else ""
        warns.append(f"{run.path}: {len(unreadable)} step file(s) missing or unreadable, left out of the path "
                     f"statistics (n = {n - len(unreadable) - len(empty)} of {n} episodes): "
                     f"{'; '.join(unreadable[:3])}{more}")
    if empty:
        shown = ", ".join(empty[:10]) + (", ..." if len(empty) > 10 else "")
        warns.append(f"{run.path}: {len(empty)} step file(s) with no steps (empty or header only): {shown}; "
                     f"left out of the path statistics (n = {n - len(unreadable) - len(empty)} of {n} episodes)")
    wander = None
    if run.is_wander:
        wander = wander_metrics(run, name_unreadable=False)  # unreadable step files are named above
        warns += wander.warnings
    return Model(run, label or run.label, out, warns, wander)


def unique_labels(labels: list[str]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for lab in labels:
        seen[lab] = seen.get(lab, 0) + 1
        out.append(lab if labels.count(lab) == 1 else f"{lab} #{seen[lab]}")
    return out


def read_runs(paths) -> tuple[list, list[str]]:
    """Read run folders; returns the runs and one message per folder that could not be read."""
    runs, errors = [], []
    for p in paths:
        try:
            runs.append(read_run(p))
        except RunFormatError as exc:
            errors.append(str(exc))
        except OSError as exc:
            errors.append(f"{p}: {exc}")
    return runs, errors


def load_models(paths) -> tuple[list[Model], list[str]]:
    """Open and measure run folders; returns the models and the error messages of those that failed."""
    runs, errors = read_runs(paths)
    labels = unique_labels([r.label for r in runs])
    return [measure(r, lab) for r, lab in zip(runs, labels)], errors


def aggregate(model: Model, subset: str = "success") -> Aggregate:
    if subset not in SUBSETS:
        raise ValueError(f"subset must be one of {SUBSETS}, got {subset!r}")
    ms = model.metrics
    k = sum(m.succeeded for m in ms)
    return Aggregate(model.label, len(ms), stats.proportion(k, len(ms)),
                     sum(m.outcome == "collision" for m in ms), sum(m.outcome == "timeout" for m in ms), subset,
                     {info.name: stats.describe(model.values(info.name, subset)) for info in METRICS})


def _goal_key(m: EpisodeMetrics):
    return round(m.goal_x, 3), round(m.goal_y, 3)


def match_episodes(a: Model, b: Model) -> tuple[list[tuple[EpisodeMetrics, EpisodeMetrics]], str | None]:
    """Pairs of episodes on the same goal, and a warning when the goal lists differ."""
    ga = [(m.episode, _goal_key(m)) for m in sorted(a.metrics, key=lambda m: m.episode)]
    gb = [(m.episode, _goal_key(m)) for m in sorted(b.metrics, key=lambda m: m.episode)]
    if ga == gb:
        ea, eb = a.by_episode(), b.by_episode()
        return [(ea[n], eb[n]) for n, _ in ga], None
    # Pair the k-th occurrence of a goal in one run with the k-th occurrence in the other.
    pool: dict = {}
    for m in sorted(b.metrics, key=lambda m: m.episode):
        pool.setdefault(_goal_key(m), []).append(m)
    pairs = []
    for m in sorted(a.metrics, key=lambda m: m.episode):
        lst = pool.get(_goal_key(m))
        if lst:
            pairs.append((m, lst.pop(0)))
    warn = (f"goal sets differ: {a.label} has {len(ga)} episodes, {b.label} has {len(gb)}; "
            f"compared on the {len(pairs)} common goals")
    return pairs, warn


def compare(a: Model, b: Model) -> Comparison:
    pairs, warn = match_episodes(a, b)
    both = [(x, y) for x, y in pairs if x.succeeded and y.succeeded]
    succ = stats.mcnemar([x.succeeded for x, _ in pairs], [y.succeeded for _, y in pairs])
    res = {}
    for info in METRICS:
        res[info.name] = stats.paired([getattr(x, info.name) for x, _ in both],
                                      [getattr(y, info.name) for _, y in both])
    return Comparison(a.label, b.label, len(pairs), len(both), succ, res, warn, pairs)
