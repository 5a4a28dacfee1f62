"""A paper's comparison in one command: train every configuration x seed, evaluate each on the test goals, report.

    python -m tb3_studies.experiment seed001_optimisers [--jobs 2] [--work DIR] [--report DIR]
    make experiment NAME=seed001_optimisers

An experiment is a YAML file in experiments/ (or a path): name, paper, claim, claim_best (the label the claim says
is best), paper_numbers, episodes, seeds, configs [{label, preset, algorithm, optional episodes (this
configuration's training length, instead of the experiment's)}], optional fast (true: train with train.py
--fast), test_goals (use the first N goals of the task's test goals) and claim_metric (what the claim is about,
`seed_verdict.MEASURES`: test_success, the default of goal tasks; coverage, the default and only choice of wander
tasks; episodes_to_positive_reward).
It is a sweep (sweep.py) with its configurations listed, not a grid, run on the local runner (each trial a process
of its own, `--jobs` at a time; no Ray): every trial (config x seed) trains in process into
WORK/<label>_s<seed>/train and its last checkpoint is evaluated in process (the run folder of tb3_drl.py) on the
test goals, each goal driven from the spawn point (reset_each_episode), into
WORK/<label>_s<seed>/eval (trial.py). A restarted experiment skips finished trials and resumes an interrupted
training from its last checkpoint (and an interrupted evaluation where it stopped); a trial that fails is reported
with its error and does not stop the others. Several runners may share one experiment (e.g. one per core or machine
on a shared disk): each trial claims its folder while it works on it, and leaves claimed ones to their runner;
`--report-only` then gathers everything.

The report (REPORT/report.md, curves.png, eval/) opens with the verdict on the paper's claim, decided across
training seeds (seed_verdict.py: one score per trial, the IQM per configuration and the IQM differences with
bootstrap intervals, P(better); the training seed is the unit), and that section; then (sweep_report.py) per
configuration the reward per episode (the mean over seeds of a moving average, with the range over seeds as a
band), the average max Q, the rewards' range next to the paper's numbers, success on the test goals with a t
interval across seeds, and the grouped comparison of the evaluation package (paired by goal and seed, pooled over
the goals, Holm-adjusted: about these trained models, not the verdict).
"""
from __future__ import annotations

import sys

from turtlebot3_dqn.guard import ctrl_c_exits_130

with ctrl_c_exits_130("experiment", __name__):  # Ctrl-C during torch's and scipy's imports: one line, exit 130
    import argparse
    from dataclasses import dataclass, replace
    from pathlib import Path

    from tb3_studies import seed_verdict as sv
    from tb3_studies.progress import Progress
    from tb3_studies.sweep import SMOKE_EPISODES, SMOKE_GOALS, checked_spec, failures, plan_trials, run_sweep
    from tb3_studies.sweep_report import FLATTEN_SHARE, FLATTEN_WINDOW, body, collect
    from tb3_studies.trial import Config
    from tb3_studies.trial_runners import LocalRunner
    from turtlebot3_dqn.runs.prepare import WORKSPACE
    from turtlebot3_dqn.tasks.preset import load_task, read_yaml_mapping

EXPERIMENT_DIR = Path(__file__).resolve().parents[2] / "experiments"
SAVE_EVERY = 50  # checkpoint interval of an experiment's trainings
TRIAL_TIMEOUT = 12 * 3600.0  # seconds: a trial still running then is stopped and reported failed


class ExperimentError(ValueError):
    pass


@dataclass(frozen=True)
class Spec:
    name: str
    path: Path
    paper: str
    claim: str
    claim_best: str
    paper_numbers: str
    episodes: int
    seeds: tuple
    configs: tuple
    test_goals: int = 0
    test_world: str = ""  # wander experiments: the world of the test episodes (the task's own when empty)
    test_episodes: int = 10  # wander experiments: test episodes per trial
    plateau_reference: int = 0  # the episode where the paper says its training curve flattens (0: none)
    claim_metric: str = sv.TEST_SUCCESS  # seed_verdict.MEASURES: what the claim's verdict compares across seeds
    config_episodes: tuple = ()  # ((label, episodes), ...): configurations trained longer or shorter than `episodes`
    fast: bool = False  # train with train.py --fast (the same rule, about 2.3x the throughput, other bits)

    def episodes_of(self, label: str) -> int:
        return dict(self.config_episodes).get(label, self.episodes)


