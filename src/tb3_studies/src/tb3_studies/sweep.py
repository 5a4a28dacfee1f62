"""Sweeps: a grid of presets x algorithms x preset-field values x seeds, each trial a Ray task.

    python -m tb3_studies.sweep SPEC.yaml [--jobs 2] [--address HOST:PORT | auto] [--out DIR] [--report-only]
    make sweep SPEC=src/tb3_studies/sweeps/lr_stage1.yaml [SWEEP_ARGS="--jobs 2"]

The SPEC format is in sweep_spec.py (and the README, "Sweeps"). Every trial (a configuration x seed) runs in a process
of its own (trial.py): it trains in process into OUT/<label>_s<seed>/train, chooses its checkpoint on the
validation goals by tools/ship_models.py's rule (selection.py), drives it to every test goal from the spawn point
into OUT/<label>_s<seed>/eval and writes result.json. Trials run as Ray tasks, one CPU each: on a local Ray of
`--jobs` CPUs by default, or on a running cluster with `--address` (`--runner local` runs them as plain
subprocesses instead, as `make experiment` does). A restarted sweep skips the finished trials (a valid result.json of
the same plan) and resumes interrupted ones from their last checkpoint; a trial that fails is reported with its error
and its log, the others go on, and the exit code is 1. OUT/report/report.md (with curves.png and eval/) compares the
configurations; `tensorboard --logdir OUT` shows every trial's training curves side by side.
"""
from __future__ import annotations

import sys

from turtlebot3_dqn.guard import ctrl_c_exits_130

with ctrl_c_exits_130("sweep", __name__):  # Ctrl-C during torch's and scipy's imports: one line, exit 130
    import argparse
    import shlex
    import signal
    import threading
    import time
    from collections.abc import Hashable
    from dataclasses import replace
    from pathlib import Path

    from tb3_studies.progress import Progress, minutes
    from tb3_studies.sweep_report import body, collect
    from tb3_studies.sweep_spec import SpecError, SweepSpec, load_sweep_spec
    from tb3_studies.trial import Trial, finished_result, shown
    from tb3_studies.trial_runners import LocalRunner, RayRunner, RunnerError, head_port_warning
    from turtlebot3_dqn.guard import Interrupts

POLL = 5.0  # seconds per wait for a trial to finish (then the progress line is redrawn and timeouts checked)


def plan_trials(configs, seeds, out: Path, **settings) -> list[Trial]:
    """A Trial per configuration x seed, in OUT/<label>_s<seed>; `settings`: Trial's episodes, save_every, ..."""
    return [Trial(c, s, Path(out) / f"{c.label}_s{s}", **settings) for c in configs for s in seeds]


def describe(trial: Trial, outcome: dict) -> str:
    """The line of a finished trial: its name, success on the test goals, its wall time (or what went wrong)."""
    status = outcome["status"]
    if status == "claimed":
        return f"{trial.name}: another runner works on it, left to it"
    if status == "failed":
        return f"{trial.name}: {outcome['error']} (log {outcome.get('log', trial.log_path)})"
    r = outcome["result"]
    x, c, v = r["test"], r["checkpoint"], r.get("validation")
    success = (f"test coverage {100 * x['coverage']:.1f} %, collision-free {100 * x['success']:.1f} % of "
               f"{x['episodes']} episodes" if x.get("objective") == "wander" else
               f"test success {100 * x['success']:.1f} % ({x['goals']}/{x['episodes']} goals)")
    if status == "skipped":
        return f"{trial.name}: finished earlier, skipped ({success})"
    chosen = f"checkpoint {c['episode']}" + (f" (validation {100 * v['success']:.1f} %)" if v else " (the last)")
    return f"{trial.name}: {success}, {chosen}, {outcome.get('wall_seconds', r['wall_seconds']):.0f} s"


def skip_finished(trials: list, progress: Progress) -> tuple[dict, list]:
    """({name: outcome} of the trials finished earlier (a valid result.json of the same plan), the others)."""
    outcomes, todo = {}, []
    for t in trials:
        result = finished_result(t)
        if result is None:
            todo.append(t)
            continue
        outcomes[t.name] = {"name": t.name, "status": "skipped", "result": result}
        progress.trial(describe(t, outcomes[t.name]))
    return outcomes, todo


