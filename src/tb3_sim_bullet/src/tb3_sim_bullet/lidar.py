"""The LDS-01 lidar: a horizontal fan of rays cast with PyBullet's rayTestBatch, Gazebo's noise and REP 117 rules.

Rays start at the base_scan origin and are cast in a world without the robot (see bodies.py), so a true range
below range_min is reported (as -inf, REP 117) instead of being hidden. Each scan draws exactly `beams` normals from
the generator, hit or miss, so the noise sequence depends only on the seed and the number of scans.
"""
import math
from operator import itemgetter

import numpy as np
import pybullet as p

_FRACTION = itemgetter(2)  # rayTestBatch result: (objectUniqueId, linkIndex, hitFraction, hitPosition, hitNormal)


class Lidar:
    def __init__(self, client, lds):
        """`client` is the PyBullet world rays are cast in; `lds` the robot.Lds to cast (its samples are the beams,
        its pos the base_scan origin (x, y, z) in base_footprint)."""
        if lds.samples < 1:
            raise ValueError(f"lidar beams must be >= 1, got {lds.samples}")
        self.lds = lds
        self._client = client
        self._mx, self._my, mz = lds.pos
        a = lds.angles()
        n = lds.samples
        self._dirs = np.stack([np.cos(a), np.sin(a)], axis=1)  # unit directions in base_scan
        self._rot = np.empty((2, 2))
        self._from = np.empty((n, 3))
        self._to = np.empty((n, 3))
        self._from[:, 2] = mz
        self._to[:, 2] = mz
        self._to_xy = np.empty((n, 2))
        self._out = np.empty(n)
        self._std = lds.noise_stddev
        self._rmin, self._rmax = lds.range_min, lds.range_max

    def true_ranges(self, x, y, yaw):
        """Noise-free distances from base_scan to the first hit (range_max where nothing is hit)."""
        c, s = math.cos(yaw), math.sin(yaw)
        ox = x + c * self._mx - s * self._my
        oy = y + s * self._mx + c * self._my
        L = self._rmax
        rot = self._rot
        rot[0, 0] = rot[1, 1] = c * L
        rot[0, 1], rot[1, 0] = s * L, -s * L
        np.matmul(self._dirs, rot, out=self._to_xy)
        self._to_xy[:, 0] += ox
        self._to_xy[:, 1] += oy
        self._to[:, :2] = self._to_xy
        self._from[:, 0] = ox
        self._from[:, 1] = oy
        hits = p.rayTestBatch(self._from, self._to, physicsClientId=self._client)
        frac = np.fromiter(map(_FRACTION, hits), dtype=np.float64, count=len(hits))
        frac *= L
        return frac

    def scan(self, x, y, yaw, rng):
        """float32 ranges: Gaussian noise on in-range returns, clamped; +inf at or beyond range_max, -inf at or
        below range_min (REP 117)."""
        r = self.true_ranges(x, y, yaw)
        out = self._out
        rng.standard_normal(out=out)  # always len(beams) draws
        out *= self._std
        out += r
        np.maximum(out, self._rmin, out=out)
        np.minimum(out, self._rmax, out=out)
        out[r >= self._rmax] = np.inf
        out[r <= self._rmin] = -np.inf
        return out.astype(np.float32)
