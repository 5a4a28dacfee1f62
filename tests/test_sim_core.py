"""Simulator core without ROS: lidar against hand-computed ranges, contact, scripted motions, determinism, reset,
spawn / delete / set / get. Geometry below is typed in from the reference tables (not read from the world files)."""
import math

import numpy as np
import pytest

from tb3_sim_bullet import paths
from tb3_sim_bullet.clock import LOCKSTEP_TICKS, TICK, SCAN_PERIOD_TICKS, ticks_to_stamp
from tb3_sim_bullet.motions import WaypointRunner
from tb3_sim_bullet.simulator import Simulator, SimError
from tb3_sim_bullet.transforms import quat_from_yaw, yaw_from_quat
from tb3_sim_bullet.world import load_world

SCAN_Z_OFFSET = -0.032  # base_scan is 3.2 cm behind base_footprint
BEAM_ANGLES = np.arange(24) * (6.28319 / 23)

# reference 1.1: inner faces at +-1.85, walls 0.15 thick
STAGE1_BOXES = [((-2.0, 2.0), (1.85, 2.0)), ((-2.0, 2.0), (-2.0, -1.85)),
                ((-2.0, -1.85), (-2.0, 2.0)), ((1.85, 2.0), (-2.0, 2.0))]
STAGE2_CYLINDERS = [((-0.6, -0.6), 0.15), ((-0.6, 0.6), 0.15), ((0.6, -0.6), 0.15), ((0.6, 0.6), 0.15)]
# reference 1.4, x- and y-extents of every plaza wall
STAGE4_BOXES = [((-2.5, -2.35), (-2.5, 2.5)), ((2.35, 2.5), (-2.5, 2.5)), ((-2.5, 2.5), (2.35, 2.5)),
                ((-2.5, 2.5), (-2.5, -2.35)), ((-1.564, -0.564), (1.473, 1.623)), ((-1.577, -1.427), (-0.408, 0.592)),
                ((-2.437, -1.437), (-1.542, -1.392)), ((-0.295, -0.145), (-2.366, -1.366)),
                ((1.120, 1.270), (-1.502, -0.502)), ((1.213, 1.363), (1.430, 2.430)),
                ((1.41128, 2.41128), (0.3882, 0.5382)), ((0.129, 0.279), (-0.285, 0.715))]
STAGE4_CYLINDERS = [((2.0, 2.0), 0.12), ((-2.0, -2.0), 0.12)]


def ray_aabb(o, d, xs, ys):
    tmin, tmax = -math.inf, math.inf
    for p, dd, (lo, hi) in ((o[0], d[0], xs), (o[1], d[1], ys)):
        if abs(dd) < 1e-12:
            if not lo <= p <= hi:
                return math.inf
            continue
        t1, t2 = (lo - p) / dd, (hi - p) / dd
        tmin, tmax = max(tmin, min(t1, t2)), min(tmax, max(t1, t2))
    return tmin if tmax >= tmin and tmin >= 0 else math.inf


def ray_circle(o, d, c, r):
    fx, fy = o[0] - c[0], o[1] - c[1]
    b = fx * d[0] + fy * d[1]
    disc = b * b - (fx * fx + fy * fy - r * r)
    if disc < 0:
        return math.inf
    t = -b - math.sqrt(disc)
    return t if t >= 0 else math.inf


def expected_ranges(pose, boxes, cylinders, rmax=3.5, with_tolerance=False):
    """Analytic ranges from base_scan; the tolerance is 0.1 mm on flat faces and 3 mm on round ones, where Bullet's
    GJK ray cast is up to ~2.3 mm short at grazing incidence (far below the 1 cm noise)."""
    x, y, yaw = pose
    o = (x + SCAN_Z_OFFSET * math.cos(yaw), y + SCAN_Z_OFFSET * math.sin(yaw))
    out, tol = [], []
    for a in BEAM_ANGLES:
        d = (math.cos(yaw + a), math.sin(yaw + a))
        flat = min([ray_aabb(o, d, *b) for b in boxes] + [rmax])
        round_ = min([ray_circle(o, d, *c) for c in cylinders] + [math.inf])
        out.append(min(flat, round_))
        tol.append(1e-4 if flat <= round_ else 3e-3)
    return (np.array(out), np.array(tol)) if with_tolerance else np.array(out)


