"""The report's seed-level section: every run of a group that records its training seed gives one score per
quantity (its success rate on the test goals; a path metric's mean over the goals the run reached), and
`seed_level` treats the runs as independent samples of their algorithm. Only groups whose every run records a
training seed (`groups.training_seed`) take part, and the runs of a group are one task (a group holds one stage)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import seed_level as sl
from .groups import Group
from .metrics import METRICS, SUCCESS_PRACTICAL
from .seedstats import SUCCESS, GroupAggregate
from .tables import fmt, markdown


@dataclass(frozen=True)
class Quantity:
    name: str
    title: str
    unit: str
    fmt: str
    higher: bool
    threshold: float  # NaN: not judged
    target: float | None = None  # for the optimality gap

    def text(self, v: float, signed: bool = False) -> str:
        if self.name == SUCCESS:
            return "n/a" if not math.isfinite(v) else (f"{v * 100:+.1f} pp" if signed else f"{v:.1%}")
        return fmt(v, self.fmt.replace("{:", "{:+") if signed else self.fmt)

    def size_text(self, v: float) -> str:
        """A difference's size, with its unit (success in percentage points)."""
        if not math.isfinite(v):
            return "n/a"
        return f"{v * 100:.1f} pp" if self.name == SUCCESS else f"{fmt(v, self.fmt)} {self.unit}"

    @property
    def label(self) -> str:
        return f"{self.title} [{self.unit}]" if self.unit else self.title

    def threshold_text(self) -> str:
        if not math.isfinite(self.threshold):
            return "not judged"
        return f"{self.threshold * 100:g} pp" if self.name == SUCCESS else f"{self.threshold:g} {self.unit}"


QUANTITIES = (Quantity(SUCCESS, "Success rate", "", "{:.1%}", True, SUCCESS_PRACTICAL, 1.0),) + tuple(
    Quantity(m.name, m.title, m.unit, m.fmt, m.better == "higher", m.practical if m.judged else float("nan"))
    for m in METRICS)


@dataclass
class SeedLevel:
    summaries: dict[str, dict[str, sl.Summary]]  # group -> quantity -> summary
    comparisons: list[tuple[str, str, dict[str, sl.Comparison]]]  # (a, b, quantity -> comparison)
    profiles: dict[str, sl.Profile]  # group -> success-rate profile
    notes: list[str]


def is_seeded(g: Group) -> bool:
    return bool(g.seeds) and all(s is not None for s in g.seeds) and len(set(g.seeds)) == len(g.seeds)


def run_scores(g: GroupAggregate, name: str) -> np.ndarray:
    """One score per run of the group."""
    if name == SUCCESS:
        return np.array([a.success.rate for a in g.per_seed], dtype=float)
    return np.array([a.metrics[name].mean for a in g.per_seed], dtype=float)


def seed_level(groups: list[Group], gaggs: list[GroupAggregate]) -> SeedLevel | None:
    """The seed-level statistics of every pair of goal groups whose runs all record a training seed; None if none."""
    by = {g.name: (g, a) for g, a in zip(groups, gaggs)}
    names = [g.name for g in groups if is_seeded(g)]
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
    if not pairs:
        return None
    used = [n for n in names if any(n in p for p in pairs)]
    summaries = {n: {q.name: sl.summarize(run_scores(by[n][1], q.name), q.target) for q in QUANTITIES} for n in used}
    comps = []
    for a, b in pairs:
        comps.append((a, b, {q.name: sl.compare(run_scores(by[a][1], q.name), run_scores(by[b][1], q.name),
                                                q.threshold, q.higher, (a, b)) for q in QUANTITIES}))
    profiles = {n: sl.profile(run_scores(by[n][1], SUCCESS)) for n in used}
    notes = []
    for n in used:
        stages = sorted({str(m.run.info.get("stage", "?")) for m in by[n][0].models})
        if len(stages) > 1:
            notes.append(f"{n}: runs of stages {', '.join(stages)} taken as one task (not stratified)")
    return SeedLevel(summaries, comps, profiles, notes)


def _ci(q: Quantity, e: sl.Estimate, signed: bool = False) -> str:
    if not e.has_interval:
        return f"{q.text(e.value, signed)} (no CI: {e.note})" if e.note else q.text(e.value, signed)
    return f"{q.text(e.value, signed)} [{q.text(e.low, signed)}, {q.text(e.high, signed)}]"


def _p_ci(e: sl.Estimate) -> str:
    if not e.has_interval:
        return f"{fmt(e.value, '{:.2f}')} (no CI)"
    return f"{e.value:.2f} [{e.low:.2f}, {e.high:.2f}]"


