"""Robots as data: the Burger and the Waffle Pi (robots/*.yaml) against the reference's numbers and their URDFs; the
collision range from the footprint and the LDS pose, checked by driving each robot into a wall and into a cylinder
in the simulator; the launch files' `model:=waffle_pi` through a real master."""
import json
import math
import re
import subprocess
import xmlrpc.client
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from tb3_sim_bullet.harness import WORKSPACE, RosMaster, node_output, start_node, start_simulator, stop_process
from tb3_sim_bullet import paths
from tb3_sim_bullet.errors import RobotError, SimError, WorldError
from tb3_sim_bullet.robot import (BURGER, COLLISION_MARGIN, REFERENCE_COLLISION_RANGE, ROBOT_MODELS, WAFFLE_PI, Lds,
                                  beam_angles, collision_range, collision_ranges, get_robot, lds_reach, load_robot,
                                  outline_distances, support_distances)
from tb3_sim_bullet.shapes import Shape
from tb3_sim_bullet.simulator import Simulator
from tb3_sim_bullet.transforms import quat_from_rpy, quat_from_yaw, quat_rotate
from tb3_sim_bullet.world import load_world

ROBOTS = ("burger", "waffle_pi")

# -- the reference's numbers (turtlebot3_description noetic, the e-Manual; see the package README, "Robots") -------
REF = {
    "burger": dict(gazebo="turtlebot3_burger", lds=(-0.032, 0.0, 0.182), separation=0.160, v=0.22, w=2.84,
                   x=(-0.102, 0.038), y=0.089, height=0.191, size=(0.140, 0.178),
                   parts={"base_link": ((-0.102, 0.038), (-0.070, 0.070), (0.0085, 0.1515)),
                          "wheel_left_link": ((-0.033, 0.033), (0.071, 0.089), (0.0, 0.066)),
                          "base_scan": ((-0.072, 0.038), (-0.055, 0.055), (0.160, 0.191))},
                   front=0.070, back=0.070, side=0.089, farthest=0.110,
                   rays=(0.070, 0.073, 0.082, 0.096, 0.100, 0.091, 0.070, 0.074, 0.086, 0.090, 0.076, 0.071)),
    "waffle_pi": dict(gazebo="turtlebot3_waffle_pi", lds=(-0.064, 0.0, 0.132), separation=0.287, v=0.26, w=1.82,
                      x=(-0.197, 0.0855), y=0.153, height=0.141, size=(0.2825, 0.306),
                      parts={"base_link": ((-0.197, 0.069), (-0.133, 0.133), (0.010, 0.104)),
                             "wheel_left_link": ((-0.033, 0.033), (0.135, 0.153), (0.0, 0.066)),
                             "base_scan": ((-0.104, 0.006), (-0.055, 0.055), (0.110, 0.141)),
                             "camera_link": ((0.0705, 0.0855), (-0.015, 0.015), (0.0935, 0.1205))},
                      front=0.1495, back=0.133, side=0.153, farthest=0.188,
                      rays=(0.149, 0.138, 0.156, 0.182, 0.172, 0.156, 0.133, 0.141, 0.163, 0.171, 0.145, 0.134)),
}


def shape_extents(s):
    """((x0, x1), (y0, y1), (z0, z1)) of one robot shape (boxes and axis-aligned cylinders)."""
    if s.kind == "box":
        h = [0.5 * v for v in s.size]
    else:
        axis = np.abs(np.round(quat_rotate(s.quat, (0.0, 0.0, 1.0)), 9))
        h = [axis[i] * 0.5 * s.length + (1 - axis[i]) * s.radius for i in range(3)]
    return tuple((s.pos[i] - h[i], s.pos[i] + h[i]) for i in range(3))


