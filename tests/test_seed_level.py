"""Seed-level statistics (tb3_eval_gui.seed_level): hand-computed cases, the bootstrap's behaviour, the verdict rule and
the power formula. Pure numpy/scipy, no ROS, no Qt."""
import math

import numpy as np
import pytest
from scipy import stats as st

from tb3_eval_gui import seed_level as sl
from tb3_eval_gui.metrics import METRIC_BY_NAME, SUCCESS_PRACTICAL


def test_iqm_trims_a_quarter_from_each_end():
    assert sl.iqm(sl.as_scores(range(8))) == pytest.approx(3.5)  # mean of 2, 3, 4, 5
    assert sl.iqm(sl.as_scores([0, 1, 2, 3, 100])) == pytest.approx(2.0)  # n = 5: floor(1.25) = 1 cut each end
    assert sl.iqm(sl.as_scores([5, 1, 9])) == pytest.approx(5.0)  # n = 3: nothing cut, the mean
    # several tasks: all run x task scores pooled, then trimmed
    assert sl.iqm(sl.as_scores([[0, 4], [1, 5], [2, 6], [3, 7]])) == pytest.approx(3.5)


def test_mean_median_gap_and_dropped_runs():
    s = sl.summarize([0.2, 0.5, 0.9, float("nan")], target=1.0)
    assert (s.runs, s.tasks, s.dropped) == (3, 1, 1)
    assert s.mean.value == pytest.approx(1.6 / 3) and s.median.value == pytest.approx(0.5)
    assert s.optimality_gap.value == pytest.approx((0.8 + 0.5 + 0.1) / 3)
    assert sl.optimality_gap(sl.as_scores([1.0, 1.2, 0.5])) == pytest.approx(0.5 / 3)  # above target counts 0
    with pytest.raises(ValueError, match="shape"):
        sl.as_scores(np.zeros((2, 2, 2)))


def test_probability_of_improvement_hand_cases():
    def p(x, y):
        return float(sl.p_better(sl.as_scores(x), sl.as_scores(y)))
    assert p([1, 2, 3], [0, 0, 0]) == 1.0
    assert p([0, 0, 0], [1, 2, 3]) == 0.0
    assert p([1, 2], [1, 2]) == 0.5
    assert p([1, 2], [2, 3]) == pytest.approx((0 + 0 + 0.5 + 0) / 4)  # one tie of four pairs
    rng = np.random.default_rng(5)  # = the Mann-Whitney U / (n m)
    x, y = np.round(rng.uniform(size=9), 1), np.round(rng.uniform(size=7), 1)
    assert p(x, y) == pytest.approx(st.mannwhitneyu(x, y).statistic / 63)


def test_profile_is_the_fraction_above_tau():
    prof = sl.profile([0.2, 0.5, 0.9], taus=[0.0, 0.4, 0.5, 0.95])
    assert prof.fraction == pytest.approx([1.0, 2 / 3, 1 / 3, 0.0])  # strictly above tau
    assert np.isnan(prof.low).all() and np.isnan(prof.high).all()  # 3 runs: no band
    prof = sl.profile(np.linspace(0, 1, 20))
    assert np.all(prof.low <= prof.fraction + 1e-12) and np.all(prof.fraction <= prof.high + 1e-12)
    assert np.all(np.diff(prof.fraction) <= 0)  # a survival function


def test_power_examples():
    assert sl.runs_needed(0.15, 0.15, 0.05) == pytest.approx(141, abs=1.5)  # 7.85 x 0.045 / 0.0025
    assert sl.runs_needed(0.15, 0.15, 0.15) == pytest.approx(16, abs=0.5)
    # the smallest detectable difference inverts it: with 16 runs a side, about 0.15
    assert sl.detectable_difference(0.15, 0.15, 16, 16) == pytest.approx(0.15 * math.sqrt(15.7 / 16), rel=0.01)
    n = sl.runs_needed(0.1, 0.2, 0.07)
    assert sl.detectable_difference(0.1, 0.2, n, n) == pytest.approx(0.07)


