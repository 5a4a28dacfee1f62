"""Synthetic, format-correct run folders (stage 2, four static cylinders) for the tb3_eval_gui tests and bench.

A toy unicycle drives from (0, 0) toward each goal at 0.15 m/s, one step per 0.2 s, steering with a gain and a
seeded weave; it collides within 0.26 m of a cylinder centre or a wall face, times out after `max_steps`.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from turtlebot3_dqn.runs.format import (EPISODES_FILE, EPISODES_HEADER, FORMAT, RUN_JSON, episode_line, step_file_name,
                                       step_header, step_line)

LABELS = ("obstacle_1", "obstacle_2", "obstacle_3", "obstacle_4")
CYLINDERS = ((-0.6, -0.6), (-0.6, 0.6), (0.6, -0.6), (0.6, 0.6))
DT = 0.2


def stage2_geometry() -> dict:
    walls = [((0, 1.925), 0.0), ((0, -1.925), 0.0), ((-1.925, 0), -math.pi / 2), ((1.925, 0), math.pi / 2)]
    return {"boxes": [{"center": [x, y], "size": [4.0, 0.15], "yaw": yaw} for (x, y), yaw in walls],
            "cylinders": [],
            "tracked": [{"label": lab, "radius": 0.15} for lab in LABELS]}


def goals(n: int, seed: int = 7) -> list[tuple[float, float]]:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        x, y = rng.uniform(-1.5, 1.5, 2)
        if all(abs(x - cx) > 0.4 or abs(y - cy) > 0.4 for cx, cy in CYLINDERS) and math.hypot(x, y) > 0.5:
            out.append((round(float(x), 3), round(float(y), 3)))
    return out


def drive(goal, gain: float, weave: float, rng, max_steps: int = 300, speed: float = 0.15):
    """Return (points (N, 2), outcome)."""
    x = y = 0.0
    yaw = float(rng.uniform(-math.pi, math.pi))
    pts = [(x, y)]
    for k in range(max_steps):
        ax, ay = goal[0] - x, goal[1] - y
        n = math.hypot(ax, ay)
        ax, ay = ax / n, ay / n
        for cx, cy in CYLINDERS:  # push away from nearby cylinders
            dx, dy = x - cx, y - cy
            d = math.hypot(dx, dy)
            if d < 0.6:
                ax, ay = ax + 0.5 * (0.6 - d) / 0.3 * dx / d, ay + 0.5 * (0.6 - d) / 0.3 * dy / d
        err = math.atan2(ay, ax) - yaw
        err = (err + math.pi) % (2 * math.pi) - math.pi
        w = max(-1.5, min(1.5, gain * err + weave * math.sin(0.9 * k) + rng.normal(0, 0.05)))
        yaw += w * DT
        v = speed if abs(err) < 1.2 else speed / 7.5
        x += v * DT * math.cos(yaw)
        y += v * DT * math.sin(yaw)
        pts.append((x, y))
        if math.hypot(goal[0] - x, goal[1] - y) < 0.2:
            return np.array(pts), "goal"
        if abs(x) > 1.85 - 0.105 or abs(y) > 1.85 - 0.105 or any(
                math.hypot(x - cx, y - cy) < 0.26 for cx, cy in CYLINDERS):
            return np.array(pts), "collision"
    return np.array(pts), "timeout"


def _run_json(folder: Path, label: str, n_goals: int, seed: int, max_steps: int, training_seed=None) -> None:
    info = {"format": FORMAT, "label": label,
            "model": {"path": f"save_model/{label}.pt", "sha256": "0" * 64, "algorithm": label},
            "stage": 2, "goals": {"path": "goals.txt", "sha256": "0" * 64, "count": n_goals},
            "settings": {"max_steps": max_steps, "reset_each_episode": False, "lockstep": True,
                         "real_time_factor": 0.0, "seed": seed, "lidar_beams": 24},
            "software": {"python": "3.11", "torch": None, "pybullet": None, "rospy": None, "project": "test"},
            "started": "2024-01-01T00:00:00Z", "finished": "2024-01-01T00:10:00Z",
            "obstacles": list(LABELS), "world": stage2_geometry(), "command": "evalfixtures"}
    if training_seed is not None:
        info["model"]["seed"] = training_seed
    (folder / RUN_JSON).write_text(json.dumps(info, indent=1))


def write_line_run(folder, label: str, lengths, outcomes, travel_times, span: float = 10.0, steps: int = 10,
                   goal_list=None, training_seed=None, direction=(1.0, 0.0), start=(0.0, 0.0)) -> Path:
    """A run with known numbers: episode i is a straight drive from `start` along the unit vector `direction`
    (default +x) of lengths[i] metres in `steps` equal steps
    over `span` s of step time (so its mean speed is lengths[i] / span, its curvature 0), ending as outcomes[i],
    with travel_times[i] in episodes.txt."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    gl = goal_list if goal_list is not None else goals(len(lengths))
    lines = [EPISODES_HEADER]
    for ep, (length, outcome, tt, goal) in enumerate(zip(lengths, outcomes, travel_times, gl)):
        d = np.linspace(0.0, length, steps + 1)
        ts = np.linspace(0.0, span, steps + 1)
        body = "\n".join(step_line((start[0] + r * direction[0], start[1] + r * direction[1]), CYLINDERS, t,
                                   digits=6, t_digits=6) for r, t in zip(d, ts))
        (folder / step_file_name(ep)).write_text(step_header(LABELS) + "\n" + body + "\n")
        lines.append(episode_line(ep, goal[0], goal[1], tt, outcome == "goal", outcome))
    (folder / EPISODES_FILE).write_text("\n".join(lines) + "\n")
    _run_json(folder, label, len(gl), 0, 300, training_seed)
    return folder


