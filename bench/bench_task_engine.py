"""Benchmark (not a test): does reading the task from a preset cost training speed? Figures printed and written to
bench/results/task_engine.json.

    .venv/bin/python bench/bench_task_engine.py [--base 2e5fa8f] [--episodes 40] [--rounds 3]

Trains the reference stage-1 D3QN (seed 0, fixed noise) with the code of `--base` (the last commit before task
presets, checked out into a temporary git worktree) and with this checkout, alternately, `--rounds` times each, in
separate processes on the same machine, and compares the loops' env steps per second (train.py's own figure, which
leaves out imports) as a ratio: new / old. It also checks that both write the same training.csv.
"""
from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASE = "2e5fa8f"  # main before the task presets (issue 12)


def train(src_root: Path, save: Path, episodes: int) -> tuple[float, str]:
    pythonpath = f"{src_root / 'src/turtlebot3_dqn/src'}:{src_root / 'src/tb3_sim_bullet/src'}"
    cmd = [sys.executable, "-m", "turtlebot3_dqn.train", "--stage", "1", "--algo", "d3qn", "--seed", "0",
           "--episodes", str(episodes), "--save-dir", str(save), "--save-every", "0", "--noise-seeding", "fixed",
           "--quiet"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=1800, cwd=save.parent,
                         env={"PYTHONPATH": pythonpath, "PATH": "/usr/bin:/bin", "HOME": str(save.parent)})
    m = re.search(r"\((\d+) steps/s\)", res.stdout)
    if res.returncode != 0 or not m:
        raise RuntimeError(f"training with {src_root} failed: {res.stdout[-500:]} {res.stderr[-500:]}")
    rows = [",".join(line.split(",")[:8]) for line in (save / "training.csv").read_text().splitlines()]
    return float(m.group(1)), "\n".join(rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", default=BASE)
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "task_engine.json"))
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="tb3_bench_task_") as tmp:
        tmp = Path(tmp)
        old = tmp / "base"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(old), a.base], check=True)
        try:
            rates = {"base": [], "presets": []}
            csvs = {}
            for r in range(a.rounds):
                for name, root in (("base", old), ("presets", ROOT)):
                    rate, csv = train(root, tmp / f"{name}_{r}", a.episodes)
                    rates[name].append(rate)
                    csvs.setdefault(name, csv)
                    print(f"round {r + 1}: {name:8s} {rate:6.0f} env steps/s", flush=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(old)], check=False)
    old_med, new_med = statistics.median(rates["base"]), statistics.median(rates["presets"])
    result = {"base": a.base, "episodes": a.episodes, "rounds": a.rounds, "steps_per_s": rates,
              "median_base": old_med, "median_presets": new_med, "ratio_presets_over_base": new_med / old_med,
              "same_training_csv": csvs["base"] == csvs["presets"]}
    print(f"training speed, reference stage-1 D3QN: presets {new_med:.0f} / base {old_med:.0f} env steps/s = "
          f"ratio {new_med / old_med:.3f}; same training.csv: {result['same_training_csv']}")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(result, indent=2) + "\n")
    return 0 if result["same_training_csv"] else 1


if __name__ == "__main__":
    sys.exit(main())
