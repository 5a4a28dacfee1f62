"""The tables shown in the window and written by the report, as (header, rows) of strings, plus plain-word verdicts."""
from __future__ import annotations

import csv
import math

from .metrics import METRICS, SUCCESS_PRACTICAL
from .analysis import Aggregate, Model
from .seedstats import ALPHA, SUCCESS, Effect, GroupAggregate, GroupComparison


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


def _pct(v) -> str:
    return fmt(v, "{:.1%}")


def group_table(gaggs: list[GroupAggregate]):
    """Rows = quantities, one column per group: pooled figures and the per-seed ones (`a / b / c`, run order)."""
    header = ["quantity"] + [g.name for g in gaggs]
    rows = [["runs (seeds)"] + [str(g.runs) for g in gaggs],
            ["episodes"] + [str(g.episodes) for g in gaggs],
            ["success rate, pooled [95% Wilson CI]"] + [
                f"{_pct(g.success.rate)} ({g.success.k}/{g.success.n}) [{_pct(g.success.ci_low)}, "
                f"{_pct(g.success.ci_high)}]" for g in gaggs],
            ["success rate, mean over seeds [95% t CI across seeds]"] + [
                f"{_pct(g.success_seeds.mean)} [{_pct(g.success_seeds.ci_low)}, {_pct(g.success_seeds.ci_high)}]"
                for g in gaggs],
            ["success rate per seed"] + [" / ".join(_pct(a.success.rate) for a in g.per_seed) for g in gaggs],
            ["collisions (all seeds)"] + [str(g.collisions) for g in gaggs],
            ["timeouts (all seeds)"] + [str(g.timeouts) for g in gaggs]]
    over = "reached goals" if (gaggs and gaggs[0].subset == "success") else "all episodes"
    for info in METRICS:
        f = info.fmt
        name = f"{info.title} [{info.unit}]"
        cells, seeds = [], []
        for g in gaggs:
            s = g.metrics[info.name]
            cells.append(f"{fmt(s.mean, f)} ± {fmt(s.std, f)} [{fmt(s.ci_low, f)}, {fmt(s.ci_high, f)}] (n={s.n})")
            seeds.append(" / ".join(fmt(a.metrics[info.name].mean, f) for a in g.per_seed))
        rows.append([f"{name}, pooled over {over}: mean ± std [95% CI]"] + cells)
        rows.append([f"{name}, mean per seed"] + seeds)
    return header, rows


def effect_text(e: Effect, v: float) -> str:
    """A difference in the quantity's unit (success in percentage points)."""
    if e.name == SUCCESS:
        return "n/a" if not math.isfinite(v) else f"{v * 100:+.1f} pp"
    return f"{fmt(v, e.fmt.replace('{:', '{:+'))} {e.unit}"


def threshold_text(e: Effect) -> str:
    if not e.judged:
        return "not judged"
    return f"{e.threshold * 100:g} pp" if e.name == SUCCESS else f"{e.threshold:g} {e.unit}"


def _ci(e: Effect, words: bool = False) -> str:
    if not (math.isfinite(e.ci_low) and math.isfinite(e.ci_high)):
        return "" if words else "n/a"
    lo, hi = effect_text(e, e.ci_low), effect_text(e, e.ci_high)
    over = "across seeds" if e.ci_over == "seeds" else "over goals"
    return f"[95% CI {over} {lo}, {hi}]" if words else f"[{lo}, {hi}]"


def _better(e: Effect) -> str:
    if not e.judged:
        return "(not judged)"
    if e.better:
        return e.better
    if e.significant and not e.practical:
        return "- (below threshold)"
    return "-"


COMPARISON_NOTE = (f"a - b = mean over seeds of the per-seed mean difference, [95% t CI across seeds]; p from all "
                   f"pooled pairs (n): Wilcoxon signed-rank, McNemar for success; Holm-adjusted over the judged "
                   f"quantities. Better = Holm p < {ALPHA} and a difference of at least the threshold.")


def _better_compact(e: Effect) -> str:
    if not e.judged:
        return "not judged"
    if e.better:
        return f"{e.better} (>= {threshold_text(e)})"
    if e.significant and not e.practical:
        return f"no: below {threshold_text(e)}"
    return f"no (threshold {threshold_text(e)})"


