"""Wander runs (seed 003: no goal) in tb3_eval_gui: the run format's `nan nan` goals, coverage on hand-made worlds
whose answer is known, the wander metrics, groups and `wander_rows`, the window's coverage map, the report and the
`--screenshot --coverage` command."""
import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

os.environ["QT_QPA_PLATFORM"] = "offscreen"

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import evalfixtures as fx  # noqa: E402
from tb3_eval_gui import coverage as cv, report, run_reader, tables, wanderstats  # noqa: E402
from tb3_eval_gui.analysis import measure  # noqa: E402
from turtlebot3_dqn.runs import format as rf  # noqa: E402

NODE = Path(__file__).resolve().parents[1] / "src" / "tb3_eval_gui" / "nodes" / "tb3_eval_gui"
BURGER, WAFFLE = 0.089, 0.153
ROOM = fx.room_geometry()  # inner faces at +-1 m: 4 m^2, 1600 cells of 0.05 m


def room_map(paths, world=ROOM, radius=BURGER, cell=cv.CELL):
    cmap, problems = cv.coverage_map(world, dict(enumerate(paths)), radius, cell)
    assert problems == []
    return cmap


# ---------------------------------------------------------------------------------------------------------------
# the format

def test_wander_episode_lines_round_trip():
    line = rf.episode_line(3, math.nan, math.nan, 40.0, True, "timeout")
    assert line == "3 nan nan 40.000 True timeout"
    e = rf.parse_episode_line(line, "episodes.txt", 4)
    assert (e.number, e.travel_time, e.succeeded, e.outcome, e.has_goal) == (3, 40.0, True, "timeout", False)
    assert math.isnan(e.goal_x) and math.isnan(e.goal_y)
    c = rf.parse_episode_line("4 NaN nan 2.5 false collision", "episodes.txt", 5)
    assert (c.succeeded, c.outcome, c.has_goal) == (False, "collision", False)
    assert rf.parse_episode_line("0 0.5 -1.2 12.4 True goal", "e", 1).has_goal
    assert [rf.succeeded_for(o, has_goal=False) for o in ("timeout", "collision")] == [True, False]
    assert [rf.succeeded_for(o) for o in rf.OUTCOMES] == [True, False, False]
    for gx, gy in ((math.nan, 0.5), (math.inf, 0.0)):
        with pytest.raises(ValueError, match="finite, or NaN in both"):
            rf.episode_line(0, gx, gy, 1.0, True, "timeout")


@pytest.mark.parametrize("line,message", [
    ("0 nan 0.5 10 True timeout", "goal_x 'nan' goal_y '0.5': an episode without a goal has nan in both columns"),
    ("0 0.5 nan 10 True timeout", "goal_x '0.5' goal_y 'nan'"),
    ("0 inf 0.5 10 True timeout", "goal_x 'inf' is not finite"),
    ("0 inf inf 10 True timeout", "goal_x 'inf' is not finite"),
    ("0 -nan -nan 10 True timeout", "goal_x '-nan' is not finite"),
    ("0 nan nan nan True timeout", "travel_time 'nan' is not finite"),
    ("0 nan nan 10 True goal", "outcome goal of an episode without a goal"),
    ("0 nan nan 10 False timeout", "succeeded=False contradicts outcome=timeout (a wander episode succeeds"),
    ("0 nan nan 10 True collision", "succeeded=True contradicts outcome=collision"),
    ("0 nan nan 10 True", "an episode without a goal (goal nan nan) needs the outcome column"),
])
def test_unparseable_wander_lines_name_file_and_line(tmp_path, line, message):
    d = fx.write_wander_run(tmp_path / "w", "w", [fx.line_path((0, 0), (0.5, 0), 5)], ["timeout"])
    (d / rf.EPISODES_FILE).write_text(rf.EPISODES_HEADER + "\n0 nan nan 1.000 True timeout\n" + line + "\n")
    with pytest.raises(rf.RunFormatError) as err:
        run_reader.read_run(d)
    assert str(err.value).startswith(f"{d / rf.EPISODES_FILE}:3: ") and message in str(err.value)


