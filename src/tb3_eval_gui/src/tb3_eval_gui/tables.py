"""The tables shown in the window and written by the report, as (header, rows) of strings, plus plain-word verdicts."""
from __future__ import annotations

import csv
import math

from .metrics import METRICS, METRIC_BY_NAME
from .analysis import Aggregate, Comparison, Model

ALPHA = 0.05


def fmt(v, f: str = "{:.3f}") -> str:
    if v is None:
        return ""
    if isinstance(v, float) and not math.isfinite(v):
        return "n/a"
    return f.format(v)


def p_is(p: float) -> str:
    """'p = 0.03' or 'p < 1e-4'."""
    t = fmt_p(p)
    return f"p {t[0]} {t[1:]}" if t.startswith("<") else f"p = {t}"


def fmt_p(p: float) -> str:
    if not math.isfinite(p):
        return "n/a"
    return f"{p:.2g}" if p >= 1e-4 else "<1e-4"


def episode_table(models: list[Model], number: int):
    """Rows = quantities, one column per model, for episode `number`."""
    header = ["quantity"] + [m.label for m in models]
    ms = [m.by_episode().get(number) for m in models]
    rows = [["outcome"] + [x.outcome if x else "missing" for x in ms],
            ["goal (x, y) [m]"] + [f"({x.goal_x:.3f}, {x.goal_y:.3f})" if x else "" for x in ms],
            ["steps"] + [str(x.steps) if x else "" for x in ms]]
    for info in METRICS:
        rows.append([f"{info.title} [{info.unit}]"] + [fmt(getattr(x, info.name), info.fmt) if x else "" for x in ms])
    return header, rows


def statistics_table(aggs: list[Aggregate], compact: bool = True):
    """Rows = quantities, one column per model. Compact: a metric cell is 'mean ± std [95% CI] median (n)';
    otherwise one row each for mean ± std, median, 95% CI and n (narrow columns, for the window)."""
    header = ["quantity"] + [a.label for a in aggs]
    rows = [["episodes"] + [str(a.episodes) for a in aggs],
            ["success rate"] + [f"{fmt(a.success.rate, '{:.1%}')} ({a.success.k}/{a.success.n})" for a in aggs],
            ["success rate 95% CI"] + [f"[{fmt(a.success.ci_low, '{:.0%}')}, {fmt(a.success.ci_high, '{:.0%}')}]"
                                       for a in aggs],
            ["collisions"] + [str(a.collisions) for a in aggs],
            ["timeouts"] + [str(a.timeouts) for a in aggs]]
    over = "reached goals" if (aggs and aggs[0].subset == "success") else "all episodes"
    for info in METRICS:
        f = info.fmt
        ss = [a.metrics[info.name] for a in aggs]
        name = f"{info.title} [{info.unit}]"
        if compact:
            rows.append([f"{name}, {over}"] + [f"{fmt(s.mean, f)} ± {fmt(s.std, f)} [{fmt(s.ci_low, f)}, "
                                               f"{fmt(s.ci_high, f)}] med {fmt(s.median, f)} (n={s.n})" for s in ss])
        else:
            rows.append([f"{name} mean ± std"] + [f"{fmt(s.mean, f)} ± {fmt(s.std, f)}" for s in ss])
            rows.append([f"{name} median"] + [fmt(s.median, f) for s in ss])
            rows.append([f"{name} 95% CI"] + [f"[{fmt(s.ci_low, f)}, {fmt(s.ci_high, f)}]" for s in ss])
            rows.append([f"{name} n ({over})"] + [str(s.n) for s in ss])
    return header, rows


def comparison_table(comps: list[Comparison]):
    header = ["models (a vs b)", "quantity", "n", "mean diff a-b", "95% CI", "median diff", "Wilcoxon p",
              "paired t p", "better"]
    rows = []
    for c in comps:
        pair = f"{c.a} vs {c.b}"
        oa, ob, p = c.success
        better = (c.a if oa > ob else c.b) if (p < ALPHA and oa != ob) else "-"
        rows.append([pair, "reached goal (a only / b only, McNemar)", str(c.common), f"{oa} / {ob}", "", "",
                     "", fmt_p(p), better])
        for info in METRICS:
            r = c.metrics[info.name]
            f = info.fmt
            rows.append([pair, f"{info.title} [{info.unit}]", str(r.n), fmt(r.mean_diff, f),
                         f"[{fmt(r.ci_low, f)}, {fmt(r.ci_high, f)}]", fmt(r.median_diff, f), fmt_p(r.wilcoxon_p),
                         fmt_p(r.ttest_p), winner(c, info.name) or "-"])
    return header, rows


def winner(c: Comparison, name: str) -> str | None:
    """The model that is better on metric `name` (Wilcoxon p < 0.05), else None."""
    r, info = c.metrics[name], METRIC_BY_NAME[name]
    if not (r.n >= 2 and math.isfinite(r.wilcoxon_p) and r.wilcoxon_p < ALPHA and r.mean_diff != 0):
        return None
    a_lower = r.median_diff < 0 if r.median_diff != 0 else r.mean_diff < 0
    return c.a if a_lower == (info.better == "lower") else c.b


def verdict(c: Comparison) -> list[str]:
    """Plain sentences on which model is better on what."""
    out = []
    if c.warning:
        out.append(f"Note: {c.warning}.")
    oa, ob, p = c.success
    if oa == ob:
        out.append(f"Success: no difference; of {c.common} common goals, {oa} were reached only by {c.a} and "
                   f"{ob} only by {c.b}.")
    else:
        lead, lo, hi = (c.a, oa, ob) if oa > ob else (c.b, ob, oa)
        sig = "significant" if p < ALPHA else "not significant"
        out.append(f"Success: {lead} reached {lo} goals the other missed, against {hi} the other way "
                   f"(McNemar {p_is(p)}, {sig}).")
    if c.both_reached < 2:
        out.append(f"Only {c.both_reached} goals were reached by both, too few to compare paths.")
        return out
    wins = {c.a: [], c.b: []}
    same = []
    for info in METRICS:
        if not info.judged:
            continue
        r = c.metrics[info.name]
        w = winner(c, info.name)
        word = "lower" if info.better == "lower" else "higher"
        if w is None:
            same.append(info.title.lower())
            continue
        wins[w].append(info.title.lower())
        out.append(f"{info.title}: {w} is better ({word}); mean difference {c.a} - {c.b} = "
                   f"{fmt(r.mean_diff, info.fmt)} {info.unit} [95% CI {fmt(r.ci_low, info.fmt)}, "
                   f"{fmt(r.ci_high, info.fmt)}], Wilcoxon {p_is(r.wilcoxon_p)}, over {r.n} goals both reached.")
    if same:
        out.append(f"No significant difference (Wilcoxon p >= {ALPHA}) in: {', '.join(same)}.")
    summary = []
    for lab in (c.a, c.b):
        if wins[lab]:
            summary.append(f"{lab} is better on {', '.join(wins[lab])}")
    if summary:
        out.append("In short: " + "; ".join(summary) + ".")
    return out


def write_csv(path, header, rows) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


def markdown(header, rows) -> str:
    esc = [[str(c).replace("|", "\\|") for c in r] for r in [header] + rows]
    lines = ["| " + " | ".join(esc[0]) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in esc[1:]]
    return "\n".join(lines)
