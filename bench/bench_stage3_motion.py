#!/usr/bin/env python3
"""Stage 3's moving group: its mean turning rate, and what the Gazebo-like motion costs.

  lockstep    mean rate of the scripted kicks (0.5 rad/s every 0.115 s of sim time, braked by friction) over 120 s
              of sim time, in the core (what lockstep runs and in-process training see)
  real time   mean rate over 20 s of sim time at real_time_factor 1 with the script on and a mover node driving the
              group through /gazebo/set_model_state (it takes the group over): ours (`moving_obstacle`) and the
              reference's loop restated (tests/reference_style_mover.py); Gazebo: ~0.10 rad/s
  cost        core control periods per wall second on stage_3 and on stage_3:kinematic, side by side (ratio)

Usage: bench/bench_stage3_motion.py [--out bench/results/stage3_motion.json] [--quick]
"""
import argparse
import json
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
WORKSPACE = HERE.parent


def core_rate(seconds):
    from tb3_sim_bullet.simulator import Simulator
    from tb3_sim_bullet.transforms import yaw_from_quat
    with Simulator("stage_3") as sim:
        prev, total = 0.0, 0.0
        for _ in range(round(seconds * 30)):
            sim.tick()
            y = yaw_from_quat(sim.get_model_state("obstacle")[0][3:7])
            total += math.atan2(math.sin(y - prev), math.cos(y - prev))
            prev = y
    return total / seconds


def realtime_rate(mover_argv, seconds):
    import subprocess
    from tb3_sim_bullet.harness import RosMaster, node_output, start_node, start_simulator, stop_process
    master = RosMaster().start()
    sim = mover = None
    try:
        sim = start_simulator(master, 3, lockstep=False, params={"real_time_factor": 1.0}, log_name="sim")
        mover = start_node(mover_argv, master, log_name="mover")
        deadline = time.monotonic() + 60
        while "now driven by set_model_state" not in node_output(sim):
            if time.monotonic() > deadline:
                raise TimeoutError("waited 60 s for the mover to take the group over")
            time.sleep(0.1)
        probe = subprocess.run([sys.executable, __file__, "--probe", str(seconds)], env=master.env,
                               capture_output=True, text=True, timeout=seconds * 5 + 60)
        if probe.returncode != 0:
            raise RuntimeError(probe.stderr[-2000:])
        return json.loads(probe.stdout.strip().splitlines()[-1])
    finally:
        if mover is not None:
            stop_process(mover)
        if sim is not None:
            stop_process(sim)
        master.stop()


def probe(seconds):
    """In its own process (one rospy node per process): sample the group's yaw by the stamped service."""
    import rospy
    from gazebo_msgs.srv import GetModelState
    rospy.init_node("bench_probe", anonymous=True, disable_signals=True)
    get = rospy.ServiceProxy("/gazebo/get_model_state", GetModelState)

    from tb3_sim_bullet.transforms import yaw_from_quat

    def yaw(r):
        q = r.pose.orientation
        return yaw_from_quat((q.x, q.y, q.z, q.w))
    r = get("obstacle", "")
    t0 = t = r.header.stamp.to_sec()
    prev, total = yaw(r), 0.0
    while t - t0 < seconds:
        time.sleep(0.05)
        r = get("obstacle", "")
        y = yaw(r)
        total += math.atan2(math.sin(y - prev), math.cos(y - prev))
        prev, t = y, r.header.stamp.to_sec()
    print(json.dumps({"rate": total / (t - t0), "sim_seconds": t - t0}))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(HERE / "results" / "stage3_motion.json"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--probe", type=float, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.probe:
        probe(a.probe)
        return 0
    from bench_sim import bench_core
    periods = 2000 if a.quick else 10000
    res = {"lockstep_rate_rad_s": core_rate(120.0)}
    print(f"lockstep (scripted kicks, 120 s of sim time): {res['lockstep_rate_rad_s']:.4f} rad/s", flush=True)
    seconds = 10.0 if a.quick else 20.0
    for name, argv in (("ours", ["rosrun", "turtlebot3_dqn", "moving_obstacle"]),
                       ("reference_loop", [sys.executable, str(WORKSPACE / "tests" / "reference_style_mover.py")])):
        r = realtime_rate(argv, seconds)
        res[f"realtime_rate_{name}_rad_s"] = r["rate"]
        print(f"real time x1 under the {name} mover ({r['sim_seconds']:.1f} s of sim time): {r['rate']:.4f} rad/s",
              flush=True)
    kick = bench_core("stage_3", periods)["periods_per_s"]
    kin = bench_core("stage_3:kinematic", periods)["periods_per_s"]
    res.update(core_periods_per_s_kicks=kick, core_periods_per_s_kinematic=kin, kicks_over_kinematic=kick / kin)
    print(f"core control periods/s: kicks {kick:,.0f}, kinematic {kin:,.0f} (ratio {kick / kin:.2f}; target: "
          f"kicks >= 5,000)", flush=True)
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
