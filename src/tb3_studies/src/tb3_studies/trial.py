"""One trial (a configuration x seed) of a sweep or an experiment, run in this process: train, choose a checkpoint,
evaluate it on the test goals, write result.json.

    python -m tb3_studies.trial TRIAL_FOLDER/trial.json    (the local runner's process; prints its outcome)
    outcome = execute(trial)                                    (a Ray task's body)

The trial's folder: trial.json (its plan), trial.log (everything the trial printed, every attempt appended),
train/ (train.py's save dir: checkpoints, training.csv, TensorBoard event files, selection.json),
validation_goals.txt and test_goals.txt (when made from the task), eval/ (the run folder of the chosen checkpoint
on the test goals) and result.json, written last: a trial is finished when it holds a valid result of the same plan.

Each step resumes what an interrupted attempt left: training goes on from the last checkpoint (train.py --resume);
the choice is `validation` (selection.choose_checkpoint on the validation goals: the rule of tools/ship_models.py,
its results cached) or `last`; the evaluation drives every test goal from the spawn point and resumes its run
folder. The process claims the folder (guard.FolderLock) while it works, so two runners never run one trial.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import socket
import sys
import time
import traceback
from dataclasses import MISSING, asdict, dataclass, fields
from pathlib import Path
from typing import Any

from tb3_eval_gui.wanderstats import wander_rows
from tb3_sim_bullet.atomicfile import atomic_write
from turtlebot3_dqn import train as train_cli
from turtlebot3_dqn.guard import FolderLock, GuardError
from turtlebot3_dqn.runs.folder import read_episodes, sha256_of
from turtlebot3_dqn.runs.prepare import WORKSPACE, RunSetupError
from turtlebot3_dqn.runs.selection import SelectionError, choose_checkpoint
from turtlebot3_dqn.tasks.goals import format_goals, generate_goals, load_goals
from turtlebot3_dqn.tasks.preset import Task, TaskError, load_task

RESULT_FORMAT = "tb3-trial-result/1"
SELECT_MODES = ("validation", "last")
DEFAULT_VALIDATION_GOALS = 40  # tools/ship_models.py's --val-goals
VALIDATION_SEED = 1  # the respawn sampler's seed for validation goals (goals.txt is seed 0: the test set)


def shown(path) -> str:
    """A path as the reports and logs show it: relative to the workspace when inside it (a committed report then
    holds repo-relative paths); a preset name or a path outside stays as it is."""
    text = str(path)
    if "/" not in text:
        return text
    try:
        return str(Path(text).resolve().relative_to(WORKSPACE))
    except ValueError:
        return text


@dataclass(frozen=True)
class Config:
    """What is trained: a preset with train.py's --set overrides ((dotted field, value), ...), and an algorithm."""
    label: str
    preset: str
    algorithm: str
    overrides: tuple = ()

    def set_args(self) -> list[str]:
        """The overrides as train.py arguments (a value in JSON, which --set reads as YAML)."""
        return [a for key, value in self.overrides for a in ("--set", f"{key}={json.dumps(value)}")]

    def task(self) -> Task:
        """The trial's Task: resolved here, where the plan's preset name comes in."""
        return load_task(self.preset, dict(self.overrides) or None)

    def fast_refusal(self) -> str | None:
        """Why train.py --fast cannot train this configuration (None: it can)."""
        from turtlebot3_dqn.learning.batched_q import fast_path_refusal
        return fast_path_refusal(self.task(), self.algorithm)

    @classmethod
    def from_dict(cls, d: dict) -> Config:
        """From a plan's JSON (overrides as [key, value] lists)."""
        c = dict(d)
        c["overrides"] = tuple((k, v) for k, v in c.get("overrides", ()))
        return cls(**c)


def plan_dict(plan) -> dict:
    """A plan dataclass (a Trial, a search point) holding `config` and `root`, as plain JSON values."""
    d = asdict(plan)
    d["root"] = str(plan.root)
    d["config"]["overrides"] = [list(kv) for kv in plan.config.overrides]
    return json.loads(json.dumps(d))


def write_plan_file(root: Path, path: Path, plan: dict) -> Path:
    """`plan` as JSON at `path` in `root` (made), rewritten only when it changed."""
    root.mkdir(parents=True, exist_ok=True)
    text = json.dumps(plan, indent=2) + "\n"
    if not path.is_file() or path.read_text() != text:
        atomic_write(path, text, fsync=False)
    return path


