"""The comparison window (PyQt5 + pyqtgraph): paths of one episode for every open run (runs grouped by algorithm,
one colour per group, a shade per seed), labelled scale sliders with an equal-aspect option, replay, per-episode,
per-group, per-run and comparison tables, PNG / CSV export. Every warning and error goes to the Messages tab.

With wander runs open (no goal), a row of coverage controls appears under the step slider: the coverage map of one
wander run (all its episodes, or the shown one) drawn under the paths, and the tables hold the wander metrics. With
goal runs only, nothing of it is shown."""
from __future__ import annotations

import traceback
from pathlib import Path

import numpy as np
import pyqtgraph as pg
from PyQt5 import QtCore, QtGui, QtWidgets

from . import groups as grp
from . import render, seed_level_report, seedstats, tables, wanderstats
from .drawing import EpisodeView, group_colours
from .run_reader import RunFormatError

COVERAGE_SCOPES = (("union", "all episodes (union)"), ("episode", "this episode"))
MAX_COLUMN = 250  # px; longer cells are elided, the full text is the tooltip
SCALE_MIN, SCALE_MAX = 20, 1000  # slider units: half of the visible span, in cm (0.2 m .. 10 m)


def _headers(table: QtWidgets.QTableWidget) -> tuple[QtWidgets.QHeaderView, QtWidgets.QHeaderView]:
    """(vertical, horizontal) header of `table`; a table view always has both (the stubs allow None)."""
    vertical, horizontal = table.verticalHeader(), table.horizontalHeader()
    assert vertical is not None and horizontal is not None
    return vertical, horizontal