def test_objective_and_robot_from_run_json(tmp_path):
    assert rf.run_objective({}) == "goal" and rf.run_objective({"task": {"name": "stage_1"}}) == "goal"
    assert rf.run_objective({"task": {"objective": "wander"}}) == "wander"
    with pytest.raises(rf.RunFormatError, match=r"run.json: task.objective 'explore' is not one of goal, wander"):
        rf.run_objective({"task": {"objective": "explore"}})
    assert rf.run_robot({"settings": {"robot": "waffle_pi"}, "task": {"robot": "burger"}}) == "waffle_pi"
    assert rf.run_robot({"task": {"robot": "burger"}}) == "burger" and rf.run_robot({}) is None
    d = fx.write_wander_run(tmp_path / "w", "w", [fx.line_path((0, 0), (0.5, 0), 5)], ["timeout"], robot="waffle_pi")
    run = run_reader.read_run(d)
    assert (run.objective, run.is_wander, run.robot, run.warnings) == ("wander", True, "waffle_pi", [])
    info = json.loads((d / rf.RUN_JSON).read_text())
    info["task"]["objective"] = "explore"
    (d / rf.RUN_JSON).write_text(json.dumps(info))
    with pytest.raises(rf.RunFormatError, match=r"run\.json: task\.objective 'explore'"):
        run_reader.read_run(d)
    bare = fx.write_wander_run(tmp_path / "bare", "b", [fx.line_path((0, 0), (0.5, 0), 5)], ["timeout"],
                               run_json=False)
    assert run_reader.read_run(bare).objective == "wander"  # no run.json: every goal is nan nan
    goal = run_reader.read_run(fx.write_run(tmp_path / "g", n_episodes=2))
    assert goal.objective == "goal" and not goal.is_wander


def test_episodes_that_do_not_fit_the_objective_are_warned(tmp_path):
    d = fx.write_wander_run(tmp_path / "w", "w", [fx.line_path((0, 0), (0.5, 0), 5)] * 2, ["timeout", "collision"])
    (d / rf.EPISODES_FILE).write_text(rf.EPISODES_HEADER + "\n0 nan nan 1.000 True timeout\n"
                                                           "1 0.500 0.000 1.000 True goal\n")
    run = run_reader.read_run(d)
    assert run.objective == "wander"
    assert any("a wander run, but 1 episode(s) have a goal: 1" in w for w in run.warnings)


# ---------------------------------------------------------------------------------------------------------------
# coverage on hand-made worlds

def test_coverage_radius_is_half_the_robot_width():
    assert cv.coverage_radius("burger") == pytest.approx(BURGER, abs=1e-9)
    assert cv.coverage_radius("waffle_pi") == pytest.approx(WAFFLE, abs=1e-9)
    assert cv.coverage_radius(None) == cv.coverage_radius(cv.DEFAULT_ROBOT)
    with pytest.raises(ValueError, match="unknown robot model 'tank'"):
        cv.coverage_radius("tank")
    code = "import sys, tb3_eval_gui.coverage as c; c.coverage_radius('waffle_pi'); print('pybullet' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "False", out.stderr


def test_empty_room_is_all_free():
    cmap = room_map([fx.line_path((0, 0), (0.1, 0), 1)])
    assert (cmap.grid.cell, cmap.free_cells) == (0.05, 1600) and cmap.free_area == pytest.approx(4.0)


