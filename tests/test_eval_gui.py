"""tb3_eval_gui window under pytest-qt on the offscreen platform."""
import os

os.environ["QT_QPA_PLATFORM"] = "offscreen"

import pytest  # noqa: E402

import evalfixtures as fx  # noqa: E402
from tb3_eval_gui.app import MainWindow  # noqa: E402


@pytest.fixture
def runs(tmp_path):
    return fx.two_runs(tmp_path, 8)


@pytest.fixture
def win(qtbot, keep_window, runs):
    w = MainWindow(list(runs))
    keep_window(w)
    w.show()
    qtbot.waitExposed(w)
    return w


def table_text(t):
    return [[t.item(i, j).text() if t.item(i, j) else "" for j in range(t.columnCount())]
            for i in range(t.rowCount())]


def test_opens_two_runs(win):
    assert [m.label for m in win.models] == ["d3qn", "d2qn"]
    names = [label.text for _, label in win.view.legend.items]
    assert "d3qn" in names and "d2qn" in names and "goal" in names and "start" in names
    assert win.ep_spin.value() == 0 and win.ep_slider.maximum() == 7
    header = [win.stats_table.horizontalHeaderItem(j).text() for j in range(win.stats_table.columnCount())]
    assert header == ["quantity", "d3qn", "d2qn"]
    assert win.cmp_table.rowCount() > 0
    assert len(win.view._world_items) == 4  # the four walls from run.json


def test_scale_sliders_set_view_range(win, qtbot):
    win.equal_aspect.setChecked(False)  # each slider on its own
    vb = win.plot.getViewBox()
    (x0, x1), (y0, y1) = vb.viewRange()
    win.xscale.setValue(100)  # half width 1 m
    (nx0, nx1), (ny0, ny1) = vb.viewRange()
    assert nx1 - nx0 == pytest.approx(2.0, abs=1e-6) and (nx0, nx1) != (x0, x1)
    assert (ny0, ny1) == pytest.approx((y0, y1))
    win.yscale.setValue(50)  # half height 0.5 m
    (mx0, mx1), (my0, my1) = vb.viewRange()
    assert my1 - my0 == pytest.approx(1.0, abs=1e-6) and (mx0, mx1) == pytest.approx((nx0, nx1))
    win.xscale.setValue(win.xscale.maximum())
    assert vb.viewRange()[0][1] - vb.viewRange()[0][0] == pytest.approx(20.0, abs=1e-6)
    assert win.xscale_label.text() == "20.00 m" and win.yscale_label.text() == "1.00 m"
    win.fit()
    (fx0, fx1), (fy0, fy1) = vb.viewRange()
    assert fx0 <= -2.0 and fx1 >= 2.0 and fy0 <= -2.0 and fy1 >= 2.0


def test_scale_sliders_are_labelled_and_keep_equal_aspect(win, qtbot):
    from PyQt5 import QtWidgets
    texts = [w.text() for w in win.findChildren(QtWidgets.QLabel) if w.isVisible()]
    assert "x span" in texts and "y span" in texts
    assert win.equal_aspect.isVisible() and win.equal_aspect.isChecked()
    vb = win.plot.getViewBox()
    ratio = vb.width() / vb.height()
    for slider, value in ((win.xscale, 150), (win.yscale, 90)):
        slider.setValue(value)
        (x0, x1), (y0, y1) = vb.viewRange()
        assert (x1 - x0) / (y1 - y0) == pytest.approx(ratio, rel=0.03)  # 1 m on x is as long as 1 m on y
        assert win.xscale_label.text() == f"{x1 - x0:.2f} m" and win.yscale_label.text() == f"{y1 - y0:.2f} m"
    win.equal_aspect.setChecked(False)
    (x0, x1), (y0, y1) = vb.viewRange()
    win.xscale.setValue(60)
    assert vb.viewRange()[1] == pytest.approx([y0, y1])  # now y stays


