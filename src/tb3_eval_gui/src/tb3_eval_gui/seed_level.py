"""Statistics at the level of the training seed: one score per run (and task), the run being the unit of replication.

After "Deep Reinforcement Learning at the Edge of the Statistical Precipice", "Deep Reinforcement Learning that
Matters" and "How Many Random Seeds?". Scores are an array (runs,) for one task or (runs, tasks); a run with a
non-finite score on a task is left out (`Summary.dropped` counts it). Two algorithms' runs are independent samples:
seed k of one algorithm is not paired with seed k of the other.

- mean, median, IQM over all run x task scores pooled. IQM = the 25 % trimmed mean: floor(0.25 N) of the N scores are
  cut from each end (`scipy.stats.trim_mean(x, 0.25)`, the rule rliable uses), so N = 5 keeps the middle 3 and
  N = 8 the middle 4. Optimality gap: mean of max(0, target - score) (success: target 1). Mean, IQM, optimality
  gap and P(X > Y) agree with rliable's; its median is the median of the per-task means (with one task, the mean),
  ours the median of the pooled scores.
- Intervals: stratified percentile bootstrap, 95 %: a resample draws the runs with replacement within each task
  (one task: the plain bootstrap over runs); `N_RESAMPLES` = 10,000 resamples, from a generator seeded with `SEED`
  afresh for every estimate, so a report repeats to the digit. In a comparison both algorithms are resampled.
  Fewer than `MIN_RUNS` = 5 runs in a group: no interval (NaN, and `Estimate.note` says why). n runs have at most
  C(2n-1, n) distinct resamples (10 for 3 runs, 35 for 4, 126 for 5), and the percentile interval of so small a sample
  is too narrow; an interval printed there would claim a precision the seeds do not have.
- Comparison X vs Y (`compare`): the probability of improvement P(X better than Y) = the Mann-Whitney U / (n m) over
  all run pairs, ties 1/2, per task and averaged over tasks, "better" in the metric's good direction; differences of
  IQMs and of means (X - Y, in the metric's unit) with bootstrap intervals; Welch's t-test on the run scores (a run's
  mean over tasks). Verdict: "X better" / "Y better" only when the IQM difference's interval excludes 0 AND
  |difference| >= the metric's practical threshold, in its good direction; else "no difference established" with why.
- Performance profile: for thresholds tau, the fraction of run scores > tau, with a bootstrap band.
- Power (normal approximation of Welch's test): runs per algorithm needed to detect a difference delta at two-sided
  alpha with the given power, n = (z_{1-alpha/2} + z_{power})^2 (sx^2 + sy^2) / delta^2, and the smallest difference
  the runs at hand detect, (z_{1-alpha/2} + z_{power}) sqrt(sx^2/nx + sy^2/ny).

numpy/scipy, not rliable: rliable 1.2 would add 16 packages to the pinned environment (arch < 8, statsmodels, pandas,
seaborn, matplotlib, ...) for what is here a few lines of resampling, and scipy.stats.bootstrap has no strata.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats as st

N_RESAMPLES = 10_000
SEED = 0
MIN_RUNS = 5
LEVEL = 0.95
ALPHA = 0.05
POWER = 0.8
NO_DIFFERENCE = "no difference established"
NAN = float("nan")


@dataclass(frozen=True)
class Estimate:
    value: float
    low: float = NAN  # bootstrap percentile interval; NaN when there is none (see note)
    high: float = NAN
    note: str = ""

    @property
    def has_interval(self) -> bool:
        return math.isfinite(self.low) and math.isfinite(self.high)


@dataclass(frozen=True)
class Summary:
    runs: int
    tasks: int
    dropped: int  # runs left out for a non-finite score
    std: float  # sample std of the run scores (a run's mean over tasks)
    mean: Estimate
    median: Estimate
    iqm: Estimate
    optimality_gap: Estimate | None  # with a target only


@dataclass(frozen=True)
class Comparison:
    x: str
    y: str
    runs: tuple[int, int]
    p_improvement: Estimate  # P(x better than y)
    iqm_diff: Estimate  # x - y
    mean_diff: Estimate
    welch_p: float
    threshold: float
    verdict: str
    why: str
    runs_needed: float  # per algorithm, to detect `threshold` (alpha 0.05, power 0.8)
    detectable: float  # smallest difference detectable with these runs


@dataclass(frozen=True)
class Profile:
    taus: np.ndarray
    fraction: np.ndarray  # of run scores > tau
    low: np.ndarray  # bootstrap band (NaN with fewer than MIN_RUNS runs)
    high: np.ndarray


def as_scores(scores) -> np.ndarray:
    """(runs, tasks) float array, runs with a non-finite score left out."""
    s = np.asarray(scores, dtype=float)
    if s.ndim == 1:
        s = s[:, None]
    if s.ndim != 2:
        raise ValueError(f"scores must have shape (runs,) or (runs, tasks), got {s.shape}")
    return s[np.isfinite(s).all(axis=1)]


# statistics of (..., runs, tasks) arrays, reduced over the last two axes (so they apply to a stack of resamples)
def _pooled(s):
    return s.reshape(s.shape[:-2] + (-1,))


def mean(s):
    return _pooled(s).mean(axis=-1)


def median(s):
    return np.median(_pooled(s), axis=-1)


def iqm(s):
    return st.trim_mean(_pooled(s), 0.25, axis=-1)


def optimality_gap(s, target: float = 1.0):
    return np.maximum(0.0, target - _pooled(s)).mean(axis=-1)


def p_better(x, y):
    """P(X > Y): per task the mean over all run pairs of [x > y] + 1/2 [x = y], averaged over tasks."""
    xs, ys = x[..., :, None, :], y[..., None, :, :]
    return ((xs > ys) + 0.5 * (xs == ys)).mean(axis=(-3, -2)).mean(axis=-1)


def resample(s: np.ndarray, rng, n: int = N_RESAMPLES) -> np.ndarray:
    """n stratified bootstrap resamples, shape (n, runs, tasks): each task's runs drawn with replacement."""
    runs, tasks = s.shape
    return s[rng.integers(0, runs, size=(n, runs, tasks)), np.arange(tasks)]


