"""Run-time state of one non-robot model: pose, twist, motion runner, its PyBullet bodies and its clearance bound."""
import pybullet as p

from .bodies import create_body, is_upright, ray_shapes, remove_body
from .friction import brake, braking
from .transforms import normalize_quat, quat_from_yaw, quat_mul

ZERO_TWIST = (0.0,) * 6


class Entity:
    __slots__ = ("name", "spec", "contact_client", "ray_client", "scan_z", "body", "handles", "ray_body",
                 "ray_handles", "ray_key", "pose", "init_pose", "twist", "runner", "reach", "clear", "dirty",
                 "decel", "spin_decel")

    def __init__(self, spec, contact_client, ray_client, scan_z, runner, visuals=False):
        self.name = spec.name
        self.spec = spec
        self.contact_client = contact_client
        self.ray_client = ray_client
        self.scan_z = scan_z
        self.pose = spec.pose
        self.init_pose = spec.pose
        self.twist = ZERO_TWIST
        self.decel = self.spin_decel = 0.0
        self.runner = runner
        self.reach = spec.reach()
        self.clear = -1.0  # unknown: measure before the robot moves near it
        self.dirty = False
        self.body, self.handles = create_body(contact_client, spec.shapes, spec.pose, visuals=visuals)
        self.ray_body, self.ray_handles, self.ray_key = None, [], None
        self._build_ray_body()

    @property
    def collides(self):
        return self.body is not None and bool(self.spec.collision_shapes())

    def moving_twist(self):
        t = self.twist
        return t[0] != 0.0 or t[1] != 0.0 or t[2] != 0.0 or t[5] != 0.0

    def set_twist(self, twist):
        """The model's velocity from now on (world frame; spin about the centre of mass = model origin). On a model
        resting on the ground, friction will brake it (friction.py): the decelerations are fixed here, at the pose of
        the set (the body turns by ~0.01 rad before it stops, so alpha's change with orientation is negligible)."""
        if self.spec.static:
            self.twist = ZERO_TWIST
            return
        lin, spin = braking(self.spec, self.pose)
        if lin > 0.0:
            twist = (twist[0], twist[1], 0.0, 0.0, 0.0, twist[5])  # on the ground: no lift, no tilt
        self.twist, self.decel, self.spin_decel = tuple(twist), lin, spin

    def integrate(self, dt):
        """Move by the twist for `dt` s, braked by friction (closed form); returns a bound on how far any point of
        the model moved."""
        vx, vy, vz, wx, wy, wz = self.twist
        vx, dx = brake(vx, self.decel, dt)
        vy, dy = brake(vy, self.decel, dt)
        wz, dth = brake(wz, self.spin_decel, dt)
        dz = vz * dt
        pose = self.pose
        q = pose[3:7]
        if dth != 0.0:
            q = normalize_quat(quat_mul(quat_from_yaw(dth), q))
        self.pose = (pose[0] + dx, pose[1] + dy, pose[2] + dz) + q
        self.twist = (vx, vy, vz, wx, wy, wz)
        return abs(dx) + abs(dy) + abs(dz) + self.reach * abs(dth)

    def _build_ray_body(self):
        remove_body(self.ray_client, self.ray_body, self.ray_handles)
        self.ray_key = (self.pose[2], is_upright(self.pose[3:7]))
        self.ray_body, self.ray_handles = create_body(self.ray_client, ray_shapes(self.spec.shapes, self.pose,
                                                                                  self.scan_z), self.pose)

    def flush(self):
        """Push the pose to PyBullet (lazily: only contact queries and ray casts need it)."""
        if not self.dirty:
            return
        self.dirty = False
        pos, q = self.pose[0:3], self.pose[3:7]
        if self.body is not None:
            p.resetBasePositionAndOrientation(self.body, pos, q, physicsClientId=self.contact_client)
        if self.ray_key != (pos[2], is_upright(q)):
            self._build_ray_body()  # proxies depend on height and tilt
        elif self.ray_body is not None:
            p.resetBasePositionAndOrientation(self.ray_body, pos, q, physicsClientId=self.ray_client)

    def remove(self):
        remove_body(self.ray_client, self.ray_body, self.ray_handles)
        remove_body(self.contact_client, self.body, self.handles)
        self.body = self.ray_body = None
