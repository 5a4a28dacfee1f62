"""A search's SPEC.yaml: a base preset, the algorithms, a search space over preset fields, and the staged budget.

    name: stage_1                           # optional; default: the file's name
    preset: stage_1                         # the base preset (a name or a .yaml path)
    tuned: stage_1_tuned                    # optional; the winner's preset name; default: <preset>_tuned
    algorithms: [d2qn, d3qn]                # one more dimension of the space (one: fixed)
    space:                                  # dotted preset fields (train.py's --set), a distribution each
      learning.optimizer.lr: {loguniform: [1.0e-4, 3.0e-3]}
      learning.discount: {uniform: [0.95, 0.995]}
      learning.batch_size: {choice: [64, 128]}
      network.hidden: {choice: [[64, 64], [256, 256]]}
      learning.target.copy_every_episodes: {randint: [1, 5]}   # both ends included
    samples: 12                             # points the searcher draws
    candidates:                             # optional: presets screened as they are, beside the drawn points
      - {preset: stage_1_ros2, algorithm: d2qn}   # its own values of the space's fields; it may win like any point
    searcher: random                        # random: Tune's BasicVariantGenerator
    search_seed: 0                          # its random state: the same spec draws the same points
    asha:                                   # the scheduler of the screen
      max_episodes: 300                     # a point trains at most this far (and the re-run this far)
      grace_period: 100                     # no point is stopped before this episode
      reduction_factor: 3                   # 1 / it of the points at a rung go on to the next
      report_every: 50                      # a checkpoint, a validation and a report to Tune every N episodes
    seeds: {screen: 3, rerun: 5, confirm: 10}   # per stage of the budget; each stage's seeds are fresh ones
    validation_goals: 40                    # N goals of the base task's respawn sampler, seed 1
    extra_test_goals: [goals_stage_4_free.txt]   # optional: the confirmation also tests on these goals files
    out: training/tune/stage_1              # default training/tune/<name>
    rung_timeout_minutes: 240               # a rung (training and validation) still running then fails its point

Relative paths are relative to the workspace. A field that is missing, unknown or of the wrong kind is a
`SpecError` naming the file and the field; a space field must exist in the preset, and each end of a range (each
value of a choice) must make a valid task, so a bad range fails here and not hours into the search.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

from tb3_sim_bullet.paths import workspace_path
from tb3_studies.sweep_spec import SpecError, _has_field, _is_int, _list, extra_goals
from tb3_studies.trial import DEFAULT_VALIDATION_GOALS
from turtlebot3_dqn.learning.algorithms import ALGORITHMS
from turtlebot3_dqn.tasks.preset import TaskError, load_task, read_yaml_mapping

FIELDS = ("name", "preset", "tuned", "algorithms", "space", "samples", "candidates", "searcher", "search_seed",
          "asha", "seeds", "validation_goals", "out", "rung_timeout_minutes", "extra_test_goals")
ASHA_FIELDS = ("max_episodes", "grace_period", "reduction_factor", "report_every")
STAGES = ("screen", "rerun", "confirm")
DEFAULT_SEEDS = {"screen": 3, "rerun": 5, "confirm": 10}
DISTRIBUTIONS = ("loguniform", "uniform", "choice", "randint")
SEARCHERS = ("random",)

__all__ = ["SpecError", "TuneSpec", "Dimension", "Candidate", "load_tune_spec", "decode"]


@dataclass(frozen=True)
class Dimension:
    """One field of the space: `kind` (loguniform, uniform, randint: `args` = [low, high]; choice: the values)."""
    field: str
    kind: str
    args: tuple

    def to_tune(self):
        """The Tune search-space domain (ray.tune imported here: the spec itself needs no Ray). A choice's values
        are given to Tune as JSON text (`decode` turns them back): Tune reads a list in a config as nested
        parameters, so `[64, 64]` could be neither a value of its space nor of a point to evaluate."""
        from ray import tune
        if self.kind == "choice":
            return tune.choice([json.dumps(_plain(v)) for v in self.args])
        lo, hi = self.args
        return {"loguniform": tune.loguniform, "uniform": tune.uniform}[self.kind](lo, hi) \
            if self.kind != "randint" else tune.randint(lo, hi + 1)  # Tune's randint leaves the high end out


@dataclass(frozen=True)
class Candidate:
    """A preset the screen trains as it is (spec field `candidates`), with an algorithm."""
    preset: str
    algorithm: str


def _get(tree, dotted: str):
    for k in dotted.split("."):
        tree = tree[k]
    return tree


def decode(config: dict, choice_fields) -> dict:
    """A Tune config with the values of `choice_fields` (JSON text, see Dimension.to_tune) as values again."""
    return {k: json.loads(v) if k in choice_fields and isinstance(v, str) else v for k, v in config.items()}


def _plain(v):
    return [_plain(x) for x in v] if isinstance(v, (list, tuple)) else v


@dataclass(frozen=True)
class TuneSpec:
    name: str
    path: Path
    preset: str  # a preset name, or the absolute path of a .yaml
    algorithms: tuple
    space: tuple  # Dimension per field
    samples: int
    searcher: str
    search_seed: int
    max_episodes: int
    grace_period: int
    reduction_factor: float
    report_every: int
    seeds: dict = field(default_factory=lambda: dict(DEFAULT_SEEDS))  # stage -> number of seeds
    validation_goals: int = DEFAULT_VALIDATION_GOALS
    out: Path = Path("training/tune")
    rung_timeout: float = 240 * 60.0  # seconds
    tuned: str = ""  # the winner's preset name (OUT/<tuned>.yaml)
    candidates: tuple = ()  # Candidate per preset screened as it is
    extra_test_goals: tuple = ()  # goals files (absolute) the confirmation also tests on

    def candidate_configs(self) -> list[dict]:
        """The candidates as Tune configs (points to evaluate): preset, algorithm and, for every field of the space,
        the candidate preset's own value (a choice's as JSON text, as Dimension.to_tune gives it)."""
        out = []
        for c in self.candidates:
            own = load_task(c.preset).to_dict()
            config = {"preset": c.preset, "algorithm": c.algorithm}
            for d in self.space:
                v = _plain(_get(own, d.field))
                config[d.field] = json.dumps(v) if d.kind == "choice" else v
            out.append(config)
        return out

    @property
    def kept(self) -> int:
        """Points the re-run takes: the best third of the screen's (the drawn points and the candidates)."""
        return max(1, math.ceil(self.points / 3))

    @property
    def points(self) -> int:
        """The screen's points: the drawn ones and the candidates."""
        return self.samples + len(self.candidates)

    @property
    def choice_fields(self) -> list[str]:
        return [d.field for d in self.space if d.kind == "choice"]

    def stage_seeds(self, stage: str) -> list[int]:
        """The seeds of a stage: the screen's from 0, each later stage's after the earlier ones' (never reused)."""
        start = sum(self.seeds[s] for s in STAGES[:STAGES.index(stage)])
        return list(range(start, start + self.seeds[stage]))

    def rungs(self) -> list[int]:
        """The episodes at which a screened point reports: every report_every, and max_episodes."""
        out = list(range(self.report_every, self.max_episodes, self.report_every))
        return out + [self.max_episodes]

    def identity(self) -> dict:
        """What a search folder was made for (the spec's values, not its path): a restart must match it."""
        d = asdict(self)
        d.pop("path"), d.pop("out"), d.pop("rung_timeout"), d.pop("tuned"), d.pop("extra_test_goals")
        return json.loads(json.dumps(d, default=str))

    def digest(self) -> str:
        return hashlib.sha256(json.dumps(self.identity(), sort_keys=True).encode()).hexdigest()[:12]


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _dimension(key, value, task_of, where: str) -> Dimension:
    at = f"{where}: space.{key}"
    if not isinstance(value, dict) or len(value) != 1:
        raise SpecError(f"{at}: must be one distribution, {{loguniform | uniform | randint: [low, high]}} or "
                        f"{{choice: [values]}}, got {value!r}")
    (kind, args), = value.items()
    if kind not in DISTRIBUTIONS:
        raise SpecError(f"{at}: {kind!r} is not a distribution (one of {', '.join(DISTRIBUTIONS)})")
    if not isinstance(args, list) or not args:
        raise SpecError(f"{at}.{kind}: must be a non-empty list, got {args!r}")
    if kind == "choice":
        if len(set(map(repr, args))) != len(args):
            raise SpecError(f"{at}.choice: {args!r} repeats a value")
        probes = list(args)
    else:
        ok = _is_int if kind == "randint" else _number
        if len(args) != 2 or not all(ok(a) for a in args) or not args[0] < args[1]:
            raise SpecError(f"{at}.{kind}: must be [low, high], {'integers' if kind == 'randint' else 'numbers'} "
                            f"with low < high, got {args!r}")
        if kind == "loguniform" and args[0] <= 0:
            raise SpecError(f"{at}.loguniform: low must be > 0, got {args[0]!r}")
        probes = list(args)
    for v in probes:  # the ends of a range, every value of a choice: each a valid task
        try:
            task_of({key: json.dumps(v)})
        except TaskError as e:
            raise SpecError(f"{at}: the value {v!r} makes no valid task: {e}") from None
    return Dimension(key, kind, tuple(args))


