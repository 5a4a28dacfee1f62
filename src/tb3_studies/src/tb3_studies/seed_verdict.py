"""The verdict on an experiment's claim, across training seeds: a claim about an algorithm or a task is made over
training seeds (the training seed is the unit), never from goals pooled over a few models.

Every finished trial gives one score of the claim's measure (`MEASURES`): its success rate on the test goals, its
coverage over all its test episodes (wander tasks), or the first episode at which its 50-episode average reward
turns positive (`reward_onset`; censored at the episode count), or the episode where its training curve flattens
(`reward_onset.episodes_to_plateau`; censored when it does not rise). The trials of a configuration are independent
samples of it, and `tb3_eval_gui.seed_level` does the statistics: per configuration the IQM with its 95 %
stratified-bootstrap interval, per pair the IQM difference with its interval and P(a better than b). The claimed
configuration (`claim_best`) is better than another only when that interval excludes 0 AND the difference reaches
the measure's practical threshold (success: `SUCCESS_PRACTICAL`, coverage: `COVERAGE_PRACTICAL` of the evaluation
package; the onset: `reward_onset.ONSET_PRACTICAL`). Verdict: **holds** when it is better than every other,
**refuted** when another is better than it, else **not shown**; **not testable** when a configuration has fewer than
`seed_level.MIN_RUNS` seeds (no interval there).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tb3_eval_gui import seed_level as sl
from tb3_eval_gui.metrics import COVERAGE_PRACTICAL, SUCCESS_PRACTICAL
from tb3_studies.reward_onset import (
    FLATTEN_SHARE,
    FLATTEN_WINDOW,
    ONSET_PRACTICAL,
    ONSET_WINDOW,
    episodes_to_plateau,
    episodes_to_positive_reward,
)

TEST_SUCCESS, COVERAGE, ONSET = "test_success", "coverage", "episodes_to_positive_reward"
PLATEAU = "episodes_to_plateau"
TRAINING_MEASURES = {ONSET: episodes_to_positive_reward, PLATEAU: episodes_to_plateau}  # read from training.csv


@dataclass(frozen=True)
class Measure:
    name: str
    title: str
    definition: str
    higher: bool  # the good direction
    threshold: float
    share: bool  # a share in [0, 1], shown in % and its differences in percentage points

    def number(self, v: float, signed: bool = False) -> str:
        if not math.isfinite(v):
            return "n/a"
        return f"{100 * v if self.share else v:{'+' if signed else ''}.{1 if self.share else 0}f}"

    def text(self, v: float, signed: bool = False) -> str:
        """A value with its unit (a share in %, its difference in pp; episodes bare)."""
        unit = (" pp" if signed else " %") if self.share and math.isfinite(v) else ""
        return self.number(v, signed) + unit

    def interval(self, e: sl.Estimate, signed: bool = False) -> str:
        if not e.has_interval:
            return self.text(e.value, signed)
        return f"{self.text(e.value, signed)} [{self.number(e.low, signed)}, {self.number(e.high, signed)}]"

    def threshold_text(self) -> str:
        return f"{100 * self.threshold:g} pp" if self.share else f"{self.threshold:g} episodes"


MEASURES = {
    TEST_SUCCESS: Measure(TEST_SUCCESS, "test-goal success", "the share of the test goals the trial's last "
                          "checkpoint reaches", True, SUCCESS_PRACTICAL, True),
    COVERAGE: Measure(COVERAGE, "coverage", "the share of the test world's free area swept over all the trial's test "
                      "episodes", True, COVERAGE_PRACTICAL, True),
    ONSET: Measure(ONSET, "episodes to a positive average reward", f"the first training episode at which the "
                   f"{ONSET_WINDOW}-episode moving average of the total episode reward is > 0; a training where it "
                   f"never is counts as the episode count (censored)", False, ONSET_PRACTICAL, False),
    PLATEAU: Measure(PLATEAU, "episodes to the plateau", f"the first training episode at which the "
                     f"{FLATTEN_WINDOW}-episode moving average of the total episode reward has made "
                     f"{FLATTEN_SHARE:.0%} of its rise from episode {FLATTEN_WINDOW} to the last; a curve that does "
                     f"not rise counts as the episode count (censored)", False, ONSET_PRACTICAL, False),
}


@dataclass
class Scores:
    """One measure's per-seed scores: label -> {seed: score}, in configuration order."""
    measure: Measure
    by_config: dict[str, dict[int, float]]
    censored: dict[str, list[int]] = field(default_factory=dict)  # label -> censored seeds (training measures)
    notes: list[str] = field(default_factory=list)  # trials left out, and why

    def array(self, label: str) -> np.ndarray:
        return np.array(list(self.by_config[label].values()), dtype=float)


