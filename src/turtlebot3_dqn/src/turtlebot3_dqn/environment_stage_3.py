"""Compatibility shim: `from turtlebot3_dqn.environment_stage_3 import Env` as in the reference.

The stage differences live in the task presets (presets/stage_3.yaml); this is `environment.Env` on stage_3."""
from .environment import Env as _Env
from .task import load_task


class Env(_Env):
    def __init__(self, action_size=None, **kw):
        task = load_task("stage_3")
        if action_size is not None and action_size != task.action_size:
            raise ValueError(f"task {task.name} has {task.action_size} actions, got action_size={action_size}")
        super().__init__(task=task, **kw)
