"""One point of a search: a configuration's seeds trained together in one process (train_multi) up to a rung's
episode, each seed's checkpoint chosen on the validation goals, and the rung's record.

    python -m tb3_studies.tune_point POINT/point.json --to EPISODE   (one rung, in a process of its own)
    tune_trainable(config, settings)                                    (a Tune trial: the point's rungs)

The point's folder: point.json (the plan), point.log (everything its steps printed, appended), train/seed_<s>/
(train_multi's save dirs: checkpoints every `save_every` episodes, training.csv, TensorBoard events), rungs.json (the
records so far, by episode). A rung's record holds each seed's chosen checkpoint with its validation success (the
choice of trial.py's choose step: selection.choose_checkpoint among the checkpoints up to that episode), and their
IQM and mean: what the search reports to Tune and chooses by. The test goals are never touched here.

Each step resumes what was left: the seeds go on from their latest checkpoints (train_multi --resume, as if never
stopped), validation results are cached per checkpoint (selection.py), and a rung that rungs.json holds for the
same plan is not run again. A Tune trial (`tune_trainable`, run in a thread of a Ray actor, where the training's
and evaluation's signal handlers cannot be installed) runs each rung as that process and reports its record to
Tune; the scheduler may stop the trial after any report. The process stops itself (SIGTERM: train_multi saves
every seed's last finished episode) when the process that started it is gone, so a Tune trial that is killed
leaves no training behind.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from tb3_sim_bullet.atomicfile import atomic_write
from tb3_studies.trial import Config, _error_line, plan_dict, write_plan_file
from turtlebot3_dqn.runs.prepare import WORKSPACE

RUNGS_FORMAT = "tb3-tune-rungs/1"
METRIC = "val_iqm"  # what Tune's scheduler and the search choose by: the IQM of the seeds' validation success
TIME_ATTR = "episodes"  # the scheduler's clock: the rung's episode


@dataclass(frozen=True)
class Point:
    """A configuration (its label, preset, algorithm and overrides), the seeds it trains, and where."""
    config: Config
    seeds: tuple
    save_every: int
    validation_goals: str  # a goals file
    root: Path

    @property
    def train_dir(self) -> Path:
        return self.root / "train"

    def seed_dir(self, seed: int) -> Path:
        return self.train_dir / f"seed_{seed}"

    @property
    def plan_path(self) -> Path:
        return self.root / "point.json"

    @property
    def log_path(self) -> Path:
        return self.root / "point.log"

    @property
    def rungs_path(self) -> Path:
        return self.root / "rungs.json"

    def to_dict(self) -> dict:
        return plan_dict(self)

    @classmethod
    def from_dict(cls, d: dict) -> Point:
        return cls(Config.from_dict(d["config"]), tuple(d["seeds"]), d["save_every"], d["validation_goals"],
                   Path(d["root"]))

    def identity(self) -> dict:
        """What a rung record must have been made for: the plan, wherever its folder now is."""
        return {k: v for k, v in self.to_dict().items() if k != "root"}

    def write_plan(self) -> Path:
        return write_plan_file(self.root, self.plan_path, self.to_dict())


def point_label(preset: str, algorithm: str, overrides) -> str:
    """A short name of a configuration: its algorithm and a digest of its preset and overrides."""
    text = json.dumps([preset, algorithm, [list(kv) for kv in overrides]], sort_keys=True)
    return f"{algorithm}-{hashlib.sha256(text.encode()).hexdigest()[:8]}"


class PointFailure(RuntimeError):
    pass


# ---- the records -----------------------------------------------------------------------------------------------
def read_rungs(point: Point) -> dict:
    """{episode: record} of the point's rungs.json when it is of this plan, else {}."""
    try:
        data = json.loads(point.rungs_path.read_text())
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict) or data.get("format") != RUNGS_FORMAT or data.get("plan") != point.identity():
        return {}
    return {int(e): r for e, r in data.get("rungs", {}).items()}


