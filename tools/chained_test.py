#!/usr/bin/env python3
"""Test a finished sweep's chosen checkpoints chained: the test goals driven one after the other, each from where the
last one ended (the reference's protocol and tb3_drl.py's), then the seed-level report of each algorithm's seeds.

    python tools/chained_test.py training/tune/stage_4/confirm_d3qn_fast training/tune/stage_4/confirm_d2qn_fast \
        --out training/tune/stage_4/chained

For a sweep run before `chained_test` existed (a sweep with `chained_test: true` does this itself, into each trial's
eval_chained/). Each sweep's trials are evaluated together in one process (`evaluate_batch`, byte for byte the run
folders of tb3_drl.py), into OUT/<algorithm>/<algorithm>_s<seed>/; the report (tb3_eval_gui --report, with
failures.png) into OUT/report/. Run folders already there are kept (evaluate_batch resumes them).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def chosen_checkpoints(sweep: Path) -> tuple[str, list[tuple[int, Path]]]:
    """The sweep's algorithm and its trials' (seed, chosen checkpoint), by seed; SystemExit naming what is wrong."""
    found = []
    for path in sorted(sweep.glob("*/result.json")):
        try:
            r = json.loads(path.read_text())
            found.append((r["trial"]["config"]["algorithm"], r["trial"]["seed"], Path(r["checkpoint"]["path"])))
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise SystemExit(f"chained_test: {path}: not a finished trial's result ({e})") from None
    if not found:
        raise SystemExit(f"chained_test: {sweep}: no finished trial (no */result.json)")
    algos = sorted({a for a, _, _ in found})
    if len(algos) > 1:
        raise SystemExit(f"chained_test: {sweep}: trials of {', '.join(algos)}; give a sweep of one algorithm")
    return algos[0], sorted((s, p) for _, s, p in found)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sweeps", nargs="+", type=Path, help="finished sweep folders, one algorithm each")
    ap.add_argument("--out", required=True, type=Path, help="the run folders and the report")
    a = ap.parse_args(argv)
    groups = []
    for sweep in a.sweeps:
        algo, trials = chosen_checkpoints(sweep)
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
