"""The worlds beyond the four stages (worlds/wander_train, wander_test(_dynamic), seed004_simple, seed004_complex) as tested
data: each loads; its spawn pose is free for the Burger and the Waffle Pi; its walls enclose the interior and every
obstacle lies inside; the generated world is the same for a seed, another for another seed, and keeps its clearances
for many seeds; bad `generate` fields are named; the simulator's lidar sees the geometry the file describes; seed
004's moving box moves; every goal of the goal files is in free space; the launch file starts a world with the Waffle
Pi. Geometry is checked in plan view with the helpers below (numpy only), independent of PyBullet."""
import hashlib
import json
import math
import subprocess
import time
from collections import namedtuple

import numpy as np
import pytest

from tb3_sim_bullet.errors import WorldError
from tb3_sim_bullet.harness import WORKSPACE, RosMaster, start_node, stop_process, wait_for_service
from tb3_sim_bullet.motions import waypoint_step
from tb3_sim_bullet.robot import get_robot
from tb3_sim_bullet.simulator import Simulator
from tb3_sim_bullet.transforms import pose_compose, quat_from_yaw, yaw_from_quat
from tb3_sim_bullet.world import load_world

WORLDS = ("wander_train", "wander_test", "wander_test_dynamic", "seed004_simple", "seed004_complex")
ROBOTS = ("burger", "waffle_pi")
SEEDS = range(20)


# -- plan-view geometry ---------------------------------------------------------------------------------------------
Plan = namedtuple("Plan", "model name kind geom z0 z1")  # kind "poly": (4, 2) corners CCW; "circle": (cx, cy, r)


def box_corners(center, size, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * (0.5 * size[0], 0.5 * size[1])
    return local @ np.array([[c, s], [-s, c]]) + center


def plan_shapes(world, model_poses=None):
    """Every collision shape of the world in plan view, at the models' initial poses (or `model_poses` {name: pose})."""
    out = []
    for m in world.models:
        base = (model_poses or {}).get(m.name, m.pose)
        for s in m.collision_shapes():
            p = pose_compose(base, s.pos + s.quat)
            if s.kind == "box":
                geom, half = box_corners(np.array(p[:2]), s.size, yaw_from_quat(p[3:7])), 0.5 * s.size[2]
                out.append(Plan(m.name, s.name, "poly", geom, p[2] - half, p[2] + half))
            else:
                half = 0.5 * s.length if s.kind == "cylinder" else s.radius
                out.append(Plan(m.name, s.name, "circle", (p[0], p[1], s.radius), p[2] - half, p[2] + half))
    return out


def segment_distance(p, a, b):
    ab, ap = b - a, p - a
    t = np.clip(np.dot(ap, ab) / np.dot(ab, ab), 0.0, 1.0)
    return float(np.linalg.norm(ap - t * ab))


def inside_poly(p, poly):
    edges = np.roll(poly, -1, axis=0) - poly
    rel = p - poly
    return bool(np.all(edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0] >= 0))


def point_poly_distance(p, poly):
    """Distance from a point to a convex polygon (CCW corners); negative inside."""
    d = min(segment_distance(p, poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly)))
    return -d if inside_poly(p, poly) else d


def polys_overlap(a, b):
    """Separating axis test of two convex polygons."""
    for poly in (a, b):
        for i in range(len(poly)):
            e = poly[(i + 1) % len(poly)] - poly[i]
            n = np.array([-e[1], e[0]])
            if (a @ n).max() < (b @ n).min() or (b @ n).max() < (a @ n).min():
                return False
    return True


def distance(a, b):
    """Plan distance between two shapes ("poly" corners or "circle" (cx, cy, r)); <= 0 when they touch or overlap."""
    (ka, ga), (kb, gb) = a, b
    if ka == "circle" and kb == "circle":
        return math.hypot(ga[0] - gb[0], ga[1] - gb[1]) - ga[2] - gb[2]
    if ka == "circle":
        return point_poly_distance(np.array(ga[:2]), gb) - ga[2]
    if kb == "circle":
        return distance(b, a)
    if polys_overlap(ga, gb):
        return 0.0
    return min(min(point_poly_distance(p, gb) for p in ga), min(point_poly_distance(p, ga) for p in gb))


def point_distance(p, shape):
    kind, g = shape
    if kind == "circle":
        return math.hypot(p[0] - g[0], p[1] - g[1]) - g[2]
    return point_poly_distance(np.asarray(p, dtype=float), g)