def load_spec(name_or_path) -> Spec:
    text = str(name_or_path)
    path = Path(text) if text.endswith((".yaml", ".yml")) or "/" in text else EXPERIMENT_DIR / f"{text}.yaml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in EXPERIMENT_DIR.glob("*.yaml")))
        raise ExperimentError(f"no experiment {text!r} ({path} does not exist; known: {known})")
    data = read_yaml_mapping(path, "experiment", ExperimentError)
    fields = {"name": str, "paper": str, "claim": str, "claim_best": str, "paper_numbers": str, "episodes": int,
              "seeds": list, "configs": list, "test_goals": int, "test_world": str, "test_episodes": int,
              "plateau_reference": int, "claim_metric": str, "fast": bool}
    optional = ("test_goals", "test_world", "test_episodes", "plateau_reference", "claim_metric", "fast")
    for k in data:
        if k not in fields:
            raise ExperimentError(f"{path}: {k}: unknown field (fields: {', '.join(fields)})")
    for k, typ in fields.items():
        if k in optional and k not in data:
            continue
        if not isinstance(data.get(k), typ) or (typ is not bool and isinstance(data.get(k), bool)):
            raise ExperimentError(f"{path}: {k}: must be {typ.__name__}, got {data.get(k)!r}")
    if data["episodes"] < 1:
        raise ExperimentError(f"{path}: episodes: must be >= 1, got {data['episodes']!r}")
    if not data["seeds"]:
        raise ExperimentError(f"{path}: seeds: must be a non-empty list of integers >= 0")
    for i, seed in enumerate(data["seeds"]):
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise ExperimentError(f"{path}: seeds[{i}]: must be an integer >= 0, got {seed!r}")
    configs, goal_tasks, config_episodes = [], [], []
    for i, c in enumerate(data["configs"]):
        if not isinstance(c, dict) or not {"label", "preset", "algorithm"} <= set(c) <= \
                {"label", "preset", "algorithm", "episodes"}:
            raise ExperimentError(f"{path}: configs[{i}]: must be {{label, preset, algorithm}} and optionally "
                                  f"episodes, got {c!r}")
        if "episodes" in c:
            if not isinstance(c["episodes"], int) or isinstance(c["episodes"], bool) or c["episodes"] < 1:
                raise ExperimentError(f"{path}: configs[{i}].episodes: must be an integer >= 1, got "
                                      f"{c['episodes']!r}")
            config_episodes.append((str(c["label"]), c["episodes"]))
        try:
            goal_tasks.append(load_task(c["preset"]).has_goal)
        except ValueError as e:
            raise ExperimentError(f"{path}: configs[{i}].preset: {e}") from None
        configs.append(Config(str(c["label"]), str(c["preset"]), str(c["algorithm"])))
    for i, c in enumerate(configs if data.get("fast") else ()):
        refusal = c.fast_refusal()
        if refusal:
            raise ExperimentError(f"{path}: fast: true, but configs[{i}] ({c.label}: {c.algorithm} on {c.preset}) "
                                  f"cannot take the fast path: {refusal}; leave fast out for this experiment")
    labels = [c.label for c in configs]
    if len(set(labels)) != len(labels) or data["claim_best"] not in labels:
        raise ExperimentError(f"{path}: config labels must be unique and claim_best one of them ({labels})")
    return Spec(data["name"], path, data["paper"], data["claim"], data["claim_best"], data["paper_numbers"],
                data["episodes"], tuple(data["seeds"]), tuple(configs), int(data.get("test_goals", 0)),
                str(data.get("test_world", "")), int(data.get("test_episodes", 10)),
                int(data.get("plateau_reference", 0)), checked_claim_metric(path, data, goal_tasks),
                tuple(config_episodes), bool(data.get("fast", False)))


def checked_claim_metric(path: Path, data: dict, goal_tasks: list) -> str:
    """The spec's claim_metric, by default test_success for goal tasks and coverage for wander tasks (one kind of
    task per experiment)."""
    if len(set(goal_tasks)) > 1:
        raise ExperimentError(f"{path}: configs: mixes goal and wander tasks (their tests measure different things)")
    default = sv.TEST_SUCCESS if goal_tasks[0] else sv.COVERAGE
    metric = data.get("claim_metric", default)
    allowed = [m for m in sv.MEASURES if m != (sv.COVERAGE if goal_tasks[0] else sv.TEST_SUCCESS)]
    if metric not in allowed:
        raise ExperimentError(f"{path}: claim_metric: {metric!r} is not one of {', '.join(allowed)} (for "
                              f"{'goal' if goal_tasks[0] else 'wander'} tasks)")
    return metric


def experiment_trials(spec: Spec, work: Path) -> list:
    """The trials of an experiment: every configuration x seed, its last checkpoint evaluated on the test goals."""
    return [t for c in spec.configs
            for t in plan_trials([c], spec.seeds, work, episodes=spec.episodes_of(c.label), save_every=SAVE_EVERY,
                                 select="last", test_goals=spec.test_goals or None, test_world=spec.test_world,
                                 test_episodes=spec.test_episodes, fast=spec.fast)]


def write_report(spec: Spec, trials: list, report: Path, failed: dict) -> Path:
    ev = collect(trials, report, failed)
    claim, secondary = claim_verdict(spec, trials, ev.results)
    test = (f"{spec.test_episodes} test episodes of each trial's last checkpoint in world "
            f"{spec.test_world or 'of the task'}, each from the spawn pose" if ev.wander else
            "the evaluation drives each trial's last checkpoint to every test goal from the spawn point")
    lines = [f"# {spec.name}: {spec.claim}?", "",
             f"Paper: *{spec.paper}*. Its numbers: {spec.paper_numbers}.", "",
             f"Reproduce: `make experiment NAME={spec.name}` ({len(spec.configs)} configurations x "
             f"{len(spec.seeds)} seeds x {episodes_text(spec)}; {test}).", "",
             f"**Verdict: {claim.verdict}**", ""]
    if spec.plateau_reference:
        lines += [plateau_line(spec, ev), ""]
    lines += sv.markdown_lines(claim, secondary) + [""]
    lines += body(ev, failed)
    out = report / "report.md"
    out.write_text("\n".join(lines).rstrip() + "\n")
    return out


