#!/usr/bin/env python3
"""`make bench`: run every benchmark in bench/ (bench_*.py), print their figures, judge them and collect them in one
file.

Each benchmark writes its own JSON (--out); this runner merges them into bench/results/all.json with the
machine (core count, CPU model) and the time of the run, prints PASS or FAIL per target of bench/targets.py and
exits 1 when a target fails or a benchmark does not run. It is not a test: CI does not run it."""
import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

from targets import judge, line, machine  # bench/targets.py (the script's directory is on sys.path)

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args(argv)
    results_dir = HERE / "results"
    results_dir.mkdir(exist_ok=True)
    merged = {"when": datetime.datetime.now().isoformat(timespec="seconds"), "machine": platform.platform(),
              "cpus": os.cpu_count(), **machine(), "benchmarks": {}}
    failed = []
    for script in sorted(HERE.glob("bench_*.py")):
        out = results_dir / f"{script.stem[len('bench_'):]}.json"
        print(f"== {script.name}", flush=True)
        res = subprocess.run([sys.executable, str(script), "--out", str(out)], timeout=1800)
        if res.returncode != 0 or not out.exists():
            failed.append(script.name)
            continue
        merged["benchmarks"][script.stem] = json.loads(out.read_text())
    merged["verdicts"] = verdicts = judge(merged["benchmarks"])
    (results_dir / "all.json").write_text(json.dumps(merged, indent=2) + "\n")
    print(f"== targets (machine-dependent ones on {merged['cores']} cores, {merged['cpu_model']})")
    for v in verdicts:
        print(line(v))
    bad = [v for v in verdicts if v["verdict"] != "PASS"]
    print(f"{len(verdicts) - len(bad)} of {len(verdicts)} targets met; figures and verdicts in "
          f"{results_dir / 'all.json'}")
    if failed:
        print("benchmarks that failed to run: " + ", ".join(failed), file=sys.stderr)
    return 1 if bad or failed else 0


if __name__ == "__main__":
    sys.exit(main())
