"""Groups of runs over training seeds: per-seed and pooled figures, the paired comparison, Holm, the practical
threshold rule, the report's headline and the window, on hand-made run folders with known numbers."""
import csv
import math
import os
import subprocess
import sys
from pathlib import Path

os.environ["QT_QPA_PLATFORM"] = "offscreen"

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from scipy import stats as st  # noqa: E402

import evalfixtures as fx  # noqa: E402
from tb3_eval_gui import groups, report, seedstats, stats, tables  # noqa: E402

SEEDS, N = 3, 10
GOALS = fx.goals(N)
# Group A reaches every goal; group B collides on the first FAILS[s] goals of seed s.
FAILS = (2, 1, 3)
LEN_A = [[1.0 + 0.05 * i + 0.1 * s for i in range(N)] for s in range(SEEDS)]
# B is longer by 1.0-1.2 mm on every goal: significant, far below the 0.05 m threshold. Same step times, so B is
# faster by ~0.0001 m/s: significant, below 0.01 m/s. Travel time (episodes.txt): B slower by 1 s: better A.
LEN_B = [[a + 0.001 + 0.0001 * (i % 3) for i, a in enumerate(row)] for row in LEN_A]
TT_A = [[10.0 + 0.2 * i for i in range(N)] for _ in range(SEEDS)]
TT_B = [[t + 1.0 + 0.01 * i for i, t in enumerate(row)] for row in TT_A]
SPAN = 10.0


def make_groups(root, seeds_a=None, seeds_b=None, order_b=(0, 1, 2)):
    root = Path(root)
    a, b = [], []
    for s in range(SEEDS):
        a.append(fx.write_line_run(root / "A" / f"s{s}", "A", LEN_A[s], ["goal"] * N, TT_A[s], SPAN,
                                   goal_list=GOALS, training_seed=None if seeds_a is None else seeds_a[s]))
        out = ["collision"] * FAILS[s] + ["goal"] * (N - FAILS[s])
        b.append(fx.write_line_run(root / "B" / f"s{s}", "B", LEN_B[s], out, TT_B[s], SPAN,
                                   goal_list=GOALS, training_seed=None if seeds_b is None else seeds_b[s]))
    return a, [b[k] for k in order_b]


def words(a, b):
    return ["A=" + ",".join(map(str, a)), "B=" + ",".join(map(str, b))]


def load(a, b):
    gs, errors = groups.load_groups(groups.parse_specs(words(a, b)))
    assert errors == []
    return gs


def test_holm_known_values():
    adj = stats.holm([0.01, 0.04, 0.03, float("nan")])
    assert adj[:3] == pytest.approx([0.03, 0.06, 0.06]) and math.isnan(adj[3])
    assert stats.holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])
    assert stats.holm([]) == []


def test_group_specs(tmp_path):
    a, b = make_groups(tmp_path)
    spec = groups.parse_spec(f"A={a[0]},{a[1]}")
    assert spec.name == "A" and spec.paths == (a[0], a[1])
    spec = groups.parse_spec(str(tmp_path / "B"))  # a folder of run folders
    assert spec.name == "B" and [p.name for p in spec.paths] == ["s0", "s1", "s2"]
    assert groups.parse_spec(str(a[0])) == groups.GroupSpec(None, (a[0],))  # a plain run: a group of one
    with pytest.raises(ValueError, match="no name before '='"):
        groups.parse_spec(f"={a[0]}")
    with pytest.raises(ValueError, match="no run folders after '='"):
        groups.parse_spec("A=")
    gs, errors = groups.load_groups(groups.parse_specs([f"A={a[0]},{tmp_path / 'nope'}"]))
    assert len(gs[0].models) == 1 and len(errors) == 1 and "group A:" in errors[0] and "nope" in errors[0]