def robot_outline(model, x, y, yaw):
    """The robot's footprint (tb3_sim_bullet.robot) placed at (x, y, yaw): [("poly", corners) | ("circle", (..))]."""
    polys, circles = get_robot(model).footprint()
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, s], [-s, c]])
    out = [("poly", p @ rot + (x, y)) for p in polys]
    out += [("circle", (x + c * cx - s * cy, y + s * cx + c * cy, r)) for cx, cy, r in circles]
    return out


def ray_hit(o, d, shape):
    """Distance along the unit ray o + t d to the shape (inf: missed)."""
    kind, g = shape
    if kind == "circle":
        f = np.array(o) - g[:2]
        b = float(f @ d)
        disc = b * b - (float(f @ f) - g[2] ** 2)
        if disc < 0:
            return math.inf
        t = -b - math.sqrt(disc)
        return t if t >= 0 else math.inf
    best = math.inf
    for i in range(len(g)):
        a, e = g[i], g[(i + 1) % len(g)] - g[i]
        den = d[0] * e[1] - d[1] * e[0]
        if abs(den) < 1e-12:
            continue
        w = a - o
        t = (w[0] * e[1] - w[1] * e[0]) / den
        u = (w[0] * d[1] - w[1] * d[0]) / den
        if t >= 0 and 0 <= u <= 1:
            best = min(best, t)
    return best


def expected_scan(world, sim, model_poses=None):
    """[(range, the shape hit or None)] per beam from the robot's LDS, by plan-view ray casting."""
    x, y, yaw = sim.robot_pose()
    lds = sim.robot_model.lds
    ox, oy = x + math.cos(yaw) * lds.pos[0] - math.sin(yaw) * lds.pos[1], y + math.sin(yaw) * lds.pos[0] + \
        math.cos(yaw) * lds.pos[1]
    shapes = [p for p in plan_shapes(world, model_poses) if p.z0 <= lds.pos[2] <= p.z1]
    out = []
    for a in sim.lidar.angles():
        d = np.array([math.cos(yaw + a), math.sin(yaw + a)])
        hits = [(ray_hit(np.array([ox, oy]), d, (p.kind, p.geom)), p) for p in shapes]
        r, p = min(hits, key=lambda h: h[0], default=(math.inf, None))
        out.append((r, p) if r < lds.range_max else (lds.range_max, None))
    return out


# -- each world's interior: half-planes n . p <= d ------------------------------------------------------------------
def square(h):
    return [((1.0, 0.0), h), ((-1.0, 0.0), h), ((0.0, 1.0), h), ((0.0, -1.0), h)]


def hexagon(apothem):
    return [((math.cos(math.radians(30 + 60 * k)), math.sin(math.radians(30 + 60 * k))), apothem) for k in range(6)]


INTERIOR = {"wander_train": square(2.35), "wander_test": hexagon(2.1), "wander_test_dynamic": hexagon(2.1),
            "seed004_simple": square(2.35),
            "seed004_complex": square(2.85)}


def is_wall(p):
    return p.model == "walls" or p.name.startswith("wall_")


def interior_margin(shape, planes):
    """Smallest distance from the shape to the interior's boundary (negative: it crosses it)."""
    kind, g = shape
    out = math.inf
    for n, d in planes:
        n = np.array(n)
        reach = float(np.array(g[:2]) @ n) + g[2] if kind == "circle" else float((g @ n).max())
        out = min(out, d - reach)
    return out


def interior_corners(planes):
    """The interior polygon's corners: where neighbouring half-planes meet (the planes are listed in angle order for
    the hexagon; the square is reordered here)."""
    if len(planes) == 4:
        planes = [planes[0], planes[2], planes[1], planes[3]]
    out = []
    for (n1, d1), (n2, d2) in zip(planes, planes[1:] + planes[:1]):
        out.append(np.linalg.solve(np.array([n1, n2]), np.array([d1, d2])))
    return out


