"""Compatibility shim: `from turtlebot3_dqn.environment_stage_2 import Env` as in the reference.

The stage differences live in the task presets (presets/stage_2.yaml); this is `environment.Env` on stage_2."""
from .environment import Env as _Env


class Env(_Env):
    def __init__(self, action_size=5, **kw):
        if action_size != 5:
            raise ValueError(f"the reference action set has 5 actions, got {action_size}")
        super().__init__(task="stage_2", **kw)
