"""The report of a sweep or an experiment: what its trials' folders show, per configuration.

`collect` reads every trial (training.csv, result.json, the eval run folder), draws curves.png (the reward per
episode, average max Q and goals per attempt: the mean over seeds of a moving average, the range over seeds as a
band) and writes the evaluation package's report of the test runs into <report>/eval. `body` gives the markdown
that follows a report's own heading: the training table, the curves, success on the test goals per configuration
(the IQM over seeds with its stratified bootstrap interval, the seeds reaching 95 %, and the mean with a 95 % t
interval across seeds), the grouped comparison (paired by goal and seed, Holm-adjusted; only between
configurations that ran the same test goals; labelled as about these trained models), one line per trial, and the
trials that failed.
"""
from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tb3_eval_gui import seed_level
from tb3_eval_gui.groups import Group, GroupSpec, load_groups
from tb3_eval_gui.report import write_report as write_eval_report
from tb3_eval_gui.seedstats import aggregate_group, compare_all_groups
from tb3_eval_gui.stats import describe
from tb3_eval_gui.wanderstats import aggregate_wander_group, compare_all_wander_groups, is_wander_group
from tb3_studies.reward_onset import FLATTEN_SHARE, FLATTEN_WINDOW, flatten_episode  # noqa: F401 (re-exported)
from tb3_studies.trial import Config, Trial, extra_eval_dir, finished_result, shown
from turtlebot3_dqn.learning.curves import draw_bands, read_training_csv

WINDOW = 20  # episodes in the curves' moving average
FINAL = 50  # episodes in the "final reward" window
SEED_TARGET = 0.95  # a seed "solves" the test goals at this success rate (the tuned presets' target)


def seed_level_cells(rates) -> tuple[str, str]:
    """The test table's seed-level cells of one configuration's per-seed success rates: the IQM over seeds with its
    95 % stratified bootstrap interval (or why there is none), and how many seeds reach SEED_TARGET."""
    est = seed_level.estimate(seed_level.iqm, list(rates))
    iqm = f"{100 * est.value:.1f} %" + (f" [{100 * est.low:.1f}, {100 * est.high:.1f}]" if est.has_interval
                                         else f" ({est.note})")
    reached = sum(1 for r in rates if r >= SEED_TARGET - 1e-12)
    return iqm, f"{reached} of {len(rates)}"


def t_interval(values) -> tuple[float, float, float]:
    """Mean and 95 % Student-t interval (nan for fewer than 2 values)."""
    s = describe(np.asarray(values, dtype=float))
    return s.mean, s.ci_low, s.ci_high


@dataclass
class Evidence:
    rows: list = field(default_factory=list)  # (config, seeds, final reward CI, min, max, max-Q CI)
    png: Path | None = None
    aggs: dict = field(default_factory=dict)  # config label -> seedstats.GroupAggregate
    comps: list = field(default_factory=list)  # seedstats.GroupComparison
    uncompared: list = field(default_factory=list)  # labels whose test goals no other configuration ran
    results: dict = field(default_factory=dict)  # trial name -> result.json (finished trials)
    trials: list = field(default_factory=list)
    group_errors: list = field(default_factory=list)
    flatten: dict = field(default_factory=dict)  # config label -> [flatten_episode per seed]
    wander: dict = field(default_factory=dict)  # config label -> wanderstats.WanderGroup (wander tasks' tests)
    wander_comps: list = field(default_factory=list)  # wanderstats.WanderComparison