def trial_scores(measure: str, trials: list, results: dict) -> Scores:
    """The per-seed scores of every finished trial (`results`: trial name -> result.json); the onset of a trial
    is looked for within its own training length."""
    m = MEASURES[measure]
    out = Scores(m, {})
    for t in trials:
        out.by_config.setdefault(t.config.label, {})
        r = results.get(t.name)
        if r is None:
            continue
        if measure in TRAINING_MEASURES:
            try:
                onset = TRAINING_MEASURES[measure](t.train_dir / "training.csv", t.episodes)
            except ValueError as e:
                out.notes.append(f"{t.name} left out: {e}")
                continue
            out.by_config[t.config.label][t.seed] = float(onset.episode)
            if onset.censored:
                out.censored.setdefault(t.config.label, []).append(t.seed)
        else:
            out.by_config[t.config.label][t.seed] = float(r["test"]["success" if measure == TEST_SUCCESS else
                                                                  "coverage"])
    out.by_config = {k: v for k, v in out.by_config.items() if v}
    return out


@dataclass
class Judgement:
    verdict: str
    scores: Scores
    summaries: dict[str, sl.Summary]
    comparisons: list[sl.Comparison]  # every pair of configurations, in order, the claimed one first in its pairs


def _seeds(n: int) -> str:
    return f"{n} seed{'' if n == 1 else 's'}"


def judge(best: str, scores: Scores) -> Judgement:
    """The seed-level verdict on "`best` is better than every other configuration on the measure"."""
    m = scores.measure
    labels = list(scores.by_config)
    summaries = {k: sl.summarize(scores.array(k)) for k in labels}
    pairs = [(b, a) if b == best else (a, b) for i, a in enumerate(labels) for b in labels[i + 1:]]  # best first
    comps = [sl.compare(scores.array(a), scores.array(b), m.threshold, m.higher, (a, b)) for a, b in pairs]
    iqms = ", ".join(f"{k} {m.text(s.iqm.value)}" for k, s in summaries.items())
    if best not in labels or len(labels) < 2:
        return Judgement("not tested (the claimed configuration, or every other one, has no finished trial)",
                         scores, summaries, comps)
    fewest = min(len(scores.by_config[k]) for k in labels)
    if fewest < sl.MIN_RUNS:
        return Judgement(f"not testable at {_seeds(fewest)} (intervals need >= {sl.MIN_RUNS} per configuration; "
                         f"IQM of {m.title}: {iqms})", scores, summaries, comps)
    wins: list[tuple[str, str, str]] = []  # (other, difference, why)
    losses: list[tuple[str, str, str]] = []
    rest: list[tuple[str, str, str]] = []
    for c in comps:
        if c.x != best:
            continue
        detail = f"{best} - {c.y} {m.interval(c.iqm_diff, True)}, P({best} better) {c.p_improvement.value:.2f}"
        (wins if c.verdict == f"{best} better" else losses if c.verdict == f"{c.y} better" else
         rest).append((c.y, detail, c.why))
    facts = f"IQM {iqms}; " + "; ".join(d for _, d, _ in wins + losses + rest)
    if losses:
        return Judgement(f"refuted: {', '.join(o for o, _, _ in losses)} better than {best} on {m.title} across "
                         f"seeds ({facts})", scores, summaries, comps)
    if not rest:
        return Judgement(f"holds: {best} is better than every other configuration on {m.title} across seeds "
                         f"({facts})", scores, summaries, comps)
    why = "; ".join(f"vs {o}: {w}" for o, _, w in rest)
    return Judgement(f"not shown: {best} is not better than {', '.join(o for o, _, _ in rest)} on {m.title} across "
                     f"seeds ({why}; {facts})", scores, summaries, comps)


