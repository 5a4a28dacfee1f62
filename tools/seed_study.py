#!/usr/bin/env python3
"""Seed 000's question at many training seeds, end to end: train, choose, ship, evaluate, report.

    python tools/seed_study.py --stage 3 --algos d2qn d3qn --seeds 0-9            # the shipped 2 x 10 study

Phases, each timed (wall seconds in ROOT/study.json) and each skipped when its results are there already, so the
command resumes where it stopped:
  train     one `train_multi` process per algorithm, side by side (one core each): the reference hyper-parameters
            and reward, `--episodes 700 --plateau 200 --save-every 25` (the three-seed stage-3 models had a cap of
            1500 and stopped by the plateau at 498-1008 episodes, their checkpoints chosen at 425-775; 700 keeps
            the study within an hour on 2 cores, docs/seed000.md); ROOT/<algo>/seed_<s>/; logs in
            ROOT/logs/train_<algo>.log (--resume after a stop)
  select    per seed the checkpoint with the best success on 40 validation goals (the stage's respawn sampler,
            seed 1; never the test goals), every 25 episodes (tools/ship_models.py's rule, runs.selection), one
            process per algorithm; shipped as SHIP/stage_N_<algo>[_s<seed>].{pt,json,csv} (seed 0 without the
            suffix: the names `make demo` reads)
  evaluate  every shipped model driven to goals.txt in process (`evaluate_batch`, byte-identical to tb3_drl.py's
            run folders), every goal from the spawn point (as `make demo`), one process per algorithm;
            EVAL/<algo>_s<seed>/
  report    the seed-level comparison (tb3_eval_gui --report): EVAL/report/
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable


def parse_seeds(text: str) -> list[int]:
    from turtlebot3_dqn.learning.multi_seed import parse_seeds as parse
    return parse(text.split())


def record(root: Path, phase: str, seconds: float, **extra) -> None:
    path = root / "study.json"
    data = json.loads(path.read_text()) if path.exists() else {}
    data[phase] = {"wall_seconds": round(seconds, 1), **extra}
    path.write_text(json.dumps(data, indent=2) + "\n")


def run_side_by_side(cmds: list[list[str]], logs: list[Path]) -> None:
    procs = []
    for cmd, log in zip(cmds, logs):
        log.parent.mkdir(parents=True, exist_ok=True)
        with open(log, "a") as f:
            procs.append(subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, cwd=ROOT))
    codes = [p.wait() for p in procs]
    bad = [(c, log) for c, log in zip(codes, logs) if c != 0]
    if bad:
        raise SystemExit("seed_study: " + "; ".join(f"exit {c}, see {log}" for c, log in bad))


def train_wall(log: Path) -> float | None:
    """The wall seconds of the last `done:` / `interrupted:` line of a train_multi log (None if it has none)."""
    if not log.exists():
        return None
    found = re.findall(r"^(?:done|interrupted): .* in ([\d.]+) s \(", log.read_text(), re.M)
    return float(found[-1]) if found else None


def argv_of(a) -> list[str]:
    """The options a child process needs to see the same study."""
    return ["--stage", str(a.stage), "--seeds", a.seeds, "--root", str(a.root), "--ship", str(a.ship),
            "--episodes", str(a.episodes)]


def select(a, algo: str, seeds: list[int], name) -> int:
    """The select phase for one algorithm: ship each seed's chosen checkpoint (tools/ship_models.ship)."""
    sys.path.insert(0, str(ROOT / "tools"))
    from ship_models import ship
    for s in seeds:
        if not (a.ship / f"{name(algo, s)}.pt").exists():
            ship(a.root / algo / f"seed_{s}", a.stage, algo, every=25, val_goals=40, name=name(algo, s), dest=a.ship,
                 png=False, upto=a.episodes, command=f"python tools/seed_study.py --select {algo}",
                 log=lambda m, s=s: print(f"{algo} seed {s}: {m}", flush=True))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stage", type=int, default=3)
    ap.add_argument("--algos", nargs="+", default=["d2qn", "d3qn"])
    ap.add_argument("--seeds", default="0-9")
    ap.add_argument("--root", type=Path, default=ROOT / "training" / "stage_3_10seeds")
    ap.add_argument("--ship", type=Path, default=ROOT / "src" / "turtlebot3_dqn" / "save_model" / "stage_3_seeds")
    ap.add_argument("--eval", type=Path, default=ROOT / "runs" / "stage_3_seeds")
    ap.add_argument("--goals", type=Path, default=ROOT / "goals.txt")
    ap.add_argument("--episodes", type=int, default=700, help="the trainings' last episode (default 700)")
    ap.add_argument("--select", metavar="ALGO", help=argparse.SUPPRESS)  # the select phase's child process
    a = ap.parse_args(argv)
    seeds = parse_seeds(a.seeds)
    root = a.root
    logs = root / "logs"
    name = lambda algo, s: f"stage_{a.stage}_{algo}" + (f"_s{s}" if s else "")  # noqa: E731 (make demo's names)
    if a.select:
        return select(a, a.select, seeds, name)
    # train
    walls = [train_wall(logs / f"train_{algo}.log") for algo in a.algos]
    if any(w is None for w in walls):
        t0 = time.monotonic()
        cmds = []
        for algo in a.algos:
            cmd = [PY, "-m", "turtlebot3_dqn.train_multi", "--stage", str(a.stage), "--algo", algo, "--seeds",
                   *map(str, seeds), "--episodes", str(a.episodes), "--save-every", "25", "--plateau", "200",
                   "--save-dir", str(root / algo), "--progress-every", "60"]
            if (root / algo).exists():
                cmd.append("--resume")
            cmds.append(cmd)
        run_side_by_side(cmds, [logs / f"train_{algo}.log" for algo in a.algos])
        walls = [train_wall(logs / f"train_{algo}.log") for algo in a.algos]
        record(root, "train", time.monotonic() - t0, per_algorithm=dict(zip(a.algos, walls)))
    elif not (root / "study.json").exists() or "train" not in json.loads((root / "study.json").read_text()):
        record(root, "train", max(w for w in walls if w is not None), per_algorithm=dict(zip(a.algos, walls)),
               note="from the train_multi logs' done lines (the processes ran side by side)")
    # select and ship
    names = {algo: [name(algo, s) for s in seeds] for algo in a.algos}
    if not all((a.ship / f"{n}.pt").exists() for ns in names.values() for n in ns):
        t0 = time.monotonic()
        cmds = [[PY, __file__, "--select", algo, *argv_of(a)] for algo in a.algos]
        run_side_by_side(cmds, [logs / f"select_{algo}.log" for algo in a.algos])
        record(root, "select", time.monotonic() - t0)
    # evaluate
    labels = {algo: [f"{algo}_s{s}" for s in seeds] for algo in a.algos}
    if not all((a.eval / lab / "episodes.txt").exists() for ls in labels.values() for lab in ls):
        t0 = time.monotonic()
        cmds = [[PY, "-m", "turtlebot3_dqn.evaluate_batch", "--models",
                 *[str(a.ship / f"{n}.pt") for n in names[algo]], "--labels", *labels[algo],
                 "--out-root", str(a.eval), "--goals", str(a.goals), "--reset-each-episode", "--quiet"]
                for algo in a.algos]
        run_side_by_side(cmds, [logs / f"evaluate_{algo}.log" for algo in a.algos])
        record(root, "evaluate", time.monotonic() - t0)
    # report
    t0 = time.monotonic()
    groups = [f"{algo}=" + ",".join(str(a.eval / lab) for lab in labels[algo]) for algo in a.algos]
    subprocess.run([PY, "-m", "tb3_eval_gui", "--report", str(a.eval / "report"), *groups], check=True, cwd=ROOT,
                   env={**os.environ, "QT_QPA_PLATFORM": "offscreen"})
    record(root, "report", time.monotonic() - t0)
    print(f"seed_study: report in {a.eval / 'report'}/summary.md; timings in {root / 'study.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