@pytest.mark.parametrize("name", ROBOTS)
def test_robot_numbers_match_the_reference(name):
    m, ref = get_robot(name), REF[name]
    assert m.name == name and m.gazebo_name == ref["gazebo"] and m.urdf == f"{ref['gazebo']}.urdf"
    assert m.scan_offset == m.lds.pos == ref["lds"] and m.lds.frame == "base_scan"
    lds = m.lds
    assert (lds.samples, lds.angle_min, lds.angle_max, lds.range_min, lds.range_max, lds.noise_stddev,
            lds.update_rate) == (360, 0.0, 6.28319, 0.12, 3.5, 0.01, 5.0)
    assert (m.wheel_separation, m.wheel_radius) == (ref["separation"], 0.033)
    assert (m.max_linear_speed, m.max_angular_speed) == (ref["v"], ref["w"])
    (x0, x1), (y0, y1), (z0, z1) = m.extents()
    assert (x0, x1) == pytest.approx(ref["x"], abs=1e-9) and (y0, y1) == pytest.approx((-ref["y"], ref["y"]), abs=1e-9)
    assert z0 == pytest.approx(0.0, abs=1e-9) and z1 == pytest.approx(ref["height"], abs=6e-4)
    assert (x1 - x0, y1 - y0) == pytest.approx(ref["size"], abs=1e-9)
    shapes = {s.name: s for s in m.shapes}
    for link, ext in ref["parts"].items():
        np.testing.assert_allclose(shape_extents(shapes[link]), ext, rtol=0, atol=5e-4, err_msg=link)  # mm
    # the right wheel mirrors the left
    (a, b), (c, d), _ = shape_extents(shapes["wheel_right_link"])
    assert (c, d) == pytest.approx((-ref["parts"]["wheel_left_link"][1][1], -ref["parts"]["wheel_left_link"][1][0]))


@pytest.mark.parametrize("name", ROBOTS)
def test_footprint_seen_from_the_lds_matches_the_reference(name):
    """The reference's table of where each of the 24 rays leaves the URDF footprint, and its front / back / side /
    farthest distances from the LDS centre."""
    m, ref = get_robot(name), REF[name]
    out = outline_distances(m, beam_angles(m, 24))
    assert out[:12] == pytest.approx(ref["rays"], abs=6e-4)
    assert out[12:] == pytest.approx(out[:12][::-1], abs=1e-6)  # ray 23 - k mirrors ray k
    assert outline_distances(m, [0.0])[0] == pytest.approx(ref["front"], abs=6e-4)
    assert outline_distances(m, [math.pi])[0] == pytest.approx(ref["back"], abs=6e-4)
    assert support_distances(m, [math.pi / 2, -math.pi / 2]) == pytest.approx([ref["side"]] * 2, abs=6e-4)
    assert lds_reach(m) == pytest.approx(ref["farthest"], abs=6e-4)
    # the reach is the largest outline distance over all directions
    dense = outline_distances(m, np.linspace(0, 2 * math.pi, 20001))
    assert dense.max() == pytest.approx(lds_reach(m), abs=1e-5) and dense.max() <= lds_reach(m) + 1e-12


def test_collision_ranges_of_both_robots():
    """Burger: the reference's 0.13 (its LDS reach 0.110 + the 0.02 margin); Waffle Pi: 0.208, more than any
    distance from its LDS to its body (so 0.13 can never fire on a touch: the reference's issue #12)."""
    assert collision_range("burger") == pytest.approx(REFERENCE_COLLISION_RANGE, abs=5e-4)
    assert collision_range("waffle_pi") == pytest.approx(0.2081, abs=1e-4)
    assert collision_range(WAFFLE_PI, margin=0.0) == pytest.approx(lds_reach(WAFFLE_PI))
    assert outline_distances(WAFFLE_PI, np.linspace(0, 2 * math.pi, 3601)).min() > REFERENCE_COLLISION_RANGE
    for m in (BURGER, WAFFLE_PI):
        for beams in (11, 24, 37, 360):
            theta = beam_angles(m, beams)
            cr = collision_ranges(m, beams)
            assert cr.shape == (beams,) and np.all(cr > m.lds.range_min)  # a range below range_min never fires
            assert np.all(cr >= outline_distances(m, theta) + COLLISION_MARGIN - 1e-12)
            assert np.all(cr >= support_distances(m, theta) + COLLISION_MARGIN - 1e-12)
    # per beam the Waffle Pi's front is tighter than the scalar; the Burger's floor is just above range_min
    assert collision_ranges(WAFFLE_PI, 24)[0] == pytest.approx(0.1716, abs=1e-3)
    assert collision_ranges(BURGER, 24)[0] == pytest.approx(0.121)
    with pytest.raises(ValueError, match="gaps of 180 degrees"):
        collision_ranges(BURGER, 2)


