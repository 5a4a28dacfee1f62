"""Descriptive statistics and paired tests (scipy.stats), NaN values left out.

- `describe`: n, mean, median, sample std (ddof 1), 95 % CI of the mean (Student t).
- `proportion`: k/n with the 95 % Wilson score interval.
- `paired`: differences a - b over pairs where both are finite: mean and median difference, t CI of the mean
  difference, Wilcoxon signed-rank p (two-sided, zero differences dropped as in Wilcoxon's method) and paired t p.
- `mcnemar`: exact McNemar test (binomial on the discordant pairs) for success/failure on the same goals.
- `holm`: Holm's step-down adjustment of a family of p-values (NaN values stay NaN and are not counted).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats as st

LEVEL = 0.95
NAN = float("nan")


@dataclass(frozen=True)
class Summary:
    n: int
    mean: float
    median: float
    std: float
    ci_low: float
    ci_high: float


@dataclass(frozen=True)
class Proportion:
    k: int
    n: int
    rate: float
    ci_low: float
    ci_high: float


@dataclass(frozen=True)
class Paired:
    n: int
    mean_diff: float
    median_diff: float
    ci_low: float
    ci_high: float
    wilcoxon_p: float
    ttest_p: float


def _finite(values) -> np.ndarray:
    v = np.asarray(values, dtype=float).ravel()
    return v[np.isfinite(v)]


def _t_ci(v: np.ndarray, level: float = LEVEL):
    n = len(v)
    if n < 2:
        return NAN, NAN
    m, s = float(v.mean()), float(v.std(ddof=1))
    half = float(st.t.ppf(0.5 + level / 2, n - 1)) * s / math.sqrt(n)
    return m - half, m + half


def describe(values, level: float = LEVEL) -> Summary:
    v = _finite(values)
    if len(v) == 0:
        return Summary(0, NAN, NAN, NAN, NAN, NAN)
    lo, hi = _t_ci(v, level)
    std = float(v.std(ddof=1)) if len(v) > 1 else NAN
    return Summary(len(v), float(v.mean()), float(np.median(v)), std, lo, hi)


def proportion(k: int, n: int, level: float = LEVEL) -> Proportion:
    if n <= 0:
        return Proportion(k, n, NAN, NAN, NAN)
    z = float(st.norm.ppf(0.5 + level / 2))
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return Proportion(k, n, p, max(0.0, centre - half), min(1.0, centre + half))


def _p(result) -> float:
    p = float(result.pvalue)
    return p if math.isfinite(p) else NAN


def paired(a, b, level: float = LEVEL) -> Paired:
    a, b = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    if a.shape != b.shape:
        raise ValueError(f"paired samples differ in length: {a.shape[0]} and {b.shape[0]}")
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    d = a - b
    n = len(d)
    if n == 0:
        return Paired(0, NAN, NAN, NAN, NAN, NAN, NAN)
    lo, hi = _t_ci(d, level)
    wp = tp = NAN
    if n >= 2:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            if np.all(d == 0):
                wp = tp = 1.0
            else:
                try:
                    wp = _p(st.wilcoxon(a, b, zero_method="wilcox", alternative="two-sided"))
                except ValueError:
                    wp = NAN
                tp = _p(st.ttest_rel(a, b))
    return Paired(n, float(d.mean()), float(np.median(d)), lo, hi, wp, tp)


def mcnemar(success_a, success_b) -> tuple[int, int, float]:
    """(a only, b only, exact two-sided p) over paired success flags."""
    a = np.asarray(success_a, dtype=bool)
    b = np.asarray(success_b, dtype=bool)
    only_a, only_b = int(np.sum(a & ~b)), int(np.sum(b & ~a))
    return only_a, only_b, mcnemar_p(only_a, only_b)


def mcnemar_p(only_a: int, only_b: int) -> float:
    """Exact two-sided McNemar p from the discordant counts."""
    if only_a + only_b == 0:
        return 1.0
    return float(st.binomtest(min(only_a, only_b), only_a + only_b, 0.5).pvalue)


def holm(pvalues) -> list[float]:
    """Holm-adjusted p-values, in the input order: the i-th smallest of m finite p-values becomes
    max over j <= i of min(1, (m - j) * p_(j)) (j from 0)."""
    p = [float(x) for x in pvalues]
    idx = sorted((i for i, x in enumerate(p) if math.isfinite(x)), key=lambda i: p[i])
    m = len(idx)
    out = [NAN] * len(p)
    running = 0.0
    for rank, i in enumerate(idx):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out
