"""run.json records workspace paths relative to the workspace, so committed run records carry no machine paths."""
import json
from pathlib import Path

from tb3_sim_bullet.harness import WORKSPACE
from turtlebot3_dqn.runs import prepare as drl_run
from turtlebot3_dqn.runs import inprocess_run as evaluate

MODEL = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model" / "stage_1_d3qn.pt"


def test_paths_inside_the_workspace_are_recorded_relative(tmp_path):
    assert drl_run.recorded_path(WORKSPACE / "goals.txt") == "goals.txt"
    assert drl_run.recorded_path(tmp_path / "g.txt") == str((tmp_path / "g.txt").resolve())
    cmd = (f"{WORKSPACE}/devel/lib/turtlebot3_dqn/tb3_drl.py _model:={MODEL} _out:={tmp_path}/r "
           f"--goals={WORKSPACE}/goals.txt")
    assert drl_run.recorded_command(cmd) == (f"devel/lib/turtlebot3_dqn/tb3_drl.py "
                                             f"_model:=src/turtlebot3_dqn/save_model/stage_1_d3qn.pt "
                                             f"_out:={tmp_path}/r --goals=goals.txt")


def test_a_run_records_relative_model_and_goals(tmp_path):
    goals = WORKSPACE / "goals.txt"
    out = tmp_path / "run"
    evaluate.run({"model": str(MODEL), "out": str(out), "goals": str(goals), "max_steps": 3}, log=lambda m: None,
                 command=f"python -m turtlebot3_dqn.evaluate --model {MODEL} --out {out}")
    meta = json.loads((out / "run.json").read_text())
    assert meta["model"]["path"] == "src/turtlebot3_dqn/save_model/stage_1_d3qn.pt"
    assert meta["goals"]["path"] == "goals.txt"
    assert f"--model src/turtlebot3_dqn/save_model/stage_1_d3qn.pt --out {out}" in meta["command"]
    # the run records the task it drove: the model's (a /1 checkpoint: its stage's preset) with the run's step limit
    from turtlebot3_dqn.tasks.preset import load_task
    want = load_task("stage_1", overrides={"termination.max_steps": 3}).to_dict()
    assert meta["task"] == want and meta["stage"] == 1
    assert meta["settings"]["preset"] == "stage_1" and meta["settings"]["max_steps"] == 3
    assert (meta["model"]["trained_preset"], meta["model"]["trained_stage"]) == ("stage_1", 1)


def test_a_run_defaults_to_the_task_step_limit(tmp_path):
    from turtlebot3_dqn.runs.options import RunOptions
    goals = tmp_path / "g.txt"
    goals.write_text("0.5 0.0\n")
    out = tmp_path / "run"
    assert evaluate.run(RunOptions(model=str(MODEL), out=str(out), goals=str(goals)), log=lambda m: None) == 0
    meta = json.loads((out / "run.json").read_text())
    assert meta["settings"]["max_steps"] == 501 == meta["task"]["termination"]["max_steps"]


def test_committed_run_records_hold_no_machine_paths():
    records = sorted((WORKSPACE / "src" / "turtlebot3_dqn" / "save_model" / "eval").glob("*/run.json"))
    assert records
    for f in records:
        meta = json.loads(f.read_text())
        for key in ("model", "goals"):
            assert not Path(meta[key]["path"]).is_absolute(), f"{f}: {key}.path {meta[key]['path']}"
        assert str(WORKSPACE) not in meta["command"] and "/work/main" not in meta["command"], f
        if meta["model"]["path"].startswith("src/"):
            assert (WORKSPACE / meta["model"]["path"]).is_file(), f


def test_shipped_model_records_hold_no_machine_paths():
    """A shipped model's .json (its training command, selection record) is committed: no path of this checkout."""
    save = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model"
    records = sorted(save.glob("*.json")) + sorted(save.glob("*/*.json"))
    assert len(records) >= 8
    for f in records:
        assert str(WORKSPACE) + "/" not in f.read_text(), f
