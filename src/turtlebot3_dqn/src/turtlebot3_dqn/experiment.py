"""A paper's comparison in one command: train every configuration x seed, evaluate each on the test goals, report.

    python -m turtlebot3_dqn.experiment seed001_optimisers [--jobs 2] [--work DIR] [--report DIR]
    make experiment NAME=seed001_optimisers

An experiment is a YAML file in experiments/ (or a path): name, paper, claim, claim_best (the label the claim says
is best), paper_numbers, episodes, seeds, configs [{label, preset, algorithm}], optional test_goals (use the first
N goals of the task's test goals). Every trial (config x seed) trains in its own process
(`python -m turtlebot3_dqn.train`) into WORK/<label>_s<seed>/train and is evaluated in process (the run folder of
tb3_drl.py) on the test goals from its last checkpoint, each goal driven from the spawn point
(reset_each_episode), into WORK/<label>_s<seed>/eval. A restarted experiment skips finished trials and resumes an
interrupted training from its last checkpoint (and an interrupted evaluation where it stopped); a trial that fails
is reported with its error and does not stop the others. Several runners may share one experiment (e.g. one per
core or machine on a shared disk): each claims a trial's folder while it works on it, and leaves claimed ones to
their runner; `--report-only` then gathers everything.

The report (REPORT/report.md, curves.png, eval/) gives, per configuration: the reward per episode (the mean over
seeds of a moving average, with the range over seeds as a band), the average max Q, the rewards' range next to the
paper's numbers, and success on the test goals with a t interval across seeds; then the grouped comparison of the
evaluation package (paired by goal and seed, Holm-adjusted) and whether the paper's claim holds.
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from .drl_run import WORKSPACE
from .goals import format_goals, load_goals
from .guard import FolderLock, GuardError
from .task import load_task

EXPERIMENT_DIR = WORKSPACE / "experiments"
WINDOW = 20  # episodes in the curves' moving average
FINAL = 50  # episodes in the "final reward" window


class ExperimentError(ValueError):
    pass


@dataclass(frozen=True)
class Config:
    label: str
    preset: str
    algorithm: str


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


def load_spec(name_or_path) -> Spec:
    text = str(name_or_path)
    path = Path(text) if text.endswith((".yaml", ".yml")) or "/" in text else EXPERIMENT_DIR / f"{text}.yaml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in EXPERIMENT_DIR.glob("*.yaml")))
        raise ExperimentError(f"no experiment {text!r} ({path} does not exist; known: {known})")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise ExperimentError(f"{path}: not valid YAML: {' '.join(str(e).split())}") from None
    if not isinstance(data, dict):
        raise ExperimentError(f"{path}: an experiment is a YAML mapping")
    fields = {"name": str, "paper": str, "claim": str, "claim_best": str, "paper_numbers": str, "episodes": int,
              "seeds": list, "configs": list, "test_goals": int}
    for k in data:
        if k not in fields:
            raise ExperimentError(f"{path}: {k}: unknown field (fields: {', '.join(fields)})")
    for k, typ in fields.items():
        if k == "test_goals" and k not in data:
            continue
        if not isinstance(data.get(k), typ) or isinstance(data.get(k), bool):
            raise ExperimentError(f"{path}: {k}: must be {typ.__name__}, got {data.get(k)!r}")
    if data["episodes"] < 1 or not data["seeds"] or not all(isinstance(s, int) for s in data["seeds"]):
        raise ExperimentError(f"{path}: episodes must be >= 1 and seeds a list of integers")
    configs = []
    for i, c in enumerate(data["configs"]):
        if not isinstance(c, dict) or set(c) != {"label", "preset", "algorithm"}:
            raise ExperimentError(f"{path}: configs[{i}]: must be {{label, preset, algorithm}}, got {c!r}")
        try:
            load_task(c["preset"])
        except ValueError as e:
            raise ExperimentError(f"{path}: configs[{i}].preset: {e}") from None
        configs.append(Config(str(c["label"]), str(c["preset"]), str(c["algorithm"])))
    labels = [c.label for c in configs]
    if len(set(labels)) != len(labels) or data["claim_best"] not in labels:
        raise ExperimentError(f"{path}: config labels must be unique and claim_best one of them ({labels})")
    return Spec(data["name"], path, data["paper"], data["claim"], data["claim_best"], data["paper_numbers"],
                data["episodes"], tuple(data["seeds"]), tuple(configs), int(data.get("test_goals", 0)))


# ---- trials -----------------------------------------------------------------------------------------------------
@dataclass
class Trial:
    config: Config
    seed: int
    root: Path

    @property
    def name(self) -> str:
        return f"{self.config.label}_s{self.seed}"

    @property
    def train_dir(self) -> Path:
        return self.root / "train"

    @property
    def eval_dir(self) -> Path:
        return self.root / "eval"

    def checkpoint(self, episode) -> Path:
        return self.train_dir / f"{load_task(self.config.preset).checkpoint_prefix}_{episode}.pt"

    def trained_to(self) -> int:
        js = self.checkpoint("latest").with_suffix(".json")
        try:
            return int(json.loads(js.read_text())["episode"])
        except (OSError, ValueError, KeyError):
            return 0


def python() -> str:
    return sys.executable


def train_command(t: Trial, episodes: int) -> list[str]:
    cmd = [python(), "-m", "turtlebot3_dqn.train", "--preset", t.config.preset, "--algo", t.config.algorithm,
           "--seed", str(t.seed), "--episodes", str(episodes), "--save-dir", str(t.train_dir), "--save-every", "50",
           "--quiet"]
    if t.trained_to():
        cmd += ["--resume", str(t.checkpoint("latest"))]
    return cmd


def eval_command(t: Trial, episodes: int, goals: Path | None) -> list[str]:
    cmd = [python(), "-m", "turtlebot3_dqn.evaluate", "--model", str(t.checkpoint(episodes)), "--out",
           str(t.eval_dir), "--reset-each-episode", "--quiet", "--label", t.config.label]
    return cmd + (["--goals", str(goals)] if goals else [])


def eval_done(t: Trial, n_goals: int) -> bool:
    try:
        lines = [x for x in (t.eval_dir / "episodes.txt").read_text().splitlines() if x and not x.startswith("#")]
    except OSError:
        return False
    return len(lines) >= n_goals


def run_trials(spec: Spec, work: Path, jobs: int, log=print) -> dict:
    """Train and evaluate every trial, `jobs` processes at a time; returns {trial name: error or None}."""
    trials = [Trial(c, s, work / f"{c.label}_s{s}") for c in spec.configs for s in spec.seeds]
    queue, running, errors, done = list(trials), {}, {}, 0
    t_start = time.monotonic()

    def next_step(t: Trial):
        if t.trained_to() < spec.episodes:
            return "train", train_command(t, spec.episodes)
        goals = test_goals_file(spec, work, t.config.preset)
        if not eval_done(t, len(load_goals(goals))):
            return "evaluate", eval_command(t, spec.episodes, goals)
        return None, None

    claims = {}  # trial name -> FolderLock on its folder while this runner works on it
    while queue or running:
        while queue and len(running) < jobs:
            t = queue.pop(0)
            stage, cmd = next_step(t)
            if stage is None:
                done += 1
                errors.setdefault(t.name, None)
                log(f"[{done}/{len(trials)}] {t.name}: finished earlier, skipped")
                continue
            if t.name not in claims:
                t.root.mkdir(parents=True, exist_ok=True)
                try:
                    claims[t.name] = FolderLock(t.root, "trial")
                except GuardError:
                    done += 1
                    log(f"[{done}/{len(trials)}] {t.name}: another runner works on it, left to it")
                    continue
            logf = open(t.root / f"{stage}.log", "a")
            running[t.name] = (t, stage, subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT, cwd=WORKSPACE),
                               logf)
        time.sleep(0.5)
        for name, (t, stage, proc, logf) in list(running.items()):
            if proc.poll() is None:
                continue
            logf.close()
            del running[name]
            if proc.returncode != 0:
                claims.pop(name).release()
                tail = (t.root / f"{stage}.log").read_text().strip().splitlines()[-1:] or ["(no output)"]
                errors[name] = f"{stage} failed (exit {proc.returncode}): {tail[0]}"
                done += 1
                log(f"[{done}/{len(trials)}] {name}: {errors[name]} (log {t.root / f'{stage}.log'})")
                continue
            if stage == "train":
                queue.insert(0, t)  # now evaluate it
                continue
            claims.pop(name).release()
            done += 1
            errors[name] = None
            log(f"[{done}/{len(trials)}] {name}: trained to episode {t.trained_to()} and evaluated "
                f"({time.monotonic() - t_start:.0f} s so far)")
    return errors


def test_goals_file(spec: Spec, work: Path, preset: str) -> Path:
    """The task's test goals (or their first spec.test_goals), as the goals file its trials are evaluated on."""
    task = load_task(preset)
    src = WORKSPACE / task.goals.test_file
    if not spec.test_goals:
        return src
    out = work / f"test_goals_{Path(task.goals.test_file).stem}.txt"
    text = format_goals(load_goals(src)[:spec.test_goals], f"the first {spec.test_goals} goals of {task.goals.test_file}")
    if not out.is_file() or out.read_text() != text:
        work.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
    return out