def run_trials(trials: list, runner, progress: Progress, trial_timeout: float, poll: float = POLL,
               check=lambda: None) -> dict:
    """Run the trials on `runner`, keeping `runner.capacity` submitted; returns {name: outcome}.

    Every wait lasts at most `poll` seconds, after which the progress line says which trials it waits for; a trial
    running longer than `trial_timeout` seconds is cancelled and reported failed."""
    outcomes: dict[str, dict] = {}
    queue = list(trials)
    running: dict[Hashable, tuple[Trial, float]] = {}  # the runner's handle -> (trial, submitted at)
    while queue or running:
        check()  # raises (KeyboardInterrupt) once a SIGINT came
        while queue and len(running) < runner.capacity:
            t = queue.pop(0)
            running[runner.submit(t)] = (t, time.monotonic())
        for handle, outcome in runner.wait(timeout=poll):
            t, _started = running.pop(handle)
            outcomes[t.name] = outcome
            progress.trial(describe(t, outcome))
        now = time.monotonic()
        for handle, (t, started) in list(running.items()):
            if now - started > trial_timeout:
                runner.cancel(handle)
                del running[handle]
                outcomes[t.name] = {"name": t.name, "status": "failed", "log": str(t.log_path),
                                    "error": f"timed out: still running after {minutes(trial_timeout)} "
                                             f"(trial_timeout_minutes); run again to resume it"}
                progress.trial(describe(t, outcomes[t.name]))
        progress.waiting({t.name: now - started for t, started in running.values()})
    return outcomes


def failures(outcomes: dict) -> dict:
    return {name: o["error"] for name, o in outcomes.items() if o["status"] == "failed"}


def make_runner(kind: str, jobs: int, address: str | None, out: Path, log):
    if kind == "local":
        return LocalRunner(jobs)
    return RayRunner(jobs, address, out, log=log)


def run_sweep(trials: list, runner_of, progress: Progress, trial_timeout: float) -> tuple[dict, bool]:
    """(outcomes, interrupted): skip the finished trials, run the others on `runner_of()` (made only when there are
    any), and always close the runner (and a Ray it started)."""
    outcomes, todo = skip_finished(trials, progress)
    if not todo:
        progress.close()
        return outcomes, False
    runner = runner_of()
    progress.note(f"running {len(todo)} trials on {runner.where}")
    try:
        # the signal is kept as a flag too (Interrupts): a KeyboardInterrupt that lands in library code which swallows
        # it (a subprocess poll, a print) still stops the sweep at its next wait
        if threading.current_thread() is threading.main_thread():
            with Interrupts((signal.SIGINT,)) as intr:
                outcomes.update(run_trials(todo, runner, progress, trial_timeout, check=intr.check))
        else:
            outcomes.update(run_trials(todo, runner, progress, trial_timeout))
        return outcomes, False
    except KeyboardInterrupt:
        progress.note("interrupted: stopping the running trials; run the same command again to resume them")
        return outcomes, True
    finally:
        runner.close()
        progress.close()


# ---- report -------------------------------------------------------------------------------------------------------
def write_report(spec, trials: list, report: Path, failed: dict, command: str) -> Path:
    ev = collect(trials, report, failed)
    grid = spec.grid
    sets = "; ".join(f"`{k}` in {v}" for k, v in grid["set"].items()) or "none"
    if spec.select == "validation":
        vg = spec.validation_goals
        vg = shown(vg) if isinstance(vg, str) else f"{vg} goals of the task's respawn sampler, seed 1"
        chosen = (f"the checkpoint (every {spec.save_every} episodes and the last) with the best success on the "
                  f"validation goals ({vg}; then fewer collisions, then the earlier episode: tools/ship_models.py's "
                  f"rule)")
    else:
        chosen = "the last checkpoint"
    tg = spec.test_goals
    test = shown(tg) if isinstance(tg, str) else (f"the first {tg} of the task's test goals" if tg else
                                           "the task's test goals")
    presets = ", ".join(map(shown, grid["presets"]))
    lines = [f"# Sweep {spec.name}", "",
             f"{len(spec.configs)} configurations x {len(spec.seeds)} seeds ({', '.join(map(str, spec.seeds))}) x "
             f"{spec.episodes} episodes = {len(trials)} trials, from `{shown(spec.path)}`. Grid: presets "
             f"{presets}; algorithms {', '.join(grid['algorithms'])}; preset fields: {sets}.", "",
             f"Each trial trains in process, evaluates {chosen} on {test}, every goal from the spawn point.", "",
             f"Reproduce (or resume): `{command}`. Training curves: `tensorboard --logdir {shown(spec.out)}`.", "",
             "## Configurations", "", "| config | preset | algorithm | preset fields set (train.py --set) |",
             "|---|---|---|---|"]
    for c in spec.configs:
        overrides = ", ".join(f"`{k}={v}`" for k, v in c.overrides) or "-"
        lines.append(f"| {c.label} | {shown(c.preset)} | {c.algorithm} | {overrides} |")
    lines += [""] + body(ev, failed)
    out = report / "report.md"
    out.write_text("\n".join(lines).rstrip() + "\n")
    return out


