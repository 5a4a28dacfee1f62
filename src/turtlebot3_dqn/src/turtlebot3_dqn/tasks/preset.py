"""Task presets: everything an agent-environment pair is, as data (one YAML file per preset; no rospy, no torch).

    task = load_task("stage_1")              # a preset name (presets/<name>.yaml) or a path to a .yaml file
    task = load_task("seed001_adam", overrides={"learning.discount": 0.9})
    task.state_size, task.action_size, task.actions[a]  ->  26, 5, (0.15, 1.5)

A preset may `extends: OTHER` and then gives only what differs (mappings merge, lists and values replace). Every
field is checked: an unknown field, a missing one or a value of the wrong kind is a `TaskError` naming the file and
the field (`presets/x.yaml: learning.optimizer.lr: must be a number > 0, got 'fast'`). A resolved task turns back
into a plain dict (`task.to_dict()`), which checkpoints record, so a model runs with the task it was trained on.
The fields are described in presets/README.md.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, fields, is_dataclass
from functools import cached_property
from pathlib import Path
from typing import get_type_hints

import numpy as np
import yaml

from tb3_sim_bullet.robot import ROBOT_MODELS, beam_angles
from tb3_sim_bullet.robot import collision_range as robot_collision_range

PRESET_DIR = Path(__file__).resolve().parents[3] / "presets"  # src/turtlebot3_dqn/presets
STATE_KINDS = ("beams", "sectors", "front")
OBJECTIVES = ("goal", "wander")
EXTRAS = ("heading", "distance", "obstacle_min_range", "obstacle_angle")
REWARDS = ("reference", "seed001", "seed002", "seed003", "seed004", "ros2")
SAMPLERS = ("grid", "list", "free")
ACTIVATIONS = ("relu", "elu")
INITS = ("lecun_uniform", "glorot_uniform")
AGGREGATIONS = ("mean", "sum")
OPTIMIZERS = ("rmsprop", "adam", "sgd")


class TaskError(ValueError):
    pass


@dataclass(frozen=True)
class Lidar:
    beams: int = 24  # the simulator's lidar_beams: samples over the inclusive [0, 2 pi] (Gazebo's layout)


@dataclass(frozen=True)
class State:
    kind: str = "beams"  # beams: every beam; sectors: the minimum of each of `sectors` equal index ranges (seed 003);
    # front: the beams within +-90 degrees of forward, in index order (ROS 2 branch: Task.front_indices)
    clip: float = 3.5  # a +inf beam (nothing within range) reads as this
    sectors: int = 8  # sectors: beams 0..n/s-1 are sector 0 (starting at the forward beam, counter-clockwise), ...
    extras: tuple = ("heading", "distance")  # appended after the beams, in this order


@dataclass(frozen=True)
class Reward:
    name: str = "reference"
    goal: float = 200.0
    collision: float = -200.0
    yaw_scale: float = 5.0  # reference, seed001, seed002, ros2: the factor of the heading term
    proximity_penalty: float = 0.0  # reference: added when obstacle_min_range < proximity_range (stage 4: -5)
    proximity_range: float = 0.5
    distance_term: str = "reference"  # seed001: "paper" 2^(Da/Dc) or "reference" 2^(Dc/d0)
    step_cost: float = 0.01  # seed004: v cos(theta) - step_cost
    action_rewards: tuple = ()  # seed003: r_a, one per action (Tables 5.1-5.3)
    laser_scale: float = 0.127  # seed003: r_l = laser_scale * min(state) + laser_offset (Eq. 4.11)
    laser_offset: float = -0.0345
    exploration_points: int = 0  # seed003 case 3: points sampled per episode in the free space (Eq. 4.12)
    exploration_reward: float = 10.0  # paid once per point, on the step the robot comes within the radius
    exploration_radius: float = 0.3  # m, from the robot's position (base_footprint)
    # ros2: -(obstacle_base + obstacle_scale * sum_i w_i exp(-obstacle_decay * clip(r_i - obstacle_margin, 0.01,
    # 3.5))) over the front beams with r_i <= obstacle_range (0 when there is none), w_i proportional to
    # cos(angle_i)^obstacle_power + obstacle_weight_floor and summing to 1 (rewards.py)
    obstacle_range: float = 0.5
    obstacle_margin: float = 0.25
    obstacle_decay: float = 3.0
    obstacle_base: float = 1.0
    obstacle_scale: float = 4.0
    obstacle_power: int = 6
    obstacle_weight_floor: float = 0.1


@dataclass(frozen=True)
class Termination:
    collision_range: float | None = 0.13  # collision when 0 < min(scan) < this; null: from the robot's footprint
    goal_range: float = 0.2  # goal when the distance rounded to 2 dp < this
    max_steps: int = 501  # an episode that neither collides nor ends at a goal ends after this many steps
    goal_ends_episode: bool = False  # the reference respawns the goal and goes on
    # false (needs goal_ends_episode): the episode after a goal starts where the robot reached it, without a reset
    # (ROS 2 branch: only a failure resets the simulation)
    reset_on_goal: bool = True
    timeout_is_failure: bool = False  # true: the step limit's step is terminal with the collision reward (ROS 2)


@dataclass(frozen=True)
class Goals:
    sampler: str = "grid"  # training goals: grid (stages 1-3), list (stage 4) or free (anywhere), see goals.py
    first: tuple = (0.6, 0.0)
    test_file: str = "goals.txt"  # tb3_drl's default goals, relative to the workspace
    train_file: str | None = None  # the list sampler's goals (a goals file, relative to the workspace); null: stage 4's


@dataclass(frozen=True)
class Dueling:
    trunk: tuple | None = None  # hidden layers shared by both heads; None: network.hidden
    value: tuple = ()  # hidden layers of the value head before its 1 output
    advantage: tuple = ()  # hidden layers of the advantage head before its action_size outputs
    aggregation: str = "mean"  # Q = V + A - mean(A) (Wang et al.; seed 000 Eq. 10) or V + A (seed 004 Eq. 5)


@dataclass(frozen=True)
class Network:
    hidden: tuple = (64, 64)
    activation: str = "relu"
    dropout: float = 0.2  # after the trunk (reference); 0: none
    init: str = "lecun_uniform"  # the weights (biases zero): lecun_uniform (reference), glorot_uniform (Keras' Dense)
    dueling: Dueling = field(default_factory=Dueling)  # used by the dueling algorithms (d3qn, dueling_dqn)


@dataclass(frozen=True)
class Optimizer:
    name: str = "rmsprop"
    lr: float = 0.00025
    alpha: float = 0.9  # rmsprop (Keras' rho)
    eps: float = 1e-6  # rmsprop, adam
    betas: tuple = (0.9, 0.999)  # adam
    momentum: float = 0.0  # sgd


@dataclass(frozen=True)
class Epsilon:
    start: float = 1.0
    decay: float = 0.99  # multiplied at the end of every episode while above min
    min: float = 0.05
    # > 0: min + (start - min) * exp(-t / decay_steps) at the t-th action choice (t from 1) instead (ROS 2 branch)
    decay_steps: int = 0


@dataclass(frozen=True)
class Target:
    online_until_step: int = 2000  # global steps during which the online network values s' (reference)
    copy_every_episodes: int = 1  # target <- online after every Nth episode
    # > 0 instead: target <- online at the end of the first episode that ends after more than this many updates
    # since the last copy (ROS 2 branch: update_target_after)
    copy_after_updates: int = 0


@dataclass(frozen=True)
class Learning:
    optimizer: Optimizer = field(default_factory=Optimizer)
    discount: float = 0.99
    epsilon: Epsilon = field(default_factory=Epsilon)
    batch_size: int = 64
    train_start: int = 64
    memory_size: int = 1_000_000
    target: Target = field(default_factory=Target)
    extra_terminal_rows: bool = False  # reference quirk 10 (README, deviations)


@dataclass(frozen=True)
class Task:
    name: str
    description: str = ""
    objective: str = "goal"  # goal: reach goals (the reference); wander: drive without colliding (seed 003)
    robot: str = "burger"
    world: str = "stage_1"
    lidar: Lidar = field(default_factory=Lidar)
    state: State = field(default_factory=State)
    actions: tuple = ()  # ((v m/s, w rad/s), ...), index = action
    reward: Reward = field(default_factory=Reward)
    termination: Termination = field(default_factory=Termination)
    goals: Goals = field(default_factory=Goals)
    network: Network = field(default_factory=Network)
    learning: Learning = field(default_factory=Learning)
    stage: int | None = None  # the reference stage this preset is (1-4), else None

    @property
    def state_size(self) -> int:
        return self.range_count + len(self.state.extras)

    @property
    def range_count(self) -> int:
        """How many range values a state starts with (beams, sector minima or front beams)."""
        if self.state.kind == "sectors":
            return self.state.sectors
        if self.state.kind == "front":
            return len(self.front_indices)
        return self.lidar.beams

    @cached_property
    def front_indices(self) -> np.ndarray:
        """The beams within +-90 degrees of forward, in index order: the ROS 2 branch's front_ranges (its test
        `0 <= a <= pi/2 or 3 pi/2 <= a <= 2 pi` on Gazebo's [0, 6.28] layout), here on the angle wrapped into
        [-pi, pi] and to 1e-5 rad, as the LDS's angle_max 6.28319 is 2 pi + 3.5e-6: its last beam is the forward
        one, and beams at +-90 degrees both count. With 48 beams: 0..11 and 36..47 (24)."""
        a = beam_angles(self.robot, self.lidar.beams)
        wrapped = np.abs(np.remainder(a + math.pi, 2 * math.pi) - math.pi)
        return np.flatnonzero(wrapped <= math.pi / 2 + 1e-5)

    @cached_property
    def front_angles(self) -> np.ndarray:
        """The LDS angles (rad, in [0, 2 pi]) of front_indices."""
        return beam_angles(self.robot, self.lidar.beams)[self.front_indices]

    @property
    def has_goal(self) -> bool:
        return self.objective == "goal"

    @property
    def action_size(self) -> int:
        return len(self.actions)

    @property
    def collision_range(self) -> float:
        """termination.collision_range, or when null the robot's: the distance from its LDS to the farthest point of
        its body plus a 0.02 m margin (tb3_sim_bullet.robot.collision_range; Burger 0.130, Waffle Pi 0.208)."""
        if self.termination.collision_range is not None:
            return self.termination.collision_range
        return robot_collision_range(self.robot)

    @cached_property
    def max_angular(self) -> float:
        return max(abs(w) for _v, w in self.actions) or 1.0

    @cached_property
    def _target_angles(self) -> tuple:
        return tuple(w / self.max_angular * (math.pi / 4) for _v, w in self.actions)

    def target_angle(self, action: int) -> float:
        """The heading the heading reward favours for an action: w / max|w| * pi/4 (reference: (2 - a) * pi/8)."""
        return self._target_angles[action]

    def to_dict(self) -> dict:
        return _to_plain(self)

    @property
    def checkpoint_prefix(self) -> str:
        """How a training names its checkpoints: `<prefix>_<episode>.pt` (stage_N for the reference stages)."""
        return self.name


def require_task(task, who: str) -> Task:
    """`task` when it is a resolved Task; else a TypeError saying that `who` takes one (names are resolved at the
    edges: a CLI, a ROS node, a trial, with load_task)."""
    if not isinstance(task, Task):
        raise TypeError(f"{who}: task must be a resolved Task (tasks.preset.load_task(name)), got {task!r}")
    return task


def _to_plain(obj):
    if is_dataclass(obj):
        return {f.name: _to_plain(getattr(obj, f.name)) for f in fields(obj)}
    if isinstance(obj, tuple):
        return [_to_plain(v) for v in obj]
    return obj


# ---- loading ---------------------------------------------------------------------------------------------------
def preset_names() -> list[str]:
    return sorted(p.stem for p in PRESET_DIR.glob("*.yaml"))


def preset_path(name_or_path) -> Path:
    text = str(name_or_path)
    if text.endswith((".yaml", ".yml")) or "/" in text:
        return Path(text).expanduser()
    path = PRESET_DIR / f"{text}.yaml"
    if not path.is_file():
        raise TaskError(f"no task preset {text!r} (known: {', '.join(preset_names())}; or give a path to a "
                        f".yaml file)")
    return path


def read_yaml_mapping(path: Path, what: str, error=ValueError) -> dict:
    """The YAML mapping in `path` (a task preset, a sweep spec, an experiment); `error` naming the file otherwise."""
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except OSError as e:
        raise error(f"{path}: cannot read {what}: {e.strerror or e}") from None
    except UnicodeDecodeError as e:
        raise error(f"{path}: not a UTF-8 text file (byte {e.start}); a {what} is YAML") from None
    except yaml.YAMLError as e:
        raise error(f"{path}: not valid YAML: {' '.join(str(e).split())}") from None
    if not isinstance(data, dict):
        raise error(f"{path}: a {what} is a YAML mapping of fields, got {type(data).__name__}")
    return data


def _read(path: Path) -> dict:
    return read_yaml_mapping(path, "task preset", TaskError)


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else copy.deepcopy(v)
    return out


def _resolve(path: Path, seen=()) -> dict:
    data = _read(path)
    parent = data.pop("extends", None)
    if parent is None:
        return data
    if not isinstance(parent, str):
        raise TaskError(f"{_short(path)}: extends: must be a preset name or path, got {parent!r}")
    ppath = path.parent / parent if parent.endswith((".yaml", ".yml")) or "/" in parent else preset_path(parent)
    if ppath.resolve() in seen:
        raise TaskError(f"{_short(path)}: extends: {parent!r} extends itself (a cycle)")
    return _merge(_resolve(ppath, seen + (path.resolve(),)), data)


def _short(path: Path) -> str:
    try:
        return str(Path(path).resolve().relative_to(PRESET_DIR.parent))
    except ValueError:
        return str(path)


def set_field(data: dict, dotted: str, value) -> None:
    """data[a][b] = value for "a.b" (a --set override); the value is YAML (so 0.9, true, [64, 64] work)."""
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError:
            pass
    keys = dotted.split(".")
    d = data
    for k in keys[:-1]:
        d = d.setdefault(k, {})
        if not isinstance(d, dict):
            raise TaskError(f"--set {dotted}: {k} is not a mapping")
    d[keys[-1]] = value


def load_task(name_or_path, overrides: dict | None = None) -> Task:
    """The resolved, checked task of a preset name or .yaml path, with `overrides` {"a.b": value} applied.

    Called where a name comes in (a CLI, a ROS param, a trial's plan, a checkpoint of a reference stage); the code
    below those edges takes the Task itself, so a Task given here is a mistake (TypeError)."""
    if isinstance(name_or_path, Task):
        raise TypeError(f"load_task: {name_or_path.name!r} is already a resolved Task; pass it on as it is")
    path = preset_path(name_or_path)
    data = _resolve(path)
    data.setdefault("name", path.stem)
    task = task_from_dict(data, _short(path))
    if not overrides:
        return task
    for k, v in overrides.items():
        set_field(data, k, v)
    return task_from_dict(data, f"{_short(path)} with --set {', '.join(overrides)}")


def task_from_dict(data: dict, where: str = "task") -> Task:
    """A Task from a plain dict (a checkpoint's record, or a resolved preset); TaskError names `where` and the field."""
    task = _build(Task, data, "", where)
    _check(task, where)
    return task


def reference_task(stage: int) -> Task:
    """The preset of a reference stage (for checkpoints made before presets existed)."""
    return load_task(f"stage_{int(stage)}")


def _build(cls, data, prefix: str, where: str):
    if not isinstance(data, dict):
        raise TaskError(f"{where}: {prefix.rstrip('.') or 'task'}: must be a mapping, got {data!r}")
    hints = get_type_hints(cls)
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise TaskError(f"{where}: {prefix}{unknown[0]}: unknown field (fields here: {', '.join(sorted(known))})")
    kw = {}
    for f in fields(cls):
        if f.name not in data:
            continue
        kw[f.name] = _value(hints[f.name], data[f.name], prefix + f.name, where)
    try:
        return cls(**kw)
    except TypeError as e:
        raise TaskError(f"{where}: {prefix.rstrip('.') or 'task'}: {e}") from None


def _value(hint, value, name: str, where: str):
    hint_text = str(hint)
    if isinstance(hint, type) and is_dataclass(hint):
        return _build(hint, value, name + ".", where)
    if value is None and "None" in hint_text:
        return None
    if hint_text in ("float | None", "str | None"):
        hint_text = hint_text[:-len(" | None")]
    if hint is bool or hint_text == "bool":
        if not isinstance(value, bool):
            raise TaskError(f"{where}: {name}: must be true or false, got {value!r}")
        return value
    if hint is int or hint_text in ("int", "int | None"):
        if isinstance(value, bool) or not isinstance(value, int):
            raise TaskError(f"{where}: {name}: must be an integer, got {value!r}")
        return value
    if hint is float or hint_text == "float":
        if isinstance(value, str):  # YAML 1.1 reads 1e-3 (no dot) as a string
            try:
                value = float(value)
            except ValueError:
                pass
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise TaskError(f"{where}: {name}: must be a finite number, got {value!r}")
        return float(value)
    if hint is str or hint_text == "str":
        if not isinstance(value, str):
            raise TaskError(f"{where}: {name}: must be a string, got {value!r}")
        return value
    if "tuple" in hint_text:
        if not isinstance(value, (list, tuple)):
            raise TaskError(f"{where}: {name}: must be a list, got {value!r}")
        return tuple(tuple(v) if isinstance(v, list) else v for v in value)
    raise TaskError(f"{where}: {name}: cannot read {value!r}")  # pragma: no cover - a field type without a reader


def _need(cond: bool, where: str, name: str, msg: str, value) -> None:
    if not cond:
        raise TaskError(f"{where}: {name}: {msg}, got {value!r}")


def _is_num(x) -> bool:
    return not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)


def _check(t: Task, where: str) -> None:
    """Value checks that the types alone do not give."""
    _need(t.robot in ROBOT_MODELS, where, "robot", f"must be one of {', '.join(sorted(ROBOT_MODELS))} (the robots "
          f"the simulator has)", t.robot)
    _need(bool(t.world), where, "world", "must name a world", t.world)
    _need(1 <= t.lidar.beams <= 1440, where, "lidar.beams", "must be an integer 1..1440", t.lidar.beams)
    _need(t.state.kind in STATE_KINDS, where, "state.kind", f"must be one of {', '.join(STATE_KINDS)}", t.state.kind)
    _need(t.state.clip > 0, where, "state.clip", "must be > 0", t.state.clip)
    _need(t.objective in OBJECTIVES, where, "objective", f"must be one of {', '.join(OBJECTIVES)}", t.objective)
    if t.state.kind == "front":
        _need(len(t.front_indices) >= 1, where, "state.kind", f"front needs a beam within 90 degrees of forward "
              f"(lidar.beams {t.lidar.beams})", t.state.kind)
    if t.state.kind == "sectors":
        _need(1 <= t.state.sectors <= t.lidar.beams and t.lidar.beams % t.state.sectors == 0, where, "state.sectors",
              f"must divide lidar.beams ({t.lidar.beams}) into equal sectors", t.state.sectors)
    if not t.has_goal:
        goal_extras = [e for e in t.state.extras if e in ("heading", "distance")]
        _need(not goal_extras, where, "state.extras", "must not hold heading or distance: a wander task has no goal",
              t.state.extras)
        _need(t.reward.name == "seed003", where, "reward.name", "must be seed003 (the wander reward) for objective "
              "wander", t.reward.name)
    if t.reward.name == "seed003":
        _need(len(t.reward.action_rewards) == len(t.actions) and all(_is_num(x) for x in t.reward.action_rewards),
              where, "reward.action_rewards", f"must give one number per action ({len(t.actions)})",
              t.reward.action_rewards)
    _need(t.reward.exploration_points >= 0, where, "reward.exploration_points", "must be >= 0",
          t.reward.exploration_points)
    _need(t.reward.exploration_radius > 0, where, "reward.exploration_radius", "must be > 0",
          t.reward.exploration_radius)
    for i, e in enumerate(t.state.extras):
        _need(e in EXTRAS, where, f"state.extras[{i}]", f"must be one of {', '.join(EXTRAS)}", e)
    _need(len(set(t.state.extras)) == len(t.state.extras), where, "state.extras", "must not repeat", t.state.extras)
    _need(len(t.actions) >= 2, where, "actions", "must list at least 2 [v, w] pairs", t.actions)
    for i, a in enumerate(t.actions):
        _need(isinstance(a, tuple) and len(a) == 2 and all(_is_num(x) for x in a), where, f"actions[{i}]",
              "must be a pair [v m/s, w rad/s] of numbers", a)
    r = t.reward
    _need(r.name in REWARDS, where, "reward.name", f"must be one of {', '.join(REWARDS)}", r.name)
    _need(r.distance_term in ("reference", "paper"), where, "reward.distance_term", "must be reference or paper",
          r.distance_term)
    _need(r.obstacle_range > 0, where, "reward.obstacle_range", "must be > 0", r.obstacle_range)
    _need(r.obstacle_power >= 0, where, "reward.obstacle_power", "must be >= 0", r.obstacle_power)
    _need(r.obstacle_weight_floor > 0, where, "reward.obstacle_weight_floor", "must be > 0 (the weights of beams at "
          "+-90 degrees must not sum to 0)", r.obstacle_weight_floor)
    k = t.termination
    _need(k.collision_range is None or k.collision_range > 0, where, "termination.collision_range",
          "must be > 0, or null (from the robot's footprint)", k.collision_range)
    _need(k.goal_range > 0, where, "termination.goal_range", "must be > 0", k.goal_range)
    _need(k.max_steps >= 1, where, "termination.max_steps", "must be >= 1", k.max_steps)
    _need(k.reset_on_goal or k.goal_ends_episode, where, "termination.reset_on_goal", "false needs "
          "goal_ends_episode true (an episode that goes on after a goal has no reset to skip)", k.reset_on_goal)
    g = t.goals
    _need(g.sampler in SAMPLERS, where, "goals.sampler", f"must be one of {', '.join(SAMPLERS)}", g.sampler)
    _need(len(g.first) == 2 and all(_is_num(x) for x in g.first), where, "goals.first", "must be [x, y]", g.first)
    _need(g.train_file is None or (g.sampler == "list" and bool(g.train_file)), where, "goals.train_file",
          "must be null, or a goals file for the list sampler", g.train_file)
    n = t.network
    for name, layers in (("network.hidden", n.hidden), ("network.dueling.value", n.dueling.value),
                         ("network.dueling.advantage", n.dueling.advantage),
                         ("network.dueling.trunk", n.dueling.trunk or (1,))):
        _need(all(isinstance(h, int) and not isinstance(h, bool) and h >= 1 for h in layers), where, name,
              "must be a list of layer widths >= 1", layers)
    _need(len(n.hidden) >= 1, where, "network.hidden", "must have at least one layer", n.hidden)
    _need(n.activation in ACTIVATIONS, where, "network.activation", f"must be one of {', '.join(ACTIVATIONS)}",
          n.activation)
    _need(0.0 <= n.dropout < 1.0, where, "network.dropout", "must be in [0, 1)", n.dropout)
    _need(n.init in INITS, where, "network.init", f"must be one of {', '.join(INITS)}", n.init)
    _need(n.dueling.aggregation in AGGREGATIONS, where, "network.dueling.aggregation",
          f"must be one of {', '.join(AGGREGATIONS)}", n.dueling.aggregation)
    L = t.learning
    o = L.optimizer
    _need(o.name in OPTIMIZERS, where, "learning.optimizer.name", f"must be one of {', '.join(OPTIMIZERS)}", o.name)
    _need(o.lr > 0, where, "learning.optimizer.lr", "must be > 0", o.lr)
    _need(len(o.betas) == 2 and all(_is_num(b) and 0 <= b < 1 for b in o.betas), where, "learning.optimizer.betas",
          "must be two numbers in [0, 1)", o.betas)
    _need(0.0 < L.discount <= 1.0, where, "learning.discount", "must be in (0, 1]", L.discount)
    e = L.epsilon
    _need(0.0 <= e.min <= e.start <= 1.0, where, "learning.epsilon", "needs 0 <= min <= start <= 1", (e.min, e.start))
    _need(0.0 < e.decay <= 1.0, where, "learning.epsilon.decay", "must be in (0, 1]", e.decay)
    _need(e.decay_steps >= 0, where, "learning.epsilon.decay_steps", "must be >= 0 (0: the per-episode decay)",
          e.decay_steps)
    _need(L.batch_size >= 1, where, "learning.batch_size", "must be >= 1", L.batch_size)
    _need(L.memory_size >= L.batch_size, where, "learning.memory_size", "must be >= batch_size", L.memory_size)
    _need(L.train_start >= 0, where, "learning.train_start", "must be >= 0", L.train_start)
    _need(L.target.copy_every_episodes >= 1, where, "learning.target.copy_every_episodes", "must be >= 1",
          L.target.copy_every_episodes)
    _need(L.target.copy_after_updates >= 0, where, "learning.target.copy_after_updates", "must be >= 0 (0: the "
          "per-episode copy)", L.target.copy_after_updates)
    _need(t.stage is None or t.stage in (1, 2, 3, 4), where, "stage", "must be 1-4 or null", t.stage)


def overrides_of(pairs, extra_terminal_rows: bool = False) -> dict:
    """`--set FIELD=VALUE` pairs as the overrides of `load_task` (`--extra-terminal-rows` is one more)."""
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise TaskError(f"--set {pair!r}: expected FIELD=VALUE, e.g. learning.discount=0.9")
        out[key.strip()] = value
    if extra_terminal_rows:
        out["learning.extra_terminal_rows"] = True
    return out
