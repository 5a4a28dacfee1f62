"""The sensitivity of a search's validation success to each searched field: a table and a plot.

Every screened point reports at ASHA's first rung (the grace period), so that rung compares all of them on the same
training length; later rungs hold only the points ASHA let go on. Per field:
- a numeric one (uniform, loguniform, randint): Spearman's rank correlation between the value and the IQM of
  validation success, over the points;
- a choice (and the algorithm): the mean IQM of the points with each value, and how many there are.
With the few points of a 4-hour search (6 per stage) these describe the points searched; they are not tests.

    python -m tb3_studies.tune_report OUT/search.json SPEC.yaml    # redraws OUT/sensitivity.png and prints the table
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from tb3_studies.tune_spec import SpecError, TuneSpec, load_tune_spec


def first_rung(points: list[dict]) -> str | None:
    """The earliest rung (episode, as text) that every point reported, or None if some point has no rungs."""
    sets = [set(p.get("rungs") or {}) for p in points]
    if not sets or not all(sets):
        return None
    common = set.intersection(*sets)
    return min(common, key=int) if common else None


def scores(points: list[dict]) -> tuple[str, list[tuple[dict, float]]]:
    """(where the scores come from, [(config, IQM of validation success)]) for the finished points."""
    done = [p for p in points if p.get("status") == "done" and p.get("iqm") is not None]
    rung = first_rung(done)
    if rung is None:
        return "the last report of each point", [(p["config"], float(p["iqm"])) for p in done]
    return f"episode {rung} (ASHA's first rung)", [(p["config"], float(p["rungs"][rung]["iqm"])) for p in done]


def spearman(x, y) -> float:
    """Spearman's rank correlation (average ranks for ties); nan when either side is constant."""
    def ranks(v):
        v = np.asarray(v, dtype=float)
        order = np.argsort(v, kind="stable")
        r = np.empty(len(v))
        r[order] = np.arange(len(v), dtype=float)
        for u in np.unique(v):  # ties share their mean rank
            r[v == u] = r[v == u].mean()
        return r
    rx, ry = ranks(x), ranks(y)
    if len(rx) < 2 or rx.std() == 0 or ry.std() == 0:
        return math.nan
    return float(np.corrcoef(rx, ry)[0, 1])


def value_text(v) -> str:
    return json.dumps(v) if isinstance(v, (list, dict)) else f"{v:.4g}" if isinstance(v, float) else str(v)


def sensitivity(spec: TuneSpec, points: list[dict]) -> dict:
    """{"source": ..., "n": points, "fields": [{field, kind, ...}]} with a rank correlation or per-value means."""
    source, rows = scores(points)
    out = []
    dims = [("algorithm", "choice")] + [(d.field, d.kind) for d in spec.space]
    for field, kind in dims:
        values = [c[field] for c, _ in rows]
        iqms = [s for _, s in rows]
        if kind == "choice":
            groups: dict[str, list[float]] = {}
            for v, s in zip(values, iqms):
                groups.setdefault(value_text(v), []).append(s)
            out.append({"field": field, "kind": kind,
                        "by_value": {k: {"n": len(g), "mean_iqm": float(np.mean(g))} for k, g in groups.items()}})
        else:
            out.append({"field": field, "kind": kind, "spearman": spearman(values, iqms)})
    return {"source": source, "n": len(rows), "fields": out}


def table_lines(sens: dict) -> list[str]:
    """Markdown: one row per field."""
    lines = [f"Validation success at {sens['source']}, over {sens['n']} points: for a numeric field Spearman's rank "
             "correlation with the value, for a choice the mean IQM per value (points). Descriptive, not tests.", "",
             "| field | kind | sensitivity |", "|---|---|---|"]
    for f in sens["fields"]:
        if f["kind"] == "choice":
            text = "; ".join(f"{k}: {100 * v['mean_iqm']:.1f} % ({v['n']})" for k, v in f["by_value"].items())
        else:
            text = "-" if math.isnan(f["spearman"]) else f"rank correlation {f['spearman']:+.2f}"
        lines.append(f"| {f['field']} | {f['kind']} | {text} |")
    return lines