@pytest.mark.parametrize("radius", [BURGER, WAFFLE])
def test_straight_drive_covers_a_stadium(radius):
    """A 1 m drive covers 2 r x 1 m + pi r^2, to within a half-cell band along the outline."""
    exact = 2 * radius * 1.0 + math.pi * radius ** 2
    band = (2 * 1.0 + 2 * math.pi * radius) * cv.CELL / 2
    cmap = room_map([fx.line_path((-0.5, 0.013), (0.5, 0.013), 10)], radius=radius)
    area = cmap.covered[0].sum() * cv.CELL ** 2
    assert abs(area - exact) <= band
    assert cmap.episode_coverage(0) == pytest.approx(area / 4.0) == pytest.approx(cmap.run_coverage())
    fine = room_map([fx.line_path((-0.5, 0.013), (0.5, 0.013), 10)], radius=radius, cell=0.005)
    assert fine.covered[0].sum() * 0.005 ** 2 == pytest.approx(exact, rel=0.02)  # converges with the cell


def test_a_fast_step_does_not_skip_cells():
    slow = room_map([fx.line_path((-0.7, -0.3), (0.6, 0.4), 40)])
    fast = room_map([fx.line_path((-0.7, -0.3), (0.6, 0.4), 1)])  # one 1.5 m step
    assert np.array_equal(slow.covered[0], fast.covered[0]) and fast.covered[0].sum() > 100


def test_swept_cells_are_those_within_the_radius_of_the_polyline():
    rng = np.random.default_rng(3)
    pts = np.cumsum(rng.normal(0, 0.15, (60, 2)), axis=0) * 0.4
    grid = cv.Grid(-1.1, -1.1, 0.05, 44, 44)
    x, y = grid.centres()
    want = np.zeros(grid.shape, dtype=bool)
    for a, b in zip(pts[:-1], pts[1:]):  # brute force: the distance of every centre to every segment
        d = b - a
        t = np.clip(((x - a[0]) * d[0] + (y - a[1]) * d[1]) / max(d @ d, 1e-300), 0, 1)
        want |= np.hypot(x - a[0] - t * d[0], y - a[1] - t * d[1]) <= BURGER
    assert np.array_equal(cv.swept_mask(grid, pts, BURGER), want)
    one = cv.swept_mask(grid, [(0.0, 0.0)], BURGER)  # a robot that never moved covers its disc
    assert one.sum() == int((np.hypot(x, y) <= BURGER).sum()) == 12


def test_obstacle_cells_and_unreachable_pockets_are_not_free():
    world = fx.room_geometry(cylinders=[(0.5, 0.5, 0.2)])
    world["boxes"].append({"center": [-0.5, -0.5], "size": [0.4, 0.2], "yaw": 0.0})  # 8 x 4 cell centres
    pocket = fx.room_geometry(half=0.2, thickness=0.05)["boxes"]  # a closed 0.4 m box around (0.5, -0.5)
    for b in pocket:
        b["center"] = [b["center"][0] + 0.5, b["center"][1] - 0.5]
    world["boxes"] += pocket
    path = fx.line_path((-0.9, 0.5), (0.9, 0.5), 20)  # straight through the cylinder
    cmap = room_map([path], world=world)
    x, y = cmap.grid.centres()
    in_cylinder = int((np.hypot(x - 0.5, y - 0.5) <= 0.2).sum())
    ring = (np.abs(x - 0.5) <= 0.23) & (np.abs(y + 0.5) <= 0.23)  # the pocket's walls and inside
    assert in_cylinder == 52 and int(ring.sum()) == 100
    assert cmap.free_cells == 1600 - in_cylinder - 32 - 100
    assert not (cmap.free & (np.hypot(x - 0.5, y - 0.5) <= 0.2)).any() and not (cmap.free & ring).any()
    swept = cv.swept_mask(cmap.grid, path, BURGER)
    assert (swept & ~cmap.free).sum() > 0 and not (cmap.covered[0] & ~cmap.free).any()  # counted only where free


def test_spawn_on_an_obstacle_starts_from_the_nearest_free_cell():
    world = fx.room_geometry(cylinders=[(0.0, 0.0, 0.12)])
    cmap = room_map([fx.line_path((0.0, 0.0), (0.6, 0.0), 6)], world=world)
    assert cmap.free_cells == 1600 - 16


