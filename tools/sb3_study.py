#!/usr/bin/env python3
"""Stable-Baselines3's DQN against ours on one task, seed by seed, with the same env-step budget, evaluated by the
same code and compared by the evaluation package's report.

    .venv/bin/python tools/sb3_study.py --seeds 0-4 --episodes 300 --work study_sb3 [--preset stage_1] [--algo dqn]

Per seed s (WORK/ours_s<s>, WORK/sb3_s<s>):
1. ours: `python -m turtlebot3_dqn.train --preset P --algo A --seed s --episodes E` into ours_s<s>/train;
2. SB3: examples/sb3_dqn_stage1.py --seed s with as many env steps as our training took (training.csv's steps
   summed; `--sb3-steps N` fixes them instead), into sb3_s<s> (its model, training.csv, eval/);
3. both evaluated on the task's test goals (or --goals) with our evaluation code into <...>/eval (run folders of
   `python -m turtlebot3_dqn.evaluate`; --reset-each-episode drives each goal from the spawn point);
then `tb3_eval_gui --report WORK/report ours=... sb3=...` over the seeds, and WORK/study.json / study.md: per seed
the steps, the training wall time and the success on the test goals of each.
A step whose output is complete is skipped, so an interrupted study continues where it stopped (a training that
was cut off is replaced: train --overwrite). Each step is a process of its own.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "sb3_dqn_stage1.py"


def seed_list(text: str) -> list[int]:
    """'0-4' or '0,2,5' (or a mix) -> [0, 1, 2, 3, 4]."""
    out: list[int] = []
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        if not lo.isdigit() or (sep and not hi.isdigit()):
            raise argparse.ArgumentTypeError(f"--seeds {text!r}: expected e.g. 0-4 or 0,2,5")
        out += list(range(int(lo), int(hi) + 1)) if sep else [int(lo)]
    return out


def run(cmd: list[str], log) -> float:
    """Run a step; its wall seconds. A failure stops the study with the step's last output."""
    log("$ " + " ".join(str(c) for c in cmd))
    t0 = time.monotonic()
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, cwd=ROOT)
    if res.returncode != 0:
        raise SystemExit(f"sb3_study: step failed (exit {res.returncode}): {' '.join(map(str, cmd))}\n"
                         f"{res.stdout[-2000:]}{res.stderr[-2000:]}")
    for line in res.stdout.splitlines():
        if line.startswith(("summary", "sb3_dqn:", "trained", "training")):
            log("  " + line)
    return time.monotonic() - t0


def finished_run(folder: Path) -> bool:
    """A run folder whose run.json says it finished."""
    try:
        return bool(json.loads((folder / "run.json").read_text()).get("finished"))
    except (OSError, ValueError):
        return False


def success(folder: Path) -> tuple[int, int]:
    """(goals reached, episodes) of a finished run folder's episodes.txt."""
    rows = [line.split() for line in (folder / "episodes.txt").read_text().splitlines()
            if line.strip() and not line.startswith("#")]
    return sum(r[5] == "goal" for r in rows), len(rows)


def training_steps(csv_path: Path) -> int:
    with open(csv_path, newline="") as f:
        return sum(int(row["steps"]) for row in csv.DictReader(f))


def eval_args(a) -> list[str]:
    out = ["--goals", a.goals] if a.goals else []
    return out + (["--reset-each-episode"] if a.reset_each_episode else [])


def study_seed(a, seed: int, log) -> dict:
    py = sys.executable
    ours, sb3 = a.work / f"ours_s{seed}", a.work / f"sb3_s{seed}"
    train_dir = ours / "train"
    row: dict = {"seed": seed}
    prefix = a.preset  # the checkpoint prefix of a preset is its name (stage_N for the reference stages)
    final = train_dir / f"{prefix}_{a.episodes}.pt"
    if not final.exists():
        row["ours_train_seconds"] = run([py, "-m", "turtlebot3_dqn.train", "--preset", a.preset, "--algo", a.algo,
                                         "--seed", seed, "--episodes", a.episodes, "--save-dir", train_dir,
                                         "--save-every", 0, "--no-tensorboard", "--overwrite", "--quiet",
                                         *a.train_arg], log)
    row["steps"] = training_steps(train_dir / "training.csv")
    if not finished_run(ours / "eval"):
        run([py, "-m", "turtlebot3_dqn.evaluate", "--model", final, "--out", ours / "eval", "--label",
             f"ours_{a.algo}", "--overwrite", "--quiet", *eval_args(a)], log)
    steps = a.sb3_steps or row["steps"]
    row["sb3_steps"] = steps
    if a.skip_sb3:
        goals, episodes = success(ours / "eval")
        row.update(ours_success=goals / episodes if episodes else float("nan"), ours_goals=goals,
                   test_episodes=episodes, sb3_steps=0, sb3_success=float("nan"), sb3_goals=0)
        return row
    if not finished_run(sb3 / "eval"):
        row["sb3_seconds"] = run([py, EXAMPLE, "--out", sb3, "--preset", a.preset, "--steps", steps, "--seed", seed,
                                  "--overwrite", "--quiet", *eval_args(a), *a.sb3_arg], log)
    for name, folder in (("ours", ours / "eval"), ("sb3", sb3 / "eval")):
        goals, episodes = success(folder)
        row[f"{name}_success"] = goals / episodes if episodes else float("nan")
        row[f"{name}_goals"], row["test_episodes"] = goals, episodes
    return row


