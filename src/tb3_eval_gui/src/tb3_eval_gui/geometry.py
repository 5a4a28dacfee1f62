"""run.json `world` geometry (pure, no Qt): validation, wall corners, bounds, which models are tracked.

`world` = `World.geometry()` of tb3_sim_bullet: `boxes` [{center, size, yaw[, model]}] (a box of a non-static
model names it), `cylinders` [{center, radius, model}] (every cylinder at its initial pose) and `tracked` [{label,
radius[, model, offset]}] (the obstacles whose positions the step files carry). Cylinders and boxes of tracked models
are left to the per-step drawing (a tracked box is drawn as the circle of its `radius`).
"""
from __future__ import annotations

import math

import numpy as np

DEFAULT_RADIUS = 0.15
# For run records made before run.json carried `tracked[].model` / `offset` (and bags without run info): where the
# stage 2/3 cylinders sit on their body (the stage worlds' tracked entries; a test checks they agree).
BODY_MODEL = "obstacle"  # stages 2 and 3: one body holding four cylinders
BODY_OFFSETS = {"obstacle_1": (-0.6, -0.6), "obstacle_2": (-0.6, 0.6), "obstacle_3": (0.6, -0.6),
                "obstacle_4": (0.6, 0.6)}


def tracked_specs(world) -> dict:
    """label -> (model, (dx, dy) in the model's frame) of the `tracked` entries of run.json `world` that name their
    model (`offset` defaults to 0)."""
    tracked = world.get("tracked", []) if isinstance(world, dict) else []
    return {t.get("label"): (t["model"], tuple(t.get("offset", (0.0, 0.0))))
            for t in tracked if isinstance(t, dict) and "model" in t}


def label_models(label) -> list[tuple[str, tuple[float, float]]]:
    """(model, offset) where a tracked obstacle without a `tracked[].model` may be, in the order to try: a model
    named like its label, then the stage 2/3 body `obstacle` when the label is one of its cylinders."""
    out = [(label, (0.0, 0.0))]
    if label in BODY_OFFSETS:
        out.append((BODY_MODEL, BODY_OFFSETS[label]))
    return out


def tracked_models(world: dict, labels=()) -> set[str]:
    """Names of the models whose positions the step files carry: `tracked[].model` when given, else the models
    `label_models` names for the labels."""
    tracked = world.get("tracked", []) if isinstance(world, dict) else []
    labels = set(labels) | {t.get("label") for t in tracked if isinstance(t, dict)}
    specs = tracked_specs(world)
    if specs:
        return {model for model, _ in specs.values()}
    return {model for lab in labels for model, _ in label_models(lab)}


def box_corners(box: dict) -> np.ndarray:
    (cx, cy), (lx, ly) = box["center"][:2], box["size"][:2]
    a = float(box.get("yaw", 0.0))
    c, s = math.cos(a), math.sin(a)
    local = np.array([[-lx, -ly], [lx, -ly], [lx, ly], [-lx, ly]]) / 2
    return local @ np.array([[c, s], [-s, c]]) + (cx, cy)


def clean_world(world, labels=()) -> tuple[dict, list[str]]:
    """The drawable part of run.json's `world` (cylinders and boxes of tracked models dropped) and a message for each
    entry that was left out because it is malformed."""
    out: dict[str, list[dict]] = {"boxes": [], "cylinders": [], "tracked": []}
    problems: list[str] = []
    if world is None:
        return out, problems
    if not isinstance(world, dict):
        return out, [f"run.json 'world' is not an object: {world!r:.60}"]
    checks = {"boxes": lambda b: (box_corners(b), float(b.get("yaw", 0.0))),
              "cylinders": lambda c: (float(c["center"][0]), float(c["center"][1]), float(c["radius"])),
              "tracked": lambda t: (str(t["label"]), float(t.get("radius", DEFAULT_RADIUS)))}
    for key, check in checks.items():
        entries = world.get(key, [])
        if not isinstance(entries, list):
            problems.append(f"run.json world.{key} is not a list")
            continue
        for i, e in enumerate(entries):
            try:
                check(e)
                out[key].append(e)
            except (KeyError, IndexError, TypeError, ValueError, AttributeError) as exc:
                problems.append(f"run.json world.{key}[{i}] left out: {exc!r}")
    moving = tracked_models(world, labels)
    for key in ("cylinders", "boxes"):
        out[key] = [e for e in out[key] if e.get("model") not in moving]
    return out, problems


def world_bounds(world: dict | None, margin: float = 0.2) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) of the walls and cylinders, or a 4 x 4 m square around the origin."""
    pts: list[np.ndarray | tuple[float, float]] = []  # (x, y): box corners (array rows) and cylinder bounds
    for b in (world or {}).get("boxes", []):
        pts.extend(box_corners(b))
    for c in (world or {}).get("cylinders", []):
        (x, y), r = c["center"][:2], c["radius"]
        pts.extend([(x - r, y - r), (x + r, y + r)])
    if not pts:
        return -2.0 - margin, 2.0 + margin, -2.0 - margin, 2.0 + margin
    p = np.array(pts)
    return p[:, 0].min() - margin, p[:, 0].max() + margin, p[:, 1].min() - margin, p[:, 1].max() + margin


TRACKED_CLEARANCE = 0.3  # m from a tracked obstacle's surface to the robot's centre: a collision this close is "at" it


def ends_beside_tracked(steps, world: dict | None, clearance: float = TRACKED_CLEARANCE) -> bool:
    """Whether an episode (its Steps) ends with the robot's centre within `clearance` of a tracked obstacle's
    surface (run.json `tracked` radius, else DEFAULT_RADIUS). A collision ends when the lidar sees a surface within
    the collision range (0.13 m for the Burger); 0.3 m adds a step's travel of robot and obstacle and spare, so a
    collision that ends here met the tracked obstacle (stage 4: a moving cylinder), not a wall."""
    if steps is None or len(steps) == 0 or steps.obstacles.ndim != 3 or steps.obstacles.shape[1] == 0:
        return False
    tracked = world.get("tracked", []) if isinstance(world, dict) else []
    radii = {t.get("label"): float(t.get("radius", DEFAULT_RADIUS)) for t in tracked if isinstance(t, dict)}
    x, y = steps.robot[-1]
    for j, (ox, oy) in enumerate(steps.obstacles[-1]):
        label = steps.labels[j] if j < len(steps.labels) else None
        if math.hypot(x - ox, y - oy) - radii.get(label, DEFAULT_RADIUS) < clearance:
            return True
    return False