def comparison_table(gcomps: list[GroupComparison], compact: bool = False):
    """One row per quantity per group pair. Compact (window): four columns, the pair as a heading row."""
    if compact:
        header = ["quantity", "a - b [95% CI]", "p, Holm p", "better"]
        rows = []
        for c in gcomps:
            rows.append([f"{c.a} vs {c.b}", _pairs_text(c), "", ""])
            for e in c.effects:
                holm = f"; Holm {p_is(e.p_holm)}" if e.judged else ""
                rows.append([e.title, f"{effect_text(e, e.mean)} {_ci(e)}", f"{p_is(e.p)}{holm} (n={e.pairs})",
                             _better_compact(e)])
        return header, rows
    header = ["groups (a vs b)", "quantity", "unit", "seed pairs", "per-seed difference a-b", "mean over seeds a-b",
              "95% CI (across seeds; over goals with one run per group)", "pooled pairs", "pooled mean diff a-b", "test", "p", "Holm p",
              "practical threshold", "better"]
    rows = []
    for c in gcomps:
        for e in c.effects:
            f = e.fmt
            per = " / ".join(f"{v * 100:+.1f}" if e.name == SUCCESS else fmt(v, f) for v in e.per_seed)
            rows.append([f"{c.a} vs {c.b}", e.title, e.unit, str(e.seeds), per, effect_text(e, e.mean), _ci(e),
                         str(e.pairs), effect_text(e, e.pooled_diff), e.test, fmt_p(e.p),
                         fmt_p(e.p_holm) if e.judged else "", threshold_text(e), _better(e)])
    return header, rows


def thresholds_table():
    """The practical thresholds, as in the README."""
    rows = [["Success rate", f"{SUCCESS_PRACTICAL * 100:g} percentage points", "higher"]]
    rows += [[m.title, f"{m.practical:g} {m.unit}", m.better] for m in METRICS if m.judged]
    return ["quantity", "smallest difference that counts", "better when"], rows


def _success_cell(g: GroupAggregate) -> str:
    s = g.success_seeds
    if g.runs < 2:
        return f"{_pct(g.success.rate)} [Wilson 95% CI {_pct(g.success.ci_low)}, {_pct(g.success.ci_high)}]"
    return f"{_pct(s.mean)} [95% CI across seeds {_pct(s.ci_low)}, {_pct(s.ci_high)}]"


def _pairs_text(c: GroupComparison) -> str:
    if c.pairing == "one run per group":
        return "one run per group"
    return f"{len(c.seed_pairs)} seed pair(s), paired {c.pairing}"


def headline(c: GroupComparison, gaggs: dict) -> list[str]:
    """Plain sentences on which group is better at what, with numbers and intervals (summary.md starts here)."""
    ga, gb = gaggs[c.a], gaggs[c.b]
    s = c.effect(SUCCESS)
    out = [f"**{c.a} vs {c.b}**: {_pairs_text(c)}; success over {s.pairs} "
           f"paired goals, the other quantities over the goals both reached (n). Differences are {c.a} - {c.b}."]
    verdict = (f"{s.better} is better" if s.better else "no practical, significant difference")
    out.append(f"- Success rate: {c.a} {_success_cell(ga)} vs {c.b} {_success_cell(gb)}; difference "
               f"{' '.join(filter(None, (effect_text(s, s.mean), _ci(s, True))))}, McNemar Holm {p_is(s.p_holm)}: {verdict}.")
    same, small, untested = [], [], []
    for e in c.effects[1:]:
        if not e.judged:
            continue
        if e.better:
            out.append(f"- {e.title}: **{e.better} is better**, {effect_text(e, e.mean)} {_ci(e, True)} "
                       f"(threshold {threshold_text(e)}), Wilcoxon Holm {p_is(e.p_holm)}, n={e.pairs}.")
        elif not math.isfinite(e.p):
            untested.append(f"{e.title.lower()} (n={e.pairs})")
        elif e.significant and not e.practical:
            small.append(f"{e.title.lower()} ({effect_text(e, e.mean)}, below {threshold_text(e)}, n={e.pairs})")
        else:
            same.append(f"{e.title.lower()} (n={e.pairs})")
    if small:
        out.append(f"- Significant but too small to matter: {'; '.join(small)}.")
    if same:
        out.append(f"- No practical, significant difference in: {', '.join(same)}.")
    if untested:
        out.append(f"- Not testable (fewer than 2 goals both reached with readable steps): {', '.join(untested)}.")
    if not any(e.better for e in c.effects):
        out.append(f"- In short: no practical, significant difference between {c.a} and {c.b}.")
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
