#!/usr/bin/env python3
"""Simulator speed: core control periods per wall second, ROS lockstep round trips, measured real-time factor.

  core        a control period = 6 ticks (0.2 s of sim time) + one scan, driven by a random policy that resets on
              collision (min range < 0.13 m or -inf), per stage, without ROS
  lockstep    cmd_vel -> scan round trips per wall second of a client that keeps its subscriptions (scan and
              odom, tcp_nodelay), against the real node on a master of its own; also with use_sim_time, where
              the client also receives /clock at every tick
  real time   sim seconds per wall second on /clock at real_time_factor 1 and 10 (and 0 = as fast as possible)

Usage: bench/bench_sim.py [--out bench/results/sim.json] [--quick]
"""
import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
WORKSPACE = HERE.parent


def bench_core(stage, periods):
    import numpy as np
    from tb3_sim_bullet.simulator import Simulator
    rng = np.random.default_rng(1)
    actions = [-1.5, -0.75, 0.0, 0.75, 1.5]
    with Simulator(stage, seed=0) as sim:
        def run(n):
            resets = 0
            for _ in range(n):
                sim.set_cmd(0.15, actions[rng.integers(5)])
                sim.advance(6)
                r = sim.scan()
                if np.isneginf(r).any() or r.min() < 0.13:
                    sim.reset()
                    resets += 1
            return resets
        run(200)  # warm up
        t = time.perf_counter()
        resets = run(periods)
        dt = time.perf_counter() - t
    return {"periods_per_s": periods / dt, "periods": periods, "resets": resets}


def client(mode, n):
    """Runs in its own process (rospy: one node per process; use_sim_time is read at init)."""
    import rospy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan
    rospy.init_node("bench_client", anonymous=True, disable_signals=True)
    got = threading.Event()
    rospy.Subscriber("/scan", LaserScan, lambda m: got.set(), queue_size=1, tcp_nodelay=True)
    odom = rospy.Subscriber("/odom", Odometry, lambda m: None, queue_size=1, tcp_nodelay=True)
    pub = rospy.Publisher("/cmd_vel", Twist, queue_size=1, tcp_nodelay=True)
    deadline = time.monotonic() + 20
    while pub.get_num_connections() == 0 or odom.get_num_connections() == 0:
        if time.monotonic() > deadline:
            raise TimeoutError("waited 20 s for the simulator to connect to the bench client")
        time.sleep(0.05)
    time.sleep(0.5)
    cmd = Twist()
    cmd.linear.x = 0.05

    def run(k):
        for i in range(k):
            got.clear()
            cmd.angular.z = 0.5 if i % 20 < 10 else -0.5
            pub.publish(cmd)
            if not got.wait(5.0):
                raise TimeoutError(f"waited 5 s for the scan after cmd_vel {i}")
    run(200)
    t = time.perf_counter()
    run(n)
    dt = time.perf_counter() - t
    print(json.dumps({"round_trips_per_s": n / dt, "round_trips": n, "use_sim_time": mode == "simtime"}), flush=True)


def with_sim(stage, fn, use_sim_time=False, **sim_kw):
    from tb3_sim_bullet.harness import RosMaster, start_simulator, stop_process
    master = RosMaster().start()
    try:
        proc = start_simulator(master, stage, use_sim_time=use_sim_time, log_name="bench_sim", **sim_kw)
        try:
            return fn(master)
        finally:
            stop_process(proc)
    finally:
        master.stop()


def bench_lockstep(mode, n):
    def fn(master):
        out = subprocess.run([sys.executable, __file__, "--client", mode, "--n", str(n)], env=master.env,
                             capture_output=True, text=True, timeout=300)
        if out.returncode != 0:
            raise RuntimeError(f"bench client failed:\n{out.stderr[-2000:]}")
        return json.loads(out.stdout.strip().splitlines()[-1])
    return with_sim(2, fn, use_sim_time=(mode == "simtime"))


def bench_rtf(rtf, seconds):
    def fn(master):
        code = ("import rospy, time, json\n"
                "from rosgraph_msgs.msg import Clock\n"
                "rospy.init_node('rtf_probe', anonymous=True, disable_signals=True)\n"
                "s = []\n"
                "rospy.Subscriber('/clock', Clock, lambda m: s.append((time.monotonic(), m.clock.to_sec())),"
                " queue_size=100, tcp_nodelay=True)\n"
                f"time.sleep(1.0); s.clear(); time.sleep({seconds})\n"
                "(w0, t0), (w1, t1) = s[0], s[-1]\n"
                "print(json.dumps({'real_time_factor': (t1 - t0) / (w1 - w0), 'sim_s': t1 - t0, 'wall_s': w1 - w0}))\n")
        out = subprocess.run([sys.executable, "-c", code], env=master.env, capture_output=True, text=True,
                             timeout=seconds + 60)
        if out.returncode != 0:
            raise RuntimeError(f"rtf probe failed:\n{out.stderr[-2000:]}")
        return json.loads(out.stdout.strip().splitlines()[-1])
    return with_sim(3, fn, lockstep=False, params={"real_time_factor": rtf})


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(HERE / "results" / "sim.json"))
    ap.add_argument("--quick", action="store_true", help="fewer iterations (a smoke run)")
    ap.add_argument("--client", help=argparse.SUPPRESS)
    ap.add_argument("--n", type=int, default=3000, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.client:
        client(a.client, a.n)
        return 0
    periods, trips, secs = (500, 500, 2.0) if a.quick else (4000, 3000, 5.0)
    res = {"load_average_before": os.getloadavg(), "core": {}, "lockstep": {}, "real_time": {}}
    for stage in ("stage_1", "stage_2", "stage_3", "stage_4"):
        res["core"][stage] = r = bench_core(stage, periods)
        print(f"core {stage}: {r['periods_per_s']:,.0f} control periods / s (target >= 5,000)", flush=True)
    for mode in ("odom", "simtime"):
        res["lockstep"][mode] = r = bench_lockstep(mode, trips)
        label = "scan + odom + /clock (use_sim_time)" if mode == "simtime" else "scan + odom"
        print(f"ROS lockstep, client with {label}: {r['round_trips_per_s']:,.0f} round trips / s (target >= 1,000)",
              flush=True)
    for rtf in (1.0, 10.0, 0.0):
        res["real_time"][f"rtf_{rtf:g}"] = r = bench_rtf(rtf, secs)
        print(f"real time, real_time_factor {rtf:g}: measured {r['real_time_factor']:.2f}", flush=True)
    res["load_average_after"] = os.getloadavg()
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(res, indent=2) + "\n")
    print(f"written to {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