# -- loading, spawn, walls ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", WORLDS)
def test_each_world_loads_and_draws(name):
    from tb3_eval_gui.geometry import clean_world
    w = load_world(name)
    assert w.name == name and w.models[0].name == "ground_plane"
    assert w.robot.model == ("waffle_pi" if name.startswith("wander") else "burger")
    geometry = json.loads(json.dumps(w.geometry()))  # as run.json records it
    clean, problems = clean_world(geometry)
    assert problems == [] and len(clean["boxes"]) >= 4
    assert all(p.z0 <= 0.0 + 1e-9 and p.z1 >= 0.45 for p in plan_shapes(w))  # on the ground, above both LDS planes


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("name", WORLDS)
def test_spawn_pose_is_free_for_both_robots(name, robot):
    w = load_world(name)
    r = w.robot
    outline = robot_outline(robot, r.x, r.y, r.yaw)
    clearance = min(distance(a, (p.kind, p.geom)) for a in outline for p in plan_shapes(w))
    assert clearance >= 0.15, f"{name}: {robot} at the spawn pose is {clearance:.3f} m from an obstacle"
    with Simulator(name, robot=robot) as s:  # the simulator refuses a spawn inside an obstacle
        assert s.robot_pose() == (r.x, r.y, r.yaw)
        assert s.clearance() == pytest.approx(min(clearance, 0.5), abs=2e-3)  # PyBullet's, measured up to 0.5 m


@pytest.mark.parametrize("name", WORLDS)
def test_walls_enclose_the_interior_and_every_obstacle_lies_inside(name):
    w = load_world(name)
    planes = INTERIOR[name]
    shapes = plan_shapes(w)
    walls = [(p.kind, p.geom) for p in shapes if is_wall(p)]
    corners = interior_corners(planes)
    for a, b in zip(corners, corners[1:] + corners[:1]):  # along every side of the interior, at 1 cm steps
        edge = b - a
        n = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)  # outward (the corners run CCW)
        for t in np.linspace(0.0, 1.0, int(np.linalg.norm(edge) / 0.01) + 1):
            p = a + t * edge
            assert min(point_distance(p + 0.001 * n, s) for s in walls) <= 0.0, f"gap in the walls at {p}"
            if 0.01 < t < 0.99:
                assert min(point_distance(p - 0.001 * n, s) for s in walls) > 0.0, f"a wall reaches inside at {p}"
    for p in shapes:
        if not is_wall(p):
            assert interior_margin((p.kind, p.geom), planes) >= 0.0, f"{p.model}/{p.name} crosses the walls"


# -- the generated world --------------------------------------------------------------------------------------------
def blocks(world):
    return [p for p in plan_shapes(world) if p.model == "blocks"]


def layout(world):
    return json.dumps(world.geometry(), sort_keys=True)


def test_the_generated_world_is_plain_boxes_and_cylinders():
    w = load_world("wander_train")
    m = w.model("blocks")
    assert m.static and m.motion is None and [m.name for m in w.models] == ["ground_plane", "walls", "blocks"]
    kinds = [s.kind for s in m.shapes]
    assert kinds == ["box"] * 6 + ["cylinder"] * 6
    for s in m.shapes:
        size = s.size[0] if s.kind == "box" else 2 * s.radius
        assert 0.2 <= size <= 0.5 and (s.kind != "box" or s.size[0] == s.size[1])  # square blocks
        assert (s.size[2] if s.kind == "box" else s.length) == 0.5 and s.pos[2] == 0.25
    geo = w.geometry()
    assert len(geo["boxes"]) == 4 + 6 and len(geo["cylinders"]) == 6 and geo["tracked"] == []
    # the seed-3 layout that training runs in: a change here changes the training world (the generator's algorithm
    # or numpy's PCG64 stream); the drawn values are rounded (1 mm, 0.1 mrad), so this holds across platforms
    drawn = [(s.kind, s.name, s.pos, s.size, s.radius, round(yaw_from_quat(s.quat), 4)) for s in m.shapes]
    assert hashlib.sha256(repr(drawn).encode()).hexdigest()[:16] == WANDER_TRAIN_SEED3
    assert drawn[0] == ("box", "box_0", (1.049, 0.286, 0.25), (0.226, 0.226, 0.5), 0.0, drawn[0][5])


WANDER_TRAIN_SEED3 = "61f03bf70fdb03a1"


def test_the_same_seed_gives_the_same_world_and_another_seed_another():
    default = load_world("wander_train")
    assert layout(load_world("wander_train")) == layout(default)
    assert load_world("wander_train").models == default.models
    three = load_world("wander_train:seed=3")
    assert three.name == "wander_train:seed=3" and layout(three) == layout(default)
    assert load_world("wander_train", generate_seed=3).models == three.models
    layouts = {layout(load_world("wander_train", generate_seed=k)) for k in SEEDS}
    assert len(layouts) == len(SEEDS)
    assert load_world(f"{WORKSPACE}/src/tb3_sim_bullet/worlds/wander_train.yaml:seed=4").models == \
        load_world("wander_train:seed=4").models