def test_beam_angles_are_the_simulators():
    for beams in (1, 11, 24, 37, 360):
        assert np.array_equal(beam_angles(BURGER, beams), BURGER.lds.with_samples(beams).angles())


def test_burger_is_bit_identical_to_the_former_python_literals():
    """The shipped models and the byte-for-byte tests were made with these numbers."""
    wheel_q = quat_from_rpy(-math.pi / 2, 0.0, 0.0)
    former = (
        Shape("box", "base_link", pos=(-0.032, 0.0, 0.080), size=(0.140, 0.140, 0.143), color=(0.3, 0.3, 0.3, 1)),
        Shape("cylinder", "base_scan", pos=(-0.017, 0.0, 0.1755), radius=0.055, length=0.0315,
              color=(0.1, 0.1, 0.1, 1)),
        Shape("cylinder", "wheel_left_link", pos=(0.0, 0.080, 0.033), quat=wheel_q, radius=0.033, length=0.018,
              color=(0.1, 0.1, 0.1, 1)),
        Shape("cylinder", "wheel_right_link", pos=(0.0, -0.080, 0.033), quat=wheel_q, radius=0.033, length=0.018,
              color=(0.1, 0.1, 0.1, 1)),
    )
    assert BURGER.shapes == former
    assert (BURGER.scan_offset, BURGER.wheel_separation, BURGER.wheel_radius) == ((-0.032, 0.0, 0.182), 0.160, 0.033)
    with Simulator("stage_1") as s:
        assert s.lidar == Lds(pos=(-0.032, 0.0, 0.182), samples=24)


def _urdf_collisions(path):
    """{link: (xyz of its collision origin in base_footprint, geometry element)} from a URDF's fixed chain (the
    joints here are all translations but the wheel and caster roll of -1.57, which does not move their origins)."""
    root = ET.parse(path).getroot()
    parent = {}
    for j in root.findall("joint"):
        xyz = tuple(float(v) for v in j.find("origin").get("xyz").split())
        parent[j.find("child").get("link")] = (j.find("parent").get("link"), xyz, j.find("origin").get("rpy"))

    def origin(link):
        if link == "base_footprint":
            return np.zeros(3)
        p, xyz, _ = parent[link]
        return origin(p) + np.array(xyz)

    out = {}
    for link in root.findall("link"):
        c = link.find("collision")
        if c is not None:
            xyz = np.array([float(v) for v in c.find("origin").get("xyz").split()])
            rpy = parent[link.get("name")][2]
            if rpy.split()[0] == "-1.57":  # wheels and casters: the link's y is base_link's -z
                xyz = np.array([xyz[0], -xyz[2], xyz[1]])
            out[link.get("name")] = (origin(link.get("name")) + xyz, c.find("geometry")[0])
    return out, origin


