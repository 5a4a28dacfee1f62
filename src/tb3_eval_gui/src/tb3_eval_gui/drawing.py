"""Drawing one episode of several models into a pyqtgraph PlotItem (used by the window and the report), and a
wander run's coverage map under it."""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PyQt5 import QtCore, QtGui, QtWidgets

from turtlebot3_dqn.runs.format import default_label

from .geometry import DEFAULT_RADIUS, box_corners, clean_world, world_bounds

PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf")
WALL_BRUSH = (90, 90, 90, 255)
CYLINDER_BRUSH = (150, 150, 150, 200)
OBSTACLE_BRUSH = (160, 160, 160, 120)
COVERAGE_ALPHA = 110  # of the covered cells, in the run's colour


def colour(i: int) -> str:
    return PALETTE[i % len(PALETTE)]


def group_colours(groups) -> list[str]:
    """One colour per run of `groups` (flattened in order): the group's palette colour for its first run, then
    darker and lighter shades of it for the other seeds."""
    out = []
    for gi, g in enumerate(groups):
        base = QtGui.QColor(colour(gi))
        for k in range(len(g.models)):
            c = base if k == 0 else (base.darker(100 + 35 * ((k + 1) // 2)) if k % 2 else
                                     base.lighter(100 + 25 * (k // 2)))
            out.append(c.name())
    return out


def _circle(x: float, y: float, r: float, pen, brush) -> QtWidgets.QGraphicsEllipseItem:
    item = QtWidgets.QGraphicsEllipseItem(x - r, y - r, 2 * r, 2 * r)
    item.setPen(pen)
    item.setBrush(brush)
    return item


class EpisodeView:
    """Owns the items of one plot: world, goal, start, each model's path, obstacles at a step with trails."""

    def __init__(self, plot: pg.PlotItem, legend: bool = True):
        self.plot = plot
        plot.setLabel("bottom", "x", units="m")
        plot.setLabel("left", "y", units="m")
        plot.showGrid(x=True, y=True, alpha=0.2)
        self.legend = plot.addLegend(offset=(5, 5), brush=(255, 255, 255, 170)) if legend else None
        self._world_items: list = []
        self._dynamic: list = []
        self._models: list = []  # (label, colour, Episode or None, Steps or None)
        self._obstacles: list = []  # (steps, [ellipse], [trail]) per model
        self._robot = None
        self.n_steps = 0
        self.step = 0
        self.radii: dict[str, float] = {}
        self.world: dict = {}
        self.coverage_item: pg.ImageItem | None = None  # one pixel per grid cell; covered cells opaque-ish
        self._coverage_key = None  # legend entry of the coverage map

    # --- world -------------------------------------------------------------------------------------------
    def set_world(self, world: dict | None) -> list[str]:
        """Draw walls and static cylinders; returns messages about entries that could not be drawn."""
        for it in self._world_items:
            self.plot.removeItem(it)
        self._world_items = []
        world, problems = clean_world(world)
        self.world = world
        pen = pg.mkPen(60, 60, 60, width=0)  # width 0: cosmetic hairline that does not pad the bounds
        for b in world.get("boxes", []):
            poly = QtGui.QPolygonF([QtCore.QPointF(float(x), float(y)) for x, y in box_corners(b)])
            item = QtWidgets.QGraphicsPolygonItem(poly)
            item.setPen(pen)
            item.setBrush(pg.mkBrush(*WALL_BRUSH))
            self._world_items.append(item)
        for c in world.get("cylinders", []):
            (x, y), r = c["center"][:2], float(c["radius"])
            self._world_items.append(_circle(x, y, r, pen, pg.mkBrush(*CYLINDER_BRUSH)))
        for it in self._world_items:
            self.plot.addItem(it)
        self.radii = {t["label"]: float(t.get("radius", DEFAULT_RADIUS)) for t in world["tracked"]}
        return problems

    def fit(self) -> None:
        xmin, xmax, ymin, ymax = self.bounds()
        self.plot.setRange(xRange=(xmin, xmax), yRange=(ymin, ymax), padding=0)

    def bounds(self):
        return world_bounds(self.world)

    # --- episode -----------------------------------------------------------------------------------------
    def clear_episode(self) -> None:
        for it in self._dynamic:
            self.plot.removeItem(it)
        if self.legend is not None:
            self.legend.clear()
            self._coverage_key = None
        self._dynamic, self._obstacles, self._models, self._robot = [], [], [], None
        self.n_steps = 0

    def _add(self, item, name: str | None = None):
        self.plot.addItem(item)
        self._dynamic.append(item)
        if name and self.legend is not None:
            self.legend.addItem(item, name)
        return item

    def set_episode(self, models) -> None:
        """`models`: list of (label, colour, Episode or None, Steps or None); draws them at the last step."""
        self.clear_episode()
        goals: list[tuple[float, float]] = []
        starts: list[tuple[float, float, str]] = []  # (x, y, colour)
        ends: dict[str, list[tuple[float, float, str]]] = {"collision": [], "timeout": []}
        for label, col, ep, steps in models:
            self._models.append((label, col, ep, steps))
            if ep is not None and ep.has_goal:  # a wander episode has none
                goals.append((ep.goal_x, ep.goal_y))
            if steps is None or len(steps) == 0:
                continue
            p = steps.robot
            self._add(pg.PlotDataItem(p[:, 0], p[:, 1], pen=pg.mkPen(col, width=2)), label)
            starts.append((p[0, 0], p[0, 1], col))
            if ep is not None and ep.outcome in ends:
                ends[ep.outcome].append((p[-1, 0], p[-1, 1], col))
            self.n_steps = max(self.n_steps, len(p))
            self._add_obstacles(steps, col)
        if starts:
            self._add(pg.ScatterPlotItem([s[0] for s in starts], [s[1] for s in starts], symbol="t1", size=12,
                                         pen=pg.mkPen("k"), brush=[pg.mkBrush(s[2]) for s in starts]), "start")
        if goals:
            g = np.unique(np.round(np.array(goals), 4), axis=0)
            self._add(pg.ScatterPlotItem(g[:, 0], g[:, 1], symbol="star", size=18, pen=pg.mkPen("k"),
                                         brush=pg.mkBrush("#ffd700")), "goal")
        for outcome, symbol in (("collision", "x"), ("timeout", "d")):
            pts = ends[outcome]
            if pts:
                self._add(pg.ScatterPlotItem([p[0] for p in pts], [p[1] for p in pts], symbol=symbol, size=18,
                                             pen=pg.mkPen("#d00000", width=2),
                                             brush=[pg.mkBrush(p[2]) for p in pts]), outcome)
        self._robot = self._add(pg.ScatterPlotItem(symbol="o", size=10, pen=pg.mkPen("k")))
        self.set_step(self.n_steps - 1)

    # --- coverage map -------------------------------------------------------------------------------------
    def set_coverage(self, grid, mask, col: str, name: str) -> None:
        """Draw the cells of `mask` ((ny, nx) bool over coverage.Grid `grid`) in `col`, semi-transparent, under the
        paths, with a legend entry `name`; `mask` None removes the map."""
        self.clear_coverage()
        if mask is None:
            return
        c = QtGui.QColor(col)
        rgba = np.zeros(mask.shape + (4,), dtype=np.uint8)
        rgba[mask] = (c.red(), c.green(), c.blue(), COVERAGE_ALPHA)
        item = pg.ImageItem(rgba, axisOrder="row-major", levels=(0, 255))  # row i = y, column j = x, row 0 at y0;
        # fixed levels: auto levels would stretch each channel of the colour to 255
        x0, y0, w, h = grid.extent
        item.setRect(QtCore.QRectF(x0, y0, w, h))
        item.setZValue(-5)  # under the world, the paths and the markers
        self.plot.addItem(item)
        self.coverage_item = item
        if self.legend is not None:
            c.setAlpha(COVERAGE_ALPHA)
            self._coverage_key = pg.ScatterPlotItem(symbol="s", size=12, pen=None, brush=pg.mkBrush(c))
            self.legend.addItem(self._coverage_key, name)

    def clear_coverage(self) -> None:
        if self.coverage_item is not None:
            self.plot.removeItem(self.coverage_item)
            self.coverage_item = None
        if self._coverage_key is not None and self.legend is not None:
            self.legend.removeItem(self._coverage_key)
        self._coverage_key = None

    def _add_obstacles(self, steps, col) -> None:
        k = steps.obstacles.shape[1] if steps.obstacles.ndim == 3 else 0
        pen = pg.mkPen(col, width=0)
        c = QtGui.QColor(col)
        c.setAlpha(70)
        trail_pen = pg.mkPen(c, width=1)
        ellipses, trails = [], []
        for j in range(k):
            lab = steps.labels[j] if j < len(steps.labels) else default_label(j)
            r = self.radii.get(lab, DEFAULT_RADIUS)
            ellipses.append(self._add(_circle(0, 0, r, pen, pg.mkBrush(*OBSTACLE_BRUSH))))
            trails.append(self._add(pg.PlotDataItem(pen=trail_pen)))
        self._obstacles.append((steps, ellipses, trails))

    def set_step(self, k: int) -> None:
        """Show the robots and the tracked obstacles at step k (each model clamped to its own last step)."""
        self.step = max(0, min(int(k), max(0, self.n_steps - 1)))
        for steps, ellipses, trails in self._obstacles:
            i = min(self.step, len(steps) - 1)
            for j, (ell, trail) in enumerate(zip(ellipses, trails)):
                x, y = steps.obstacles[i, j]
                r = ell.rect().width() / 2
                ell.setRect(x - r, y - r, 2 * r, 2 * r)
                tr = steps.obstacles[:i + 1, j]
                trail.setData(tr[:, 0], tr[:, 1])
        if self._robot is not None:
            xs, ys, brushes = [], [], []
            for _, col, _, steps in self._models:
                if steps is not None and len(steps):
                    i = min(self.step, len(steps) - 1)
                    xs.append(steps.robot[i, 0])
                    ys.append(steps.robot[i, 1])
                    brushes.append(pg.mkBrush(col))
            self._robot.setData(xs, ys, brush=brushes)

    def time_at_step(self) -> float | None:
        """Time since the episode start at the current step, from the longest episode that has times."""
        timed = [st for _, _, _, st in self._models if st is not None and st.t is not None and len(st)]
        if not timed:
            return None
        steps = max(timed, key=len)
        i = min(self.step, len(steps) - 1)
        return float(steps.t[i] - steps.t[0])