def _fill(table: QtWidgets.QTableWidget, header: list[str], rows: list[list[str]], wrap: bool = False) -> None:
    """Fill a read-only table. `wrap`: columns share the table's width and long cells wrap (no horizontal
    scrolling)."""
    table.clear()
    table.setColumnCount(len(header))
    table.setRowCount(len(rows))
    table.setHorizontalHeaderLabels([str(h) for h in header])
    for i, row in enumerate(rows):
        for j, cell in enumerate(row):
            item = QtWidgets.QTableWidgetItem(str(cell))
            item.setToolTip(str(cell))
            item.setFlags(item.flags() & ~QtCore.Qt.ItemFlags(QtCore.Qt.ItemFlag.ItemIsEditable))
            table.setItem(i, j, item)
    vertical, horizontal = _headers(table)
    vertical.setVisible(False)
    if wrap:
        table.setWordWrap(True)
        table.setHorizontalScrollBarPolicy(QtCore.Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        horizontal.setSectionResizeMode(QtWidgets.QHeaderView.Stretch)
        vertical.setSectionResizeMode(QtWidgets.QHeaderView.ResizeToContents)
        return
    table.resizeColumnsToContents()
    for j in range(table.columnCount()):
        table.setColumnWidth(j, min(table.columnWidth(j), MAX_COLUMN))


def _text(item: QtWidgets.QTableWidgetItem | None) -> str:
    return item.text() if item else ""


def _table_rows(table: QtWidgets.QTableWidget) -> tables.Table:
    header = [_text(table.horizontalHeaderItem(j)) for j in range(table.columnCount())]
    rows = [[_text(table.item(i, j)) for j in range(table.columnCount())] for i in range(table.rowCount())]
    return header, rows


def _menu(bar: QtWidgets.QMenuBar | None, title: str) -> QtWidgets.QMenu:
    """A new menu `title` on `bar` (QMainWindow.menuBar() and addMenu(title) never give None; the stubs allow it)."""
    assert bar is not None
    menu = bar.addMenu(title)
    assert menu is not None
    return menu


def _action(menu: QtWidgets.QMenu, text: str, slot=None) -> QtWidgets.QAction:
    """A new action `text` (calling `slot`) in `menu` (addAction never gives None; the stubs allow it)."""
    act = menu.addAction(text, slot) if slot is not None else menu.addAction(text)
    assert act is not None
    return act


class MainWindow(QtWidgets.QMainWindow):
    """Open runs with `open_runs(paths)`; everything else is driven by the widgets."""

    def __init__(self, run_paths=(), subset: str = "success"):
        super().__init__()
        self.setWindowTitle("tb3_eval_gui: model evaluation")
        self.groups: list[grp.Group] = []
        self.colours: list[str] = []
        self.numbers: list[int] = []
        self.subset = subset
        self.messages: list[str] = []
        self._build()
        self.resize(1250, 820)
        if run_paths:
            self.open_runs(run_paths)
        else:
            self.status("Open run folders with File > Open run folder (or give them on the command line).")

    # --- construction --------------------------------------------------------------------------------------
    def _build(self) -> None:
        """The window: on the left the plot with its scale sliders and the episode, step and coverage rows; on the
        right the tables' tabs."""
        rows = (self._build_plot(), self._build_episode_row(), self._build_step_row())
        coverage_row = self._build_coverage_row()
        left = QtWidgets.QWidget()
        lv = QtWidgets.QVBoxLayout(left)
        lv.addLayout(rows[0], 1)
        lv.addLayout(rows[1])
        lv.addLayout(rows[2])
        lv.addWidget(coverage_row)
        tabs = self._build_tabs()
        split = QtWidgets.QSplitter()
        split.addWidget(left)
        split.addWidget(tabs)
        split.setStretchFactor(0, 3)
        split.setStretchFactor(1, 2)
        split.setSizes([720, 530])
        self.setCentralWidget(split)
        self._menus()
        self._set_enabled(False)

    def _build_plot(self) -> QtWidgets.QGridLayout:
        """The episode plot between its y (left) and x (below) scale sliders and the equal-aspect option."""
        pg.setConfigOptions(antialias=True, background="w", foreground="k")
        self.plot = pg.PlotWidget()
        self.view = EpisodeView(self.plot.getPlotItem())
        self.plot.getViewBox().sigRangeChangedManually.connect(self._sync_sliders)

        self.xscale = QtWidgets.QSlider(QtCore.Qt.Orientation.Horizontal)
        self.yscale = QtWidgets.QSlider(QtCore.Qt.Orientation.Vertical)
        self.xscale_label = QtWidgets.QLabel()
        self.yscale_label = QtWidgets.QLabel()
        self.yscale_label.setAlignment(QtCore.Qt.AlignmentFlag.AlignCenter)
        for s, tip in ((self.xscale, "x scale: visible width"), (self.yscale, "y scale: visible height")):
            s.setRange(SCALE_MIN, SCALE_MAX)
            s.setValue(220)
            s.setToolTip(tip)
        self.xscale.valueChanged.connect(lambda: self._scale_moved(self.xscale))
        self.yscale.valueChanged.connect(lambda: self._scale_moved(self.yscale))
        self.equal_aspect = QtWidgets.QCheckBox("equal aspect (1 m on x = 1 m on y)")
        self.equal_aspect.setChecked(True)
        self.equal_aspect.toggled.connect(lambda on: self._scale_moved(self.xscale) if on else None)

        ybox = QtWidgets.QVBoxLayout()
        ylab = QtWidgets.QLabel("y span")
        ylab.setAlignment(QtCore.Qt.AlignmentFlag.AlignCenter)
        ybox.addWidget(ylab)
        ybox.addWidget(self.yscale, 1, QtCore.Qt.AlignmentFlag.AlignHCenter)
        ybox.addWidget(self.yscale_label)
        xbox = QtWidgets.QHBoxLayout()
        xbox.addWidget(QtWidgets.QLabel("x span"))
        xbox.addWidget(self.xscale, 1)
        xbox.addWidget(self.xscale_label)
        xbox.addWidget(self.equal_aspect)
        plot_box = QtWidgets.QGridLayout()
        plot_box.addLayout(ybox, 0, 0)
        plot_box.addWidget(self.plot, 0, 1)
        plot_box.addLayout(xbox, 1, 1)
        self._scale_labels()
        return plot_box

    def _build_episode_row(self) -> QtWidgets.QHBoxLayout:
        self.ep_slider = QtWidgets.QSlider(QtCore.Qt.Orientation.Horizontal)
        self.ep_spin = QtWidgets.QSpinBox()
        self.prev_btn = QtWidgets.QPushButton("< Prev")
        self.next_btn = QtWidgets.QPushButton("Next >")
        self.ep_slider.valueChanged.connect(lambda i: self.show_episode_index(i))
        self.ep_spin.valueChanged.connect(self._spin_changed)
        self.prev_btn.clicked.connect(lambda: self.ep_slider.setValue(self.ep_slider.value() - 1))
        self.next_btn.clicked.connect(lambda: self.ep_slider.setValue(self.ep_slider.value() + 1))
        ep_row = QtWidgets.QHBoxLayout()
        for w in (QtWidgets.QLabel("Episode"), self.prev_btn, self.ep_slider, self.ep_spin, self.next_btn):
            ep_row.addWidget(w)
        return ep_row

    def _build_step_row(self) -> QtWidgets.QHBoxLayout:
        """The step slider and the replay (Play, a 60 ms timer)."""
        self.step_slider = QtWidgets.QSlider(QtCore.Qt.Orientation.Horizontal)
        self.step_slider.valueChanged.connect(self._step_changed)
        self.step_label = QtWidgets.QLabel("step -")
        self.step_label.setMinimumWidth(170)
        self.play_btn = QtWidgets.QPushButton("Play")
        self.play_btn.setCheckable(True)
        self.play_btn.toggled.connect(self._play)
        self.timer = QtCore.QTimer(self)
        self.timer.setInterval(60)
        self.timer.timeout.connect(self._tick)
        step_row = QtWidgets.QHBoxLayout()
        for w in (QtWidgets.QLabel("Step"), self.play_btn, self.step_slider, self.step_label):
            step_row.addWidget(w)
        return step_row

    def _build_coverage_row(self) -> QtWidgets.QWidget:
        """The coverage controls: hidden until wander runs are open."""
        self.cov_box = QtWidgets.QCheckBox("coverage map")
        self.cov_box.setToolTip("the cells the robot's footprint swept, over the free area (wander runs)")
        self.cov_run = QtWidgets.QComboBox()
        self.cov_scope = QtWidgets.QComboBox()
        for key, text in COVERAGE_SCOPES:
            self.cov_scope.addItem(text, key)
        self.cov_label = QtWidgets.QLabel()
        self.cov_box.toggled.connect(self._update_coverage)
        self.cov_run.currentIndexChanged.connect(self._update_coverage)
        self.cov_scope.currentIndexChanged.connect(self._update_coverage)
        self.cov_row = QtWidgets.QWidget()
        cov_layout = QtWidgets.QHBoxLayout(self.cov_row)
        cov_layout.setContentsMargins(0, 0, 0, 0)
        for w in (self.cov_box, QtWidgets.QLabel("run"), self.cov_run, self.cov_scope, self.cov_label):
            cov_layout.addWidget(w)
        cov_layout.addStretch(1)
        self.cov_row.hide()  # shown when wander runs are open
        return self.cov_row

    def _build_tabs(self) -> QtWidgets.QTabWidget:
        """Episode, Statistics, Per run, Comparison (with its note) and Messages."""
        self.ep_table = QtWidgets.QTableWidget()
        self.stats_table = QtWidgets.QTableWidget()
        self.runs_table = QtWidgets.QTableWidget()
        self.cmp_table = QtWidgets.QTableWidget()
        self.msg_list = QtWidgets.QPlainTextEdit()
        self.msg_list.setReadOnly(True)
        self.msg_list.setPlaceholderText("No warnings or errors.")
        self.tabs = QtWidgets.QTabWidget()
        self.tabs.addTab(self.ep_table, "Episode")
        self.tabs.addTab(self.stats_table, "Statistics")
        self.tabs.addTab(self.runs_table, "Per run")
        cmp_page = QtWidgets.QWidget()
        cv = QtWidgets.QVBoxLayout(cmp_page)
        cv.setContentsMargins(0, 0, 0, 0)
        self.cmp_note = note = QtWidgets.QLabel(tables.COMPARISON_NOTE)
        note.setWordWrap(True)
        cv.addWidget(note)
        cv.addWidget(self.cmp_table, 1)
        self.tabs.addTab(cmp_page, "Comparison")
        self.tabs.addTab(self.msg_list, "Messages")
        self.msg_tab = self.tabs.indexOf(self.msg_list)
        return self.tabs

    def _menus(self) -> None:
        m = _menu(self.menuBar(), "&File")
        for text, key, slot in (("&Open run folder...", "Ctrl+O", self.open_dialog),
                                ("&Close all runs", None, self.close_all),
                                ("Export view as &PNG...", "Ctrl+E", self.export_png_dialog),
                                ("Export tables as &CSV...", None, self.export_csv_dialog),
                                ("&Quit", "Ctrl+Q", self.close)):
            act = _action(m, text, slot)
            if key:
                act.setShortcut(QtGui.QKeySequence(key))
        v = _menu(self.menuBar(), "&View")
        _action(v, "&Fit to arena", self.fit)
        self.all_act = _action(v, "Statistics over &all episodes (not only reached goals)")
        self.all_act.setCheckable(True)
        self.all_act.setChecked(self.subset == "all")
        self.all_act.toggled.connect(lambda on: self.set_subset("all" if on else "success"))

    def _set_enabled(self, on: bool) -> None:
        for w in (self.ep_slider, self.ep_spin, self.prev_btn, self.next_btn, self.step_slider, self.play_btn):
            w.setEnabled(on)

    # --- messages --------------------------------------------------------------------------------------------
    @property
    def models(self) -> list:
        return [m for g in self.groups for m in g.models]

    @property
    def wander_models(self) -> list:
        return [m for m in self.models if m.wander is not None]

    def status(self, text: str, error: bool = False) -> None:
        """Show `text` in the status bar; `error` (a warning or an error) also adds it, once, to Messages."""
        bar = self.statusBar()
        assert bar is not None  # QMainWindow.statusBar() makes one when there is none; the stubs allow None
        bar.showMessage(text)
        if error and text not in self.messages:
            self.messages.append(text)
            self.msg_list.appendPlainText(text)
            self.tabs.setTabText(self.msg_tab, f"Messages ({len(self.messages)})")

    def report_exception(self, exc: BaseException) -> None:
        """Show an unexpected error instead of crashing (also used as sys.excepthook by the CLI)."""
        self.status(f"error: {exc}", error=True)
        self.msg_list.appendPlainText("".join(traceback.format_exception(type(exc), exc, exc.__traceback__)))

    # --- runs ------------------------------------------------------------------------------------------------
    def open_dialog(self) -> None:
        path = QtWidgets.QFileDialog.getExistingDirectory(self, "Open run folder")
        if path:
            self.open_runs([path])

    def open_runs(self, paths) -> int:
        """Add run folders or groups (`groups.parse_spec` words); returns how many runs opened. Bad folders are
        reported, the rest still open."""
        try:
            specs = grp.parse_specs(paths)
        except ValueError as exc:
            self.status(str(exc), error=True)
            return 0
        new, errors = grp.load_groups(specs, taken=[g.name for g in self.groups])
        for e in errors:
            self.status(e, error=True)
        if new:
            for w in (w for g in new for w in g.warnings):  # runs of one group that ran different goals
                self.status(w, error=True)
            for m in (m for g in new for m in g.models):
                for w in m.warnings:
                    self.status(w, error=True)
            self.groups.extend(new)
            self.colours = group_colours(self.groups)
            self._refresh_all()
            if not errors:
                self.status(f"opened {', '.join(g.name for g in new)}; {len(self.models)} run(s) in "
                            f"{len(self.groups)} group(s) open")
        return sum(len(g.models) for g in new)

    def close_all(self) -> None:
        self.groups, self.colours = [], []
        self._refresh_all()
        self.status("all runs closed")

    def set_subset(self, subset: str) -> None:
        self.subset = subset
        self._refresh_stats()

    def _refresh_all(self) -> None:
        try:
            self._refresh()
        except Exception as exc:  # noqa: BLE001 - a surprise in one run must not take the window down
            self.report_exception(exc)

    def _refresh(self) -> None:
        stages = {m.run.stage for m in self.models if m.run.stage is not None}
        if len(stages) > 1:
            self.status(f"runs of different stages open ({', '.join(map(str, sorted(stages, key=str)))}); "
                        f"the arena of {self.models[0].label} is drawn", error=True)
        world = next((m.run.world for m in self.models if m.run.world), None)
        if self.models and world is None:
            self.status("no world geometry in run.json: walls and static obstacles are not drawn", error=True)
        for problem in self.view.set_world(world):
            self.status(problem, error=True)
        self._refresh_coverage_runs()
        self.numbers = sorted({e.number for m in self.models for e in m.run.episodes})
        self._set_enabled(bool(self.numbers))
        for w in (self.ep_slider, self.ep_spin):
            w.blockSignals(True)
        self.ep_slider.setRange(0, max(0, len(self.numbers) - 1))
        self.ep_spin.setRange(self.numbers[0] if self.numbers else 0, self.numbers[-1] if self.numbers else 0)
        self.ep_slider.setValue(0)
        for w in (self.ep_slider, self.ep_spin):
            w.blockSignals(False)
        self._refresh_stats()
        self.fit()
        if self.numbers:
            self.show_episode_index(0)
        else:
            self.view.clear_episode()
            self._update_coverage()
            _fill(self.ep_table, ["quantity"], [])
            if self.models:
                self.status("the open runs have no episodes (empty runs)", error=True)

    def _refresh_stats(self) -> None:
        wander = [g for g in self.groups if wanderstats.is_wander_group(g)]
        goal = [g for g in self.groups if g not in wander]
        gaggs = [seedstats.aggregate_group(g, self.subset) for g in goal]
        comps = seedstats.compare_all_groups(goal)
        stats_t = tables.group_table(gaggs)
        runs_t = tables.statistics_table([a for g in gaggs for a in g.per_seed], compact=False)
        cmp_t = tables.comparison_table(comps, compact=True)
        note = tables.COMPARISON_NOTE
        seeds = seed_level_report.seed_level(goal, gaggs)
        if seeds:
            cmp_t[1].extend(seed_level_report.compact_rows(seeds))
            note = f"{note}\n{seed_level_report.COMPACT_NOTE}"
        self.cmp_note.setText(note)
        wcomps: list[wanderstats.WanderComparison] = []
        if wander:
            wcomps = wanderstats.compare_all_wander_groups(wander)
            w_stats = tables.wander_group_table([wanderstats.aggregate_wander_group(g) for g in wander])
            w_runs = tables.wander_run_table([m for g in wander for m in g.models])
            w_cmp = tables.wander_comparison_table(wcomps, compact=True)
            stats_t = tables.stack(stats_t, w_stats) if goal else w_stats
            runs_t = tables.stack(runs_t, w_runs) if goal else w_runs
            cmp_t = (cmp_t[0], cmp_t[1] + w_cmp[1]) if comps else w_cmp
            self.cmp_note.setText(f"{note}\n{tables.WANDER_COMPARISON_NOTE}" if comps
                                  else tables.WANDER_COMPARISON_NOTE)
        _fill(self.stats_table, *stats_t, wrap=True)
        _fill(self.runs_table, *runs_t)
        _fill(self.cmp_table, *cmp_t, wrap=True)
        warnings = [w for c in comps for w in c.warnings] + [w for c in wcomps for w in c.warnings]
        for w in warnings:
            self.status(w, error=True)

    # --- coverage map ----------------------------------------------------------------------------------------
    def _refresh_coverage_runs(self) -> None:
        """The coverage controls list the wander runs; shown (and the map switched on) when the first opens."""
        labels = [m.label for m in self.wander_models]
        was_shown = not self.cov_row.isHidden()
        current = self.cov_run.currentText()
        for w in (self.cov_run, self.cov_box):
            w.blockSignals(True)
        self.cov_run.clear()
        self.cov_run.addItems(labels)
        if current in labels:
            self.cov_run.setCurrentIndex(labels.index(current))
        if labels and not was_shown:
            self.cov_box.setChecked(True)
        for w in (self.cov_run, self.cov_box):
            w.blockSignals(False)
        self.cov_row.setVisible(bool(labels))

    def set_coverage(self, scope: str | None = None, run: str | None = None, on: bool = True) -> None:
        """Choose the coverage map: `scope` "union" or "episode", `run` a wander run's label (ValueError if
        unknown), `on` False hides it."""
        if scope is not None:
            keys = [k for k, _ in COVERAGE_SCOPES]
            if scope not in keys:
                raise ValueError(f"coverage scope {scope!r}: expected one of {', '.join(keys)}")
            self.cov_scope.setCurrentIndex(keys.index(scope))
        if run is not None:
            i = self.cov_run.findText(run)
            if i < 0:
                raise ValueError(f"coverage run {run!r}: not an open wander run (open: "
                                 f"{', '.join(m.label for m in self.wander_models) or 'none'})")
            self.cov_run.setCurrentIndex(i)
        self.cov_box.setChecked(on)
        self._update_coverage()

    def _update_coverage(self, *_) -> None:
        """Draw the chosen coverage map (or none) and say what it shows."""
        model = next((m for m in self.wander_models if m.label == self.cov_run.currentText()), None)
        cmap = model.wander.map if model is not None else None
        if model is None or cmap is None or not self.cov_box.isChecked():
            self.view.clear_coverage()
            self.cov_label.setText("" if model is None or cmap is not None else "no arena in run.json: no map")
            return
        col = self.colours[next(i for i, m in enumerate(self.models) if m is model)]
        if self.cov_scope.currentData() == "episode":
            mask, share = cmap.covered.get(self.episode), cmap.episode_coverage(self.episode)
            name = f"coverage, episode {self.episode}"
        else:
            mask, share = cmap.union(), cmap.run_coverage()
            name = "coverage, all episodes"
        if mask is None:  # the episode has no path
            mask = np.zeros_like(cmap.free)
        self.view.set_coverage(cmap.grid, mask & cmap.free, col, f"{name} ({tables.fmt(share, '{:.1%}')})")
        self.cov_label.setText(f"{tables.fmt(share, '{:.1%}')} of {cmap.free_area:.2f} m^2 free, "
                               f"radius {cmap.radius:.3f} m")

    # --- episode and step ------------------------------------------------------------------------------------
    @property
    def episode(self) -> int | None:
        return self.numbers[self.ep_slider.value()] if self.numbers else None

    def _spin_changed(self, number: int) -> None:
        if not self.numbers:
            return
        i = min(range(len(self.numbers)), key=lambda k: abs(self.numbers[k] - number))
        if i != self.ep_slider.value():
            self.ep_slider.setValue(i)
        elif self.numbers[i] != number:
            self.ep_spin.blockSignals(True)
            self.ep_spin.setValue(self.numbers[i])
            self.ep_spin.blockSignals(False)

    def show_episode_index(self, i: int) -> None:
        if not self.numbers:
            return
        i = max(0, min(i, len(self.numbers) - 1))
        number = self.numbers[i]
        self.ep_spin.blockSignals(True)
        self.ep_spin.setValue(number)
        self.ep_spin.blockSignals(False)
        entries, problems = [], []
        for j, m in enumerate(self.models):
            ep = m.run.episode(number)
            steps = None
            if ep is None:
                problems.append(f"{m.label} has no episode {number}")
            else:
                try:
                    steps = m.run.steps(number)
                except RunFormatError as exc:
                    problems.append(str(exc))
            entries.append((m.label, self.colours[j], ep, steps))
        self.view.set_episode(entries)
        self._update_coverage()
        self.step_slider.blockSignals(True)
        self.step_slider.setRange(0, max(0, self.view.n_steps - 1))
        self.step_slider.setValue(self.view.step)
        self.step_slider.blockSignals(False)
        self._step_label()
        _fill(self.ep_table, *tables.episode_table(self.models, number))
        if problems:
            for p in problems:
                self.status(p, error=True)
        else:
            outcomes = ", ".join(f"{lab}: {ep.outcome}" for lab, _, ep, _ in entries if ep)
            self.status(f"episode {number}: {outcomes}")

    def _step_changed(self, k: int) -> None:
        self.view.set_step(k)
        self._step_label()

    def _step_label(self) -> None:
        t = self.view.time_at_step()
        ts = f", t = {t:.1f} s" if t is not None else ""
        self.step_label.setText(f"step {self.view.step} / {max(0, self.view.n_steps - 1)}{ts}")

    def _play(self, on: bool) -> None:
        if on:
            if self.step_slider.value() >= self.step_slider.maximum():
                self.step_slider.setValue(0)
            self.timer.start()
        else:
            self.timer.stop()
        self.play_btn.setText("Pause" if on else "Play")

    def _tick(self) -> None:
        if self.step_slider.value() >= self.step_slider.maximum():
            self.play_btn.setChecked(False)
        else:
            self.step_slider.setValue(self.step_slider.value() + 1)

    # --- scale -----------------------------------------------------------------------------------------------
    def fit(self) -> None:
        """Show the whole arena with equal scales on x and y (as far as the sliders allow)."""
        xmin, xmax, ymin, ymax = self.view.bounds()
        half = max(xmax - xmin, ymax - ymin) / 2
        self._centre = ((xmin + xmax) / 2, (ymin + ymax) / 2)
        vb = self.plot.getViewBox()
        w, h = vb.width(), vb.height()
        aspect = w / h if w > 10 and h > 10 else 1.0
        halves = (half * max(1.0, aspect), half * max(1.0, 1 / aspect))
        for s, hv in zip((self.xscale, self.yscale), halves):
            s.blockSignals(True)
            s.setValue(int(round(min(max(hv * 100, SCALE_MIN), SCALE_MAX))))
            s.blockSignals(False)
        self._apply_scale()

    def showEvent(self, event) -> None:  # noqa: N802 - Qt name
        super().showEvent(event)
        if not getattr(self, "_shown", False):
            self._shown = True
            QtCore.QTimer.singleShot(0, self.fit)  # once laid out, so the widget's aspect is known

    def _scale_moved(self, slider) -> None:
        """A slider moved: with equal aspect the other one follows, so 1 m is as long on x as on y."""
        if self.equal_aspect.isChecked():
            vb = self.plot.getViewBox()
            w, h = vb.width(), vb.height()
            if w > 10 and h > 10:
                other, ratio = (self.yscale, h / w) if slider is self.xscale else (self.xscale, w / h)
                other.blockSignals(True)
                other.setValue(int(round(min(max(slider.value() * ratio, SCALE_MIN), SCALE_MAX))))
                other.blockSignals(False)
        self._apply_scale()

    def _scale_labels(self) -> None:
        self.xscale_label.setText(f"{2 * self.xscale.value() / 100:.2f} m")
        self.yscale_label.setText(f"{2 * self.yscale.value() / 100:.2f} m")

    def _apply_scale(self) -> None:
        """Horizontal slider = half the visible x span, vertical slider = half the y span (cm), about the centre."""
        (x0, x1), (y0, y1) = self.plot.getViewBox().viewRange()
        cx, cy = getattr(self, "_centre", ((x0 + x1) / 2, (y0 + y1) / 2))
        hx, hy = self.xscale.value() / 100, self.yscale.value() / 100
        self.plot.getViewBox().setRange(xRange=(cx - hx, cx + hx), yRange=(cy - hy, cy + hy), padding=0)
        self._scale_labels()

    def _sync_sliders(self, *_):
        """After a mouse pan or zoom the sliders follow the view."""
        (x0, x1), (y0, y1) = self.plot.getViewBox().viewRange()
        self._centre = ((x0 + x1) / 2, (y0 + y1) / 2)
        for s, half in ((self.xscale, (x1 - x0) / 2), (self.yscale, (y1 - y0) / 2)):
            s.blockSignals(True)
            s.setValue(int(round(min(max(half * 100, SCALE_MIN), SCALE_MAX))))
            s.blockSignals(False)
        self._scale_labels()

    # --- export ----------------------------------------------------------------------------------------------
    def export_png(self, path) -> None:
        render.export_png(self.plot.getPlotItem(), path, width=max(800, self.plot.width()))
        self.status(f"view written to {path}")

    def export_csv(self, path) -> list[Path]:
        base = Path(path)
        stem = base.with_suffix("")
        out = []
        for name, table in (("episode", self.ep_table), ("statistics", self.stats_table),
                            ("runs", self.runs_table), ("comparison", self.cmp_table)):
            p = Path(f"{stem}_{name}.csv")
            tables.write_csv(p, *_table_rows(table))
            out.append(p)
        self.status("tables written to " + ", ".join(str(p) for p in out))
        return out

    def _save_dialog(self, title, default, filt):
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, title, default, filt)
        return path

    def export_png_dialog(self) -> None:
        path = self._save_dialog("Export view", f"episode_{self.episode}.png", "PNG images (*.png)")
        if path:
            try:
                self.export_png(path)
            except Exception as exc:  # noqa: BLE001 - shown, not raised
                self.status(f"cannot write {path}: {exc}", error=True)

    def export_csv_dialog(self) -> None:
        path = self._save_dialog("Export tables (writes <name>_episode.csv, _statistics.csv, _runs.csv, "
                                 "_comparison.csv)", "tables.csv", "CSV files (*.csv)")
        if path:
            try:
                self.export_csv(path)
            except OSError as exc:
                self.status(f"cannot write {path}: {exc}", error=True)