def test_per_seed_and_pooled_figures(tmp_path):
    ga, gb = load(*make_groups(tmp_path))
    assert [m.label for m in gb.models] == ["B run 1", "B run 2", "B run 3"]
    agg = seedstats.aggregate_group(gb)
    rates = [(N - f) / N for f in FAILS]
    assert [a.success.rate for a in agg.per_seed] == pytest.approx(rates)
    k, n = sum(N - f for f in FAILS), SEEDS * N
    assert (agg.success.k, agg.success.n) == (k, n) == (24, 30)
    wilson = st.binomtest(k, n).proportion_ci(method="wilson")
    assert (agg.success.ci_low, agg.success.ci_high) == pytest.approx((wilson.low, wilson.high), abs=1e-9)
    half = st.t.ppf(0.975, SEEDS - 1) * np.std(rates, ddof=1) / math.sqrt(SEEDS)
    assert agg.success_seeds.mean == pytest.approx(0.8)
    assert 0.8 + half > 1  # the t interval across seeds is clipped to [0, 1]
    assert (agg.success_seeds.ci_low, agg.success_seeds.ci_high) == pytest.approx((0.8 - half, 1.0))
    reached = [LEN_B[s][i] for s in range(SEEDS) for i in range(FAILS[s], N)]
    assert agg.metrics["path_length"].n == 24
    assert agg.metrics["path_length"].mean == pytest.approx(np.mean(reached), abs=1e-6)
    for s, a in enumerate(agg.per_seed):
        assert a.metrics["path_length"].mean == pytest.approx(np.mean(LEN_B[s][FAILS[s]:]), abs=1e-6)
        assert a.metrics["mean_speed"].mean == pytest.approx(np.mean(LEN_B[s][FAILS[s]:]) / SPAN, abs=1e-6)
    assert seedstats.aggregate_group(ga).success.rate == 1.0


def test_paired_comparison_holm_and_threshold(tmp_path):
    ga, gb = load(*make_groups(tmp_path))
    c = seedstats.compare_groups(ga, gb)
    assert c.pairing == "by run order in the group" and len(c.seed_pairs) == 3
    # success: per-seed A - B = FAILS/N; pooled McNemar 6 : 0 -> p = 2 / 2^6; Holm over 7 judged -> not significant
    s = c.effect("success_rate")
    assert s.per_seed == pytest.approx([f / N for f in FAILS]) and s.mean == pytest.approx(0.2)
    assert s.pairs == 30 and s.p == pytest.approx(2 / 2 ** 6)
    assert s.p < 0.05 and s.p_holm >= 0.05 and s.better is None
    # path length: B longer by ~1 mm on each of the 24 goals both reached: significant after Holm, not "better"
    pl = c.effect("path_length")
    per = [np.mean([LEN_A[k][i] - LEN_B[k][i] for i in range(FAILS[k], N)]) for k in range(SEEDS)]
    assert pl.pairs == 24 and pl.per_seed == pytest.approx(per, abs=1e-6)
    assert pl.mean == pytest.approx(np.mean(per), abs=1e-6)
    half = st.t.ppf(0.975, 2) * np.std(per, ddof=1) / math.sqrt(3)
    assert (pl.ci_low, pl.ci_high) == pytest.approx((np.mean(per) - half, np.mean(per) + half), abs=1e-6)
    assert pl.p_holm < 1e-3 and abs(pl.mean) < pl.threshold == 0.05 and pl.better is None
    ms = c.effect("mean_speed")  # B faster by ~0.0001 m/s: significant, no win
    assert ms.mean == pytest.approx(-0.000111, abs=2e-5) and ms.p_holm < 1e-3 and ms.better is None
    # travel time: A quicker by 1.0-1.09 s: significant and above 0.5 s -> A is better
    tt = c.effect("travel_time")
    assert tt.mean < -1.0 and tt.p_holm < 1e-3 and tt.better == "A"
    assert c.effect("path_curvature").better is None  # straight lines: no difference
    # Holm: the family's adjusted p-values match Holm on the raw ones
    judged = [e for e in c.effects if e.judged]
    assert [e.p_holm for e in judged] == pytest.approx(stats.holm([e.p for e in judged]), nan_ok=True)
    assert [e.name for e in c.effects if not e.judged] == ["curvature_eq13_literal", "final_goal_distance"]
    aggs = {g.name: seedstats.aggregate_group(g) for g in (ga, gb)}
    head = tables.headline(c, aggs)
    text = "\n".join(head)
    assert "Travel time: **A is better**" in text
    assert "Significant but too small to matter: path length" in text and "mean speed" in text
    assert "Success rate:" in text and "no practical, significant difference" in head[1]


