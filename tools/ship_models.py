#!/usr/bin/env python3
"""Pick the checkpoint to ship from a training folder, by a validation goal set, and copy it to save_model/.

    python tools/ship_models.py --train-dir training/stage_1_d3qn_s0 --stage 1 --algo d3qn [--ship]

Candidates are the folder's `stage_N_<episode>.pt` checkpoints (every `--every` episodes, and the last). Each
is driven greedily, in process, to `--val-goals` validation goals drawn by the stage's own respawn sampler with
seed 1 (goals.txt, seed 0, is the test set and is never used to choose). Results are cached in the training folder (validation_cache.json, by checkpoint and goals digest), so a
call on a training still running validates only the new checkpoints. The best (success, then fewer
collisions, then the earlier episode) is shipped as save_model/stage_N_<algo>.{pt,json,csv,png}; its .json
gains the selection record, training episodes and wall time.
"""
from __future__ import annotations

import argparse
import csv
import hashlib
import json
import re
import shutil
import sys
import tempfile
from pathlib import Path

from turtlebot3_dqn import evaluate
from turtlebot3_dqn.goals import format_goals, generate_goals

ROOT = Path(__file__).resolve().parents[1]

SAVE_MODEL = ROOT / "src" / "turtlebot3_dqn" / "save_model"


def candidates(train_dir: Path, stage: int, every: int) -> list[tuple[int, Path]]:
    found = []
    for pt in train_dir.glob(f"stage_{stage}_*.pt"):
        m = re.fullmatch(rf"stage_{stage}_(\d+)", pt.stem)
        if m:
            found.append((int(m.group(1)), pt))
    found.sort()
    if not found:
        raise SystemExit(f"ship_models: no stage_{stage}_<episode>.pt checkpoints in {train_dir}")
    last = found[-1][0]
    return [(e, p) for e, p in found if e % every == 0 or e == last]


def validate(pt: Path, goals: Path, work: Path) -> dict:
    out = work / pt.stem
    rc = evaluate.run({"model": str(pt), "out": str(out), "goals": str(goals), "overwrite": True},
                      seed=1, log=lambda m: None)
    if rc != 0:
        raise SystemExit(f"ship_models: validating {pt} stopped (exit code {rc})")
    outcomes = [l.split()[5] for l in (out / "episodes.txt").read_text().splitlines() if l and not l.startswith("#")]
    return {"success": outcomes.count("goal") / len(outcomes), "collisions": outcomes.count("collision"),
            "timeouts": outcomes.count("timeout"), "episodes": len(outcomes)}


def training_totals(csv_path: Path, upto: int) -> dict:
    with open(csv_path) as f:
        rows = [r for r in csv.DictReader(f) if int(r["episode"]) <= upto]
    return {"episodes": len(rows), "wall_seconds": round(sum(float(r["wall_seconds"]) for r in rows), 1),
            "env_steps": sum(int(r["steps"]) for r in rows)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--train-dir", required=True, type=Path)
    ap.add_argument("--stage", required=True, type=int)
    ap.add_argument("--algo", required=True)
    ap.add_argument("--every", type=int, default=50)
    ap.add_argument("--val-goals", type=int, default=40)
    ap.add_argument("--ship", action="store_true", help="copy the chosen checkpoint to save_model/")
    ap.add_argument("--name", default="", help="shipped name (default stage_N_<algo>)")
    a = ap.parse_args(argv)
    goals = a.train_dir / "validation_goals.txt"
    goals.write_text(format_goals(generate_goals(a.val_goals, seed=1, world=a.stage),
                                  f"{a.val_goals} validation goals: stage-{a.stage} respawn sampler, seed 1"))
    results = []
    cache_path = a.train_dir / "validation_cache.json"  # results of earlier calls, by checkpoint and goals digest
    cache = json.loads(cache_path.read_text()) if cache_path.exists() else {}
    goals_digest = hashlib.sha256(goals.read_bytes()).hexdigest()
    with tempfile.TemporaryDirectory() as work:
        for episode, pt in candidates(a.train_dir, a.stage, a.every):
            key = hashlib.sha256(pt.read_bytes()).hexdigest() + ":" + goals_digest
            r = dict(cache[key]) if key in cache else validate(pt, goals, Path(work))
            cache[key] = dict(r)
            cache_path.write_text(json.dumps(cache, indent=1) + "\n")
            r["episode"] = episode
            results.append(r)
            print(f"episode {episode:5d}: validation success {100 * r['success']:5.1f} %, "
                  f"collisions {r['collisions']}, timeouts {r['timeouts']}", flush=True)
    best = max(results, key=lambda r: (r["success"], -r["collisions"], -r["episode"]))
    print(f"chosen: episode {best['episode']} ({100 * best['success']:.1f} % on {best['episodes']} validation goals)")
    (a.train_dir / "selection.json").write_text(json.dumps({"candidates": results, "chosen": best}, indent=2) + "\n")
    if not a.ship:
        return 0
    name = a.name or f"stage_{a.stage}_{a.algo}"
    SAVE_MODEL.mkdir(parents=True, exist_ok=True)
    src = a.train_dir / f"stage_{a.stage}_{best['episode']}"
    meta = json.loads(src.with_suffix(".json").read_text())
    meta["selection"] = {"rule": f"best validation success over checkpoints every {a.every} episodes",
                         "validation_goals": f"{a.val_goals} goals, stage-{a.stage} respawn sampler, seed 1",
                         "chosen": best, "command": "python tools/ship_models.py " + " ".join(argv or sys.argv[1:])}
    meta["training"] = training_totals(a.train_dir / "training.csv", best["episode"])
    meta["training"]["episodes_run"] = training_totals(a.train_dir / "training.csv", 10**9)["episodes"]
    shutil.copyfile(src.with_suffix(".pt"), SAVE_MODEL / f"{name}.pt")
    (SAVE_MODEL / f"{name}.json").write_text(json.dumps(meta, indent=2) + "\n")
    shutil.copyfile(a.train_dir / "training.csv", SAVE_MODEL / f"{name}.csv")
    from turtlebot3_dqn.curves import draw_curves
    draw_curves([SAVE_MODEL / f"{name}.csv"], SAVE_MODEL / f"{name}.png", labels=[name])
    print(f"shipped {SAVE_MODEL / name}.{{pt,json,csv,png}}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
