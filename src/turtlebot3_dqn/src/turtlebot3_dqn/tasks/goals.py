"""Goal positions: the reference respawnGoal samplers (reference section 5), a goals-file parser and generator.

Samplers share one interface: `initial()` gives the first goal (no sampling), `next()` a new one; `state()` is
where a sampler stands in its sequence (plain values: a resumed training's checkpoint holds it) and `restore(state)`
puts it back there. They draw from a seeded `numpy.random.Generator`, so a seed fixes the whole goal sequence (the
reference used the unseeded `random` module).

Run `python -m turtlebot3_dqn.goals --count 99 --seed 0 --stage 1` to print a goals file.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from tb3_sim_bullet.paths import workspace_path
from turtlebot3_dqn.tasks.preset import Task, reference_task

FIRST_GOAL = (0.6, 0.0)  # the reference's first goal (tasks may set goals.first)
# Stages 1-3: centres of the axis-aligned exclusion squares (|dx| <= 0.4 and |dy| <= 0.4), the four cylinders'
# initial positions and the spawn point; applied in stage 1 too, as in the reference (quirk 15).
GRID_EXCLUSIONS = ((0.6, 0.6), (0.6, -0.6), (-0.6, 0.6), (-0.6, -0.6), (0.0, 0.0))
GRID_EXCLUSION_HALF = 0.4
GRID_STEPS = (-12, 13)  # x, y = k / 10 for k in -12..12
LAST_GOAL_MIN_SHIFT = 1.0  # the new goal must differ from the last by >= 1 m in x or in y

# Stage 4: the fixed list, drawn by index (reference section 5).
STAGE4_GOALS = ((0.6, 0.0), (1.9, -0.5), (0.5, -1.9), (0.2, 1.5), (-0.8, -0.9), (-1.0, 1.0), (-1.9, 1.1),
                (0.5, -1.5), (2.0, 1.5), (0.5, 1.8), (0.0, -1.0), (-0.1, 1.6), (-2.0, -0.8))


def _rng(seed_or_rng) -> np.random.Generator:
    if isinstance(seed_or_rng, np.random.Generator):
        return seed_or_rng
    return np.random.default_rng(seed_or_rng)


def _check_kind(state: dict, kind: str) -> None:
    if not isinstance(state, dict) or state.get("kind") != kind:
        got = state.get("kind") if isinstance(state, dict) else type(state).__name__
        raise ValueError(f"goal sampler state: kind {got!r}, expected {kind!r}")


def grid_goal_allowed(x: float, y: float, last: tuple[float, float]) -> bool:
    """The stage 1-3 acceptance test, with the reference's float arithmetic (limits inclusive)."""
    for cx, cy in GRID_EXCLUSIONS:
        if abs(x - cx) <= GRID_EXCLUSION_HALF and abs(y - cy) <= GRID_EXCLUSION_HALF:
            return False
    return not (abs(x - last[0]) < LAST_GOAL_MIN_SHIFT and abs(y - last[1]) < LAST_GOAL_MIN_SHIFT)


class _LastGoalSampler:
    """A sampler whose next goal depends on the last one: its seeded rng and that goal are its whole state."""

    kind = ""

    def __init__(self, seed=0, first=FIRST_GOAL):
        self.rng = _rng(seed)
        self.first = tuple(first)
        self.last = self.first

    def initial(self) -> tuple[float, float]:
        self.last = self.first
        return self.first

    def state(self) -> dict:
        return {"kind": self.kind, "rng": self.rng.bit_generator.state, "last": [float(v) for v in self.last]}

    def restore(self, state: dict) -> None:
        _check_kind(state, self.kind)
        self.rng.bit_generator.state = state["rng"]
        self.last = tuple(float(v) for v in state["last"])


class GridGoals(_LastGoalSampler):
    """Stages 1-3: x, y drawn independently from {-1.2, -1.1, ..., 1.2} until `grid_goal_allowed`."""

    kind = "grid"

    def next(self) -> tuple[float, float]:
        while True:
            x = int(self.rng.integers(*GRID_STEPS)) / 10.0
            y = int(self.rng.integers(*GRID_STEPS)) / 10.0
            if grid_goal_allowed(x, y, self.last):
                self.last = (x, y)
                return x, y


