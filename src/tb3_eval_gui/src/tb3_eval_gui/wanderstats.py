"""Wander runs over groups (one run per training seed, `groups.py`): per group across its runs, and between two
groups across seed pairs; `wander_rows` is the entry point for scripts (the experiment runner).

Every quantity of `wander.WANDER_METRICS` is a per-run number (coverage of the union of the run's episodes, the mean
per-episode coverage, distance, collisions per km, time to first collision, ...). Per group: mean over runs with a
Student-t 95 % interval ACROSS RUNS (n = runs with a value; none with one run), clipped to the quantity's range
(>= 0; <= 100 % for shares). A run without a collision has no
time to first collision: it is left out of that mean, and the group says how many such runs it has.

Between groups a and b: runs paired as `seedstats.pair_runs` does (by training seed when every run.json records one,
else by order); the effect is the mean over run pairs of a - b with a Student-t 95 % interval across pairs and the
paired t-test's p (no interval or p with one pair), Holm-adjusted over the quantities. No "better" verdict: these
quantities have no practical thresholds yet, so the tables say which group is higher where the Holm p < ALPHA.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

from . import stats
from .coverage import CELL
from .groups import Group, GroupSpec, load_groups
from .seedstats import ALPHA, pair_runs
from .wander import WANDER_METRICS, WanderRun, wander_metrics


@dataclass
class WanderGroup:
    name: str
    labels: list[str]  # of the runs, in group order
    runs: list[WanderRun]
    summaries: dict[str, stats.Summary]  # each WANDER_METRICS quantity across runs

    @property
    def episodes(self) -> int:
        return sum(len(r.episodes) for r in self.runs)

    @property
    def collisions(self) -> int:
        return sum(r.collisions for r in self.runs)

    @property
    def timeouts(self) -> int:
        return sum(r.timeouts for r in self.runs)

    @property
    def runs_without_collision(self) -> int:
        return sum(r.first_collision_episode is None for r in self.runs)


@dataclass
class WanderEffect:
    name: str
    title: str
    unit: str
    fmt: str
    pairs: int  # run pairs where both have the quantity
    per_pair: list[float]  # a - b
    mean: float
    ci_low: float
    ci_high: float
    p: float  # paired t across run pairs
    p_holm: float = float("nan")

    @property
    def significant(self) -> bool:
        return math.isfinite(self.p_holm) and self.p_holm < ALPHA

    def higher(self, a: str, b: str) -> str | None:
        """The group with the higher value when the difference is significant after Holm, else None."""
        return (a if self.mean > 0 else b) if self.significant else None


@dataclass
class WanderComparison:
    a: str
    b: str
    pairing: str
    run_pairs: list[tuple[str, str]]
    effects: list[WanderEffect]
    warnings: list[str] = field(default_factory=list)


def is_wander_group(g: Group) -> bool:
    """Whether every run of the group is a wander run (a mixed group is treated as a goal group)."""
    return bool(g.models) and all(m.wander is not None for m in g.models)


def _clipped(s: stats.Summary, unit: str) -> stats.Summary:
    """The interval clipped to what the quantity can be: >= 0, and <= 1 for a share."""
    if s.n < 2:
        return s
    return replace(s, ci_low=max(0.0, s.ci_low), ci_high=min(1.0, s.ci_high) if unit == "%" else s.ci_high)


def aggregate_wander_group(g: Group) -> WanderGroup:
    runs = [m.wander_run() for m in g.models]
    summaries = {info.name: _clipped(stats.describe([r.value(info.name) for r in runs]), info.unit)
                 for info in WANDER_METRICS}
    return WanderGroup(g.name, [m.label for m in g.models], runs, summaries)


def compare_wander_groups(a: Group, b: Group) -> WanderComparison:
    idx, how, warns = pair_runs(a, b)
    effects = []
    for info in WANDER_METRICS:
        xa = [a.models[i].wander_run().value(info.name) for i, _ in idx]
        xb = [b.models[j].wander_run().value(info.name) for _, j in idx]
        p = stats.paired(xa, xb)
        per = [x - y for x, y in zip(xa, xb) if math.isfinite(x) and math.isfinite(y)]
        effects.append(WanderEffect(info.name, info.title, info.unit, info.fmt, p.n, per, p.mean_diff, p.ci_low,
                                    p.ci_high, p.ttest_p))
    for e, ph in zip(effects, stats.holm([e.p for e in effects])):
        e.p_holm = ph
    pairs = [(a.models[i].label, b.models[j].label) for i, j in idx]
    return WanderComparison(a.name, b.name, how, pairs, effects, warns)


def compare_all_wander_groups(groups: list[Group]) -> list[WanderComparison]:
    return [compare_wander_groups(a, b) for i, a in enumerate(groups) for b in groups[i + 1:]]


# ---------------------------------------------------------------------------------------------------------------
# the entry point for scripts

def row_fields() -> list[str]:
    """The keys of a `wander_rows` row, in order."""
    out = ["group", "runs", "episodes", "collisions", "timeouts", "runs_without_collision"]
    for info in WANDER_METRICS:
        out += [f"{info.name}_mean", f"{info.name}_ci_low", f"{info.name}_ci_high", f"{info.name}_n"]
    return out


def group_row(w: WanderGroup) -> dict:
    row = {"group": w.name, "runs": len(w.runs), "episodes": w.episodes, "collisions": w.collisions,
           "timeouts": w.timeouts, "runs_without_collision": w.runs_without_collision}
    for info in WANDER_METRICS:
        s = w.summaries[info.name]
        row.update({f"{info.name}_mean": s.mean, f"{info.name}_ci_low": s.ci_low, f"{info.name}_ci_high": s.ci_high,
                    f"{info.name}_n": s.n})
    return row


def _specs(groups) -> list[GroupSpec]:
    """{label: [folder, ...]}, [(label, folder), ...] or [GroupSpec, ...] as group specs, a label's folders
    together, in order of first appearance."""
    order: dict[str, list] = {}
    items = groups.items() if isinstance(groups, Mapping) else groups
    for name, paths in ((x.name, x.paths) if isinstance(x, GroupSpec) else x for x in items):
        paths = [paths] if isinstance(paths, (str, os.PathLike)) else list(paths)
        order.setdefault(str(name), []).extend(Path(p).expanduser() for p in paths)
    return [GroupSpec(name, tuple(paths)) for name, paths in order.items()]


def wander_groups(groups, cell: float = CELL) -> list[WanderGroup]:
    """The WanderGroup of each group of `groups` (as in `wander_rows`)."""
    gs, errors = load_groups(_specs(groups))
    if errors:
        raise ValueError("; ".join(errors))
    for m in (m for g in gs for m in g.models):
        if m.wander is None or cell != CELL:  # a goal run's path is measured the same way
            m.wander = wander_metrics(m.run, cell)
    return [aggregate_wander_group(g) for g in gs]


def wander_rows(groups, cell: float = CELL) -> list[dict]:
    """One row per group of wander runs: group, runs, episodes, collisions, timeouts, runs_without_collision, then
    for each quantity of WANDER_METRICS (coverage, episode_coverage, distance, collisions_per_km,
    time_to_first_collision, collision_free_rate, mean_steps, mean_duration) `<name>_mean`, `<name>_ci_low`,
    `<name>_ci_high` (Student-t 95 % across runs; NaN with fewer than two) and `<name>_n` (runs with a value).
    Fractions (coverage, rates) are in [0, 1]; keys in `row_fields()` order.

    `groups`: {"group label": [run folder, ...], ...}, [("group label", run folder), ...] (a label may repeat) or
    [groups.GroupSpec, ...]; groups keep their first appearance's order. ValueError naming every folder that cannot
    be read. A goal run is measured the same way (its goals ignored)."""
    return [group_row(w) for w in wander_groups(groups, cell)]
