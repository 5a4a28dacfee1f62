"""Ground friction of a dynamic model after a set twist, as Gazebo/ODE apply it (no PyBullet, no ROS).

Gazebo's set_model_state sets the velocity of the model's centre of mass at that instant and leaves the body to the
physics: on the ground, Coulomb friction brakes it. ODE's default friction model is a pyramid: at each contact the
force along world x and along world y is capped at mu * N separately. For a body that spins about its centre of mass
(CoM) every contact slides, so each direction saturates and the braking torque is
    tau = sum_i mu N_i (|r_ix| + |r_iy|) = mu m g rho,   rho = mean_i (|r_ix| + |r_iy|)
with r_i the contact's offset from the CoM and equal normal loads N_i = m g / n. The angular deceleration is
alpha = tau / Izz, constant until the spin stops. A translating body slides at every contact the same way, so each
of v_x and v_y slows by mu g. The motion in between is exact (constant deceleration), so a kick that dies within
two ticks is integrated in closed form, whatever the tick length.

Contact points follow ODE's colliders: an upright cylinder touches the plane at 4 points, its centre +-r along world
x and y (dCollideCylinderPlane); a box at its 4 bottom corners; a sphere at the point below its centre. The CoM is at
the model origin (SDF's default inertial pose). Coupled spin + translation is treated as the two separately (exact
for the movers' pure spins and pure pushes). This is the derivation of the reference notes on Gazebo's stage 3.
"""
from __future__ import annotations

import math

GRAVITY = 9.81
GROUND_TOLERANCE = 0.005  # m: a shape whose bottom is this close to the ground touches it

# SDF defaults: <inertial> mass 1 kg, inertia diag(1, 1, 1) kg m^2; <surface><friction><ode><mu> 1 (the ground's
# mu is 100, and Gazebo combines two surfaces with the minimum, so mu = 1 on the ground)
DEFAULT_MASS = 1.0
DEFAULT_IZZ = 1.0
DEFAULT_MU = 1.0


def _yaw_rot(q):
    """cos, sin of the yaw of an (almost) upright quaternion (x, y, z, w)."""
    x, y, z, w = q
    return 1.0 - 2.0 * (y * y + z * z), 2.0 * (w * z + x * y)


def _upright(q, tol=1e-6):
    x, y, _, _ = q
    return abs(x) < tol and abs(y) < tol


def ground_contacts(spec, pose):
    """World-frame (x, y) offsets from the CoM (model origin) of the points where the model's collision shapes touch
    the ground at `pose`; [] when none does (a floating or visual-only model)."""
    c, s = _yaw_rot(pose[3:7])
    z0 = pose[2]
    points = []
    for sh in spec.collision_shapes():
        if not _upright(sh.quat):
            continue  # a tilted shape: no closed-form contact set; it adds no friction here
        px, py, pz = sh.pos
        cx, cy = c * px - s * py, s * px + c * py
        if sh.kind == "cylinder":
            bottom = z0 + pz - 0.5 * sh.length
            if abs(bottom) <= GROUND_TOLERANCE:
                r = sh.radius
                points += [(cx + r, cy), (cx - r, cy), (cx, cy + r), (cx, cy - r)]
        elif sh.kind == "sphere":
            if abs(z0 + pz - sh.radius) <= GROUND_TOLERANCE:
                points.append((cx, cy))
        elif sh.kind == "box":
            if abs(z0 + pz - 0.5 * sh.size[2]) <= GROUND_TOLERANCE:
                sc, ss = _yaw_rot(sh.quat)
                hx, hy = 0.5 * sh.size[0], 0.5 * sh.size[1]
                for ax, ay in ((hx, hy), (hx, -hy), (-hx, hy), (-hx, -hy)):
                    bx, by = sc * ax - ss * ay, ss * ax + sc * ay  # corner in the model frame
                    points.append((cx + c * bx - s * by, cy + s * bx + c * by))
    return points


def braking(spec, pose):
    """(linear deceleration m/s^2 per world axis, angular deceleration rad/s^2) of the model at `pose`; (0, 0) for
    a model that does not rest on the ground."""
    pts = ground_contacts(spec, pose)
    if not pts:
        return 0.0, 0.0
    mu = spec.friction
    rho = sum(abs(x) + abs(y) for x, y in pts) / len(pts)
    return mu * GRAVITY, mu * spec.mass * GRAVITY * rho / spec.izz


def brake(v, decel, dt):
    """One velocity component under constant Coulomb deceleration `decel` for `dt`: (v after, displacement).
    Exact, including a stop inside the interval (the body then stays at rest)."""
    if v == 0.0 or decel <= 0.0:
        return v, v * dt
    speed = abs(v)
    sign = 1.0 if v > 0.0 else -1.0
    if speed <= decel * dt:
        return 0.0, sign * speed * speed / (2.0 * decel)
    return sign * (speed - decel * dt), sign * (speed * dt - 0.5 * decel * dt * dt)


def kick_mean_rate(rate, alpha, period):
    """Mean spin rate of a body kicked to `rate` every `period` s and braked at `alpha` in between."""
    stop = abs(rate) / alpha if alpha > 0 else math.inf
    if stop >= period:
        return rate - math.copysign(0.5 * alpha * period, rate)
    return math.copysign(rate * rate / (2.0 * alpha), rate) / period
