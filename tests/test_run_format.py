"""turtlebot3_dqn.runs.format: the one definition of the run-folder format, shared by the writer (run_folder), the
reader (tb3_eval_gui.run_reader), the bag importer and the test fixtures."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tb3_eval_gui import run_reader
from tb3_eval_gui.bag_import import import_bag
from turtlebot3_dqn.runs import folder as run_folder
from turtlebot3_dqn.runs import format as rf

WORKSPACE = Path(__file__).resolve().parents[1]
LABELS = ["obstacle_1", "obstacle_2"]
META = {"stage": 2, "model": {"sha256": "a" * 64}, "goals": {"sha256": "b" * 64}, "settings": {"max_steps": 5},
        "obstacles": LABELS, "started": "2024-01-01T00:00:00+00:00", "command": "test_run_format"}


def test_episode_line_bytes_and_round_trip():
    line = rf.episode_line(0, 0.5, -1.2, 12.4, True, "goal")
    assert line == "0 0.500 -1.200 12.400 True goal"
    assert rf.parse_episode_line(line, "episodes.txt", 2) == rf.Episode(0, 0.5, -1.2, 12.4, True, "goal")
    assert rf.episode_line(7, 1 / 3, 0.0, 3.14159, False, "timeout") == "7 0.333 0.000 3.142 False timeout"
    assert rf.EPISODES_HEADER == "# episode goal_x goal_y travel_time succeeded outcome"
    five = rf.parse_episode_line("3 0.1 0.2 4.0 False", "episodes.txt", 5)  # seed 000's form
    assert (five.number, five.succeeded, five.outcome) == (3, False, rf.default_outcome(False)) == (3, False, "collision")


def test_step_header_and_line_bytes_and_round_trip():
    assert rf.step_header(LABELS) == "# robot_x robot_y obstacle_1_x obstacle_1_y obstacle_2_x obstacle_2_y t"
    assert rf.step_header([]) == "# robot_x robot_y t"
    rows = [((0.0, -0.0), [(0.6, -0.6), (0.123456, 2.0)], 1 / 7), ((1.5, 0.25), [(0.6, -0.6), (0.0, 2.0)], 0.343)]
    lines = [rf.step_line(r, o, t) for r, o, t in rows]
    assert lines[0] == "0.0000 -0.0000 0.6000 -0.6000 0.1235 2.0000 0.143"
    assert rf.step_line((1, 2), [], 0.5, digits=6, t_digits=6) == "1.000000 2.000000 0.500000"
    steps = rf.parse_steps("\n".join([rf.step_header(LABELS)] + lines), "0.txt")
    assert steps.labels == tuple(LABELS) and len(steps) == 2
    assert steps.robot.tolist() == [[0.0, 0.0], [1.5, 0.25]] and steps.t.tolist() == [0.143, 0.343]
    assert steps.obstacles[0].tolist() == [[0.6, -0.6], [0.1235, 2.0]]
    assert rf.step_file_name(12) == "12.txt" and rf.step_file_episode("12.txt") == 12
    assert rf.step_file_episode("12.txt.part") is None and rf.step_file_episode("notes.txt") is None


def write_run(folder, outcomes=("goal", "collision", "timeout")) -> Path:
    f = run_folder.RunFolder(folder, META)
    for ep, outcome in enumerate(outcomes):
        st = f.steps(ep)
        for k in range(4):
            st.add((0.1 * k, -0.2 * k), [(0.6, -0.6), (-0.6 + 0.01 * k, 0.6)], 0.2 * k)
        f.finish_episode(run_folder.EpisodeResult(ep, 0.5, -1.0 + ep, 2.0 + ep, outcome), st)
    f.close(True)
    return Path(folder)


def test_the_writer_writes_the_format_and_the_reader_reads_it_back(tmp_path):
    d = write_run(tmp_path / "run")
    assert sorted(p.name for p in d.iterdir()) == ["0.txt", "1.txt", "2.txt", rf.EPISODES_FILE, rf.RUN_JSON]
    assert (d / rf.EPISODES_FILE).read_text() == "\n".join([
        rf.EPISODES_HEADER, "0 0.500 -1.000 2.000 True goal", "1 0.500 0.000 3.000 False collision",
        "2 0.500 1.000 4.000 False timeout"]) + "\n"
    assert (d / "1.txt").read_text().splitlines()[:2] == [rf.step_header(LABELS), "0.0000 -0.0000 0.6000 -0.6000 "
                                                                                  "-0.6000 0.6000 0.000"]
    assert json.loads((d / rf.RUN_JSON).read_text())["format"] == rf.FORMAT
    run = run_reader.read_run(d)
    assert run.warnings == [] and run.obstacle_labels == tuple(LABELS)
    assert [(e.number, e.travel_time, e.succeeded, e.outcome) for e in run.episodes] == [
        (0, 2.0, True, "goal"), (1, 3.0, False, "collision"), (2, 4.0, False, "timeout")]
    assert np.allclose(run.steps(2).obstacles[3], [(0.6, -0.6), (-0.57, 0.6)])
    resumed = run_folder.RunFolder(d, META)  # the writer reads its own episodes back (resume)
    try:
        assert [r.line() for r in resumed.done] == (d / rf.EPISODES_FILE).read_text().splitlines()[1:]
    finally:
        resumed.close(False)


@pytest.mark.parametrize("text,message", [
    ("0 0 0 1 True goal\n1 0 0 1 Tru\n", "3: succeeded 'Tru' is not True or False"),
    ("0 0 0 1 True goal\n0 1 1 1 True goal\n", "3: episode 0 repeated (first on line 2)"),
    ("0 0.5 y 12.4 True goal\n", "2: goal_y 'y' is not a number"),
    ("0 0 0 nan True goal\n", "2: travel_time 'nan' is not finite"),
    ("0 0.5 -1.2\n", "2: expected 6 fields 'episode goal_x goal_y travel_time succeeded outcome', got 3"),
])
def test_resume_and_reader_report_a_bad_line_with_the_same_message(tmp_path, text, message):
    d = write_run(tmp_path / "run", ())
    episodes = d / rf.EPISODES_FILE
    episodes.write_text(rf.EPISODES_HEADER + "\n" + text)
    with pytest.raises(run_reader.RunFormatError) as read_err:
        run_reader.read_run(d)
    with pytest.raises(run_folder.RunFolderError) as resume_err:
        run_folder.RunFolder(d, META)
    assert str(read_err.value) == str(resume_err.value) and str(resume_err.value).startswith(f"{episodes}:{message}")
    assert episodes.read_text() == rf.EPISODES_HEADER + "\n" + text  # refused: nothing changed


def test_resume_accepts_what_the_reader_accepts_and_still_checks_the_order(tmp_path):
    d = write_run(tmp_path / "run", ())
    episodes = d / rf.EPISODES_FILE
    episodes.write_text("0 0.5 -1.2 12.4 True\n1 0.1 0.2 3.0 false collision\n")  # seed 000's form, any case
    f = run_folder.RunFolder(d, META)
    f.close(False)
    assert [(r.episode, r.outcome) for r in f.done] == [(0, "goal"), (1, "collision")]
    assert [(e.number, e.outcome) for e in run_reader.read_run(d).episodes] == [(0, "goal"), (1, "collision")]
    episodes.write_text(rf.EPISODES_HEADER + "\n0 0 0 1 True goal\n2 0 0 1 True goal\n")
    with pytest.raises(run_folder.RunFolderError, match=r"episodes\.txt:3: episode 2 out of order \(expected 1\)"):
        run_folder.RunFolder(d, META)


def test_torn_last_line_is_left_out_by_the_reader_and_dropped_by_the_writer(tmp_path):
    d = write_run(tmp_path / "run")
    episodes = d / rf.EPISODES_FILE
    whole = episodes.read_text()
    episodes.write_text(whole + "3 0.512 -1.")
    run = run_reader.read_run(d)
    assert len(run.episodes) == 3 and any("torn last line left out" in w for w in run.warnings)
    assert episodes.read_text() == whole + "3 0.512 -1."  # the reader changes nothing
    f = run_folder.RunFolder(d, META)
    f.close(False)
    assert len(f.done) == 3 and episodes.read_text() == whole


def test_run_json_identity_and_owned_names():
    new = dict(META, settings={"max_steps": 9})
    assert rf.identity_diffs(META, new) == [("settings", {"max_steps": 5}, {"max_steps": 9})]
    assert rf.identity_diffs(META, dict(META, label="other")) == []
    assert rf.get_key(META, "model.sha256") == "a" * 64 and rf.get_key(META, "model.seed") == {}
    owned = ["episodes.txt", "run.json", "run.json.tmp", "0.txt", "12.txt.part", ".write_test", "run.bag",
             "run.bag.tmp"]
    foreign = ["notes.txt", "7.txt.bak", "run.json.bak", "goals.txt", "x12.txt", "episodes.txt~", "model.pt"]
    assert [run_folder.owns_run_file(n) for n in owned] == [True] * len(owned)
    assert [run_folder.owns_run_file(n) for n in foreign] == [False] * len(foreign)


def test_bag_import_writes_the_writers_lines(tmp_path):
    from test_eval_bag import write_bag
    d = import_bag(write_bag(tmp_path / "run.bag"), tmp_path / "imported")
    run = run_reader.read_run(d)
    lines = [rf.EPISODES_HEADER] + [run_folder.EpisodeResult(e.number, e.goal_x, e.goal_y, e.travel_time,
                                                              e.outcome).line() for e in run.episodes]
    assert (d / rf.EPISODES_FILE).read_text() == "\n".join(lines) + "\n" and len(lines) == 3
    for e in run.episodes:
        s = run.steps(e.number)
        text = (d / rf.step_file_name(e.number)).read_text()
        assert text == "".join(l + "\n" for l in [rf.step_header(run.obstacle_labels)] + [
            rf.step_line(s.robot[i], s.obstacles[i], s.t[i]) for i in range(len(s))])
    assert json.loads((d / rf.RUN_JSON).read_text())["format"] == rf.FORMAT


def test_the_old_public_names_are_the_format_modules():
    for name in ("FORMAT", "EPISODES_HEADER", "OUTCOMES", "IDENTITY_KEYS", "BAG_NAME"):
        assert getattr(run_folder, name) is getattr(rf, name), name
    for name in ("FORMAT", "OUTCOMES", "Episode", "Steps", "RunFormatError"):
        assert getattr(run_reader, name) is getattr(rf, name), name


def test_fixture_runs_are_written_in_the_format(tmp_path):
    import evalfixtures as fx
    d = fx.write_run(tmp_path / "r", "d3qn", 3, seed=2)
    run = run_reader.read_run(d)
    assert (d / rf.EPISODES_FILE).read_text() == "".join(l + "\n" for l in [rf.EPISODES_HEADER] + [
        rf.episode_line(e.number, e.goal_x, e.goal_y, e.travel_time, e.succeeded, e.outcome) for e in run.episodes])
    s = run.steps(1)
    assert (d / "1.txt").read_text().splitlines() == [rf.step_header(fx.LABELS)] + [
        rf.step_line(s.robot[i], s.obstacles[i], s.t[i]) for i in range(len(s))]
    assert run.info["format"] == rf.FORMAT and len(s) > 5


def test_reader_and_format_import_without_ros_torch_or_qt():
    """With only the two packages' src/ on the path (no devel): the reader, the bag importer and the writer's pure
    modules load neither rospy nor torch (nor Qt), and the reader's format is turtlebot3_dqn's run_format."""
    code = ("import json, sys; import tb3_eval_gui.run_reader as r, tb3_eval_gui.bag_import, tb3_eval_gui.analysis, "
            "turtlebot3_dqn.runs.folder, turtlebot3_dqn.runs.format as f; "
            "loaded = sorted(m for m in ('rospy', 'torch', 'PyQt5', 'pyqtgraph') if m in sys.modules); "
            "same = r.RunFormatError is f.RunFormatError and r.read_episodes.__globals__['parse_episodes'] is "
            "f.parse_episodes; print(json.dumps({'loaded': loaded, 'same': same, 'file': f.__file__}))")
    env = {"PYTHONPATH": os.pathsep.join(str(WORKSPACE / "src" / pkg / "src") for pkg in ("tb3_eval_gui",
                                                                                         "turtlebot3_dqn")),
           "PATH": "/usr/bin:/bin"}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["loaded"] == [] and out["same"] is True
    assert Path(out["file"]) == WORKSPACE / "src" / "turtlebot3_dqn" / "src" / "turtlebot3_dqn" / "runs" / "format.py"


def test_run_json_layout_and_provenance():
    from turtlebot3_dqn.runs.format import PROVENANCE_KEYS, run_json_text, without_provenance
    info = {"label": "d3qn", "started": "t0", "finished": "t1", "command": "tb3_drl.py ...", "imported_from": {"bag": "b"},
            "settings": {"mode": "ros-lockstep", "real_time_factor": 1.0, "seed": 0},
            "world_file": {"name": "stage_1", "source": "simulator (/gazebo/world)"}}
    assert run_json_text(info).startswith('{\n  "command": ') and run_json_text(info).endswith("}\n")
    same = without_provenance(info)
    assert same == {"label": "d3qn", "settings": {"seed": 0}, "world_file": {"name": "stage_1"}}
    assert info["settings"]["mode"] == "ros-lockstep"  # a copy: the content itself is left as it was
    other = dict(info, started="t9", settings={"mode": "in-process", "real_time_factor": 0.0, "seed": 0})
    assert without_provenance(other) == same and "settings.seed" not in PROVENANCE_KEYS
    assert without_provenance(dict(info, label="x")) != same
