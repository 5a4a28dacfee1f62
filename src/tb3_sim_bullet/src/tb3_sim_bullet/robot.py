"""Robot models as data (robots/*.yaml), their footprint as the LDS sees it, and the diff-drive kinematics.

A robot file gives the collision shapes in base_footprint, the LDS (pose, native samples, range, noise), the wheels
and the speed limits (format: ../../robots/README.md); `ROBOT_MODELS` holds every file of robots/ by name
(`burger`, `waffle_pi`), `get_robot(name)` one of them, `load_robot(path)` any file. No ROS and no PyBullet here.

The collision range (the LDS reading below which a collision is declared) follows from the footprint and the LDS
pose: `collision_range(model)` is one number, safe in every direction; `collision_ranges(model, beams)` one per beam.
`python -m tb3_sim_bullet.robot` prints both for every robot.
"""
import argparse
import math
import os
from dataclasses import dataclass, field, replace

import numpy as np

from . import paths
from .datafile import Reader, read_yaml
from .errors import RobotError
from .shapes import Shape
from .transforms import IDENTITY_QUAT, quat_from_rpy, quat_rotate

__all__ = ["Lds", "RobotModel", "RobotError", "ROBOT_MODELS", "BURGER", "WAFFLE_PI", "get_robot", "load_robot",
           "beam_angles", "outline_distances", "support_distances", "lds_reach", "collision_range",
           "collision_ranges", "COLLISION_MARGIN", "REFERENCE_COLLISION_RANGE", "integrate", "wrap_angle"]

COLLISION_MARGIN = 0.02            # m: the reference Burger's 0.13 is its LDS reach (0.110) + 0.020
REFERENCE_COLLISION_RANGE = 0.13   # m: the reference DQN's min_range, the same for every robot (its issue #12)
ABOVE_RANGE_MIN = 0.001            # m: a collision range is at least range_min + this (see collision_range)

# a cylinder's axis (the shape's z) turned onto base_footprint's x, y or z
_AXIS_QUAT = {"z": IDENTITY_QUAT, "y": quat_from_rpy(-math.pi / 2, 0.0, 0.0), "x": quat_from_rpy(0.0, math.pi / 2, 0.0)}


@dataclass(frozen=True)
class Lds:
    """The laser distance sensor: frame, origin in base_footprint (its orientation is base_footprint's), sample
    count and the Gazebo ray sensor's angles, range and noise. A robot file gives the native sample count (360);
    the simulator casts `with_samples(lidar_beams)` of it (lidar.py)."""
    frame: str = "base_scan"
    pos: tuple = (0.0, 0.0, 0.0)
    samples: int = 360
    angle_min: float = 0.0
    angle_max: float = 6.28319
    range_min: float = 0.12
    range_max: float = 3.5
    noise_stddev: float = 0.01
    update_rate: float = 5.0

    @property
    def angle_increment(self):
        """Gazebo's rule: (max - min) / (samples - 1), so both ends are sampled."""
        return (self.angle_max - self.angle_min) / (self.samples - 1) if self.samples > 1 else 0.0

    def angles(self):
        """The sample angles in base_scan (rad): angle_min + k * angle_increment."""
        return self.angle_min + self.angle_increment * np.arange(self.samples, dtype=np.float64)

    def with_samples(self, samples):
        """This LDS with `samples` rays over the same angles."""
        return replace(self, samples=samples)


