"""tb3_eval_gui.run_reader: reading run folders, and clear errors on bad ones."""
import json
from pathlib import Path

import numpy as np

import pytest

import evalfixtures as fx
from tb3_eval_gui import analysis
from tb3_eval_gui.run_reader import RunFormatError, read_run, read_steps, read_episodes, is_run_folder


def test_reads_a_run(tmp_path):
    run = read_run(fx.write_run(tmp_path / "r", "d3qn", 4))
    assert run.label == "d3qn" and run.stage == 2
    assert [e.number for e in run.episodes] == [0, 1, 2, 3]
    assert run.obstacle_labels == fx.LABELS
    assert run.world["tracked"][0]["radius"] == 0.15
    s = run.steps(0)
    assert s.robot.shape[1] == 2 and s.obstacles.shape == (len(s), 4, 2)
    assert s.labels == fx.LABELS
    assert np.allclose(s.obstacles[0], fx.CYLINDERS)
    assert s.t[0] == 0.0 and np.all(np.diff(s.t) > 0)
    assert s.robot[0].tolist() == [0.0, 0.0]
    assert run.warnings == [] and is_run_folder(run.path)


def test_no_trailing_newline_reads_the_same(tmp_path):
    a = read_run(fx.write_run(tmp_path / "a", n_episodes=3, seed=4))
    b = read_run(fx.write_run(tmp_path / "b", n_episodes=3, seed=4, newline_at_end=False))
    assert a.episodes == b.episodes
    for n in range(3):
        assert np.array_equal(a.steps(n).robot, b.steps(n).robot)
    assert not (b.path / "episodes.txt").read_text().endswith("\n")


def test_comments_and_blank_lines_anywhere(tmp_path):
    p = tmp_path / "episodes.txt"
    p.write_text("# episode goal_x goal_y travel_time succeeded outcome\n\n# a comment\n"
                 "0 0.5 -1.2 12.4 True goal\n   \n1 0.1 0.2 3.0 False collision\n# end")
    eps = read_episodes(p)
    assert [(e.number, e.succeeded, e.outcome) for e in eps] == [(0, True, "goal"), (1, False, "collision")]
    s = tmp_path / "0.txt"
    s.write_text("# written by hand\n# robot_x robot_y t\n0 0 0\n# mid comment\n1 0 0.2")
    st = read_steps(s)
    assert st.robot.tolist() == [[0, 0], [1, 0]] and st.t.tolist() == [0, 0.2] and st.labels == ()


def test_seed000_five_column_episodes(tmp_path):
    p = tmp_path / "episodes.txt"
    p.write_text("0 0.5 -1.2 12.4 True\n1 0.1 0.2 3.0 False\n")
    assert [e.outcome for e in read_episodes(p)] == ["goal", "collision"]


def test_bad_step_line_names_path_and_line(tmp_path):
    run_dir = fx.write_run(tmp_path / "r", n_episodes=2)
    f = run_dir / "1.txt"
    lines = f.read_text().splitlines()
    lines[3] = lines[3].replace(lines[3].split()[1], "abc", 1)
    f.write_text("\n".join(lines))
    run = read_run(run_dir)
    with pytest.raises(RunFormatError) as err:
        run.steps(1)
    assert f"{f}:4:" in str(err.value) and "'abc' is not a number" in str(err.value)
    assert err.value.line == 4 and err.value.path == str(f)
    model = analysis.measure(run)  # the other episodes still count; this one is warned about
    assert any("1.txt:4" in w for w in model.warnings)
    assert np.isnan(model.metrics[1].path_length) and np.isfinite(model.metrics[0].path_length)


def test_short_step_line(tmp_path):
    f = tmp_path / "0.txt"
    f.write_text("# robot_x robot_y t\n0 0 0\n1 0\n")
    with pytest.raises(RunFormatError, match=r"0\.txt:3: expected 3 numbers, got 2"):
        read_steps(f)


def test_header_and_data_disagree(tmp_path):
    f = tmp_path / "0.txt"
    f.write_text("# robot_x robot_y obstacle_1_x obstacle_1_y t\n0 0 0\n")
    with pytest.raises(RunFormatError, match=r"0\.txt:1: header names 5 columns"):
        read_steps(f)


def test_nonfinite_value(tmp_path):
    f = tmp_path / "0.txt"
    f.write_text("0 0 0\n1 nan 0.2\n")
    with pytest.raises(RunFormatError, match=r"0\.txt:2: 'nan' is not finite"):
        read_steps(f)