@pytest.mark.parametrize("seed", SEEDS)
def test_clearances_hold_for_many_seeds(seed):
    w = load_world("wander_train", generate_seed=seed)
    shapes = blocks(w)
    assert len(shapes) == 12
    spawn = (w.robot.x, w.robot.y)
    for i, a in enumerate(shapes):
        assert point_distance(spawn, (a.kind, a.geom)) >= 0.6 - 1e-9, f"{a.name} near the spawn point"
        assert interior_margin((a.kind, a.geom), INTERIOR["wander_train"]) >= 0.45 - 1e-9, f"{a.name} near a wall"
        for b in shapes[i + 1:]:
            assert distance((a.kind, a.geom), (b.kind, b.geom)) >= 0.45 - 1e-9, f"{a.name} near {b.name}"
    waffle = get_robot("waffle_pi").extents()[1]
    assert 0.45 > waffle[1] - waffle[0]  # the Waffle Pi (0.306 m wide) fits through every gap
    with Simulator(w) as s:
        assert s.clearance() > 0.3


GEN = """robot: {pose: {x: 0.0, y: 0.0}}
models: [{name: ground_plane, static: true}]
generate:
  seed: 1
  area: {x: [-2.0, 2.0], y: [-2.0, 2.0]}
  boxes: {count: 2, size: [0.2, 0.4]}
  cylinders: {count: 2, size: [0.2, 0.4]}
"""
GEN_BLOCK = GEN[GEN.index("generate:"):]


@pytest.mark.parametrize("edit,field,msg", [
    (("seed: 1", "seed: -1"), "generate.seed", "integer >= 0"),
    (("seed: 1", "seed: 1.5"), "generate.seed", "must be an integer"),
    (("  seed: 1\n", ""), "generate.seed", "missing"),
    (("  area: {x: [-2.0, 2.0], y: [-2.0, 2.0]}\n", ""), "generate.area", "missing"),
    (("x: [-2.0, 2.0]", "x: [2.0, -2.0]"), "generate.area.x", "min < max"),
    (("x: [-2.0, 2.0]", "x: [-2.0]"), "generate.area.x", "list of 2 numbers"),
    (("y: [-2.0, 2.0]}", "y: [-2.0, 2.0], z: [0, 1]}"), "generate.area.z", "unknown field"),
    (("boxes: {count: 2,", "boxes: {count: -1,"), "generate.boxes.count", "integer >= 0"),
    (("boxes: {count: 2, size: [0.2, 0.4]}", "boxes: {count: 2, size: [0.4, 0.2]}"), "generate.boxes.size",
     "min <= max"),
    (("cylinders: {count: 2, size: [0.2, 0.4]}", "cylinders: {count: 2, size: [0.0, 0.4]}"),
     "generate.cylinders.size[0]", "> 0"),
    (("cylinders: {count: 2, size: [0.2, 0.4]}", "cylinders: {count: 2}"), "generate.cylinders.size", "missing"),
    (("cylinders: {count: 2,", "cylinders: {count: 2, shape: round,"), "generate.cylinders.shape", "unknown field"),
    (("  seed: 1\n", "  seed: 1\n  gap: -0.1\n"), "generate.gap", ">= 0"),
    (("  seed: 1\n", "  seed: 1\n  spawn_clearance: far\n"), "generate.spawn_clearance", "finite number"),
    (("  seed: 1\n", "  seed: 1\n  max_tries: 0\n"), "generate.max_tries", "integer >= 1"),
    (("  seed: 1\n", "  seed: 1\n  max_layouts: 0\n"), "generate.max_layouts", "integer >= 1"),
    (("  seed: 1\n", "  seed: 1\n  height: 0\n"), "generate.height", "> 0"),
    (("  seed: 1\n", "  seed: 1\n  spacing: 0.5\n"), "generate.spacing", "unknown field"),
    (("  seed: 1\n", "  seed: 1\n  model: ground_plane\n"), "models[1].name", "duplicate name"),
    (("count: 2, size", "count: 0, size"), "generate", "generates nothing"),
    ((GEN_BLOCK, "generate: 3\n"), "generate", "must be a mapping, got int"),
])
def test_bad_generate_fields_are_named(tmp_path, edit, field, msg):
    assert edit[0] in GEN
    p = tmp_path / "gen.yaml"
    p.write_text(GEN.replace(edit[0], edit[1]))
    with pytest.raises(WorldError) as e:
        load_world(str(p))
    assert str(e.value).startswith(f"gen.yaml: {field}: ") and msg in str(e.value), str(e.value)


