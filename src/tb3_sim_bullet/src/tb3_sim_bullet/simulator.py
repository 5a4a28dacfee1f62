"""The simulator core: a world of kinematic PyBullet bodies, a diff-drive robot with contact, and the lidar.

No ROS here. Time advances in integer ticks of 1/30 s; the node publishes what this class computes. Physics model
(see ../../README.md): PyBullet in DIRECT mode is used only for geometry (collision queries and ray casts); every
body is kinematic. Obstacles move by their scripted motion and their set twist and never push the robot; the robot
follows the commanded (v, w) exactly unless a move would penetrate something, in which case it stops at the contact.
"""
import math
import os

import numpy as np
import pybullet as p

from .bodies import create_body
from .clock import LOCKSTEP_TICKS, SCAN_PERIOD_TICKS, TICK, TICK_RATE
from .contact import SLOP, ContactMover
from .entity import ZERO_TWIST as _ZERO_TWIST
from .entity import Entity
from .errors import RobotError, SimError
from .lidar import Lidar
from .properties import model_properties, robot_properties
from .robot import ROBOT_MODELS
from .sdf import parse_sdf
from .shapes import ModelSpec
from .transforms import (
    all_finite,
    normalize_quat,
    pose_compose,
    pose_inverse,
    quat_from_yaw,
    twist_from_frame,
    twist_to_frame,
    yaw_from_quat,
)
from .world import load_world

__all__ = ["Simulator", "SimError", "TICK", "SCAN_PERIOD_TICKS", "LOCKSTEP_TICKS", "NOISE_SEEDINGS"]

_WORLD_FRAMES = ("", "world", "map", "/map")
NOISE_SEEDINGS = ("fixed", "per_reset")
MAX_POSITION = 1e3  # m: set_model_state beyond this is refused
MAX_TWIST = 1e2     # m/s and rad/s


