#!/usr/bin/env python3
"""Pick the checkpoint to ship from a training folder, by a validation goal set, and copy it to save_model/.

    python tools/ship_models.py --train-dir training/stage_1_d3qn_s0 --stage 1 --algo d3qn [--ship]

Candidates are the folder's `stage_N_<episode>.pt` checkpoints (every `--every` episodes, and the last), driven
to `--val-goals` validation goals drawn by the stage's own respawn sampler with seed 1 (goals.txt, seed 0, is the
test set and is never used to choose). The rule (validation, its cache, the choice: success, then fewer collisions,
then the earlier episode) is `turtlebot3_dqn.runs.selection`, which sweeps use too. The chosen one is shipped as
save_model/stage_N_<algo>.{pt,json,csv,png}; its .json gains the selection record, training episodes and wall time.
"""
from __future__ import annotations

import argparse
import csv
import json
import shutil
import sys
from pathlib import Path

from turtlebot3_dqn.runs.selection import SelectionError, choose_checkpoint
from turtlebot3_dqn.tasks.goals import format_goals, generate_goals
from turtlebot3_dqn.tasks.preset import reference_task

ROOT = Path(__file__).resolve().parents[1]

SAVE_MODEL = ROOT / "src" / "turtlebot3_dqn" / "save_model"


def training_totals(csv_path: Path, upto: int) -> dict:
    with open(csv_path) as f:
        rows = [r for r in csv.DictReader(f) if int(r["episode"]) <= upto]
    return {"episodes": len(rows), "wall_seconds": round(sum(float(r["wall_seconds"]) for r in rows), 1),
            "env_steps": sum(int(r["steps"]) for r in rows)}


def ship(train_dir: Path, stage: int, algo: str, every: int = 50, val_goals: int = 40, name: str = "",
         dest: Path = SAVE_MODEL, png: bool = True, command: str = "", do_ship: bool = True, log=print,
         upto: int | None = None) -> dict:
    """Choose the checkpoint of `train_dir` on the validation goals and (do_ship) copy it to dest/<name>.*; returns
    the chosen candidate. `upto`: as if the training had stopped at that episode (its later checkpoints are not
    candidates, and the shipped training.csv ends there)."""
    goals = train_dir / "validation_goals.txt"
    goals.write_text(format_goals(generate_goals(val_goals, seed=1, task=reference_task(stage)),
                                  f"{val_goals} validation goals: stage-{stage} respawn sampler, seed 1"))
    best = choose_checkpoint(train_dir, f"stage_{stage}", goals, every, log=log, upto=upto)["chosen"]
    if not do_ship:
        return best
    name = name or f"stage_{stage}_{algo}"
    dest.mkdir(parents=True, exist_ok=True)
    src = train_dir / f"stage_{stage}_{best['episode']}"
    meta = json.loads(src.with_suffix(".json").read_text())
    meta["selection"] = {"rule": f"best validation success over checkpoints every {every} episodes",
                         "validation_goals": f"{val_goals} goals, stage-{stage} respawn sampler, seed 1",
                         "chosen": best, "command": command}
    if upto is not None:
        meta["selection"]["upto_episode"] = upto
    meta["training"] = training_totals(train_dir / "training.csv", best["episode"])
    meta["training"]["episodes_run"] = training_totals(train_dir / "training.csv", upto or 10**9)["episodes"]
    shutil.copyfile(src.with_suffix(".pt"), dest / f"{name}.pt")
    (dest / f"{name}.json").write_text(json.dumps(meta, indent=2) + "\n")
    with open(train_dir / "training.csv", newline="") as f:
        rows = f.read().splitlines(keepends=True)
    kept = [rows[0]] + [r for r in rows[1:] if upto is None or int(r.split(",", 1)[0]) <= upto]
    (dest / f"{name}.csv").write_text("".join(kept))
    if png:
        from turtlebot3_dqn.learning.curves import draw_curves
        draw_curves([dest / f"{name}.csv"], dest / f"{name}.png", labels=[name])
    log(f"shipped {dest / name}.{{pt,json,csv{',png' if png else ''}}}")
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--train-dir", required=True, type=Path)
    ap.add_argument("--stage", required=True, type=int)
    ap.add_argument("--algo", required=True)
    ap.add_argument("--every", type=int, default=50)
    ap.add_argument("--val-goals", type=int, default=40)
    ap.add_argument("--ship", action="store_true", help="copy the chosen checkpoint to save_model/")
    ap.add_argument("--name", default="", help="shipped name (default stage_N_<algo>)")
    ap.add_argument("--to", type=Path, default=SAVE_MODEL, help="where to ship (default save_model/)")
    ap.add_argument("--no-png", action="store_true", help="no curves PNG beside the shipped files")
    a = ap.parse_args(argv)
    try:
        ship(a.train_dir, a.stage, a.algo, a.every, a.val_goals, a.name, a.to, not a.no_png,
             "python tools/ship_models.py " + " ".join(argv or sys.argv[1:]), a.ship,
             log=lambda m: print(m, flush=True))
    except SelectionError as e:
        raise SystemExit(f"ship_models: {e}") from None
    return 0


if __name__ == "__main__":
    sys.exit(main())
