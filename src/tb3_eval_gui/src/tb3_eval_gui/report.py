"""Headless report: summary.csv, summary.md, episodes.csv, paths.png and distributions.png in one folder."""
from __future__ import annotations

import csv
import sys
from pathlib import Path

from . import analysis, tables
from .metrics import METRICS


def parse_episodes(text: str | None) -> list[int] | None:
    """'0,1,5-7' -> [0, 1, 5, 6, 7]; None or '' -> None."""
    if not text:
        return None
    out = []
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


def summary_rows(aggs):
    """Long format: one row per model and quantity, numeric columns."""
    header = ["model", "quantity", "unit", "subset", "n", "value", "mean", "median", "std", "ci_low", "ci_high"]
    rows = []
    for a in aggs:
        s = a.success
        rows.append([a.label, "episodes", "", "all", a.episodes, a.episodes, "", "", "", "", ""])
        rows.append([a.label, "success_rate", "", "all", s.n, s.rate, "", "", "", s.ci_low, s.ci_high])
        rows.append([a.label, "collisions", "", "all", a.episodes, a.collisions, "", "", "", "", ""])
        rows.append([a.label, "timeouts", "", "all", a.episodes, a.timeouts, "", "", "", "", ""])
        for info in METRICS:
            m = a.metrics[info.name]
            rows.append([a.label, info.name, info.unit, a.subset, m.n, "", m.mean, m.median, m.std, m.ci_low,
                         m.ci_high])
    return header, rows


def write_episodes_csv(path, models) -> None:
    names = ["episode", "goal_x", "goal_y", "succeeded", "outcome", "steps"] + [i.name for i in METRICS]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["model", "run"] + names)
        for m in models:
            for e in m.metrics:
                d = e.as_dict()
                w.writerow([m.label, str(m.run.path)] + [d[n] for n in names])


def _markdown(models, aggs, comps, files, subset, messages) -> str:
    lines = ["# Model evaluation", ""]
    lines += ["Runs:", ""]
    for m in models:
        info = m.run.info
        algo = (info.get("model") or {}).get("algorithm", "")
        lines.append(f"- **{m.label}**: `{m.run.path}` (stage {info.get('stage', '?')}, {algo}, "
                     f"{len(m.metrics)} episodes)")
    over = "the goals each model reached" if subset == "success" else "all episodes"
    lines += ["", f"## Statistics per model (metrics over {over})", "",
              "Cells: mean ± std [95% CI of the mean] median (n).", "",
              tables.markdown(*tables.statistics_table(aggs)), ""]
    if comps:
        lines += ["## Paired comparison (goals both models reached)", "",
                  "Difference = a - b per goal; CI from Student t; Wilcoxon signed-rank and paired t tests, "
                  "two-sided. Success compared with an exact McNemar test over the common goals.", "",
                  tables.markdown(*tables.comparison_table(comps)), "", "## In plain words", ""]
        for c in comps:
            lines.append(f"### {c.a} vs {c.b}")
            lines.append("")
            lines += [f"- {s}" for s in tables.verdict(c)]
            lines.append("")
    else:
        lines += ["(One model only: no comparison.)", ""]
    lines += ["## Metric definitions", "",
              "- Path length: sum of the distances between consecutive robot positions (Eq. 12).",
              "- Path curvature: mean |heading change| between consecutive non-zero segments, wrapped to "
              "[-pi, pi) (the average of directional changes that Eq. 13 describes).",
              "- Curvature (Eq. 13 literal): mean |atan2(dy, dx)| over segments, as printed in *Evaluation of the Deep "
              "Q-Learning Models for Mobile Robot Path Planning Problem*.",
              "- Mean speed: path length / time span of the step file.",
              "- Mean |yaw rate| and smoothness (mean |yaw acceleration|): from the heading changes and the real "
              "step times.", "- Travel time, outcome: from episodes.txt.", "", "## Files", ""]
    lines += [f"- `{f}`" for f in files]
    if messages:
        lines += ["", "## Warnings", ""] + [f"- {m}" for m in messages]
    return "\n".join(lines) + "\n"


def write_report(out, run_paths, episodes=None, subset: str = "success", log=sys.stderr) -> list[Path]:
    """Evaluate the runs and write the report into `out`; returns the files written. Raises ValueError if no run
    could be opened."""
    out = Path(out)
    models, errors = analysis.load_models(run_paths)
    for e in errors:
        print(f"tb3_eval_gui: error: {e}", file=log)
    if not models:
        raise ValueError("no run could be opened" + (f": {errors[0]}" if errors else ""))
    out.mkdir(parents=True, exist_ok=True)
    messages = []
    for m in models:
        messages += m.warnings
    aggs = [analysis.aggregate(m, subset) for m in models]
    comps = analysis.compare_all(models)
    messages += [c.warning for c in comps if c.warning]
    if episodes is None:
        numbers = sorted({e.episode for m in models for e in m.metrics})
        episodes = numbers[:6]
    files = [out / "summary.csv", out / "summary.md", out / "episodes.csv", out / "paths.png",
             out / "distributions.png"]
    tables.write_csv(files[0], *summary_rows(aggs))
    write_episodes_csv(files[2], models)
    from . import render
    messages += render.paths_png(models, episodes, files[3])
    render.distributions_png(models, files[4], subset)
    if comps:
        files.append(out / "paired.csv")
        tables.write_csv(files[-1], *tables.comparison_table(comps))
    files[1].write_text(_markdown(models, aggs, comps, [f.name for f in files], subset, errors + messages),
                        encoding="utf-8")
    for m in messages:
        print(f"tb3_eval_gui: warning: {m}", file=log)
    return files
