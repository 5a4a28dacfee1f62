"""tools/ship_models.py --from-sweep: the best seed of a finished sweep is shipped by its validation result alone,
with a record that holds repo-relative paths and names the preset the model trains from."""
import json
import sys

import pytest
import torch

from tb3_sim_bullet.harness import WORKSPACE
from tb3_studies.trial import Config, Trial, run

sys.path.insert(0, str(WORKSPACE / "tools"))
import ship_models  # noqa: E402
from turtlebot3_dqn.runs.selection import SelectionError  # noqa: E402


def test_the_sweeps_best_validation_seed_ships_never_chosen_by_its_test(tmp_path):
    sweep = tmp_path / "sweep"
    preset = tmp_path / "stage_1.yaml"  # trained from a path, as a search's winner is before it is shipped by name
    preset.write_text("extends: stage_1\n")
    results = {}
    for seed in (0, 1):
        trial = Trial(Config("c", str(preset), "dqn"), seed, sweep / f"c_s{seed}", episodes=2, save_every=1,
                      validation_goals=2, test_goals=2, select="validation")
        trial.write_plan()
        results[seed] = run(trial, log=lambda m: None)
    # make the choice decidable and against the test: seed 1 validates better, seed 0 tests better
    for seed, (val, test) in {0: (0.5, 1.0), 1: (1.0, 0.0)}.items():
        path = sweep / f"c_s{seed}" / "result.json"
        r = json.loads(path.read_text())
        r["validation"].update(success=val, collisions=0, timeouts=0)
        r["test"]["success"] = test
        path.write_text(json.dumps(r))
    lines = []
    best = ship_models.ship_from_sweep(sweep, "stage_1_mine", dest=tmp_path / "ship", png=False, command="cmd",
                                       log=lines.append)
    assert best["trial"]["seed"] == 1 and lines[1].endswith("<- ships") and "<- ships" not in lines[0], lines
    chosen = results[1]["checkpoint"]
    shipped = tmp_path / "ship" / "stage_1_mine.pt"
    assert shipped.read_bytes() == open(chosen["path"], "rb").read()
    torch.load(shipped, weights_only=True)  # a state dict, loadable safely
    meta = json.loads(shipped.with_suffix(".json").read_text())
    sel = meta["selection"]
    assert sel["chosen"]["episode"] == chosen["episode"] and sel["seeds"] == {"0": 0.5, "1": 1.0}
    assert sel["command"] == "cmd" and meta["seed"] == 1
    # the record's training command names the preset (stage_1 is that task field for field), not the path
    trained = json.loads(open(chosen["path"].replace(".pt", ".json")).read())["training_command"]
    assert f"--preset {preset} " in trained
    assert " --preset stage_1 " in meta["training_command"] and str(preset) not in meta["training_command"]
    rows = shipped.with_suffix(".csv").read_text().splitlines()
    assert len(rows) == 1 + chosen["episode"] and meta["training"]["episodes"] == chosen["episode"]


def test_a_sweep_folder_without_finished_trials_or_with_two_algorithms_is_refused(tmp_path):
    with pytest.raises(SelectionError, match="no finished trial"):
        ship_models.sweep_trials(tmp_path)
    for seed, algo in ((0, "d2qn"), (1, "d3qn")):
        (tmp_path / f"t{seed}").mkdir()
        (tmp_path / f"t{seed}" / "result.json").write_text(json.dumps({
            "format": "tb3-trial-result/1", "validation": {}, "checkpoint": {},
            "trial": {"seed": seed, "config": {"algorithm": algo}}}))
    with pytest.raises(SelectionError, match="trials of d2qn, d3qn; say which with --algo"):
        ship_models.sweep_trials(tmp_path)
    assert [r["trial"]["seed"] for r in ship_models.sweep_trials(tmp_path, "d3qn")] == [1]
    (tmp_path / "t2").mkdir()
    (tmp_path / "t2" / "result.json").write_text("{not json")
    with pytest.raises(SelectionError, match=r"t2/result.json: not a readable trial result"):
        ship_models.sweep_trials(tmp_path)


def test_a_path_preset_keeps_its_path_when_no_shipped_preset_is_that_task():
    task = {"name": "stage_1", "anything": "else"}
    assert ship_models.preset_by_name("train --preset x/y.yaml --seed 1", task) == "train --preset x/y.yaml --seed 1"
    assert ship_models.repo_relative(f"a {WORKSPACE}/b") == "a b"
