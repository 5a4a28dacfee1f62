#!/usr/bin/env python3
"""Wall time of a 99-goal tb3_drl.py run of one shipped model in lockstep (target <= 30 s), per stage.

Starts its own master and simulator, runs `rosrun turtlebot3_dqn tb3_drl.py` as a user would (process start and
model load included), and compares with the run's own sim time, which is what the same run takes at real time.
    python bench/bench_drl.py [--stages 1,3] [--algo d3qn] [--out bench/results/drl.json]
"""
import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tb3_sim_bullet.harness import WORKSPACE, RosMaster, start_simulator, stop_process


def one_run(stage: int, algo: str, work: Path) -> dict:
    model = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model" / f"stage_{stage}_{algo}.pt"
    master = RosMaster(home=str(work / f"ros_{stage}")).start()
    try:
        sim = start_simulator(master, stage, launch=True)
    except BaseException:
        master.stop()
        raise
    try:
        out = work / f"run_{stage}"
        t0 = time.monotonic()
        res = subprocess.run(["rosrun", "turtlebot3_dqn", "tb3_drl.py", f"_model:={model}", f"_out:={out}"],
                             env=master.env, capture_output=True, text=True, timeout=900)
        wall = time.monotonic() - t0
        if res.returncode != 0:
            raise SystemExit(res.stdout[-2000:] + res.stderr[-2000:])
    finally:
        stop_process(sim)
        master.stop()
    rows = [l.split() for l in (out / "episodes.txt").read_text().splitlines() if not l.startswith("#")]
    sim_seconds = sum(float(r[3]) for r in rows)
    steps = sum(len((out / f"{i}.txt").read_text().splitlines()) - 2 for i in range(len(rows)))
    return {"stage": stage, "model": model.name, "goals": len(rows), "wall_seconds": round(wall, 2),
            "sim_seconds": round(sim_seconds, 1), "steps": steps, "speedup_vs_real_time": round(sim_seconds / wall, 1),
            "steps_per_wall_second": round(steps / wall, 1),
            "success": sum(r[4] == "True" for r in rows)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stages", default="1,3")
    ap.add_argument("--algo", default="d3qn")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "drl.json"))
    a = ap.parse_args()
    results = []
    with tempfile.TemporaryDirectory() as work:
        for stage in map(int, a.stages.split(",")):
            r = one_run(stage, a.algo, Path(work))
            results.append(r)
            print(f"stage {stage} {r['model']}: {r['goals']} goals in {r['wall_seconds']} s wall "
                  f"({r['sim_seconds']} s sim = {r['speedup_vs_real_time']}x real time, "
                  f"{r['steps_per_wall_second']} steps/s), target <= 30 s", flush=True)
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps({"tb3_drl_99_goals": results}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
