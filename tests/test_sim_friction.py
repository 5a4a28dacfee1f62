"""A set twist as Gazebo applies it (velocity at that instant, then Coulomb ground friction), stage 3's kicked group,
the hand-over of a scripted model to an external driver, and the lidar-noise seeding modes. Simulator core, no ROS."""
import math

import numpy as np
import pytest

from tb3_sim_bullet import friction
from tb3_sim_bullet.clock import TICK
from tb3_sim_bullet.simulator import Simulator, SimError
from tb3_sim_bullet.transforms import quat_from_yaw, yaw_from_quat
from tb3_sim_bullet.world import WorldError, load_world

G = 9.81


def sdf_model(shape_xml, static=False, link_z=0.0):
    return (f"<sdf version='1.6'><model name='m'><static>{int(static)}</static><link name='l'>"
            f"<pose>0 0 {link_z} 0 0 0</pose><collision name='c'><geometry>{shape_xml}</geometry></collision>"
            f"</link></model></sdf>")


CYL = "<cylinder><radius>0.1</radius><length>0.5</length></cylinder>"


def group_yaw(sim):
    return yaw_from_quat(sim.get_model_state("obstacle")[0][3:7])


def unwrap_rate(sim, seconds):
    """Mean spin rate of the stage-3 group over `seconds` of sim time, from its yaw at every tick."""
    prev, total = group_yaw(sim), 0.0
    n = round(seconds / TICK)
    for _ in range(n):
        sim.tick()
        y = group_yaw(sim)
        total += math.atan2(math.sin(y - prev), math.cos(y - prev))
        prev = y
    return total / (n * TICK)


def test_brake_is_exact_including_a_stop_inside_the_interval():
    assert friction.brake(0.5, 10.0, 0.01) == pytest.approx((0.4, 0.5 * 0.01 - 0.5 * 10 * 1e-4))
    assert friction.brake(-0.5, 10.0, 0.01) == pytest.approx((-0.4, -(0.5 * 0.01 - 0.5 * 10 * 1e-4)))
    assert friction.brake(0.5, 10.0, 1.0) == (0.0, pytest.approx(0.25 / 20))  # stops after 50 ms
    v, d = 0.5, 0.0
    for _ in range(100):  # many small steps add up to one big one
        v, dd = friction.brake(v, 10.0, 0.001)
        d += dd
    assert (v, d) == pytest.approx(friction.brake(0.5, 10.0, 0.1), abs=1e-12)
    assert friction.brake(0.3, 0.0, 2.0) == (0.3, 0.6)  # no friction: constant velocity


def test_stage3_braking_matches_the_derivation():
    """alpha = mu m g rho / Izz with ODE's 4 contacts per upright cylinder: rho 1.20 m with the cylinders on the
    diagonals (the reset pose), 0.925 m with the group turned by 45 degrees."""
    spec = load_world("stage_3").model("obstacle")
    lin, alpha = friction.braking(spec, spec.pose)
    assert lin == pytest.approx(G) and alpha == pytest.approx(G * 1.2, rel=1e-12)
    turned = (0.0, 0.0, 0.0) + quat_from_yaw(math.pi / 4)
    c = 0.6 * math.sqrt(2)  # a cylinder on the x axis touches at (c +- 0.15, 0) and (c, +-0.15)
    assert friction.braking(spec, turned)[1] == pytest.approx(G * (c + 0.075), rel=1e-9)
    assert len(friction.ground_contacts(spec, spec.pose)) == 16


def test_set_twist_on_a_dynamic_model_is_braked_by_friction_in_closed_form():
    with Simulator("stage_1") as s:
        s.spawn_sdf("cyl", sdf_model(CYL, link_z=0.25), (1.0, 1.0, 0.0))
        s.set_model_state("cyl", (1.0, 1.0, 0.0, 0, 0, 0, 1), (0.2, -0.1, 0.0, 0.0, 0.0, 3.0))
        s.tick()  # 33 ms: x still sliding (stops at 20.4 ms? no: 0.2 / 9.81 = 20.4 ms), y stopped, spin braked
        pose, twist = s.get_model_state("cyl")
        assert pose[0] == pytest.approx(1.0 + 0.2 ** 2 / (2 * G)) and pose[1] == pytest.approx(1.0 - 0.1 ** 2 / (2 * G))
        assert twist[0] == 0.0 and twist[1] == 0.0
        # one cylinder of radius 0.1 spinning about its own axis: rho = 0.1, alpha = g * 0.1 / 1
        alpha = G * 0.1
        assert twist[5] == pytest.approx(3.0 - alpha * TICK)
        assert yaw_from_quat(pose[3:7]) == pytest.approx(3.0 * TICK - 0.5 * alpha * TICK ** 2)
        s.advance(200)
        assert s.get_model_state("cyl")[1][5] == 0.0  # stopped after 3 / 0.981 = 3.06 s
        assert yaw_from_quat(s.get_model_state("cyl")[0][3:7]) == pytest.approx(
            math.atan2(math.sin(9 / (2 * alpha)), math.cos(9 / (2 * alpha))))