def checked_spec(prog: str, load, error: type[Exception], jobs: int):
    """The spec `load()` reads, or None after one line on stderr (`prog: ...`): the spec's `error`, or --jobs < 1
    (the first checks of `sweep` and `experiment`)."""
    try:
        spec = load()
    except error as e:
        print(f"{prog}: {e}", file=sys.stderr)
        return None
    if jobs < 1:
        print(f"{prog}: --jobs must be >= 1", file=sys.stderr)
        return None
    return spec


SMOKE_EPISODES, SMOKE_GOALS = 3, 3  # --smoke: a pipeline check, minutes not hours


def smoke_sweep(spec: SweepSpec) -> SweepSpec:
    """The spec cut to a pipeline check: every grid point, its first seed, SMOKE_EPISODES episodes, SMOKE_GOALS
    validation and test goals, in `<out>_smoke` (never the real sweep's folder)."""
    return replace(spec, seeds=spec.seeds[:1], episodes=SMOKE_EPISODES, save_every=1,
                   validation_goals=SMOKE_GOALS, test_goals=SMOKE_GOALS,
                   out=spec.out.with_name(spec.out.name + "_smoke"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tb3_studies.sweep", description=__doc__.split("\n\n")[0])
    ap.add_argument("spec", help="the sweep's SPEC.yaml")
    ap.add_argument("--jobs", type=int, default=2, help="trials side by side on a local Ray (default 2: one per core)")
    ap.add_argument("--address", help="join a running Ray cluster (HOST:PORT, or auto) instead of starting one")
    ap.add_argument("--runner", choices=("ray", "local"), default="ray",
                    help="ray (default): Ray tasks; local: plain subprocesses, --jobs at a time")
    ap.add_argument("--out", help="output folder (default: the spec's out)")
    ap.add_argument("--report-only", action="store_true", help="write the report from the trials there are")
    ap.add_argument("--smoke", action="store_true",
                    help=f"a pipeline check: every grid point with its first seed, {SMOKE_EPISODES} episodes, "
                         f"{SMOKE_GOALS} validation and test goals, in <out>_smoke")
    a = ap.parse_args(argv)
    spec = checked_spec("sweep", lambda: load_sweep_spec(a.spec), SpecError, a.jobs)
    if spec is None:
        return 2
    if a.smoke:
        spec = smoke_sweep(spec)
    if a.address and a.runner == "local":
        print("sweep: --address joins a Ray cluster; it does not go with --runner local", file=sys.stderr)
        return 2
    if a.address and (warning := head_port_warning(a.address)):
        print(f"sweep: warning: {warning}", file=sys.stderr)
    if a.out:
        spec = replace(spec, out=Path(a.out).resolve())
    out = spec.out
    trials = plan_trials(spec.configs, spec.seeds, out, episodes=spec.episodes, save_every=spec.save_every,
                         select=spec.select, validation_goals=spec.validation_goals, test_goals=spec.test_goals,
                         fast=spec.fast, extra_test_goals=spec.extra_test_goals,
                         chained_test=spec.chained_test)
    command = "python -m tb3_studies.sweep " + shlex.join(sys.argv[1:] if argv is None else list(argv))
    print(f"sweep {spec.name}: {len(spec.configs)} configurations x {len(spec.seeds)} seeds = {len(trials)} trials, "
          f"{spec.episodes} episodes each, in {out}", flush=True)
    outcomes: dict[str, dict] = {}
    interrupted = False
    if not a.report_only:
        progress = Progress(len(trials))
        runner_of = lambda: make_runner(a.runner, a.jobs, a.address, out, progress.note)  # noqa: E731
        try:
            outcomes, interrupted = run_sweep(trials, runner_of, progress, spec.trial_timeout)
        except RunnerError as e:
            print(f"sweep: {e}", file=sys.stderr)
            return 2
    if interrupted:
        return 130
    failed = failures(outcomes)
    report = write_report(spec, trials, out / "report", failed, command)
    done = sum(o["status"] in ("done", "skipped") for o in outcomes.values())
    print(f"report: {report}" + (f" ({done} of {len(trials)} trials finished, {len(failed)} failed)" if outcomes
                                 else ""), flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    with ctrl_c_exits_130("sweep", __name__):
        sys.exit(main())