def assert_ranges(actual, pose, boxes, cylinders):
    expected, tol = expected_ranges(pose, boxes, cylinders, with_tolerance=True)
    bad = np.abs(actual - expected) > tol
    assert not bad.any(), f"beams {np.flatnonzero(bad)}: {actual[bad]} != {expected[bad]}"


@pytest.fixture
def sim1():
    with Simulator("stage_1", seed=3) as s:
        yield s


def test_lockstep_step_is_one_scan_period():
    """The one lockstep rule (the node and turtlebot3_dqn.envs.inprocess): a command advances 0.2 s and ends on a scan."""
    from tb3_sim_bullet import simulator
    assert simulator.LOCKSTEP_TICKS == LOCKSTEP_TICKS == SCAN_PERIOD_TICKS and LOCKSTEP_TICKS * TICK == pytest.approx(0.2)


def test_lidar_config_matches_gazebo():
    with Simulator("stage_1", lidar_beams=360) as s:
        assert s.lidar.samples == 360 and s.lidar.angle_increment == pytest.approx(6.28319 / 359)
        assert s.scan().shape == (360,) and s.scan().dtype == np.float32
    with Simulator("stage_1") as s:
        assert (s.lidar.angle_min, s.lidar.angle_max, s.lidar.range_min, s.lidar.range_max) == (0.0, 6.28319, 0.12, 3.5)
        assert s.lidar.angle_increment == pytest.approx(0.273182, abs=1e-6)


def test_stage1_origin_ranges_hand_computed(sim1):
    r = sim1.true_ranges()
    # straight ahead from base_scan at x = -0.032 to the wall face at 1.85; beam 23 points the same way
    assert r[0] == pytest.approx(1.882, abs=1e-4) and r[23] == pytest.approx(1.882, abs=1e-4)
    # beam 12 is 188 deg: 1.85 - 0.032 = 1.818 back, over cos(8 deg)
    assert r[12] == pytest.approx(1.818 / abs(math.cos(BEAM_ANGLES[12])), abs=1e-4)
    assert_ranges(r, (0, 0, 0), STAGE1_BOXES, [])


@pytest.mark.parametrize("pose", [(0.0, 0.0, math.pi / 4), (0.3, -0.2, 1.0), (-1.0, 0.9, -2.5), (0.0, 0.6, 0.0)])
def test_stage2_ranges_hand_computed(pose):
    with Simulator("stage_2") as s:
        s.set_model_state("turtlebot3_burger", (pose[0], pose[1], 0.0) + quat_from_yaw(pose[2]))
        r = s.true_ranges()
    assert_ranges(r, pose, STAGE1_BOXES, STAGE2_CYLINDERS)
    if pose == (0.0, 0.0, math.pi / 4):
        # diagonal beam through the centre of the cylinder at (0.6, 0.6): 0.6 * sqrt 2 + 0.032 - 0.15
        assert r[0] == pytest.approx(0.6 * math.sqrt(2) + 0.032 - 0.15, abs=1e-4)


@pytest.mark.parametrize("pose", [(-0.7, 0.0, 0.0), (0.9, -0.3, 2.0), (-1.9, 1.9, -0.7)])
def test_stage4_ranges_hand_computed(pose):
    with Simulator("stage_4") as s:
        s.set_model_state("turtlebot3_burger", (pose[0], pose[1], 0.0) + quat_from_yaw(pose[2]))
        r = s.true_ranges()
    assert_ranges(r, pose, STAGE4_BOXES, STAGE4_CYLINDERS)
    if pose == (-0.7, 0.0, 0.0):
        assert r[0] == pytest.approx(0.129 - (-0.732), abs=1e-4)  # Wall_21 seen from the spawn point


