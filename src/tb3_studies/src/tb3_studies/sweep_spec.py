"""A sweep's SPEC.yaml: a grid of presets x algorithms x preset-field values (x seeds), and how each trial runs.

    name: lr_stage1                         # optional; default: the file's name
    presets: [stage_1]                      # task presets (names or .yaml paths)
    algorithms: [dqn, d3qn]
    seeds: [0, 1, 2]
    set:                                    # optional: dotted preset fields (train.py's --set), a list of values each
      learning.optimizer.lr: [1.0e-3, 2.5e-4]
    episodes: 200
    save_every: 50                          # checkpoint interval: the candidates of the validation choice
    select: validation                      # validation (tools/ship_models.py's rule) | last (the last checkpoint)
    validation_goals: 40                    # N goals of the task's respawn sampler, seed 1; or a goals file
    test_goals: null                        # null: the task's test goals; N: their first N; or a goals file
    out: training/sweeps/lr_stage1          # default training/sweeps/<name>
    trial_timeout_minutes: 720              # a trial still running then is stopped and reported failed
    fast: false                             # true: train with train.py --fast (2.3x the throughput, other bits)
    extra_test_goals: [goals_stage_4_free.txt]   # optional: goals files the chosen checkpoint is also tested on
    chained_test: false                     # true: also test each goal from where the last one ended (eval_chained/)

Relative paths are relative to the workspace. Every configuration is a point of the grid (its label names the
preset, the algorithm and each `set` value: `stage_1-dqn-lr=1.0e-3`); a trial is a configuration x seed. A field
that is missing, unknown or of the wrong kind is a `SpecError` naming the file and the field. A `set` field must
exist in every preset; its values are checked when the trial trains (one bad grid point fails alone).
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tb3_sim_bullet.paths import workspace_path
from tb3_studies.trial import DEFAULT_VALIDATION_GOALS, SELECT_MODES, Config
from turtlebot3_dqn.learning.algorithms import ALGORITHMS
from turtlebot3_dqn.tasks.goals import GoalsFileError, load_goals
from turtlebot3_dqn.tasks.preset import TaskError, load_task, read_yaml_mapping

DEFAULTS = {"save_every": 50, "select": "validation", "validation_goals": DEFAULT_VALIDATION_GOALS,
            "test_goals": None, "trial_timeout_minutes": 720, "fast": False, "extra_test_goals": [],
            "chained_test": False}
FIELDS = ("name", "presets", "algorithms", "seeds", "set", "episodes", "save_every", "select", "validation_goals",
          "test_goals", "out", "trial_timeout_minutes", "fast", "extra_test_goals", "chained_test")


class SpecError(ValueError):
    pass


@dataclass(frozen=True)
class SweepSpec:
    name: str
    path: Path
    configs: tuple  # Config per grid point
    seeds: tuple
    episodes: int
    save_every: int
    select: str
    validation_goals: int | str
    test_goals: int | str | None
    out: Path
    trial_timeout: float  # seconds
    grid: dict  # {"presets": [...], "algorithms": [...], "set": {field: [values]}}: what the report lists
    fast: bool = False  # trials train with train.py --fast
    extra_test_goals: tuple = ()  # goals files (absolute) each trial's chosen checkpoint is also tested on
    chained_test: bool = False  # the test goals also driven one after the other, as the reference and tb3_drl.py do




def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _list(data: dict, key: str, where: str, item_ok, one: str) -> list:
    v = data.get(key)
    if not isinstance(v, list) or not v:
        raise SpecError(f"{where}: {key}: must be a non-empty list, each {one}, got {v!r}")
    for i, x in enumerate(v):
        if not item_ok(x):
            raise SpecError(f"{where}: {key}[{i}]: must be {one}, got {x!r}")
    if len(set(map(repr, v))) != len(v):
        raise SpecError(f"{where}: {key}: {v!r} repeats a value")
    return v


def _goals(data: dict, key: str, where: str, allow_none: bool):
    v = data.get(key, DEFAULTS[key])
    if v is None and allow_none:
        return None
    if _is_int(v) and v >= 1:
        return v
    if isinstance(v, str) and v:
        path = workspace_path(v)
        try:
            load_goals(path)
        except GoalsFileError as e:
            raise SpecError(f"{where}: {key}: {e}") from None
        return str(path)
    raise SpecError(f"{where}: {key}: must be a number of goals >= 1 or a goals file"
                    + (", or null (the task's test goals)" if allow_none else "") + f", got {v!r}")


def extra_goals(data: dict, where: str) -> tuple:
    """extra_test_goals: a list of goals files (absolute paths), their names' stems distinct (each its eval_<stem>/)."""
    v = data.get("extra_test_goals", DEFAULTS["extra_test_goals"])
    if not isinstance(v, list) or not all(isinstance(x, str) and x for x in v):
        raise SpecError(f"{where}: extra_test_goals: must be a list of goals files, got {v!r}")
    out = []
    for i, name in enumerate(v):
        path = workspace_path(name)
        try:
            load_goals(path)
        except GoalsFileError as e:
            raise SpecError(f"{where}: extra_test_goals[{i}]: {e}") from None
        out.append(str(path))
    stems = [Path(x).stem for x in out]
    if len(set(stems)) != len(stems):
        raise SpecError(f"{where}: extra_test_goals: two files share a name ({', '.join(stems)}): each is tested "
                        f"into eval_<name>/")
    return tuple(out)


def _has_field(tree, dotted: str) -> bool:
    for k in dotted.split("."):
        if not isinstance(tree, dict) or k not in tree:
            return False
        tree = tree[k]
    return True