def test_pairing_by_recorded_training_seed(tmp_path):
    a, b = make_groups(tmp_path, seeds_a=[7, 8, 9], seeds_b=[7, 8, 9], order_b=(2, 0, 1))  # B listed 9, 7, 8
    ga, gb = load(a, b)
    assert gb.seeds == [9, 7, 8] and [m.label for m in gb.models] == ["B seed 9", "B seed 7", "B seed 8"]
    c = seedstats.compare_groups(ga, gb)
    assert c.pairing == "by the training seed in run.json"
    assert c.seed_pairs == [("A seed 7", "B seed 7"), ("A seed 8", "B seed 8"), ("A seed 9", "B seed 9")]
    assert c.effect("success_rate").per_seed == pytest.approx([f / N for f in FAILS])
    by_order = seedstats.compare_groups(*load(*make_groups(tmp_path / "o", order_b=(2, 0, 1))))
    assert by_order.effect("success_rate").per_seed == pytest.approx([FAILS[2] / N, FAILS[0] / N, FAILS[1] / N])


def test_grouped_report_command(tmp_path):
    a, b = make_groups(tmp_path)
    out = tmp_path / "rep"
    env = dict(os.environ, PYTHONPATH=":".join(p for p in sys.path if p), QT_QPA_PLATFORM="offscreen")
    r = subprocess.run([sys.executable, "-m", "tb3_eval_gui", "--report", str(out)] + words(a, b),
                       capture_output=True, text=True, timeout=180, env=env)
    assert r.returncode == 0, r.stderr
    md = (out / "summary.md").read_text()
    first = [ln for ln in md.splitlines() if ln.strip()][:15]
    assert first[0] == "# Model evaluation: A vs B"
    assert first[1].startswith("**A vs B**: 3 seed pair(s), paired by run order")
    assert any("Travel time: **A is better**" in ln and "95% CI across seeds" in ln for ln in first)
    assert any(ln.startswith("- Success rate: A 100.0%") and "B 80.0% [95% CI across seeds" in ln
               for ln in first)
    assert "| Mean speed | 0.01 m/s | higher |" in md  # the thresholds are printed
    rows = list(csv.DictReader(open(out / "summary.csv")))
    keys = [(r["group"], r["run"], r["quantity"]) for r in rows]
    assert len(keys) == len(set(keys))
    pooled = {r["quantity"]: r for r in rows if r["group"] == "B" and r["run"] == ""}
    assert float(pooled["success_rate"]["value"]) == pytest.approx(0.8) and pooled["success_rate"]["n"] == "30"
    seed_mean = [r for r in rows if r["group"] == "B" and r["run"] == "seed mean"]
    assert len(seed_mean) == 1 and float(seed_mean[0]["mean"]) == pytest.approx(0.8)
    per_run = [float(r["value"]) for r in rows if r["group"] == "B" and r["run"].startswith("B run")
               and r["quantity"] == "success_rate"]
    assert per_run == pytest.approx([0.8, 0.9, 0.7])
    paired = list(csv.DictReader(open(out / "paired.csv")))
    tt = next(r for r in paired if r["quantity"] == "Travel time")
    assert tt["better"] == "A" and tt["seed pairs"] == "3"
    pl = next(r for r in paired if r["quantity"] == "Path length")
    assert pl["better"] == "- (below threshold)"
    # a folder per group gives the same groups
    r2 = subprocess.run([sys.executable, "-m", "tb3_eval_gui", "--report", str(tmp_path / "rep2"),
                         str(tmp_path / "A"), str(tmp_path / "B")], capture_output=True, text=True, timeout=180,
                        env=env)
    assert r2.returncode == 0, r2.stderr
    assert (tmp_path / "rep2" / "paired.csv").read_text() == (out / "paired.csv").read_text()


def test_window_opens_groups(qtbot, keep_window, tmp_path):
    from tb3_eval_gui.app import MainWindow
    a, b = make_groups(tmp_path)
    w = MainWindow(words(a, b))
    keep_window(w)
    w.show()
    qtbot.waitExposed(w)
    assert [g.name for g in w.groups] == ["A", "B"] and len(w.models) == 6
    assert len(set(w.colours)) == 6  # a shade per seed
    header = [w.stats_table.horizontalHeaderItem(j).text() for j in range(w.stats_table.columnCount())]
    assert header == ["quantity", "A", "B"]
    per_seed = next(i for i in range(w.stats_table.rowCount())
                    if w.stats_table.item(i, 0).text() == "success rate per seed")
    assert w.stats_table.item(per_seed, 2).text() == "80.0% / 90.0% / 70.0%"
    w.tabs.setCurrentIndex(3)
    qtbot.waitUntil(lambda: w.cmp_table.isVisible(), timeout=30000)
    t = w.cmp_table
    rows = {t.item(i, 0).text(): i for i in range(t.rowCount())}
    assert t.item(rows["Travel time"], 3).text() == "A (>= 0.5 s)"
    assert t.item(rows["Path length"], 3).text() == "no: below 0.05 m"
    assert t.item(rows["Success rate"], 3).text() == "no (threshold 5 pp)"
    assert "Holm p = " in t.item(rows["Path length"], 2).text() and "(n=24)" in t.item(rows["Path length"], 2).text()
    assert [t.item(0, j).text() for j in range(2)] == ["A vs B", "3 seed pair(s), paired by run order in the group"]
    # the table fits: no horizontal scrolling needed to read p-values and "better"
    assert t.horizontalScrollBar().maximum() == 0
    assert sum(t.columnWidth(j) for j in range(t.columnCount())) <= t.viewport().width() + 1


