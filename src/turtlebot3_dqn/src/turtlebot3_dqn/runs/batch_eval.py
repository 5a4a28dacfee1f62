"""Batched in-process evaluation: several models driven to the goals together, in one process (no ROS).

    python -m turtlebot3_dqn.evaluate_batch --models A.pt B.pt --out-root runs/cmp [--labels a b] [--goals ...]

Each model has its own simulator (InProcessBackend), its own run folder (<out-root>/<label>; label: the model file's
stem unless given) and its own forward pass (its agent's greedy_action): every tick, each unfinished run gets one
action. So each folder is byte for byte the one `evaluate` writes for that model alone; a batched matmul over the
networks would round differently and could flip an argmax. What the batch saves is the process: one start of
Python, torch and pybullet for all the models. The options are evaluate's, for every model.

Before anything runs every model is loaded and checked (a bad one is named, and no folder is written), then every
folder opened. SIGINT / SIGTERM stop all the runs with their finished episodes kept (exit 130 / 143); the same
command resumes them.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from turtlebot3_dqn.runs.goal_runner import RunSteps, Summary
from turtlebot3_dqn.runs.inprocess_run import (
    IN_PROCESS_WORLD,
    add_run_flags,
    flag_log,
    in_process_runner,
    in_process_settings,
    options_from_flags,
    run_options,
)
from turtlebot3_dqn.runs.options import OptionError, RunOptions
from turtlebot3_dqn.runs.prepare import (
    PreparedRun,
    RunSetupError,
    close_folders,
    open_run,
    plan_run,
    run_all_guarded,
    write_error,
)

PROG = "evaluate_batch"
PER_MODEL = ("model", "out", "label")  # the options that differ between the runs of a batch


@dataclass
class BatchRun:
    """One model's run in the batch: its folder and, while it runs, its GoalRunner.steps() generator."""
    label: str
    prep: PreparedRun
    steps: RunSteps | None = None
    action: int | None = None  # the action for the state it yielded last (None: not started)
    summary: Summary | None = None


@dataclass
class BatchResult:
    code: int  # 0 done (or stopped by stop_requested), 130 / 143 stopped by SIGINT / SIGTERM
    summaries: dict[str, Summary] = field(default_factory=dict)  # label -> summary of each run that ended
    wall_seconds: float = 0.0


def batch_options(base, models: Sequence[str], out_root: str | Path,
                  labels: Sequence[str] = ()) -> list[tuple[str, RunOptions]]:
    """(label, options) per model: `base`'s options (RunOptions or a dict) with the model, its folder
    <out_root>/<label> and its label. RunSetupError for labels that do not fit (count, duplicates, not a name)."""
    base = run_options(base)
    if not models:
        raise RunSetupError("no models given (--models A.pt B.pt ...)")
    if labels and len(labels) != len(models):
        raise RunSetupError(f"{len(labels)} labels for {len(models)} models: give one label per model, or none "
                            f"(each model's file stem)")
    names = list(labels) or [Path(m).stem for m in models]
    for name in names:
        if not name or name in (".", "..") or "/" in name:
            raise RunSetupError(f"label {name!r} is not a folder name (it names the run folder <out-root>/<label>)")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise RunSetupError(f"label(s) {', '.join(twice)} given to more than one model: each model needs its own "
                            f"run folder (give --labels)")
    root = Path(out_root).expanduser()
    return [(name, dataclasses.replace(base, model=str(model), out=str(root / name), label=name).check())
            for name, model in zip(names, models)]


def prepare_all(runs: Sequence[tuple[str, RunOptions]], seed: int, command: str) -> list[BatchRun]:
    """Check every model first (every problem named, nothing written), then open every folder; a folder that
    refuses closes the ones opened before it (they are left resumable)."""
    plans, errors = [], []
    for label, opts in runs:
        try:
            plans.append((label, plan_run(opts, in_process_settings(seed), command, world_source=IN_PROCESS_WORLD)))
        except RunSetupError as e:
            errors.append(f"{label}: {e}" if opts.model in str(e) else f"{label} ({opts.model}): {e}")
    if errors:
        raise RunSetupError("\n".join(errors) + "\nnothing was run and no run folder written")
    opened: list[BatchRun] = []
    for label, plan in plans:
        try:
            opened.append(BatchRun(label, open_run(plan)))
        except RunSetupError as e:
            close_folders([r.prep for r in opened])
            raise RunSetupError(f"{label}: {e}") from None
    return opened


