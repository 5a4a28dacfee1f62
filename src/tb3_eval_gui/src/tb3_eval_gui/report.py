"""Headless report: summary.csv, summary.md, episodes.csv, paths.png, distributions.png and, when a run fails
somewhere, failures.png in one folder (with seed_level.csv and seed_profile.png when two groups' runs record their
training seeds); for wander runs (no goal) wander.csv, wander_runs.csv, wander_episodes.csv, coverage.png (and
wander_paired.csv) instead of the goal files, both when the report holds both kinds."""
from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

from . import groups as grp
from . import seed_level_report, seedstats, tables, wanderstats
from .metrics import METRICS
from .wander import WANDER_METRICS


def parse_episodes(text: str | None) -> list[int] | None:
    """'0,1,5-7' -> [0, 1, 5, 6, 7]; None or '' -> None."""
    if not text:
        return None
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            if "-" in part[1:]:
                a, b = part.split("-", 1)
                out.extend(range(int(a), int(b) + 1))
            else:
                out.append(int(part))
        except ValueError:
            raise ValueError(f"--episodes: {part!r} is not an episode number or range like 3-5") from None
    return out


def _stat_row(group, run, quantity, unit, subset, summary):
    m = summary
    return [group, run, quantity, unit, subset, m.n, "", m.mean, m.median, m.std, m.ci_low, m.ci_high, "t"]


def summary_rows(gaggs):
    """Long format, one row per (group, run, quantity): run "" = pooled over the group's runs, "seed mean" = the
    mean of the per-seed values with a t interval across seeds, else the run's own figures."""
    header = ["group", "run", "quantity", "unit", "subset", "n", "value", "mean", "median", "std", "ci_low",
              "ci_high", "ci_method"]
    rows = []
    for g in gaggs:
        levels = [("", g.episodes, g.success, g.collisions, g.timeouts, g.metrics)]
        if g.runs > 1:  # a group of one is its run: listed once
            levels += [(a.label, a.episodes, a.success, a.collisions, a.timeouts, a.metrics) for a in g.per_seed]
        for run, n, succ, coll, tout, metrics in levels:
            rows.append([g.name, run, "episodes", "", "all", n, n, "", "", "", "", "", ""])
            rows.append([g.name, run, "success_rate", "", "all", succ.n, succ.rate, "", "", "", succ.ci_low,
                         succ.ci_high, "Wilson"])
            rows.append([g.name, run, "collisions", "", "all", n, coll, "", "", "", "", "", ""])
            rows.append([g.name, run, "timeouts", "", "all", n, tout, "", "", "", "", "", ""])
            rows += [_stat_row(g.name, run, info.name, info.unit, g.subset, metrics[info.name]) for info in METRICS]
        if g.runs > 1:
            s = g.success_seeds
            rows.append([g.name, "seed mean", "success_rate", "", "all", s.n, "", s.mean, s.median, s.std, s.ci_low,
                         s.ci_high, "t across seeds"])
    return header, rows


def write_episodes_csv(path, groups) -> None:
    names = ["episode", "goal_x", "goal_y", "succeeded", "outcome", "steps"] + [i.name for i in METRICS]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["group", "model", "run"] + names)
        for g in groups:
            for m in g.models:
                for e in m.metrics:
                    d = e.as_dict()
                    w.writerow([g.name, m.label, str(m.run.path)] + [d[n] for n in names])


def _method(subset: str) -> list[str]:
    over = "the goals each run reached" if subset == "success" else "all episodes"
    return [f"Metrics over {over}. Pooled: every episode of every run of the group (t interval of the mean). "
            "Success: pooled k/n with the Wilson interval, and the mean of the per-seed rates with a Student-t "
            "interval across seeds (n = seeds).", "",
            "Paired comparison: runs paired by training seed when run.json records one for every run (`model.seed`), "
            "else by their order in the group; within a seed pair, episodes paired by goal (success: every common "
            "goal; path metrics: the goals both reached). Effect = mean over seeds of the per-seed mean difference "
            "a - b, with a Student-t 95 % interval across seeds. Test on all pooled pairs: Wilcoxon signed-rank "
            "(metrics), exact McNemar on the summed discordant goals (success); with a handful of seeds a test "
            "across seeds has almost no power, so the pooled test asks whether these trained models differ on "
            "these goals and the across-seed interval shows how much the seeds disagree. p-values Holm-adjusted "
            "over the judged quantities. **Better** = Holm p < 0.05 AND |effect| >= the practical threshold below, "
            "in the good direction.", ""]


