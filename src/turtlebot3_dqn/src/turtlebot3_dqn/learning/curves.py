"""Training curves: a `training.csv` (train_loop) drawn to a PNG with pyqtgraph, offscreen (no display needed).

    python -m turtlebot3_dqn.curves runs/d3qn_stage1/training.csv -o curves.png [--window 50] [--label d3qn]

Several CSVs may be given; each becomes one coloured curve per panel (score, max Q, goal rate, epsilon), with a
moving average over `--window` episodes.
"""
from __future__ import annotations

import argparse
import csv
import os
import sys
from pathlib import Path

import numpy as np

COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b")


def read_training_csv(path) -> dict:
    """Columns of a training CSV as numpy arrays (outcome as a str array)."""
    path = Path(path)
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as exc:
        raise ValueError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not rows:
        raise ValueError(f"{path}: no episodes")
    try:
        cols = {k: np.array([float(r[k]) for r in rows]) for k in
                ("episode", "score", "max_q", "epsilon", "steps", "goals", "sim_seconds", "wall_seconds")}
    except (KeyError, ValueError) as exc:
        raise ValueError(f"{path}: not a training CSV ({exc})") from None
    cols["outcome"] = np.array([r.get("outcome", "") for r in rows])
    return cols


def moving_average(x: np.ndarray, window: int) -> np.ndarray:
    if window <= 1 or len(x) == 0:
        return x.astype(float)
    c = np.cumsum(np.insert(x.astype(float), 0, 0.0))
    out = np.empty(len(x))
    for i in range(len(x)):
        lo = max(0, i + 1 - window)
        out[i] = (c[i + 1] - c[lo]) / (i + 1 - lo)
    return out


def goal_rate(cols: dict, window: int) -> np.ndarray:
    """Goals per goal attempt over a moving window (an attempt ends in a goal, or in the episode's end)."""
    goals = moving_average(cols["goals"], window)
    return goals / (goals + 1.0)


def _qt_app():
    if not os.environ.get("DISPLAY") and not os.environ.get("QT_QPA_PLATFORM"):
        os.environ["QT_QPA_PLATFORM"] = "offscreen"
    from pyqtgraph.Qt import QtWidgets  # here, not at the top: Qt only for drawing, after the platform is chosen
    return QtWidgets.QApplication.instance() or QtWidgets.QApplication([])


_RETIRED: list[object] = []  # the drawn windows, kept alive (see _save)


def _save(app, win, out_png) -> Path:
    app.processEvents()
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    try:
        if not win.grab().save(str(out_png), "PNG"):
            raise OSError(f"cannot write {out_png}")
    finally:  # hidden and kept: freed, its items could still get queued paint events (see tb3_eval_gui.render)
        win.hide()
        app.processEvents()
        _RETIRED.append(win)
    return out_png


def draw_curves(csv_paths, out_png, labels=None, window: int = 50, size=(1000, 900)) -> Path:
    """Write a PNG with four panels; returns its path."""
    data = [read_training_csv(p) for p in csv_paths]
    labels = labels or [Path(p).parent.name or Path(p).stem for p in csv_paths]
    app = _qt_app()
    import pyqtgraph as pg  # as in _qt_app: Qt only for drawing
    pg.setConfigOptions(antialias=True, background="w", foreground="k")
    win = pg.GraphicsLayoutWidget()
    win.resize(*size)
    panels = [("score", "Total reward"), ("max_q", "Average max Q-value"), ("goal_rate", "Goals / attempts"),
              ("epsilon", "Epsilon")]
    for row, (key, title) in enumerate(panels):
        plot = win.addPlot(row=row, col=0, title=title)
        plot.showGrid(x=True, y=True, alpha=0.2)
        plot.getAxis("left").setWidth(70)
        plot.setLabel("bottom", "episode")
        if row == 0 and len(data) > 1:
            plot.addLegend()
        for i, (cols, label) in enumerate(zip(data, labels)):
            colour = COLOURS[i % len(COLOURS)]
            if key == "goal_rate":
                y = goal_rate(cols, window)
            else:
                y = cols[key]
                if key in ("score", "max_q"):
                    faint = pg.mkColor(colour)
                    faint.setAlpha(60)
                    plot.plot(cols["episode"], y, pen=pg.mkPen(faint, width=1))
                    y = moving_average(y, window)
            plot.plot(cols["episode"], y, pen=pg.mkPen(colour, width=2), name=label)
    return _save(app, win, out_png)


def draw_bands(groups: dict, out_png, window: int = 20, size=(1000, 800)) -> Path:
    """Seed bands: for each {label: [training.csv columns of one seed, ...]} the mean over seeds of the moving
    average (a line) and the range over seeds (a band), per panel (total reward, average max Q, goals / attempts)."""
    app = _qt_app()
    import pyqtgraph as pg  # as in _qt_app: Qt only for drawing
    pg.setConfigOptions(antialias=True, background="w", foreground="k")
    win = pg.GraphicsLayoutWidget()
    win.resize(*size)
    panels = [("score", "Total reward per episode (moving average; band: range over seeds)"),
              ("max_q", "Average max Q-value"), ("goal_rate", "Goals / attempts")]
    for row, (key, title) in enumerate(panels):
        plot = win.addPlot(row=row, col=0, title=title)
        plot.showGrid(x=True, y=True, alpha=0.2)
        plot.getAxis("left").setWidth(70)
        plot.setLabel("bottom", "episode")
        if row == 0:
            plot.addLegend()
        for i, (label, runs) in enumerate(groups.items()):
            colour = COLOURS[i % len(COLOURS)]
            n = min(len(c["episode"]) for c in runs)
            ys = np.array([(goal_rate(c, window) if key == "goal_rate" else moving_average(c[key], window))[:n]
                           for c in runs])
            x = runs[0]["episode"][:n]
            fill = pg.mkColor(colour)
            fill.setAlpha(50)
            lo = pg.PlotCurveItem(x, ys.min(axis=0), pen=pg.mkPen(fill))
            hi = pg.PlotCurveItem(x, ys.max(axis=0), pen=pg.mkPen(fill))
            plot.addItem(lo)
            plot.addItem(hi)
            plot.addItem(pg.FillBetweenItem(lo, hi, brush=fill))
            plot.plot(x, ys.mean(axis=0), pen=pg.mkPen(colour, width=2), name=f"{label} ({len(runs)} seeds)")
    return _save(app, win, out_png)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m turtlebot3_dqn.curves", description=__doc__.split("\n\n")[0])
    p.add_argument("csv", nargs="+", help="training.csv file(s)")
    p.add_argument("-o", "--output", default="curves.png")
    p.add_argument("--label", action="append", help="legend label per CSV (default: its folder name)")
    p.add_argument("--window", type=int, default=50, help="moving-average window in episodes")
    args = p.parse_args(argv)
    try:
        out = draw_curves(args.csv, args.output, args.label, args.window)
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