def episodes_text(spec: Spec) -> str:
    """'475 episodes', or '475 episodes (long: 2000)' when some configurations train for another length."""
    other = ", ".join(f"{label}: {n}" for label, n in spec.config_episodes if n != spec.episodes)
    return f"{spec.episodes} episodes" + (f" ({other})" if other else "")


def plateau_line(spec: Spec, ev) -> str:
    """The paper's 'the curve flattens after episode N' next to where this experiment's curves flatten."""
    parts = []
    for label, eps in ev.flatten.items():
        found = [e for e in eps if e is not None]
        mean = f"mean {sum(found) / len(found):.0f}" if found else "none"
        parts.append(f"{label}: {', '.join('no rise' if e is None else str(e) for e in eps)} ({mean})")
    return (f"**Plateau:** the paper's curve flattens after episode {spec.plateau_reference}. Here (first episode at "
            f"which the {FLATTEN_WINDOW}-episode moving average of the reward has made {FLATTEN_SHARE:.0%} of its "
            f"rise, per seed): {'; '.join(parts) or 'no training curves'}.")


def claim_verdict(spec: Spec, trials: list, results: dict) -> tuple[sv.Judgement, list[sv.Judgement]]:
    """The claim's verdict across training seeds on the spec's claim_metric (seed_verdict.judge), and, when the
    claim is about training, the test's own measure and the other training measure beside it (shown, not judged)."""
    claim = sv.judge(spec.claim_best, sv.trial_scores(spec.claim_metric, trials, results))
    if spec.claim_metric not in sv.TRAINING_MEASURES:
        return claim, []
    wander = not spec.configs[0].task().has_goal
    others = [sv.COVERAGE if wander else sv.TEST_SUCCESS] + [m for m in sv.TRAINING_MEASURES
                                                             if m != spec.claim_metric]
    return claim, [sv.judge(spec.claim_best, sv.trial_scores(m, trials, results)) for m in others]


def smoke_experiment(spec: Spec) -> Spec:
    """The spec cut to a pipeline check: every configuration, its first seed, SMOKE_EPISODES episodes,
    SMOKE_GOALS test goals (wander: 2 test episodes), named `<name>_smoke` so that it never shares a work folder
    with the real experiment."""
    return replace(spec, name=spec.name + "_smoke", seeds=spec.seeds[:1], episodes=SMOKE_EPISODES,
                   config_episodes=(), test_goals=SMOKE_GOALS, test_episodes=min(spec.test_episodes, 2))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tb3_studies.experiment", description=__doc__.split("\n\n")[0])
    ap.add_argument("name", help="an experiment in experiments/ (e.g. seed001_optimisers) or a .yaml path")
    ap.add_argument("--jobs", type=int, default=2, help="trials run side by side (default 2: one per core)")
    ap.add_argument("--work", help="trial folders (default training/experiments/<name>)")
    ap.add_argument("--report", help="report folder (default <work>/report)")
    ap.add_argument("--report-only", action="store_true", help="write the report from the trials there are")
    ap.add_argument("--smoke", action="store_true",
                    help=f"a pipeline check: every configuration with its first seed, {SMOKE_EPISODES} episodes, "
                         f"{SMOKE_GOALS} test goals, in training/experiments/<name>_smoke")
    a = ap.parse_args(argv)
    spec = checked_spec("experiment", lambda: load_spec(a.name), ExperimentError, a.jobs)
    if spec is None:
        return 2
    if a.smoke:
        spec = smoke_experiment(spec)
    work = Path(a.work).resolve() if a.work else WORKSPACE / "training" / "experiments" / spec.name
    report = Path(a.report) if a.report else work / "report"
    trials = experiment_trials(spec, work)
    print(f"experiment {spec.name}: {len(spec.configs)} configurations x {len(spec.seeds)} seeds, "
          f"{episodes_text(spec)} each, in {work}", flush=True)
    outcomes: dict[str, dict] = {}
    interrupted = False
    if not a.report_only:
        outcomes, interrupted = run_sweep(trials, lambda: LocalRunner(a.jobs), Progress(len(trials)), TRIAL_TIMEOUT)
    if interrupted:
        return 130
    failed = failures(outcomes)
    out = write_report(spec, trials, report, failed)
    print(f"report: {out}")
    print(next(line for line in out.read_text().splitlines() if line.startswith("**Verdict")))
    return 1 if failed else 0


if __name__ == "__main__":
    with ctrl_c_exits_130("experiment", __name__):
        sys.exit(main())
