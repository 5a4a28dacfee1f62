"""The options of an inference run (tb3_drl.py and evaluate), typed, with their defaults and help in one place.

tb3_drl.py reads them as private params (`_max_steps:=300`) or flags (`--max-steps 300`), evaluate as flags; both
build a `RunOptions` with `from_mapping`, which converts and checks every value and names the one that is wrong.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

DEFAULT_WANDER_EPISODES = 10


class OptionError(ValueError):
    pass


def _o(default, help_: str, ros_only: bool = False):
    return field(default=default, metadata={"help": help_, "ros_only": ros_only})


@dataclass(frozen=True)
class RunOptions:
    model: str = _o("", "checkpoint .pt (its .json beside it)")
    out: str = _o("", "run folder to write (created; resumed if it holds the same run)")
    goals: str = _o("", "goals file; default: the task's test goals (goals.txt; stage 4: goals_stage_4.txt)")
    preset: str = _o("", "task preset to run; default: the one the model was trained on (it must fit the model)")
    stage: int = _o(0, "reference stage 1-4: the same as preset stage_N; 0: the model's")
    max_steps: int = _o(0, "steps before a timeout; 0: the task's step limit (termination.max_steps)")
    episodes: int = _o(0, f"wander tasks: episodes to run, each from the spawn pose for at most max_steps steps "
                          f"(1 with a large max_steps: one long run); 0: {DEFAULT_WANDER_EPISODES}")
    world: str = _o("", "world the run drives in (a name in tb3_sim_bullet/worlds or a .yaml path); default: the "
                        "task's (a wander model is tested in a world it was not trained in, e.g. wander_test)")
    reset_each_episode: bool = _o(False, "reset the simulation before every goal, not only after a failure")
    overwrite: bool = _o(False, "replace a run folder that holds a different run")
    label: str = _o("", "name of the model in the evaluation (default: its algorithm)")
    bag: str = _o("", "also write a ROS 1 bag: 'true' for <out>/run.bag, or a path", ros_only=True)
    timeout: float = _o(30.0, "seconds to wait for the simulator's topics and services", ros_only=True)
    allow_world_mismatch: bool = _o(False, "run even when the simulator's world is not the task's", ros_only=True)
    recorder_rate: float = _o(50.0, "lockstep only: at most this many steps per second of wall time while a `rosbag "
                                    "record` is connected, so that it keeps up (it drops what its queue of 100 "
                                    "messages per topic cannot hold); 0: no limit", ros_only=True)

    def check(self) -> RunOptions:
        if self.stage and not 1 <= self.stage <= 4:
            raise OptionError(f"stage {self.stage} does not exist: stage must be 1, 2, 3 or 4 (or 0 / unset: the "
                              f"model's)")
        if self.stage and self.preset:
            raise OptionError(f"give preset ({self.preset!r}) or stage ({self.stage}), not both")
        if self.max_steps < 0:
            raise OptionError(f"max_steps {self.max_steps} must be >= 1 (steps of 0.2 s before a timeout), or 0 for "
                              f"the task's limit")
        if self.episodes < 0:
            raise OptionError(f"episodes {self.episodes} must be >= 1 (wander episodes to run), or 0 for "
                              f"{DEFAULT_WANDER_EPISODES}")
        if not (self.recorder_rate >= 0 and self.recorder_rate != float("inf")):
            raise OptionError(f"recorder_rate {self.recorder_rate} must be a number >= 0 (steps per second of wall "
                              f"time while a rosbag record is connected), or 0 for no limit")
        if not self.timeout > 0:
            raise OptionError(f"timeout {self.timeout} must be > 0 (seconds to wait for the simulator)")
        return self

    @property
    def task_name(self) -> str:
        return self.preset or (f"stage_{self.stage}" if self.stage else "")

    @classmethod
    def specs(cls, ros: bool = True):
        """[(name, type, default, help)] of the options (without the ROS-only ones when ros is False)."""
        out = []
        for f in fields(cls):
            if ros or not f.metadata["ros_only"]:
                out.append((f.name, type(f.default), f.default, f.metadata["help"]))
        return out

    @classmethod
    def from_mapping(cls, values: dict, where=lambda name: name) -> RunOptions:
        """RunOptions from {name: raw value} (strings or typed values); `where(name)` says how the user spelled it
        (`_max_steps:=`, `--max-steps`) for the error message."""
        known = {f.name: type(f.default) for f in fields(cls)}
        kw = {}
        for name, raw in values.items():
            if name not in known:
                raise OptionError(f"{where(name)}: unknown option (options: {', '.join(known)})")
            kw[name] = convert(known[name], raw, where(name))
        return replace(cls(), **kw).check()


def to_bool(text) -> bool:
    if isinstance(text, bool):
        return text
    t = str(text).lower()
    if t in ("1", "true", "yes", "on"):
        return True
    if t in ("0", "false", "no", "off", ""):
        return False
    raise ValueError(f"{text!r} is not a boolean (true / false)")


def convert(typ, value, where: str):
    """A value of the declared type, or an OptionError naming where it came from."""
    try:
        if typ is bool:
            return to_bool(value)
        if typ is int and isinstance(value, float) and not value.is_integer():
            raise ValueError
        return typ(value)
    except (TypeError, ValueError):
        kind = {int: "an integer", float: "a number", bool: "true or false", str: "a string"}[typ]
        raise OptionError(f"{where} {value!r} is not {kind}") from None