def test_bootstrap_interval_constant_repeatable_and_around_the_estimate():
    c = sl.estimate(sl.mean, [0.7] * 8)
    assert (c.value, c.low, c.high) == pytest.approx((0.7, 0.7, 0.7))  # constant data: zero width
    x = np.random.default_rng(11).normal(0.6, 0.2, 12)
    a, b = sl.estimate(sl.iqm, x), sl.estimate(sl.iqm, x)
    assert (a.low, a.high) == (b.low, b.high)  # seeded: repeats exactly
    other = sl.estimate(sl.iqm, x, seed=1)
    assert (other.low, other.high) != (a.low, a.high) and abs(other.low - a.low) < 0.05  # another seed, same answer
    for f in (sl.mean, sl.median, sl.iqm):
        e = sl.estimate(f, x)
        assert e.low <= e.value <= e.high and e.high - e.low > 0


def test_bootstrap_agrees_with_scipy_bootstrap():
    x = np.random.default_rng(2).normal(10.0, 2.0, 40)
    ours = sl.estimate(sl.mean, x)
    ref = st.bootstrap((x,), np.mean, n_resamples=10_000, method="percentile",
                       random_state=np.random.default_rng(0)).confidence_interval
    assert ours.low == pytest.approx(ref.low, abs=0.1) and ours.high == pytest.approx(ref.high, abs=0.1)


def test_stratified_bootstrap_resamples_within_each_task():
    s = np.array([[0.0, 10.0], [1.0, 11.0], [2.0, 12.0]])
    boot = sl.resample(s, np.random.default_rng(0), 500)
    assert boot.shape == (500, 3, 2)
    assert set(np.unique(boot[:, :, 0])) <= {0.0, 1.0, 2.0} and set(np.unique(boot[:, :, 1])) <= {10.0, 11.0, 12.0}
    # every resample keeps one score per run per task: the per-task means stay inside each task's range
    assert np.all(boot[:, :, 1].mean(axis=1) >= 10.0)


def test_coverage_of_a_known_mean():
    """95 % percentile intervals of the mean of N(0.5, 0.1) samples of 20 runs cover 0.5 about 95 % of the time (the
    percentile bootstrap runs a little narrow at this n; the tolerance is generous and the generator seeded)."""
    rng = np.random.default_rng(123)
    reps = 200
    hits = 0
    for i in range(reps):
        e = sl.estimate(sl.mean, rng.normal(0.5, 0.1, 20), resamples=2000, seed=i)
        hits += e.low <= 0.5 <= e.high
    assert 0.85 <= hits / reps <= 0.99


def test_too_few_runs_give_no_interval():
    e = sl.estimate(sl.iqm, [0.5, 0.6, 0.7, 0.8])
    assert e.value == pytest.approx(0.65) and not e.has_interval and "too few" in e.note
    assert sl.estimate(sl.iqm, [0.5, 0.6, 0.7, 0.8, 0.9]).has_interval  # 5 runs: an interval
    c = sl.compare([0.9] * 3, [0.1] * 3, SUCCESS_PRACTICAL)
    assert c.verdict == sl.NO_DIFFERENCE and "too few" in c.why and not c.iqm_diff.has_interval
    assert c.p_improvement.value == 1.0 and not c.p_improvement.has_interval