def _runs_lines(groups) -> list[str]:
    lines = ["## Runs", ""]
    for g in groups:
        for m, seed in zip(g.models, g.seeds):
            info = m.run.info
            algo = (info.get("model") or {}).get("algorithm", "")
            sd = f", training seed {seed}" if seed is not None else ""
            wander = f", wander, {m.wander.robot}" if m.wander is not None else ""
            lines.append(f"- **{m.label}** (group {g.name}): `{m.run.path}` (stage {info.get('stage', '?')}, "
                         f"{algo}{sd}{wander}, {len(m.metrics)} episodes)")
    return lines + [""]


def _goal_sections(gaggs, gcomps, subset, seeds=None) -> list[str]:
    lines = ["## Method", ""] + _method(subset)
    lines += ["## Statistics per group (pooled, and per seed in run order)", "",
              tables.markdown(*tables.group_table(gaggs)), "",
              "## Statistics per run", "", "Cells: mean ± std [95% CI of the mean] median (n).", "",
              tables.markdown(*tables.statistics_table([a for g in gaggs for a in g.per_seed])), ""]
    if gcomps:
        lines += ["## Paired comparison between groups (pooled per-goal tests)", "",
                  "A statement about these particular trained models on these goals, not about the algorithms over "
                  "training seeds" + (" (for that, see the seed-level statistics below)." if seeds else "."), "",
                  tables.markdown(*tables.comparison_table(gcomps)), ""]
    if seeds:
        lines += seed_level_report.markdown_lines(seeds)
    lines += ["## Practical thresholds", "", tables.markdown(*tables.thresholds_table()), ""]
    lines += ["## Metric definitions", "",
              "- Path length: sum of the distances between consecutive robot positions (Eq. 12).",
              "- Path curvature: mean |heading change| between consecutive non-zero segments, wrapped to "
              "[-pi, pi) (the average of directional changes that Eq. 13 describes).",
              "- Curvature (Eq. 13 literal): mean |atan2(dy, dx)| over segments, as printed in *Evaluation of the Deep "
              "Q-Learning Models for Mobile Robot Path Planning Problem* (not judged).",
              "- Mean speed: path length / time span of the step file.",
              "- Mean |yaw rate| and smoothness (mean |yaw acceleration|): from the heading changes and the real "
              "step times.", "- Travel time, outcome: from episodes.txt.",
              "- An episode whose step file is missing, unreadable, empty or header-only is left out of the path "
              "statistics (see n and the warnings).", ""]
    return lines


def _wander_headline(c, by_name) -> list[str]:
    wa, wb = by_name[c.a], by_name[c.b]
    out = [f"**{c.a} vs {c.b}** (wander): {len(c.run_pairs)} run pair(s), paired {c.pairing}. Differences are "
           f"{c.a} - {c.b}: mean over run pairs [95% CI across run pairs], paired t-test, Holm over the quantities."]
    for e in c.effects:
        info = next(i for i in WANDER_METRICS if i.name == e.name)
        sa, sb = wa.summaries[e.name], wb.summaries[e.name]
        higher = e.higher(c.a, c.b)
        verdict = (f"{higher} higher" if higher
                   else "not testable" if not math.isfinite(e.p) else "no significant difference")
        out.append(f"- {e.title} [{e.unit}]: {c.a} {_wcell(sa, info)} vs {c.b} {_wcell(sb, info)}; difference "
                   f"{tables.wander_effect_text(e, e.mean)} {tables._wander_ci(e)}, Holm {tables.p_is(e.p_holm)}"
                   f" (n={e.pairs}): {verdict}.")
    return out


def _wcell(s, info) -> str:
    m = tables.fmt(s.mean, info.fmt)
    if s.n < 2:
        return f"{m} (n={s.n})"
    return f"{m} [95% CI across runs {tables.fmt(s.ci_low, info.fmt)}, {tables.fmt(s.ci_high, info.fmt)}]"


