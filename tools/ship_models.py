#!/usr/bin/env python3
"""Pick the checkpoint to ship from a training folder, by a validation goal set, and copy it to save_model/.

    python tools/ship_models.py --train-dir training/stage_1_d3qn_s0 --stage 1 --algo d3qn [--ship]
    python tools/ship_models.py --from-sweep training/tune/stage_4/confirm_d3qn_fast --name stage_4_tuned_d3qn [--ship]

Candidates are the folder's `stage_N_<episode>.pt` checkpoints (every `--every` episodes, and the last), driven
to `--val-goals` validation goals drawn by the stage's own respawn sampler with seed 1 (goals.txt, seed 0, is the
test set and is never used to choose). The rule (validation, its cache, the choice: success, then fewer collisions,
then the earlier episode) is `turtlebot3_dqn.runs.selection`, which sweeps use too. The chosen one is shipped as
save_model/stage_N_<algo>.{pt,json,csv,png}; its .json gains the selection record, training episodes and wall time.

--from-sweep ships the best seed of a finished sweep (a tuned preset's confirmation): every trial has a checkpoint
chosen on the sweep's validation goals, and the one shipped is the trial with the best validation success, then
fewer validation collisions, then timeouts, then the lower seed. The test results never take part.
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
    src = train_dir / f"stage_{stage}_{best['episode']}"
    meta = json.loads(src.with_suffix(".json").read_text())
    meta["selection"] = {"rule": f"best validation success over checkpoints every {every} episodes",
                         "validation_goals": f"{val_goals} goals, stage-{stage} respawn sampler, seed 1",
                         "chosen": best, "command": command}
    if upto is not None:
        meta["selection"]["upto_episode"] = upto
    meta["training"] = training_totals(train_dir / "training.csv", best["episode"])
    meta["training"]["episodes_run"] = training_totals(train_dir / "training.csv", upto or 10**9)["episodes"]
    copy_shipped(src, meta, train_dir / "training.csv", dest, name, png, log, upto)
    return best


def copy_shipped(src: Path, meta: dict, csv_path: Path, dest: Path, name: str, png: bool, log, upto: int | None):
    """dest/<name>.{pt,json,csv[,png]}: the checkpoint, its record, and the training log up to `upto`."""
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(src.with_suffix(".pt"), dest / f"{name}.pt")
    (dest / f"{name}.json").write_text(json.dumps(meta, indent=2) + "\n")
    with open(csv_path, newline="") as f:
        rows = f.read().splitlines(keepends=True)
    kept = [rows[0]] + [r for r in rows[1:] if upto is None or int(r.split(",", 1)[0]) <= upto]
    (dest / f"{name}.csv").write_text("".join(kept))
    if png:
        from turtlebot3_dqn.learning.curves import draw_curves
        draw_curves([dest / f"{name}.csv"], dest / f"{name}.png", labels=[name])
    log(f"shipped {dest / name}.{{pt,json,csv{',png' if png else ''}}}")


def repo_relative(text: str) -> str:
    """`text` with this checkout's absolute path taken out, so that a committed record holds repo-relative paths."""
    return text.replace(f"{ROOT}/", "")


def preset_by_name(command: str, task: dict | None) -> str:
    """`command` with `--preset PATH` turned into `--preset NAME` when the shipped preset NAME is that task, field for
    field (a tuned preset trains from a search's output folder, then is copied into presets/ under its name)."""
    from turtlebot3_dqn.tasks.preset import TaskError, load_task, preset_names
    words = command.split()
    if not task or "--preset" not in words or task.get("name") not in preset_names():
        return command
    at = words.index("--preset") + 1
    try:
        same = load_task(task["name"]).to_dict() == task
    except TaskError:
        same = False
    if same and at < len(words):
        words[at] = task["name"]
    return " ".join(words)


def sweep_trials(sweep_dir: Path, algo: str = "", mixed_ok: bool = False) -> list[dict]:
    """The finished trials (result.json) of a sweep folder, of `algo` if given; SelectionError if there are none, or
    (unless mixed_ok) if they are of more than one algorithm."""
    results = []
    for path in sorted(sweep_dir.glob("*/result.json")):
        try:
            r = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise SelectionError(f"{path}: not a readable trial result ({e})") from None
        if r.get("format") != "tb3-trial-result/1" or "validation" not in r or "checkpoint" not in r:
            raise SelectionError(f"{path}: not a finished trial of a sweep with select: validation")
        if not algo or r["trial"]["config"]["algorithm"] == algo:
            results.append(r)
    if not results:
        raise SelectionError(f"{sweep_dir}: no finished trial{f' of {algo}' if algo else ''} (no */result.json)")
    algos = sorted({r["trial"]["config"]["algorithm"] for r in results})
    if len(algos) > 1 and not mixed_ok:
        raise SelectionError(f"{sweep_dir}: trials of {', '.join(algos)}; say which with --algo")
    return results