def test_union_and_per_episode_coverage():
    a = fx.line_path((-0.5, 0.0), (0.5, 0.0), 10)
    b = fx.line_path((0.0, -0.5), (0.0, 0.5), 10)  # crosses a in the middle
    cmap = room_map([a, b])
    ca, cb, union = cmap.covered[0], cmap.covered[1], cmap.union()
    assert np.array_equal(union, ca | cb) and 0 < (ca & cb).sum() < min(ca.sum(), cb.sum())
    assert cmap.run_coverage() == pytest.approx(union.sum() / 1600)
    assert cmap.run_coverage() < cmap.episode_coverage(0) + cmap.episode_coverage(1)
    assert cmap.run_coverage() > max(cmap.episode_coverage(0), cmap.episode_coverage(1))
    assert math.isnan(cmap.episode_coverage(7))
    again = room_map([a, a])
    assert again.run_coverage() == pytest.approx(again.episode_coverage(0))


def test_a_world_without_walls_has_no_map():
    cmap, problems = cv.coverage_map({"boxes": [], "cylinders": []}, {0: np.zeros((2, 2))}, BURGER)
    assert cmap is None and "no boxes (walls)" in problems[0]


# ---------------------------------------------------------------------------------------------------------------
# wander metrics of a run

def two_episode_run(tmp_path, robot="burger"):
    """Episode 0: 1.0 m, timeout after 30 s; episode 1: 0.5 m, collision after 12 s."""
    return fx.write_wander_run(tmp_path / "two", "two", [fx.line_path((-0.5, 0.0), (0.5, 0.0), 10),
                                                         fx.line_path((0.0, 0.0), (0.0, 0.5), 5)],
                               ["timeout", "collision"], durations=[30.0, 12.0], robot=robot)


def test_distance_collisions_per_km_and_time_to_first_collision(tmp_path):
    m = measure(run_reader.read_run(two_episode_run(tmp_path)))
    w = m.wander
    assert m.warnings == [] and (w.robot, w.radius) == ("burger", pytest.approx(BURGER))
    assert w.distance == pytest.approx(1.5) and w.collisions == 1 and w.timeouts == 1
    assert w.collisions_per_km == pytest.approx(1 / 0.0015)
    assert w.time_to_first_collision == pytest.approx(42.0) and w.first_collision_episode == 1
    assert w.mean_steps == pytest.approx((11 + 6) / 2) and w.mean_duration == pytest.approx(21.0)
    assert w.collision_free_rate == 0.5
    assert [(e.episode, e.outcome, e.steps, e.duration) for e in w.episodes] == [(0, "timeout", 11, 30.0),
                                                                              (1, "collision", 6, 12.0)]
    assert w.episode_coverage == pytest.approx((w.episodes[0].coverage + w.episodes[1].coverage) / 2)
    assert w.coverage == pytest.approx(w.map.run_coverage())
    assert measure(run_reader.read_run(two_episode_run(tmp_path, "waffle_pi"))).wander.coverage > w.coverage


def test_a_run_without_collisions_has_no_time_to_first_collision(tmp_path):
    d = fx.write_wander_run(tmp_path / "calm", "calm", [fx.line_path((0, 0), (0.4, 0), 4)] * 2,
                            ["timeout", "timeout"])
    w = measure(run_reader.read_run(d)).wander
    assert math.isnan(w.time_to_first_collision) and w.first_collision_episode is None
    assert w.collisions_per_km == 0.0
    _, rows = tables.wander_run_table([measure(run_reader.read_run(d), "calm")])
    assert ["Time to first collision [s]", "none"] in rows and ["first collision in episode", "none"] in rows


