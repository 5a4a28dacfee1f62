"""A world file's `generate:` block: blocks placed at random from a seed, expanded into one plain static model.

The loader (world.py) expands the block into an ordinary `models` entry before any of its checks, so the simulator,
`World.geometry()` (run.json) and the eval GUI see plain boxes and cylinders. The fields are described in
../../worlds/README.md. Determinism: a numpy Generator seeded with `seed` draws, block after block (the boxes, then
the cylinders), the block's size, a box's yaw, then candidate centres until one keeps the clearances; a block that
finds no place in `max_tries` candidates starts a new layout from the first block (the stream goes on), at most
`max_layouts` times, then the loader gives up with a WorldError. Every value is rounded (1 mm, 0.1 mrad) before it
is checked, so one seed gives byte-identical geometry. Clearances are measured between the blocks' bounding circles
(a square box: its half diagonal), which bounds the true gaps from below.
"""
import math
from dataclasses import dataclass

import numpy as np

FIELDS_REQUIRED = ("seed", "area")
FIELDS_OPTIONAL = ("model", "height", "boxes", "cylinders", "gap", "spawn_clearance", "max_tries", "max_layouts")
DEFAULTS = {"model": "blocks", "height": 0.5, "gap": 0.45, "spawn_clearance": 0.6, "max_tries": 200,
            "max_layouts": 50}
COLORS = {"box": (0.55, 0.4, 0.25, 1.0), "cylinder": (0.85, 0.85, 0.85, 1.0)}
KINDS = (("boxes", "box"), ("cylinders", "cylinder"))


@dataclass(frozen=True)
class GenerateSpec:
    """The checked fields of a generate block; `bounds` ((x0, x1), (y0, y1)), `kinds` {box|cylinder: {count, size,
    color}}."""
    seed: int
    model: str
    bounds: tuple
    kinds: dict
    height: float
    gap: float
    spawn_clearance: float
    max_tries: int
    max_layouts: int


def read_spec(reader, node, seed=None):
    """The checked block; `seed` (an override, e.g. `wander_train:seed=3`) replaces the file's seed."""
    f = "generate"
    reader.mapping(node, f, required=FIELDS_REQUIRED, optional=FIELDS_OPTIONAL)
    file_seed = reader.integer(node, "seed", f, minimum=0)
    area = reader.mapping(node["area"], f"{f}.area", required=("x", "y"))
    bounds = tuple(_interval(reader, area, axis, f"{f}.area") for axis in ("x", "y"))
    kinds = {kind: _kind(reader, node, key, f) for key, kind in KINDS}
    if not any(k["count"] for k in kinds.values()):
        reader.fail(f, "generates nothing: give boxes.count or cylinders.count > 0")
    return GenerateSpec(
        seed=file_seed if seed is None else seed, model=reader.name(node, "model", f, DEFAULTS["model"]),
        bounds=bounds, kinds=kinds, height=reader.number(node, "height", f, DEFAULTS["height"], positive=True),
        gap=reader.number(node, "gap", f, DEFAULTS["gap"], nonneg=True),
        spawn_clearance=reader.number(node, "spawn_clearance", f, DEFAULTS["spawn_clearance"], nonneg=True),
        max_tries=reader.integer(node, "max_tries", f, DEFAULTS["max_tries"], minimum=1),
        max_layouts=reader.integer(node, "max_layouts", f, DEFAULTS["max_layouts"], minimum=1))


def _interval(reader, node, key, field):
    lo, hi = reader.vector(node, key, field, 2)
    if lo >= hi:
        reader.fail(f"{field}.{key}", f"must be [min, max] with min < max, got {[lo, hi]}")
    return lo, hi


