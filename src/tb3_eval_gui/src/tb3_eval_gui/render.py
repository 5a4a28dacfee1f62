"""Offscreen PNG rendering with pyqtgraph: the paths of chosen episodes, the map of where each run fails, the
per-metric distributions and the seed-level performance profiles.

A Qt module (like drawing and app): report imports it only when it draws, so its tables load without Qt."""
from __future__ import annotations

import gc
import math
import os

import numpy as np
import pyqtgraph as pg
import pyqtgraph.exporters
from PyQt5 import QtCore, QtWidgets

from .drawing import EpisodeView, colour
from .geometry import ends_beside_tracked
from .metrics import METRICS


def ensure_app():
    """The QApplication; without a display, the offscreen platform is used (QT_QPA_PLATFORM, set before the
    application is made)."""
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    app = QtWidgets.QApplication.instance()
    if app is None:
        app = QtWidgets.QApplication(["tb3_eval_gui"])
    return app


def export_png(item, path, width: int | None = None) -> None:
    """Render a pyqtgraph item or scene to PNG (ImageExporter). The exporter's parameter tree (QObjects in reference
    cycles) is collected here: left to a later garbage collection, it was freed inside some paint event of another
    window and crashed it (AxisItem "wrapped C/C++ object has been deleted", then a segfault; seen in the tests)."""
    exp = pyqtgraph.exporters.ImageExporter(item)
    if width:
        exp.parameters()["width"] = int(width)
    exp.export(str(path))
    del exp
    gc.collect()


def _grid(n: int, cols: int):
    cols = max(1, min(cols, n))
    return cols, max(1, math.ceil(n / cols))


def _layout(width: int, height: int):
    app = ensure_app()
    pg.setConfigOptions(antialias=True, background="w", foreground="k")
    win = pg.GraphicsLayoutWidget()
    win.setAttribute(QtCore.Qt.WidgetAttribute.WA_DontShowOnScreen, True)  # laid out at its size, never on screen
    win.resize(width, height)
    win.show()
    app.processEvents()
    return app, win


_RETIRED: list[pg.GraphicsLayoutWidget] = []  # rendered windows, hidden and kept: see dispose()


def dispose(app, win) -> None:
    """Hide an offscreen window once its PNG is written, and keep it. Deleting it (or leaving it to the garbage
    collector) can free its items while Qt still has paint or resize events queued for them, which crashed a later
    event loop in the tests (LabelItem.resizeEvent, PlotCurveItem.paint); a hidden widget gets no such events."""
    win.hide()
    app.processEvents()
    _RETIRED.append(win)


