"""Benchmark (not a test): which layout of N simulators in one process scans fastest, and whether both give the
same ray hits. Figures printed and written to bench/results/vector_layout.json.

    .venv/bin/python bench/bench_vector_layout.py [--n 10] [--rounds 300] [--stages stage_1 stage_3]

  clients   one PyBullet ray world per environment (what envs/vector.py uses: N Simulators)
  shared    the N environments' ray bodies in one PyBullet client, each environment's bodies in its own
            collision-filter group (mask: all, since Bullet also tests the ray's own group against the body's mask),
            each scan one rayTestBatch with that group as collisionFilterMask

Each round puts every environment's robot at its own random pose in the arena (the same poses for both layouts)
and takes one noise-free scan per environment; the figure is scans per second, and `identical` says whether the
two layouts returned the same hit fractions bit for bit. The obstacles stand at their initial poses in every
environment (the shared layout's best case: moving obstacles would not change its cost).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import pybullet as p

from tb3_sim_bullet.bodies import create_body, ray_shapes
from tb3_sim_bullet.simulator import Simulator
from tb3_sim_bullet.world import load_world

ROOT = Path(__file__).resolve().parents[1]


def rays(lidar, x, y, yaw):
    """The (from, to) arrays Lidar.true_ranges casts from the robot pose (x, y, yaw)."""
    lds = lidar.lds
    mx, my, mz = lds.pos
    c, s = math.cos(yaw), math.sin(yaw)
    ox, oy = x + c * mx - s * my, y + s * mx + c * my
    L = lds.range_max
    rot = np.array([[c * L, s * L], [-s * L, c * L]])
    to_xy = lidar._dirs @ rot
    n = lds.samples
    fr, to = np.empty((n, 3)), np.empty((n, 3))
    fr[:, 0], fr[:, 1], fr[:, 2] = ox, oy, mz
    to[:, 0], to[:, 1], to[:, 2] = to_xy[:, 0] + ox, to_xy[:, 1] + oy, mz
    return fr, to


def shared_world(world, n: int, scan_z: float) -> int:
    client = p.connect(p.DIRECT)
    for i in range(n):
        for spec in world.models:
            body, _ = create_body(client, ray_shapes(spec.shapes, spec.pose, scan_z), spec.pose)
            if body is not None:
                p.setCollisionFilterGroupMask(body, -1, 1 << i, -1, physicsClientId=client)
    return client


def measure(stage: str, n: int, rounds: int) -> dict:
    world = load_world(stage)
    sims = [Simulator(world, seed=i) for i in range(n)]
    lidar = sims[0]._lidar
    scan_z = sims[0].robot_model.scan_offset[2]
    client = shared_world(world, n, scan_z)
    rng = np.random.default_rng(0)
    poses = rng.uniform([-1.5, -1.5, -math.pi], [1.5, 1.5, math.pi], size=(rounds, n, 3))
    casts = [[rays(lidar, *pose) for pose in row] for row in poses]
    out_a, out_b = [], []
    t = time.perf_counter()
    for r in range(rounds):
        for i, sim in enumerate(sims):
            fr, to = casts[r][i]
            out_a.append(p.rayTestBatch(fr, to, physicsClientId=sim._ray_client))
    t_a = time.perf_counter() - t
    t = time.perf_counter()
    for r in range(rounds):
        for i in range(n):
            fr, to = casts[r][i]
            out_b.append(p.rayTestBatch(fr, to, collisionFilterMask=1 << i, physicsClientId=client))
    t_b = time.perf_counter() - t
    frac = lambda hits: [h[2] for h in hits]  # noqa: E731
    identical = all(frac(a) == frac(b) for a, b in zip(out_a, out_b))
    hits = sum(h[0] >= 0 for hits in out_a for h in hits)
    for sim in sims:
        sim.close()
    p.disconnect(client)
    scans = rounds * n
    return {"n": n, "scans": scans, "clients_scans_per_s": scans / t_a, "shared_scans_per_s": scans / t_b,
            "shared_over_clients_time": t_b / t_a, "identical": identical, "ray_hits": int(hits)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=10)
    ap.add_argument("--rounds", type=int, default=300)
    ap.add_argument("--stages", nargs="+", default=["stage_1", "stage_3", "stage_4"])
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "vector_layout.json"))
    args = ap.parse_args(argv)
    result = {}
    for stage in args.stages:
        r = measure(stage, args.n, args.rounds)
        result[stage] = r
        print(f"{stage}, N = {args.n}: clients {r['clients_scans_per_s']:.0f} scans/s, shared "
              f"{r['shared_scans_per_s']:.0f} scans/s (time x{r['shared_over_clients_time']:.2f}); identical hits: "
              f"{r['identical']} ({r['ray_hits']} hits)")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"written {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