def test_verdict_rule():
    thr = METRIC_BY_NAME["path_length"].practical  # 0.05 m
    small = sl.Estimate(0.02, 0.01, 0.03)
    assert sl.verdict(small, thr, False, ("A", "B"))[0] == sl.NO_DIFFERENCE  # excludes 0, below the threshold
    assert "below the threshold" in sl.verdict(small, thr, False)[1]
    assert sl.verdict(sl.Estimate(0.2, -0.01, 0.4), thr, False)[0] == sl.NO_DIFFERENCE  # includes 0
    assert sl.verdict(sl.Estimate(0.2, 0.1, 0.3), thr, False, ("A", "B"))[0] == "B better"  # A longer paths
    assert sl.verdict(sl.Estimate(-0.2, -0.3, -0.1), thr, False, ("A", "B"))[0] == "A better"
    assert sl.verdict(sl.Estimate(0.2, 0.1, 0.3), SUCCESS_PRACTICAL, True, ("A", "B"))[0] == "A better"
    assert sl.verdict(sl.Estimate(0.2, 0.1, 0.3), float("nan"), True)[0] == sl.NO_DIFFERENCE  # not judged


def test_compare_two_algorithms():
    rng = np.random.default_rng(4)
    x, y = rng.normal(0.85, 0.05, 10), rng.normal(0.6, 0.05, 10)
    c = sl.compare(x, y, SUCCESS_PRACTICAL, True, ("D3QN", "D2QN"))
    assert c.verdict == "D3QN better" and c.p_improvement.low > 0.5 and c.welch_p < 1e-4
    assert c.iqm_diff.low > 0 and c.mean_diff.value == pytest.approx(x.mean() - y.mean())
    assert c.runs_needed == pytest.approx(sl.runs_needed(x.std(ddof=1), y.std(ddof=1), SUCCESS_PRACTICAL))
    # lower-is-better: P(improvement) counts the lower score as the better one
    low = sl.compare(y, x, 0.05, higher_is_better=False, names=("A", "B"))
    assert low.p_improvement.value == pytest.approx(c.p_improvement.value) and low.verdict == "A better"
    # a tiny, consistent difference: interval excludes 0, below the threshold -> no difference established
    tiny = sl.compare(rng.normal(0.82, 0.003, 10), rng.normal(0.8, 0.003, 10), SUCCESS_PRACTICAL)
    assert tiny.iqm_diff.low > 0 and tiny.verdict == sl.NO_DIFFERENCE
    with pytest.raises(ValueError, match="tasks"):
        sl.compare(np.zeros((5, 2)), np.zeros((5, 3)), 0.05)


def test_welch_false_positive_rate_at_five_seeds():
    """Two groups of 5 runs of the same distribution: Welch's test rejects at about its level (How Many Random Seeds?
    checks this); so does the verdict rule's bootstrap interval much more often, which is why the verdict also asks
    for the practical threshold."""
    rng = np.random.default_rng(7)
    reps = 400
    welch = sum(sl.welch_p(rng.normal(0, 1, 5), rng.normal(0, 1, 5)) < 0.05 for _ in range(reps)) / reps
    assert 0.01 <= welch <= 0.10
    boot = 0
    for i in range(100):
        d = sl.estimate_two(lambda a, b: sl.mean(a) - sl.mean(b), rng.normal(0, 1, 5), rng.normal(0, 1, 5),
                            resamples=2000, seed=i)
        boot += not (d.low <= 0 <= d.high)
    assert boot / 100 > welch  # the percentile bootstrap at n = 5 is anti-conservative


def test_power_is_the_inverse_of_runs_needed():
    """At runs_needed seeds the power is 0.8; by hand: sx = sy = 0.1, delta 0.05, n = 10 gives
    Phi(0.05 / sqrt(0.002) - 1.95996) = Phi(-0.8419) = 0.1999."""
    n = sl.runs_needed(0.1, 0.1, 0.05)
    assert sl.power(0.1, 0.1, 0.05, n) == pytest.approx(0.8, abs=1e-9)
    assert sl.power(0.1, 0.1, 0.05, 10) == pytest.approx(0.1999, abs=1e-4)
    assert sl.power(0.1, 0.1, 0.05, 10) < sl.power(0.1, 0.1, 0.05, 20) < sl.power(0.1, 0.1, 0.05, 200)
    assert sl.power(0.0, 0.0, 0.05, 3) == 1.0