def _wander_sections(wgroups, wcomps, models) -> list[str]:
    lines = ["## Wander runs: statistics per group (mean over runs, 95% t CI across runs)", "",
             tables.markdown(*tables.wander_group_table(wgroups)), "",
             "## Wander runs: per run", "", tables.markdown(*tables.wander_run_table(models)), ""]
    if wcomps:
        lines += ["## Wander runs: comparison between groups", "", tables.WANDER_COMPARISON_NOTE, "",
                  tables.markdown(*tables.wander_comparison_table(wcomps)), ""]
    lines += ["## Wander metric definitions", "",
              "- Coverage: the share of the arena's free area swept by the robot's footprint. The area inside "
              "the walls is cut into 0.05 m cells; a cell is free when its centre lies outside every box and "
              "cylinder of run.json `world` (at their initial pose) and it is 4-connected to the spawn; it is "
              "covered when its centre lies within the coverage radius (half the robot's width: Burger 0.089 m, "
              "Waffle Pi 0.153 m) of the episode's path, consecutive steps joined by straight segments. Per "
              "episode, and for the run as the union of its episodes (`coverage.png`).",
              "- Distance travelled: the sum of the episodes' path lengths. Collisions per km: collisions / "
              "distance, over the episodes with a readable step file.",
              "- Time to first collision: the driving time from the run's start to the end of its first collision "
              "(the travel times of the episodes before it, in episode order, plus its own; resets not counted); "
              "`none` when no episode collides, and such runs are left out of the mean (the table counts them).",
              "- Episode length: steps (step-file lines) and travel time (episodes.txt), mean over episodes.",
              "- Coverage ceiling per episode (per-run table): an upper bound, not a measurement: an episode of the "
              "run's step limit (x 0.2 s) driven straight at its task's fastest action sweeps at most that length x "
              "the robot's width (twice the coverage radius), capped by the free area. Read the per-episode "
              "coverage against it.", ""]
    return lines


def _markdown(groups, gaggs, gcomps, files, subset, messages, wgroups=(), wcomps=(), wmodels=(), seeds=None) -> str:
    title = " vs ".join(g.name for g in groups)
    lines = [f"# Model evaluation: {title}", ""]
    by_name = {g.name: g for g in gaggs}
    if seeds is not None and seeds.comparisons:
        lines += seed_level_report.headline_lines(seeds)
        if gcomps:
            lines += ["**About these particular trained models** (pooled per-goal tests on these goals: whether "
                      "these files differ, not whether one algorithm is better):", ""]
    if gcomps:
        for c in gcomps:
            lines += tables.headline(c, by_name) + [""]
    elif gaggs:
        g = gaggs[0]
        lines += [f"**{g.name}** alone ({g.runs} run(s)): success {tables._success_cell(g)}; no comparison.", ""]
    if wcomps:
        wby = {w.name: w for w in wgroups}
        for c in wcomps:
            lines += _wander_headline(c, wby) + [""]
    elif wgroups:
        w = wgroups[0]
        cells = "; ".join(f"{i.title.lower()} [{i.unit}] {_wcell(w.summaries[i.name], i)}" for i in WANDER_METRICS)
        lines += [f"**{w.name}** alone ({len(w.runs)} wander run(s)): {cells}; no comparison.", ""]
    lines += _runs_lines(groups)
    if gaggs:
        lines += _goal_sections(gaggs, gcomps, subset, seeds)
    if wgroups:
        lines += _wander_sections(wgroups, wcomps, wmodels)
    lines += ["## Files", ""]
    lines += [f"- `{f}`" for f in files]
    if messages:
        lines += ["", "## Warnings", ""] + [f"- {m}" for m in messages]
    return "\n".join(lines) + "\n"


def write_wander_episodes_csv(path, groups) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["group", "model", "run", "episode", "outcome", "steps", "duration", "distance", "coverage"])
        for g in groups:
            for m in g.models:
                for e in m.wander.episodes:
                    w.writerow([g.name, m.label, str(m.run.path), e.episode, e.outcome, e.steps, e.duration,
                                e.distance, e.coverage])