def test_the_readme_generate_example_is_wander_trains_block(tmp_path):
    from tb3_sim_bullet import paths
    readme = open(paths.worlds_dir() + "/README.md").read()
    block = readme.split("```yaml\ngenerate:", 1)[1].split("```", 1)[0]
    p = tmp_path / "example.yaml"
    p.write_text("robot: {model: waffle_pi, pose: {x: 0.0, y: 0.0}}\nmodels: []\ngenerate:" + block)
    assert load_world(str(p)).model("blocks") == load_world("wander_train").model("blocks")


def test_a_placement_that_cannot_succeed_stops_with_an_error(tmp_path):
    p = tmp_path / "crowded.yaml"
    p.write_text(GEN.replace("count: 2,", "count: 40,").replace("  seed: 1\n", "  seed: 1\n  max_tries: 50\n"))
    t0 = time.monotonic()
    with pytest.raises(WorldError, match=r"crowded.yaml: generate: no layout in 50 tries \(max_layouts\) of 50 "
                                         r"candidate centres per block \(max_tries\) keeps gap 0.45 m"):
        load_world(str(p))
    assert time.monotonic() - t0 < 60.0  # bounded: max_layouts x max_tries candidates at most (a loaded machine too)
    p.write_text(GEN.replace("x: [-2.0, 2.0]", "x: [-0.5, 0.5]"))
    with pytest.raises(WorldError, match=r"generate: boxes\[0\] \(size 0.\d+ m\) does not fit in the area"):
        load_world(str(p))


def test_seed_overrides_are_checked():
    with pytest.raises(WorldError, match=r"stage_1.yaml: generate: missing: seed=3 is given"):
        load_world("stage_1:seed=3")
    with pytest.raises(WorldError, match=r"wander_train: seed: the generate seed must be an integer >= 0, got 'x'"):
        load_world("wander_train:seed=x")
    with pytest.raises(WorldError, match="integer >= 0, got -1"):
        load_world("wander_train", generate_seed=-1)
    with pytest.raises(WorldError, match="seed=3 in the name and generate_seed=4 disagree"):
        load_world("wander_train:seed=3", generate_seed=4)
    with pytest.raises(WorldError, match="a loaded World cannot be generated again"):
        load_world(load_world("wander_train"), generate_seed=1)
    assert load_world("stage_3:kinematic").name == "stage_3:kinematic"  # the variant syntax is unchanged


# -- the simulator sees the geometry --------------------------------------------------------------------------------
@pytest.mark.parametrize("name,robot,pose", [
    ("wander_train", "waffle_pi", None), ("wander_train:seed=7", "burger", None),
    ("wander_test", "waffle_pi", None), ("wander_test", "burger", (1.65, 0.55, 2.0)),
    ("seed004_simple", "burger", None), ("seed004_simple", "waffle_pi", (0.6, -0.6, 0.7)),
    ("seed004_complex", "burger", None), ("seed004_complex", "waffle_pi", (1.0, 0.3, -1.0)),
])
def test_the_lidar_sees_the_geometry(name, robot, pose):
    w = load_world(name)
    with Simulator(w, robot=robot) as s:
        if pose is not None:
            s.set_model_state(s.robot_name, (pose[0], pose[1], 0.0) + quat_from_yaw(pose[2]))
        actual = s.true_ranges()
        expected = expected_scan(w, s)
    ranges = np.array([r for r, _ in expected])
    bad = np.abs(actual - ranges) > 3e-3  # Bullet's ray cast is up to ~2.3 mm short on round shapes
    assert not bad.any(), f"beams {np.flatnonzero(bad)}: {actual[bad]} != {ranges[bad]}"
    seen = [(r, p.name) for r, p in expected if p is not None and not is_wall(p)]
    assert seen, f"{name}: no obstacle in view"  # an obstacle, not only walls, at the distance the file implies