def finished_rung(point: Point, episode: int) -> dict | None:
    return read_rungs(point).get(int(episode))


def _write_rung(point: Point, record: dict) -> None:
    rungs = read_rungs(point)
    rungs[record["episode"]] = record
    data = {"format": RUNGS_FORMAT, "plan": point.identity(),
            "rungs": {str(e): rungs[e] for e in sorted(rungs)}}
    atomic_write(point.rungs_path, json.dumps(data, indent=1) + "\n", fsync=False)


def summarize(seeds: dict) -> dict:
    """The IQM (the 25 % trimmed mean: with 3 seeds their mean, with 5 the middle 3) and the mean of the seeds'
    validation success."""
    from tb3_eval_gui import seed_level
    scores = seed_level.as_scores([s["success"] for s in seeds.values()])
    return {"iqm": float(seed_level.iqm(scores)), "mean": float(seed_level.mean(scores))}


# ---- the steps (in this process) ---------------------------------------------------------------------------------
def _trained_to(point: Point, seed: int) -> int:
    prefix = point.config.task().checkpoint_prefix
    try:
        meta = json.loads((point.seed_dir(seed) / f"{prefix}_latest.json").read_text())
        return int(meta["episode"])
    except (OSError, ValueError, KeyError, TypeError):
        return 0


def train_to(point: Point, episode: int, log=print) -> None:
    """Every seed trained to `episode` (train_multi; from their latest checkpoints when all have one)."""
    from turtlebot3_dqn.learning import multi_seed  # here: torch
    done = [_trained_to(point, s) for s in point.seeds]
    if min(done) >= episode:
        log(f"train: every seed is at episode {min(done)} already")
        return
    c = point.config
    argv = ["--preset", c.preset, "--algo", c.algorithm, "--seeds", *map(str, point.seeds), "--episodes",
            str(episode), "--save-every", str(point.save_every), "--save-dir", str(point.train_dir),
            *c.set_args()]
    # all seeds resume, or (none has a checkpoint, or an attempt killed early left only some) all start afresh
    argv += ["--resume"] if min(done) > 0 else ["--overwrite"]
    log(f"train: python -m turtlebot3_dqn.train_multi {' '.join(argv)}")
    rc = multi_seed.main(argv)
    if rc != 0:
        raise PointFailure(f"train_multi failed (exit {rc}); see {point.log_path}")


def validate(point: Point, episode: int, log=print) -> dict:
    """Each seed's checkpoint up to `episode` chosen on the validation goals (selection.choose_checkpoint)."""
    from turtlebot3_dqn.runs.selection import SelectionError, choose_checkpoint
    prefix = point.config.task().checkpoint_prefix
    seeds = {}
    for s in point.seeds:
        try:
            chosen = choose_checkpoint(point.seed_dir(s), prefix, Path(point.validation_goals), point.save_every,
                                       log=lambda m, s=s: log(f"seed {s}: {m}"), upto=episode)["chosen"]
        except (SelectionError, OSError, ValueError) as e:
            raise PointFailure(f"validation of seed {s} failed: {' '.join(str(e).split())}") from None
        seeds[str(s)] = chosen
    return seeds


def run_rung(point: Point, episode: int, log=print) -> dict:
    """The rung's record (from rungs.json when it is there): train, validate, write it."""
    record = finished_rung(point, episode)
    if record is not None:
        return record
    t0 = time.monotonic()
    train_to(point, episode, log)
    seeds = validate(point, episode, log)
    record = {"episode": int(episode), "seeds": seeds, **summarize(seeds),
              "wall_seconds": round(time.monotonic() - t0, 1)}
    _write_rung(point, record)
    log(f"rung {episode}: validation success IQM {100 * record['iqm']:.1f} %, mean {100 * record['mean']:.1f} % "
        "(seeds " + ", ".join(f"{k}: {100 * v['success']:.0f} %" for k, v in seeds.items()) + ")")
    return record