def test_window_shows_the_seed_level_rows(qtbot, keep_window, tmp_path):
    """Groups whose runs record training seeds: the comparison tab adds the seed-level rows; with 3 seeds a group there
    is no bootstrap interval and no verdict, and the table still fits."""
    import gc
    from tb3_eval_gui.app import MainWindow
    gc.collect()  # the previous test's window, freed now rather than by a collection inside this one's paint events
    a, b = make_groups(tmp_path, seeds_a=[7, 8, 9], seeds_b=[7, 8, 9])
    w = MainWindow(words(a, b))
    keep_window(w)
    w.show()
    qtbot.waitExposed(w)
    w.tabs.setCurrentIndex(3)
    qtbot.waitUntil(lambda: w.cmp_table.isVisible(), timeout=30000)
    t = w.cmp_table
    rows = {t.item(i, 0).text(): i for i in range(t.rowCount())}
    assert t.item(rows["A vs B, seed level"], 1).text() == "3 and 3 seeds"
    tt = rows["Travel time, seed level"]
    assert t.item(tt, 1).text().startswith("IQM -1.") and "no CI: 3 run(s): too few" in t.item(tt, 1).text()
    assert t.item(tt, 2).text().startswith("P(a better) 1.00 (no CI)") and t.item(tt, 3).text() == \
        "no difference established"
    assert t.item(rows["Travel time"], 3).text() == "A (>= 0.5 s)"  # the pooled rows stay
    assert "Seed level" in w.cmp_note.text()
    assert t.horizontalScrollBar().maximum() == 0


def _mixed_goals_group(root):
    """Group M: run s0 of the 12 goals of GOALS, run s1 of their first 3, run s2 of 12 other goals."""
    root = Path(root)
    other = fx.goals(N, seed=99)
    runs = [fx.write_line_run(root / "M" / f"s{s}", "M", LEN_A[s][:n], ["goal"] * n, TT_A[s][:n], SPAN,
                              goal_list=gl[:n]) for s, (n, gl) in enumerate(((N, GOALS), (3, GOALS), (N, other)))]
    same = fx.write_line_run(root / "S" / "s0", "S", LEN_A[0], ["goal"] * N, TT_A[0], SPAN, goal_list=GOALS)
    return runs, same


def test_a_group_of_runs_of_different_goals_is_warned_about(tmp_path):
    runs, same = _mixed_goals_group(tmp_path)
    gs, errors = groups.load_groups(groups.parse_specs(["M=" + ",".join(map(str, runs)), f"S={same},{same}"]))
    assert errors == []
    (warning,) = gs[0].warnings
    assert warning.startswith(f"group M: its runs ran different goals ({N} goals of goals.txt: {runs[0]}; 3 goals "
                              f"of goals.txt: {runs[1]}; {N} goals of goals.txt (other goals): {runs[2]}); the "
                              f"group's statistics pool them ({2 * N + 3} episodes)")
    assert gs[1].warnings == []  # the same goals in every run: nothing to say


def test_window_lists_the_warning_about_a_group_of_runs_of_different_goals(qtbot, keep_window, tmp_path):
    from tb3_eval_gui.app import MainWindow
    runs, _same = _mixed_goals_group(tmp_path)
    w = MainWindow(["M=" + ",".join(map(str, runs))])
    keep_window(w)
    assert any(m.startswith("group M: its runs ran different goals") and str(runs[1]) in m for m in w.messages)
    assert "group M: its runs ran different goals" in w.msg_list.toPlainText()