@dataclass(frozen=True)
class RobotModel:
    name: str
    shapes: tuple       # collision shapes in base_footprint
    scan_offset: tuple  # base_scan origin in base_footprint (x, y, z), = lds.pos
    wheel_separation: float
    wheel_radius: float
    gazebo_name: str = ""        # name in /gazebo/model_states
    urdf: str = ""               # file in urdf/
    lds: Lds = field(default_factory=Lds)
    max_linear_speed: float = 0.0
    max_angular_speed: float = 0.0
    path: str = ""               # the robot file

    def reach(self):
        """Largest horizontal distance of any collision point from the base_footprint origin (planar motion bound)."""
        r = 0.0
        for s in self.shapes:
            if s.kind == "box":
                # an upright box: its horizontal corners
                hx, hy = 0.5 * s.size[0], 0.5 * s.size[1]
                r = max(r, max(math.hypot(s.pos[0] + sx * hx, s.pos[1] + sy * hy) for sx in (-1, 1) for sy in (-1, 1)))
            else:
                r = max(r, math.hypot(s.pos[0], s.pos[1]) + s.half_diagonal())
        return r

    def footprint(self):
        """The plan view of the collision shapes, in base_footprint: (polygons, circles), each polygon an (n, 2)
        array of its corners, each circle (cx, cy, r). Every obstacle of the worlds stands on the ground and is taller
        than the robot, so it can touch any part of this outline."""
        return _footprint(self.shapes)

    def extents(self):
        """((x_min, x_max), (y_min, y_max), (z_min, z_max)) of the collision shapes in base_footprint."""
        polys, circles = self.footprint()
        xs = [p[:, 0] for p in polys] + [np.array([c[0] - c[2], c[0] + c[2]]) for c in circles]
        ys = [p[:, 1] for p in polys] + [np.array([c[1] - c[2], c[1] + c[2]]) for c in circles]
        xs, ys = np.concatenate(xs), np.concatenate(ys)
        z0 = min(s.pos[2] - _half_height(s) for s in self.shapes)
        z1 = max(s.pos[2] + _half_height(s) for s in self.shapes)
        return (float(xs.min()), float(xs.max())), (float(ys.min()), float(ys.max())), (z0, z1)


# -- robot files --------------------------------------------------------------------------------------------------
def load_robot(path):
    """A RobotModel from a robot file; RobotError naming the file and the field if it is not valid."""
    fname = os.path.basename(path)
    data = read_yaml(path, RobotError, "robot file")
    return _Parser(fname, path).robot(data)


def _load_all():
    return {name: load_robot(paths.robot_file(name)) for name in paths.robot_names()}



def get_robot(model):
    """The RobotModel of a name in robots/ (`burger`, `waffle_pi`); a RobotModel is returned as it is."""
    if isinstance(model, RobotModel):
        return model
    try:
        return ROBOT_MODELS[model]
    except (KeyError, TypeError):
        raise RobotError(f"unknown robot model {model!r} (known: {', '.join(sorted(ROBOT_MODELS))})") from None


