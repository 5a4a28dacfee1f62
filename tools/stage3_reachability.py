#!/usr/bin/env python3
"""Can the robot cross stage 3's rotating ring of cylinders? A geometric check, outside the learning.

The robot drives at the reference's 0.15 m/s; an episode ends when a beam reads < 0.13 m, i.e. when the LDS centre
comes within (cylinder radius + 0.13) of a cylinder axis. Every straight drive from the spawn point (each heading
in 2 degree steps, each start phase of the rotation in 0.2 s steps) is followed until it leaves the ring or
collides. Prints how many escape, and how many goals of goals.txt lie inside the ring's inner clear disc.
    python tools/stage3_reachability.py [--rate 0.5]
"""
import argparse
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src" / "tb3_sim_bullet" / "src"))
from tb3_sim_bullet.world import load_world  # noqa: E402

SPEED, COLLISION, LDS_OFFSET, GOAL = 0.15, 0.13, -0.032, 0.195


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rate", type=float, default=None, help="rotation rate in rad/s (default 0.5, the stage-3 world's)")
    a = ap.parse_args()
    world = load_world("stage_3")
    cyl = [c for c in world.geometry()["cylinders"] if c.get("model") == "obstacle"]
    rate = a.rate if a.rate is not None else 0.5
    radius = cyl[0]["radius"]
    centres = [(c["center"][0], c["center"][1]) for c in cyl]
    ring = math.hypot(*centres[0])
    reach = radius + COLLISION
    period = 2 * math.pi / rate
    escaped = total = 0
    for phase_step in range(int(period / 0.2)):
        t0 = phase_step * 0.2
        for deg in range(0, 360, 2):
            h = math.radians(deg)
            total += 1
            for k in range(200):
                t, s = t0 + 0.2 * k, SPEED * 0.2 * k + LDS_OFFSET
                x, y = s * math.cos(h), s * math.sin(h)
                if math.hypot(x, y) > ring + reach:
                    escaped += 1
                    break
                ang = rate * t
                if any(math.hypot(x - (cx * math.cos(ang) - cy * math.sin(ang)),
                                  y - (cx * math.sin(ang) + cy * math.cos(ang))) < reach for cx, cy in centres):
                    break
    goals = [tuple(map(float, l.split())) for l in (ROOT / "goals.txt").read_text().splitlines()
             if l.strip() and not l.startswith("#")]
    inner = sum(math.hypot(x, y) < ring - reach + GOAL for x, y in goals)
    print(f"rotation {rate} rad/s: {escaped} of {total} straight drives from the spawn point cross the ring "
          f"(radius {ring:.3f} m, collision within {reach:.2f} m of a cylinder axis)")
    print(f"goals of goals.txt reachable without crossing it (closer than {ring - reach + GOAL:.3f} m to the centre): "
          f"{inner} of {len(goals)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