def _percentiles(boot) -> tuple[Any, Any]:
    """The interval's ends over the resamples (axis 0): floats for a statistic, arrays for a profile."""
    lo, hi = np.percentile(boot, [50 * (1 - LEVEL), 50 * (1 + LEVEL)], axis=0)
    return lo, hi


def _too_few(*runs: int) -> str:
    n = min(runs)
    return f"{n} run(s): too few for a bootstrap interval (needs {MIN_RUNS})" if n < MIN_RUNS else ""


def estimate(stat, scores, resamples: int = N_RESAMPLES, seed: int = SEED) -> Estimate:
    s = as_scores(scores)
    if len(s) == 0:
        return Estimate(NAN, note="no runs")
    value = float(stat(s))
    note = _too_few(len(s))
    if note:
        return Estimate(value, note=note)
    lo, hi = _percentiles(stat(resample(s, np.random.default_rng(seed), resamples)))
    return Estimate(value, float(lo), float(hi))


def estimate_two(stat2, x, y, resamples: int = N_RESAMPLES, seed: int = SEED) -> Estimate:
    """A statistic of two algorithms' scores, both resampled (independently, each stratified)."""
    x, y = as_scores(x), as_scores(y)
    if len(x) == 0 or len(y) == 0:
        return Estimate(NAN, note="no runs")
    value = float(stat2(x, y))
    note = _too_few(len(x), len(y))
    if note:
        return Estimate(value, note=note)
    rng = np.random.default_rng(seed)
    lo, hi = _percentiles(stat2(resample(x, rng, resamples), resample(y, rng, resamples)))
    return Estimate(value, float(lo), float(hi))


def _run_std(s: np.ndarray) -> float:
    return float(s.mean(axis=1).std(ddof=1)) if len(s) > 1 else NAN


def summarize(scores, target: float | None = None, resamples: int = N_RESAMPLES, seed: int = SEED) -> Summary:
    raw = np.asarray(scores, dtype=float)
    s = as_scores(raw)
    m, med, q = (estimate(f, s, resamples, seed) for f in (mean, median, iqm))
    gap = None if target is None else estimate(lambda a: optimality_gap(a, target), s, resamples, seed)
    return Summary(len(s), s.shape[1], len(raw) - len(s), _run_std(s), m, med, q, gap)


def welch_p(x, y) -> float:
    """Welch's two-sided t-test on the run scores (a run's mean over tasks); NaN with fewer than 2 runs a side."""
    a, b = as_scores(x).mean(axis=1), as_scores(y).mean(axis=1)
    if len(a) < 2 or len(b) < 2:
        return NAN
    if np.ptp(np.concatenate([a, b])) == 0:
        return 1.0
    with warnings.catch_warnings(), np.errstate(all="ignore"):  # no spread on either side: NaN, not a warning
        warnings.simplefilter("ignore")
        p = float(st.ttest_ind(a, b, equal_var=False).pvalue)
    return p if math.isfinite(p) else NAN


