"""Sweeps (`python -m tb3_studies.sweep SPEC.yaml`): a tiny grid on a local Ray reports, resumes, and survives a
failing grid point; a bad SPEC names its file and field; a trial that runs too long is stopped; Ray is imported
only by a sweep that runs on it."""
import io
import json
import os
import subprocess
import sys

import pytest

from tb3_sim_bullet.harness import WORKSPACE
from tb3_studies import sweep, sweep_report
from tb3_studies.progress import Progress
from tb3_studies.trial import Config, Trial

GOOD, BAD = "stage_1-dqn-discount=0.99", "stage_1-dqn-discount=5.0"  # 5.0: learning.discount must be in (0, 1]
SPEC = """\
name: tiny
presets: [stage_1]
algorithms: [dqn]
seeds: [0, 1]
set:
  learning.discount: [0.99, 5.0]
episodes: 2
save_every: 1
validation_goals: 2
test_goals: 2
out: {out}
"""


def run_sweep(spec, *args, timeout=600):  # a sweep took > 240 s beside another local Ray at a load of 8
    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen"}
    return subprocess.run([sys.executable, "-m", "tb3_studies.sweep", str(spec), *args], capture_output=True,
                          text=True, timeout=timeout, cwd=WORKSPACE, env=env)


@pytest.mark.timeout(1500)  # two sweeps (run_sweep's 600 s each) and a training
def test_tiny_sweep_on_local_ray_reports_resumes_and_survives_a_failing_grid_point(tmp_path):
    out = tmp_path / "out"
    spec = tmp_path / "tiny.yaml"
    spec.write_text(SPEC.format(out=out))
    # GOOD_s0 as an interrupted attempt left it: trained to episode 1 of 2
    from turtlebot3_dqn import train as train_cli
    assert train_cli.main(["--preset", "stage_1", "--algo", "dqn", "--seed", "0", "--episodes", "1", "--save-dir",
                           str(out / f"{GOOD}_s0" / "train"), "--save-every", "1", "--set", "learning.discount=0.99",
                           "--quiet"]) == 0
    res = run_sweep(spec, "--jobs", "2")
    log = res.stdout + res.stderr
    assert res.returncode == 1, log  # the bad grid point failed, the good one finished
    assert "starting a local Ray with 2 CPUs" in res.stdout and "running 4 trials on a local Ray" in res.stdout
    for seed in (0, 1):
        assert f"{GOOD}_s{seed}: test success " in res.stdout, log
        assert (f"{BAD}_s{seed}: train failed (exit 2): error: " in res.stdout
                and "learning.discount: must be in (0, 1], got 5.0" in res.stdout
                and f"(log {out / f'{BAD}_s{seed}' / 'trial.log'})" in res.stdout), log

    report = (out / "report" / "report.md").read_text()
    assert f"| {GOOD} | stage_1 | dqn | `learning.discount=0.99` |" in report  # the configurations
    assert f"| {GOOD} | stage_1 | dqn | 2 |" in report  # training: 2 seeds
    assert "success, mean over seeds (95 % CI across seeds)" in report
    assert f"| {GOOD} | 2 | 4 |" in report  # test goals: 2 runs x 2 goals
    assert f"| {GOOD}_s0 | " in report and " (validation) | " in report and "% of 2 |" in report
    assert "## Trials that failed" in report and f"- {BAD}_s0: train failed" in report
    assert (out / "report" / "curves.png").stat().st_size > 1000
    assert (out / "report" / "eval" / "summary.md").is_file()

    good = out / f"{GOOD}_s0"
    result = json.loads((good / "result.json").read_text())
    assert result["checkpoint"]["chosen_by"] == "validation" and result["validation"]["episodes"] == 2
    assert result["checkpoint"]["episode"] == json.loads((good / "train" / "selection.json").read_text())[
        "chosen"]["episode"]
    assert result["test"]["episodes"] == 2 and (good / "eval" / "episodes.txt").is_file()
    # which Ray node ran the trial: in result.json, and in the first line of the trial's last attempt in its log
    node = result["ray_node"]
    assert len(node["id"]) == 56 and node["ip"].count(".") == 3, node
    attempts = [l for l in (good / "trial.log").read_text().splitlines() if l.startswith("==== trial ") and " pid " in l]
    assert f"(Ray node {node['ip']}, id {node['id']})" in attempts[-1], attempts
    # the interrupted trial resumed from its checkpoint: episode 1 is not trained again
    assert f"--resume {good / 'train' / 'stage_1_latest.pt'}" in (good / "trial.log").read_text()
    rows = (good / "train" / "training.csv").read_text().splitlines()[1:]
    assert [r.split(",")[0] for r in rows] == ["1", "2"]
    # TensorBoard: `tensorboard --logdir OUT` finds every trial's training, and nothing else
    from tensorboard.backend.event_processing.plugin_event_multiplexer import EventMultiplexer
    runs = EventMultiplexer().AddRunsFromDirectory(str(out)).Runs()
    assert sorted(runs) == [f"{GOOD}_s0/train", f"{GOOD}_s1/train"]

    # a restart skips the finished trials (their result untouched) and runs the failed ones again
    before = {s: (out / f"{GOOD}_s{s}" / "result.json").stat() for s in (0, 1)}
    res = run_sweep(spec, "--jobs", "2")
    assert res.returncode == 1, res.stdout + res.stderr
    for s in (0, 1):
        assert f"{GOOD}_s{s}: finished earlier, skipped (test success " in res.stdout
        after = (out / f"{GOOD}_s{s}" / "result.json").stat()
        assert (after.st_ino, after.st_mtime_ns) == (before[s].st_ino, before[s].st_mtime_ns)
        assert f"{BAD}_s{s}: train failed" in res.stdout
    assert "running 2 trials" in res.stdout


