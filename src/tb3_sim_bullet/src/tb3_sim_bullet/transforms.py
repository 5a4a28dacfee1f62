"""Small pose and quaternion helpers (pure Python floats; quaternions are (x, y, z, w) as in ROS and PyBullet).

Poses are 7-tuples (x, y, z, qx, qy, qz, qw); twists are 6-tuples (vx, vy, vz, wx, wy, wz) in the world frame.
"""
import math

IDENTITY_QUAT = (0.0, 0.0, 0.0, 1.0)


def quat_from_yaw(yaw):
    h = 0.5 * yaw
    return (0.0, 0.0, math.sin(h), math.cos(h))


def quat_from_rpy(roll, pitch, yaw):
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def yaw_from_quat(q):
    x, y, z, w = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def normalize_quat(q):
    """Unit quaternion; an all-zero quaternion becomes the identity (as Gazebo does for spawn/set requests)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if n < 1e-12:
        return IDENTITY_QUAT
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def quat_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def quat_conj(q):
    return (-q[0], -q[1], -q[2], q[3])


def quat_rotate(q, v):
    """Rotate vector v by unit quaternion q."""
    x, y, z, w = q
    vx, vy, vz = v
    # t = 2 * cross(q.xyz, v); v' = v + w * t + cross(q.xyz, t)
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


def pose_compose(a, b):
    """a * b: b expressed in a's frame, returned in a's parent frame."""
    qa = a[3:7]
    px, py, pz = quat_rotate(qa, b[0:3])
    q = normalize_quat(quat_mul(qa, b[3:7]))
    return (a[0] + px, a[1] + py, a[2] + pz) + q


def pose_inverse(a):
    qi = quat_conj(a[3:7])
    px, py, pz = quat_rotate(qi, a[0:3])
    return (-px, -py, -pz) + qi


def twist_to_frame(frame_pose, frame_twist, twist):
    """World twist -> twist relative to a moving frame, expressed in that frame (Gazebo's GetModelState rule)."""
    qi = quat_conj(frame_pose[3:7])
    lin = quat_rotate(qi, (twist[0] - frame_twist[0], twist[1] - frame_twist[1], twist[2] - frame_twist[2]))
    ang = quat_rotate(qi, (twist[3] - frame_twist[3], twist[4] - frame_twist[4], twist[5] - frame_twist[5]))
    return lin + ang


def twist_from_frame(frame_pose, twist):
    """Twist expressed in a frame -> world frame (Gazebo's SetModelState rule: rotation only)."""
    q = frame_pose[3:7]
    return quat_rotate(q, twist[0:3]) + quat_rotate(q, twist[3:6])


def all_finite(values):
    return all(math.isfinite(v) for v in values)