class _Parser(Reader):
    error = RobotError

    def robot(self, data):
        if data is None:
            self.fail("(top level)", "the file is empty")
        self.mapping(data, "", required=("gazebo_name", "urdf", "shapes", "lds", "wheels", "limits"),
                     optional=("name", "description"))
        stem = os.path.splitext(self.fname)[0]
        name = self.name(data, "name", "", default=stem)
        if name != stem:
            self.fail("name", f"must be the file's name {stem!r} (a robot is found by its file), got {name!r}")
        urdf = self.name(data, "urdf", "")
        if not os.path.isfile(paths.urdf_file(urdf)):
            self.fail("urdf", f"no file {urdf!r} in {os.path.dirname(paths.urdf_file(urdf))}")
        if not isinstance(data["shapes"], list) or not data["shapes"]:
            self.fail("shapes", "must be a non-empty list of collision shapes")
        shapes = tuple(self.shape(s, f"shapes[{i}]") for i, s in enumerate(data["shapes"]))
        names = [s.name for s in shapes]
        for i, n in enumerate(names):
            if names.index(n) != i:
                self.fail(f"shapes[{i}].name", f"duplicate shape name {n!r}")
        lds = self.lds(data["lds"])
        wheels = self.mapping(data["wheels"], "wheels", required=("separation", "radius"))
        limits = self.mapping(data["limits"], "limits", required=("max_linear_speed", "max_angular_speed"))
        model = RobotModel(
            name=name, shapes=shapes, scan_offset=lds.pos,
            wheel_separation=self.number(wheels, "separation", "wheels", positive=True),
            wheel_radius=self.number(wheels, "radius", "wheels", positive=True),
            gazebo_name=self.name(data, "gazebo_name", ""), urdf=urdf, lds=lds,
            max_linear_speed=self.number(limits, "max_linear_speed", "limits", positive=True),
            max_angular_speed=self.number(limits, "max_angular_speed", "limits", positive=True),
            path=os.path.abspath(self.path))
        if not _lds_inside(model):
            self.fail("lds.pos", f"the LDS origin {lds.pos[:2]} lies outside the footprint of the shapes")
        return model

    def shape(self, node, field):
        self.mapping(node, field, required=("name", "type", "pos"),
                     optional=("size", "radius", "length", "axis", "color"))
        kind = node["type"]
        name = self.name(node, "name", field)
        pos = self.vector(node, "pos", field, 3)
        color = self.vector(node, "color", field, 4, default=(0.75, 0.75, 0.75, 1.0))
        if kind == "box":
            for k in ("radius", "length", "axis"):
                if k in node:
                    self.fail(f"{field}.{k}", "not a box field (a box has size: [lx, ly, lz], along base_footprint)")
            return Shape("box", name, pos=pos, size=self.vector(node, "size", field, 3, positive=True), color=color)
        if kind == "cylinder":
            if "size" in node:
                self.fail(f"{field}.size", "not a cylinder field (use radius, length and axis)")
            axis = node.get("axis", "z")
            if axis not in _AXIS_QUAT:
                self.fail(f"{field}.axis", f"must be x, y or z (the cylinder's axis in base_footprint), got {axis!r}")
            return Shape("cylinder", name, pos=pos, quat=_AXIS_QUAT[axis],
                         radius=self.number(node, "radius", field, positive=True),
                         length=self.number(node, "length", field, positive=True), color=color)
        self.fail(f"{field}.type", f"unknown shape type {kind!r} (known for robots: box, cylinder)")

    def lds(self, node):
        f = "lds"
        self.mapping(node, f, required=("pos", "range_min", "range_max", "noise_stddev"),
                     optional=("frame", "samples", "angle_min", "angle_max", "update_rate"))
        d = Lds()
        lds = Lds(frame=self.name(node, "frame", f, default=d.frame), pos=self.vector(node, "pos", f, 3),
                  samples=self.integer(node, "samples", f, default=d.samples, minimum=1),
                  angle_min=self.number(node, "angle_min", f, default=d.angle_min),
                  angle_max=self.number(node, "angle_max", f, default=d.angle_max),
                  range_min=self.number(node, "range_min", f, positive=True),
                  range_max=self.number(node, "range_max", f, positive=True),
                  noise_stddev=self.number(node, "noise_stddev", f, nonneg=True),
                  update_rate=self.number(node, "update_rate", f, default=d.update_rate, positive=True))
        if lds.range_max <= lds.range_min:
            self.fail("lds.range_max", f"must be > range_min ({lds.range_min:g}), got {lds.range_max:g}")
        if lds.angle_max <= lds.angle_min:
            self.fail("lds.angle_max", f"must be > angle_min ({lds.angle_min:g}), got {lds.angle_max:g}")
        return lds


# -- the footprint seen from the LDS ------------------------------------------------------------------------------
def _half_height(s):
    if s.kind == "box":
        return 0.5 * s.size[2]
    if s.kind == "cylinder":
        axis = quat_rotate(s.quat, (0.0, 0.0, 1.0))
        return abs(axis[2]) * 0.5 * s.length + math.sqrt(max(0.0, 1.0 - axis[2] ** 2)) * s.radius
    return s.radius


def _footprint(shapes):
    polys, circles = [], []
    for s in shapes:
        if not s.collision:
            continue
        x, y = s.pos[0], s.pos[1]
        if s.kind == "sphere":
            circles.append((x, y, s.radius))
            continue
        if s.kind == "box":
            ex, ey = quat_rotate(s.quat, (1.0, 0.0, 0.0)), quat_rotate(s.quat, (0.0, 1.0, 0.0))
            if abs(ex[2]) > 1e-9 or abs(ey[2]) > 1e-9:
                raise ValueError(f"shape {s.name!r}: a tilted box has no rectangular plan view")
            a = np.array([ex[0], ex[1]]) * 0.5 * s.size[0]
            b = np.array([ey[0], ey[1]]) * 0.5 * s.size[1]
        else:
            axis = quat_rotate(s.quat, (0.0, 0.0, 1.0))
            if abs(axis[2]) > 1.0 - 1e-9:
                circles.append((x, y, s.radius))
                continue
            if abs(axis[2]) > 1e-9:
                raise ValueError(f"shape {s.name!r}: a tilted cylinder has no simple plan view")
            n = math.hypot(axis[0], axis[1])
            a = np.array([axis[0], axis[1]]) / n * 0.5 * s.length
            b = np.array([-axis[1], axis[0]]) / n * s.radius
        c = np.array([x, y])
        polys.append(np.array([c - a - b, c + a - b, c + a + b, c - a + b]))  # counter-clockwise
    return polys, circles


