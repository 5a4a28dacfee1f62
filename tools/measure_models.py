#!/usr/bin/env python3
"""Measure models with tb3_drl.py through ROS (lockstep) on their stage's test goals; print the README table.

    python tools/measure_models.py                       # every shipped save_model/stage_N_<algo>.pt
    python tools/measure_models.py --extra 3:d3qn:s1:training/stage_3_d3qn_s1/stage_3_275.pt ...
    python tools/measure_models.py --only stage_4_tuned_d3qn stage_4_tuned_d2qn   # some shipped models

Each model's episodes.txt and run.json are kept in save_model/eval/<name>/ (the step files are not: they are
re-made by running the same command). One simulator per stage, started on a master of our own.
"""
import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from tb3_sim_bullet.harness import WORKSPACE, RosMaster, start_simulator, stop_process

SAVE = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model"


def measure_stage(stage, models, work: Path):
    master = RosMaster(home=str(work / f"ros_{stage}")).start()
    try:
        sim = start_simulator(master, stage, launch=True)
    except BaseException:
        master.stop()
        raise
    out = {}
    try:
        for name, model in models:
            run = work / name
            res = subprocess.run(["rosrun", "turtlebot3_dqn", "tb3_drl.py", f"_model:={model}", f"_out:={run}",
                                  f"_label:={name}"], env=master.env, capture_output=True, text=True, timeout=1200)
            if res.returncode != 0:
                raise SystemExit(f"{name}: {res.stdout[-1500:]}{res.stderr[-1500:]}")
            keep = SAVE / "eval" / name
            keep.mkdir(parents=True, exist_ok=True)
            for f in ("episodes.txt", "run.json"):
                shutil.copyfile(run / f, keep / f)
            rows = [l.split() for l in (run / "episodes.txt").read_text().splitlines() if not l.startswith("#")]
            out[name] = {"goals": len(rows), "success": sum(r[5] == "goal" for r in rows),
                         "collisions": sum(r[5] == "collision" for r in rows),
                         "timeouts": sum(r[5] == "timeout" for r in rows)}
            print(f"{name}: {out[name]}", flush=True)
    finally:
        stop_process(sim)
        master.stop()
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--extra", nargs="*", default=[], help="STAGE:ALGO:TAG:PATH of more checkpoints to measure")
    ap.add_argument("--only-extra", action="store_true")
    ap.add_argument("--stages", default="", help="measure only the shipped models of these stages, e.g. 2,4")
    ap.add_argument("--only", nargs="+", default=[], metavar="NAME", help="measure only these shipped models")
    a = ap.parse_args()
    missing = [n for n in a.only if not (SAVE / f"{n}.pt").is_file()]
    if missing:
        ap.error(f"--only: no shipped model {', '.join(missing)} in {SAVE}")
    by_stage = {}
    if not a.only_extra:
        for pt in sorted(SAVE.glob("stage_*_*.pt")):
            stage = int(pt.stem.split("_")[1])
            if a.stages and str(stage) not in a.stages.split(",") or a.only and pt.stem not in a.only:
                continue
            by_stage.setdefault(stage, []).append((pt.stem, pt))
    for spec in a.extra:
        stage, algo, tag, path = spec.split(":", 3)
        by_stage.setdefault(int(stage), []).append((f"stage_{stage}_{algo}_{tag}", Path(path).resolve()))
    results = {}
    with tempfile.TemporaryDirectory() as work:
        for stage in sorted(by_stage):
            results.update(measure_stage(stage, by_stage[stage], Path(work)))
    summary = SAVE / "eval" / "measured.json"
    old = json.loads(summary.read_text()) if summary.exists() else {}
    old.update(results)
    summary.write_text(json.dumps(old, indent=2, sort_keys=True) + "\n")
    print("\n| model | test goals | success | collisions | timeouts | training episodes (chosen / run) | training wall time to the chosen checkpoint |")
    print("|---|---|---|---|---|---|---|")
    for name in sorted(old):
        r = old[name]
        meta_path = SAVE / f"{name}.json"
        tr = json.loads(meta_path.read_text()).get("training", {}) if meta_path.exists() else {}
        train = f"{tr.get('episodes', '-')} / {tr.get('episodes_run', '-')}" if tr else "-"
        wall = f"{tr['wall_seconds'] / 60:.1f} min" if tr else "-"
        print(f"| {name} | {r['goals']} | {100 * r['success'] / r['goals']:.1f} % | {r['collisions']} | "
              f"{r['timeouts']} | {train} | {wall} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
