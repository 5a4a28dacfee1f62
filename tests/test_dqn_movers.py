"""The stage-4 waypoint machines of combination_obstacle_1/_2 (reference 1.4): lap lengths and stability."""
import pytest

from turtlebot3_dqn.envs.movers import kicks, mover_for


@pytest.mark.parametrize("name,first_lap", [("obstacle_1", 1579), ("obstacle_2", 1454)])
def test_laps_match_reference_and_stay_stable(name, first_lap):
    mover = mover_for(name)
    x, y = mover.start
    laps, last, far = [], 0, 0.0
    for t in range(1, 100_001):
        before = mover.state
        x, y = mover.step(x, y)
        far = max(far, abs(x), abs(y))
        if before != 0 and mover.state == 0:
            laps.append(t - last)
            last = t
    assert laps[0] == first_lap
    assert len(laps) > 60 and max(laps) - min(laps) < 60   # no drift out of the loop in 1e5 ticks
    assert far < 2.35   # inside the plaza's outer walls


def test_start_point_forces_state_zero():
    m = mover_for("obstacle_1")
    m.state = 7
    x, y = m.step(2.01, 1.99)          # within 0.05 of the start (2, 2): back to state 0, move by (-0.005, -0.012)
    assert m.state == 0 and (x, y) == pytest.approx((2.005, 1.978))
    m.state = 0
    x, y = m.step(1.51, 0.81)          # reaches state 0's target (1.5, 0.8) -> state 1
    assert m.state == 1


def test_movers_take_their_numbers_from_the_world_files():
    assert mover_for("obstacle_1").start == (2.0, 2.0) and mover_for("obstacle_2").start == (-2.0, -2.0)
    assert mover_for("obstacle_1").period == 0.1
    spec = kicks("stage_3")
    assert (spec.rate, spec.period) == (0.5, 0.115)
    with pytest.raises(ValueError, match="no model 'obstacle_9'"):
        mover_for("obstacle_9")
    with pytest.raises(ValueError, match="no waypoints motion"):
        mover_for("obstacle", "stage_3")