@pytest.mark.parametrize("name", ROBOTS)
def test_robot_file_agrees_with_its_urdf(name):
    m = get_robot(name)
    collisions, origin = _urdf_collisions(paths.urdf_file(m.urdf))
    assert ET.parse(paths.urdf_file(m.urdf)).getroot().get("name") == m.gazebo_name
    assert tuple(origin("base_scan")) == pytest.approx(m.lds.pos, abs=1e-12)
    for s in m.shapes:
        xyz, geom = collisions[s.name]
        assert tuple(xyz) == pytest.approx(s.pos, abs=1e-12), s.name
        if s.kind == "box":
            assert tuple(float(v) for v in geom.get("size").split()) == s.size
        else:
            assert (float(geom.get("radius")), float(geom.get("length"))) == (s.radius, s.length)
    left = origin("wheel_left_link")[1] - origin("wheel_right_link")[1]
    assert left == pytest.approx({"burger": 0.160, "waffle_pi": 0.288}[name])  # the plugin's 0.287 for the Waffle Pi
    left_out = set(collisions) - {s.name for s in m.shapes}
    casters = {"caster_back_link"} if name == "burger" else {"caster_back_left_link", "caster_back_right_link"}
    assert left_out == casters


ROBOT_FILE = """\
gazebo_name: turtlebot3_test
urdf: turtlebot3_burger.urdf
shapes:
  - {name: base_link, type: box, size: [0.2, 0.2, 0.1], pos: [0.0, 0.0, 0.06]}
  - {name: wheel_left_link, type: cylinder, axis: y, radius: 0.033, length: 0.018, pos: [0.0, 0.1, 0.033]}
lds: {pos: [0.0, 0.0, 0.15], range_min: 0.12, range_max: 3.5, noise_stddev: 0.01}
wheels: {separation: 0.2, radius: 0.033}
limits: {max_linear_speed: 0.2, max_angular_speed: 2.0}
"""


def test_a_robot_file_of_ones_own(tmp_path):
    p = tmp_path / "mybot.yaml"
    p.write_text(ROBOT_FILE)
    m = load_robot(str(p))
    assert m.name == "mybot" and m.lds.samples == 360 and m.lds.angle_max == 6.28319
    assert lds_reach(m) == pytest.approx(math.hypot(0.1, 0.1)) and m.extents()[1] == pytest.approx((-0.1, 0.109))


def test_robot_readme_example_loads(tmp_path):
    readme = (WORKSPACE / "src" / "tb3_sim_bullet" / "robots" / "README.md").read_text()
    (tmp_path / "burger.yaml").write_text(readme.split("```yaml\n", 1)[1].split("```", 1)[0])
    m = load_robot(str(tmp_path / "burger.yaml"))
    assert m.name == "burger" and m.lds == BURGER.lds and m.shapes[0].size == BURGER.shapes[0].size
    assert (m.wheel_separation, m.max_angular_speed) == (0.160, 2.84)


@pytest.mark.parametrize("edit,field,msg", [
    (("gazebo_name: turtlebot3_test\n", "name: other\ngazebo_name: turtlebot3_test\n"), "name", "file's name"),
    (("urdf: turtlebot3_burger.urdf", "urdf: nope.urdf"), "urdf", "no file"),
    (("axis: y", "axis: w"), "shapes[1].axis", "x, y or z"),
    (("type: box", "type: mesh"), "shapes[0].type", "unknown shape type"),
    (("range_max: 3.5", "range_max: 0.1"), "lds.range_max", "must be > range_min"),
    (("range_min: 0.12", "range_min: -1"), "lds.range_min", "> 0"),
    (("lds: {pos: [0.0, 0.0, 0.15],", "lds: {"), "lds.pos", "missing"),
    (("pos: [0.0, 0.0, 0.15]", "pos: [1.0, 0.0, 0.15]"), "lds.pos", "outside the footprint"),
    (("limits: {", "limits: {top_speed: 1, "), "limits.top_speed", "unknown field"),
    (("separation: 0.2", "separation: 0"), "wheels.separation", "> 0"),
])
def test_robot_file_errors_name_file_and_field(tmp_path, edit, field, msg):
    p = tmp_path / "mybot.yaml"
    assert edit[0] in ROBOT_FILE
    p.write_text(ROBOT_FILE.replace(edit[0], edit[1]))
    with pytest.raises(RobotError, match=re.escape(f"mybot.yaml: {field}: ") + f".*{msg}"):
        load_robot(str(p))