def collect(trials: list, report: Path, failed: dict) -> Evidence:
    """`trials`: every Trial of the report (in configuration order); `failed`: {trial name: error} of this run."""
    report.mkdir(parents=True, exist_ok=True)
    ev = Evidence(trials=list(trials))
    by_config: dict[str, tuple[Config, list[Trial]]] = {}  # label -> (config, its trials)
    for t in trials:
        by_config.setdefault(t.config.label, (t.config, []))[1].append(t)
        result = finished_result(t)
        if result is not None:
            ev.results[t.name] = result
    curves, specs, goals_of = {}, [], {}
    for label, (c, ts) in by_config.items():
        ok = [t for t in ts if t.name not in failed and (t.train_dir / "training.csv").is_file()]
        cols = []
        for t in ok:
            try:
                cols.append(read_training_csv(t.train_dir / "training.csv"))
            except ValueError:
                continue
        if cols:
            curves[label] = cols
            ev.flatten[label] = [flatten_episode(x["score"]) for x in cols]
            final = [float(np.mean(x["score"][-FINAL:])) for x in cols]
            qs = [float(np.mean(x["max_q"][-FINAL:])) for x in cols]
            ev.rows.append((c, len(cols), t_interval(final), float(min(x["score"].min() for x in cols)),
                            float(max(x["score"].max() for x in cols)), t_interval(qs)))
        done = [t for t in ts if t.name in ev.results]
        if done:
            specs.append(GroupSpec(label, tuple(t.eval_dir for t in done)))
            goals_of[label] = {ev.results[t.name]["test"].get("goals_sha256") for t in done}
    ev.png = draw_bands(curves, report / "curves.png", WINDOW) if curves else None
    groups, ev.group_errors = load_groups(specs) if specs else ([], [])
    wander = [g for g in groups if is_wander_group(g)]
    groups = [g for g in groups if not is_wander_group(g)]
    ev.wander = {g.name: aggregate_wander_group(g) for g in wander}
    ev.wander_comps = compare_all_wander_groups(wander)
    ev.aggs = {g.name: aggregate_group(g, "all") for g in groups}
    # compare only configurations that drove the same test goals (one goals file, the same for every trial)
    families: dict[str | int, list[Group]] = {}  # the one goals sha256 of a group (else its id) -> groups
    for g in groups:
        shas = goals_of.get(g.name, set())
        families.setdefault(next(iter(shas)) if len(shas) == 1 else id(g), []).append(g)
    for fam in families.values():
        if len(fam) > 1:
            ev.comps += compare_all_groups(fam)
        elif len(groups) > 1:
            ev.uncompared.append(fam[0].name)
    if groups or wander:
        write_eval_report(report / "eval", specs, log=io.StringIO())  # GroupSpecs: a label may hold '='
    for folder, folder_specs in other_test_specs(ev).items():  # their maps (failures.png) and seed-level summary
        try:
            write_eval_report(report / folder, folder_specs, log=io.StringIO())
        except ValueError as e:  # none of its runs could be opened: say so beside the failed trials
            ev.group_errors.append(f"report/{folder}: {e}")
    return ev


def other_test_specs(ev: Evidence) -> dict[str, list[GroupSpec]]:
    """{report subfolder: a GroupSpec per configuration} for the tests beside the main one: each extra goals file
    (eval_<stem>/) and the chained test (eval_chained/), from the finished trials' results."""
    runs: dict[str, dict[str, list[Path]]] = {}  # report subfolder -> config label -> run folders
    for t in ev.trials:
        test = (ev.results.get(t.name) or {}).get("test", {})
        dirs = [extra_eval_dir(t, g) for g in t.extra_test_goals if Path(g).stem in (test.get("extra") or {})]
        for run_dir in dirs + [t.chained_dir] * bool(test.get("chained")):
            runs.setdefault(run_dir.name, {}).setdefault(t.config.label, []).append(run_dir)
    return {folder: [GroupSpec(label, tuple(dirs)) for label, dirs in configs.items()]
            for folder, configs in runs.items()}


CHAINED = ("Also tested chained: the test goals driven one after the other, each from where the last one ended, "
           "the simulation reset only after a failure (the reference's protocol and tb3_drl.py's; run folders "
           "eval_chained/, their report and failure maps in eval_chained/ beside this one):")