@pytest.mark.parametrize("line,why", [
    ("0 0.5 -1.2 12.4 maybe goal", "succeeded 'maybe' is not True or False"),
    ("x 0.5 -1.2 12.4 True goal", "episode number 'x' is not an integer"),
    ("0 0.5 -1.2 12.4 True crash", "outcome 'crash' is not one of"),
    ("0 0.5 -1.2 12.4 False goal", "contradicts"),
    ("0 0.5 -1.2", "expected 6 fields"),
    ("0 0.5 y 12.4 True goal", "goal_y 'y' is not a number"),
])
def test_bad_episode_line(tmp_path, line, why):
    p = tmp_path / "episodes.txt"
    p.write_text(f"# episode goal_x goal_y travel_time succeeded outcome\n1 0 0 1 True goal\n{line}")
    with pytest.raises(RunFormatError) as err:
        read_episodes(p)
    assert str(err.value).startswith(f"{p}:3: ") and why in str(err.value)


def test_repeated_episode(tmp_path):
    p = tmp_path / "episodes.txt"
    p.write_text("0 0 0 1 True goal\n0 1 1 1 True goal\n")
    with pytest.raises(RunFormatError, match=r"episodes\.txt:2: episode 0 repeated \(first on line 1\)"):
        read_episodes(p)


def test_missing_step_file(tmp_path):
    run_dir = fx.write_run(tmp_path / "r", n_episodes=3)
    (run_dir / "2.txt").unlink()
    run = read_run(run_dir)
    with pytest.raises(RunFormatError, match=r"2\.txt: missing step file"):
        run.steps(2)