@dataclass(frozen=True)
class Trial:
    config: Config
    seed: int
    root: Path
    episodes: int
    save_every: int = 50
    select: str = "last"  # validation | last
    validation_goals: int | str = DEFAULT_VALIDATION_GOALS  # N goals of the task's respawn sampler, or a goals file
    test_goals: int | str | None = None  # None: the task's test goals; N: their first N; or a goals file
    test_world: str = ""  # wander tasks: the world of the test episodes ("": the task's own)
    test_episodes: int = 10  # wander tasks: test episodes, each from the spawn pose, the task's step limit long
    fast: bool = False  # train with train.py --fast (the same rule, 2.3x the throughput, other bits)
    extra_test_goals: tuple = ()  # goals files the chosen checkpoint is also tested on, each into eval_<stem>/
    chained_test: bool = False  # also drive the test goals one after the other (eval_chained/): see evaluate_step

    @property
    def name(self) -> str:
        return f"{self.config.label}_s{self.seed}"

    @property
    def train_dir(self) -> Path:
        return self.root / "train"

    @property
    def eval_dir(self) -> Path:
        return self.root / "eval"

    @property
    def chained_dir(self) -> Path:
        """The run folder of the chained test (chained_test): the test goals one after the other."""
        return self.root / "eval_chained"

    @property
    def log_path(self) -> Path:
        return self.root / "trial.log"

    @property
    def plan_path(self) -> Path:
        return self.root / "trial.json"

    @property
    def result_path(self) -> Path:
        return self.root / "result.json"

    @property
    def checkpoint_prefix(self) -> str:
        return load_task(self.config.preset).checkpoint_prefix

    def checkpoint(self, episode) -> Path:
        return self.train_dir / f"{self.checkpoint_prefix}_{episode}.pt"

    def trained_to(self) -> int:
        """The episode of the last checkpoint (0: none)."""
        try:
            return int(json.loads(self.checkpoint("latest").with_suffix(".json").read_text())["episode"])
        except (OSError, ValueError, KeyError, TypeError):
            return 0

    def to_dict(self) -> dict:
        return plan_dict(self)

    @classmethod
    def from_dict(cls, d: dict) -> Trial:
        values: dict[str, Any] = dict(d)  # the JSON values, with the config and the root as their types
        values["config"], values["root"] = Config.from_dict(d["config"]), Path(d["root"])
        values["extra_test_goals"] = tuple(d.get("extra_test_goals", ()))
        return cls(**values)

    def write_plan(self) -> Path:
        return write_plan_file(self.root, self.plan_path, self.to_dict())


def _identity(trial_dict: dict) -> dict:
    """What must match for a result to count as this trial's: the plan, wherever its folder now is (a field added
    since the result was written counts with its default)."""
    defaults = {f.name: f.default for f in fields(Trial) if f.default is not MISSING}
    return {k: v for k, v in {**defaults, **trial_dict}.items() if k != "root"}