def test_scan_noise_and_rep117(sim1):
    # from a corner the diagonal beams see nothing within 3.5 m -> +inf
    sim1.set_model_state("turtlebot3_burger", (-1.5, -1.5, 0.0) + quat_from_yaw(math.pi / 4))
    scan = sim1.scan()
    assert np.isposinf(scan[0]) and np.isposinf(scan[23])
    # pressed close to a wall: base_scan 0.10 m from the face -> true range <= 0.12 -> -inf
    sim1.set_model_state("turtlebot3_burger", (1.85 - 0.10 + 0.032, 0.0, 0.0, 0, 0, 0, 1))
    scan = sim1.scan()
    assert np.isneginf(scan[0]) and np.isneginf(scan[23]) and np.isfinite(scan[6])
    # noise: sigma 0.01 on in-range returns, clamped to [0.12, 3.5]
    sim1.set_model_state("turtlebot3_burger", (0.0, 0.0, 0.0, 0, 0, 0, 1))
    true = sim1.true_ranges()
    err = np.array([sim1.scan() for _ in range(400)]) - true
    assert abs(err.mean()) < 0.002 and 0.009 < err.std() < 0.011
    assert not np.any(np.isnan(err))


def test_robot_stops_at_wall_without_penetrating(sim1):
    sim1.set_cmd(0.26, 0.0)
    sim1.advance(30 * 10)
    x, y, yaw = sim1.robot_pose()
    front = x + 0.038  # the body box's front face
    assert 1.84 < front < 1.85 + 0.01 and y == pytest.approx(0.0) and yaw == pytest.approx(0.0)
    assert sim1.clearance() > -0.01
    assert sim1.robot_twist() == (0.0, 0.0, 0.0)
    sim1.set_cmd(-0.2, 0.0)  # backing away is free
    sim1.advance(30)
    assert sim1.robot_pose()[0] == pytest.approx(x - 0.2, abs=1e-6)


def test_random_driving_never_penetrates_1cm():
    rng = np.random.default_rng(7)
    with Simulator("stage_4") as s:
        worst = 1.0
        for _ in range(400):
            s.set_cmd(rng.uniform(-0.1, 0.26), rng.uniform(-2.0, 2.0))
            s.advance(SCAN_PERIOD_TICKS)
            worst = min(worst, s.clearance())
        assert worst > -0.01


def test_robot_at_a_wall_can_turn_away(sim1):
    sim1.set_cmd(0.26, 0.0)
    sim1.advance(300)
    sim1.set_cmd(0.0, 1.0)
    sim1.advance(int(math.pi / TICK) + 1)  # half a turn
    assert abs(abs(sim1.robot_pose()[2]) - math.pi) < 0.05 and sim1.clearance() > -0.01


def thin_wall_sdf(thickness):
    return (f"<sdf version='1.6'><model name='w'><static>1</static><link name='l'><collision name='c'><geometry>"
            f"<box><size>{thickness} 2 0.5</size></box></geometry></collision></link></model></sdf>")


@pytest.mark.parametrize("speed,thickness", [(0.26, 0.012), (10.0, 0.01)])
def test_no_tunnelling(sim1, speed, thickness):
    sim1.spawn_sdf("thin", thin_wall_sdf(thickness), (1.0, 0.0, 0.25))
    sim1.set_cmd(speed, 0.0)
    sim1.advance(300)
    assert sim1.robot_pose()[0] + 0.038 < 1.0 - thickness / 2 + 0.01


def test_stage3_kinematic_variant_group_angle_is_half_t():
    with Simulator("stage_3:kinematic") as s:
        for n in (1, 90, 377):
            s.advance(n - s.ticks)
            pose, twist = s.get_model_state("obstacle")
            t = n * TICK
            assert math.atan2(math.sin(yaw_from_quat(pose[3:7])), math.cos(yaw_from_quat(pose[3:7]))) == \
                pytest.approx(math.atan2(math.sin(0.5 * t), math.cos(0.5 * t)), abs=1e-9)
            assert pose[0:2] == pytest.approx((0.0, 0.0), abs=1e-12) and twist[5] == 0.5
        # the lidar sees the cylinder at (0.6, 0.6) rotated by 0.5 t
        cyl = [((0.6 * math.sqrt(2) * math.cos(0.5 * s.time + k * math.pi / 2 + math.pi / 4),
                 0.6 * math.sqrt(2) * math.sin(0.5 * s.time + k * math.pi / 2 + math.pi / 4)), 0.15) for k in range(4)]
        assert_ranges(s.true_ranges(), (0, 0, 0), STAGE1_BOXES, cyl)
    with Simulator("stage_3", scripted_motion=False) as s:
        s.advance(90)
        assert yaw_from_quat(s.get_model_state("obstacle")[0][3:7]) == 0.0