def test_unreadable_step_files_and_unknown_robots_are_warned(tmp_path):
    d = two_episode_run(tmp_path, robot="tank")
    (d / "1.txt").write_text("# robot_x robot_y t\n0 0 0\n0 zz 1\n")
    m = measure(run_reader.read_run(d))
    w = m.wander
    assert any("unknown robot model 'tank'" in x for x in m.warnings) and w.radius == pytest.approx(BURGER)
    assert any("1.txt:3" in x for x in m.warnings)  # named once, by the goal metrics' reader
    assert w.distance == pytest.approx(1.0) and math.isnan(w.episodes[1].coverage) and w.collisions == 1
    assert w.collisions_per_km == 0.0  # over the episodes with a path: the collision had none


# ---------------------------------------------------------------------------------------------------------------
# groups, the API for scripts, tables and the report

def test_wander_rows_for_scripts(tmp_path):
    wide, narrow = fx.wander_seed_groups(tmp_path)
    rows = wanderstats.wander_rows({"wide": wide, "narrow": narrow})
    assert [r["group"] for r in rows] == ["wide", "narrow"] and all(list(r) == wanderstats.row_fields() for r in rows)
    w, n = rows
    assert (w["runs"], w["episodes"], w["collisions"], w["runs_without_collision"]) == (3, 9, 1, 2)
    per_run = [measure(run_reader.read_run(p)).wander.coverage for p in wide]
    assert w["coverage_mean"] == pytest.approx(np.mean(per_run)) and w["coverage_n"] == 3
    assert w["coverage_ci_low"] < w["coverage_mean"] < w["coverage_ci_high"]
    assert w["coverage_mean"] > n["coverage_mean"] and w["collisions_per_km_mean"] < n["collisions_per_km_mean"]
    assert w["time_to_first_collision_n"] == 1 and math.isnan(w["time_to_first_collision_ci_low"])
    assert n["time_to_first_collision_mean"] == pytest.approx(2.0)  # 10 steps of 0.2 s, then the crash
    pairs = [("wide", p) for p in wide] + [("narrow", str(p)) for p in narrow]
    assert wanderstats.wander_rows(pairs)[0]["coverage_mean"] == pytest.approx(w["coverage_mean"])
    with pytest.raises(ValueError, match="no such run folder"):
        wanderstats.wander_rows({"x": [tmp_path / "nope"]})


def test_wander_groups_compared_across_seed_pairs(tmp_path):
    from tb3_eval_gui import groups
    wide, narrow = fx.wander_seed_groups(tmp_path)
    gs, _ = groups.load_groups(groups.parse_specs([tmp_path / "wide", tmp_path / "narrow"]))
    assert all(wanderstats.is_wander_group(g) for g in gs)
    c = wanderstats.compare_wander_groups(*gs)
    assert c.pairing == "by the training seed in run.json" and len(c.run_pairs) == 3
    cov = next(e for e in c.effects if e.name == "coverage")
    a = [measure(run_reader.read_run(p)).wander.coverage for p in wide]
    b = [measure(run_reader.read_run(p)).wander.coverage for p in narrow]
    assert cov.per_pair == pytest.approx(list(np.subtract(a, b))) and cov.mean == pytest.approx(np.mean(cov.per_pair))
    assert cov.ci_low < cov.mean < cov.ci_high and cov.higher("wide", "narrow") == "wide"
    ttfc = next(e for e in c.effects if e.name == "time_to_first_collision")
    assert ttfc.pairs == 1 and math.isnan(ttfc.p) and ttfc.higher("wide", "narrow") is None
    header, rows = tables.wander_comparison_table([c], compact=True)
    assert header[-1] == "higher" and rows[0][0] == "wide vs narrow (wander)"
    assert any(r[0] == "Coverage, all episodes [%]" and r[-1] == "wide higher" and "pp" in r[1] for r in rows)