def _model_and_origin(model):
    m = get_robot(model)
    polys, circles = m.footprint()
    o = np.array(m.lds.pos[:2])
    return m, [p - o for p in polys], [(c[0] - o[0], c[1] - o[1], c[2]) for c in circles]


def _lds_inside(model):
    _, polys, circles = _model_and_origin(model)
    for p in polys:
        edge = np.roll(p, -1, axis=0) - p
        if np.all(edge[:, 1] * p[:, 0] - edge[:, 0] * p[:, 1] >= 0):  # the origin is left of every edge
            return True
    return any(cx * cx + cy * cy <= r * r for cx, cy, r in circles)


def _directions(angles):
    a = np.asarray(angles, dtype=np.float64).reshape(-1)
    return a, np.stack([np.cos(a), np.sin(a)], axis=1)


def beam_angles(model, beams):
    """The beam angles in base_scan of `beams` beams over the robot's LDS angles, by Gazebo's rule (as the simulator's
    lidar): angle_min + k (angle_max - angle_min) / (beams - 1)."""
    beams = int(beams)
    if beams < 1:
        raise ValueError(f"beams must be >= 1, got {beams}")
    return get_robot(model).lds.with_samples(beams).angles()


def outline_distances(model, angles):
    """Per direction (rad, CCW from base_scan's +x = forward), the distance from the LDS origin to where a ray in
    that direction leaves the robot's footprint: the reading at which an obstacle on that ray touches the body.
    An obstacle between two beams can touch the body where no beam sees it (see collision_ranges)."""
    _, polys, circles = _model_and_origin(model)
    _, u = _directions(angles)
    out = np.zeros(len(u))
    for p in polys:
        edge = np.roll(p, -1, axis=0) - p
        normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1)   # outward (the corners are counter-clockwise)
        c = np.einsum("ij,ij->i", normal, p)                   # inside: normal . x <= c (the LDS is at 0)
        nu = u @ normal.T                                      # (directions, edges)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = c[None, :] / nu
        t_hi = np.where(nu > 0, t, np.inf).min(axis=1)
        t_lo = np.where(nu < 0, t, -np.inf).max(axis=1)
        blocked = ((nu == 0) & (c[None, :] < 0)).any(axis=1)
        hit = (t_lo <= t_hi) & (t_hi > 0) & ~blocked
        out = np.where(hit, np.maximum(out, t_hi), out)
    for cx, cy, r in circles:
        b = u @ np.array([cx, cy])
        disc = b * b - (cx * cx + cy * cy - r * r)
        t = b + np.sqrt(np.maximum(disc, 0.0))
        out = np.where((disc >= 0) & (t > 0), np.maximum(out, t), out)
    return out


def support_distances(model, angles):
    """Per direction, how far the footprint extends from the LDS origin along it (its support function): a wall
    perpendicular to that direction touches the body when the LDS is this far from it."""
    _, polys, circles = _model_and_origin(model)
    _, u = _directions(angles)
    h = np.full(len(u), -np.inf)
    for p in polys:
        h = np.maximum(h, (u @ p.T).max(axis=1))
    for cx, cy, r in circles:
        h = np.maximum(h, u @ np.array([cx, cy]) + r)
    return h


def lds_reach(model):
    """The farthest point of the footprint from the LDS origin (m): the largest LDS distance at which an obstacle
    can touch the body. Nothing farther than this from the LDS can touch it, whatever its shape."""
    _, polys, circles = _model_and_origin(model)
    r = max((float(np.hypot(p[:, 0], p[:, 1]).max()) for p in polys), default=0.0)
    return max([r] + [math.hypot(cx, cy) + cr for cx, cy, cr in circles])


def _floor(model, value):
    return np.maximum(value, get_robot(model).lds.range_min + ABOVE_RANGE_MIN)


