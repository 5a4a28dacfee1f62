"""Searching (`python -m tb3_studies.tune SPEC.yaml`): a smoke search on a real local Ray (2 CPUs) screens its points
under ASHA, re-runs the best with fresh seeds, writes the winner as a preset that loads and a confirmation sweep,
and a restart skips everything finished; a bad SPEC names its file and field; the shipped specs load."""
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tb3_sim_bullet.harness import WORKSPACE

from tb3_studies import tune
from tb3_studies.tune_spec import load_tune_spec

SPEC = """\
preset: stage_1
algorithms: [d2qn, d3qn]
space:
  learning.optimizer.lr: {{loguniform: [1.0e-4, 3.0e-3]}}
  network.hidden: {{choice: [[64, 64], [128, 128]]}}
  learning.target.copy_every_episodes: {{randint: [1, 3]}}
samples: 6
asha: {{max_episodes: 300, grace_period: 100, reduction_factor: 3, report_every: 50}}
out: {out}
"""


def run_tune(spec, *args, timeout=420):
    return subprocess.run([sys.executable, "-m", "tb3_studies.tune", str(spec), *args], capture_output=True,
                          text=True, timeout=timeout, cwd=WORKSPACE, env=dict(os.environ))


def digests(folder):
    """sha256 of every training.csv and rungs.json under `folder`, by path."""
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.rglob("*"))
            if p.name in ("training.csv", "rungs.json")}


