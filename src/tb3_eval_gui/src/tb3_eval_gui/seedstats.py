"""Statistics over groups of runs (one run per training seed): per group, and paired between two groups.

Per group:
- success: the pooled rate k/n over every episode of every run, with its Wilson interval, and the mean of the
  per-seed rates with a Student-t interval ACROSS SEEDS (n = seeds, undefined for one seed, clipped to [0, 1]);
- metrics: pooled over all runs (n = episodes), and per seed (each run's own aggregate).

Between groups a and b (`compare_groups`):
1. Runs are paired by training seed when every run of both groups records one (`groups.training_seed`), else by
   their order in the group; the pairing used is stated.
2. Within a seed pair, episodes are paired by goal (`analysis.match_episodes`); a path metric compares the goals
   both reached, success compares every common goal.
3. The effect of a quantity is the MEAN OVER SEEDS of the per-seed mean difference a - b (each seed weighs the
   same), with a Student-t interval across seeds (with a single run per group: over its goal pairs). The test is on
   ALL POOLED PAIRS: Wilcoxon signed-rank for the metrics, exact McNemar on the summed discordant goals for success.
   With three seeds a test across seeds has two degrees of freedom and misses all but huge effects; the pooled test
   asks whether these trained models differ on these goals, and the across-seed interval next to it shows how much
   the seeds disagree.
4. Holm's adjustment over the judged family (success and every metric with `judged`), then "better" only when the
   Holm p < ALPHA AND |effect| >= the metric's practical threshold (`MetricInfo.practical`, success
   `SUCCESS_PRACTICAL`), in the metric's good direction.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from . import stats
from .analysis import Aggregate, Comparison, aggregate, compare
from .groups import Group
from .metrics import METRICS, SUCCESS_PRACTICAL

ALPHA = 0.05
SUCCESS = "success_rate"


@dataclass
class GroupAggregate:
    name: str
    runs: int
    episodes: int
    success: stats.Proportion  # pooled, Wilson
    success_seeds: stats.Summary  # per-seed rates: mean, t interval across seeds
    collisions: int
    timeouts: int
    subset: str
    metrics: dict[str, stats.Summary]  # pooled over all runs
    per_seed: list[Aggregate]


@dataclass
class Effect:
    """One quantity of a group comparison (success in fractions, metrics in their unit)."""
    name: str
    title: str
    unit: str
    fmt: str
    judged: bool
    threshold: float
    seeds: int  # seed pairs with a per-seed difference
    per_seed: list[float]
    mean: float  # mean over seeds of the per-seed mean difference a - b
    ci_low: float  # t interval across seeds
    ci_high: float
    pairs: int  # pooled pairs behind the test
    pooled_diff: float  # mean difference over the pooled pairs
    test: str
    p: float
    ci_over: str = "seeds"  # "goals" with one seed pair: the t interval over its goal pairs
    p_holm: float = float("nan")
    better: str | None = None
    direction: str = "lower"

    @property
    def significant(self) -> bool:
        return math.isfinite(self.p_holm) and self.p_holm < ALPHA

    @property
    def practical(self) -> bool:
        return math.isfinite(self.mean) and abs(self.mean) >= self.threshold


@dataclass
class GroupComparison:
    a: str
    b: str
    pairing: str
    seed_pairs: list[tuple[str, str]]
    per_seed: list[Comparison]
    effects: list[Effect]
    warnings: list[str] = field(default_factory=list)

    def effect(self, name: str) -> Effect:
        return next(e for e in self.effects if e.name == name)


def aggregate_group(g: Group, subset: str = "success") -> GroupAggregate:
    per = [aggregate(m, subset) for m in g.models]
    k = sum(a.success.k for a in per)
    n = sum(a.success.n for a in per)
    pooled = {}
    for info in METRICS:
        pooled[info.name] = stats.describe(np.concatenate([m.values(info.name, subset) for m in g.models]))
    seeds = stats.describe([a.success.rate for a in per])
    if seeds.n > 1:  # a rate lies in [0, 1]: the t interval is clipped to it
        seeds = replace(seeds, ci_low=max(0.0, seeds.ci_low), ci_high=min(1.0, seeds.ci_high))
    return GroupAggregate(g.name, len(per), n, stats.proportion(k, n), seeds, sum(a.collisions for a in per),
                          sum(a.timeouts for a in per), subset, pooled, per)


def pair_runs(a: Group, b: Group) -> tuple[list[tuple[int, int]], str, list[str]]:
    """Index pairs (run of a, run of b), how they were paired, and warnings."""
    warns: list[str] = []
    if len(a.models) == len(b.models) == 1:
        return [(0, 0)], "one run per group", warns
    if all(s is not None for s in a.seeds + b.seeds) and len(set(a.seeds)) == len(a.seeds) \
            and len(set(b.seeds)) == len(b.seeds):
        common = [s for s in a.seeds if s in b.seeds]
        if common:
            if len(common) < max(len(a.seeds), len(b.seeds)):
                warns.append(f"{a.name} vs {b.name}: paired on the common training seeds {common}; "
                             f"unpaired runs left out of the comparison")
            return [(a.seeds.index(s), b.seeds.index(s)) for s in common], "by the training seed in run.json", warns
    n = min(len(a.models), len(b.models))
    if len(a.models) != len(b.models):
        warns.append(f"{a.name} has {len(a.models)} runs and {b.name} {len(b.models)}: the first {n} of each are "
                     f"paired, the rest left out of the comparison")
    return [(i, i) for i in range(n)], "by run order in the group", warns


def _across(values) -> tuple[int, float, float, float]:
    s = stats.describe(values)
    return s.n, s.mean, s.ci_low, s.ci_high


def compare_groups(a: Group, b: Group) -> GroupComparison:
    idx, how, warns = pair_runs(a, b)
    comps = [compare(a.models[i], b.models[j]) for i, j in idx]
    warns += [f"{c.a} vs {c.b}: {c.warning}" for c in comps if c.warning]
    effects = []
    # success: per-seed difference of the rates on the common goals; McNemar on all pooled goal pairs
    per = [(c.success[0] - c.success[1]) / c.common for c in comps if c.common]
    only_a = sum(c.success[0] for c in comps)
    only_b = sum(c.success[1] for c in comps)
    common = sum(c.common for c in comps)
    p = stats.mcnemar_p(only_a, only_b)
    n, m, lo, hi = _across(per)
    effects.append(Effect(SUCCESS, "Success rate", "pp", "{:+.1%}", True, SUCCESS_PRACTICAL, n, per, m, lo, hi,
                          common, (only_a - only_b) / common if common else float("nan"),
                          f"exact McNemar ({only_a} goals only {a.name}, {only_b} only {b.name})", p,
                          direction="higher"))
    for info in METRICS:
        per = [c.metrics[info.name].mean_diff for c in comps]
        xa = [getattr(x, info.name) for c in comps for x, y in c.pairs if x.succeeded and y.succeeded]
        xb = [getattr(y, info.name) for c in comps for x, y in c.pairs if x.succeeded and y.succeeded]
        pooled = stats.paired(xa, xb)
        n, m, lo, hi = _across(per)
        over = "seeds"
        if len(comps) == 1:  # one seed pair: the interval over its goal pairs
            lo, hi, over = pooled.ci_low, pooled.ci_high, "goals"
        effects.append(Effect(info.name, info.title, info.unit, info.fmt, info.judged, info.practical, n,
                              per, m, lo, hi, pooled.n, pooled.mean_diff, "Wilcoxon signed-rank", pooled.wilcoxon_p,
                              over, direction=info.better))
    judged = [e for e in effects if e.judged]
    for e, ph in zip(judged, stats.holm([e.p for e in judged])):
        e.p_holm = ph
        if e.significant and e.practical:
            a_more = e.mean > 0
            e.better = a.name if a_more == (e.direction == "higher") else b.name
    return GroupComparison(a.name, b.name, how, [(c.a, c.b) for c in comps], comps, effects, warns)


def compare_all_groups(groups: list[Group]) -> list[GroupComparison]:
    return [compare_groups(a, b) for i, a in enumerate(groups) for b in groups[i + 1:]]