def finished_result(trial: Trial) -> dict | None:
    """The trial's result.json when it is valid and of this very plan, else None (the trial is to be run)."""
    try:
        result = json.loads(trial.result_path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(result, dict) or result.get("format") != RESULT_FORMAT or \
            not isinstance(result.get("test"), dict) or not isinstance(result.get("trial"), dict):
        return None
    return result if _identity(result["trial"]) == _identity(trial.to_dict()) else None


# ---- the steps -----------------------------------------------------------------------------------------------------
class TrialFailure(RuntimeError):
    """A step that failed; str() is the one line the sweep reports (`train failed (exit 2): error: ...`)."""

    def __init__(self, step: str, detail: str):
        super().__init__(f"{step} failed{detail}")
        self.step = step


def _error_line(log_path: Path, offset: int) -> str:
    """The first line of what the failed step printed that reads as an error (else its last line)."""
    try:
        with open(log_path, "rb") as f:
            f.seek(offset)
            lines = [line.strip() for line in f.read().decode("utf-8", "replace").splitlines() if line.strip()]
    except OSError:
        return ""
    errors = [line for line in lines
              if line.lower().startswith(("error", "evaluate:", "traceback")) or "Error:" in line]
    return (errors or lines or [""])[0]


def _log_size(trial: Trial) -> int:
    sys.stdout.flush(), sys.stderr.flush()
    try:
        return trial.log_path.stat().st_size
    except OSError:
        return 0


def goals_file(trial: Trial, which: str) -> Path:
    """The validation or test goals file of a trial; made in its folder from its task when given as a count."""
    spec = trial.validation_goals if which == "validation" else trial.test_goals
    if isinstance(spec, str):
        return Path(spec)
    task = trial.config.task()
    if which == "validation":
        assert spec is not None  # validation_goals is a count or a file, never None
        goals = generate_goals(spec, seed=VALIDATION_SEED, task=task)
        header = f"{spec} validation goals: the {task.name} respawn sampler, seed {VALIDATION_SEED}"
    else:
        src = WORKSPACE / task.goals.test_file
        if not spec:
            return src
        goals, header = load_goals(src)[:spec], f"the first {spec} goals of {task.goals.test_file}"
    out = trial.root / f"{which}_goals.txt"
    text = format_goals(goals, header)
    if not out.is_file() or out.read_text() != text:
        atomic_write(out, text, fsync=False)
    return out


def trained_fast(trial: Trial) -> bool | None:
    """Whether the trial's existing training ran with --fast (its latest checkpoint's training command); None when
    there is none."""
    try:
        meta = json.loads(trial.checkpoint("latest").with_suffix(".json").read_text())
    except (OSError, ValueError):
        return None
    return "--fast" in str(meta.get("training_command", "")).split()


def train_step(trial: Trial, log) -> None:
    done = trial.trained_to()
    fast = trained_fast(trial) if done else None
    if fast is not None and fast != trial.fast:
        raise TrialFailure("train", f": {trial.train_dir} holds a training made {'with' if fast else 'without'} "
                                    f"--fast, and the plan says fast: {str(trial.fast).lower()}; results of the two "
                                    f"are not comparable: use another output folder (--work / --out) or set fast back")
    if done >= trial.episodes:
        log(f"train: the training is at episode {done} already")
        return
    argv = ["--preset", trial.config.preset, "--algo", trial.config.algorithm, "--seed", str(trial.seed),
            "--episodes", str(trial.episodes), "--save-dir", str(trial.train_dir), "--save-every",
            str(trial.save_every), *trial.config.set_args(), *(["--fast"] if trial.fast else [])]
    # resume from the last checkpoint; without one, what an attempt killed before its first checkpoint left (the
    # trial's own training.csv and event files) is replaced
    argv += ["--resume", str(trial.checkpoint("latest"))] if done else ["--overwrite"]
    log(f"train: python -m turtlebot3_dqn.train {' '.join(argv)}")
    offset = _log_size(trial)
    rc = train_cli.main(argv)
    if rc != 0:
        raise TrialFailure("train", f" (exit {rc}): {_error_line(trial.log_path, offset)}")


def choose_step(trial: Trial, log) -> tuple[int, dict | None]:
    """(episode, its validation result or None) of the checkpoint to evaluate."""
    if trial.select == "last":
        if not trial.checkpoint(trial.episodes).is_file():
            raise TrialFailure("choose", f": no checkpoint {trial.checkpoint(trial.episodes)}")
        return trial.episodes, None
    offset = _log_size(trial)
    try:
        goals = goals_file(trial, "validation")
        chosen = choose_checkpoint(trial.train_dir, trial.checkpoint_prefix, goals, trial.save_every,
                                   log=log)["chosen"]
    except (SelectionError, RunSetupError, TaskError, OSError, ValueError) as e:
        raise TrialFailure("validation", f": {' '.join(str(e).split()) or _error_line(trial.log_path, offset)}") \
            from None
    return chosen["episode"], chosen


def _stale(eval_dir: Path, model: Path, goals: Path | None = None, wander: dict | None = None) -> bool:
    """Whether the run folder holds another model's, other goals' or (wander) another world's or episode count's run
    (an earlier plan's): it is replaced."""
    try:
        info = json.loads((eval_dir / "run.json").read_text())
        if info["model"]["sha256"] != sha256_of(model):
            return True
        if goals is not None:
            return info["goals"]["sha256"] != sha256_of(goals)
        return any(info["settings"].get(k) != v for k, v in (wander or {}).items())
    except (OSError, ValueError, KeyError, TypeError):
        return False


def extra_eval_dir(trial: Trial, goals: str) -> Path:
    """The run folder of the test on an extra goals file: eval_<its stem>/."""
    return trial.root / f"eval_{Path(goals).stem}"


def _evaluate(trial: Trial, opts: dict, log, eval_dir: Path | None = None) -> None:
    """The in-process evaluation of a trial's checkpoint into eval/ (or `eval_dir`); TrialFailure with its error
    otherwise."""
    from turtlebot3_dqn.runs import inprocess_run as evaluate  # here, not at the top: it imports pybullet
    offset = _log_size(trial)
    out = eval_dir or trial.eval_dir
    try:
        rc = evaluate.run(dict(opts, out=str(out), label=trial.config.label), seed=0, log=log,
                          command=f"python -m tb3_studies.trial {trial.plan_path}")
    except (RunSetupError, OSError, ValueError) as e:
        raise TrialFailure("evaluate", f": {' '.join(str(e).split())}") from None
    if rc != 0:
        raise TrialFailure("evaluate", f" (exit {rc}): {_error_line(trial.log_path, offset)}")


def wander_evaluate_step(trial: Trial, episode: int, log) -> dict:
    """A wander task's test: `test_episodes` episodes in `test_world` (run folder eval/), with its wander metrics."""
    model = trial.checkpoint(episode)
    world = trial.test_world or trial.config.task().world
    _evaluate(trial, {"model": str(model), "world": world, "episodes": trial.test_episodes,
                      "overwrite": _stale(trial.eval_dir, model, wander={"world": world,
                                                                          "episodes": trial.test_episodes})}, log)
    try:
        row = wander_rows({trial.config.label: [trial.eval_dir]})[0]
    except ValueError as e:
        raise TrialFailure("evaluate", f": {' '.join(str(e).split())}") from None
    return {"objective": "wander", "success": row["collision_free_rate_mean"], "coverage": row["coverage_mean"],
            "episode_coverage": row["episode_coverage_mean"], "distance": row["distance_mean"],
            "collisions": row["collisions"], "timeouts": row["timeouts"], "goals": 0, "episodes": row["episodes"],
            "run": str(trial.eval_dir), "world": world}


def evaluate_step(trial: Trial, episode: int, log) -> dict:
    """The chosen checkpoint on the test goals, each from the spawn point (eval/: the same drive to a goal for every
    model), on each extra goals file, and with chained_test the test goals driven one after the other, each from
    where the last one ended and a reset only after a failure (eval_chained/: the reference's protocol and
    tb3_drl.py's; with a goal list that repeats a few points, as stage 4's 13, it is the one that varies the
    start)."""
    if not trial.config.task().has_goal:
        return wander_evaluate_step(trial, episode, log)
    model = trial.checkpoint(episode)
    try:
        goals = goals_file(trial, "test")
    except (OSError, ValueError) as e:
        raise TrialFailure("evaluate", f": {' '.join(str(e).split())}") from None
    test = _goal_test(trial, model, goals, trial.eval_dir, log)
    if trial.extra_test_goals:
        test["extra"] = {Path(g).stem: _goal_test(trial, model, WORKSPACE / g, extra_eval_dir(trial, g), log)
                         for g in trial.extra_test_goals}
    if trial.chained_test:
        test["chained"] = _goal_test(trial, model, goals, trial.chained_dir, log, from_spawn=False)
    return test


def _goal_test(trial: Trial, model: Path, goals: Path, eval_dir: Path, log, from_spawn: bool = True) -> dict:
    """The checkpoint driven to every goal of `goals` into `eval_dir`, each from the spawn point (from_spawn) or from
    where the last one ended; its outcome counts."""
    _evaluate(trial, {"model": str(model), "goals": str(goals), "reset_each_episode": from_spawn,
                      "overwrite": _stale(eval_dir, model, goals)}, log, eval_dir)
    outcomes = [e.outcome for e in read_episodes(eval_dir / "episodes.txt")]
    return {"success": outcomes.count("goal") / len(outcomes), "goals": outcomes.count("goal"),
            "collisions": outcomes.count("collision"), "timeouts": outcomes.count("timeout"),
            "episodes": len(outcomes), "run": str(eval_dir), "goals_file": str(goals),
            "goals_sha256": sha256_of(goals)}


def run(trial: Trial, log=print, ray_node: dict | None = None) -> dict:
    """The three steps, then result.json; TrialFailure names the step that failed. `ray_node`: the Ray node the
    trial ran on (its id and IP), recorded beside the host name."""
    t0 = time.monotonic()
    train_step(trial, log)
    episode, validation = choose_step(trial, log)
    test = evaluate_step(trial, episode, log)
    result = {"format": RESULT_FORMAT, "name": trial.name, "trial": trial.to_dict(), "trained_to": trial.trained_to(),
              "checkpoint": {"episode": episode, "path": str(trial.checkpoint(episode)), "chosen_by": trial.select},
              "validation": validation, "test": test, "wall_seconds": round(time.monotonic() - t0, 1),
              "host": socket.gethostname(), **({"ray_node": ray_node} if ray_node else {})}
    atomic_write(trial.result_path, json.dumps(result, indent=2) + "\n")
    return result


# ---- in its own process ---------------------------------------------------------------------------------------------
@contextlib.contextmanager
def output_to(path: Path):
    """This process's stdout and stderr (file descriptors 1 and 2: also what C libraries print) appended to `path`."""
    sys.stdout.flush(), sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(path, "ab", buffering=0) as f:
        os.dup2(f.fileno(), 1)
        os.dup2(f.fileno(), 2)
    try:
        yield
    finally:
        sys.stdout.flush(), sys.stderr.flush()
        for fd, old in zip((1, 2), saved):
            os.dup2(old, fd)
            os.close(old)


def execute(trial: Trial, ray_node: dict | None = None) -> dict:
    """Run the trial in this process, its output into trial.log; returns its outcome: {"status": "done", "result"},
    {"status": "failed", "error": one line, "log"}, {"status": "claimed", "error"} (another runner has it) or
    {"status": "skipped", "result"} (another runner finished it after this one planned it: its result.json, untouched).
    `ray_node` ({"id", "ip"}, a Ray task's): named in trial.log's first line, the outcome and result.json."""
    t0 = time.monotonic()
    host = socket.gethostname()
    base: dict = {"name": trial.name, "log": str(trial.log_path), "host": host,
                  **({"ray_node": ray_node} if ray_node else {})}
    where = host + (f" (Ray node {ray_node['ip']}, id {ray_node['id']})" if ray_node else "")
    try:
        trial.root.mkdir(parents=True, exist_ok=True)
        claim = FolderLock(trial.root, "trial", f"trial {trial.name}")
    except GuardError as e:
        return dict(base, status="claimed", error=str(e))
    except OSError as e:
        return dict(base, status="failed", error=f"cannot make trial folder {trial.root}: {e.strerror or e}")
    try:
        earlier = finished_result(trial)  # another runner of the same experiment may have finished it meanwhile
        if earlier is not None:
            return dict(base, status="skipped", result=earlier)
        with output_to(trial.log_path):
            print(f"==== trial {trial.name}: pid {os.getpid()} on {where}, {time.strftime('%F %T')}", flush=True)
            log = lambda m: print(m, flush=True)  # noqa: E731
            try:
                result = run(trial, log, ray_node)
            except TrialFailure as e:
                log(f"==== trial {trial.name}: {e}")
                return dict(base, status="failed", error=str(e), wall_seconds=round(time.monotonic() - t0, 1))
            except Exception as e:  # a bug or an unforeseen error: its traceback goes to the log
                traceback.print_exc()
                first = " ".join(str(e).split()) or "(no message)"
                return dict(base, status="failed", error=f"{type(e).__name__}: {first}",
                            wall_seconds=round(time.monotonic() - t0, 1))
            log(f"==== trial {trial.name}: done, test success {100 * result['test']['success']:.1f} %")
        return dict(base, status="done", result=result, wall_seconds=round(time.monotonic() - t0, 1))
    finally:
        claim.release()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tb3_studies.trial", description=__doc__.split("\n\n")[0])
    ap.add_argument("plan", type=Path, help="a trial folder's trial.json")
    a = ap.parse_args(argv)
    try:
        trial = Trial.from_dict(json.loads(a.plan.read_text()))
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"trial: {a.plan}: not a trial plan: {e}", file=sys.stderr)
        return 2
    try:
        outcome = execute(trial)
    except KeyboardInterrupt:
        outcome = {"name": trial.name, "status": "failed", "error": "interrupted", "log": str(trial.log_path)}
    print(json.dumps(outcome), flush=True)
    return {"done": 0, "skipped": 0, "claimed": 3}.get(outcome["status"], 1)


if __name__ == "__main__":
    sys.exit(main())
