#!/usr/bin/env python3
"""Can the robot cross stage 3's rotating ring of cylinders? A geometric check, outside the learning.

The robot drives at the reference's 0.15 m/s; an episode ends when a beam reads < 0.13 m, i.e. when the LDS centre
comes within (cylinder radius + 0.13) of a cylinder axis. Every straight drive from the spawn point (each heading
in 2 degree steps, each start time after a reset in 0.2 s steps over one turn of the group) is followed until it
leaves the ring or collides. The group's angle over time is the simulator's own (the world's motion: stage 3's
kicks braked by friction, or the kinematic variant), or a plain rotation at --rate. Prints how many drives escape,
and how many goals of goals.txt lie inside the ring's inner clear disc.
    python tools/stage3_reachability.py [--world stage_3 | --world stage_3:kinematic | --rate 0.25]
"""
import argparse
import math
import sys
from pathlib import Path

from tb3_sim_bullet.simulator import Simulator
from tb3_sim_bullet.transforms import yaw_from_quat
from tb3_sim_bullet.world import load_world

ROOT = Path(__file__).resolve().parents[1]

SPEED, COLLISION, LDS_OFFSET, GOAL = 0.15, 0.13, -0.032, 0.195


STEPS = 200  # 0.2 s steps of one drive: 6 m at 0.15 m/s, far more than the ring's width


def group_angles(world, seconds):
    """The group's yaw at every 0.2 s of sim time since a reset, as the simulator moves it (unwrapped)."""
    with Simulator(world) as sim:
        out, prev, total = [0.0], 0.0, 0.0
        for _ in range(round(seconds / 0.2)):
            sim.advance(6)
            y = yaw_from_quat(sim.get_model_state("obstacle")[0][3:7])
            total += math.atan2(math.sin(y - prev), math.cos(y - prev))
            prev = y
            out.append(total)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--world", default="stage_3", help="stage_3 (kicks braked by friction) or stage_3:kinematic")
    ap.add_argument("--rate", type=float, default=None, help="instead: a plain rotation at this rate (rad/s)")
    a = ap.parse_args()
    world = load_world(a.world)
    cyl = [c for c in world.geometry()["cylinders"] if c.get("model") == "obstacle"]
    radius = cyl[0]["radius"]
    centres = [(c["center"][0], c["center"][1]) for c in cyl]
    ring = math.hypot(*centres[0])
    reach = radius + COLLISION
    if a.rate is not None:
        rate, what = a.rate, f"rotation {a.rate} rad/s"
        period = 2 * math.pi / rate
        angles = [rate * 0.2 * k for k in range(round(period / 0.2) + STEPS + 1)]
    else:
        probe = group_angles(world, 60.0)
        rate = probe[-1] / 60.0
        period = 2 * math.pi / rate
        angles = group_angles(world, period + 0.2 * STEPS)
        what = f"{world.name}: the simulator's motion, mean {rate:.4f} rad/s"
    escaped = total = 0
    for phase_step in range(int(period / 0.2)):
        for deg in range(0, 360, 2):
            h = math.radians(deg)
            total += 1
            for k in range(STEPS):
                s = SPEED * 0.2 * k + LDS_OFFSET
                x, y = s * math.cos(h), s * math.sin(h)
                if math.hypot(x, y) > ring + reach:
                    escaped += 1
                    break
                ang = angles[phase_step + k]
                if any(math.hypot(x - (cx * math.cos(ang) - cy * math.sin(ang)),
                                  y - (cx * math.sin(ang) + cy * math.cos(ang))) < reach for cx, cy in centres):
                    break
    goals = [tuple(map(float, l.split())) for l in (ROOT / "goals.txt").read_text().splitlines()
             if l.strip() and not l.startswith("#")]
    inner = sum(math.hypot(x, y) < ring - reach + GOAL for x, y in goals)
    print(f"{what}: {escaped} of {total} straight drives from the spawn point cross the ring ({100 * escaped / total:.1f} %; "
          f"radius {ring:.3f} m, collision within {reach:.2f} m of a cylinder axis)")
    print(f"goals of goals.txt reachable without crossing it (closer than {ring - reach + GOAL:.3f} m to the centre): "
          f"{inner} of {len(goals)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