def watch_parent(every: float = 2.0) -> None:
    """SIGTERM to this process once its parent is gone (a Tune trial's actor killed): train_multi's handler then
    saves every seed's last finished episode and the process ends."""
    parent = os.getppid()

    def watch():
        while True:
            time.sleep(every)
            if os.getppid() != parent:
                os.kill(os.getpid(), signal.SIGTERM)
                return

    threading.Thread(target=watch, daemon=True, name="watch-parent").start()


# ---- a Tune trial -------------------------------------------------------------------------------------------------
def point_of(config: dict, settings: dict, root: Path) -> Point:
    """The Point of a Tune config ({"algorithm": ..., dotted field: value, ...}) in a stage (`settings`: preset,
    fields (the space's, in order), choice_fields (given to Tune as JSON text), seeds, save_every,
    validation_goals)."""
    from tb3_studies.tune_spec import decode
    config = decode(config, settings["choice_fields"])
    overrides = tuple((k, config[k]) for k in settings["fields"])
    preset = config.get("preset", settings["preset"])  # a candidate's own preset, else the search's base one
    label = point_label(preset, config["algorithm"], overrides)
    return Point(Config(label, preset, config["algorithm"], overrides), tuple(settings["seeds"]),
                 settings["save_every"], settings["validation_goals"], root)


def rung_in_process(point: Point, episode: int, timeout: float | None = None) -> dict:
    """`python -m tb3_studies.tune_point PLAN --to EPISODE`, its output appended to point.log; its record.
    PointFailure when it fails or is still running after `timeout` seconds (then it is killed)."""
    point.write_plan()
    with open(point.log_path, "ab") as log:
        log.write(f"==== rung {episode} of {point.config.label}, {time.strftime('%F %T')}\n".encode())
        log.flush()
        offset = log.tell()
        try:
            rc = subprocess.run([sys.executable, "-m", "tb3_studies.tune_point", str(point.plan_path), "--to",
                                 str(episode)], stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                cwd=WORKSPACE, timeout=timeout).returncode
        except subprocess.TimeoutExpired:
            raise PointFailure(f"{point.config.label}: rung {episode} still ran after {(timeout or 0) / 60:g} min "
                               f"(rung_timeout_minutes); stopped (log {point.log_path})") from None
    record = finished_rung(point, episode)
    if rc != 0 or record is None:
        raise PointFailure(f"{point.config.label}: rung {episode} failed (exit {rc}): "
                           f"{_error_line(point.log_path, offset)} (log {point.log_path})")
    return record


def tune_trainable(config: dict, settings: dict) -> None:
    """A Tune trial: the point's rungs (settings["rungs"]) one after another, each reported to Tune with its
    episode, until the last or until the scheduler stops the trial. The point's folder is
    settings["root"]/<the trial's name>: a restored search finds its trials' folders again."""
    from ray import tune
    point = point_of(config, settings, Path(settings["root"]) / tune.get_context().get_trial_name())
    for episode in settings["rungs"]:
        record = finished_rung(point, episode) or rung_in_process(point, episode, settings.get("rung_timeout"))
        tune.report({METRIC: record["iqm"], "val_mean": record["mean"], TIME_ATTR: episode,
                     "label": point.config.label, "folder": str(point.root),
                     "seed_success": {s: r["success"] for s, r in record["seeds"].items()}})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tb3_studies.tune_point", description=__doc__.split("\n\n")[0])
    ap.add_argument("plan", type=Path, help="a point folder's point.json")
    ap.add_argument("--to", type=int, required=True, metavar="EPISODE", help="the rung: train to this episode")
    a = ap.parse_args(argv)
    try:
        point = Point.from_dict(json.loads(a.plan.read_text()))
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"tune_point: {a.plan}: not a point plan: {e}", file=sys.stderr)
        return 2
    watch_parent()
    log = lambda m: print(m, flush=True)  # noqa: E731
    try:
        record = run_rung(point, a.to, log)
    except PointFailure as e:
        print(f"error: {e}", flush=True)
        return 1
    print(json.dumps({"rung": record}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
