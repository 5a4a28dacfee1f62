#!/usr/bin/env python3
"""`make bench`: run every benchmark in bench/ (bench_*.py), print their figures and collect them in one file.

Each benchmark writes its own JSON (--out); this runner merges them into bench/results/all.json with the
machine and the time of the run. Figures are ratios or rates measured side by side in one run, since the
machine is shared and noisy."""
import datetime
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main() -> int:
    results_dir = HERE / "results"
    results_dir.mkdir(exist_ok=True)
    merged = {"when": datetime.datetime.now().isoformat(timespec="seconds"), "machine": platform.platform(),
              "cpus": os.cpu_count(), "benchmarks": {}}
    failed = []
    for script in sorted(HERE.glob("bench_*.py")):
        out = results_dir / f"{script.stem[len('bench_'):]}.json"
        print(f"== {script.name}", flush=True)
        res = subprocess.run([sys.executable, str(script), "--out", str(out)], timeout=1800)
        if res.returncode != 0 or not out.exists():
            failed.append(script.name)
            continue
        merged["benchmarks"][script.stem] = json.loads(out.read_text())
    (results_dir / "all.json").write_text(json.dumps(merged, indent=2) + "\n")
    print(f"figures written to {results_dir / 'all.json'}")
    if failed:
        print("failed: " + ", ".join(failed), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