def paths_png(models, episodes, path, cols: int = 3, cell: int = 460, colours=None) -> list[str]:
    """One plot per episode number with every model's path, the world and the obstacles at the end; returns
    messages about what could not be drawn."""
    episodes = list(episodes) or [0]
    c, r = _grid(len(episodes), cols)
    app, win = _layout(c * cell, r * cell)
    world = next((m.run.world for m in models if m.run.world), None)
    messages = []
    undrawn: dict = {}  # model label -> step-file problems
    for i, number in enumerate(episodes):
        plot = win.addPlot(row=i // c, col=i % c)
        view = EpisodeView(plot)
        problems = view.set_world(world)
        if i == 0:
            messages += problems
        entries = []
        for j, m in enumerate(models):
            ep = m.run.episode(number)
            try:
                steps = m.run.steps(number) if ep is not None else None
            except ValueError as exc:
                steps = None
                undrawn.setdefault(m.label, []).append(str(exc))
            entries.append((m.label, colours[j] if colours else colour(j), ep, steps))
        view.set_episode(entries)
        plot.setAspectLocked(True)
        outcomes = ", ".join(f"{lab}: {ep.outcome if ep else 'missing'}" for lab, _, ep, _ in entries)
        plot.setTitle(f"episode {number} ({outcomes})", size="9pt")
        view.fit()
    app.processEvents()
    export_png(win.scene(), path)
    dispose(app, win)
    for label, problems in undrawn.items():
        messages.append(f"paths.png: {label}: {len(problems)} path(s) not drawn, first: {problems[0]}")
    return messages


def _box(plot, x: float, v: np.ndarray, col: str, rng) -> None:
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    iqr = q3 - q1
    lo = v[v >= q1 - 1.5 * iqr].min()
    hi = v[v <= q3 + 1.5 * iqr].max()
    pen = pg.mkPen(col, width=2)
    c = pg.mkColor(col)
    c.setAlpha(50)
    plot.addItem(pg.BarGraphItem(x=[x], y0=[q1], height=[q3 - q1], width=0.6, pen=pen, brush=pg.mkBrush(c)))
    for xs, ys in (([x - 0.3, x + 0.3], [med, med]), ([x, x], [q3, hi]), ([x, x], [q1, lo]),
                   ([x - 0.15, x + 0.15], [hi, hi]), ([x - 0.15, x + 0.15], [lo, lo])):
        plot.addItem(pg.PlotDataItem(xs, ys, pen=pen))
    jitter = rng.uniform(-0.22, 0.22, len(v))
    plot.addItem(pg.ScatterPlotItem(x + jitter, v, size=5, pen=None, brush=pg.mkBrush(c.red(), c.green(),
                                                                                        c.blue(), 140)))


def distributions_png(models, path, subset: str = "success", cols: int = 4, cell: int = 330, colours=None) -> None:
    """One plot per metric: a box plot (quartiles, 1.5 IQR whiskers) and the points of each model."""
    c, r = _grid(len(METRICS), cols)
    app, win = _layout(c * cell, r * cell + 30)
    over = "reached goals" if subset == "success" else "all episodes"
    win.addLabel(f"Per-episode metrics over {over}", row=0, col=0, colspan=c)
    rng = np.random.default_rng(0)
    ticks = [(j, m.label) for j, m in enumerate(models)]
    for i, info in enumerate(METRICS):
        plot = win.addPlot(row=1 + i // c, col=i % c)
        plot.setTitle(f"{info.title} [{info.unit}]", size="9pt")
        plot.getAxis("bottom").setTicks([ticks])
        plot.showGrid(y=True, alpha=0.2)
        plot.setXRange(-0.6, len(models) - 0.4, padding=0)
        for j, m in enumerate(models):
            v = m.values(info.name, subset)
            v = v[np.isfinite(v)]
            if len(v):
                _box(plot, j, v, colours[j] if colours else colour(j), rng)
    app.processEvents()
    export_png(win.scene(), path)
    dispose(app, win)


def coverage_png(models, path, cols: int = 3, cell: int = 460, colours=None) -> list[str]:
    """One plot per wander run: the world, the coverage map of all its episodes and every episode's path; returns
    messages about runs without a map."""
    models = [m for m in models if m.wander is not None]
    c, r = _grid(max(1, len(models)), cols)
    app, win = _layout(c * cell, r * cell)
    messages = []
    for i, m in enumerate(models):
        col = colours[i] if colours else colour(i)
        plot = win.addPlot(row=i // c, col=i % c)
        view = EpisodeView(plot)
        view.set_world(m.run.world)
        cmap = m.wander.map
        if cmap is None:
            messages.append(f"coverage.png: {m.label}: no arena in run.json world, no coverage map")
        else:
            view.set_coverage(cmap.grid, cmap.union() & cmap.free, col, "coverage, all episodes")
        pen = pg.mkPen(pg.mkColor(col).darker(150), width=1)
        for ep in m.run.episodes:
            try:
                p = m.run.steps(ep.number).robot
            except ValueError:
                continue  # named in the run's warnings
            if len(p):
                plot.addItem(pg.PlotDataItem(p[:, 0], p[:, 1], pen=pen))
        plot.setAspectLocked(True)
        share = "n/a" if cmap is None else f"{m.wander.coverage:.1%} of {cmap.free_area:.2f} m^2"
        plot.setTitle(f"{m.label}: coverage {share}, {len(m.run.episodes)} episodes", size="9pt")
        view.fit()
    app.processEvents()
    export_png(win.scene(), path)
    dispose(app, win)
    return messages


FAILURES = ("collision", "timeout")


def has_failure(model) -> bool:
    """Whether a run has an episode that ended in a collision or a timeout."""
    return any(e.outcome in FAILURES for e in model.run.episodes)


def failed_runs(models) -> list:
    """The goal runs with an episode that ended in a collision or a timeout, in order."""
    return [m for m in models if has_failure(m)]


def failures_png(models, path, cols: int = 3, cell: int = 460, colours=None) -> list[str]:
    """One plot per run that failed somewhere: the world, the path of each failed episode, an x where a collision
    ended it and a diamond where it timed out, and its goal; returns messages about paths that could not be drawn.
    The whole test set's failures of a model on one map: where it fails, not which episode."""
    cols_of = colours or [colour(i) for i in range(len(models))]
    shown = [(m, col) for m, col in zip(models, cols_of) if has_failure(m)]
    c, r = _grid(max(1, len(shown)), cols)
    app, win = _layout(c * cell, r * cell)
    messages = []
    for i, (m, col) in enumerate(shown):
        plot = win.addPlot(row=i // c, col=i % c)
        view = EpisodeView(plot, legend=False)
        view.set_world(m.run.world)
        entries, undrawn = [], []
        failed = [e for e in m.run.episodes if e.outcome in FAILURES]
        for ep in failed:
            try:
                entries.append((f"{ep.number}", col, ep, m.run.steps(ep.number)))
            except ValueError as exc:
                undrawn.append(str(exc))
        view.set_episode(entries)
        plot.setAspectLocked(True)
        beside = sum(ends_beside_tracked(steps, m.run.world) for _, _, ep, steps in entries
                     if ep.outcome == "collision")
        counts = ", ".join(f"{sum(e.outcome == o for e in failed)} {o}s" for o in FAILURES)
        if m.run.world and m.run.world.get("tracked"):
            counts += f" ({beside} collisions beside a tracked obstacle)"
        plot.setTitle(f"{m.label}<br>{counts} in {len(m.run.episodes)} episodes", size="9pt")
        view.fit()
        if undrawn:
            messages.append(f"failures.png: {m.label}: {len(undrawn)} path(s) not drawn, first: {undrawn[0]}")
    app.processEvents()
    export_png(win.scene(), path)
    dispose(app, win)
    return messages


def profile_png(curves, path, width: int = 640, height: int = 460) -> None:
    """Performance profiles: for each (name, `seed_level.Profile`, colour), the fraction of runs whose score exceeds
    tau, as a step curve, with its bootstrap band where there is one."""
    app, win = _layout(width, height)
    plot = win.addPlot(row=0, col=0)
    plot.setTitle("Performance profile of the per-seed success rate (95% bootstrap band)", size="9pt")
    plot.setLabel("bottom", "success rate threshold tau")
    plot.setLabel("left", "fraction of runs with success rate > tau")
    plot.showGrid(x=True, y=True, alpha=0.2)
    plot.setXRange(0, 1, padding=0.02)
    plot.setYRange(0, 1, padding=0.02)
    plot.addLegend(offset=(-10, 10))
    for name, prof, col in curves:
        if np.isfinite(prof.low).all():
            c = pg.mkColor(col)
            c.setAlpha(50)
            lo, hi = (pg.PlotCurveItem(prof.taus, v, pen=pg.mkPen(c)) for v in (prof.low, prof.high))
            plot.addItem(lo)
            plot.addItem(hi)
            plot.addItem(pg.FillBetweenItem(lo, hi, brush=pg.mkBrush(c)))
        plot.addItem(pg.PlotDataItem(prof.taus, prof.fraction, pen=pg.mkPen(col, width=2), name=name))
    app.processEvents()
    export_png(win.scene(), path)
    dispose(app, win)


def power_png(title: str, curves, seeds_at_hand: int, path, width: int = 640, height: int = 460) -> None:
    """Power against seeds per algorithm: one curve per (label, seeds, power), the 0.8 line, and the seeds at hand."""
    app, win = _layout(width, height)
    plot = win.addPlot(row=0, col=0)
    plot.setTitle(title, size="9pt")
    plot.setLabel("bottom", "training seeds per algorithm")
    plot.setLabel("left", "power to detect the practical threshold")
    plot.showGrid(x=True, y=True, alpha=0.2)
    plot.setYRange(0, 1, padding=0.02)
    plot.addLegend(offset=(-10, -10))
    grey = (120, 120, 120)
    plot.addItem(pg.InfiniteLine(0.8, angle=0, pen=pg.mkPen(grey, style=QtCore.Qt.PenStyle.DashLine)))
    plot.addItem(pg.InfiniteLine(seeds_at_hand, angle=90, pen=pg.mkPen(grey, style=QtCore.Qt.PenStyle.DotLine)))
    for i, (label, ns, power) in enumerate(curves):
        plot.addItem(pg.PlotDataItem(ns, power, pen=pg.mkPen(pg.intColor(i, hues=max(len(curves), 1)), width=2),
                                     name=label))
    app.processEvents()
    export_png(win.scene(), path)
    dispose(app, win)