def extra_test_lines(ev: Evidence) -> list[str]:
    """A table per extra goals file (Trial.extra_test_goals) and for the chained test (Trial.chained_test): each
    configuration's success there, seed-level."""
    by_set: dict[str, dict[str, list[dict]]] = {}  # caption -> config label -> the trials' tests there
    for t in ev.trials:
        test = (ev.results.get(t.name) or {}).get("test", {})
        for stem, extra in (test.get("extra") or {}).items():
            caption = (f"Also tested on `{stem}.txt` (each trial's chosen checkpoint, every goal from the spawn "
                       f"point; run folders eval_{stem}/, their report and failure maps in eval_{stem}/ beside this "
                       "one):")
            by_set.setdefault(caption, {}).setdefault(t.config.label, []).append(extra)
        if test.get("chained"):
            by_set.setdefault(CHAINED, {}).setdefault(t.config.label, []).append(test["chained"])
    lines: list[str] = []
    for caption, configs in by_set.items():
        lines += ["", caption, "",
                  "| config | runs | episodes | success, IQM over seeds (95 % stratified bootstrap) | seeds at "
                  f"{100 * SEED_TARGET:.0f} % or more | success, mean over seeds (95 % CI across seeds) | collisions "
                  "| timeouts |", "|---|---|---|---|---|---|---|---|"]
        for label, tests in configs.items():
            rates = [x["success"] for x in tests]
            iqm, reached = seed_level_cells(rates)
            m, lo, hi = t_interval(rates)
            ci = f"{100 * m:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]" if len(rates) > 1 else f"{100 * m:.1f} %"
            lines.append(f"| {label} | {len(tests)} | {sum(x['episodes'] for x in tests)} | {iqm} | {reached} | {ci} | "
                         f"{sum(x['collisions'] for x in tests)} | {sum(x['timeouts'] for x in tests)} |")
    return lines


def body(ev: Evidence, failed: dict) -> list[str]:
    lines = ["## Training (in process, lockstep)", "",
             f"| config | preset | algorithm | seeds | reward, last {FINAL} episodes (mean, 95 % CI across seeds) | "
             f"reward range (min .. max) | average max Q, last {FINAL} episodes |",
             "|---|---|---|---|---|---|---|"]
    for c, n, (m, lo, hi), rmin, rmax, (qm, qlo, qhi) in ev.rows:
        lines.append(f"| {c.label} | {shown(c.preset)} | {c.algorithm} | {n} | {m:.1f} [{lo:.1f}, {hi:.1f}] | "
                     f"{rmin:.0f} .. {rmax:.0f} | {qm:.2f} [{qlo:.2f}, {qhi:.2f}] |")
    if ev.flatten:
        lines += ["", f"Where each training curve flattens (the first episode at which the {FLATTEN_WINDOW}-episode "
                      f"moving average of the reward has made {FLATTEN_SHARE:.0%} of its rise from episode "
                      f"{FLATTEN_WINDOW} to the last; 'no rise' when it ends no higher than it began), per seed: "
                      + "; ".join(f"{k} {', '.join('no rise' if e is None else str(e) for e in v)}"
                                  for k, v in ev.flatten.items()) + "."]
    if ev.png:
        lines += ["", f"![reward per episode, average max Q and goals per attempt, mean over seeds with the range "
                      f"over seeds as a band (moving average over {WINDOW} episodes)](curves.png)"]
    if ev.wander:
        lines += wander_lines(ev)
    if ev.aggs:
        lines += ["", "## Test goals (tb3_drl run folders, in process)", "",
                  "| config | runs | episodes | success, IQM over seeds (95 % stratified bootstrap) | seeds at "
                  f"{100 * SEED_TARGET:.0f} % or more | success, mean over seeds (95 % CI across seeds) | pooled "
                  "success (Wilson 95 %) | collisions | timeouts |", "|---|---|---|---|---|---|---|---|---|"]
    for name, a in ev.aggs.items():
        s, p = a.success_seeds, a.success
        iqm, reached = seed_level_cells([r.success.rate for r in a.per_seed])
        lines.append(f"| {name} | {a.runs} | {a.episodes} | {iqm} | {reached} | {100 * s.mean:.1f} % "
                     f"[{100 * s.ci_low:.1f}, {100 * s.ci_high:.1f}] | {100 * p.rate:.1f} % [{100 * p.ci_low:.1f}, "
                     f"{100 * p.ci_high:.1f}] | {a.collisions} | {a.timeouts} |")
    lines += extra_test_lines(ev)
    if ev.comps:
        lines += ["", "Success differences (a - b; mean over seeds of the per-seed difference, t interval across "
                      "seeds; exact McNemar on all goal pairs, Holm-adjusted over the whole comparison). About these "
                      "particular trained models on these goals (pooled per-goal tests), not about the "
                      "configurations over training seeds:", "",
                  "| a | b | difference | 95 % CI | Holm p | better |", "|---|---|---|---|---|---|"]
        for cmp in ev.comps:
            e = cmp.effect("success_rate")
            lines.append(f"| {cmp.a} | {cmp.b} | {100 * e.mean:+.1f} pp | [{100 * e.ci_low:+.1f}, "
                         f"{100 * e.ci_high:+.1f}] | {e.p_holm:.3g} | {e.better or 'neither'} |")
        lines += ["", "Path length, curvature and travel time of the reached goals: eval/summary.md."]
    if ev.uncompared:
        lines += ["", f"Not compared (no other configuration ran their test goals): {', '.join(ev.uncompared)}."]
    lines += ["", "## Trials", "", "| trial | checkpoint (chosen by) | validation success | test success | "
              "collisions / timeouts | wall time of the last attempt |", "|---|---|---|---|---|---|"]
    for t in ev.trials:
        r = ev.results.get(t.name)
        if r is None:
            lines.append(f"| {t.name} | {'failed: ' + failed[t.name] if t.name in failed else 'not finished'} "
                         f"| | | | |")
            continue
        v, x = r.get("validation"), r["test"]
        val = f"{100 * v['success']:.1f} % of {v['episodes']}" if v else ""
        if x.get("objective") == "wander":
            lines.append(f"| {t.name} | {r['checkpoint']['episode']} ({r['checkpoint']['chosen_by']}) | | coverage "
                         f"{100 * x['coverage']:.1f} %, collision-free {100 * x['success']:.1f} % of "
                         f"{x['episodes']} | {x['collisions']} / {x['timeouts']} | {r.get('wall_seconds', 0):.0f} s |")
            continue
        lines.append(f"| {t.name} | {r['checkpoint']['episode']} ({r['checkpoint']['chosen_by']}) | {val} | "
                     f"{100 * x['success']:.1f} % of {x['episodes']} | {x['collisions']} / {x['timeouts']} | "
                     f"{r.get('wall_seconds', 0):.0f} s |")
    if failed or ev.group_errors:
        lines += ["", "## Trials that failed", ""] + [f"- {k}: {v}" for k, v in failed.items()] + \
                 [f"- {e}" for e in ev.group_errors]
    return lines