def test_not_a_run(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(RunFormatError, match="not a run folder: no episodes.txt"):
        read_run(tmp_path / "empty")
    with pytest.raises(RunFormatError, match="no such run folder"):
        read_run(tmp_path / "nowhere")
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(RunFormatError, match="not a directory"):
        read_run(tmp_path / "file.txt")
    (tmp_path / "started").mkdir()
    (tmp_path / "started" / "run.json").write_text("{}")
    with pytest.raises(RunFormatError, match="missing episodes.txt"):
        read_run(tmp_path / "started")
    assert not is_run_folder(tmp_path / "empty")


def test_bad_run_json(tmp_path):
    run_dir = fx.write_run(tmp_path / "r", n_episodes=1)
    (run_dir / "run.json").write_text('{\n  "label": "x",\n  oops\n}')
    with pytest.raises(RunFormatError, match=r"run\.json:3: not valid JSON"):
        read_run(run_dir)
    (run_dir / "run.json").write_text('[1, 2]')
    with pytest.raises(RunFormatError, match="must hold a JSON object"):
        read_run(run_dir)


def test_without_run_json(tmp_path):
    run_dir = fx.write_run(tmp_path / "old_run", n_episodes=2, run_json=False)
    for f in run_dir.glob("[0-9]*.txt"):  # seed 000 style: no headers either
        f.write_text("\n".join(f.read_text().splitlines()[1:]))
    run = read_run(run_dir)
    assert run.label == "old_run" and run.world is None
    assert any("no run.json" in w for w in run.warnings)
    s = run.steps(0)
    assert s.obstacles.shape[1] == 4 and s.t is not None  # 11 columns: odd, so the last is t


def test_headerless_step_file_uses_run_json_labels(tmp_path):
    run_dir = fx.write_run(tmp_path / "r", n_episodes=1)
    info = json.loads((run_dir / "run.json").read_text())
    info["obstacles"] = ["a", "b", "c", "d"]
    (run_dir / "run.json").write_text(json.dumps(info))
    f = run_dir / "0.txt"
    f.write_text("\n".join(f.read_text().splitlines()[1:]))
    assert read_run(run_dir).steps(0).labels == ("a", "b", "c", "d")


def test_empty_run(tmp_path):
    d = tmp_path / "empty_run"
    d.mkdir()
    (d / "episodes.txt").write_text("# episode goal_x goal_y travel_time succeeded outcome\n")
    run = read_run(d)
    assert run.episodes == [] and any("empty run" in w for w in run.warnings)
    agg = analysis.aggregate(analysis.measure(run))
    assert agg.episodes == 0 and np.isnan(agg.success.rate)


def test_empty_step_file(tmp_path):
    f = tmp_path / "0.txt"
    f.write_text("# robot_x robot_y obstacle_1_x obstacle_1_y t\n")
    s = read_steps(f)
    assert len(s) == 0 and s.obstacles.shape == (0, 1, 2)


def snapshot(folder):
    return {f.name: f.read_bytes() for f in sorted(Path(folder).iterdir())}


def test_empty_and_header_only_step_files_are_left_out_with_a_warning(tmp_path):
    run_dir = fx.write_run(tmp_path / "r", n_episodes=6)
    (run_dir / "1.txt").write_text("")
    (run_dir / "3.txt").write_text("# robot_x robot_y obstacle_1_x obstacle_1_y obstacle_2_x obstacle_2_y "
                                   "obstacle_3_x obstacle_3_y obstacle_4_x obstacle_4_y t\n")
    before = snapshot(run_dir)
    model = analysis.measure(read_run(run_dir))
    warn = [w for w in model.warnings if "no steps" in w]
    assert len(warn) == 1 and "2 step file(s) with no steps (empty or header only): 1.txt, 3.txt" in warn[0]
    assert "left out of the path statistics (n = 4 of 6 episodes)" in warn[0]
    by = model.by_episode()
    assert np.isnan(by[1].path_length) and np.isnan(by[3].path_length)  # not 0 m
    assert by[1].travel_time == read_run(run_dir).episode(1).travel_time  # episodes.txt still counts
    agg = analysis.aggregate(model, "all")
    assert agg.metrics["path_length"].n == 4 and agg.episodes == 6
    assert agg.metrics["path_length"].mean == pytest.approx(np.mean([by[i].path_length for i in (0, 2, 4, 5)]))
    out = tmp_path / "rep"
    from tb3_eval_gui import report
    report.write_report(out, [run_dir], episodes=[0, 1], subset="all")
    md = (out / "summary.md").read_text()
    assert "2 step file(s) with no steps" in md and "(n=4)" in md
    assert snapshot(run_dir) == before  # the reader changes nothing


def test_torn_last_line_of_episodes_is_a_warning(tmp_path):
    run_dir = fx.write_run(tmp_path / "r", n_episodes=4)
    with open(run_dir / "episodes.txt", "a") as f:
        f.write("4 0.512 -1.2")  # the writer was killed mid-line
    before = snapshot(run_dir)
    run = read_run(run_dir)
    assert [e.number for e in run.episodes] == [0, 1, 2, 3]
    warn = [w for w in run.warnings if "torn last line" in w]
    assert len(warn) == 1 and warn[0].startswith(f"{run_dir / 'episodes.txt'}:6: torn last line left out")
    assert "expected 6 fields" in warn[0] and "drops that line when it resumes" in warn[0]
    assert snapshot(run_dir) == before
    from tb3_eval_gui import report
    report.write_report(tmp_path / "rep", [run_dir], episodes=[0])
    assert "torn last line left out" in (tmp_path / "rep" / "summary.md").read_text()
    assert snapshot(run_dir) == before


@pytest.mark.parametrize("text,line", [
    ("0 0 0 1 True goal\n1 0 0 1 Tru\n2 0 0 1 True goal\n", 3),  # torn inside: an error
    ("0 0 0 1 True goal\n1 0 0 1 Tru\n", 3),  # malformed last line WITH its newline: not torn, an error
    ("0 0 0 1 True goal\n1 0 0 1 Tru\n# comment", 3),  # last line is a comment: the data line is not torn
])
def test_malformed_episode_line_elsewhere_is_an_error(tmp_path, text, line):
    run_dir = fx.write_run(tmp_path / "r", n_episodes=3)
    (run_dir / "episodes.txt").write_text("# episode goal_x goal_y travel_time succeeded outcome\n" + text)
    before = snapshot(run_dir)
    with pytest.raises(RunFormatError) as err:
        read_run(run_dir)
    assert str(err.value).startswith(f"{run_dir / 'episodes.txt'}:{line}: succeeded 'Tru' is not True or False")
    assert snapshot(run_dir) == before


def test_complete_last_line_without_newline_is_kept(tmp_path):
    run_dir = fx.write_run(tmp_path / "r", n_episodes=3, newline_at_end=False)
    run = read_run(run_dir)
    assert len(run.episodes) == 3 and not any("torn" in w for w in run.warnings)


def test_package_imports_neither_rospy_nor_torch():
    import subprocess
    import sys
    code = ("import sys; import tb3_eval_gui.run_reader, tb3_eval_gui.metrics, tb3_eval_gui.stats, "
            "tb3_eval_gui.analysis, tb3_eval_gui.groups, tb3_eval_gui.seedstats, tb3_eval_gui.tables, "
            "tb3_eval_gui.report, tb3_eval_gui.bag_import, "
            "tb3_eval_gui.cli, tb3_eval_gui.drawing, tb3_eval_gui.render, tb3_eval_gui.app; "
            "print([m for m in ('rospy', 'torch') if m in sys.modules])")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env={"PYTHONPATH": ":".join(sys.path), "QT_QPA_PLATFORM": "offscreen", "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"


def test_world_geometry_cleaning():
    from tb3_eval_gui.geometry import clean_world, tracked_models, world_bounds
    world = {"boxes": [{"center": [0, 1.925], "size": [4, 0.15], "yaw": 0}, {"center": [0, 0]}],
             "cylinders": [{"center": [0.6, 0.6], "radius": 0.15, "model": "obstacle"},
                           {"center": [1, 1], "radius": 0.1, "model": "pillar"}],
             "tracked": [{"label": "obstacle_1", "radius": 0.15}]}
    clean, problems = clean_world(world)
    assert len(clean["boxes"]) == 1 and "world.boxes[1] left out" in problems[0]
    assert [c["model"] for c in clean["cylinders"]] == ["pillar"]  # the tracked body is drawn per step
    assert tracked_models({"tracked": [{"label": "a", "model": "m"}]}) == {"m"}
    assert world_bounds(None) == (-2.2, 2.2, -2.2, 2.2)


@pytest.mark.parametrize("stage", [1, 2, 3, 4])
def test_simulator_world_geometry_is_drawable(stage):
    """run.json's `world` comes from tb3_sim_bullet's World.geometry(): every stage must draw without problems."""
    world_mod = pytest.importorskip("tb3_sim_bullet.world")
    from tb3_eval_gui.geometry import clean_world, tracked_models
    w = world_mod.load_world(f"stage_{stage}")
    clean, problems = clean_world(w.geometry())
    assert problems == [] and len(clean["boxes"]) >= 4
    assert {m for _, m, _ in w.tracked_obstacles()} <= tracked_models(w.geometry())


def test_label_to_model_rule_is_shared_by_drawing_and_bag_import():
    import math
    from tb3_eval_gui.bag_import import BagImportError, _Locator
    from tb3_eval_gui.geometry import label_models, tracked_models, tracked_specs
    world = {"tracked": [{"label": "a", "model": "m", "offset": [0.1, 0.0]}, {"label": "obstacle_2"}]}
    assert tracked_specs(world) == {"a": ("m", (0.1, 0.0))} and tracked_models(world) == {"m"}
    assert tracked_models({"tracked": [{"label": "obstacle_3"}]}) == {"obstacle_3", "obstacle"}
    assert label_models("obstacle_3") == [("obstacle_3", (0.0, 0.0)), ("obstacle", (0.6, -0.6))]
    loc = _Locator(["a", "obstacle_2", "pillar"], world)
    got = loc.positions(["m", "obstacle", "pillar"], [(1.0, 0.0, math.pi / 2), (0.0, 0.0, 0.0), (2.0, 2.0, 0.0)])
    assert np.allclose(got, [(1.0, 0.1), (-0.6, 0.6), (2.0, 2.0)])
    with pytest.raises(BagImportError, match="obstacle 'x': no such model"):
        _Locator(["x"], world).positions(["m"], [(0.0, 0.0, 0.0)])


@pytest.mark.parametrize("stage", [2, 3, 4])
def test_body_offsets_are_those_of_the_simulator_worlds(stage):
    """geometry.BODY_OFFSETS (for run.json / bags without `tracked[].model`) must match the world files."""
    world_mod = pytest.importorskip("tb3_sim_bullet.world")
    from tb3_eval_gui.geometry import label_models
    tracked = world_mod.load_world(f"stage_{stage}").tracked_obstacles()
    assert len(tracked) in (2, 4)
    for label, model, offset in tracked:
        assert (model, tuple(offset)) in [(m, tuple(o)) for m, o in label_models(label)], label


@pytest.mark.parametrize("obstacle,radius,beside", [((0.35, 0.0), 0.12, True), ((0.45, 0.0), 0.12, False),
                                                    ((0.0, 0.40), 0.15, True), ((1.0, 1.0), 0.12, False)])
def test_a_collision_beside_a_tracked_obstacle_is_told_from_one_elsewhere(obstacle, radius, beside):
    """ends_beside_tracked: the robot's last position within 0.3 m of a tracked obstacle's surface (its run.json
    radius); an episode without tracked obstacles is never beside one."""
    import numpy as np
    from tb3_eval_gui.geometry import ends_beside_tracked
    from turtlebot3_dqn.runs.format import Steps
    steps = Steps(robot=np.array([[1.0, 0.0], [0.0, 0.0]]), obstacles=np.array([[[5.0, 5.0]], [obstacle]]), t=None,
                  labels=("obstacle_1",))
    world = {"tracked": [{"label": "obstacle_1", "radius": radius}]}
    assert ends_beside_tracked(steps, world) is beside
    empty = Steps(robot=np.zeros((2, 2)), obstacles=np.zeros((2, 0, 2)), t=None, labels=())
    assert ends_beside_tracked(empty, world) is False