def collision_range(model, margin=COLLISION_MARGIN):
    """The LDS reading below which a collision is declared (`0 < min(scan) < collision_range`), safe in every
    direction: lds_reach(model) + margin.

    Definition: an obstacle touching the body at a point p is at most |p - LDS| from the LDS, so an LDS that sees
    every direction reads at most lds_reach at any touch; below that reading a touch is possible, above it it is
    not. The margin is what is left for the gaps between beams (for a wall the nearest beam reads at most
    1/cos(increment/2) times the distance: +0.2 mm (Burger), +1.8 mm (Waffle Pi) with 24 beams), the LDS noise
    (sigma 0.01 m) and the travel between two scans (0.03 m at 0.15 m/s and 5 Hz: a collision is declared at the
    scan of the touch at the latest, before it where the approach was slower). A value at or below the LDS's
    range_min could never fire (the LDS reports -inf there, which the DQN reads as range_min), so the result is
    at least range_min + 1 mm.

    Burger: 0.1102 (the wheels' front outer edges) + 0.020 = 0.1302, the reference's 0.13 to 0.2 mm. Waffle Pi:
    0.1881 (the four body box corners: the LDS sits 0.064 m behind the centre, in the middle of the box) + 0.020
    = 0.2081.
    The reference uses 0.13 for every robot; with a Waffle (whose body reaches at least 0.133 m from the LDS in
    every direction) a touching obstacle then reads more than 0.13 and no collision is ever declared: the
    "Waffle crashed into a wall without 'Collision!!'" of turtlebot3_machine_learning issue #12.
    """
    return float(_floor(model, lds_reach(model) + margin))


def _sectors(angles):
    """For each beam the directions it answers for: (lo, hi) offsets (rad) to halfway to the neighbouring beams
    (beams within 1e-3 rad, such as Gazebo's first and last, share a direction)."""
    a = np.mod(np.asarray(angles, dtype=np.float64), 2 * math.pi)
    order = np.argsort(a, kind="stable")
    uniq = []
    for i in order:
        if uniq and a[i] - uniq[-1][0] < 1e-3:
            uniq[-1][1].append(i)
        else:
            uniq.append([a[i], [i]])
    if len(uniq) > 1 and uniq[0][0] + 2 * math.pi - uniq[-1][0] < 1e-3:  # wrapped duplicates (0 and 2 pi)
        uniq[0][1].extend(uniq[-1][1])
        uniq.pop()
    n = len(uniq)
    lo, hi = np.empty(len(a)), np.empty(len(a))
    for j, (aj, members) in enumerate(uniq):
        prev = uniq[j - 1][0] - (2 * math.pi if j == 0 else 0.0)
        nxt = uniq[(j + 1) % n][0] + (2 * math.pi if j == n - 1 else 0.0)
        for i in members:
            lo[i], hi[i] = 0.5 * (prev - aj), 0.5 * (nxt - aj)
    return lo, hi


def collision_ranges(model, beams=24, margin=COLLISION_MARGIN):
    """Per beam (Gazebo's `beams` beams over the LDS angles, as the simulator casts them) the reading below which
    that beam declares a collision: `0 < scan[k] < collision_ranges[k]` for any k.

    Definition: beam k answers for the walls whose normal lies in its sector (the directions nearer to it than to
    any other beam). A wall with normal psi touches the body when its distance from the LDS is the support
    h(psi) (support_distances), and beam k then reads h(psi) / cos(theta_k - psi). The range of beam k is the
    largest of these over its sector, plus margin (as in collision_range), so a wall never touches the body
    without some beam reading below its range. It is at least the ray's own outline distance (outline_distances)
    plus margin: the ray alone would miss e.g. a side wall on a Waffle Pi's wheel (beam 6 of 24, at 93.9 deg,
    passes just behind the wheel: outline 0.133, yet the wall touches the wheel at 0.153). Round obstacles and
    posts are seen less well between beams than walls; the margin covers the stages' cylinders (r >= 0.12).
    Values at or below range_min are raised to range_min + 1 mm (see collision_range): most of the Burger's
    beams, whose whole footprint lies within 0.111 m of its LDS (there the LDS's -inf declares the collision).
    With 24 beams: Burger 0.121-0.131, Waffle Pi 0.172 (straight ahead) to 0.210 (towards the corners).
    """
    m = get_robot(model)
    theta = beam_angles(m, beams)
    lo, hi = _sectors(theta)
    if np.any(hi - lo >= math.pi):
        raise ValueError(f"{beams} beams over [{m.lds.angle_min:g}, {m.lds.angle_max:g}] leave gaps of 180 degrees "
                         "or more: no per-beam collision range can cover them")
    out = np.empty(len(theta))
    for k in range(len(theta)):
        n = max(16, int(math.ceil((hi[k] - lo[k]) / 1e-4)))
        off = np.linspace(lo[k], hi[k], n + 1)
        out[k] = float((support_distances(m, theta[k] + off) / np.cos(off)).max())
    return _floor(m, out + margin)