def test_report_on_wander_runs(tmp_path):
    wide, narrow = fx.wander_seed_groups(tmp_path)
    out = tmp_path / "rep"
    files = report.write_report(out, [tmp_path / "wide", tmp_path / "narrow"], log=open(os.devnull, "w"))
    assert [f.name for f in files] == ["wander.csv", "summary.md", "wander_runs.csv", "wander_episodes.csv",
                                       "paths.png", "coverage.png", "wander_paired.csv"]
    rows = list(csv.DictReader(open(out / "wander.csv")))
    assert [r["group"] for r in rows] == ["wide", "narrow"] and float(rows[0]["coverage_mean"]) > 0.2
    assert len(list(csv.reader(open(out / "wander_episodes.csv")))) == 1 + 18
    md = (out / "summary.md").read_text()
    assert md.startswith("# Model evaluation: wide vs narrow\n\n**wide vs narrow** (wander)")
    for text in ("- Coverage, all episodes [%]: wide 23.1%", "wide higher", "## Wander metric definitions",
                 "## Wander runs: comparison between groups", "wander, burger"):
        assert text in md
    assert "success rate" not in md.lower() and "## Practical thresholds" not in md


def test_report_and_tables_with_goal_and_wander_runs_together(tmp_path):
    goal = fx.write_run(tmp_path / "goal", "d3qn", n_episodes=3)
    wander = two_episode_run(tmp_path)
    files = report.write_report(tmp_path / "rep", [goal, wander], episodes=[0, 1], log=open(os.devnull, "w"))
    names = [f.name for f in files]
    assert names[:3] == ["summary.csv", "summary.md", "episodes.csv"] and "coverage.png" in names
    assert "distributions.png" in names and "paired.csv" not in names  # a goal run is not compared with a wander run
    assert {r["group"] for r in csv.DictReader(open(tmp_path / "rep" / "summary.csv"))} == {"d3qn"}
    md = (tmp_path / "rep" / "summary.md").read_text()
    assert "**d3qn** alone" in md and "**two** alone (1 wander run(s))" in md
    models = [measure(run_reader.read_run(goal)), measure(run_reader.read_run(wander))]
    _, rows = tables.episode_table(models, 0)
    by = {r[0]: r[1:] for r in rows}
    assert by["goal (x, y) [m]"][1] == tables.NA and by["Final distance to goal [m]"][1] == tables.NA
    assert by["Coverage [%]"][0] == tables.NA and by["Coverage [%]"][1].endswith("%")
    header, rows = tables.stack((["quantity", "a"], [["x", "1"]]), (["quantity", "b"], [["y", "2"]]))
    assert header == ["quantity", "a", "b"] and rows == [["x", "1", tables.NA], ["y", tables.NA, "2"]]


# ---------------------------------------------------------------------------------------------------------------
# the window and the screenshot command

def covered_pixels(item) -> int:
    return int((item.image[..., 3] > 0).sum())


def test_window_draws_the_coverage_map_of_a_wander_run(qtbot, keep_window, tmp_path):
    from tb3_eval_gui.app import MainWindow
    d = two_episode_run(tmp_path)
    w = MainWindow([str(d)])
    keep_window(w)
    w.show()
    qtbot.waitExposed(w)
    cmap = w.models[0].wander.map
    assert w.cov_row.isVisible() and w.cov_box.isChecked() and w.cov_run.currentText() == "two"
    item = w.view.coverage_item
    assert item is not None and item.image.shape[:2] == cmap.grid.shape
    assert covered_pixels(item) == int((cmap.union() & cmap.free).sum()) > 0
    rect = item.mapRectToParent(item.boundingRect())
    assert (rect.left(), rect.top(), rect.width(), rect.height()) == pytest.approx(cmap.grid.extent)
    names = [label.text for _, label in w.view.legend.items]
    assert any(n.startswith("coverage, all episodes") for n in names) and "goal" not in names
    w.set_coverage("episode")
    w.ep_spin.setValue(1)
    assert covered_pixels(w.view.coverage_item) == int(cmap.covered[1].sum())
    assert "of 4.00 m^2 free" in w.cov_label.text()
    w.cov_box.setChecked(False)
    assert w.view.coverage_item is None
    stats = [[w.stats_table.item(i, j).text() for j in range(w.stats_table.columnCount())]
             for i in range(w.stats_table.rowCount())]
    assert any(r[0].startswith("Coverage, all episodes") and "%" in r[1] for r in stats)
    with pytest.raises(ValueError, match="not an open wander run"):
        w.set_coverage(run="nobody")