def test_stage4_obstacles_follow_their_loops():
    with Simulator("stage_4") as s:
        s.advance(2)
        assert s.get_model_state("obstacle_1")[0][0:2] == (2.0, 2.0)  # one step per 0.1 s = 3 ticks
        s.advance(1)
        assert s.get_model_state("obstacle_1")[0][0:2] == pytest.approx((1.995, 1.988))
        assert s.get_model_state("obstacle_2")[0][0:2] == pytest.approx((-1.993, -2.001))
        s.advance(3 * 96 - 3)  # state 0 ends after step 96, at (1.52, 0.848), within 0.05 of (1.5, 0.8)
        assert s.get_model_state("obstacle_1")[0][0:2] == pytest.approx((1.52, 0.848))
        s.advance(3)  # state 1: (-0.010, +0.007)
        assert s.get_model_state("obstacle_1")[0][0:2] == pytest.approx((1.51, 0.855))
        assert s.get_model_state("obstacle_1")[1] == (0.0,) * 6


@pytest.mark.parametrize("name,lap", [("obstacle_1", 1579), ("obstacle_2", 1454)])
def test_stage4_laps_match_reference(name, lap):
    spec = load_world("stage_4").model(name)
    runner = WaypointRunner(spec.motion)
    pose = spec.pose
    laps, last, far = [], 0, 0.0
    for k in range(1, 50_001):
        before = runner.state
        pose, _ = runner.step(k * runner.period_ticks, pose, 0.12)
        far = max(far, abs(pose[0]), abs(pose[1]))
        if before != 0 and runner.state == 0:
            laps.append(k - last)
            last = k
    assert laps[0] == lap and max(laps) - min(laps) < 60 and far < 2.35


def drive(sim, n, seed):
    rng = np.random.default_rng(seed)
    scans, poses = [], []
    for _ in range(n):
        sim.set_cmd(0.15, float(rng.choice([-1.5, -0.75, 0.0, 0.75, 1.5])))
        sim.advance(SCAN_PERIOD_TICKS)
        scans.append(sim.scan())
        poses.append(sim.robot_pose())
    return np.array(scans), poses


def test_same_seed_same_commands_identical_runs():
    with Simulator("stage_4", seed=11) as a, Simulator("stage_4", seed=11) as b, Simulator("stage_4", seed=12) as c:
        sa, pa = drive(a, 150, 1)
        sb, pb = drive(b, 150, 1)
        sc, _ = drive(c, 150, 1)
        assert np.array_equal(sa, sb) and pa == pb
        assert not np.array_equal(sa, sc)
        a.reset()  # the state after a reset depends on world, seed and spawned models only
        sr, pr = drive(a, 150, 1)
        assert np.array_equal(sa, sr) and pa == pr


def test_reset_semantics():
    with Simulator("stage_4", seed=5) as s:
        first = s.scan()
        s.spawn_sdf("goal", open(paths.goal_box_sdf()).read(), (0.5, -1.2, 0.0))
        s.set_cmd(0.2, 0.5)
        s.set_model_state("obstacle_2", (0.0, 0.0, 0.0, 0, 0, 0, 1), (0.1, 0.0, 0.0, 0.0, 0.0, 0.0))
        s.advance(100)
        s.reset(reset_time=False)  # reset_world: time keeps running
        assert s.ticks == 100
        s.reset()
        assert s.ticks == 0 and s.time == 0.0 and s.cmd == (0.0, 0.0)
        assert s.robot_pose() == (-0.7, 0.0, 0.0) and s.robot_twist() == (0.0, 0.0, 0.0)
        states = {n: (p, t) for n, p, t in s.model_states()}
        assert states["obstacle_1"][0][0:2] == (2.0, 2.0) and states["obstacle_2"] == ((-2.0, -2.0, 0.0, 0, 0, 0, 1),
                                                                                       (0.0,) * 6)
        assert states["goal"][0][0:2] == pytest.approx((0.5, -1.2))  # spawned models stay
        assert np.array_equal(s.scan(), first)  # noise generator reseeded
        s.tick()
        assert s.robot_pose() == (-0.7, 0.0, 0.0)  # command zeroed