def earlier_rows(path: Path) -> dict[int, dict]:
    """The rows of an earlier run of this study, by seed (none if there was none)."""
    if not path.exists():
        return {}
    try:
        return {int(r["seed"]): r for r in json.loads(path.read_text())["seeds"]}
    except (ValueError, KeyError, TypeError) as e:
        raise SystemExit(f"sb3_study: {path}: not a study record ({e}); move it away to start the study "
                         f"afresh") from None


def write_summary(a, rows: list[dict]) -> None:
    """study.json and study.md over every seed recorded so far (a study run on some seeds keeps the others')."""
    merged = earlier_rows(a.work / "study.json")
    merged.update({r["seed"]: r for r in rows})
    rows = [merged[s] for s in sorted(merged)]
    (a.work / "study.json").write_text(json.dumps({"preset": a.preset, "algo": a.algo, "episodes": a.episodes,
                                                   "seeds": rows}, indent=2) + "\n")
    lines = [f"# SB3 DQN vs ours ({a.algo}) on {a.preset}: {a.episodes} training episodes of ours, SB3 with the same "
             f"env steps" if not a.sb3_steps else f"# SB3 DQN ({a.sb3_steps} steps) vs ours ({a.algo}, "
             f"{a.episodes} episodes) on {a.preset}", "",
             "| seed | env steps (ours) | env steps (SB3) | success ours | success SB3 |", "|---|---|---|---|---|"]
    for r in rows:
        sb3 = "-" if not r["sb3_steps"] else f"{100 * r['sb3_success']:.1f} %"
        lines.append(f"| {r['seed']} | {r['steps']} | {r['sb3_steps'] or '-'} | {100 * r['ours_success']:.1f} % | "
                     f"{sb3} |")
    lines += ["", "The evaluation package's comparison: report/summary.md."]
    (a.work / "study.md").write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--work", type=Path, required=True, help="the study's folder")
    ap.add_argument("--seeds", type=seed_list, default=seed_list("0-4"), help="training seeds (default 0-4)")
    ap.add_argument("--preset", default="stage_1", help="task preset (default stage_1)")
    ap.add_argument("--algo", default="dqn", help="our algorithm (default dqn: the same method as SB3's DQN)")
    ap.add_argument("--episodes", type=int, default=300, help="our training episodes (default 300)")
    ap.add_argument("--sb3-steps", type=int, default=0, help="SB3 env steps (default 0: as many as ours took)")
    ap.add_argument("--goals", default="", help="test goals file (default: the task's)")
    ap.add_argument("--reset-each-episode", action="store_true", help="drive each test goal from the spawn point")
    ap.add_argument("--train-arg", action="append", default=[], help="one more argument for our train (repeatable, "
                                                                      "e.g. --train-arg=--fast)")
    ap.add_argument("--sb3-arg", action="append", default=[], help="one more argument for the SB3 example")
    ap.add_argument("--no-report", action="store_true", help="skip tb3_eval_gui --report")
    ap.add_argument("--skip-sb3", action="store_true", help="train and evaluate only ours (e.g. another algorithm "
                                                            "of ours beside an earlier study's SB3 runs)")
    a = ap.parse_args(argv)
    a.work.mkdir(parents=True, exist_ok=True)
    log = lambda m: print(m, flush=True)  # noqa: E731
    rows = []
    earlier = earlier_rows(a.work / "study.json")
    for seed in a.seeds:
        # a skipped step measured nothing this time: keep the wall time the earlier run of the study recorded
        rows.append({**earlier.get(seed, {}), **study_seed(a, seed, log)})
        write_summary(a, rows)
        r = rows[-1]
        log(f"seed {seed}: {r['steps']} steps; success ours {100 * r['ours_success']:.1f} %" +
            ("" if a.skip_sb3 else f", SB3 {100 * r['sb3_success']:.1f} %"))
    if not a.no_report:
        groups = [f"ours={','.join(str(a.work / f'ours_s{s}' / 'eval') for s in a.seeds)}"]
        if not a.skip_sb3:
            groups.append(f"sb3={','.join(str(a.work / f'sb3_s{s}' / 'eval') for s in a.seeds)}")
        os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
        run([sys.executable, "-m", "tb3_eval_gui", "--report", a.work / "report", *groups], log)
    log(f"sb3_study: {a.work / 'study.md'}" + ("" if a.no_report else f", {a.work / 'report' / 'summary.md'}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