# ---- report -----------------------------------------------------------------------------------------------------
def t_interval(values) -> tuple[float, float, float]:
    """Mean and 95 % Student-t interval (nan for fewer than 2 values)."""
    from tb3_eval_gui.stats import describe
    s = describe(np.asarray(values, dtype=float))
    return s.mean, s.ci_low, s.ci_high


def write_report(spec: Spec, work: Path, report: Path, errors: dict) -> Path:
    from tb3_eval_gui.groups import GroupSpec, load_groups
    from tb3_eval_gui.report import write_report as write_eval_report
    from tb3_eval_gui.seedstats import aggregate_group, compare_all_groups
    from .curves import draw_bands, read_training_csv
    report.mkdir(parents=True, exist_ok=True)
    curves, rows, specs = {}, [], []
    for c in spec.configs:
        trials = [Trial(c, s, work / f"{c.label}_s{s}") for s in spec.seeds]
        ok = [t for t in trials if errors.get(t.name) is None and (t.train_dir / "training.csv").is_file()]
        cols = [read_training_csv(t.train_dir / "training.csv") for t in ok]
        if not cols:
            continue
        curves[c.label] = cols
        final = [float(np.mean(x["score"][-FINAL:])) for x in cols]
        qs = [float(np.mean(x["max_q"][-FINAL:])) for x in cols]
        rows.append((c, len(cols), t_interval(final), float(min(x["score"].min() for x in cols)),
                     float(max(x["score"].max() for x in cols)), t_interval(qs)))
        evals = [t.eval_dir for t in ok if (t.eval_dir / "episodes.txt").is_file()]
        if evals:
            specs.append(GroupSpec(c.label, tuple(evals)))
    png = draw_bands(curves, report / "curves.png", WINDOW) if curves else None
    groups, group_errors = load_groups(specs) if specs else ([], [])
    aggs = {g.name: aggregate_group(g, "all") for g in groups}
    comps = compare_all_groups(groups) if len(groups) > 1 else []
    if groups:
        import io
        write_eval_report(report / "eval", [f"{g.name}={','.join(str(p) for p in g.paths)}" for g in specs],
                          log=io.StringIO())
    verdict = claim_verdict(spec, aggs, comps)
    lines = [f"# {spec.name}: {spec.claim}?", "",
             f"Paper: *{spec.paper}*. Its numbers: {spec.paper_numbers}.", "",
             f"Reproduce: `make experiment NAME={spec.name}` ({len(spec.configs)} configurations x "
             f"{len(spec.seeds)} seeds x {spec.episodes} episodes; the evaluation drives each trial's last checkpoint "
             f"to every test goal from the spawn point).", "",
             f"**Verdict: {verdict}**", "",
             "## Training (in process, lockstep)", "",
             f"| config | preset | algorithm | seeds | reward, last {FINAL} episodes (mean, 95 % CI across seeds) | "
             f"reward range (min .. max) | average max Q, last {FINAL} episodes |",
             "|---|---|---|---|---|---|---|"]
    for c, n, (m, lo, hi), rmin, rmax, (qm, qlo, qhi) in rows:
        lines.append(f"| {c.label} | {c.preset} | {c.algorithm} | {n} | {m:.1f} [{lo:.1f}, {hi:.1f}] | "
                     f"{rmin:.0f} .. {rmax:.0f} | {qm:.2f} [{qlo:.2f}, {qhi:.2f}] |")
    lines += ["", f"![reward per episode, average max Q and goals per attempt, mean over seeds with the range over "
                  f"seeds as a band (moving average over {WINDOW} episodes)](curves.png)" if png else "", "",
              "## Test goals (tb3_drl run folders, in process)", "",
              "| config | runs | episodes | success, mean over seeds (95 % CI across seeds) | pooled success "
              "(Wilson 95 %) | collisions | timeouts |", "|---|---|---|---|---|---|---|"]
    for name, a in aggs.items():
        s, p = a.success_seeds, a.success
        lines.append(f"| {name} | {a.runs} | {a.episodes} | {100 * s.mean:.1f} % [{100 * s.ci_low:.1f}, "
                     f"{100 * s.ci_high:.1f}] | {100 * p.rate:.1f} % [{100 * p.ci_low:.1f}, {100 * p.ci_high:.1f}] | "
                     f"{a.collisions} | {a.timeouts} |")
    if comps:
        lines += ["", "Success differences (a - b; mean over seeds of the per-seed difference, t interval across "
                      "seeds; exact McNemar on all goal pairs, Holm-adjusted over the whole comparison):", "",
                  "| a | b | difference | 95 % CI | Holm p | better |", "|---|---|---|---|---|---|"]
        for cmp in comps:
            e = cmp.effect("success_rate")
            lines.append(f"| {cmp.a} | {cmp.b} | {100 * e.mean:+.1f} pp | [{100 * e.ci_low:+.1f}, "
                         f"{100 * e.ci_high:+.1f}] | {e.p_holm:.3g} | {e.better or 'neither'} |")
        lines += ["", "Path length, curvature and travel time of the reached goals: eval/summary.md."]
    failed = {k: v for k, v in errors.items() if v}
    if failed or group_errors:
        lines += ["", "## Trials that failed", ""] + [f"- {k}: {v}" for k, v in failed.items()] + \
                 [f"- {e}" for e in group_errors]
    out = report / "report.md"
    out.write_text("\n".join(lines).rstrip() + "\n")
    return out


