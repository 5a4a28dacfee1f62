"""Reader for run folders written by tb3_drl.py: `episodes.txt`, `<episode>.txt` step files and `run.json`.

The format itself (names, columns, the parsers of each file) is turtlebot3_dqn.runs.format, shared with the writers;
this module opens folders. Every problem raises `RunFormatError` naming the file and, where there is one, the line,
with one exception: a malformed LAST line of episodes.txt without its newline is a line torn by a killed writer (the
writer itself drops it on resume), so it is left out with a warning. The files are only read, never changed.

`Run.objective` is "goal" or "wander" (seed 003: no goal, episodes end by collision or timeout): run.json's
`task.objective`, or, without one, "wander" when every episode has the goal `nan nan`. `Run.robot` is the robot model
run.json names (`settings.robot`), None when it names none.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from turtlebot3_dqn.runs.format import (
    EPISODES_FILE,
    FORMAT,
    OUTCOMES,
    RUN_JSON,
    Episode,
    RunFormatError,
    Steps,
    is_known_format,
    parse_episodes,
    parse_run_json,
    parse_steps,
    read_text,
    run_objective,
    run_robot,
    step_file_name,
)

__all__ = ["FORMAT", "OUTCOMES", "Episode", "Run", "RunFormatError", "Steps", "is_run_folder", "read_episodes",
           "read_run", "read_run_json", "read_steps"]


@dataclass
class Run:
    """A run folder: its episodes (file order), run.json contents, and step files read on demand (cached)."""
    path: Path
    label: str
    info: dict
    episodes: list[Episode]
    obstacle_labels: tuple[str, ...] | None
    warnings: list[str] = field(default_factory=list)
    objective: str = "goal"  # "goal" or "wander"
    _steps: dict = field(default_factory=dict, repr=False)

    @property
    def is_wander(self) -> bool:
        return self.objective == "wander"

    @property
    def robot(self) -> str | None:
        return run_robot(self.info)

    @property
    def world(self) -> dict | None:
        w = self.info.get("world")
        return w if isinstance(w, dict) else None

    @property
    def stage(self):
        return self.info.get("stage")

    def episode(self, number: int) -> Episode | None:
        for ep in self.episodes:
            if ep.number == number:
                return ep
        return None

    def step_file(self, number: int) -> Path:
        return self.path / step_file_name(number)

    def steps(self, number: int) -> Steps:
        """The steps of episode `number` (RunFormatError if its file is missing or malformed)."""
        if number not in self._steps:
            self._steps[number] = read_steps(self.step_file(number), self.obstacle_labels)
        return self._steps[number]


def read_episodes(path, warnings: list[str] | None = None) -> list[Episode]:
    """Parse episodes.txt (6 columns, or seed 000's 5). A torn last line (malformed, no final newline) is left out
    and described in `warnings` (an error when `warnings` is None)."""
    path = Path(path)
    return parse_episodes(read_text(path, EPISODES_FILE), path, warnings)


def read_steps(path, labels=None) -> Steps:
    """Parse one step file; `labels` (from run.json) is used when the file has no header."""
    path = Path(path)
    return parse_steps(read_text(path, "step file"), path, labels)


def read_run_json(path) -> dict:
    path = Path(path)
    return parse_run_json(read_text(path, RUN_JSON), path)


def is_run_folder(path) -> bool:
    p = Path(path)
    return p.is_dir() and (p / EPISODES_FILE).is_file()


def read_run(path) -> Run:
    """Open a run folder. A folder without episodes.txt is not a run; run.json is optional (warned when missing)."""
    path = Path(path).expanduser()
    if not path.exists():
        raise RunFormatError(path, "no such run folder")
    if not path.is_dir():
        raise RunFormatError(path, "not a run folder (not a directory)")
    warnings = []
    if not (path / EPISODES_FILE).exists():
        if (path / RUN_JSON).exists():
            raise RunFormatError(path / EPISODES_FILE, "missing episodes.txt (run.json is there: a run that "
                                                       "has not finished its first episode?)")
        raise RunFormatError(path, "not a run folder: no episodes.txt (expected episodes.txt, run.json and "
                                   "0.txt, 1.txt, ... as written by tb3_drl.py)")
    info = {}
    if (path / RUN_JSON).exists():
        info = read_run_json(path / RUN_JSON)
        fmt = info.get("format")
        if fmt is not None and not is_known_format(fmt):
            warnings.append(f"{path / RUN_JSON}: unknown format {fmt!r} (expected {FORMAT})")
    else:
        warnings.append(f"{path}: no run.json, so no label, stage or world geometry")
    episodes = read_episodes(path / EPISODES_FILE, warnings)
    if not episodes:
        warnings.append(f"{path / EPISODES_FILE}: no episodes (empty run)")
    labels = info.get("obstacles")
    if labels is not None and not (isinstance(labels, list) and all(isinstance(x, str) for x in labels)):
        raise RunFormatError(path / RUN_JSON, "'obstacles' must be a list of labels")
    label = info.get("label") or path.name
    objective = _objective(path, info, episodes, warnings)
    return Run(path, str(label), info, episodes, tuple(labels) if labels is not None else None, warnings, objective)


def _objective(path: Path, info: dict, episodes: list[Episode], warnings: list[str]) -> str:
    """run.json's task.objective (or, when it gives none, "wander" if no episode has a goal); a warning for
    episodes that do not fit it."""
    if isinstance(info.get("task"), dict) and "objective" in info["task"]:
        objective = run_objective(info, path / RUN_JSON)
    else:
        objective = "wander" if episodes and not any(e.has_goal for e in episodes) else "goal"
    odd = [e.number for e in episodes if e.has_goal == (objective == "wander")]
    if odd:
        what = "have a goal" if objective == "wander" else "have no goal (nan nan)"
        shown = ", ".join(map(str, odd[:5])) + (", ..." if len(odd) > 5 else "")
        warnings.append(f"{path / EPISODES_FILE}: a {objective} run, but {len(odd)} episode(s) {what}: {shown}")
    return objective