def test_unknown_models_are_refused_with_the_known_ones():
    with pytest.raises(RobotError, match=r"unknown robot model 'waffle' \(known: burger, waffle_pi\)"):
        get_robot("waffle")
    with pytest.raises(SimError, match="unknown robot model 'waffle'"):
        Simulator("stage_1", robot="waffle")
    assert sorted(ROBOT_MODELS) == ["burger", "waffle_pi"]


def test_world_robot_entry_and_the_model_override(tmp_path):
    w = load_world("stage_1").with_robot_model("waffle_pi")
    assert (w.robot.name, w.robot.model) == ("turtlebot3_waffle_pi", "waffle_pi")
    assert load_world("stage_1").with_robot_model("burger") == load_world("stage_1")
    p = tmp_path / "w.yaml"
    p.write_text("robot: {model: waffle_pi, pose: {x: 0.5}}\nmodels: []\n")
    w = load_world(str(p))
    assert (w.robot.name, w.robot.model) == ("turtlebot3_waffle_pi", "waffle_pi")
    assert w.with_robot_model("burger").robot.name == "turtlebot3_burger"
    p.write_text("robot: {name: tb3_0, model: waffle_pi, pose: {}}\nmodels: []\n")
    assert load_world(str(p)).with_robot_model("burger").robot.name == "tb3_0"  # a name of the world's own stays
    p.write_text("robot: {model: waffle, pose: {}}\nmodels: []\n")
    with pytest.raises(WorldError, match="w.yaml: robot.model: unknown robot model 'waffle'"):
        load_world(str(p))


@pytest.mark.parametrize("world", ["stage_1", "stage_2", "stage_3", "stage_4"])
def test_the_waffle_pi_in_every_stage(world):
    with Simulator(world, robot="waffle_pi") as s:
        assert s.robot_name == "turtlebot3_waffle_pi" and s.model_names()[-1] == "turtlebot3_waffle_pi"
        assert s.robot_model is WAFFLE_PI and s.lidar.samples == 24 and s.clearance() > 0.1
        assert s.get_model_state("turtlebot3_waffle_pi")[0][:2] == ((-0.7, 0.0) if world == "stage_4" else (0.0, 0.0))


# -- driving into walls and cylinders ------------------------------------------------------------------------------
WALL = "{type: box, size: [0.15, 10.0, 0.5], pos: [0.9, 0.0, 0.25]}"  # its face at x = 0.825


def cylinder(r, dy):
    return f"{{type: cylinder, radius: {r}, length: 0.5, pos: [0.8, {dy:.4f}, 0.25]}}"


def probe_world(tmp_path, robot, obstacle):
    p = tmp_path / f"probe_{robot}_{abs(hash(obstacle))}.yaml"
    p.write_text(f"robot: {{model: {robot}, pose: {{x: 0.0, y: 0.0}}}}\n"
                 f"models:\n  - name: obstacle\n    static: true\n    shapes: [{obstacle}]\n")
    return str(p)


def fires(ranges, threshold, lds):
    """The collision test on a scan as the DQN port reads it: -inf (too near) as range_min, +inf as range_max."""
    r = np.asarray(ranges, dtype=np.float64).copy()
    r[np.isneginf(r) | np.isnan(r)] = lds.range_min
    r[np.isposinf(r)] = lds.range_max
    return bool(np.any((r > 0) & (r < threshold)))


def collision_tests(m, beams=24):
    return {"collision_range": collision_range(m), "collision_ranges": collision_ranges(m, beams),
            "outline + margin": np.maximum(outline_distances(m, beam_angles(m, beams)) + COLLISION_MARGIN,
                                           m.lds.range_min + 1e-3),
            "reference 0.13": REFERENCE_COLLISION_RANGE}