def test_static_models_ignore_a_twist_and_floating_ones_keep_it():
    with Simulator("stage_1") as s:
        s.spawn_sdf("post", sdf_model(CYL, static=True, link_z=0.25), (1.0, 0.0, 0.0))
        s.set_model_state("post", (1.0, 0.0, 0.0, 0, 0, 0, 1), (0.5, 0.0, 0.0, 0.0, 0.0, 1.0))
        s.advance(30)
        pose, twist = s.get_model_state("post")
        assert pose[0:2] == (1.0, 0.0) and twist == (0.0,) * 6
        s.spawn_sdf("balloon", sdf_model(CYL, link_z=1.0), (-1.0, 0.0, 0.0))  # off the ground: nothing brakes it
        s.set_model_state("balloon", (-1.0, 0.0, 0.0, 0, 0, 0, 1), (0.3, 0.0, 0.0, 0.0, 0.0, 0.0))
        s.advance(30)
        pose, twist = s.get_model_state("balloon")
        assert pose[0] == pytest.approx(-0.7) and twist[0] == 0.3


def test_stage3_kick_profile_and_mean_rate():
    with Simulator("stage_3") as s:
        alpha = G * 1.2
        assert s.get_model_state("obstacle")[1][5] == 0.5  # kicked at t = 0
        s.tick()
        assert s.get_model_state("obstacle")[1][5] == pytest.approx(0.5 - alpha * TICK)
        assert group_yaw(s) == pytest.approx(0.5 * TICK - 0.5 * alpha * TICK ** 2)
        s.advance(2)  # t = 0.1: stopped after 0.5 / alpha = 42 ms
        assert s.get_model_state("obstacle")[1][5] == 0.0
        assert group_yaw(s) == pytest.approx(0.25 / (2 * alpha))
        s.tick()  # t = 0.1333: kicked at 0.115, braked for 18.3 ms
        # (alpha is taken at the pose of the kick: the group has turned by 0.0106 rad since t = 0)
        assert s.get_model_state("obstacle")[1][5] == pytest.approx(0.5 - alpha * (4 * TICK - 0.115), rel=1e-4)
        rate = unwrap_rate(s, 120.0)
    # between the two closed-form extremes (cylinders on the diagonals / on the axes), close to Gazebo's ~0.10
    lo = friction.kick_mean_rate(0.5, G * 1.2, 0.115)
    hi = friction.kick_mean_rate(0.5, G * 0.925, 0.115)
    assert lo < rate < hi
    assert 0.095 < rate < 0.11
    with Simulator("stage_3") as a, Simulator("stage_3") as b:  # deterministic
        a.advance(1000)
        b.advance(1000)
        assert a.get_model_state("obstacle") == b.get_model_state("obstacle")


def test_an_external_driver_takes_a_scripted_model_over():
    with Simulator("stage_3") as s:
        s.advance(10)
        pose = s.get_model_state("obstacle")[0]
        note = s.set_model_state("obstacle", pose, (0, 0, 0, 0, 0, 0.5))
        assert "now driven by set_model_state" in note and "'obstacle'" in note
        assert s.set_model_state("obstacle", pose, (0, 0, 0, 0, 0, 0.5)) is None  # one note only
        s.advance(30)  # no more kicks from the script: one kick's worth of turn, then still
        turned = group_yaw(s) - yaw_from_quat(pose[3:7])
        assert turned == pytest.approx(0.25 / (2 * G * friction.braking(s.world.model("obstacle"), pose)[1] / G),
                                       rel=1e-6)
        s.reset()
        s.advance(30)
        assert group_yaw(s) == 0.0 and s.get_model_state("obstacle")[1][5] == 0.0  # stays handed over


def test_world_variants_and_errors(tmp_path):
    assert load_world("stage_3:kinematic").model("obstacle").motion.rate == 0.5
    assert load_world("stage_3:kinematic").name == "stage_3:kinematic"
    with pytest.raises(WorldError, match=r"stage_3.yaml: variants: no variant named 'nope' \(known: kinematic\)"):
        load_world("stage_3:nope")
    w = tmp_path / "w.yaml"
    w.write_text("robot: {pose: {}}\nmodels:\n  - {name: a, mass: -1}\n")
    with pytest.raises(WorldError, match=r"w.yaml: models\[0\].mass: must be a number > 0"):
        load_world(str(w))
    w.write_text("robot: {pose: {}}\nmodels:\n  - {name: a}\nvariants: {v: {b: {mass: 2}}}\n")
    with pytest.raises(WorldError, match=r"w.yaml: variants.v.b: no model of that name"):
        load_world(str(w))
    w.write_text("robot: {pose: {}}\nmodels:\n  - {name: a, motion: {type: kicks, rate: 1}}\n")
    with pytest.raises(WorldError, match=r"models\[0\].motion.period: missing"):
        load_world(str(w))


def test_noise_seeding_modes():
    def scans_after_resets(mode, n=3):
        with Simulator("stage_1", seed=4, noise_seeding=mode) as s:
            out = []
            for _ in range(n):
                s.reset()
                out.append(s.scan())
            return out
    fixed = scans_after_resets("fixed")
    assert all(np.array_equal(fixed[0], f) for f in fixed)
    varied = scans_after_resets("per_reset")
    assert not np.array_equal(varied[0], varied[1]) and not np.array_equal(varied[1], varied[2])
    again = scans_after_resets("per_reset")
    assert all(np.array_equal(a, b) for a, b in zip(varied, again))  # reproducible to the bit
    with pytest.raises(SimError, match="noise_seeding must be one of fixed, per_reset"):
        Simulator("stage_1", noise_seeding="random")