def group_table(s: SeedLevel):
    header = ["quantity", "group", "runs", "mean [95% CI]", "IQM [95% CI]", "median", "std across seeds"]
    rows = []
    for q in QUANTITIES:
        for g, per in s.summaries.items():
            m = per[q.name]
            dropped = f" ({m.dropped} without a value)" if m.dropped else ""
            rows.append([q.label, g, f"{m.runs}{dropped}", _ci(q, m.mean),
                         _ci(q, m.iqm), q.text(m.median.value), q.text(m.std)])
    return header, rows


def _runs_text(c: sl.Comparison) -> str:
    if not math.isfinite(c.runs_needed):
        return "n/a"
    return "any (no spread across seeds)" if c.runs_needed == 0 else str(math.ceil(c.runs_needed))


def _detect_text(c: sl.Comparison) -> str:
    """How many seeds per group detect a difference of the practical threshold at the spread these seeds show."""
    if not math.isfinite(c.runs_needed):
        return "seeds needed to detect the threshold: n/a"
    if c.runs_needed == 0:
        return "no spread across seeds"
    return (f"at this spread across seeds, a difference of the threshold takes about {math.ceil(c.runs_needed)} "
            f"seeds per group to detect")


def comparison_table(s: SeedLevel):
    header = ["groups (a vs b)", "quantity", "runs a, b", "IQM a - b [95% CI]", "mean a - b [95% CI]",
              "P(a better than b) [95% CI]", "Welch p", "practical threshold", "verdict",
              "seeds per group to detect the threshold", "smallest difference these seeds detect"]
    rows = []
    for a, b, per in s.comparisons:
        for q in QUANTITIES:
            if not math.isfinite(q.threshold):
                continue
            c = per[q.name]
            verdict = c.verdict if c.verdict != sl.NO_DIFFERENCE else f"{c.verdict} ({c.why})"
            rows.append([f"{a} vs {b}", q.label, f"{c.runs[0]}, {c.runs[1]}", _ci(q, c.iqm_diff, True),
                         _ci(q, c.mean_diff, True), _p_ci(c.p_improvement), fmt(c.welch_p, "{:.2g}"),
                         q.threshold_text(), verdict, _runs_text(c), q.size_text(c.detectable)])
    return header, rows


COMPACT_NOTE = ("Seed level (rows '..., seed level'): the runs of a group as independent samples; IQM a - b [95% "
                "bootstrap CI]; P(a better than b) [95% CI] and Welch p on the run scores; better only when the "
                "interval excludes 0 and the difference reaches the threshold; no interval with fewer than "
                f"{sl.MIN_RUNS} runs a group.")


def compact_rows(s: SeedLevel) -> list[list[str]]:
    """The window's comparison table (quantity, a - b [95% CI], p, better): a heading row per group pair, then one
    row per judged quantity."""
    rows = []
    for a, b, per in s.comparisons:
        rows.append([f"{a} vs {b}, seed level", f"{per[SUCCESS].runs[0]} and {per[SUCCESS].runs[1]} seeds", "", ""])
        for q in QUANTITIES:
            if math.isfinite(q.threshold):
                c = per[q.name]
                rows.append([f"{q.title}, seed level", f"IQM {_ci(q, c.iqm_diff, True)}",
                             f"P(a better) {_p_ci(c.p_improvement)}; Welch p = {fmt(c.welch_p, '{:.2g}')}",
                             c.verdict])
    return rows


CI_METHOD = f"stratified bootstrap percentile ({sl.N_RESAMPLES} resamples, seed {sl.SEED})"


def csv_rows(s: SeedLevel, subset: str) -> list[list]:
    """Rows in summary.csv's long format: run "seed-level IQM", "seed-level mean" (and "seed-level optimality gap"
    for success), n = runs, bootstrap intervals."""
    rows = []
    for g, per in s.summaries.items():
        for q in QUANTITIES:
            m = per[q.name]
            sub = "all" if q.name == SUCCESS else subset
            for label, e in (("IQM", m.iqm), ("mean", m.mean)) + ((("optimality gap", m.optimality_gap),)
                                                                 if m.optimality_gap else ()):
                rows.append([g, f"seed-level {label}", q.name, q.unit, sub, m.runs, e.value, m.mean.value,
                             m.median.value, m.std, e.low if e.has_interval else "",
                             e.high if e.has_interval else "", CI_METHOD if e.has_interval else e.note])
    return rows


