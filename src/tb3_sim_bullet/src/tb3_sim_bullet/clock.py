"""Simulation time: integer ticks of 1/30 s (the diff-drive rate); the lidar fires every 6th tick (5 Hz).

Time is kept as an integer so that stamps are exact and identical for every message of one tick.
"""
TICK_RATE = 30
TICK = 1.0 / TICK_RATE
SCAN_PERIOD_TICKS = 6
SCAN_PERIOD = SCAN_PERIOD_TICKS * TICK
# The lockstep rule, one for the `gazebo` node (ros_bridge) and for in-process clients (turtlebot3_dqn.envs.inprocess):
# each command (a /cmd_vel message) sets the wheel command, then advances this many ticks, one scan period, and the
# scan is taken at the tick the period ends on.
LOCKSTEP_TICKS = SCAN_PERIOD_TICKS

_NSEC_PER_TICK = 1_000_000_000 / TICK_RATE


def ticks_to_stamp(ticks):
    """(secs, nsecs) of a tick count, exact to the nanosecond and the same for every caller."""
    secs, rem = divmod(ticks, TICK_RATE)
    return secs, int(round(rem * _NSEC_PER_TICK))


def clock_ticks(ticks):
    """The tick count that /clock shows when the simulator stands at `ticks`: never 0, as in Gazebo. Its
    World::Reset sets the time to 0 and the next World::Step adds one physics step before the world-update callbacks
    in which gazebo_ros publishes /clock, so the first /clock after a reset (or at the start) reads one step. A
    `rosbag record` under use_sim_time stamps each message with the last /clock: at 0 it dies ("Tried to insert a
    message with time less than ros::TIME_MIN"). The reset's own state (odom, tf, the lockstep scan) keeps stamp 0."""
    return max(int(ticks), 1)


def seconds_to_ticks(seconds, what="duration"):
    """Whole number of ticks in `seconds`; ValueError if it is not a positive multiple of TICK."""
    n = round(seconds * TICK_RATE)
    if n < 1 or abs(n - seconds * TICK_RATE) > 1e-6:
        raise ValueError(f"{what} {seconds!r} s is not a positive multiple of the 1/{TICK_RATE} s tick")
    return int(n)
