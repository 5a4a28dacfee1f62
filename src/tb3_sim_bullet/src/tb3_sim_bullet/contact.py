"""Move the kinematic robot along its unicycle arc without driving into anything.

Conservative advancement: every collider carries `clear`, a lower bound on its distance to the robot. A move whose
reach (the farthest any robot point can travel) is below every bound needs no query at all; PyBullet's
getClosestPoints is only asked about colliders whose bound has run out. A move that would penetrate more than SLOP
is cut back to CONTACT (conservative advancement from the start pose), then the rest of the tick is tried as a turn on
the spot, pushed out along the contact normal where a corner swings into the obstacle (so a robot pressed against a
wall can still turn away, as it can in Gazebo). Sub-steps keep every point's travel under MAX_STEP, so nothing
thinner than that can be tunnelled through.
"""
import math

import pybullet as p

from .robot import integrate

SLOP = 0.005         # m of penetration a move may end with
CONTACT = 0.001      # m of penetration a cut-back move stops at
QUERY_RANGE = 0.5    # m up to which distances are measured (a farther collider gets clear = QUERY_RANGE)
MAX_STEP = 0.01      # m, the largest travel of any robot point per sub-step (thinner things could be jumped)
ADVANCE_ITERS = 6
PUSH_ITERS = 3


class ContactMover:
    def __init__(self, client, robot_body, reach):
        self._client = client
        self._body = robot_body
        self._reach = reach

    def _distance(self, x, y, yaw, near, record):
        h = 0.5 * yaw
        p.resetBasePositionAndOrientation(self._body, (x, y, 0.0), (0.0, 0.0, math.sin(h), math.cos(h)),
                                          physicsClientId=self._client)
        d = QUERY_RANGE
        for m in near:
            m.flush()
            pts = p.getClosestPoints(self._body, m.body, QUERY_RANGE, physicsClientId=self._client)
            dm = min(pt[8] for pt in pts) if pts else QUERY_RANGE
            if record:
                m.clear = dm
            if dm < d:
                d = dm
        return d

    def distance(self, x, y, yaw, colliders):
        """Distance from the robot at (x, y, yaw) to the nearest collider, capped at QUERY_RANGE."""
        return self._distance(x, y, yaw, colliders, False)

    def _deepest(self, x, y, yaw, near):
        """(distance, contact normal on the obstacle pointing at the robot) of the closest pair."""
        h = 0.5 * yaw
        p.resetBasePositionAndOrientation(self._body, (x, y, 0.0), (0.0, 0.0, math.sin(h), math.cos(h)),
                                          physicsClientId=self._client)
        best = (QUERY_RANGE, (0.0, 0.0, 0.0))
        for m in near:
            for pt in p.getClosestPoints(self._body, m.body, QUERY_RANGE, physicsClientId=self._client):
                if pt[8] < best[0]:
                    best = (pt[8], pt[7])
        return best

    def _turn(self, x, y, yaw, w, dt, near, thr):
        """Turn on the spot for dt; where that pushes a corner in deeper than thr, shift the robot out along the
        contact normal (a few rounds, for corners between two obstacles). None if it cannot be resolved."""
        x, y, yaw = integrate(x, y, yaw, 0.0, w, dt)
        for _ in range(PUSH_ITERS):
            d, n = self._deepest(x, y, yaw, near)
            if d >= thr:
                return x, y, yaw
            norm = math.hypot(n[0], n[1])
            if norm < 1e-6:
                return None
            push = (thr - d) + 1e-5
            x += n[0] / norm * push
            y += n[1] / norm * push
        return None

    def move(self, x, y, yaw, v, w, dt, colliders):
        """New (x, y, yaw) and what happened: 'free' (the full arc), 'turned' (blocked, then turned on the spot) or
        'blocked'."""
        reach = (abs(v) + self._reach * abs(w)) * dt
        if reach == 0.0:
            return x, y, yaw, "free"
        n = max(1, math.ceil(reach / MAX_STEP))
        h, r = dt / n, reach / n
        for _ in range(n):
            cand = integrate(x, y, yaw, v, w, h)
            near = []
            for m in colliders:
                if m.clear < r:
                    near.append(m)
                else:
                    m.clear -= r
            if not near or self._distance(*cand, near, True) >= -SLOP:
                x, y, yaw = cand
                continue
            hit = [m for m in near if m.clear < -SLOP]
            d = self._distance(x, y, yaw, hit, False)
            thr = min(-CONTACT, d)
            if min(m.clear for m in hit) >= thr:
                # already deeper than that (an obstacle moved into the robot): any move that does not go deeper
                x, y, yaw = cand
                for m in hit:
                    m.clear = -1.0
                continue
            # conservative advancement towards the contact: never past it, since no point moves more than s * r
            s = 0.0
            for _ in range(ADVANCE_ITERS):
                ds = (d - thr) / r
                if ds < 1e-3:
                    break
                s = min(1.0, s + ds)
                d = self._distance(*integrate(x, y, yaw, v, w, s * h), hit, False)
            if s > 0.0:
                x, y, yaw = integrate(x, y, yaw, v, w, s * h)
            outcome = "blocked"
            if w != 0.0:
                turn = self._turn(x, y, yaw, w, (1.0 - s) * h, near, thr)
                if turn is not None:
                    x, y, yaw = turn
                    outcome = "turned"
            for m in colliders:  # the turn and its push-out may have moved up to ~2 r
                m.clear = -1.0 if m in near else m.clear - r
            return x, y, yaw, outcome
        return x, y, yaw, "free"
