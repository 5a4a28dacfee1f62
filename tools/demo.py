#!/usr/bin/env python3
"""`make demo`: compare the shipped D2QN and D3QN stage-3 models on goals.txt, end to end.

Starts its own ROS master on a free port (never a user's), the stage-3 simulator in lockstep, runs
`tb3_drl.py` for each model, stops what it started, writes the headless report, and opens the comparison
window when a display is available. `--goals N` uses the first N goals (the tests' fast variant).
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rosproc import WORKSPACE, RosMaster, node_output, start_lockstep_simulator, start_node, stop_process  # noqa: E402

MODELS = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model"


def run(cmd, master, log, timeout):
    proc = start_node(cmd, master, log_name=log)
    try:
        proc.wait(timeout)
    except subprocess.TimeoutExpired:
        stop_process(proc)
        raise SystemExit(f"demo: {' '.join(cmd)} did not finish within {timeout} s; log: {proc.log_path}")
    out = node_output(proc)
    if proc.returncode != 0:
        raise SystemExit(f"demo: {' '.join(cmd)} failed ({proc.returncode}):\n{out[-3000:]}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(WORKSPACE / "demo_out"), help="where runs and report go")
    ap.add_argument("--goals", type=int, default=0, help="use only the first N goals of goals.txt")
    ap.add_argument("--stage", type=int, default=3)
    ap.add_argument("--models", default="d2qn,d3qn")
    ap.add_argument("--no-window", action="store_true")
    a = ap.parse_args(argv)
    t_start = time.monotonic()
    out = Path(a.out).resolve()
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    goals = WORKSPACE / "goals.txt"
    if a.goals:
        lines = [l for l in goals.read_text().splitlines() if l.strip() and not l.startswith("#")][: a.goals]
        goals = out / "goals.txt"
        goals.write_text(f"# first {a.goals} goals of goals.txt\n" + "\n".join(lines) + "\n")
    models = [MODELS / f"stage_{a.stage}_{name}.pt" for name in a.models.split(",")]
    missing = [str(m) for m in models if not m.exists()]
    if missing:
        print(f"demo: missing shipped model(s): {', '.join(missing)} (train them with `make train STAGE={a.stage} "
              f"ALGO=...`)", file=sys.stderr)
        return 2

    master = RosMaster(home=str(out / "ros_home")).start()
    print(f"demo: ROS master of its own at {master.uri}")
    runs, sim = [], None
    try:
        sim = start_lockstep_simulator(master, a.stage)
        for model in models:
            label = model.stem.split("_")[-1]
            run_dir = out / "runs" / label
            t0 = time.monotonic()
            log = run(["rosrun", "turtlebot3_dqn", "tb3_drl.py", f"_model:={model}", f"_out:={run_dir}",
                       f"_goals:={goals}", f"_label:={label}"], master, f"tb3_drl_{label}", timeout=900)
            summary = [l for l in log.splitlines() if l.startswith("summary:")]
            print(f"demo: {label}: {summary[-1] if summary else '(no summary)'} [{time.monotonic() - t0:.1f} s]")
            runs.append(run_dir)
    finally:
        if sim is not None:
            stop_process(sim)
        master.stop()
    report = out / "report"
    cmd = [sys.executable, "-m", "tb3_eval_gui", "--report", str(report)] + [str(r) for r in runs]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                         env=dict(os.environ, QT_QPA_PLATFORM="offscreen"))
    if res.returncode != 0:
        print(res.stdout + res.stderr, file=sys.stderr)
        return res.returncode
    print(f"demo: report in {report} (summary.md, summary.csv, PNGs); runs in {out / 'runs'}")
    md = report / "summary.md"
    if md.exists():
        head = [l for l in md.read_text().splitlines() if l.strip()][:14]
        print("\n".join(head))
    viewer = f"rosrun tb3_eval_gui tb3_eval_gui {' '.join(str(r) for r in runs)}"
    if os.environ.get("DISPLAY") and not a.no_window:
        print("demo: opening the comparison window (close it to finish)")
        subprocess.run([sys.executable, "-m", "tb3_eval_gui"] + [str(r) for r in runs])
    else:
        print(f"demo: no display; open the comparison window with:\n  {viewer}\n"
              f"or under a virtual display:\n  xvfb-run -s '-screen 0 1280x1024x24' {viewer}")
    print(f"demo: done in {time.monotonic() - t_start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