class ListGoals:
    """Stage 4: a uniform index into STAGE4_GOALS (or goals.train_file's list), redrawn while it equals the previous
    index (starts at 0: entry 0 is taken to be the first goal)."""

    def __init__(self, seed=0, goals=STAGE4_GOALS, first=FIRST_GOAL):
        self.rng = _rng(seed)
        self.goals = tuple(goals)
        self.first = tuple(first)
        self.last_index = 0

    def initial(self) -> tuple[float, float]:
        self.last_index = 0
        return self.first

    def next(self) -> tuple[float, float]:
        while True:
            index = int(self.rng.integers(0, len(self.goals)))
            if index != self.last_index:
                self.last_index = index
                return self.goals[index]

    def state(self) -> dict:
        return {"kind": "list", "rng": self.rng.bit_generator.state, "last_index": int(self.last_index)}

    def restore(self, state: dict) -> None:
        _check_kind(state, "list")
        self.rng.bit_generator.state = state["rng"]
        self.last_index = int(state["last_index"])


class GoalSequence:
    """Goals from a list (e.g. goals.txt) in order: initial() is the first, next() the following ones."""

    def __init__(self, goals):
        self.goals = [tuple(map(float, g)) for g in goals]
        if not self.goals:
            raise ValueError("GoalSequence needs at least one goal")
        self.index = 0

    def initial(self) -> tuple[float, float]:
        self.index = 0
        return self.goals[0]

    def next(self) -> tuple[float, float]:
        self.index += 1
        if self.index >= len(self.goals):
            raise IndexError(f"all {len(self.goals)} goals used")
        return self.goals[self.index]

    def state(self) -> dict:
        return {"kind": "sequence", "index": int(self.index)}

    def restore(self, state: dict) -> None:
        _check_kind(state, "sequence")
        self.index = int(state["index"])


class FreeGoals(_LastGoalSampler):
    """Goals anywhere in the world (goals.sampler `free`): drawn uniformly from the free space reachable from the
    spawn point, FREE_CLEARANCE from every shape at its initial pose, at least FREE_MIN_FROM_SPAWN from the spawn and
    FREE_MIN_SHIFT from the last goal, rounded to 3 decimals. Not a reference sampler: the tuned stage-4 preset's,
    so that a policy is not trained on 13 points alone."""

    kind = "free"

    def __init__(self, task: Task, seed=0, first=FIRST_GOAL):
        super().__init__(seed, first)
        self.space, self.start = free_space_of(task)

    def next(self) -> tuple[float, float]:
        while True:
            x, y = (round(float(v), 3) for v in self.space.sample(self.rng, 1)[0])
            if (math.hypot(x - self.start[0], y - self.start[1]) >= FREE_MIN_FROM_SPAWN
                    and math.hypot(x - self.last[0], y - self.last[1]) >= FREE_MIN_SHIFT):
                self.last = (x, y)
                return x, y


def make_sampler(task: Task, seed=0):
    """The training goal sampler of a task, seeded (a reference stage's: `make_sampler(reference_task(n))`)."""
    if task.goals.sampler == "list":
        return ListGoals(seed, goals=train_goals(task), first=task.goals.first)
    if task.goals.sampler == "free":
        return FreeGoals(task, seed, first=task.goals.first)
    return GridGoals(seed, first=task.goals.first)


def train_goals(task: Task) -> tuple:
    """The goals the list sampler draws from: goals.train_file (a goals file, relative to the workspace) or, when it
    is null, the reference stage-4 list."""
    if task.goals.train_file is None:
        return STAGE4_GOALS
    return tuple(load_goals(workspace_path(task.goals.train_file)))




class GoalsFileError(ValueError):
    pass


def load_goals(path) -> list[tuple[float, float]]:
    """Parse a goals file: `x y` a line (whitespace separated), `#` starts a comment, blank lines skipped."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise GoalsFileError(f"{path}: cannot read goals file: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise GoalsFileError(f"{path}: not a UTF-8 text file (byte {exc.start}); "
                             "a goals file is `x y` a line") from None
    goals = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        content = line.split("#", 1)[0].strip()
        if not content:
            continue
        fields = content.split()
        try:
            if len(fields) != 2:
                raise ValueError
            x, y = float(fields[0]), float(fields[1])
            if not (math.isfinite(x) and math.isfinite(y)):
                raise ValueError
        except ValueError:
            raise GoalsFileError(f"{path}:{lineno}: expected two finite numbers 'x y', got {line.strip()!r}") from None
        goals.append((x, y))
    if not goals:
        raise GoalsFileError(f"{path}: no goals in file")
    return goals


def generate_goals(n: int, seed: int, task: Task) -> list[tuple[float, float]]:
    """n goals from the task's training sampler seeded with `seed`, each a `next()` after the first goal."""
    sampler = make_sampler(task, seed)
    sampler.initial()
    return [sampler.next() for _ in range(int(n))]


