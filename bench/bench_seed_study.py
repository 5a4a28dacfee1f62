"""Benchmark (not a test): the wall time of the whole 2 x 10 stage-3 seed study (tools/seed_study.py: training,
checkpoint choice, evaluation, report) against the same study with 20 default `train` processes, two at a time.
Figures printed and written to bench/results/seed_study.json.

    .venv/bin/python bench/bench_seed_study.py [--study training/stage_3_10seeds] [--sample-episodes 30]

The study's phases are measured (ROOT/study.json, written by tools/seed_study.py as it ran). The default route is
estimated from a measured sample, taken now on this machine: two default `train` processes side by side (the 2
cores), each resuming one of the study's checkpoints of the middle of training (so the episodes and the per-step
cost are those of a trained policy, not of the first episodes) for --sample-episodes episodes; their mean steps/s is
the default rate r per process. The 20 default trainings, two at a time, would take (the study's env steps, summed
over its seeds) / (2 r). Its choice, evaluation and report are counted at the study's own cost (the same code runs
them either way), so the ratio's only difference is the training. Target: study / default route <= 1/8.
"""
from __future__ import annotations

import argparse
import csv
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RATE = re.compile(r"\((\d+) steps/s\)")


def study_steps(study: Path) -> tuple[int, int, int]:
    """(env steps, episodes, seeds) summed over the study's trainings."""
    steps = episodes = seeds = 0
    for path in sorted(study.glob("*/seed_*/training.csv")):
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        steps += sum(int(r["steps"]) for r in rows)
        episodes += len(rows)
        seeds += 1
    return steps, episodes, seeds


def mid_checkpoints(study: Path, n: int = 2) -> list[tuple[str, Path]]:
    """(algorithm, checkpoint) of the middle of n trainings, one per algorithm where possible."""
    picks = []
    for algo_dir in sorted(p for p in study.iterdir() if p.is_dir() and p.name != "logs"):
        for seed_dir in sorted(algo_dir.glob("seed_*")):
            cps = sorted((int(m.group(1)), p) for p in seed_dir.glob("stage_*_*.pt")
                         if (m := re.fullmatch(r"stage_\d+_(\d+)", p.stem)))
            if cps:
                picks.append((algo_dir.name, cps[len(cps) // 2][1]))
                break
    return picks[:n]


def default_rate(picks, episodes: int) -> list[float]:
    """steps/s of default `train` processes side by side, each resuming one checkpoint for `episodes` episodes."""
    with tempfile.TemporaryDirectory(prefix="tb3_bench_study_") as tmp:
        procs = []
        for i, (algo, pt) in enumerate(picks):
            meta = json.loads(pt.with_suffix(".json").read_text())
            save = Path(tmp) / f"d{i}"
            save.mkdir()
            cmd = [sys.executable, "-m", "turtlebot3_dqn.train", "--stage", str(meta["stage"]), "--algo", algo,
                   "--seed", str(meta["seed"]), "--resume", str(pt), "--episodes", str(meta["episode"] + episodes),
                   "--save-every", "0", "--no-tensorboard", "--quiet", "--save-dir", str(save)]
            procs.append(subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT))
        rates = []
        for p in procs:
            out, err = p.communicate(timeout=3600)
            m = RATE.search(out)
            if p.returncode != 0 or not m:
                raise SystemExit(f"bench_seed_study: {' '.join(p.args)} failed: {out[-500:]} {err[-500:]}")
            rates.append(float(m.group(1)))
    return rates


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--study", type=Path, default=ROOT / "training" / "stage_3_10seeds")
    ap.add_argument("--sample-episodes", type=int, default=30)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "seed_study.json"))
    a = ap.parse_args(argv)
    record = a.study / "study.json"
    if not record.exists():  # a fresh clone: the study's trainings are not shipped (only its chosen models)
        why = f"{record} does not exist: run tools/seed_study.py first (about an hour on 2 cores)"
        print(f"bench_seed_study: skipped: {why}")
        Path(a.out).parent.mkdir(parents=True, exist_ok=True)
        Path(a.out).write_text(json.dumps({"skipped": why}, indent=2) + "\n")
        return 0
    phases = json.loads(record.read_text())
    steps, episodes, seeds = study_steps(a.study)
    picks = mid_checkpoints(a.study)
    rates = default_rate(picks, a.sample_episodes)
    r = sum(rates) / len(rates)
    train_study = phases["train"]["wall_seconds"]
    rest = sum(phases[k]["wall_seconds"] for k in ("select", "evaluate", "report") if k in phases)
    default_train = steps / (2 * r)
    study_total, default_total = train_study + rest, default_train + rest
    result = {"seeds": seeds, "env_steps": steps, "episodes": episodes, "phases": phases,
              "sample": {"checkpoints": [str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p)
                                         for _, p in picks],
                         "episodes": a.sample_episodes, "default_steps_per_s": rates},
              "study_training_seconds": train_study, "study_training_steps_per_s": steps / train_study,
              "default_training_seconds_estimated": default_train, "rest_seconds": rest,
              "study_total_seconds": study_total, "default_total_seconds_estimated": default_total,
              "ratio_study_over_default": study_total / default_total,
              "ratio_training_only": train_study / default_train}
    print(f"study: {seeds} seeds, {steps} env steps; training {train_study / 60:.1f} min "
          f"({steps / train_study:.0f} seed-steps/s on 2 cores), choice + evaluation + report {rest / 60:.1f} min")
    print(f"default route (estimated): 2 x default train at {r:.0f} steps/s each (measured now: "
          f"{', '.join(f'{x:.0f}' for x in rates)}), training {default_train / 60:.1f} min")
    print(f"study / default route: {result['ratio_study_over_default']:.3f} in all (target <= 0.125), "
          f"{result['ratio_training_only']:.3f} for the training alone")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
