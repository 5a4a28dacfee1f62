"""Run-time state of one non-robot model: pose, twist, motion runner, its PyBullet bodies and its clearance bound."""
import pybullet as p

from .bodies import create_body, remove_body, ray_shapes, is_upright

ZERO_TWIST = (0.0,) * 6


class Entity:
    __slots__ = ("name", "spec", "contact_client", "ray_client", "scan_z", "body", "handles", "ray_body",
                 "ray_handles", "ray_key", "pose", "init_pose", "twist", "runner", "reach", "clear", "dirty")

    def __init__(self, spec, contact_client, ray_client, scan_z, runner, visuals=False):
        self.name = spec.name
        self.spec = spec
        self.contact_client = contact_client
        self.ray_client = ray_client
        self.scan_z = scan_z
        self.pose = spec.pose
        self.init_pose = spec.pose
        self.twist = ZERO_TWIST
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