def write_run(folder, label: str = "d3qn", n_episodes: int = 10, seed: int = 0, gain: float = 2.0,
              weave: float = 0.0, goal_list=None, max_steps: int = 300, run_json: bool = True,
              newline_at_end: bool = True, speed: float = 0.15, training_seed=None) -> Path:
    """Write a stage-2 run folder and return its path (`training_seed`: written as run.json model.seed)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    gl = goal_list if goal_list is not None else goals(n_episodes)
    lines = [EPISODES_HEADER]
    t0 = 0.0
    for ep, goal in enumerate(gl):
        pts, outcome = drive(goal, gain, weave, rng, max_steps, speed)
        ts = t0 + DT * np.arange(len(pts))
        body = "\n".join(step_line(p, CYLINDERS, t) for p, t in zip(pts, ts))
        (folder / step_file_name(ep)).write_text(step_header(LABELS) + "\n" + body + ("\n" if newline_at_end else ""))
        lines.append(episode_line(ep, goal[0], goal[1], ts[-1] - ts[0], outcome == "goal", outcome))
        t0 = float(ts[-1]) + 0.6
    (folder / EPISODES_FILE).write_text("\n".join(lines) + ("\n" if newline_at_end else ""))
    if run_json:
        _run_json(folder, label, len(gl), seed, max_steps, training_seed)
    return folder


def two_runs(root, n_episodes: int = 10, **kw) -> tuple[Path, Path]:
    """A straight-driving 'd3qn' and a weaving 'd2qn' on the same goals (`kw` goes to write_run)."""
    root = Path(root)
    a = write_run(root / "d3qn", "d3qn", n_episodes, seed=1, gain=2.0, weave=0.1, **kw)
    b = write_run(root / "d2qn", "d2qn", n_episodes, seed=2, gain=1.2, weave=0.8, **kw)
    return a, b


def seed_groups(root, n_seeds: int = 3, n_episodes: int = 10, **kw) -> tuple[list[Path], list[Path]]:
    """Folders root/d3qn/s<k> (straight driver) and root/d2qn/s<k> (weaving), k = 0..n_seeds-1, same goals."""
    root = Path(root)
    a = [write_run(root / "d3qn" / f"s{k}", "d3qn", n_episodes, seed=10 + k, gain=2.0, weave=0.1, **kw)
         for k in range(n_seeds)]
    b = [write_run(root / "d2qn" / f"s{k}", "d2qn", n_episodes, seed=20 + k, gain=1.2, weave=0.8, **kw)
         for k in range(n_seeds)]
    return a, b


# ---------------------------------------------------------------------------------------------------------------
# wander runs (seed 003: no goal; each episode from the spawn pose, ending by collision or timeout)

def room_geometry(half: float = 1.0, thickness: float = 0.1, cylinders=()) -> dict:
    """A square room whose walls' inner faces are at x, y = +-half (free area (2 half)^2 less the cylinders),
    `cylinders`: (x, y, r) static cylinders of a model `pillar_<k>`; nothing tracked."""
    c, length = half + thickness / 2, 2 * half + 2 * thickness
    walls = [((0, c), 0.0), ((0, -c), 0.0), ((c, 0), math.pi / 2), ((-c, 0), math.pi / 2)]
    return {"boxes": [{"center": [x, y], "size": [length, thickness], "yaw": yaw} for (x, y), yaw in walls],
            "cylinders": [{"center": [x, y], "radius": r, "model": f"pillar_{k}"} for k, (x, y, r) in
                          enumerate(cylinders)],
            "tracked": []}


def line_path(start, end, steps: int) -> np.ndarray:
    """`steps` + 1 positions evenly from `start` to `end`."""
    return np.linspace(np.asarray(start, dtype=float), np.asarray(end, dtype=float), steps + 1)


def write_wander_run(folder, label: str, paths, outcomes, durations=None, robot: str = "burger", world=None,
                     training_seed=None, run_json: bool = True) -> Path:
    """A wander run: episode i follows paths[i] ((N, 2) positions, one step per DT s) and ends as outcomes[i]
    (`collision` or `timeout`); its travel_time is durations[i] (default (N - 1) DT). run.json: task.objective
    "wander", settings.robot `robot`, world `world` (default room_geometry())."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    lines = [EPISODES_HEADER]
    for ep, (pts, outcome) in enumerate(zip(paths, outcomes)):
        pts = np.asarray(pts, dtype=float)
        ts = DT * np.arange(len(pts))
        body = "\n".join(step_line(p, [], t, digits=6, t_digits=6) for p, t in zip(pts, ts))
        (folder / step_file_name(ep)).write_text(step_header([]) + "\n" + body + "\n")
        tt = durations[ep] if durations is not None else float(ts[-1]) if len(ts) else 0.0
        lines.append(episode_line(ep, math.nan, math.nan, tt, outcome != "collision", outcome))
    (folder / EPISODES_FILE).write_text("\n".join(lines) + "\n")
    if run_json:
        info = {"format": FORMAT, "label": label,
                "model": {"path": f"save_model/{label}.pt", "sha256": "0" * 64, "algorithm": label},
                "stage": None, "task": {"name": "wander_test", "objective": "wander", "robot": robot},
                "goals": None,
                "settings": {"preset": "wander_test", "max_steps": 500, "reset_each_episode": True, "lockstep": True,
                             "real_time_factor": 0.0, "seed": 0, "lidar_beams": 24, "robot": robot},
                "started": "2024-01-01T00:00:00Z", "finished": "2024-01-01T00:10:00Z",
                "obstacles": [], "world": world if world is not None else room_geometry(), "command": "evalfixtures"}
        if training_seed is not None:
            info["model"]["seed"] = training_seed
        (folder / RUN_JSON).write_text(json.dumps(info, indent=1))
    return folder


def wander_seed_groups(root, n_seeds: int = 3) -> tuple[list[Path], list[Path]]:
    """root/wide/s<k> (long sweeping drives, no collision in most episodes) and root/narrow/s<k> (short drives near
    the spawn that end in collisions): wide covers more and collides less, on every seed."""
    root = Path(root)
    wide, narrow = [], []
    for k in range(n_seeds):
        off = 0.05 * k
        wide.append(write_wander_run(
            root / "wide" / f"s{k}", "wide",
            [line_path((-0.8, -0.6 + off), (0.8, -0.6 + off), 40), line_path((-0.8, 0.2 + off), (0.8, 0.6), 40),
             line_path((0.0, -0.8), (0.1 * k, 0.8), 40)],
            ["timeout", "timeout", "collision" if k == 0 else "timeout"], training_seed=k))
        narrow.append(write_wander_run(
            root / "narrow" / f"s{k}", "narrow",
            [line_path((0.0, 0.0), (0.3 + off, 0.0), 10), line_path((0.0, 0.0), (0.0, 0.2 + off), 8),
             line_path((0.0, 0.0), (-0.25, -0.1 - off), 6)],
            ["collision", "timeout", "collision"], training_seed=k))
    return wide, narrow