@pytest.mark.parametrize("text,field", [
    ("episodez: 3\n", "episodez: unknown field"),
    ("set:\n  learning.optimizr.lr: [0.001]\n", "set.learning.optimizr.lr: not a field of preset stage_1"),
    ("set:\n  learning.discount: 0.9\n", "set.learning.discount: must be a non-empty list of values"),
    ("seeds: [0, one]\n", "seeds[1]: must be an integer"),
    ("seeds: [0, -1]\n", "seeds[1]: must be an integer >= 0, got -1"),
    ("algorithms: [dqn, d4qn]\n", "algorithms[1]: must be one of"),
    ("presets: [stage_9]\n", "presets[0]: no task preset 'stage_9'"),
    ("select: best\n", "select: must be one of validation, last"),
    ("test_goals: nowhere.txt\n", "test_goals: "),
])
def test_a_bad_spec_field_is_an_error_naming_the_file_and_the_field(tmp_path, capsys, text, field):
    base = {"presets": "presets: [stage_1]\n", "algorithms": "algorithms: [dqn]\n", "seeds": "seeds: [0]\n",
            "episodes": "episodes: 1\n"}
    key = text.split(":")[0]
    spec = tmp_path / "bad.yaml"
    spec.write_text("".join(v for k, v in base.items() if k != key) + text)
    assert sweep.main([str(spec)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"sweep: {spec}: {field}"), err


class StuckRunner:
    """A runner whose trials never finish."""
    capacity, where = 1, "nowhere"

    def __init__(self):
        self.cancelled = []

    def submit(self, trial):
        return trial.name

    def wait(self, timeout):
        import time
        time.sleep(min(timeout, 0.05))
        return []

    def cancel(self, handle):
        self.cancelled.append(handle)


def test_a_trial_running_past_its_timeout_is_stopped_and_reported(tmp_path):
    trials = [Trial(Config("x", "stage_1", "dqn"), s, tmp_path / f"x_s{s}", episodes=1) for s in (0, 1)]
    runner, stream = StuckRunner(), io.StringIO()
    outcomes = sweep.run_trials(trials, runner, Progress(2, stream=stream), trial_timeout=0.2, poll=0.05)
    assert runner.cancelled == ["x_s0", "x_s1"]
    assert all(o["status"] == "failed" and o["error"].startswith("timed out") for o in outcomes.values())
    assert "[2/2] x_s1: timed out: still running after 0:00" in stream.getvalue()


def test_the_package_imports_ray_only_for_a_sweep_on_ray():
    code = ("import sys\nimport tb3_studies.sweep, tb3_studies.trial_runners, tb3_studies.experiment, "
            "tb3_studies.trial\nprint('ray' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "False", out.stderr[-2000:]


def test_a_set_grid_keeps_every_seed_in_its_group_under_its_label(tmp_path):
    """A configuration label holds '=' (`stage_1-d3qn-max_steps=40`): the report's groups are passed as structured
    specs, never as `NAME=RUN,...` words to re-split, so no seed is dropped and the group keeps its whole label."""
    out = tmp_path / "out"
    spec = tmp_path / "grid.yaml"
    spec.write_text("presets: [stage_1]\nalgorithms: [d3qn]\nseeds: [0, 1, 2]\nset:\n  termination.max_steps: [40]\n"
                    f"episodes: 1\nsave_every: 1\nvalidation_goals: 2\ntest_goals: 2\nout: {out}\n")
    res = run_sweep(spec, "--runner", "local", "--jobs", "1", timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    label = "stage_1-d3qn-max_steps=40"
    summary = (out / "report" / "eval" / "summary.md").read_text()
    assert f"**{label}** alone (3 run(s))" in summary, summary[:600]
    for seed in (0, 1, 2):
        assert f"- **{label} seed {seed}** (group {label}): " in summary, summary[:1500]
    rows = (out / "report" / "eval" / "summary.csv").read_text()
    assert label in rows and "stage_1-d3qn-max_steps," not in rows
    # the report's test table: the seed-level IQM and the seeds reaching 95 %, from the three trials' results
    rates = [json.loads(p.read_text())["test"]["success"] for p in sorted(out.glob("*/result.json"))]
    assert len(rates) == 3
    iqm, reached = sweep_report.seed_level_cells(rates)
    assert f"| {label} | 3 | 6 | {iqm} | {reached} | " in (out / "report" / "report.md").read_text()


def test_the_seed_level_cells_give_the_iqm_with_its_interval_and_the_seeds_at_95_percent():
    iqm, reached = sweep_report.seed_level_cells([1.0, 0.96, 0.94, 0.5, 1.0])
    assert reached == "3 of 5"  # 0.95 and more: 1.0, 0.96, 1.0
    assert iqm.startswith("96.7 % [") and iqm.endswith("]")  # the middle three of five: (0.94 + 0.96 + 1.0) / 3
    lo, hi = (float(x) for x in iqm.split("[")[1].rstrip("]").split(", "))
    assert lo <= 96.7 <= hi <= 100.0
    iqm, reached = sweep_report.seed_level_cells([0.95, 0.2])
    assert reached == "1 of 2" and "too few for a bootstrap interval" in iqm


def test_smoke_mode_cuts_every_shipped_sweep_and_experiment_to_a_pipeline_check():
    """--smoke keeps every grid point / configuration, with its first seed, a few episodes and goals, in a folder
    of its own, for every shipped spec (so that `make sweep SPEC=... SWEEP_ARGS=--smoke` works on each)."""
    from tb3_studies import experiment
    from tb3_studies.sweep_spec import load_sweep_spec
    specs = sorted((WORKSPACE / "src" / "tb3_studies" / "sweeps").glob("*.yaml"))
    assert specs
    for path in specs:
        spec = load_sweep_spec(str(path))
        smoke = sweep.smoke_sweep(spec)
        assert smoke.configs == spec.configs and smoke.seeds == spec.seeds[:1], path.name
        assert (smoke.episodes, smoke.validation_goals, smoke.test_goals) == (3, 3, 3), path.name
        assert smoke.out != spec.out and smoke.out.name == spec.out.name + "_smoke", path.name
    names = sorted(p.stem for p in experiment.EXPERIMENT_DIR.glob("*.yaml"))
    assert "seed001_optimisers" in names
    for name in names:
        spec = experiment.load_spec(name)
        smoke = experiment.smoke_experiment(spec)
        assert smoke.configs == spec.configs and smoke.seeds == spec.seeds[:1] and smoke.episodes == 3, name
        assert smoke.test_goals == 3 and smoke.test_episodes <= 2 and smoke.name == name + "_smoke", name
        assert smoke.claim_metric == spec.claim_metric and smoke.claim_best == spec.claim_best, name
    assert experiment.load_spec("seed002_env1_vs_env2").claim_metric == "episodes_to_positive_reward"
    assert experiment.load_spec("seed003_wander_cases").claim_metric == "coverage"
    assert experiment.load_spec("seed001_optimisers").claim_metric == "test_success"


def test_a_head_port_in_rays_worker_port_range_is_warned_about():
    from tb3_studies.trial_runners import head_port_warning
    assert head_port_warning("127.0.0.1:6379") is None and head_port_warning("auto") is None
    assert head_port_warning("ray://10.0.0.2:10001") is None and head_port_warning("h:20000") is None
    for address in ("127.0.0.1:10002", "ray://head:15000", "head:19999"):
        warning = head_port_warning(address)
        assert warning and "10002-19999" in warning and "below 10002" in warning, address
    spec = WORKSPACE / "src" / "tb3_studies" / "sweeps" / "tiny.yaml"
    res = subprocess.run([sys.executable, "-m", "tb3_studies.sweep", str(spec), "--address", "127.0.0.1:10007",
                          "--out", "/nonexistent/never-made"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and "sweep: warning: port 10007 is in Ray's default worker port range" in res.stderr


def test_a_trial_another_runner_finished_meanwhile_is_skipped_not_run_again(tmp_path):
    """Two runners share an experiment: one plans a trial while the other still runs it, and claims it once the other
    has finished. The trial process then finds the finished result and leaves it as it is (it used to train and
    evaluate again, resuming, and rewrote result.json with the second attempt's wall time)."""
    trial = Trial(Config("x", "stage_1", "dqn"), 0, tmp_path / "x_s0", episodes=1, save_every=1,
                  validation_goals=2, test_goals=2)
    plan = trial.write_plan()

    def run_trial():
        res = subprocess.run([sys.executable, "-m", "tb3_studies.trial", str(plan)], capture_output=True, text=True,
                             timeout=600)
        return res.returncode, json.loads(res.stdout.strip().splitlines()[-1])

    code, first = run_trial()
    assert code == 0 and first["status"] == "done", first
    before = {p.name: p.read_bytes() for p in trial.root.iterdir() if p.is_file()}
    code, second = run_trial()
    assert code == 0 and second["status"] == "skipped", second
    assert second["result"] == json.loads(before["result.json"])
    assert {p.name: p.read_bytes() for p in trial.root.iterdir() if p.is_file()} == before  # the log too
    assert sweep.describe(trial, second).startswith("x_s0: finished earlier, skipped")


def test_a_fast_trial_trains_with_train_fast_and_a_plan_without_the_field_stays_the_default_one(tmp_path):
    """`fast: true` (sweep or experiment spec) makes each trial train with train.py --fast: its log shows the command
    and the checkpoint's recorded training command has --fast; a trial plan written before the field existed reads
    as fast false, so its finished result still counts."""
    from tb3_studies.trial import _identity, train_step
    trial = Trial(Config("x", "stage_1", "dqn"), 0, tmp_path / "x_s0", episodes=2, save_every=1, fast=True)
    lines = []
    train_step(trial, lines.append)
    assert lines[-1].startswith("train: python -m turtlebot3_dqn.train ") and lines[-1].endswith(" --overwrite")
    assert " --fast " in lines[-1], lines
    meta = json.loads(trial.checkpoint("latest").with_suffix(".json").read_text())
    assert meta["episode"] == 2 and "--fast" in meta["training_command"], meta
    # the same folder planned without --fast: refused, naming the folder, not trained on nor evaluated
    from tb3_studies.trial import TrialFailure
    before = trial.checkpoint("latest").read_bytes()
    slow = Trial(Config("x", "stage_1", "dqn"), 0, tmp_path / "x_s0", episodes=3, save_every=1)
    with pytest.raises(TrialFailure, match=r"holds a training made with --fast, and the plan says fast: false"):
        train_step(slow, lines.append)
    assert trial.checkpoint("latest").read_bytes() == before
    old = {k: v for k, v in Trial(Config("x", "stage_1", "dqn"), 0, tmp_path, episodes=2).to_dict().items()
           if k != "fast"}
    assert _identity(old) == _identity(Trial(Config("x", "stage_1", "dqn"), 0, tmp_path, episodes=2).to_dict())
    assert _identity(old) != _identity(trial.to_dict())


def test_fast_in_a_sweep_or_an_experiment_spec_reaches_every_trial(tmp_path):
    from tb3_studies import experiment
    from tb3_studies.sweep_spec import SpecError, load_sweep_spec
    spec = tmp_path / "s.yaml"
    spec.write_text("presets: [stage_1]\nalgorithms: [dqn]\nseeds: [0]\nepisodes: 1\nfast: true\n")
    assert load_sweep_spec(spec).fast is True
    spec.write_text("presets: [stage_1]\nalgorithms: [dqn]\nseeds: [0]\nepisodes: 1\nfast: 1\n")
    with pytest.raises(SpecError, match=r"fast: must be true or false, got 1"):
        load_sweep_spec(spec)
    exp = tmp_path / "e.yaml"
    text = ("name: x\npaper: p\nclaim: c\nclaim_best: a\npaper_numbers: n\nepisodes: 5\nseeds: [0, 1]\n{}configs:\n"
            "  - {{label: a, preset: stage_1, algorithm: dqn}}\n  - {{label: b, preset: stage_2, algorithm: dqn}}\n")
    exp.write_text(text.format("fast: true\n"))
    trials = experiment.experiment_trials(experiment.load_spec(exp), tmp_path / "work")
    assert len(trials) == 4 and all(t.fast for t in trials)
    exp.write_text(text.format(""))
    assert not any(t.fast for t in experiment.experiment_trials(experiment.load_spec(exp), tmp_path / "work"))
    exp.write_text(text.format("fast: 1\n"))
    with pytest.raises(experiment.ExperimentError, match=r"fast: must be bool, got 1"):
        experiment.load_spec(exp)


def test_fast_refuses_at_the_spec_a_network_the_fast_path_cannot_train(tmp_path):
    """A dueling network with two hidden layers in a head has no fast path: a spec with fast: true is refused when
    it is read, naming the configuration, before any trial starts; its DQN, seed004's dueling network (Table I: one
    hidden layer in each head) and stage 1's dueling D3QN (heads without hidden layers) pass."""
    from tb3_studies import experiment
    from tb3_studies.sweep_spec import SpecError, load_sweep_spec
    deep = tmp_path / "deep_heads.yaml"
    deep.write_text("extends: seed004\nnetwork: {dueling: {value: [64, 32]}}\n")
    spec = tmp_path / "s.yaml"
    spec.write_text(f"presets: [stage_1, {deep}]\nalgorithms: [dqn, dueling_dqn]\nseeds: [0]\nepisodes: 1\n"
                    "fast: true\n")
    with pytest.raises(SpecError, match=r"s.yaml: fast: true, but deep_heads-dueling_dqn \(dueling_dqn on "
                                        r".*deep_heads.yaml\) cannot take the fast path: the fast path supports "
                                        r"dueling heads with no hidden layer or one each, got 2 in the value head "
                                        r"and 1 in the advantage head; leave fast out"):
        load_sweep_spec(spec)
    spec.write_text(f"presets: [stage_1, {deep}]\nalgorithms: [dqn]\nseeds: [0]\nepisodes: 1\nfast: true\n")
    assert len(load_sweep_spec(spec).configs) == 2
    spec.write_text("presets: [stage_1, seed004]\nalgorithms: [d3qn, dueling_dqn]\nseeds: [0]\nepisodes: 1\n"
                    "fast: true\n")
    assert len(load_sweep_spec(spec).configs) == 4
    exp = tmp_path / "e.yaml"
    exp.write_text("name: x\npaper: p\nclaim: c\nclaim_best: a\npaper_numbers: n\nepisodes: 5\nseeds: [0]\n"
                   f"fast: true\nconfigs:\n  - {{label: a, preset: seed004, algorithm: dueling_dqn}}\n"
                   f"  - {{label: b, preset: {deep}, algorithm: dueling_dqn}}\n")
    with pytest.raises(experiment.ExperimentError, match=r"configs\[1\] \(b: dueling_dqn on .*deep_heads.yaml\) "
                                                         r"cannot take the fast path"):
        experiment.load_spec(exp)


def trial_with_other_tests(tmp_path):
    """A finished 1-episode trial tested on 2 goals, on an extra goals file (far_goals.txt) and chained."""
    from tb3_studies.trial import run
    extra = tmp_path / "far_goals.txt"
    extra.write_text("# x y\n1.0 1.0\n-1.0 -1.0\n")
    trial = Trial(Config("x", "stage_1", "dqn"), 0, tmp_path / "x_s0", episodes=1, save_every=1,
                  validation_goals=2, test_goals=2, extra_test_goals=(str(extra),), chained_test=True)
    trial.write_plan()
    return trial, run(trial, log=lambda m: None)


@pytest.mark.gui  # the evaluation report draws its figures with Qt (offscreen)
def test_the_report_writes_an_evaluation_report_for_each_other_test(tmp_path):
    """Beside report/eval/, the sweep report writes the evaluation report (summary, paths, failure maps) of the
    chained test into report/eval_chained/ and of each extra goals file into report/eval_<stem>/."""
    trial, _ = trial_with_other_tests(tmp_path)
    sweep_report.collect([trial], tmp_path / "report", {})
    for folder in ("eval", "eval_far_goals", "eval_chained"):
        summary = (tmp_path / "report" / folder / "summary.md").read_text()
        assert "| x |" in summary and (tmp_path / "report" / folder / "paths.png").is_file(), folder


def test_extra_test_goals_and_the_chained_test_get_their_own_folders_and_seed_level_tables(tmp_path):
    """A trial with extra_test_goals drives its chosen checkpoint to each file's goals too (eval_<stem>/), and with
    chained_test to the test goals one after the other (eval_chained/); the report gets a table for each. A bad or
    doubled file, or a chained_test that is not a boolean, is refused at the spec, naming the field."""
    from tb3_studies.sweep_spec import SpecError, load_sweep_spec
    trial, result = trial_with_other_tests(tmp_path)
    extra = tmp_path / "far_goals.txt"
    chained = result["test"]["chained"]  # the test goals again, one after the other, into eval_chained/
    assert chained["episodes"] == 2 and chained["run"] == str(tmp_path / "x_s0" / "eval_chained"), chained
    run_json = json.loads((tmp_path / "x_s0" / "eval_chained" / "run.json").read_text())
    assert run_json["settings"]["reset_each_episode"] is False, run_json["settings"]
    assert json.loads((tmp_path / "x_s0" / "eval" / "run.json").read_text())["settings"]["reset_each_episode"] is True
    far = result["test"]["extra"]["far_goals"]
    assert far["episodes"] == 2 and far["run"] == str(tmp_path / "x_s0" / "eval_far_goals"), far
    assert (tmp_path / "x_s0" / "eval_far_goals" / "episodes.txt").is_file() and result["test"]["episodes"] == 2
    assert Trial.from_dict(json.loads(trial.plan_path.read_text())) == trial  # the plan round-trips (a tuple)
    ev = sweep_report.Evidence(trials=[trial], results={trial.name: result})
    lines = sweep_report.extra_test_lines(ev)
    assert "Also tested on `far_goals.txt`" in lines[1] and sweep_report.CHAINED in lines
    iqm, reached = sweep_report.seed_level_cells([far["success"]])
    assert lines[lines.index(sweep_report.CHAINED) - 2].startswith(f"| x | 1 | 2 | {iqm} | {reached} | ")
    iqm, reached = sweep_report.seed_level_cells([chained["success"]])
    assert lines[-1].startswith(f"| x | 1 | 2 | {iqm} | {reached} | ")
    specs = sweep_report.other_test_specs(ev)  # each other test gets its own evaluation report beside eval/
    assert {k: [(g.name, g.paths) for g in v] for k, v in specs.items()} == {
        "eval_far_goals": [("x", (tmp_path / "x_s0" / "eval_far_goals",))],
        "eval_chained": [("x", (tmp_path / "x_s0" / "eval_chained",))]}, specs
    spec = tmp_path / "s.yaml"
    base = "presets: [stage_1]\nalgorithms: [dqn]\nseeds: [0]\nepisodes: 1\n"
    spec.write_text(base + f"extra_test_goals: [{extra}]\n")
    assert load_sweep_spec(spec).extra_test_goals == (str(extra),)
    assert load_sweep_spec(spec).chained_test is False
    spec.write_text(base + "chained_test: true\n")
    assert load_sweep_spec(spec).chained_test is True
    spec.write_text(base + "chained_test: yes please\n")
    with pytest.raises(SpecError, match=r"chained_test: must be true or false, got 'yes please'"):
        load_sweep_spec(spec)
    spec.write_text(base + "extra_test_goals: [nowhere.txt]\n")
    with pytest.raises(SpecError, match=r"extra_test_goals\[0\]: .*nowhere.txt"):
        load_sweep_spec(spec)
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "far_goals.txt").write_text(extra.read_text())
    spec.write_text(base + f"extra_test_goals: [{extra}, {tmp_path / 'd' / 'far_goals.txt'}]\n")
    with pytest.raises(SpecError, match="two files share a name"):
        load_sweep_spec(spec)


def test_a_report_shows_paths_inside_the_workspace_relative_to_it():
    """A committed report holds repo-relative paths: a sweep's preset, goals and output folder under the workspace
    are shown relative to it; a preset name and a path outside the workspace as they are."""
    from tb3_studies.trial import shown
    assert shown(WORKSPACE / "training" / "tune" / "stage_4" / "stage_4_tuned.yaml") == \
        "training/tune/stage_4/stage_4_tuned.yaml"
    assert shown(f"{WORKSPACE}/goals_stage_4_free.txt") == "goals_stage_4_free.txt"
    assert shown("stage_4_tuned") == "stage_4_tuned" and shown("/somewhere/else.yaml") == "/somewhere/else.yaml"
