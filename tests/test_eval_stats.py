"""tb3_eval_gui.stats and analysis on data with known answers."""
import math

import numpy as np
import pytest

import evalfixtures as fx
from tb3_eval_gui import analysis, groups, seedstats, stats, tables
from tb3_eval_gui.run_reader import read_run

T_975_DF4 = 2.7764451051977987


def test_describe():
    s = stats.describe([1, 2, 3, 4, 5, float("nan")])
    assert (s.n, s.mean, s.median) == (5, 3.0, 3.0)
    assert s.std == pytest.approx(math.sqrt(2.5))
    half = T_975_DF4 * math.sqrt(2.5) / math.sqrt(5)
    assert (s.ci_low, s.ci_high) == (pytest.approx(3 - half), pytest.approx(3 + half))
    one = stats.describe([7.0])
    assert one.n == 1 and one.mean == 7.0 and math.isnan(one.std) and math.isnan(one.ci_low)
    assert stats.describe([]).n == 0


def test_wilson_interval():
    p = stats.proportion(8, 10)
    assert p.rate == 0.8
    assert (p.ci_low, p.ci_high) == (pytest.approx(0.4902, abs=1e-4), pytest.approx(0.9433, abs=1e-4))
    assert stats.proportion(0, 5).ci_low == 0.0 and stats.proportion(5, 5).ci_high == 1.0
    assert math.isnan(stats.proportion(0, 0).rate)


def test_paired_known_values():
    b = np.array([10.0, 10, 10, 10, 10])
    a = b + [1, 2, 3, 4, 5]
    r = stats.paired(a, b)
    assert (r.n, r.mean_diff, r.median_diff) == (5, 3.0, 3.0)
    assert r.ttest_p == pytest.approx(0.013236, abs=1e-5)  # t = 4.2426, df 4
    assert r.wilcoxon_p == pytest.approx(2 / 32)  # exact: all five differences positive
    half = T_975_DF4 * math.sqrt(2.5) / math.sqrt(5)
    assert r.ci_low == pytest.approx(3 - half)


def test_paired_edge_cases():
    r = stats.paired([1, 2, 3], [1, 2, 3])
    assert r.mean_diff == 0 and r.wilcoxon_p == 1.0 and r.ttest_p == 1.0
    r = stats.paired([1, float("nan"), 3], [0, 1, 1])
    assert r.n == 2 and r.mean_diff == 1.5
    assert stats.paired([], []).n == 0
    with pytest.raises(ValueError):
        stats.paired([1, 2], [1])


def test_mcnemar():
    a = [True] * 8 + [False] * 2 + [True] * 5
    b = [False] * 8 + [True] * 2 + [True] * 5
    only_a, only_b, p = stats.mcnemar(a, b)
    assert (only_a, only_b) == (8, 2)
    assert p == pytest.approx(2 * (1 + 10 + 45) / 1024)
    assert stats.mcnemar([True], [True])[2] == 1.0


def test_aggregate_counts(tmp_path):
    model = analysis.measure(read_run(fx.write_run(tmp_path / "r", n_episodes=12, seed=3)))
    agg = analysis.aggregate(model)
    outcomes = [m.outcome for m in model.metrics]
    assert agg.episodes == 12
    assert agg.success.k == outcomes.count("goal")
    assert agg.collisions == outcomes.count("collision") and agg.timeouts == outcomes.count("timeout")
    assert agg.metrics["path_length"].n == outcomes.count("goal")
    assert analysis.aggregate(model, "all").metrics["path_length"].n == 12
    with pytest.raises(ValueError):
        analysis.aggregate(model, "some")


def test_comparison_on_same_goals(tmp_path):
    a, b = fx.two_runs(tmp_path, 30)
    (ma, mb), errors = analysis.load_models([a, b])
    assert errors == []
    c = analysis.compare(ma, mb)
    assert c.warning is None and c.common == 30
    both = sum(x.succeeded and y.succeeded for x, y in zip(ma.metrics, mb.metrics))
    assert c.both_reached == both == c.metrics["path_length"].n
    # the weaving model turns more: the straight one wins on curvature (a group of one run each)
    gs, _ = groups.load_groups(groups.parse_specs([a, b]))
    gc = seedstats.compare_groups(*gs)
    assert gc.effect("path_curvature").better == "d3qn"
    assert gc.effect("path_curvature").mean == pytest.approx(c.metrics["path_curvature"].mean_diff)
    aggs = {g.name: seedstats.aggregate_group(g) for g in gs}
    assert any("d3qn is better" in s for s in tables.headline(gc, aggs))


def test_comparison_on_different_goal_sets(tmp_path):
    g = fx.goals(12)
    a = fx.write_run(tmp_path / "a", "a", goal_list=g[:10], seed=1)
    b = fx.write_run(tmp_path / "b", "b", goal_list=g[4:12], seed=1)
    (ma, mb), _ = analysis.load_models([a, b])
    c = analysis.compare(ma, mb)
    assert c.common == 6 and "goal sets differ" in c.warning and "6 common goals" in c.warning
    pairs, _ = analysis.match_episodes(ma, mb)
    assert all((x.goal_x, x.goal_y) == (y.goal_x, y.goal_y) for x, y in pairs)


def test_duplicate_labels_get_numbers(tmp_path):
    a = fx.write_run(tmp_path / "a", "same", 2)
    b = fx.write_run(tmp_path / "b", "same", 2)
    models, _ = analysis.load_models([a, b, tmp_path / "missing"])
    assert [m.label for m in models] == ["same #1", "same #2"]
    assert len(analysis.load_models([tmp_path / "missing"])[1]) == 1