class Simulator:
    """See docs/design.md. Errors of requests raise SimError; a non-finite command raises ValueError."""

    def __init__(self, world, seed=0, lidar_beams=24, gui=False, scripted_motion=True, noise_seeding="fixed",
                 robot=None):
        """`robot`: a robot model name (robots/*.yaml: burger, waffle_pi) replacing the world's
        (World.with_robot_model); None keeps the world's. `lidar_beams` of the LDS's samples are cast over its
        angles."""
        self.world = load_world(world)
        if robot is not None:
            try:
                self.world = self.world.with_robot_model(robot)
            except RobotError as e:
                raise SimError(str(e)) from None
        self.seed = int(seed)
        if self.seed < 0:
            raise SimError(f"seed {self.seed} must be >= 0 (it seeds the lidar noise)")
        if noise_seeding not in NOISE_SEEDINGS:
            raise SimError(f"noise_seeding must be one of {', '.join(NOISE_SEEDINGS)}, got {noise_seeding!r}")
        self.noise_seeding = noise_seeding
        self._resets = 0
        self.scripted_motion = bool(scripted_motion)
        self.gui = bool(gui)
        if self.gui and not os.environ.get("DISPLAY"):
            raise SimError("gui=True needs a display, but DISPLAY is not set")
        self._client = p.connect(p.GUI if self.gui else p.DIRECT)  # contact world (and the viewer)
        if self._client < 0:
            raise SimError("could not start PyBullet" + (" with a GUI" if self.gui else ""))
        self._ray_client = p.connect(p.DIRECT)  # ray world: what the lidar sees (see bodies.py)
        if self.gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=self._client)
            p.resetDebugVisualizerCamera(6.0, 0.0, -89.9, [0, 0, 0], physicsClientId=self._client)
        try:
            self._build(int(lidar_beams))
            self._check_robot_free(self._x, self._y, self._yaw, "the robot's spawn pose")
        except Exception:
            self.close()
            raise

    def _build(self, beams):
        w = self.world
        self.robot_name = w.robot.name
        self._robot_model = ROBOT_MODELS[w.robot.model]
        self._robot_body, _ = create_body(self._client, self._robot_model.shapes, (0, 0, 0, 0, 0, 0, 1),
                                          visuals=self.gui)
        self._mover = ContactMover(self._client, self._robot_body, self._robot_model.reach())
        self.lidar = self._robot_model.lds.with_samples(beams)  # the LDS as cast: `lidar_beams` samples
        self._lidar = Lidar(self._ray_client, self.lidar)
        self._handed_over = set()  # models whose script was switched off by an external set_model_state
        self._models = []   # load order, then spawn order; None marks the robot's place
        self._by_name = {}
        for spec in w.models:
            self._add(spec)
        self._models.append(None)
        self._spawn = (w.robot.x, w.robot.y, w.robot.yaw)
        self.reset()

    def _add(self, spec):
        scripted = spec.motion is not None and self.scripted_motion and spec.name not in self._handed_over
        runner = spec.motion.runner() if scripted else None
        m = Entity(spec, self._client, self._ray_client, self._robot_model.scan_offset[2], runner, visuals=self.gui)
        self._models.append(m)
        self._by_name[m.name] = m
        self._refresh_lists()
        return m

    def _refresh_lists(self):
        self._colliders = [m for m in self._models if m is not None and m.collides]
        self._active = [m for m in self._models if m is not None and (m.runner is not None or m.moving_twist())]

    @property
    def robot_model(self):
        """The robot's RobotModel (robot.py: collision shapes, LDS, wheels, limits; the collision range functions
        take it)."""
        return self._robot_model

    # -- time ----------------------------------------------------------------------------------------------------
    @property
    def ticks(self):
        return self._ticks

    @property
    def time(self):
        return self._ticks / TICK_RATE

    def set_cmd(self, v, w):
        v, w = float(v), float(w)
        if not (math.isfinite(v) and math.isfinite(w)):
            raise ValueError(f"cmd_vel must be finite, got v={v}, w={w}")
        self._v, self._w = v, w

    @property
    def cmd(self):
        return self._v, self._w

    def advance(self, n_ticks):
        for _ in range(int(n_ticks)):
            self.tick()

    def tick(self):
        """One 1/30 s step: scripted motions and set twists first, then the robot (with contact)."""
        self._ticks += 1
        t = self._ticks
        for m in self._active:
            disp = 0.0
            runner = m.runner
            if runner is not None and runner.kicks:
                disp = self._integrate_kicks(m, runner, (t - 1) * TICK, t * TICK)
            else:
                if runner is not None:
                    pose, d = runner.step(t, m.pose, m.reach)
                    if pose is not None:
                        m.pose = pose
                        disp = d
                if m.moving_twist():
                    disp += m.integrate(TICK)
            if disp:
                m.clear -= disp
                m.dirty = True
        v, w = self._v, self._w
        if v != 0.0 or w != 0.0:
            x, y, yaw, outcome = self._mover.move(self._x, self._y, self._yaw, v, w, TICK, self._colliders)
            if yaw > math.pi or yaw < -math.pi:
                yaw = math.atan2(math.sin(yaw), math.cos(yaw))
            self._x, self._y, self._yaw = x, y, yaw
            self._twist = ((v, 0.0, w) if outcome == "free"
                           else (0.0, 0.0, w) if outcome == "turned" else (0.0, 0.0, 0.0))
        else:
            self._twist = (0.0, 0.0, 0.0)
        if self.gui:
            self._flush(robot=True)

    @staticmethod
    def _integrate_kicks(m, runner, t0, t1):
        """Braked motion over (t0, t1], split at the kicks that fall inside it."""
        disp, t = 0.0, t0
        for tk in runner.kick_times(t0, t1):
            if m.moving_twist():
                disp += m.integrate(tk - t)
            m.set_twist(runner.twist_at_kick)
            t = tk
        if m.moving_twist():
            disp += m.integrate(t1 - t)
        return disp

    def _flush(self, robot=False):
        for m in self._colliders:
            m.flush()
        if robot:
            h = 0.5 * self._yaw
            p.resetBasePositionAndOrientation(self._robot_body, (self._x, self._y, 0.0),
                                              (0.0, 0.0, math.sin(h), math.cos(h)), physicsClientId=self._client)
            for m in self._models:  # visual-only models too (viewer)
                if m is not None:
                    m.flush()

    # -- sensing -------------------------------------------------------------------------------------------------
    def scan(self):
        """One lidar scan at the current state (float32, `lidar.samples` values)."""
        self._flush()
        return self._lidar.scan(self._x, self._y, self._yaw, self._rng)

    def true_ranges(self, pose=None):
        """Noise-free ranges (no +-inf masking) from the current or a given (x, y, yaw) robot pose; for tests."""
        self._flush()
        x, y, yaw = self.robot_pose() if pose is None else pose
        return self._lidar.true_ranges(x, y, yaw)

    def clearance(self):
        """Smallest distance between the robot and any collision shape (negative: penetration depth), up to
        QUERY_RANGE; for tests and diagnostics."""
        self._flush()
        return self._mover.distance(self._x, self._y, self._yaw, self._colliders)

    def robot_pose(self):
        return self._x, self._y, self._yaw

    def robot_twist(self):
        """(v_body_x, v_body_y, w) actually achieved in the last tick (zero where contact stopped the motion)."""
        return self._twist

    def _robot_state(self):
        v, _, w = self._twist
        c, s = math.cos(self._yaw), math.sin(self._yaw)
        return (self._x, self._y, 0.0) + quat_from_yaw(self._yaw), (v * c, v * s, 0.0, 0.0, 0.0, w)

    def _model_state(self, m):
        twist = m.twist
        if m.runner is not None:
            twist = tuple(a + b for a, b in zip(twist, m.runner.twist(m.pose)))
        return m.pose, twist

    def model_names(self):
        return [self.robot_name if m is None else m.name for m in self._models]

    def model_states(self):
        """[(name, (x, y, z, qx, qy, qz, qw), (vx, vy, vz, wx, wy, wz))], world frame, load then spawn order."""
        out = []
        for m in self._models:
            if m is None:
                out.append((self.robot_name,) + self._robot_state())
            else:
                out.append((m.name,) + self._model_state(m))
        return out

    def model_properties(self, name):
        """A model's properties.ModelProperties (static, bodies, collisions, joints), as Gazebo's
        get_model_properties lists them."""
        if name == self.robot_name:
            return robot_properties(self._robot_model)
        m = self._by_name.get(name)
        if m is None:
            raise SimError(f"get_model_properties: no model named {name!r}")
        return model_properties(m.spec)

    def has_model(self, name):
        return name == self.robot_name or name in self._by_name

    def _state_of(self, name, what):
        if name == self.robot_name:
            return self._robot_state()
        m = self._by_name.get(name)
        if m is None:
            raise SimError(f"{what}: no model named {name!r}")
        return self._model_state(m)

    def _frame(self, frame, what):
        """World pose and twist of a reference frame ('' / 'world' / 'map', a model or 'model::link')."""
        if frame in _WORLD_FRAMES:
            return None
        return self._state_of(frame.split("::", 1)[0], f"{what}: reference frame {frame!r}")

    def get_model_state(self, name, relative_to=""):
        """(pose, twist) of a model, in the world frame or relative to another model (as Gazebo's service)."""
        pose, twist = self._state_of(name, "get_model_state")
        ref = self._frame(relative_to or "", "get_model_state")
        if ref is None:
            return pose, twist
        rpose, rtwist = ref
        return pose_compose(pose_inverse(rpose), pose), twist_to_frame(rpose, rtwist, twist)

    def _check_sane(self, name, pose, twist):
        """A pose beyond MAX_POSITION or a twist beyond MAX_TWIST is a mistake, not a request (it overflows the
        motion maths and the lidar); refused with the values."""
        if max(abs(v) for v in pose[:3]) > MAX_POSITION:
            raise SimError(f"set_model_state: position ({pose[0]:g}, {pose[1]:g}, {pose[2]:g}) of {name!r} is "
                           f"more than {MAX_POSITION:g} m from the origin")
        if max(abs(v) for v in twist) > MAX_TWIST:
            raise SimError(f"set_model_state: twist {tuple(float(f'{v:g}') for v in twist)} of {name!r} exceeds "
                           f"{MAX_TWIST:g} m/s or rad/s")

    def _check_robot_free(self, x, y, yaw, what):
        self._flush()
        d = self._mover.distance(x, y, yaw, self._colliders)
        if d < -SLOP:
            raise SimError(f"{what} ({x:.3f}, {y:.3f}) puts the robot {-d * 1000:.0f} mm inside an obstacle or wall")

    def set_model_state(self, name, pose, twist=_ZERO_TWIST, reference_frame=""):
        """Teleport a model and set its twist, as Gazebo does: on a dynamic model the twist is its velocity at that
        instant, then ground friction brakes it (friction.py; a model off the ground keeps it); a static model
        ignores it. For the robot only the planar pose is used (the diff drive owns its speed).

        The first call on a model that the world's script drives hands the model over to the caller for the rest
        of the simulator's life (a reference mover node and the script must not add up). Returns a one-line note
        when that happens, else None."""
        pose, twist = tuple(float(v) for v in pose), tuple(float(v) for v in twist)
        if len(pose) != 7 or len(twist) != 6:
            raise SimError("set_model_state: pose needs 7 numbers (x y z qx qy qz qw), twist 6")
        if not all_finite(pose + twist):
            raise SimError(f"set_model_state: non-finite pose or twist for {name!r}")
        if not self.has_model(name):
            raise SimError(f"set_model_state: no model named {name!r}")
        ref = self._frame(reference_frame or "", "set_model_state")
        pose = pose[0:3] + normalize_quat(pose[3:7])
        if ref is not None:
            pose = pose_compose(ref[0], pose)
            twist = twist_from_frame(ref[0], twist)
        self._check_sane(name, pose, twist)
        if name == self.robot_name:
            self._check_robot_free(pose[0], pose[1], yaw_from_quat(pose[3:7]), "set_model_state: pose")
            self._x, self._y, self._yaw = pose[0], pose[1], yaw_from_quat(pose[3:7])
            self._twist = (0.0, 0.0, 0.0)
            for m in self._colliders:
                m.clear = -1.0
            return
        m = self._by_name[name]
        note = None
        if m.runner is not None:
            m.runner = None
            self._handed_over.add(name)
            note = (f"model {name!r} is now driven by set_model_state; its scripted motion is off until the "
                    f"simulator restarts")
        m.pose = pose
        m.set_twist(twist)
        m.dirty = True
        m.clear = -1.0
        self._refresh_lists()
        return note

    # -- spawning ------------------------------------------------------------------------------------------------
    def spawn_sdf(self, name, xml, pose=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0), reference_frame=""):
        """Add a model from an SDF string at `pose` (x, y, z[, qx, qy, qz, qw]) composed with the SDF's own pose."""
        if not isinstance(name, str) or not name.strip():
            raise SimError("spawn: model name is empty")
        if self.has_model(name):
            raise SimError(f"spawn: a model named {name!r} already exists")
        pose = tuple(float(v) for v in pose)
        if len(pose) == 3:
            pose = pose + (0.0, 0.0, 0.0, 1.0)
        if len(pose) != 7 or not all_finite(pose):
            raise SimError(f"spawn: pose must be 3 or 7 finite numbers, got {pose}")
        pose = pose[0:3] + normalize_quat(pose[3:7])
        ref = self._frame(reference_frame or "", "spawn")
        if ref is not None:
            pose = pose_compose(ref[0], pose)
        sdf = parse_sdf(xml)
        spec = ModelSpec(name=name, pose=pose_compose(pose, sdf.pose), static=sdf.static, shapes=sdf.shapes)
        self._add(spec)

    def delete_model(self, name):
        if name == self.robot_name:
            raise SimError(f"delete_model: {name!r} is the robot; it cannot be deleted")
        m = self._by_name.pop(name, None)
        if m is None:
            raise SimError(f"delete_model: no model named {name!r}")
        self._models.remove(m)
        m.remove()
        self._refresh_lists()

    # -- reset ---------------------------------------------------------------------------------------------------
    def reset(self, reset_time=True):
        """Every model to its initial (load or spawn) pose with zero twist, command zeroed, noise reseeded; time to
        0 unless reset_time is False (reset_world). Spawned models stay."""
        if reset_time or not hasattr(self, "_ticks"):
            self._ticks = 0
        for m in self._models:
            if m is None:
                continue
            m.pose = m.init_pose
            m.twist = _ZERO_TWIST
            if m.runner is not None:
                m.runner.reset()
                if m.runner.kicks:
                    m.set_twist(m.runner.twist_at_kick)  # the kick at t = 0
            m.dirty = True
            m.clear = -1.0
        self._x, self._y, self._yaw = self._spawn
        self._v = self._w = 0.0
        self._twist = (0.0, 0.0, 0.0)
        self._rng = np.random.default_rng(self._noise_seed())
        self._resets += 1
        self._refresh_lists()
        self._flush(robot=True)

    def _noise_seed(self):
        """`fixed`: every reset reseeds the lidar noise from `seed` (a run is a function of world, seed and what it
        spawned, whatever ran before). `per_reset`: reset number k (0 = the constructor's) reseeds from (seed, k),
        so that successive training episodes see different noise, still reproducible to the bit."""
        if self.noise_seeding == "fixed" or self._resets == 0:
            return self.seed
        return [self.seed, self._resets]

    @property
    def resets(self):
        """Resets so far, the constructor's included."""
        return self._resets

    @resets.setter
    def resets(self, count):
        """Continue the reset count of another simulator of this world and seed (a resumed training's): the next
        reset reseeds the noise as reset number `count` of that one would (noise_seeding per_reset)."""
        count = int(count)
        if count < 1:
            raise SimError(f"resets must be >= 1 (the constructor's reset counts), got {count}")
        self._resets = count

    def close(self):
        for attr in ("_client", "_ray_client"):
            cid = getattr(self, attr, None)
            if cid is not None and cid >= 0:
                try:
                    p.disconnect(cid)
                except Exception:
                    pass
            setattr(self, attr, None)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