def test_window_with_goal_runs_shows_no_coverage(qtbot, keep_window, tmp_path):
    from tb3_eval_gui.app import MainWindow
    w = MainWindow([str(p) for p in fx.two_runs(tmp_path, 3)])
    keep_window(w)
    w.show()
    qtbot.waitExposed(w)
    assert not w.cov_row.isVisible() and w.view.coverage_item is None and w.wander_models == []
    assert w.cmp_note.text() == tables.COMPARISON_NOTE


# the palette's first colour at drawing.COVERAGE_ALPHA over the white background
COVER_RGB = np.array([255 + (v - 255) * 110 / 255 for v in (0x1F, 0x77, 0xB4)])


def coverage_pixels_in(shot) -> int:
    from PyQt5 import QtGui
    from tb3_eval_gui.render import ensure_app
    ensure_app()
    img = QtGui.QImage(str(shot)).convertToFormat(QtGui.QImage.Format_RGB888)
    ptr = img.constBits()
    ptr.setsize(img.bytesPerLine() * img.height())
    px = np.frombuffer(ptr, np.uint8).reshape(img.height(), img.bytesPerLine())[:, :3 * img.width()]
    px = px.reshape(img.height(), img.width(), 3).astype(float)
    return int(np.all(np.abs(px - COVER_RGB) <= 12, axis=2).sum())


def shoot(tmp_path, env, *extra):
    d = two_episode_run(tmp_path) if not (tmp_path / "two").exists() else tmp_path / "two"
    shot = tmp_path / f"shot{len(list(tmp_path.glob('shot*.png')))}.png"
    env = dict(env, PATH=f"{Path(sys.executable).parent}:{env.get('PATH', '/usr/bin:/bin')}", PYTHONPATH="")
    r = subprocess.run([str(NODE), "--screenshot", str(shot), "--size", "1000x700", *extra, str(d)], env=env,
                       capture_output=True, text=True, timeout=120)
    return r, shot


def test_coverage_screenshot_offscreen(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["QT_QPA_PLATFORM"] = "offscreen"
    r, union = shoot(tmp_path, env, "--coverage", "union", "--tab", "statistics")
    assert r.returncode == 0 and r.stdout.strip() == str(union), r.stderr
    r, off = shoot(tmp_path, env, "--coverage", "off")
    assert r.returncode == 0, r.stderr
    assert coverage_pixels_in(union) > 2000 > 20 * max(1, coverage_pixels_in(off))
    r, _ = shoot(tmp_path, env, "--coverage-run", "nobody")
    assert r.returncode == 2 and "not an open wander run" in r.stderr
    goal = fx.write_run(tmp_path / "goal", n_episodes=2)
    r = subprocess.run([str(NODE), "--screenshot", str(tmp_path / "g.png"), "--coverage", "union", str(goal)],
                       env=dict(env, PATH=f"{Path(sys.executable).parent}:{env.get('PATH', '')}"),
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "no wander run is open" in r.stderr
    r = subprocess.run([str(NODE), "--coverage", "union", str(goal)], capture_output=True, text=True, timeout=120,
                       env=dict(env, PATH=f"{Path(sys.executable).parent}:{env.get('PATH', '')}"))
    assert r.returncode == 2 and "go with --screenshot" in r.stderr


from test_eval_xvfb import display, needs_xvfb  # noqa: E402,F401 - the Xvfb display fixture


@needs_xvfb
def test_coverage_screenshot_on_xvfb(tmp_path, display):  # noqa: F811
    env = {k: v for k, v in os.environ.items() if not k.startswith("QT_")}
    env["DISPLAY"] = display
    r, shot = shoot(tmp_path, env, "--coverage", "union")
    assert r.returncode == 0, r.stderr
    assert coverage_pixels_in(shot) > 2000