def method_lines() -> list[str]:
    return [f"The training seed is the unit: each run gives one score per quantity (success: its rate on the test "
            f"goals; a path metric: its mean over the goals it reached) and the runs of a group are independent "
            f"samples of its algorithm (not paired by seed). IQM = the mean of the middle 50 % of the run scores "
            f"(floor(n/4) cut from each end). 95 % intervals: {CI_METHOD}; none with fewer than {sl.MIN_RUNS} runs "
            f"in a group (too few distinct resamples for an interval to mean anything). P(a better than b): the "
            f"chance that a random run of a beats a random run of b in the quantity's good direction (ties count "
            f"half). **Verdict**: a group is better only when the IQM difference's interval excludes 0 AND the "
            f"difference is at least the practical threshold, else no difference established. Seeds needed: runs "
            f"per group for Welch's test to detect the threshold (alpha 0.05, power 0.8, normal approximation, "
            f"from the observed std across seeds); and the smallest difference detectable with the seeds at hand.",
            ""]


def _short(q: Quantity, e: sl.Estimate, signed: bool = False) -> str:
    """A value with its unit and interval, without the no-interval note (the headline says it once)."""
    unit = f" {q.unit}" if q.unit and q.name != SUCCESS else ""
    if not e.has_interval:
        return q.text(e.value, signed) + unit
    return f"{q.text(e.value, signed)}{unit} [{q.text(e.low, signed)}, {q.text(e.high, signed)}]"


POWER_SEEDS = np.arange(2, 61)  # seeds per algorithm on the power figure's x axis


def power_curves(s: SeedLevel) -> tuple[str, str, list[tuple[str, np.ndarray, np.ndarray]]]:
    """(a, b, [(label, seeds, power)]) for the first pair of groups: per judged quantity, the power of Welch's test
    to detect its practical threshold with n seeds per algorithm, from the observed spread across seeds."""
    a, b, _per = s.comparisons[0]
    curves = []
    for q in QUANTITIES:
        if not math.isfinite(q.threshold):
            continue
        sx, sy = s.summaries[a][q.name].std, s.summaries[b][q.name].std
        if not (math.isfinite(sx) and math.isfinite(sy)):
            continue
        power = np.array([sl.power(sx, sy, q.threshold, int(n)) for n in POWER_SEEDS])
        curves.append((f"{q.title} ({q.threshold_text()})", POWER_SEEDS, power))
    return a, b, curves


def headline_lines(s: SeedLevel) -> list[str]:
    """summary.md's first lines: per pair of groups the seed-level answer (IQM per group, the IQM difference and
    P(a better than b) with their intervals, the verdict) for success and every judged path metric."""
    out = []
    for a, b, per in s.comparisons:
        first = per[QUANTITIES[0].name]
        intervals = (f"IQM with 95 % {CI_METHOD} intervals" if first.iqm_diff.has_interval else
                     f"IQM; no intervals: {first.iqm_diff.note or 'too few runs'}")
        out.append(f"**{a} vs {b}, across training seeds** ({first.runs[0]} and {first.runs[1]} runs, the training "
                   f"seed as the unit; {intervals}; a group is better only when the interval of the difference "
                   f"excludes 0 and the difference reaches the practical threshold). Differences are {a} - {b}.")
        for q in QUANTITIES:
            if not math.isfinite(q.threshold):
                continue
            c = per[q.name]
            sa, sb = s.summaries[a][q.name], s.summaries[b][q.name]
            verdict = f"**{c.verdict}**" if c.verdict != sl.NO_DIFFERENCE else c.verdict
            out.append(f"- {q.title}: {a} {_short(q, sa.iqm)} vs {b} {_short(q, sb.iqm)}; difference "
                       f"{_short(q, c.iqm_diff, True)}, P({a} better) {_p_ci(c.p_improvement)}: {verdict} "
                       f"(threshold {q.threshold_text()}; {_detect_text(c)}).")
        out.append("")
    return out


def markdown_lines(s: SeedLevel) -> list[str]:
    lines = ["## Seed-level statistics (the training seed as the unit)", ""] + method_lines()
    lines += ["### Per group", "", markdown(*group_table(s)), ""]
    lines += ["### Between groups", ""]
    for a, b, per in s.comparisons:
        verdicts = [f"{q.title.lower()}: {per[q.name].verdict}" for q in QUANTITIES if math.isfinite(q.threshold)]
        lines.append(f"- **{a} vs {b}**: {'; '.join(verdicts)}.")
    lines += ["", markdown(*comparison_table(s)), "", "Performance profile of the per-seed success rate: "
              "`seed_profile.png`. Power of Welch's test to detect each practical threshold against the seeds per "
              f"algorithm, from the observed spread across seeds (first pair of groups, alpha {sl.ALPHA:g}): "
              "`seed_power.png`.", ""]
    if s.notes:
        lines += [f"- {n}" for n in s.notes] + [""]
    return lines