def drive_until_touch(sim, x0, yaw, v, w, tests, max_ticks=400):
    """Tick by tick (1/30 s) with noise-free ranges: {test: first tick it fires}, tick of the first touch."""
    sim.set_model_state(sim.robot_name, (x0, 0.0, 0.0) + quat_from_yaw(yaw))
    lds = sim.robot_model.lds
    fired = {}
    for t in range(max_ticks + 1):
        if t:
            sim.tick()
        r = np.clip(sim.true_ranges(), lds.range_min, lds.range_max)  # REP 117: true <= range_min reads -inf
        for key, thr in tests.items():
            if key not in fired and fires(r, thr, lds):
                fired[key] = t
        if sim.clearance() <= 0.0:  # the contact mover stops the body at the touch
            return fired, t
        sim.set_cmd(v, w)
    raise AssertionError(f"no touch within {max_ticks} ticks (yaw {math.degrees(yaw):.0f} deg, v {v}, w {w})")


def approaches(m):
    """(kind, obstacle, start x, yaw, v, w): walls head-on to 75 degrees off, backing into the corners, the DQN's
    arcs (0.15 m/s, +-0.75 and -1.5 rad/s) started near the wall; cylinders hit anywhere across the body's width."""
    vmax, front, side = m.max_linear_speed, m.extents()[0][1], m.extents()[1][1]
    out = [("wall", WALL, 0.4, math.radians(a), vmax, 0.0) for a in range(-75, 76, 15)]
    out += [("wall", WALL, 0.4, math.radians(a), -vmax, 0.0) for a in (105, 125, 150, 180, 210, 235)]
    out += [("wall", WALL, 0.825 - front - 0.1, math.radians(a), 0.15, w) for a in (-30, 0, 30) for w in (-1.5, 0.75)]
    for r in (0.05, 0.12, 0.15):
        out += [(f"cylinder r {r}", cylinder(r, f * (side + r - 0.003)), 0.0, 0.0, vmax, 0.0)
                for f in np.linspace(-1.0, 1.0, 9)]
    return out


@pytest.mark.parametrize("name", ROBOTS)
def test_collision_fires_before_the_body_touches(tmp_path, name):
    """At the robot's top speed, checked every 1/30 s: `min(scan) < collision_range` and the per-beam test fire
    before the body touches, for walls at every angle (forward, backing into the corners, DQN arcs) and cylinders of
    r 0.05-0.15 hit anywhere across the front. The naive per-beam test (ray outline + margin) misses the Waffle Pi's
    rear corners (backing into a wall at 125 degrees); the reference's 0.13 misses every Waffle Pi touch (its
    issue #12)."""
    m = get_robot(name)
    tests = collision_tests(m)
    late = {k: [] for k in tests}
    n = 0
    for kind, obstacle, x0, yaw, v, w in approaches(m):
        with Simulator(probe_world(tmp_path, name, obstacle)) as s:
            fired, touch = drive_until_touch(s, x0, yaw, v, w, tests)
        n += 1
        for key in tests:
            if fired.get(key, touch) >= touch:
                late[key].append((kind, round(math.degrees(yaw)), v, w))
    assert n == 50
    assert late["collision_range"] == [] and late["collision_ranges"] == []
    if name == "waffle_pi":
        assert [(k, a, v) for k, a, v, _ in late["outline + margin"]] == [("wall", 125, -0.26), ("wall", 235, -0.26)]
        assert len(late["reference 0.13"]) == n
    else:
        assert late["outline + margin"] == [] and late["reference 0.13"] == []


