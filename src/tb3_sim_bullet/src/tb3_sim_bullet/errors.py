"""Errors of the simulator core (no ROS): the node turns SimError into success=False + status_message."""


class SimError(RuntimeError):
    """A request the simulator cannot carry out (bad SDF, unknown or duplicate model, non-finite value)."""


class WorldError(ValueError):
    """A world file that cannot be loaded; the message names the file and the field."""


class RobotError(ValueError):
    """A robot file that cannot be loaded, or an unknown robot model; the message names the file and the field."""