def _goal_preset(preset, at: str):
    """(the preset's name or absolute .yaml path, its task) of a spec's preset field `at`; a goal task only."""
    if not isinstance(preset, str) or not preset:
        raise SpecError(f"{at}: must be a preset name or .yaml path, got {preset!r}")
    if preset.endswith((".yaml", ".yml")):
        preset = str(workspace_path(preset))
    try:
        task = load_task(preset)
    except TaskError as e:
        raise SpecError(f"{at}: {e}") from None
    if not task.has_goal:
        raise SpecError(f"{at}: {preset} is a wander task; the search chooses by success on goals")
    return preset, task


def _candidate(c, i: int, dims, where: str) -> Candidate:
    """candidates[i]: a goal preset with an algorithm, holding every field of the space."""
    at = f"{where}: candidates[{i}]"
    if not isinstance(c, dict) or set(c) != {"preset", "algorithm"}:
        raise SpecError(f"{at}: must be {{preset, algorithm}}, got {c!r}")
    if c["algorithm"] not in ALGORITHMS:
        raise SpecError(f"{at}.algorithm: must be one of {', '.join(ALGORITHMS)}, got {c['algorithm']!r}")
    preset, task = _goal_preset(c["preset"], f"{at}.preset")
    for d in dims:
        if not _has_field(task.to_dict(), d.field):
            raise SpecError(f"{at}.preset: {preset} has no field {d.field} of the space")
    _fast_path(task, c["algorithm"], at)
    return Candidate(preset, c["algorithm"])


