"""tools/wander_endings.py: the clearance to a world's boxes and cylinders, and the still time at an episode's end."""
import math
import sys

import pytest

from tb3_sim_bullet.harness import WORKSPACE

sys.path.insert(0, str(WORKSPACE / "tools"))
import wander_endings as we  # noqa: E402

WORLD = {"cylinders": [{"center": [0.0, 0.0], "radius": 0.15}],
         "boxes": [{"center": [2.0, 0.0], "size": [1.0, 0.2], "yaw": math.pi / 2}]}  # 0.2 wide along x, 1 m along y


def test_clearance_to_a_cylinder_and_a_rotated_box():
    assert we.clearance(0.0, 0.35, WORLD) == pytest.approx(0.2)
    assert we.clearance(1.5, 0.0, WORLD) == pytest.approx(0.4)  # the box's west face at x 1.9
    assert we.clearance(2.0, 0.9, WORLD) == pytest.approx(0.4)  # its north end at y 0.5
    assert we.clearance(2.0, 0.0, WORLD) == pytest.approx(-0.1)  # inside: minus the depth
    assert we.clearance(0.0, 0.0, {}) == math.inf


def test_still_at_the_end_counts_the_steps_without_motion():
    assert we.still_at_end([(0, 0), (0.1, 0), (0.2, 0), (0.2, 0), (0.2, 0.0005)]) == pytest.approx(0.4)
    assert we.still_at_end([(0, 0), (0.1, 0)]) == 0.0
    assert we.still_at_end([(0.3, 0.3)] * 4) == pytest.approx(0.6)  # still all along
