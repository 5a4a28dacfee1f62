"""Choosing a training's checkpoint on validation goals (never on the test goals): the rule tools/ship_models.py
ships by, and the one a sweep's trials use.

    result = choose_checkpoint(train_dir, "stage_1", validation_goals_file, every=50)
    result["chosen"]  ->  {"episode": 150, "success": 1.0, "collisions": 0, "timeouts": 0, "episodes": 40}

Candidates are the folder's `<prefix>_<episode>.pt` checkpoints every `every` episodes, and the last. Each is
driven greedily, in process, to the validation goals (each goal from where the last one ended, lidar noise seed 1).
The best is the one with the highest success, then the fewer collisions, then the earlier episode. Results are
cached in the training folder (validation_cache.json, by checkpoint and goals digest), so a call on a training still
running, or a restarted one, validates only the new checkpoints; selection.json records every candidate and the
choice.
"""
from __future__ import annotations

import hashlib
import json
import re
import tempfile
from pathlib import Path

from tb3_sim_bullet.atomicfile import atomic_write

CACHE_NAME = "validation_cache.json"
SELECTION_NAME = "selection.json"


class SelectionError(RuntimeError):
    """No checkpoint to choose from, or a validation run that did not finish."""


def candidates(train_dir: Path, prefix: str, every: int, upto: int | None = None) -> list[tuple[int, Path]]:
    """(episode, path) of the checkpoints every `every` episodes and the last (every <= 0: the last only); with
    `upto`, only those of episodes <= upto (the choice a training of `upto` episodes would have had)."""
    found = []
    for pt in Path(train_dir).glob(f"{prefix}_*.pt"):
        m = re.fullmatch(rf"{re.escape(prefix)}_(\d+)", pt.stem)
        if m and (upto is None or int(m.group(1)) <= upto):
            found.append((int(m.group(1)), pt))
    found.sort()
    if not found:
        raise SelectionError(f"no {prefix}_<episode>.pt checkpoints in {train_dir}")
    last = found[-1][0]
    return [(e, p) for e, p in found if (every > 0 and e % every == 0) or e == last]


def validate(pt: Path, goals: Path, work: Path) -> dict:
    """Success, collisions and timeouts of one checkpoint on the validation goals (a run folder under `work`)."""
    from turtlebot3_dqn.runs import inprocess_run as evaluate  # here, not at the top: it imports pybullet
    out = Path(work) / pt.stem
    rc = evaluate.run({"model": str(pt), "out": str(out), "goals": str(goals), "overwrite": True},
                      seed=1, log=lambda m: None)
    if rc != 0:
        raise SelectionError(f"validating {pt} stopped (exit code {rc})")
    outcomes = [line.split()[5] for line in (out / "episodes.txt").read_text().splitlines()
                if line and not line.startswith("#")]
    return {"success": outcomes.count("goal") / len(outcomes), "collisions": outcomes.count("collision"),
            "timeouts": outcomes.count("timeout"), "episodes": len(outcomes)}


def best(results: list[dict]) -> dict:
    """The rule: the highest success, then the fewer collisions, then the earlier episode."""
    return max(results, key=lambda r: (r["success"], -r["collisions"], -r["episode"]))


def choose_checkpoint(train_dir: Path, prefix: str, goals: Path, every: int, log=print,
                      upto: int | None = None) -> dict:
    """Validate every candidate (cached), write selection.json; returns {"candidates": [...], "chosen": {...}}."""
    train_dir = Path(train_dir)
    cache_path = train_dir / CACHE_NAME
    try:
        cache = json.loads(cache_path.read_text()) if cache_path.exists() else {}
    except (OSError, ValueError):
        cache = {}  # a torn or foreign cache only costs a validation again
    goals_digest = hashlib.sha256(Path(goals).read_bytes()).hexdigest()
    results = []
    with tempfile.TemporaryDirectory(prefix="tb3_validation_") as work:
        for episode, pt in candidates(train_dir, prefix, every, upto):
            key = hashlib.sha256(pt.read_bytes()).hexdigest() + ":" + goals_digest
            r = dict(cache[key]) if key in cache else validate(pt, Path(goals), Path(work))
            cache[key] = dict(r)
            atomic_write(cache_path, json.dumps(cache, indent=1) + "\n", fsync=False)
            r["episode"] = episode
            results.append(r)
            log(f"episode {episode:5d}: validation success {100 * r['success']:5.1f} %, "
                f"collisions {r['collisions']}, timeouts {r['timeouts']}")
    chosen = best(results)
    log(f"chosen: episode {chosen['episode']} ({100 * chosen['success']:.1f} % on {chosen['episodes']} validation "
        f"goals)")
    selection = {"candidates": results, "chosen": chosen}
    atomic_write(train_dir / SELECTION_NAME, json.dumps(selection, indent=2) + "\n", fsync=False)
    return selection
