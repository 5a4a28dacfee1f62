#!/usr/bin/env python3
"""`make demo`: compare D2QN and D3QN on stage 3 over goals.txt, three training seeds each, end to end.

Starts ROS masters of its own on free ports (never a user's), one stage-3 simulator in lockstep per lane (two
lanes, one per core), runs `tb3_drl.py` for each shipped model (save_model/stage_3_<algo>.pt is seed 0,
stage_3_<algo>_s<k>.pt seed k) with every goal driven from the spawn point (so that a goal is the same drive for
every model and the per-goal comparison pairs like with like; `--continue-from-goal` for [DQN-eval]'s protocol), stops what it started, writes the grouped report (the algorithms compared across
seeds) and opens the comparison window when a display is available. `--goals N` uses the first N goals (the tests'
fast variant). The output folder is the demo's own: it refuses a folder it did not make, and replaces only the
runs, report and goals it wrote there before.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

from tb3_sim_bullet.harness import WORKSPACE, RosMaster, node_output, start_simulator, start_node, stop_process

MODELS = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model"
MARKER = ".made_by_make_demo"
OWNED = ("runs", "report", "goals.txt", "ros_home_0", "ros_home_1")


def model_file(stage: int, algo: str, seed: int) -> Path:
    return MODELS / (f"stage_{stage}_{algo}.pt" if seed == 0 else f"stage_{stage}_{algo}_s{seed}.pt")


def prepare_out(out: Path) -> None:
    """Make `out` the demo's folder, or refuse: never delete what the demo did not write."""
    if out.exists() and any(out.iterdir()) and not (out / MARKER).exists():
        raise SystemExit(f"demo: {out} exists and was not made by `make demo`; nothing was touched. "
                         f"Give another folder (DEMO_ARGS='--out DIR') or empty it yourself.")
    out.mkdir(parents=True, exist_ok=True)
    (out / MARKER).write_text("this folder is rewritten by `make demo` (runs/, report/, goals.txt)\n")
    for name in OWNED:
        p = out / name
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()


def run_model(cmd, master, log, timeout):
    proc = start_node(cmd, master, log_name=log)
    try:
        proc.wait(timeout)
    except subprocess.TimeoutExpired:
        stop_process(proc)
        raise RuntimeError(f"{' '.join(cmd)} did not finish within {timeout} s; log: {proc.log_path}")
    out = node_output(proc)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{out[-3000:]}")
    return out


def lane(index, jobs, stage, goals, out, lines, errors, extra):
    """One master + one lockstep simulator; runs its models one after the other."""
    master = RosMaster(home=str(out / f"ros_home_{index}")).start()
    sim = None
    try:
        sim = start_simulator(master, stage, launch=True)
        for label, model in jobs:
            run_dir = out / "runs" / label
            t0 = time.monotonic()
            log = run_model(["rosrun", "turtlebot3_dqn", "tb3_drl.py", f"_model:={model}", f"_out:={run_dir}",
                             f"_goals:={goals}", f"_label:={label}"] + extra, master, f"tb3_drl_{label}", timeout=900)
            summary = [l for l in log.splitlines() if l.startswith("summary:")]
            lines.append(f"demo: {label}: {summary[-1] if summary else '(no summary)'} "
                         f"(run took {time.monotonic() - t0:.1f} s of wall time)")
            print(lines[-1], flush=True)
    except BaseException as e:  # reported by the main thread
        errors.append(e)
    finally:
        if sim is not None:
            stop_process(sim)
        master.stop()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(WORKSPACE / "demo_out"), help="where runs and report go")
    ap.add_argument("--goals", type=int, default=0, help="use only the first N goals of goals.txt")
    ap.add_argument("--stage", type=int, default=3)
    ap.add_argument("--models", default="d2qn,d3qn", help="algorithms to compare")
    ap.add_argument("--seeds", default="0,1,2", help="training seeds of each algorithm")
    ap.add_argument("--lanes", type=int, default=2, help="simulators run side by side (one per core)")
    ap.add_argument("--continue-from-goal", action="store_true",
                    help="start each goal where the last episode ended ([DQN-eval]'s protocol) instead of from the "
                         "spawn point; the per-goal comparison then pairs drives from different start points")
    ap.add_argument("--no-window", action="store_true")
    a = ap.parse_args(argv)
    extra = [] if a.continue_from_goal else ["_reset_each_episode:=true"]
    t_start = time.monotonic()
    algos = [m for m in a.models.split(",") if m]
    seeds = [int(s) for s in a.seeds.split(",") if s]
    models = {(algo, seed): model_file(a.stage, algo, seed) for algo in algos for seed in seeds}
    missing = [str(m) for m in models.values() if not m.exists()]
    if missing:
        print(f"demo: missing shipped model(s): {', '.join(missing)} (train them with `make train STAGE={a.stage} "
              f"ALGO=... SEED=...` and ship them with tools/ship_models.py)", file=sys.stderr)
        return 2
    out = Path(a.out).resolve()
    prepare_out(out)
    goals = WORKSPACE / "goals.txt"
    if a.goals:
        lines = [l for l in goals.read_text().splitlines() if l.strip() and not l.startswith("#")][: a.goals]
        goals = out / "goals.txt"
        goals.write_text(f"# first {a.goals} goals of goals.txt\n" + "\n".join(lines) + "\n")

    label = (lambda algo, seed: algo if len(seeds) == 1 else f"{algo}_s{seed}")
    jobs = [(label(algo, seed), models[(algo, seed)]) for seed in seeds for algo in algos]
    n = max(1, min(a.lanes, len(jobs)))
    print(f"demo: {len(jobs)} runs of tb3_drl.py on stage {a.stage} ({len(algos)} algorithms x {len(seeds)} seeds), "
          f"{n} lockstep simulators side by side, masters of their own; "
          + ("each goal from where the last ended" if a.continue_from_goal else
             "each goal from the spawn point (the same drive for every model, so goals pair exactly)"))
    results, errors = [], []
    threads = [threading.Thread(target=lane, args=(i, jobs[i::n], a.stage, goals, out, results, errors, extra))
               for i in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        print(f"demo: {errors[0]}", file=sys.stderr)
        return 1
    report = out / "report"
    groups = [f"{algo}=" + ",".join(str(out / "runs" / label(algo, seed)) for seed in seeds) for algo in algos]
    cmd = [sys.executable, "-m", "tb3_eval_gui", "--report", str(report)] + groups
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                         env=dict(os.environ, QT_QPA_PLATFORM="offscreen"))
    if res.returncode != 0:
        print(res.stdout + res.stderr, file=sys.stderr)
        return res.returncode
    print(f"demo: report in {report} (summary.md, summary.csv, PNGs); runs in {out / 'runs'}")
    md = report / "summary.md"
    if md.exists():
        head = [l for l in md.read_text().splitlines() if l.strip()][:16]
        print("\n".join(head))
    viewer = f"rosrun tb3_eval_gui tb3_eval_gui {' '.join(groups)}"
    if os.environ.get("DISPLAY") and not a.no_window:
        print("demo: opening the comparison window (close it to finish)")
        subprocess.run([sys.executable, "-m", "tb3_eval_gui"] + groups)
    else:
        print(f"demo: no display; open the comparison window with:\n  {viewer}\n"
              f"or under a virtual display:\n  xvfb-run -s '-screen 0 1280x1024x24' {viewer}")
    print(f"demo: done in {time.monotonic() - t_start:.1f} s of wall time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