def test_model_states_order_and_names():
    with Simulator("stage_2") as s:
        s.spawn_sdf("goal", paths.read_goal_box_sdf(), (0.1, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0))  # all-zero quaternion
        names = [n for n, _, _ in s.model_states()]
        assert names == ["ground_plane", "turtlebot3_square", "obstacle", "turtlebot3_burger", "goal"]
        pose, twist = s.get_model_state("goal")
        assert pose[0:3] == pytest.approx((0.1, 0.2, 0.0)) and yaw_from_quat(pose[3:7]) == pytest.approx(-1.5708)


def test_goal_marker_is_invisible_and_passable(sim1):
    before = sim1.true_ranges()
    sim1.spawn_sdf("goal", paths.read_goal_box_sdf(), (0.6, 0.0, 0.0))
    assert np.array_equal(sim1.true_ranges(), before)
    sim1.set_cmd(0.2, 0.0)
    sim1.advance(30 * 5)
    assert sim1.robot_pose()[0] == pytest.approx(1.0)  # drove over it


def test_spawn_delete_set_get_and_errors(sim1):
    box = ("<sdf version='1.6'><model name='b'><link name='l'><collision name='c'><geometry><box><size>0.2 0.2 0.5"
           "</size></box></geometry></collision><visual name='v'><geometry><box><size>0.2 0.2 0.5</size></box>"
           "</geometry></visual></link></model></sdf>")
    sim1.spawn_sdf("box", box, (1.0, 0.0, 0.25))
    assert sim1.true_ranges()[0] == pytest.approx(1.0 - 0.1 + 0.032, abs=1e-4)
    cyl = ("<sdf version='1.6'><model name='c'><link name='l'><pose>0 0 0.25 0 0 0</pose><collision name='c'>"
           "<geometry><cylinder><radius>0.1</radius><length>0.5</length></cylinder></geometry></collision></link>"
           "</model></sdf>")
    sim1.spawn_sdf("cyl", cyl, (-0.1, 1.0, 0.0))
    assert_ranges(sim1.true_ranges(), (0, 0, 0), STAGE1_BOXES + [((0.9, 1.1), (-0.1, 0.1))], [((-0.1, 1.0), 0.1)])
    with pytest.raises(SimError, match="already exists"):
        sim1.spawn_sdf("box", box, (0, 0, 0))
    with pytest.raises(SimError, match="malformed"):
        sim1.spawn_sdf("x", "<sdf><model", (0, 0, 0))
    with pytest.raises(SimError, match="unknown geometry <mesh>"):
        sim1.spawn_sdf("x", "<sdf><model name='m'><link name='l'><collision name='c'><geometry><mesh><uri>a.dae</uri>"
                            "</mesh></geometry></collision></link></model></sdf>", (0, 0, 0))
    with pytest.raises(SimError, match="empty"):
        sim1.spawn_sdf("", box, (0, 0, 0))
    # a twist is the model's velocity at that instant; ground friction (mu 1) stops it after v^2 / (2 mu g)
    sim1.set_model_state("cyl", (0.0, 1.0, 0.0, 0, 0, 0, 1), (0.3, 0.0, 0.0, 0.0, 0.0, 0.0))
    sim1.advance(30)
    pose, twist = sim1.get_model_state("cyl")
    assert pose[0] == pytest.approx(0.3 ** 2 / (2 * 9.81), rel=1e-12) and twist[0] == 0.0
    rel, _ = sim1.get_model_state("cyl", relative_to="box")
    assert rel[0:2] == pytest.approx((pose[0] - 1.0, 1.0))
    sim1.delete_model("box")
    assert sim1.true_ranges()[0] == pytest.approx(1.882, abs=1e-4) and not sim1.has_model("box")
    for call, match in ((lambda: sim1.delete_model("box"), "no model named 'box'"),
                        (lambda: sim1.get_model_state("nope"), "no model named 'nope'"),
                        (lambda: sim1.set_model_state("nope", (0, 0, 0, 0, 0, 0, 1)), "no model named 'nope'"),
                        (lambda: sim1.set_model_state("cyl", (math.nan, 0, 0, 0, 0, 0, 1)), "non-finite"),
                        (lambda: sim1.get_model_state("cyl", relative_to="nope"), "reference frame 'nope'"),
                        (lambda: sim1.delete_model("turtlebot3_burger"), "robot")):
        with pytest.raises(SimError, match=match):
            call()
    with pytest.raises(ValueError):
        sim1.set_cmd(math.inf, 0.0)
    sim1.tick()  # still running