@pytest.mark.parametrize("name", ROBOTS)
def test_collision_is_declared_by_the_scan_of_the_touch_at_the_dqn_rate(tmp_path, name):
    """The DQN's loop: 0.15 m/s, one noisy scan per 0.2 s. A step travels 0.03 m, more than the margin, so the
    test may first fire on the scan at which the body touches, never later; mostly it fires a scan before."""
    m = get_robot(name)
    tests = {"collision_range": collision_range(m), "collision_ranges": collision_ranges(m, 24)}
    touched = early = 0
    for seed, (kind, obstacle, x0, yaw, v, w) in enumerate(approaches(m)):
        if v < 0:
            continue  # the DQN drives forward only
        with Simulator(probe_world(tmp_path, name, obstacle), seed=seed) as s:
            s.set_model_state(s.robot_name, (x0, 0.0, 0.0) + quat_from_yaw(yaw))
            fired = {}
            for step in range(100):
                s.set_cmd(0.15, w)
                s.advance(6)
                scan = s.scan()
                for key, thr in tests.items():
                    if key not in fired and fires(scan, thr, m.lds):
                        fired[key] = step
                if s.clearance() <= 0.0:
                    touched += 1
                    assert set(fired) == set(tests) and max(fired.values()) <= step, (kind, yaw, w, fired)
                    early += max(fired.values()) < step
                    break
    assert touched == 44 and early >= 0.75 * touched


@pytest.mark.parametrize("yaw_deg", [0, 30])
def test_the_reference_threshold_does_not_fire_on_a_waffle_pi_pressed_against_a_wall(tmp_path, yaw_deg):
    """turtlebot3_machine_learning issue #12: the Waffle "crashed slightly into a wall without 'Collision!!'".
    Driven into a wall and held there by the contact, the Waffle Pi's LDS is never within 0.13 of the wall (head-on
    its front is 0.1495 from the LDS: only the noise, sigma 0.01, can bring a beam below 0.13; at 30 degrees the
    corner touches and no scan fires at all), while min(scan) < collision_range on every scan."""
    m = WAFFLE_PI
    with Simulator(probe_world(tmp_path, "waffle_pi", WALL), seed=1) as s:
        s.set_model_state(s.robot_name, (0.4, 0.0, 0.0) + quat_from_yaw(math.radians(yaw_deg)))
        pressed, true_min = [], []
        for _ in range(60):
            s.set_cmd(0.15, 0.0)
            s.advance(6)
            scan = s.scan()
            if s.clearance() <= 0.0:
                pressed.append(scan)
                true_min.append(float(s.true_ranges().min()))
        assert len(pressed) >= 20 and s.robot_twist() == (0.0, 0.0, 0.0)  # stopped at the wall
        assert min(true_min) > REFERENCE_COLLISION_RANGE + 0.015
        quiet = sum(not fires(sc, REFERENCE_COLLISION_RANGE, m.lds) for sc in pressed)
        assert quiet == len(pressed) if yaw_deg else quiet >= 0.8 * len(pressed)
        assert all(fires(sc, collision_range(m), m.lds) and fires(sc, collision_ranges(m, 24), m.lds)
                   for sc in pressed)


def test_the_robot_report_command():
    res = subprocess.run([sys.executable, "-m", "tb3_sim_bullet.robot"], capture_output=True, text=True, timeout=120,
                         cwd=WORKSPACE)
    assert res.returncode == 0, res.stderr
    assert "collision_range(margin=0.02) = 0.1302 m" in res.stdout and "= 0.2081 m" in res.stdout


# -- the launch argument -------------------------------------------------------------------------------------------
PROBE = r'''
import json, time, rospy
from gazebo_msgs.msg import ModelStates
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage
from geometry_msgs.msg import Twist
rospy.init_node("robot_probe", disable_signals=True)
states, scans, static = [], [], {}
rospy.Subscriber("/gazebo/model_states", ModelStates, lambda m: states.append(list(m.name)))
rospy.Subscriber("/scan", LaserScan, lambda m: scans.append((m.header.frame_id, len(m.ranges))))
def on_static(msg):
    for t in msg.transforms:
        v = t.transform.translation
        static[t.child_frame_id] = [t.header.frame_id, v.x, v.y, v.z]
rospy.Subscriber("/tf_static", TFMessage, on_static)
cmd = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
deadline = time.monotonic() + 60
while time.monotonic() < deadline and not (states and scans and "camera_rgb_optical_frame" in static):
    if cmd.get_num_connections():
        cmd.publish(Twist())
    time.sleep(0.1)
print(json.dumps({"states": states[-1:], "scans": scans[-1:], "static": static,
                  "model": rospy.get_param("/gazebo/robot_model"), "name": rospy.get_param("/gazebo/robot_name"),
                  "urdf": rospy.get_param("/robot_description")[:800]}))
'''


