#!/usr/bin/env python3
"""Test a finished sweep's chosen checkpoints chained: the test goals driven one after the other, each from where the
last one ended (the reference's protocol and tb3_drl.py's), then the seed-level report of each algorithm's seeds.

    python tools/chained_test.py training/tune/stage_4/confirm_d3qn_fast training/tune/stage_4/confirm_d2qn_fast \
        --out training/tune/stage_4/chained

For a sweep run before `chained_test` existed (a sweep with `chained_test: true` does this itself, into each trial's
eval_chained/). Each algorithm's trials are evaluated together in one process (`evaluate_batch`, byte for byte the run
folders of tb3_drl.py), into OUT/<algorithm>/<algorithm>_s<seed>/; the report (tb3_eval_gui --report, with
failures.png) into OUT/report/. Run folders already there are kept (evaluate_batch resumes them).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from ship_models import sweep_trials  # tools/ is the script's folder, so first on sys.path
from turtlebot3_dqn.runs.selection import SelectionError

ROOT = Path(__file__).resolve().parents[1]


def chosen_checkpoints(sweep: Path) -> dict[str, list[tuple[int, Path]]]:
    """Per algorithm, its trials' (seed, chosen checkpoint) by seed (ship_models.sweep_trials: the finished trials);
    SystemExit naming what is wrong."""
    try:
        results = sweep_trials(sweep, mixed_ok=True)
    except SelectionError as e:
        raise SystemExit(f"chained_test: {e}") from None
    by_algo: dict[str, list[tuple[int, Path]]] = {}
    for r in results:
        by_algo.setdefault(r["trial"]["config"]["algorithm"], []).append((r["trial"]["seed"],
                                                                         Path(r["checkpoint"]["path"])))
    return {algo: sorted(trials) for algo, trials in by_algo.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sweeps", nargs="+", type=Path, help="finished sweep folders (each algorithm from one of them)")
    ap.add_argument("--out", required=True, type=Path, help="the run folders and the report")
    a = ap.parse_args(argv)
    groups = []
    by_algo: dict[str, list[tuple[int, Path]]] = {}
    for sweep in a.sweeps:
        for algo, trials in chosen_checkpoints(sweep).items():
            if algo in by_algo:
                raise SystemExit(f"chained_test: {sweep}: {algo} trials again (each algorithm from one sweep)")
            by_algo[algo] = trials
    for algo, trials in by_algo.items():
        labels = [f"{algo}_s{s}" for s, _ in trials]
        subprocess.run([sys.executable, "-m", "turtlebot3_dqn.evaluate_batch", "--models", *[str(p) for _, p in trials],
                        "--labels", *labels, "--out-root", str(a.out / algo), "--quiet"], check=True, cwd=ROOT)
        groups.append(f"{algo}=" + ",".join(str(a.out / algo / label) for label in labels))
    subprocess.run([sys.executable, "-m", "tb3_eval_gui", "--report", str(a.out / "report"), *groups], check=True,
                   cwd=ROOT)
    print(f"chained_test: report {a.out / 'report' / 'summary.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
