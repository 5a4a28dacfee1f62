"""Create and remove PyBullet bodies for shape lists. Every body has mass 0: the simulator moves them itself.

The simulator keeps two PyBullet worlds: a contact world (the real shapes and the robot; contact queries, and the
viewer) and a ray world (what the lidar sees; no robot, so rays never hit it). Bullet tests a ray against every body
whose bounding box it crosses, even ones a collision filter would reject afterwards, so keeping them apart is what
makes the ray casts cheap.

Ray proxies: Bullet casts rays against cylinders with an iterative convex cast, about 2.5 times slower than against
spheres. The scan plane is horizontal at a fixed height, and a horizontal plane through a sphere's centre cuts it in
the same circle as an upright cylinder of that radius, so in the ray world an upright cylinder that spans the scan
plane is a sphere centred on the plane (exact, not an approximation); one that does not span it is left out (no ray
can hit it). A tilted model keeps its real cylinders.
"""
import pybullet as p

from .shapes import Shape
from .transforms import quat_rotate

_TYPES = {"box": p.GEOM_BOX, "cylinder": p.GEOM_CYLINDER, "sphere": p.GEOM_SPHERE}


def _arrays(shapes):
    types, radii, halves, lengths, poss, orns = [], [], [], [], [], []
    for s in shapes:
        types.append(_TYPES[s.kind])
        radii.append(s.radius)
        halves.append([0.5 * s.size[0], 0.5 * s.size[1], 0.5 * s.size[2]])
        lengths.append(s.length)
        poss.append(list(s.pos))
        orns.append(list(s.quat))
    return types, radii, halves, lengths, poss, orns


def create_body(client, shapes, pose, visuals=False):
    """A body for the collision shapes (and, for the viewer, the visual shapes); None if there is nothing to make."""
    coll = [s for s in shapes if s.collision]
    vis = [s for s in shapes if s.visual] if visuals else []
    if not coll and not vis:
        return None, []
    handles = []
    cidx = -1
    if coll:
        t, r, h, lens, ps, os_ = _arrays(coll)
        cidx = p.createCollisionShapeArray(t, radii=r, halfExtents=h, lengths=lens, collisionFramePositions=ps,
                                           collisionFrameOrientations=os_, physicsClientId=client)
        handles.append(cidx)
    vidx = -1
    if vis:
        t, r, h, lens, ps, os_ = _arrays(vis)
        vidx = p.createVisualShapeArray(t, radii=r, halfExtents=h, lengths=lens, visualFramePositions=ps,
                                        visualFrameOrientations=os_, physicsClientId=client)
    body = p.createMultiBody(baseMass=0, baseCollisionShapeIndex=cidx, baseVisualShapeIndex=vidx,
                             basePosition=list(pose[0:3]), baseOrientation=list(pose[3:7]), physicsClientId=client)
    if vis:
        p.changeVisualShape(body, -1, rgbaColor=list(vis[0].color), physicsClientId=client)
    return body, handles


def remove_body(client, body, handles):
    if body is None:
        return
    p.removeBody(body, physicsClientId=client)
    for h in handles:
        try:
            p.removeCollisionShape(h, physicsClientId=client)
        except Exception:  # older PyBullet builds have no removeCollisionShape
            pass


def is_upright(quat, tol=1e-9):
    return abs(quat[0]) < tol and abs(quat[1]) < tol


def ray_shapes(shapes, pose, scan_z):
    """The shapes rays are cast against, for a model at `pose` (see the module docstring)."""
    coll = [s for s in shapes if s.collision]
    if not is_upright(pose[3:7]):
        return coll
    out = []
    for s in coll:
        if s.kind == "cylinder" and abs(quat_rotate(s.quat, (0.0, 0.0, 1.0))[2]) > 1.0 - 1e-9:
            z0 = pose[2] + s.pos[2]
            if z0 - 0.5 * s.length < scan_z < z0 + 0.5 * s.length:
                out.append(Shape("sphere", s.name, pos=(s.pos[0], s.pos[1], scan_z - pose[2]), radius=s.radius,
                                 visual=False))
        else:
            out.append(s)
    return out