def draw(spec: TuneSpec, points: list[dict], out_png, cols: int = 3, cell=(420, 300)) -> Path:
    """One panel per field: each point's validation IQM (%) against its value, coloured by algorithm; a
    loguniform field by its log10, a choice at its index with the values as ticks."""
    from turtlebot3_dqn.learning.curves import COLOURS, _qt_app, _save
    app = _qt_app()
    import pyqtgraph as pg  # Qt only for drawing, after the platform is chosen (_qt_app)
    source, rows = scores(points)
    dims = [("algorithm", "choice", None)] + [(d.field, d.kind, d.args) for d in spec.space]
    algos = sorted({c["algorithm"] for c, _ in rows})
    pg.setConfigOptions(antialias=True, background="w", foreground="k")
    win = pg.GraphicsLayoutWidget()
    n_rows = math.ceil(len(dims) / cols)
    win.resize(cols * cell[0], n_rows * cell[1])
    for i, (field, kind, args) in enumerate(dims):
        plot = win.addPlot(row=i // cols, col=i % cols, title=field)
        plot.showGrid(x=True, y=True, alpha=0.2)
        plot.setLabel("left", "validation IQM (%)")
        plot.setYRange(0, 100, padding=0.05)
        plot.enableAutoRange(axis="y", enable=False)
        if i == 0:
            plot.addLegend(offset=(5, 5))
        choices = None
        if kind == "choice":  # the space's values (a candidate's own value after them), or the algorithms seen
            choices = [value_text(v) for v in args] if args else sorted({value_text(c[field]) for c, _ in rows})
            choices += sorted({value_text(c[field]) for c, _ in rows} - set(choices))
        if choices:
            plot.getAxis("bottom").setTicks([[(k, t) for k, t in enumerate(choices)]])
            plot.setXRange(-0.5, len(choices) - 0.5)
        elif kind == "loguniform":
            plot.setLabel("bottom", "log10 of the value")
        for j, algo in enumerate(algos):
            mine = [(c[field], s) for c, s in rows if c["algorithm"] == algo]
            if not mine:
                continue
            xs = [choices.index(value_text(v)) + 0.08 * (j - (len(algos) - 1) / 2) for v, _ in mine] if choices \
                else [math.log10(v) if kind == "loguniform" else float(v) for v, _ in mine]
            ys = [100 * s for _, s in mine]
            colour = COLOURS[j % len(COLOURS)]
            plot.addItem(pg.ScatterPlotItem(xs, ys, size=10, brush=pg.mkBrush(colour), pen=pg.mkPen("k"),
                                            name=algo if i == 0 else None))
    win.addLabel(f"{spec.name}: validation success at {source}, {len(rows)} points", row=n_rows, col=0,
                 colspan=cols)
    return _save(app, win, out_png)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tb3_studies.tune_report", description=__doc__.split("\n\n")[0])
    ap.add_argument("record", type=Path, help="a search's OUT/search.json")
    ap.add_argument("spec", type=Path, help="the search SPEC.yaml it came from")
    ap.add_argument("-o", "--output", type=Path, help="the PNG (default: sensitivity.png beside the record)")
    a = ap.parse_args(argv)
    try:
        spec = load_tune_spec(a.spec)
        record = json.loads(a.record.read_text())
    except (SpecError, OSError, ValueError) as e:
        print(f"tune_report: {e}", file=sys.stderr)
        return 2
    points = record.get("screen") or []
    if not points:
        print(f"tune_report: {a.record}: no screened points (field 'screen')", file=sys.stderr)
        return 2
    print("\n".join(table_lines(sensitivity(spec, points))))
    print(draw(spec, points, a.output or a.record.parent / "sensitivity.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