FREE_CLEARANCE = 0.3  # m from any wall or obstacle (its initial pose): the Burger (0.105 m radius) stops short of
#                      a collision (0.13 m) with room to turn
FREE_MIN_FROM_SPAWN = 0.5  # m: a goal is a drive, not the start
FREE_MIN_FROM_TRAIN = 0.4  # m (twice the goal range) from every training goal: a point the training never asked for
FREE_MIN_SHIFT = 1.0  # m between consecutive goals of the free sampler (the grid's LAST_GOAL_MIN_SHIFT, as a distance)


def free_space_of(task: Task, clearance: float = FREE_CLEARANCE):
    """(FreeSpace, spawn point) of the task's world: the cells `clearance` from every shape, reachable from spawn."""
    from tb3_sim_bullet.free_space import FreeSpace  # here, not at the top: scipy, for the free-space goals only
    from tb3_sim_bullet.world import load_world
    world = load_world(task.world)
    start = (world.robot.x, world.robot.y)
    return FreeSpace(world.geometry(), start=start, clearance=clearance), start


def free_space_goals(n: int, seed: int, task: Task, clearance: float = FREE_CLEARANCE,
                     min_from_spawn: float = FREE_MIN_FROM_SPAWN,
                     min_from_train: float = FREE_MIN_FROM_TRAIN) -> list[tuple[float, float]]:
    """n goals drawn uniformly (numpy's default_rng(seed)) from the free space of the task's world reachable from
    the spawn point (tb3_sim_bullet.free_space, cells `clearance` from every shape), rejecting points nearer than
    `min_from_spawn` to the spawn or `min_from_train` to a goal of the task's training list (a list sampler's; the
    grid sampler has no fixed points), rounded to 3 decimals as a goals file keeps them."""
    space, start = free_space_of(task, clearance)
    fixed = np.array(train_goals(task) if task.goals.sampler == "list" else [], dtype=np.float64).reshape(-1, 2)
    rng = np.random.default_rng(int(seed))
    goals: list[tuple[float, float]] = []
    while len(goals) < n:
        x, y = (round(float(v), 3) for v in space.sample(rng, 1)[0])
        if math.hypot(x - start[0], y - start[1]) < min_from_spawn:
            continue
        if len(fixed) and np.min(np.hypot(fixed[:, 0] - x, fixed[:, 1] - y)) < min_from_train:
            continue
        goals.append((x, y))
    return goals


def format_goals(goals, header: str = "") -> str:
    lines = [f"# {h}" for h in header.splitlines()] + ["# x y"]
    lines += [f"{x:.3f} {y:.3f}" for x, y in goals]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Print goals drawn by the reference respawn sampler of a stage.")
    parser.add_argument("--count", type=int, default=99)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--stage", type=int, default=1)
    parser.add_argument("--train-file", default="", help="draw with the list sampler from this goals file (relative "
                                                         "to the workspace), as goals.train_file; --stage is unused")
    parser.add_argument("--free-space", action="store_true",
                        help=f"draw uniformly from the stage world's free space reachable from the spawn point, "
                             f"{FREE_CLEARANCE} m from every obstacle, at least {FREE_MIN_FROM_SPAWN} m from the "
                             f"spawn and {FREE_MIN_FROM_TRAIN} m from every training goal (goals never trained on)")
    args = parser.parse_args(argv)
    if args.free_space:
        goals = free_space_goals(args.count, args.seed, reference_task(args.stage))
        what = (f"free space of stage {args.stage} (clearance {FREE_CLEARANCE} m, >= {FREE_MIN_FROM_SPAWN} m from the "
                f"spawn, >= {FREE_MIN_FROM_TRAIN} m from the training goals; numpy default_rng)")
    elif args.train_file:
        sampler = ListGoals(args.seed, goals=load_goals(workspace_path(args.train_file)))
        sampler.initial()
        goals = [sampler.next() for _ in range(args.count)]
        what = f"list sampler over {args.train_file}"
    else:
        goals = generate_goals(args.count, args.seed, reference_task(args.stage))
        what = f"reference stage-{args.stage} sampler"
    command = "python -m turtlebot3_dqn.goals " + " ".join(sys.argv[1:] if argv is None else argv)
    sys.stdout.write(format_goals(goals, f"{args.count} goals, {what}, seed {args.seed}\nmade by: {command.strip()}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
