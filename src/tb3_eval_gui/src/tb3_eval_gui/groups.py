"""Groups of runs (one per training seed of an algorithm) from the command line or the window.

A group is given as
- `NAME=RUN,RUN,...`: the named group of those run folders (in that order);
- a folder that is not itself a run but holds run folders: the group named after the folder, its runs in natural
  order of their names (`s2` before `s10`);
- a run folder: a group of one, named after the run's label (how plain runs worked before groups).
A string that is an existing path is always read as a path, so a folder name holding `=` still works.

Each run's training seed is `model.seed` (or `model.training_seed`) of its run.json when present; the comparison
pairs runs by that seed when every run of both groups records one, else by their order in the group.
"""
from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .analysis import Model, measure, read_runs, unique_labels
from .run_reader import is_run_folder


@dataclass(frozen=True)
class GroupSpec:
    name: str | None  # None: a plain run folder, named after its label once read
    paths: tuple[Path, ...]


@dataclass
class Group:
    name: str
    models: list[Model]
    seeds: list[int | None]
    warnings: list[str] = field(default_factory=list)


def _natural(p: Path):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", p.name)]


def parse_spec(arg: str) -> GroupSpec:
    """One command-line word as a group (ValueError naming the word when it is malformed)."""
    path = Path(arg).expanduser()
    if path.exists() or "=" not in arg:
        if path.is_dir() and not is_run_folder(path):
            subs = sorted((d for d in path.iterdir() if is_run_folder(d)), key=_natural)
            if subs:
                return GroupSpec(path.name or str(path), tuple(subs))
        return GroupSpec(None, (path,))
    name, _, rest = arg.partition("=")
    name = name.strip()
    paths = [Path(p).expanduser() for p in rest.split(",") if p.strip()]
    if not name:
        raise ValueError(f"group {arg!r}: no name before '=' (expected NAME=RUN,RUN,...)")
    if not paths:
        raise ValueError(f"group {arg!r}: no run folders after '=' (expected {name}=RUN,RUN,...)")
    return GroupSpec(name, tuple(paths))


def parse_specs(args) -> list[GroupSpec]:
    return [parse_spec(str(a)) for a in args]


def training_seed(info: dict) -> int | None:
    """The training seed recorded in run.json's model block, if any."""
    model = info.get("model")
    if not isinstance(model, dict):
        return None
    for key in ("seed", "training_seed"):
        v = model.get(key)
        if isinstance(v, int) and not isinstance(v, bool):
            return v
    return None


def load_groups(specs, taken: Sequence[str] = ()) -> tuple[list[Group], list[str]]:
    """Read and measure every group's runs; returns the groups with at least one run and one error message per run
    that could not be read. Group names are made unique (also against `taken`, the names already open)."""
    groups, errors = [], []
    for spec in specs:
        runs, errs = read_runs(spec.paths)
        errors += [f"group {spec.name}: {e}" if spec.name else e for e in errs]
        if not runs:
            continue
        name = spec.name or runs[0].label
        seeds = [training_seed(r.info) for r in runs]
        if len(runs) == 1 and spec.name is None:
            labels = [name]
        elif all(s is not None for s in seeds) and len(set(seeds)) == len(seeds):
            labels = [f"{name} seed {s}" for s in seeds]
        else:
            labels = [f"{name} run {i + 1}" for i in range(len(runs))]
        groups.append(Group(name, [measure(r, lab) for r, lab in zip(runs, labels)], seeds))
    names = unique_labels(list(taken) + [g.name for g in groups])[len(taken):]
    for g, n in zip(groups, names):
        if n != g.name:
            g.models = [_relabel(m, g.name, n) for m in g.models]
            g.name = n
        g.warnings = goal_list_warnings(g.name, [m.run for m in g.models])
    return groups, errors


def _goals_of(run) -> tuple:
    """What a run's episodes ran: its goals in order (to 1 mm), or for a wander run its number of episodes."""
    if run.is_wander:
        return ("wander", len(run.episodes))
    return tuple(f"{e.goal_x:.3f} {e.goal_y:.3f}" for e in run.episodes)


def goal_list_warnings(name: str, runs) -> list[str]:
    """A warning when the runs of one group ran different goals (another goals file, another number of goals, an
    unfinished run): the group's totals pool their episodes as if they were runs of one test. Names the runs."""
    kinds: dict[tuple, list] = {}
    for r in runs:
        kinds.setdefault(_goals_of(r), []).append(r)
    if len(kinds) < 2:
        return []
    parts = []
    for i, (goals, members) in enumerate(kinds.items()):
        n = goals[1] if goals[:1] == ("wander",) else len(goals)
        info = members[0].info.get("goals") if isinstance(members[0].info.get("goals"), dict) else {}
        source = f" of {Path(info['path']).name}" if isinstance(info.get("path"), str) else ""
        what = f"{n} {'episodes' if goals[:1] == ('wander',) else 'goals'}{source}"
        if any(len(g) == len(goals) and g != goals for g in list(kinds)[:i]):
            what += " (other goals)"
        parts.append(f"{what}: {', '.join(str(m.path) for m in members)}")
    total = sum(len(r.episodes) for r in runs)
    return [f"group {name}: its runs ran different goals ({'; '.join(parts)}); the group's statistics pool them "
            f"({total} episodes): group runs of the same goals file"]


def _relabel(m: Model, old: str, new: str) -> Model:
    m.label = new + m.label[len(old):] if m.label.startswith(old) else m.label
    return m