def value_text(v) -> str:
    """A `set` value as its label shows it: lists joined by x, no path separators or spaces."""
    if isinstance(v, (list, tuple)):
        return "x".join(value_text(x) for x in v)
    if isinstance(v, bool) or v is None:
        return str(v).lower()
    return str(v).replace("/", "_").replace(" ", "_")


def config_label(preset: str, algorithm: str, values: list[tuple[str, object]], short: dict) -> str:
    return "-".join([Path(preset).stem if preset.endswith((".yaml", ".yml")) else preset, algorithm]
                    + [f"{short[k]}={value_text(v)}" for k, v in values])


def short_names(keys: list[str]) -> dict:
    """Each dotted field by its last part, or whole where two fields share that part."""
    last = [k.rsplit(".", 1)[-1] for k in keys]
    return {k: (s if last.count(s) == 1 else k) for k, s in zip(keys, last)}


def load_sweep_spec(path) -> SweepSpec:
    path = Path(path)
    where = str(path)
    data = read_yaml_mapping(path, "sweep spec", SpecError)
    for k in data:
        if k not in FIELDS:
            raise SpecError(f"{where}: {k}: unknown field (fields: {', '.join(FIELDS)})")
    for k in ("presets", "algorithms", "seeds", "episodes"):
        if k not in data:
            raise SpecError(f"{where}: {k}: missing (required: presets, algorithms, seeds, episodes)")
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name or "/" in name:
        raise SpecError(f"{where}: name: must be a name without '/', got {name!r}")
    presets = _list(data, "presets", where, lambda x: isinstance(x, str) and x, "a preset name or .yaml path")
    tasks = {}
    for i, p in enumerate(presets):
        try:
            tasks[p] = load_task(p if not p.endswith((".yaml", ".yml")) else str(workspace_path(p)))
        except TaskError as e:
            raise SpecError(f"{where}: presets[{i}]: {e}") from None
    presets = [str(workspace_path(p)) if p.endswith((".yaml", ".yml")) else p for p in presets]
    algorithms = _list(data, "algorithms", where, lambda x: x in ALGORITHMS,
                       f"one of {', '.join(ALGORITHMS)}")
    seeds = _list(data, "seeds", where, lambda x: _is_int(x) and x >= 0, "an integer >= 0")
    grid_set = data.get("set") or {}
    if not isinstance(grid_set, dict):
        raise SpecError(f"{where}: set: must map dotted preset fields to lists of values, got {grid_set!r}")
    for key, values in grid_set.items():
        if not isinstance(key, str) or not key:
            raise SpecError(f"{where}: set: {key!r}: must be a dotted preset field such as learning.discount")
        for p, task in tasks.items():
            if not _has_field(task.to_dict(), key):
                raise SpecError(f"{where}: set.{key}: not a field of preset {p} (the fields are described in "
                                f"src/turtlebot3_dqn/presets/README.md)")
        if not isinstance(values, list) or not values:
            raise SpecError(f"{where}: set.{key}: must be a non-empty list of values (one per grid point; "
                            f"[x] for one value), got {values!r}")
    for k, lo in (("episodes", 1), ("save_every", 0)):
        v = data.get(k, DEFAULTS.get(k))
        if not _is_int(v) or v < lo:
            raise SpecError(f"{where}: {k}: must be an integer >= {lo}, got {v!r}")
    select = data.get("select", DEFAULTS["select"])
    if select not in SELECT_MODES:
        raise SpecError(f"{where}: select: must be one of {', '.join(SELECT_MODES)}, got {select!r}")
    timeout = data.get("trial_timeout_minutes", DEFAULTS["trial_timeout_minutes"])
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not math.isfinite(timeout) \
            or timeout <= 0:
        raise SpecError(f"{where}: trial_timeout_minutes: must be a number > 0, got {timeout!r}")
    out = data.get("out", f"training/sweeps/{name}")
    if not isinstance(out, str) or not out:
        raise SpecError(f"{where}: out: must be a folder, got {out!r}")
    fast = data.get("fast", DEFAULTS["fast"])
    if not isinstance(fast, bool):
        raise SpecError(f"{where}: fast: must be true or false, got {fast!r}")
    extra = extra_goals(data, where)
    chained = data.get("chained_test", DEFAULTS["chained_test"])
    if not isinstance(chained, bool):
        raise SpecError(f"{where}: chained_test: must be true or false, got {chained!r}")

    keys = list(grid_set)
    short = short_names(keys)
    configs: list[Config] = []
    labels: dict[str, list[tuple[str, Any]]] = {}  # label -> its grid point's (field, value) pairs
    for preset, algorithm, *values in itertools.product(presets, algorithms, *grid_set.values()):
        pairs = list(zip(keys, values))
        label = config_label(preset, algorithm, pairs, short)
        if label in labels:
            raise SpecError(f"{where}: set: the grid points {labels[label]} and {pairs} get the same label "
                            f"{label!r}; give the values in one spelling")
        labels[label] = pairs
        configs.append(Config(label, preset, algorithm, tuple((k, v) for k, v in pairs)))
        refusal = configs[-1].fast_refusal() if fast else None
        if refusal:
            raise SpecError(f"{where}: fast: true, but {label} ({algorithm} on {preset}) cannot take the fast path: "
                            f"{refusal}; leave fast out for this sweep")
    return SweepSpec(name, path, tuple(configs), tuple(seeds), data["episodes"],
                     data.get("save_every", DEFAULTS["save_every"]), select,
                     _goals(data, "validation_goals", where, allow_none=False),
                     _goals(data, "test_goals", where, allow_none=True), workspace_path(out), float(timeout) * 60,
                     {"presets": presets, "algorithms": algorithms, "set": dict(grid_set)}, fast, extra, chained)