def run_batch(runs: Sequence[tuple[str, RunOptions]], seed: int = 0,
              log_for: Callable[[str], Callable[[str], None]] = lambda label: print, command: str = "",
              stop_requested: Callable[[], bool] = lambda: False) -> BatchResult:
    """Drive the runs ((label, options), e.g. from batch_options) together; `log_for(label)` is a run's log (the
    stop lines go to log_for("")). RunSetupError before anything runs, or for a run's folder that cannot be
    written (naming it)."""
    t0 = time.monotonic()
    batch = prepare_all(runs, seed, command)
    backends = []
    result = BatchResult(0)

    def body(intr):
        for r in batch:
            backend, runner = in_process_runner(r.prep, seed, log_for(r.label), intr.deferred,
                                                stop_requested=stop_requested)
            backends.append(backend)
            r.steps = runner.steps(r.prep.goals)
        drive_together(batch, intr.check)
        return 0
    try:
        result.code = run_all_guarded([r.prep for r in batch], PROG, log_for(""), body)
    finally:
        for r in batch:
            if r.steps is not None:
                r.steps.close()
        for backend in backends:
            backend.close()
    result.summaries = {r.label: r.summary for r in batch if r.summary is not None}
    result.wall_seconds = time.monotonic() - t0
    return result


def drive_together(batch: Sequence[BatchRun], check: Callable[[], None]) -> None:
    """Each tick: every unfinished run gets the action of its own model for the state it yielded; `check()` (the
    signal flag) between ticks. An error of one run stops all; a write error names that run's folder."""
    active = list(batch)
    while active:
        check()
        still = []
        for r in active:
            assert r.steps is not None
            try:
                state = r.steps.send(r.action)
            except StopIteration as stop:
                r.summary = stop.value
                continue
            except OSError as e:
                raise RunSetupError(f"{r.label}: {write_error(e, r.prep.folder)}") from None
            r.action = r.prep.agent.greedy_action(state)
            still.append(r)
        active = still


def total_line(result: BatchResult, models: int) -> str:
    """The batch's closing line: the runs that ended, their episodes and successes, and the wall time."""
    episodes = sum(s.episodes for s in result.summaries.values())
    ok = sum(s.goals for s in result.summaries.values())
    rate = 100.0 * ok / episodes if episodes else 0.0
    return (f"{PROG}: {len(result.summaries)} of {models} runs ended, {episodes} episodes, {ok} succeeded "
            f"({rate:.1f} %); the batch took {result.wall_seconds:.1f} s of wall time")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--models", nargs="+", required=True, metavar="MODEL.pt", help="checkpoints to evaluate")
    ap.add_argument("--out-root", required=True, help="folder of the run folders: <out-root>/<label> per model")
    ap.add_argument("--labels", nargs="+", default=[], metavar="LABEL",
                    help="one per model: its run folder's name and its label in the evaluation (default: the model "
                         "file's stem)")
    add_run_flags(ap, skip=PER_MODEL)
    a = ap.parse_args(argv)
    command = f"python -m turtlebot3_dqn.{PROG} " + " ".join(sys.argv[1:] if argv is None else argv)
    try:
        runs = batch_options(options_from_flags(a, skip=PER_MODEL), a.models, a.out_root, a.labels)
        result = run_batch(runs, a.seed, lambda label: flag_log(a.quiet, f"{label}: " if label else ""), command)
    except (RunSetupError, OptionError) as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 2
    print(total_line(result, len(runs)), flush=True)
    return result.code


if __name__ == "__main__":
    sys.exit(main())
