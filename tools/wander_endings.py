#!/usr/bin/env python3
"""How wander episodes end: per run folder, the seconds each episode stands still at its end (the robot's position
unchanged to 1 mm: stopped or rotating in place) and its clearance there (distance from the robot's centre to the
nearest box or cylinder of run.json's world, at their initial poses).

    python tools/wander_endings.py RUN [RUN ...]

One line per run: its episodes' outcomes, the median seconds still at the end, and the median clearance there.
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
from pathlib import Path

from tb3_eval_gui.run_reader import RunFormatError, read_run

STILL = 1e-3  # m


def clearance(x: float, y: float, world: dict) -> float:
    """Distance from (x, y) to the nearest obstacle surface of a run.json world (boxes as rotated rectangles)."""
    out = math.inf
    for c in world.get("cylinders", []):
        out = min(out, math.hypot(x - c["center"][0], y - c["center"][1]) - c["radius"])
    for b in world.get("boxes", []):
        cos, sin = math.cos(b["yaw"]), math.sin(b["yaw"])
        dx, dy = x - b["center"][0], y - b["center"][1]
        u, v = cos * dx + sin * dy, -sin * dx + cos * dy  # in the box's frame
        ex, ey = abs(u) - b["size"][0] / 2, abs(v) - b["size"][1] / 2
        out = min(out, math.hypot(max(ex, 0.0), max(ey, 0.0)) + min(max(ex, ey), 0.0))
    return out


def still_at_end(xy) -> float:
    """Seconds of the episode's end over which the robot's position did not change (steps of 0.2 s)."""
    k = len(xy) - 2  # the last step at which the robot stood elsewhere
    while k >= 0 and abs(xy[k][0] - xy[-1][0]) < STILL and abs(xy[k][1] - xy[-1][1]) < STILL:
        k -= 1
    return (len(xy) - 2 - k) * 0.2


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="wander run folders")
    a = ap.parse_args(argv)
    for folder in a.runs:
        try:
            run = read_run(folder)
        except RunFormatError as e:
            print(f"wander_endings: {e}", file=sys.stderr)
            return 2
        still, gaps, outcomes = [], [], {}
        for ep in run.episodes:
            xy = run.steps(ep.number).robot
            still.append(still_at_end(xy))
            gaps.append(clearance(float(xy[-1][0]), float(xy[-1][1]), run.world or {}))
            outcomes[ep.outcome] = outcomes.get(ep.outcome, 0) + 1
        print(f"{folder}: {', '.join(f'{n} {o}' for o, n in sorted(outcomes.items()))}; still at the end "
              f"{statistics.median(still):.1f} s (median), clearance there {statistics.median(gaps):.2f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