# -- kinematics ---------------------------------------------------------------------------------------------------
def integrate(x, y, yaw, v, w, dt):
    """Exact unicycle motion over dt at constant (v, w): a straight line or a circular arc."""
    th = w * dt
    if abs(th) < 1e-9:
        c, s = math.cos(yaw + 0.5 * th), math.sin(yaw + 0.5 * th)
        return x + v * dt * c, y + v * dt * s, yaw + th
    r = v / w
    y2 = yaw + th
    return x + r * (math.sin(y2) - math.sin(yaw)), y - r * (math.cos(y2) - math.cos(yaw)), y2


def wrap_angle(a):
    return math.atan2(math.sin(a), math.cos(a))


# -- the shipped robots (every file of robots/) -------------------------------------------------------------------
ROBOT_MODELS = _load_all()
BURGER = ROBOT_MODELS["burger"]
WAFFLE_PI = ROBOT_MODELS["waffle_pi"]


# -- report -------------------------------------------------------------------------------------------------------
def _report(beams, margin):
    lines = []
    for name in sorted(ROBOT_MODELS):
        m = ROBOT_MODELS[name]
        (x0, x1), (y0, y1), (z0, z1) = m.extents()
        theta = beam_angles(m, beams)
        lines += [
            f"{name} ({m.gazebo_name}, {os.path.relpath(m.path, paths.package_dir())})",
            f"  footprint x [{x0:.4f}, {x1:.4f}]  y [{y0:.4f}, {y1:.4f}]  z [{z0:.4f}, {z1:.4f}]  "
            f"L x W x H {x1 - x0:.4f} x {y1 - y0:.4f} x {z1 - z0:.4f} m",
            f"  LDS {m.lds.frame} at ({m.lds.pos[0]:g}, {m.lds.pos[1]:g}, {m.lds.pos[2]:g}), {m.lds.samples} samples, "
            f"{m.lds.range_min:g}-{m.lds.range_max:g} m, noise sigma {m.lds.noise_stddev:g} m",
            f"  wheels separation {m.wheel_separation:g} radius {m.wheel_radius:g}; max {m.max_linear_speed:g} m/s, "
            f"{m.max_angular_speed:g} rad/s",
            f"  LDS reach (farthest footprint point) {lds_reach(m):.4f} m; front {outline_distances(m, [0.0])[0]:.4f}, "
            f"back {outline_distances(m, [math.pi])[0]:.4f}, side {support_distances(m, [math.pi / 2])[0]:.4f}",
            f"  collision_range(margin={margin:g}) = {collision_range(m, margin):.4f} m "
            f"(reference: {REFERENCE_COLLISION_RANGE:g} for every robot; "
            f"{collision_range(m, margin) - REFERENCE_COLLISION_RANGE:+.4f})",
            f"  per beam ({beams} beams), angle deg / outline / collision_ranges:",
        ]
        out, cr = outline_distances(m, theta), collision_ranges(m, beams, margin)
        for k in range(beams):
            lines.append(f"    {k:3d} {math.degrees(theta[k]):7.2f}  {out[k]:.4f}  {cr[k]:.4f}")
    return "\n".join(lines)


if __name__ == "__main__":  # python -m tb3_sim_bullet.robot [--beams 24] [--margin 0.02]
    ap = argparse.ArgumentParser(description="The robots' footprints and collision ranges.")
    ap.add_argument("--beams", type=int, default=24)
    ap.add_argument("--margin", type=float, default=COLLISION_MARGIN)
    args = ap.parse_args()
    print(_report(args.beams, args.margin))