def _kind(reader, node, key, field):
    """{count, size (lo, hi), color} of `boxes` or `cylinders` (count 0 when left out)."""
    kind = dict(KINDS)[key]
    if key not in node:
        return {"count": 0, "size": (0.0, 0.0), "color": COLORS[kind]}
    f = f"{field}.{key}"
    sub = reader.mapping(node[key], f, required=("count", "size"), optional=("color",))
    lo, hi = reader.vector(sub, "size", f, 2, positive=True)
    if lo > hi:
        reader.fail(f"{f}.size", f"must be [min, max] with min <= max, got {[lo, hi]}")
    return {"count": reader.integer(sub, "count", f, minimum=0), "size": (lo, hi),
            "color": reader.vector(sub, "color", f, 4, default=COLORS[kind])}


def expand(reader, node, spawn, seed=None):
    """The `models` entry (a plain dict, as a world file would write it) that the block generates around the robot's
    spawn point `spawn` (x, y)."""
    spec = read_spec(reader, node, seed)
    rng = np.random.default_rng(spec.seed)
    for _ in range(spec.max_layouts):
        shapes = _layout(rng, spec, spawn, reader)
        if shapes is not None:
            return {"name": spec.model, "static": True, "shapes": shapes}
    reader.fail("generate", f"no layout in {spec.max_layouts} tries (max_layouts) of {spec.max_tries} candidate "
                            f"centres per block (max_tries) keeps gap {spec.gap:g} m and spawn_clearance "
                            f"{spec.spawn_clearance:g} m (seed {spec.seed}): use fewer or smaller blocks, smaller "
                            f"clearances or a larger area")


def _layout(rng, spec, spawn, reader):
    """The shapes of one layout, block after block; None when a block finds no place in max_tries candidates."""
    placed = []  # (x, y, bounding radius)
    shapes = []
    for key, kind in KINDS:
        k = spec.kinds[kind]
        for i in range(k["count"]):
            size = round(float(rng.uniform(*k["size"])), 3)
            yaw = round(float(rng.uniform(0.0, math.pi / 2)), 4) if kind == "box" else 0.0
            r = size / math.sqrt(2.0) if kind == "box" else size / 2
            centre = _place(rng, spec, placed, spawn, r, reader, f"{key}[{i}] (size {size:.3f} m)")
            if centre is None:
                return None
            placed.append(centre + (r,))
            shapes.append(_shape(kind, i, size, yaw, *centre, spec.height, k["color"]))
    return shapes


def _place(rng, spec, placed, spawn, r, reader, what):
    """A centre (x, y) for a block of bounding radius `r` that keeps `gap` to the area's edges and to every block
    placed and `spawn_clearance` to the spawn point, or None after `max_tries` candidates."""
    margin = r + spec.gap
    (x0, x1), (y0, y1) = ((lo + margin, hi - margin) for lo, hi in spec.bounds)
    if x0 > x1 or y0 > y1:
        reader.fail("generate", f"{what} does not fit in the area with gap {spec.gap:g} m to its edges")
    for _ in range(spec.max_tries):
        x, y = round(float(rng.uniform(x0, x1)), 3), round(float(rng.uniform(y0, y1)), 3)
        if _fits(x, y, r, spec, placed, spawn, (x0, x1, y0, y1)):
            return x, y
    return None


def _fits(x, y, r, spec, placed, spawn, box):
    x0, x1, y0, y1 = box
    if not (x0 <= x <= x1 and y0 <= y <= y1):  # rounding may push a candidate over the edge
        return False
    if math.hypot(x - spawn[0], y - spawn[1]) < r + spec.spawn_clearance:
        return False
    return all(math.hypot(x - px, y - py) >= r + pr + spec.gap for px, py, pr in placed)


def _shape(kind, index, size, yaw, x, y, height, color):
    pos = [x, y, height / 2]
    if kind == "box":
        return {"name": f"box_{index}", "type": "box", "size": [size, size, height], "pos": pos, "yaw": yaw,
                "color": list(color)}
    return {"name": f"cylinder_{index}", "type": "cylinder", "radius": size / 2, "length": height, "pos": pos,
            "color": list(color)}