def claim_verdict(spec: Spec, aggs: dict, comps: list) -> str:
    """`holds` when the claimed configuration is better on test success than every other (the pooled paired test
    significant after Holm and the difference above the practical threshold); `refuted` when another one is better
    than it; else not shown. Either way it says when the interval across seeds still includes no difference."""
    best = spec.claim_best
    if best not in aggs or len(aggs) < 2:
        return "not tested (the claimed configuration has no evaluated trial)"
    wins, losses, wide = [], [], []
    for cmp in comps:
        if best not in (cmp.a, cmp.b):
            continue
        other = cmp.b if cmp.a == best else cmp.a
        e = cmp.effect("success_rate")
        if e.better in (best, other):
            (wins if e.better == best else losses).append(other)
            if not (e.ci_low > 0 or e.ci_high < 0):  # the interval across seeds includes no difference
                wide.append(other)
    rates = ", ".join(f"{k} {100 * a.success_seeds.mean:.1f} %" for k, a in aggs.items())
    caveat = (f"; but the 95 % interval across seeds includes no difference for {', '.join(wide)}, so this holds for "
              f"these trained models on these goals, not yet for the method in general" if wide else "")
    if losses:
        return f"refuted: {', '.join(losses)} beat {best} on test-goal success ({rates}){caveat}"
    if len(wins) == len(aggs) - 1:
        return f"holds: {best} beats every other configuration on test-goal success ({rates}){caveat}"
    return (f"not shown: {best} is not better than {', '.join(k for k in aggs if k != best and k not in wins)} "
            f"beyond seed noise on test-goal success ({rates})")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m turtlebot3_dqn.experiment", description=__doc__.split("\n\n")[0])
    ap.add_argument("name", help="an experiment in experiments/ (e.g. seed001_optimisers) or a .yaml path")
    ap.add_argument("--jobs", type=int, default=2, help="trials run side by side (default 2: one per core)")
    ap.add_argument("--work", help="trial folders (default training/experiments/<name>)")
    ap.add_argument("--report", help="report folder (default <work>/report)")
    ap.add_argument("--report-only", action="store_true", help="write the report from the trials there are")
    a = ap.parse_args(argv)
    try:
        spec = load_spec(a.name)
    except ExperimentError as e:
        print(f"experiment: {e}", file=sys.stderr)
        return 2
    if a.jobs < 1:
        print("experiment: --jobs must be >= 1", file=sys.stderr)
        return 2
    work = Path(a.work) if a.work else WORKSPACE / "training" / "experiments" / spec.name
    report = Path(a.report) if a.report else work / "report"
    print(f"experiment {spec.name}: {len(spec.configs)} configurations x {len(spec.seeds)} seeds, "
          f"{spec.episodes} episodes each, in {work}", flush=True)
    errors = {} if a.report_only else run_trials(spec, work, a.jobs, log=lambda m: print(m, flush=True))
    out = write_report(spec, work, report, errors)
    print(f"report: {out}")
    print(next(line for line in out.read_text().splitlines() if line.startswith("**Verdict")))
    return 1 if any(errors.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