def test_launch_model_waffle_pi():
    """roslaunch turtlebot3_stage_1.launch model:=waffle_pi: Gazebo's model name, the Waffle Pi URDF for
    robot_state_publisher (its base_scan 0.122 above base_link, the camera frames), a 24-beam scan in base_scan."""
    master = RosMaster().start()
    sim = None
    try:
        sim = start_simulator(master, 1, launch=True, params={"model": "waffle_pi", "robot_description": True},
                              log_name="sim_waffle_pi")
        res = subprocess.run([sys.executable, "-c", PROBE], env=master.env, capture_output=True, text=True,
                             timeout=120)
        assert res.returncode == 0, res.stderr[-2000:]
        data = json.loads(res.stdout.strip().splitlines()[-1])
        assert data["states"] == [["ground_plane", "turtlebot3_square", "turtlebot3_waffle_pi"]], data
        assert data["scans"] == [["base_scan", 24]] and (data["model"], data["name"]) == ("waffle_pi",
                                                                                          "turtlebot3_waffle_pi")
        assert '<robot name="turtlebot3_waffle_pi">' in data["urdf"]
        assert data["static"]["base_scan"] == pytest.approx(["base_link", -0.064, 0.0, 0.122])
        assert data["static"]["camera_rgb_optical_frame"][0] == "camera_rgb_frame"
        assert "robot turtlebot3_waffle_pi (waffle_pi)" in node_output(sim)
    finally:
        if sim is not None:
            stop_process(sim)
        master.stop()


def test_launch_model_default_and_env(ros_master):
    """The model comes from model:=, else TURTLEBOT3_MODEL (as the reference's launch files), else the world."""
    import yaml
    env = dict(ros_master.env)
    env.pop("TURTLEBOT3_MODEL", None)
    dump = ["roslaunch", "--dump-params", "tb3_sim_bullet", "turtlebot3_stage_2.launch"]
    params = yaml.safe_load(subprocess.run(dump, env=env, capture_output=True, text=True, timeout=60).stdout)
    assert params["/gazebo/model"] in ("", None)
    env["TURTLEBOT3_MODEL"] = "waffle_pi"
    params = yaml.safe_load(subprocess.run(dump + ["robot_description:=true"], env=env, capture_output=True,
                                           text=True, timeout=60).stdout)
    assert params["/gazebo/model"] == "waffle_pi" and "turtlebot3_waffle_pi" in params["/robot_description"]
    params = yaml.safe_load(subprocess.run(dump + ["model:=burger", "robot_description:=true"], env=env,
                                           capture_output=True, text=True, timeout=60).stdout)
    assert params["/gazebo/model"] == "burger" and "turtlebot3_burger" in params["/robot_description"]


def test_an_unknown_model_stops_the_node_with_the_known_ones(ros_master):
    proc = start_node(["rosrun", "tb3_sim_bullet", "gazebo_sim", "_model:=waffle", "__name:=gazebo_bad_model"],
                      ros_master, log_name="sim_bad_model")
    try:
        assert proc.wait(60) != 0
        assert "unknown robot model 'waffle' (known: burger, waffle_pi)" in node_output(proc)
    finally:
        stop_process(proc)
        try:
            xmlrpc.client.ServerProxy(ros_master.uri).deleteParam("/pytest", "/gazebo_bad_model")
        except Exception:
            pass