def wander_lines(ev: Evidence) -> list[str]:
    """The wander tasks' test: coverage and the other wander metrics per configuration (mean and 95 % t interval
    across seeds), then the paired differences (by training seed, Holm-adjusted per comparison)."""
    lines = ["", "## Wander test episodes (run folders, in process)", "",
             "Coverage: the share of the test world's free area swept by the robot's footprint (tb3_eval_gui, "
             "\"Wander metrics\"); all episodes of a run together, and the mean of the episodes' own.", "",
             "| config | runs | episodes | coverage, all episodes (95 % CI across seeds) | coverage per episode | "
             "distance (m) | collisions | collision-free episodes | time to first collision (s) |",
             "|---|---|---|---|---|---|---|---|---|"]

    def ci(s, pct=False):
        f = (lambda v: f"{100 * v:.1f} %") if pct else (lambda v: f"{v:.1f}")
        return f"{f(s.mean)} [{f(s.ci_low)}, {f(s.ci_high)}]" if s.n >= 2 else (f(s.mean) if s.n else "—")
    for name, w in ev.wander.items():
        s = w.summaries
        lines.append(f"| {name} | {len(w.runs)} | {w.episodes} | {ci(s['coverage'], True)} | "
                     f"{ci(s['episode_coverage'], True)} | {ci(s['distance'])} | {w.collisions} | "
                     f"{ci(s['collision_free_rate'], True)} | {ci(s['time_to_first_collision'])} |")
    if ev.wander_comps:
        lines += ["", "Differences a - b (mean of the per-seed differences, t interval across seeds, paired t test, "
                      "Holm-adjusted over each comparison's quantities; seeds paired by number, not the verdict's "
                      "seed-level rule):", "",
                  "| a | b | coverage | 95 % CI | Holm p | distance (m) | 95 % CI | Holm p |",
                  "|---|---|---|---|---|---|---|---|"]
        for cmp in ev.wander_comps:
            e = {x.name: x for x in cmp.effects}
            c, d = e["coverage"], e["distance"]
            lines.append(f"| {cmp.a} | {cmp.b} | {100 * c.mean:+.1f} pp "
                         f"| [{100 * c.ci_low:+.1f}, {100 * c.ci_high:+.1f}] | {c.p_holm:.3g} "
                         f"| {d.mean:+.1f} | [{d.ci_low:+.1f}, {d.ci_high:+.1f}] | {d.p_holm:.3g} |")
    return lines