@pytest.mark.timeout(1200)  # Ray, two points x two seeds in processes of their own: > 300 s at a load of 8
def test_a_smoke_search_on_local_ray_screens_reruns_writes_the_winner_and_resumes(tmp_path):
    from ray.tune import ExperimentAnalysis

    from tb3_studies.sweep_spec import load_sweep_spec
    from turtlebot3_dqn.tasks.preset import load_task
    spec = tmp_path / "s1.yaml"  # with a candidate screened as it is: the ROS 2 branch's agent and reward
    spec.write_text(SPEC.format(out=tmp_path / "out") + "candidates: [{preset: stage_1_ros2, algorithm: d2qn}]\n"
                    "extra_test_goals: [goals_stage_4_free.txt]\n")
    res = run_tune(spec, "--smoke", "--jobs", "2")
    log = res.stdout + res.stderr
    assert res.returncode == 0, log
    out = tmp_path / "out_smoke"  # --smoke: never the real search's folder
    assert "starting a local Ray with 2 CPUs" in res.stdout
    assert "screen: 2 points x 2 seeds (seeds 0-1), a report every 1 episodes to 3; ASHA: grace 1" in res.stdout, log

    record = json.loads((out / "search.json").read_text())
    # ASHA was the scheduler Tune ran the screen with: both trials' reports reached its rungs (episodes 1 and 3)
    asha = record["asha"]
    assert asha["scheduler"] == "AsyncHyperBandScheduler" and asha["milestones"] == [1.0, 3.0], asha
    assert len(asha["recorded"]["1"]) == 3 and asha["time_attr"] == "episodes" and asha["metric"] == "val_iqm"
    screened = record["screen"]
    assert len(screened) == 3 and all(p["status"] == "done" for p in screened), screened
    assert "screen: candidates as they are: stage_1_ros2 (d2qn)" in res.stdout, log
    # the candidate trained its own preset with its own values of the space's fields
    cand, = [p for p in screened if p["config"]["preset"] == "stage_1_ros2"]
    assert cand["config"]["algorithm"] == "d2qn" and cand["config"]["network.hidden"] == [512, 256, 128], cand
    assert cand["config"]["learning.optimizer.lr"] == pytest.approx(7e-4)
    plan = json.loads((Path(cand["folder"]) / "point.json").read_text())
    assert plan["config"]["preset"] == "stage_1_ros2", plan
    assert {p["config"]["preset"] for p in screened} == {"stage_1", "stage_1_ros2"}
    for p in screened:
        rungs = json.loads((Path(p["folder"]) / "rungs.json").read_text())["rungs"]
        assert set(rungs) <= {"1", "2", "3"} and "1" in rungs and set(rungs["1"]["seeds"]) == {"0", "1"}, rungs
        assert isinstance(p["config"]["network.hidden"], list), p  # a choice of lists comes back as a list
    # the result grid of the screen (Tune's own record): its trials and a best config
    analysis = ExperimentAnalysis(str(out / "tune" / "screen"), default_metric="val_iqm", default_mode="max")
    assert len(analysis.trials) == 3 and analysis.best_config["algorithm"] in ("d2qn", "d3qn")
    assert {t.last_result["label"] for t in analysis.trials} == {p["label"] for p in screened}

    # the re-run: the best third (one point) with fresh seeds; the winner is it
    assert len(record["kept"]) == 1 and len(record["rerun"]) == 1 and record["rerun"][0]["label"] == record["kept"][0]
    winner = record["winner"]
    assert set(winner["seeds"]) == {"2", "3"} and winner["label"] == record["kept"][0]
    # the winner as a preset: it extends the base one, loads and validates, with the winning fields
    preset = out / "stage_1_tuned.yaml"
    text = preset.read_text()
    base = record["winner"]["config"]["preset"]  # the base, or the candidate if it won
    assert text.startswith(f"# stage_1_tuned: {base} with the fields a search chose") and str(spec) in text
    assert "python -m tb3_studies.tune " in text and f"extends: {base}\n" in text
    assert "The candidates stage_1_ros2 (d2qn) as they are, and 2 points drawn at random" in " ".join(
        line.lstrip("# ") for line in text.splitlines()), text
    task = load_task(str(preset))
    assert task.name == "stage_1_tuned" and list(task.network.hidden) == winner["config"]["network.hidden"]
    assert task.learning.optimizer.lr == winner["config"]["learning.optimizer.lr"]
    assert task.learning.target.copy_every_episodes == winner["config"]["learning.target.copy_every_episodes"]
    # its confirmation: a sweep spec of fresh seeds on the test goals, printed as a command
    confirm = load_sweep_spec(str(out / "confirm.yaml"))
    algo = winner["config"]["algorithm"]  # the winner's algorithm first, then the search's other one
    assert confirm.seeds == (4, 5) and confirm.grid["algorithms"] == [algo, {"d2qn": "d3qn", "d3qn": "d2qn"}[algo]]
    assert confirm.grid["presets"] == [str(preset)] and confirm.test_goals is None
    assert confirm.chained_test  # the reference's protocol too: the tuned presets' targets hold under both
    assert confirm.extra_test_goals == (str(WORKSPACE / "goals_stage_4_free.txt"),)  # tested there too
    assert "extra_test_goals: [goals_stage_4_free.txt]" in (out / "confirm.yaml").read_text()  # repo-relative
    assert f"python -m tb3_studies.sweep {out / 'confirm.yaml'}" in res.stdout
    # the report: the per-stage tables, and the sensitivity of the screened points to each field, with its figure
    md = (out / "search.md").read_text()
    assert "## screen" in md and "## Sensitivity" in md and "![validation success" in md, md
    assert "| validation IQM | mean | preset | algorithm | learning.optimizer.lr |" in md, md  # the candidate's column
    assert md.count("| stage_1_ros2 | d2qn |") == 1 + (record["kept"] == [cand["label"]]), md
    assert "| learning.optimizer.lr | loguniform | " in md and "| algorithm | choice | " in md, md
    assert (out / "sensitivity.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the search never ran a test goal: no evaluation folder, no test goals file
    assert not list(out.rglob("eval")) and not list(out.rglob("test_goals.txt"))

    # a restart skips every finished trial: nothing trains or validates again
    before = digests(out)
    rungs_run = sum(p.read_text().count("==== rung") for p in out.rglob("point.log"))
    again = run_tune(spec, "--smoke", "--jobs", "2")
    assert again.returncode == 0, again.stdout + again.stderr
    assert again.stdout.count("restoring the Tune experiment") == 2, again.stdout
    # a training.csv per seed (the screen's 3 points x 2 seeds, the re-run's 1 x 2) and a rungs.json per point
    assert digests(out) == before and len(before) == (3 * 2 + 1 * 2) + (3 + 1), sorted(before)
    assert sum(p.read_text().count("==== rung") for p in out.rglob("point.log")) == rungs_run
    assert json.loads((out / "search.json").read_text())["winner"]["label"] == winner["label"]
    assert json.loads((out / "search.json").read_text())["asha"] == asha  # kept from the run that used it


@pytest.mark.parametrize("text,field", [
    ("presett: stage_1\n", "presett: unknown field"),
    ("preset: stage_9\n", "preset: no task preset 'stage_9'"),
    ("algorithms: [d4qn]\n", "algorithms[0]: must be one of"),
    ("space:\n  learning.optimizr.lr: {uniform: [0.1, 0.2]}\n", "space.learning.optimizr.lr: not a field of preset"),
    ("space:\n  learning.discount: {normal: [0.9, 0.1]}\n", "space.learning.discount: 'normal' is not a distribution"),
    ("space:\n  learning.discount: {uniform: [0.99, 0.9]}\n", "space.learning.discount.uniform: must be [low, high]"),
    ("space:\n  learning.discount: {uniform: [0.9, 1.5]}\n",
     "space.learning.discount: the value 1.5 makes no valid task: "),
    ("space:\n  learning.optimizer.lr: {loguniform: [0, 0.1]}\n", "space.learning.optimizer.lr.loguniform: low"),
    ("space:\n  learning.batch_size: {randint: [64, 128.5]}\n", "space.learning.batch_size.randint: must be"),
    ("samples: 0\n", "samples: must be an integer >= 1, got 0"),
    ("tuned: presets/x.yaml\n", "tuned: must be a preset name (no '/' or .yaml), got 'presets/x.yaml'"),
    ("searcher: optuna\n", "searcher: must be one of random"),
    ("candidates: stage_1_ros2\n", "candidates: must be a list of {preset, algorithm}"),
    ("candidates: [{preset: stage_1_ros2}]\n", "candidates[0]: must be {preset, algorithm}"),
    ("candidates: [{preset: stage_9, algorithm: dqn}]\n", "candidates[0].preset: no task preset 'stage_9'"),
    ("candidates: [{preset: stage_1_ros2, algorithm: d4qn}]\n", "candidates[0].algorithm: must be one of"),
    ("candidates: [{preset: seed003_case3, algorithm: dqn}]\n", "candidates[0].preset: seed003_case3 is a wander"),
    ("candidates: [{preset: {tmp}/deep_heads.yaml, algorithm: dueling_dqn}]\n",
     "candidates[0]: dueling_dqn on deep_heads cannot take the fast path the search trains with: the fast path "
     "supports dueling heads with no hidden layer or one each, got 2 in the value head"),
    ("preset: {tmp}/deep_heads.yaml\n", "algorithms[0]: d3qn on deep_heads cannot take the fast path"),
    ("asha: {max_episodes: 100, grace_period: 200, reduction_factor: 3}\n", "asha.grace_period: 200 is past"),
    ("asha: {max_episodes: 100, grace_period: 10, reduction_factor: 1}\n", "asha.reduction_factor: must be a number > 1"),
    ("asha: {max_episodes: 100, grace_period: 30, reduction_factor: 3, report_every: 20}\n",
     "asha.grace_period: 30 is not a multiple of report_every 20"),
    ("asha: {max_episodes: 100, grace_period: 10, reduction_factor: 3, patience: 2}\n", "asha.patience: unknown field"),
    ("seeds: {screen: 3, rerun: 0}\n", "seeds.rerun: must be an integer >= 1, got 0"),
    ("validation_goals: many\n", "validation_goals: must be an integer >= 1"),
    ("rung_timeout_minutes: 0\n", "rung_timeout_minutes: must be a number > 0, got 0"),
])
def test_a_bad_search_spec_is_an_error_naming_the_file_and_the_field(tmp_path, capsys, text, field):
    base = {"preset": "preset: stage_1\n", "algorithms": "algorithms: [d3qn]\n",
            "space": "space:\n  learning.discount: {uniform: [0.95, 0.99]}\n", "samples": "samples: 2\n",
            "asha": "asha: {max_episodes: 100, grace_period: 50, reduction_factor: 3}\n"}
    key = text.split(":")[0]
    spec = tmp_path / "bad.yaml"
    # a preset the fast path cannot train: two hidden layers in seed 004's value head
    (tmp_path / "deep_heads.yaml").write_text("extends: seed004\nnetwork: {dueling: {value: [64, 32]}}\n")
    spec.write_text("".join(v for k, v in base.items() if k != key) + text.replace("{tmp}", str(tmp_path)))
    assert tune.main([str(spec)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"tune: {spec}: {field}"), err


def test_another_spec_in_the_same_folder_is_refused_naming_what_differs(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text(SPEC.format(out=tmp_path / "out"))
    tune.claim_folder(load_tune_spec(spec))
    tune.claim_folder(load_tune_spec(spec))  # the same spec again: its folder
    spec.write_text(SPEC.format(out=tmp_path / "out").replace("samples: 6", "samples: 8"))
    with pytest.raises(tune.SearchError, match=r"holds the search of another spec .*fields that differ: samples\)"):
        tune.claim_folder(load_tune_spec(spec))


def test_the_ranking_prefers_the_points_asha_let_run_then_the_higher_iqm():
    p = lambda label, episodes, iqm, status="done": {"label": label, "episodes": episodes, "iqm": iqm,  # noqa: E731
                                                      "mean": iqm, "status": status}
    points = [p("a", 100, 0.9), p("b", 300, 0.5), p("c", 300, 0.7), p("d", 300, 0.99, "failed"), p("c", 300, 0.6)]
    assert [x["label"] for x in tune.ranked(points)] == ["c", "b", "a"]


def test_the_shipped_search_specs_load_and_fit_the_budget_they_state():
    specs = sorted((WORKSPACE / "src" / "tb3_studies" / "tune").glob("stage_*.yaml"))
    assert [s.stem for s in specs] == ["stage_1", "stage_2", "stage_3", "stage_4"]
    for path in specs:
        spec = load_tune_spec(path)
        # each writes stage_N_tuned; stage 4's searches from stage 4 with free-space training goals
        assert spec.preset == {"stage_4": "stage_4_free"}.get(path.stem, path.stem), path.name
        assert tune.tuned_name(spec) == f"{path.stem}_tuned" and spec.seeds == {"screen": 3, "rerun": 5, "confirm": 10}
        assert "s per episode" in path.read_text().split("\npreset:")[0], path.name  # the arithmetic, in its header
        smoke = tune.smoke_spec(spec)
        assert (smoke.samples, smoke.max_episodes, smoke.validation_goals) == (2, 3, 3), path.name
        assert smoke.seeds == {"screen": 2, "rerun": 2, "confirm": 2} and smoke.out.name == spec.out.name + "_smoke"
        # the seeds of the stages never overlap: the re-run and the confirmation train fresh ones
        seen = [s for stage in ("screen", "rerun", "confirm") for s in spec.stage_seeds(stage)]
        assert len(seen) == len(set(seen)) == 18, path.name


def _point(label, algo, lr, hidden, copy, iqm100, iqm300=None, status="done"):
    rungs = {"100": {"iqm": iqm100, "mean": iqm100}}
    if iqm300 is not None:
        rungs["300"] = {"iqm": iqm300, "mean": iqm300}
    return {"label": label, "status": status, "episodes": 300 if iqm300 is not None else 100,
            "iqm": iqm300 if iqm300 is not None else iqm100, "mean": 0.0, "rungs": rungs,
            "config": {"algorithm": algo, "learning.optimizer.lr": lr, "network.hidden": hidden,
                       "learning.target.copy_every_episodes": copy}}


def test_the_sensitivity_table_ranks_numeric_fields_and_averages_choices_at_the_first_rung(tmp_path, monkeypatch):
    from scipy.stats import spearmanr

    from tb3_studies import tune_report
    from tb3_studies.tune_spec import load_tune_spec
    monkeypatch.setenv("QT_QPA_PLATFORM", "offscreen")  # draws with Qt (offscreen): a gui test
    spec_file = tmp_path / "s.yaml"
    spec_file.write_text(SPEC.format(out=tmp_path / "out"))
    spec = load_tune_spec(spec_file)
    points = [_point("a", "d2qn", 1e-4, [64, 64], 1, 0.10, 0.50), _point("b", "d3qn", 3e-4, [64, 64], 2, 0.30),
              _point("c", "d2qn", 1e-3, [128, 128], 3, 0.60, 0.95), _point("d", "d3qn", 2e-3, [128, 128], 1, 0.40),
              _point("e", "d2qn", 5e-4, [64, 64], 2, 0.20), _point("f", "d3qn", 1e-3, [64, 64], 3, 0.0, None, "failed")]
    sens = tune_report.sensitivity(spec, points)
    # every finished point at episode 100 (the rung all reported), not the 300 of the two ASHA let go on
    assert sens["source"] == "episode 100 (ASHA's first rung)" and sens["n"] == 5
    by = {f["field"]: f for f in sens["fields"]}
    lrs, iqms = [1e-4, 3e-4, 1e-3, 2e-3, 5e-4], [0.10, 0.30, 0.60, 0.40, 0.20]
    assert by["learning.optimizer.lr"]["spearman"] == pytest.approx(spearmanr(lrs, iqms).statistic)
    assert by["learning.target.copy_every_episodes"]["spearman"] == pytest.approx(
        spearmanr([1, 2, 3, 1, 2], iqms).statistic)  # ties share their rank
    assert by["network.hidden"]["by_value"] == {"[64, 64]": {"n": 3, "mean_iqm": pytest.approx(0.2)},
                                                "[128, 128]": {"n": 2, "mean_iqm": pytest.approx(0.5)}}
    assert by["algorithm"]["by_value"]["d3qn"] == {"n": 2, "mean_iqm": pytest.approx(0.35)}
    lines = tune_report.table_lines(sens)
    assert "| network.hidden | choice | [64, 64]: 20.0 % (3); [128, 128]: 50.0 % (2) |" in lines
    assert any(line.startswith("| learning.optimizer.lr | loguniform | rank correlation +0.80 |") for line in lines)
    png = tune_report.draw(spec, points, tmp_path / "sens.png")
    from PyQt5 import QtGui
    img = QtGui.QImage(str(png))
    assert (img.width(), img.height()) == (3 * 420, 2 * 300)
    # a command that redraws it from a record; a record without screened points is refused, naming the field
    (tmp_path / "search.json").write_text(json.dumps({"screen": points}))
    assert tune_report.main([str(tmp_path / "search.json"), str(spec_file)]) == 0
    assert (tmp_path / "sensitivity.png").is_file()
    (tmp_path / "empty.json").write_text("{}")
    assert tune_report.main([str(tmp_path / "empty.json"), str(spec_file)]) == 2