def best_trial(results: list[dict]) -> dict:
    """The trial to ship: best validation success, then fewer collisions, fewer timeouts, the lower seed."""
    return min(results, key=lambda r: (-r["validation"]["success"], r["validation"]["collisions"],
                                       r["validation"]["timeouts"], r["trial"]["seed"]))


def ship_from_sweep(sweep_dir: Path, name: str, algo: str = "", dest: Path = SAVE_MODEL, png: bool = True,
                    command: str = "", do_ship: bool = True, log=print) -> dict:
    """Ship the best seed of a finished sweep (best_trial) as dest/<name>.*; returns its result.json."""
    results = sorted(sweep_trials(sweep_dir, algo), key=lambda r: r["trial"]["seed"])
    best = best_trial(results)
    for r in results:
        v = r["validation"]
        log(f"seed {r['trial']['seed']}: validation {v['success']:.1%} ({v['collisions']} collisions, "
            f"{v['timeouts']} timeouts) at episode {v['episode']}" + ("  <- ships" if r is best else ""))
    if not do_ship:
        return best
    src = Path(best["checkpoint"]["path"])
    if not src.exists():
        raise SelectionError(f"{src}: the chosen checkpoint of {best['name']} is missing")
    meta = json.loads(src.with_suffix(".json").read_text())
    meta["training_command"] = preset_by_name(repo_relative(meta.get("training_command", "")), meta.get("task"))
    v = best["validation"]
    meta["selection"] = {
        "rule": f"the best of the sweep's {len(results)} seeds by validation success (then fewer collisions, "
                "timeouts, the lower seed), each at its checkpoint chosen on the same validation goals",
        "validation_goals": repo_relative(str(best["trial"]["validation_goals"])),
        "chosen": {k: v[k] for k in ("success", "collisions", "timeouts", "episodes", "episode")},
        "seeds": {str(r["trial"]["seed"]): r["validation"]["success"] for r in results},
        "sweep": repo_relative(str(sweep_dir.resolve())),
        "command": command}
    csv_path = src.parent / "training.csv"
    meta["training"] = training_totals(csv_path, v["episode"])
    meta["training"]["episodes_run"] = training_totals(csv_path, 10**9)["episodes"]
    copy_shipped(src, meta, csv_path, dest, name, png, log, v["episode"])
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    source = ap.add_mutually_exclusive_group(required=True)
    source.add_argument("--train-dir", type=Path, help="one training folder: choose among its checkpoints")
    source.add_argument("--from-sweep", type=Path, help="a finished sweep folder: ship its best seed (needs --name)")
    ap.add_argument("--stage", type=int, help="the stage (with --train-dir)")
    ap.add_argument("--algo", default="", help="the algorithm (with --train-dir; with --from-sweep, to pick one)")
    ap.add_argument("--every", type=int, default=50)
    ap.add_argument("--val-goals", type=int, default=40)
    ap.add_argument("--ship", action="store_true", help="copy the chosen checkpoint to save_model/")
    ap.add_argument("--name", default="", help="shipped name (default stage_N_<algo>)")
    ap.add_argument("--to", type=Path, default=SAVE_MODEL, help="where to ship (default save_model/)")
    ap.add_argument("--no-png", action="store_true", help="no curves PNG beside the shipped files")
    a = ap.parse_args(argv)
    command = "python tools/ship_models.py " + " ".join(argv or sys.argv[1:])
    if a.from_sweep is not None:
        if not a.name:
            ap.error("--from-sweep needs --name (the shipped name, such as stage_4_tuned_d3qn)")
        try:
            ship_from_sweep(a.from_sweep, a.name, a.algo, a.to, not a.no_png, command, a.ship,
                            log=lambda m: print(m, flush=True))
        except SelectionError as e:
            raise SystemExit(f"ship_models: {e}") from None
        return 0
    if a.stage is None or not a.algo:
        ap.error("--train-dir needs --stage and --algo")
    try:
        ship(a.train_dir, a.stage, a.algo, a.every, a.val_goals, a.name, a.to, not a.no_png,
             command, a.ship,
             log=lambda m: print(m, flush=True))
    except SelectionError as e:
        raise SystemExit(f"ship_models: {e}") from None
    return 0


if __name__ == "__main__":
    sys.exit(main())