def write_report(out, run_args, episodes=None, subset: str = "success", log=sys.stderr) -> list[Path]:
    """Evaluate the runs or groups and write the report into `out`; returns the files written. `run_args`: command-line
    words (`groups.parse_spec`: RUN, NAME=RUN,RUN,... or a folder of runs) or `groups.GroupSpec`s, which programs
    pass so that a name holding '=' or ',' is never re-split. Raises ValueError if no run could be opened. Groups of
    wander runs get the wander files and sections, the others the goal ones."""
    out = Path(out)
    specs = [a if isinstance(a, grp.GroupSpec) else grp.parse_spec(str(a)) for a in run_args]
    gs, errors = grp.load_groups(specs)
    for e in errors:
        print(f"tb3_eval_gui: error: {e}", file=log)
    if not gs:
        raise ValueError("no run could be opened" + (f": {errors[0]}" if errors else ""))
    out.mkdir(parents=True, exist_ok=True)
    wander = [g for g in gs if wanderstats.is_wander_group(g)]
    goal = [g for g in gs if g not in wander]
    models = [m for g in gs for m in g.models]
    goal_models = [m for g in goal for m in g.models]
    wander_models = [m for g in wander for m in g.models]
    messages = [w for g in gs for w in g.warnings]  # runs of one group that ran different goals
    for m in models:
        messages += m.warnings
    gaggs = [seedstats.aggregate_group(g, subset) for g in goal]
    gcomps = seedstats.compare_all_groups(goal)
    seeds = seed_level_report.seed_level(goal, gaggs)
    wgroups = [wanderstats.aggregate_wander_group(g) for g in wander]
    wcomps = wanderstats.compare_all_wander_groups(wander)
    for c in gcomps + wcomps:
        messages += c.warnings
    if episodes is None:
        numbers = sorted({e.episode for m in models for e in m.metrics})
        episodes = numbers[:6]
    # local: render and drawing are Qt (pyqtgraph, PyQt5), loaded only when the PNGs are drawn, so that importing
    # report (the CLI, e.g. for --import-bag) loads no Qt
    from . import render
    from .drawing import group_colours
    cols = group_colours(gs)
    colour_of = {id(m): c for m, c in zip(models, cols)}
    md = out / "summary.md"
    files = []
    if goal:
        files += [out / "summary.csv", md, out / "episodes.csv"]
        header, rows = summary_rows(gaggs)
        tables.write_csv(files[0], header, rows + (seed_level_report.csv_rows(seeds, subset) if seeds else []))
        write_episodes_csv(files[2], goal)
    if wander:
        wfiles = [out / "wander.csv", out / "wander_runs.csv", out / "wander_episodes.csv"]
        files += wfiles[:1] + ([md] if not goal else []) + wfiles[1:]
        fields = wanderstats.row_fields()
        tables.write_csv(wfiles[0], fields, [[row[k] for k in fields] for row in map(wanderstats.group_row, wgroups)])
        tables.write_csv(wfiles[1], *tables.wander_run_table(wander_models))
        write_wander_episodes_csv(wfiles[2], wander)
    files.append(out / "paths.png")
    messages += render.paths_png(models, episodes, files[-1], colours=cols)
    if render.failed_runs(goal_models):
        files.append(out / "failures.png")
        messages += render.failures_png(goal_models, files[-1], colours=[colour_of[id(m)] for m in goal_models])
    if goal:
        files.append(out / "distributions.png")
        render.distributions_png(goal_models, files[-1], subset, colours=[colour_of[id(m)] for m in goal_models])
    if wander:
        files.append(out / "coverage.png")
        messages += render.coverage_png(wander_models, files[-1], colours=[colour_of[id(m)] for m in wander_models])
    if gcomps:
        files.append(out / "paired.csv")
        tables.write_csv(files[-1], *tables.comparison_table(gcomps))
    if seeds:
        files += [out / "seed_level.csv", out / "seed_profile.png"]
        tables.write_csv(files[-2], *seed_level_report.comparison_table(seeds))
        gcol = {g.name: colour_of[id(g.models[0])] for g in goal}
        render.profile_png([(n, p, gcol[n]) for n, p in seeds.profiles.items()], files[-1])
        a, b, curves = seed_level_report.power_curves(seeds)
        if curves:
            files.append(out / "seed_power.png")
            at_hand = min(seeds.comparisons[0][2][seed_level_report.QUANTITIES[0].name].runs)
            render.power_png(f"{a} vs {b}: power of Welch's test (alpha 0.05), spread across seeds",
                             curves, at_hand, files[-1])
    if wcomps:
        files.append(out / "wander_paired.csv")
        tables.write_csv(files[-1], *tables.wander_comparison_table(wcomps))
    md.write_text(_markdown(gs, gaggs, gcomps, [f.name for f in files], subset, errors + messages, wgroups, wcomps,
                            wander_models, seeds), encoding="utf-8")
    for text in messages:
        print(f"tb3_eval_gui: warning: {text}", file=log)
    return files