def test_clock_stamps_are_exact():
    assert ticks_to_stamp(0) == (0, 0) and ticks_to_stamp(6) == (0, 200_000_000)
    assert ticks_to_stamp(31) == (1, 33_333_333) and ticks_to_stamp(30 * 7) == (7, 0)


def test_world_geometry_and_tracked():
    w2, w4 = load_world("stage_2"), load_world("stage_4")
    assert w2.tracked_obstacles() == [("obstacle_1", "obstacle", (-0.6, -0.6)), ("obstacle_2", "obstacle", (-0.6, 0.6)),
                                      ("obstacle_3", "obstacle", (0.6, -0.6)), ("obstacle_4", "obstacle", (0.6, 0.6))]
    assert w4.tracked_obstacles() == [("obstacle_1", "obstacle_1", (0.0, 0.0)), ("obstacle_2", "obstacle_2", (0.0, 0.0))]
    assert load_world("stage_1").tracked_obstacles() == []
    g = w4.geometry()
    assert len(g["boxes"]) == 12 and g["tracked"] == [
        {"label": "obstacle_1", "radius": 0.12, "model": "obstacle_1", "offset": [0.0, 0.0]},
        {"label": "obstacle_2", "radius": 0.12, "model": "obstacle_2", "offset": [0.0, 0.0]}]
    assert {"label": "obstacle_3", "radius": 0.15, "model": "obstacle", "offset": [0.6, -0.6]} in \
        w2.geometry()["tracked"]  # run.json says where each tracked point sits on its body
    for box, (xs, ys) in zip(g["boxes"], STAGE4_BOXES):  # the world file reproduces the reference extents
        c, s = abs(math.cos(box["yaw"])), abs(math.sin(box["yaw"]))
        hx = 0.5 * (box["size"][0] * c + box["size"][1] * s)
        hy = 0.5 * (box["size"][0] * s + box["size"][1] * c)
        assert (box["center"][0] - hx, box["center"][0] + hx) == pytest.approx(xs, abs=2e-3)
        assert (box["center"][1] - hy, box["center"][1] + hy) == pytest.approx(ys, abs=2e-3)
    assert {"center": [0.6, 0.6], "radius": 0.15, "model": "obstacle"} in w2.geometry()["cylinders"]
    assert w4.robot.x == -0.7 and w4.with_robot_pose(x=1.0).robot.x == 1.0


def test_an_obstacle_that_runs_into_the_robot_does_not_trap_it():
    with Simulator("stage_4", scripted_motion=False) as s:
        s.set_model_state("obstacle_1", (-0.7 + 0.1, 0.0, 0.0, 0, 0, 0, 1))  # 4 cm deep into the robot's front
        assert s.clearance() < -0.02
        s.set_cmd(0.1, 0.0)  # further in: blocked
        s.advance(6)
        assert s.robot_pose()[0] == -0.7
        s.set_cmd(-0.1, 0.0)  # away: free
        s.advance(30)
        assert s.robot_pose()[0] == pytest.approx(-0.8) and s.clearance() > 0.0


def test_world_readme_example_loads(tmp_path):
    readme = open(paths.worlds_dir() + "/README.md").read()
    (tmp_path / "example.yaml").write_text(readme.split("```yaml\n", 1)[1].split("```", 1)[0])
    w = load_world(str(tmp_path / "example.yaml"))
    assert [m.name for m in w.models] == ["walls", "spinner", "walker"] and w.tracked_obstacles()[0][0] == "post"
    with Simulator(w) as s:
        s.advance(30)
        assert s.get_model_state("walker")[0][0:2] == pytest.approx((2.0 - 10 * 0.005, 2.0 - 10 * 0.012))