def test_the_moving_box_moves_and_the_lidar_follows_it():
    w = load_world("seed004_complex")
    assert w.tracked_obstacles() == [("mover", "mover", (0.0, 0.0))]
    (t,) = w.geometry()["tracked"]
    assert t["model"] == "mover" and t["radius"] == pytest.approx(0.2 * math.sqrt(2))
    assert {"center": [-0.4, -0.75], "size": [0.4, 0.4], "yaw": 0.0, "model": "mover"} in w.geometry()["boxes"]
    with Simulator(w) as s:
        down = int(np.argmin(np.abs(s.lidar.angles() - 1.5 * math.pi)))  # the beam nearest straight to the right
        seen, xs = [], []
        for k in range(400):  # 40 s of sim time in steps of 0.1 s: there, back, and on again
            pose, _tw = s.get_model_state("mover")
            xs.append(pose[0])
            assert pose[1] == pytest.approx(-0.75) and pose[2] == 0.0
            if k % 10 == 0:  # each second: the beam's range is the geometry's with the box where it now is
                seen.append(s.true_ranges()[down])
                assert seen[-1] == pytest.approx(expected_scan(w, s, {"mover": pose})[down][0], abs=1e-3)
            s.advance(3)
        assert xs[100] == pytest.approx(-0.4 + 100 * 0.01, abs=0.011)  # 0.1 m/s east
        assert min(xs) == pytest.approx(-0.4) and max(xs) == pytest.approx(0.95, abs=0.011)
        assert 130 < xs.index(max(xs)) < 140 and xs[-1] > xs[280]  # it turned back at 13.5 s, then east again
        assert min(seen) < 0.7 and max(seen) > 2.5  # the box passes the beam: near, then the far wall
        s.reset()
        assert s.get_model_state("mover")[0][:2] == (-0.4, -0.75)
    from tb3_eval_gui.geometry import clean_world
    clean, problems = clean_world(w.geometry())
    assert problems == [] and all(b.get("model") != "mover" for b in clean["boxes"])  # drawn per step


def test_the_dynamic_test_world_is_wander_test_with_two_boxes_that_shuttle_without_meeting():
    static, dynamic = load_world("wander_test"), load_world("wander_test_dynamic")
    assert dynamic.robot == static.robot
    assert [m for m in dynamic.models if m.name not in ("mover_ew", "mover_ns")] == list(static.models)
    assert [label for label, _m, _o in dynamic.tracked_obstacles()] == ["mover_ew", "mover_ns"]
    with Simulator(dynamic) as s:
        path = {"mover_ew": [], "mover_ns": []}
        for _ in range(1300):  # 130 s of sim time: two full loops of 60 s and a bit
            for name, xs in path.items():
                xs.append(s.get_model_state(name)[0][:2])
            s.advance(3)
    ew, ns = np.array(path["mover_ew"]), np.array(path["mover_ns"])
    assert ew[:, 1] == pytest.approx(0.55) and ns[:, 0] == pytest.approx(0.55)  # each keeps to its corridor
    # a leg ends within its 0.05 m tolerance of the target, as seed004_complex's box does
    assert ew[:, 0].min() == pytest.approx(-1.5) and ew[:, 0].max() == pytest.approx(1.45, abs=0.011)
    assert ns[:, 1].min() == pytest.approx(-1.45, abs=0.011) and ns[:, 1].max() == pytest.approx(1.5)
    assert ew[100, 0] == pytest.approx(-1.5 + 100 * 0.01, abs=0.011)  # 0.1 m/s
    gap = np.min(np.abs(ew - ns).max(axis=1))  # Chebyshev distance of the centres: below 0.3 m they would overlap
    assert gap > 0.5, gap  # at least 0.2 m between the boxes at all times
    for shapes in (plan_shapes(dynamic, {"mover_ew": (x, 0.55, 0.0, 0, 0, 0, 1)}) for x in (-1.5, 0.0, 1.5)):
        box = next(p for p in shapes if p.model == "mover_ew")
        pillars = [p for p in shapes if p.kind == "circle"]
        assert min(distance(("poly", box.geom), ("circle", p.geom)) for p in pillars) > 0.2  # room around it


# -- goals ----------------------------------------------------------------------------------------------------------
def mover_positions(world):
    """Every position of seed004_complex's box over two full loops of its waypoint motion."""
    m = world.model("mover")
    x, y, state = m.pose[0], m.pose[1], 0
    out = [(x, y)]
    for _ in range(2 * 400):
        x, y, state, _d = waypoint_step(m.motion, state, x, y)
        out.append((x, y))
    return out