def _seed_cell(scores: Scores, label: str) -> str:
    censored = set(scores.censored.get(label, ()))
    return ", ".join(f"s{seed} {scores.measure.text(v)}{' (censored)' if seed in censored else ''}"
                     for seed, v in scores.by_config[label].items())


def config_table(j: Judgement) -> list[str]:
    m = j.scores.measure
    lines = ["| config | seeds | IQM [95 % CI] | mean | per seed |", "|---|---|---|---|---|"]
    for k, s in j.summaries.items():
        cens = len(j.scores.censored.get(k, ()))
        n = f"{s.runs}" + (f" ({cens} censored)" if cens else "")
        lines.append(f"| {k} | {n} | {m.interval(s.iqm)} | {m.text(s.mean.value)} | {_seed_cell(j.scores, k)} |")
    return lines


def pairs_table(j: Judgement) -> list[str]:
    """Per pair of configurations: the IQM difference, P(better) and what the rule says of it."""
    if not j.comparisons:
        return []
    m = j.scores.measure
    lines = ["", "| a vs b | seeds a, b | IQM a - b [95 % CI] | P(a better than b) [95 % CI] | Welch p | verdict |",
             "|---|---|---|---|---|---|"]
    for c in j.comparisons:
        p = c.p_improvement
        pci = f"{p.value:.2f} [{p.low:.2f}, {p.high:.2f}]" if p.has_interval else f"{p.value:.2f}"
        welch = f"{c.welch_p:.2g}" if math.isfinite(c.welch_p) else "n/a"
        verdict = c.verdict if c.verdict != sl.NO_DIFFERENCE else f"{c.verdict} ({c.why})"
        lines.append(f"| {c.x} vs {c.y} | {c.runs[0]}, {c.runs[1]} | {m.interval(c.iqm_diff, True)} | {pci} | "
                     f"{welch} | {verdict} |")
    return lines


def markdown_lines(j: Judgement, secondary: tuple | list = ()) -> list[str]:
    """The report's seed-level section: the claim's measure per configuration and per pair, then the other measures
    per configuration (shown, not judged)."""
    m = j.scores.measure
    lines = ["## The claim across training seeds (the training seed as the unit)", "",
             f"Measure: **{m.title}**, {m.definition}; one score per trial, {'higher' if m.higher else 'lower'} is "
             f"better. The trials of a configuration are independent samples of it (seed k of one is not paired "
             f"with seed k of another). IQM = the mean of the middle 50 % of the seeds' scores; 95 % intervals: "
             f"stratified bootstrap percentile ({sl.N_RESAMPLES} resamples, seed {sl.SEED}), none with fewer than "
             f"{sl.MIN_RUNS} seeds a configuration. A configuration is better than another only when the interval of "
             f"the IQM difference excludes 0 AND the difference reaches the practical threshold, "
             f"{m.threshold_text()}.", ""] + config_table(j)
    lines += pairs_table(j)
    for s in secondary:
        lines += ["", f"Also measured (not judged): **{s.scores.measure.title}**, {s.scores.measure.definition}.",
                  ""] + config_table(s) + (pairs_table(s) if s.scores.measure.name in TRAINING_MEASURES else [])
    notes = j.scores.notes + [n for s in secondary for n in s.scores.notes]
    if notes:
        lines += [""] + [f"- {n}" for n in notes]
    return lines
