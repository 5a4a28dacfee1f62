"""The report of a sweep or an experiment: what its trials' folders show, per configuration.

`collect` reads every trial (training.csv, result.json, the eval run folder), draws curves.png (the reward per
episode, average max Q and goals per attempt: the mean over seeds of a moving average, the range over seeds as a
band) and writes the evaluation package's report of the test runs into <report>/eval. `body` gives the markdown
that follows a report's own heading: the training table, the curves, success on the test goals per configuration
with a 95 % t interval across seeds, the grouped comparison (paired by goal and seed, Holm-adjusted; only between
configurations that ran the same test goals), one line per trial, and the trials that failed.
"""
from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .trial import finished_result

WINDOW = 20  # episodes in the curves' moving average
FINAL = 50  # episodes in the "final reward" window


def t_interval(values) -> tuple[float, float, float]:
    """Mean and 95 % Student-t interval (nan for fewer than 2 values)."""
    from tb3_eval_gui.stats import describe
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


def collect(trials: list, report: Path, failed: dict) -> Evidence:
    """`trials`: every Trial of the report (in configuration order); `failed`: {trial name: error} of this run."""
    from tb3_eval_gui.groups import GroupSpec, load_groups
    from tb3_eval_gui.report import write_report as write_eval_report
    from tb3_eval_gui.seedstats import aggregate_group, compare_all_groups
    from .curves import draw_bands, read_training_csv
    report.mkdir(parents=True, exist_ok=True)
    ev = Evidence(trials=list(trials))
    by_config = {}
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
    ev.aggs = {g.name: aggregate_group(g, "all") for g in groups}
    # compare only configurations that drove the same test goals (one goals file, the same for every trial)
    families = {}
    for g in groups:
        shas = goals_of.get(g.name, set())
        families.setdefault(next(iter(shas)) if len(shas) == 1 else id(g), []).append(g)
    for fam in families.values():
        if len(fam) > 1:
            ev.comps += compare_all_groups(fam)
        elif len(groups) > 1:
            ev.uncompared.append(fam[0].name)
    if groups:
        write_eval_report(report / "eval", [f"{s.name}={','.join(str(p) for p in s.paths)}" for s in specs],
                          log=io.StringIO())
    return ev


def body(ev: Evidence, failed: dict) -> list[str]:
    lines = ["## Training (in process, lockstep)", "",
             f"| config | preset | algorithm | seeds | reward, last {FINAL} episodes (mean, 95 % CI across seeds) | "
             f"reward range (min .. max) | average max Q, last {FINAL} episodes |",
             "|---|---|---|---|---|---|---|"]
    for c, n, (m, lo, hi), rmin, rmax, (qm, qlo, qhi) in ev.rows:
        lines.append(f"| {c.label} | {c.preset} | {c.algorithm} | {n} | {m:.1f} [{lo:.1f}, {hi:.1f}] | "
                     f"{rmin:.0f} .. {rmax:.0f} | {qm:.2f} [{qlo:.2f}, {qhi:.2f}] |")
    if ev.png:
        lines += ["", f"![reward per episode, average max Q and goals per attempt, mean over seeds with the range "
                      f"over seeds as a band (moving average over {WINDOW} episodes)](curves.png)"]
    lines += ["", "## Test goals (tb3_drl run folders, in process)", "",
              "| config | runs | episodes | success, mean over seeds (95 % CI across seeds) | pooled success "
              "(Wilson 95 %) | collisions | timeouts |", "|---|---|---|---|---|---|---|"]
    for name, a in ev.aggs.items():
        s, p = a.success_seeds, a.success
        lines.append(f"| {name} | {a.runs} | {a.episodes} | {100 * s.mean:.1f} % [{100 * s.ci_low:.1f}, "
                     f"{100 * s.ci_high:.1f}] | {100 * p.rate:.1f} % [{100 * p.ci_low:.1f}, {100 * p.ci_high:.1f}] | "
                     f"{a.collisions} | {a.timeouts} |")
    if ev.comps:
        lines += ["", "Success differences (a - b; mean over seeds of the per-seed difference, t interval across "
                      "seeds; exact McNemar on all goal pairs, Holm-adjusted over the whole comparison):", "",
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
        lines.append(f"| {t.name} | {r['checkpoint']['episode']} ({r['checkpoint']['chosen_by']}) | {val} | "
                     f"{100 * x['success']:.1f} % of {x['episodes']} | {x['collisions']} / {x['timeouts']} | "
                     f"{r.get('wall_seconds', 0):.0f} s |")
    if failed or ev.group_errors:
        lines += ["", "## Trials that failed", ""] + [f"- {k}: {v}" for k, v in failed.items()] + \
                 [f"- {e}" for e in ev.group_errors]
    return lines