def _z(alpha: float, power: float) -> float:
    return float(st.norm.ppf(1 - alpha / 2) + st.norm.ppf(power))


def runs_needed(sx: float, sy: float, delta: float, alpha: float = ALPHA, power: float = POWER) -> float:
    """Runs per algorithm to detect a difference delta (normal approximation of Welch's test); not rounded."""
    return _z(alpha, power) ** 2 * (sx ** 2 + sy ** 2) / delta ** 2


def power(sx: float, sy: float, delta: float, n: int, alpha: float = ALPHA) -> float:
    """Power of Welch's test (normal approximation, two-sided, n runs per algorithm) to detect a difference delta
    between algorithms whose run scores spread by sx and sy; the inverse of runs_needed (power(runs_needed) = POWER)."""
    spread = math.sqrt((sx ** 2 + sy ** 2) / n)
    if spread == 0.0:
        return 1.0 if delta else NAN
    return float(st.norm.cdf(abs(delta) / spread - st.norm.ppf(1 - alpha / 2)))


def detectable_difference(sx: float, sy: float, nx: int, ny: int, alpha: float = ALPHA, power: float = POWER) -> float:
    """The smallest difference that nx and ny runs detect with the given level and power."""
    return _z(alpha, power) * math.sqrt(sx ** 2 / nx + sy ** 2 / ny)


def verdict(diff: Estimate, threshold: float, higher_is_better: bool, names=("X", "Y")) -> tuple[str, str]:
    """(verdict, why): a side is better only when the interval of its difference excludes 0 and the difference is at
    least the practical threshold (>=, as in `seedstats`), in the good direction."""
    if not math.isfinite(threshold):
        return NO_DIFFERENCE, "not judged (no practical threshold)"
    if not diff.has_interval:
        return NO_DIFFERENCE, diff.note or "no interval"
    if diff.low <= 0 <= diff.high:
        return NO_DIFFERENCE, "the interval includes 0"
    if abs(diff.value) < threshold:
        return NO_DIFFERENCE, f"the interval excludes 0 but |difference| is below the threshold {threshold:g}"
    x_more = diff.value > 0
    return f"{names[0] if x_more == higher_is_better else names[1]} better", \
        f"the interval excludes 0 and |difference| >= {threshold:g}"


def compare(x, y, threshold: float, higher_is_better: bool = True, names=("X", "Y"), resamples: int = N_RESAMPLES,
            seed: int = SEED) -> Comparison:
    x, y = as_scores(x), as_scores(y)
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"{names[0]} has {x.shape[1]} task(s) and {names[1]} {y.shape[1]}: the tasks must match")
    sign = 1.0 if higher_is_better else -1.0
    p_imp = estimate_two(lambda a, b: p_better(sign * a, sign * b), x, y, resamples, seed)
    d_iqm = estimate_two(lambda a, b: iqm(a) - iqm(b), x, y, resamples, seed)
    d_mean = estimate_two(lambda a, b: mean(a) - mean(b), x, y, resamples, seed)
    text, why = verdict(d_iqm, threshold, higher_is_better, names)
    sx, sy = _run_std(x), _run_std(y)
    need = runs_needed(sx, sy, threshold) if math.isfinite(threshold) and threshold > 0 else NAN
    det = detectable_difference(sx, sy, len(x), len(y)) if len(x) > 1 and len(y) > 1 else NAN
    return Comparison(names[0], names[1], (len(x), len(y)), p_imp, d_iqm, d_mean, welch_p(x, y), threshold, text,
                      why, need, det)


def profile(scores, taus=None, resamples: int = N_RESAMPLES, seed: int = SEED) -> Profile:
    """The performance profile (the run scores' survival function) at `taus` (default 0, 0.01, ..., 1)."""
    s = as_scores(scores)
    taus = np.linspace(0.0, 1.0, 101) if taus is None else np.asarray(taus, dtype=float)

    def frac(a):
        return (_pooled(a)[..., None] > taus).mean(axis=-2)

    if len(s) == 0:
        nan = np.full_like(taus, NAN)
        return Profile(taus, nan, nan.copy(), nan.copy())
    value = frac(s)
    if len(s) < MIN_RUNS:
        nan = np.full_like(taus, NAN)
        return Profile(taus, value, nan, nan.copy())
    lo, hi = _percentiles(frac(resample(s, np.random.default_rng(seed), resamples)))
    return Profile(taus, value, lo, hi)