def _fast_path(task, algorithm: str, at: str) -> None:
    """A search trains every point with train_multi, the fast path: a network it cannot train is refused here."""
    from turtlebot3_dqn.learning.batched_q import fast_path_refusal
    refusal = fast_path_refusal(task, algorithm)
    if refusal:
        raise SpecError(f"{at}: {algorithm} on {task.name} cannot take the fast path the search trains with: "
                        f"{refusal}")


def _int_at_least(data: dict, key: str, lo: int, at: str, default=None) -> int:
    """data[key] (or `default`), an integer >= lo; `at` names the field's place (`FILE: ` or `FILE: asha.`)."""
    v = data.get(key, default)
    if not _is_int(v) or v < lo:
        raise SpecError(f"{at}{key}: must be an integer >= {lo}, got {v!r}")
    return v


def load_tune_spec(path) -> TuneSpec:
    path = Path(path)
    where = str(path)
    data = read_yaml_mapping(path, "search spec", SpecError)
    for k in data:
        if k not in FIELDS:
            raise SpecError(f"{where}: {k}: unknown field (fields: {', '.join(FIELDS)})")
    for k in ("preset", "algorithms", "space", "samples", "asha"):
        if k not in data:
            raise SpecError(f"{where}: {k}: missing (required: preset, algorithms, space, samples, asha)")
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name or "/" in name:
        raise SpecError(f"{where}: name: must be a name without '/', got {name!r}")
    preset, task = _goal_preset(data["preset"], f"{where}: preset")
    algorithms = _list(data, "algorithms", where, lambda x: x in ALGORITHMS, f"one of {', '.join(ALGORITHMS)}")
    for i, algorithm in enumerate(algorithms):
        _fast_path(task, algorithm, f"{where}: algorithms[{i}]")
    space = data["space"]
    if not isinstance(space, dict) or not space:
        raise SpecError(f"{where}: space: must map dotted preset fields to distributions, got {space!r}")
    dims = []
    for key, value in space.items():
        if not isinstance(key, str) or not _has_field(task.to_dict(), key):
            raise SpecError(f"{where}: space.{key}: not a field of preset {preset} (the fields are described in "
                            f"src/turtlebot3_dqn/presets/README.md)")
        dims.append(_dimension(key, value, lambda o: load_task(preset, o), where))
    samples = _int_at_least(data, "samples", 1, f"{where}: ")
    searcher = data.get("searcher", "random")
    if searcher not in SEARCHERS:
        raise SpecError(f"{where}: searcher: must be one of {', '.join(SEARCHERS)} (Tune's BasicVariantGenerator; "
                        f"a model-based searcher such as optuna is not installed), got {searcher!r}")
    search_seed = _int_at_least(data, "search_seed", 0, f"{where}: ", default=0)
    asha = data["asha"]
    if not isinstance(asha, dict):
        raise SpecError(f"{where}: asha: must be a mapping of {', '.join(ASHA_FIELDS)}, got {asha!r}")
    for k in asha:
        if k not in ASHA_FIELDS:
            raise SpecError(f"{where}: asha.{k}: unknown field (fields: {', '.join(ASHA_FIELDS)})")
    at = f"{where}: asha"
    for k in ("max_episodes", "grace_period", "reduction_factor"):
        if k not in asha:
            raise SpecError(f"{at}.{k}: missing")
    max_episodes = _int_at_least(asha, "max_episodes", 1, f"{at}.")
    grace = _int_at_least(asha, "grace_period", 1, f"{at}.")
    report_every = _int_at_least(asha, "report_every", 1, f"{at}.", default=grace)
    rf = asha["reduction_factor"]
    if not _number(rf) or rf <= 1:
        raise SpecError(f"{at}.reduction_factor: must be a number > 1, got {rf!r}")
    if grace > max_episodes:
        raise SpecError(f"{at}.grace_period: {grace} is past max_episodes {max_episodes}")
    for k, v in (("grace_period", grace), ("max_episodes", max_episodes)):
        if v % report_every:
            raise SpecError(f"{at}.{k}: {v} is not a multiple of report_every {report_every} (a rung must fall on a "
                            f"report)")
    seeds = data.get("seeds", DEFAULT_SEEDS)
    if not isinstance(seeds, dict):
        raise SpecError(f"{where}: seeds: must map {', '.join(STAGES)} to numbers of seeds, got {seeds!r}")
    for k in seeds:
        if k not in STAGES:
            raise SpecError(f"{where}: seeds.{k}: unknown stage (stages: {', '.join(STAGES)})")
    seeds = {s: _int_at_least(seeds, s, 1, f"{where}: seeds.", default=DEFAULT_SEEDS[s]) for s in STAGES}
    validation_goals = _int_at_least(data, "validation_goals", 1, f"{where}: ", default=DEFAULT_VALIDATION_GOALS)
    out = data.get("out", f"training/tune/{name}")
    if not isinstance(out, str) or not out:
        raise SpecError(f"{where}: out: must be a folder, got {out!r}")
    timeout = data.get("rung_timeout_minutes", 240)
    if not _number(timeout) or timeout <= 0:
        raise SpecError(f"{where}: rung_timeout_minutes: must be a number > 0, got {timeout!r}")
    if not isinstance(data.get("candidates") or [], list):
        raise SpecError(f"{where}: candidates: must be a list of {{preset, algorithm}}, got {data['candidates']!r}")
    candidates = tuple(_candidate(c, i, dims, where) for i, c in enumerate(data.get("candidates") or []))
    tuned = data.get("tuned", f"{Path(preset).stem}_tuned")
    if not isinstance(tuned, str) or not tuned or "/" in tuned or tuned.endswith((".yaml", ".yml")):
        raise SpecError(f"{where}: tuned: must be a preset name (no '/' or .yaml), got {tuned!r}")
    return TuneSpec(name, path, preset, tuple(algorithms), tuple(dims), samples, searcher, search_seed,
                    max_episodes, grace, float(rf), report_every, seeds, validation_goals, workspace_path(out),
                    float(timeout) * 60, tuned, candidates, extra_goals(data, where))