GOAL_FILES = [(world, f"goals_{world}{part}.txt") for world in ("seed004_simple", "seed004_complex")
              for part in ("", "_train")]


@pytest.mark.parametrize("world,goals_file", GOAL_FILES)
def test_every_goal_is_in_free_space(world, goals_file):
    from turtlebot3_dqn.tasks.goals import load_goals
    w = load_world(world)
    goals = load_goals(WORKSPACE / goals_file)
    assert len(goals) == (13 if goals_file.endswith("_train.txt") else 99)
    static = [(p.kind, p.geom) for p in plan_shapes(w) if p.model != "mover"]
    moving = []
    if world == "seed004_complex":
        xs = [x for x, _ in mover_positions(w)]
        assert min(xs) == pytest.approx(-0.4) and max(xs) == pytest.approx(0.95, abs=0.011)
        moving = [("poly", box_corners(np.array(c), (0.4, 0.4), 0.0)) for c in mover_positions(w)[::5]]
    for g in goals:
        clear = min(point_distance(g, s) for s in static + moving)
        assert clear >= 0.3, f"{goals_file}: goal {g} is {clear:.3f} m from an obstacle"
        assert interior_margin(("circle", (g[0], g[1], 0.0)), INTERIOR[world]) >= 0.3


@pytest.mark.parametrize("world", ["seed004_simple", "seed004_complex"])
def test_goal_files_are_made_by_the_list_sampler(world):
    """The test goals are 99 draws of the list sampler (seed 0) over the training list, as goals_stage_4.txt is over
    stage 4's; the presets train on that list and test on those goals."""
    from turtlebot3_dqn.tasks import goals
    from turtlebot3_dqn.tasks.preset import load_task
    made = subprocess.run([".venv/bin/python", "-m", "turtlebot3_dqn.goals", "--count", "99", "--seed", "0",
                           "--train-file", f"goals_{world}_train.txt"], cwd=WORKSPACE, capture_output=True,
                          text=True, timeout=120)
    assert made.returncode == 0, made.stderr
    assert made.stdout == (WORKSPACE / f"goals_{world}.txt").read_text()
    task = load_task(world)
    assert (task.world, task.goals.test_file, task.goals.train_file) == (world, f"goals_{world}.txt",
                                                                         f"goals_{world}_train.txt")
    train = goals.load_goals(WORKSPACE / task.goals.train_file)
    sampler = goals.make_sampler(task, seed=0)
    assert sampler.initial() == (0.6, 0.0) == train[0]
    assert [sampler.next() for _ in range(99)] == goals.load_goals(WORKSPACE / task.goals.test_file)
    assert goals.make_sampler(load_task("stage_4")).goals == goals.STAGE4_GOALS  # stage 4 keeps its list


# -- the launch file ------------------------------------------------------------------------------------------------
def test_launch_a_world_with_the_waffle_pi():
    """roslaunch tb3_sim_bullet turtlebot3_world.launch world:=wander_test model:=waffle_pi: the Waffle Pi at the
    world's spawn point (x_pos / y_pos empty: the world's), the world announced."""
    master = RosMaster().start()
    proc = None
    try:
        proc = start_node(["roslaunch", "--wait", "tb3_sim_bullet", "turtlebot3_world.launch", "world:=wander_test",
                           "model:=waffle_pi", "lockstep:=true"], master, log_name="launch_wander_test")
        wait_for_service(master, "/gazebo/get_model_state", timeout=60, proc=proc)
        r = subprocess.run(["rosservice", "call", "/gazebo/get_model_state", "{model_name: turtlebot3_waffle_pi}"],
                           env=master.env, capture_output=True, text=True, timeout=60)
        assert "success: True" in r.stdout and "x: -1.65" in r.stdout and "y: -0.5" in r.stdout, r.stdout + r.stderr
        assert master.get_param("/gazebo/world_name") == "wander_test"
        assert master.get_param("/gazebo/robot_model") == "waffle_pi"
    finally:
        if proc is not None:
            stop_process(proc)
        master.stop()
    dump = subprocess.run(["roslaunch", "--dump-params", "tb3_sim_bullet", "turtlebot3_world.launch",
                           "world:=wander_train:seed=7", "robot_description:=true"], capture_output=True, text=True,
                          timeout=60)
    assert dump.returncode == 0, dump.stderr
    assert "/gazebo/world: wander_train:seed=7" in dump.stdout and "turtlebot3_waffle_pi" in dump.stdout