def test_episode_selection_changes_tables(win, qtbot):
    before = table_text(win.ep_table)
    stats_before = table_text(win.stats_table)
    qtbot.mouseClick(win.next_btn, 1)  # Qt.LeftButton
    assert win.ep_spin.value() == 1 and win.ep_slider.value() == 1
    after = table_text(win.ep_table)
    assert after != before
    assert table_text(win.stats_table) == stats_before  # aggregates do not depend on the episode
    win.ep_spin.setValue(5)
    assert win.ep_slider.value() == 5 and win.episode == 5
    goal_row = [r for r in table_text(win.ep_table) if r[0].startswith("goal")][0]
    ep5 = win.models[0].run.episode(5)
    assert goal_row[1] == f"({ep5.goal_x:.3f}, {ep5.goal_y:.3f})"
    qtbot.mouseClick(win.prev_btn, 1)
    assert win.episode == 4


def test_step_slider_replays(win):
    win.ep_spin.setValue(2)
    assert win.step_slider.value() == win.step_slider.maximum() == win.view.n_steps - 1
    robot = win.view._robot
    end = list(zip(*robot.getData()))
    win.step_slider.setValue(0)
    start = list(zip(*robot.getData()))
    assert start != end and start[0] == pytest.approx((0.0, 0.0))
    assert win.step_label.text().startswith("step 0 /")
    win.play_btn.setChecked(True)
    win._tick()
    assert win.step_slider.value() == 1
    win.play_btn.setChecked(False)


def test_bad_input_is_reported_not_fatal(win, tmp_path):
    (tmp_path / "notarun").mkdir()
    assert win.open_runs([str(tmp_path / "notarun")]) == 0
    assert "not a run folder" in win.statusBar().currentMessage()
    assert len(win.models) == 2
    (win.models[1].run.path / "3.txt").write_text("# robot_x robot_y t\n0 0 0\n0 zz 1\n")
    win.models[1].run._steps.pop(3, None)
    win.ep_spin.setValue(3)
    assert "3.txt:3" in win.statusBar().currentMessage()
    assert "3.txt:3" in win.msg_list.toPlainText()
    win.report_exception(RuntimeError("boom"))
    assert "boom" in win.statusBar().currentMessage()


def test_export_png_and_csv(win, tmp_path):
    from PyQt5 import QtGui
    png = tmp_path / "view.png"
    win.export_png(png)
    img = QtGui.QImage(str(png))
    assert not img.isNull() and img.width() >= 800
    files = win.export_csv(tmp_path / "tables.csv")
    assert [f.name for f in files] == ["tables_episode.csv", "tables_statistics.csv", "tables_runs.csv",
                                       "tables_comparison.csv"]
    assert files[1].read_text().splitlines()[0] == "quantity,d3qn,d2qn"


def test_empty_window_then_open_and_close(qtbot, keep_window, runs):
    w = MainWindow()
    keep_window(w)
    assert not w.ep_slider.isEnabled()
    assert w.open_runs([str(runs[0])]) == 1 and w.ep_slider.isEnabled()
    w.all_act.setChecked(True)
    assert "all episodes" in w.stats_table.item(7, 0).text()
    w.close_all()
    assert w.models == [] and w.ep_table.rowCount() == 0


def test_malformed_world_is_reported(qtbot, keep_window, tmp_path):
    import json
    d = fx.write_run(tmp_path / "w", n_episodes=2)
    info = json.loads((d / "run.json").read_text())
    info["world"]["boxes"][0] = {"center": [0, 0]}  # no size
    info["world"]["cylinders"] = "nope"
    (d / "run.json").write_text(json.dumps(info))
    w = MainWindow([str(d)])
    keep_window(w)
    text = w.msg_list.toPlainText()
    assert "world.boxes[0] left out" in text and "world.cylinders is not a list" in text
    assert len(w.view._world_items) == 3 and w.ep_table.rowCount() > 0


def test_messages_tab_shows_reader_warnings(qtbot, keep_window, tmp_path):
    d = fx.write_run(tmp_path / "w", n_episodes=4)
    (d / "2.txt").write_text("")
    with open(d / "episodes.txt", "a") as f:
        f.write("4 0.5")
    w = MainWindow([str(d)])
    keep_window(w)
    text = w.msg_list.toPlainText()
    assert "episodes.txt:6: torn last line left out" in text
    assert "1 step file(s) with no steps (empty or header only): 2.txt" in text
    assert w.tabs.tabText(w.msg_tab) == f"Messages ({len(w.messages)})" and len(w.messages) >= 2
    assert len(w.models[0].metrics) == 4
