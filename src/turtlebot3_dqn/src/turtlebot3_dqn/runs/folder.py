"""Writing a tb3_drl.py run folder (the format: run_format, described in the README, "Files on disk"); no rospy.

Every line already written stays valid when a run is interrupted: a step file is written as `<ep>.txt.part`
and renamed when its episode ends, then the episode's line is appended to episodes.txt and flushed.
A restarted run reads what is there, checks it was produced by the same model, goals and settings, and
continues after the last finished episode.
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from tb3_sim_bullet.atomicfile import atomic_write
from turtlebot3_dqn.guard import FolderLock, GuardError, describe, foreign_files, remove_owned
from turtlebot3_dqn.runs.format import (
    BAG_NAME,
    EPISODES_FILE,
    EPISODES_HEADER,
    FORMAT,
    IDENTITY_KEYS,
    OUTCOMES,
    RUN_JSON,
    STEP_SUFFIX,
    RunFormatError,
    episode_line,
    identity_diffs,
    numbered_episodes,
    parse_episode_line,
    read_text,
    run_json_text,
    step_file_episode,
    step_file_name,
    step_header,
    step_line,
    succeeded_for,
)

__all__ = ["BAG_NAME", "EPISODES_HEADER", "FORMAT", "IDENTITY_KEYS", "OUTCOMES", "EpisodeResult", "RunFolder",
           "RunFolderError", "StepWriter", "now_iso", "owns_run_file", "read_episodes", "sha256_of"]
_OWNED = re.compile(rf"({re.escape(EPISODES_FILE)}|{re.escape(RUN_JSON)}(\.tmp)?|\d+{re.escape(STEP_SUFFIX)}(\.part)?"
                    rf"|\.{re.escape(RUN_JSON)}\..*\.tmp|\.write_test|{re.escape(BAG_NAME)}(\.tmp)?)")


def owns_run_file(name: str) -> bool:
    """The names a run folder's writer creates (and `overwrite` may delete); everything else is the user's."""
    return bool(_OWNED.fullmatch(name))


class RunFolderError(RuntimeError):
    """A run folder that cannot be written, or that belongs to a different run."""


def sha256_of(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def now_iso() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


@dataclass(frozen=True)
class EpisodeResult:
    episode: int
    goal_x: float
    goal_y: float
    travel_time: float
    outcome: str

    @property
    def succeeded(self) -> bool:
        """A goal reached; in a wander episode (no goal: NaN goal_x) the step limit reached without a collision."""
        return succeeded_for(self.outcome, has_goal=not math.isnan(self.goal_x))

    def line(self) -> str:
        return episode_line(self.episode, self.goal_x, self.goal_y, self.travel_time, self.succeeded, self.outcome)

    @classmethod
    def parse(cls, text: str, where: str) -> EpisodeResult:
        """One line of episodes.txt (run_format's parser); RunFolderError naming `where`."""
        try:
            e = parse_episode_line(text, where)
        except RunFormatError as exc:
            raise RunFolderError(str(exc)) from None
        return cls(e.number, e.goal_x, e.goal_y, e.travel_time, e.outcome)


class StepWriter:
    """One episode's step file, `robot_x robot_y <obstacle xy ...> t` a line, renamed into place on close."""

    def __init__(self, folder: Path, episode: int, obstacle_labels: list[str]):
        self.final = folder / step_file_name(episode)
        self.part = folder / (step_file_name(episode) + ".part")
        self._f = open(self.part, "w")
        self._f.write(step_header(obstacle_labels) + "\n")
        self.n_obstacles = len(obstacle_labels)

    def add(self, robot_xy, obstacles_xy, t: float) -> None:
        if len(obstacles_xy) != self.n_obstacles:
            raise ValueError(f"{self.final}: {len(obstacles_xy)} obstacle positions, expected {self.n_obstacles}")
        self._f.write(step_line(robot_xy, obstacles_xy, t) + "\n")

    def close(self) -> None:
        self._f.flush()
        os.fsync(self._f.fileno())
        self._f.close()
        os.replace(self.part, self.final)

    def discard(self) -> None:
        self._f.close()
        self.part.unlink(missing_ok=True)


class RunFolder:
    """A run folder opened for writing; `done` holds the episodes already finished (for resume)."""

    def __init__(self, path: str | Path, meta: dict, overwrite: bool = False, keep=(),
                 overwrite_flag: str = "_overwrite:=true / --overwrite"):
        """Open `path` for this run: resume it if it holds the same run, start it if it is empty or new.

        Refused (RunFolderError, nothing touched): a folder another process writes (lock), a run with other
        settings, files but no run.json. `overwrite` deletes only the run format's files (owns_run_file), never
        the paths in `keep` (the goals file and model in use) nor anything else. `overwrite_flag`: how the
        refusals spell the overwrite option of the front end (tb3_drl.py's param or flag, evaluate's flag)."""
        self.path = Path(path)
        self.overwrite_flag = overwrite_flag
        self.meta: dict[str, Any] = dict(meta, format=FORMAT)
        self.removed: list[str] = []
        self._episodes: TextIO | None = None
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            probe = self.path / ".write_test"
            probe.write_text("")
            probe.unlink()
            self.lock = FolderLock(self.path, "run folder", meta.get("command") or None)
        except GuardError as e:
            raise RunFolderError(str(e)) from None
        except OSError as e:
            raise RunFolderError(f"cannot write to run folder {self.path}: {e.strerror or e}") from None
        try:
            self._open(overwrite, keep)
        except BaseException:
            self.lock.release()
            raise

    def _open(self, overwrite: bool, keep) -> None:
        self.done: list[EpisodeResult] = []
        run_json = self.path / RUN_JSON
        episodes = self.path / EPISODES_FILE
        if run_json.exists() and not overwrite:
            self._check_same_run(run_json)
            _drop_torn_last_line(episodes)
            self.done = read_episodes(episodes) if episodes.exists() else []
            self.meta["started"] = self._old.get("started", self.meta.get("started"))
            self.meta["resumed"] = self._old.get("resumed", 0) + 1
            if "bag" in self._old:
                self.meta["bag"] = self._old["bag"]
        elif overwrite:
            self.removed = remove_owned(self.path, owns_run_file, keep)
        else:
            present = foreign_files(self.path, lambda _n: False)
            if present:
                ours = [n for n in present if owns_run_file(n)]
                what = (f"run files ({describe(ours)}) but no run.json, so they cannot be checked or resumed"
                        if ours else f"files that are not a run ({describe(present)})")
                raise RunFolderError(f"{self.path} holds {what}; nothing was changed: use a new or empty out "
                                     f"folder, or overwrite ({self.overwrite_flag}), which deletes only "
                                     f"the run's own files (episodes.txt, <n>.txt, run.json, run.bag)")
        try:
            for part in self.path.glob(f"*{STEP_SUFFIX}.part"):
                part.unlink()  # a step file of an episode that never finished
            # step files beyond the last finished episode are stale (e.g. killed between rename and append)
            for f in self.path.glob(f"*{STEP_SUFFIX}"):
                ep = step_file_episode(f.name)
                if ep is not None and ep >= len(self.done):
                    f.unlink()
            self.meta["finished"] = None
            self._write_meta()
            if not episodes.exists() or not self.done:
                episodes.write_text(EPISODES_HEADER + "\n")
            self._episodes = open(episodes, "a")
        except OSError as e:
            raise RunFolderError(f"cannot write to run folder {self.path}: {e.strerror or e}") from None

    def _check_same_run(self, run_json: Path) -> None:
        try:
            self._old = json.loads(run_json.read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise RunFolderError(f"{run_json}: cannot read the existing run's description ({e}); "
                                 f"use a new folder or ask to overwrite") from None
        diffs = identity_diffs(self._old, self.meta)
        if diffs:
            details = "; ".join(f"{k}: existing {old!r} vs now {new!r}" for k, old, new in diffs)
            raise RunFolderError(f"{self.path} holds a run with different settings ({details}); "
                                 f"use another out folder or set overwrite ({self.overwrite_flag})")

    def write_meta(self) -> None:
        self._write_meta()

    def _write_meta(self) -> None:
        atomic_write(self.path / RUN_JSON, run_json_text(self.meta), fsync=False)

    def steps(self, episode: int) -> StepWriter:
        return StepWriter(self.path, episode, self.meta.get("obstacles", []))

    def finish_episode(self, result: EpisodeResult, steps: StepWriter) -> None:
        steps.close()
        assert self._episodes is not None  # opened by _open, which a RunFolder that exists has passed
        self._episodes.write(result.line() + "\n")
        self._episodes.flush()
        os.fsync(self._episodes.fileno())
        self.done.append(result)

    def mark_finished(self) -> None:
        """Record the finish time in run.json now (tb3_drl.py then publishes it and writes it into its bag before
        the folder is closed); close(finished=True) keeps it."""
        self.meta["finished"] = now_iso()
        self._write_meta()

    def close(self, finished: bool) -> None:
        try:
            if self._episodes is not None:
                self._episodes.close()
            if finished:
                self.meta["finished"] = self.meta.get("finished") or now_iso()
                self._write_meta()
        finally:
            self.lock.release()


def _drop_torn_last_line(path: Path) -> None:
    """A run killed while writing a line leaves it without its newline: that episode did not finish."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with open(path, "r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)


def read_episodes(path: Path) -> list[EpisodeResult]:
    """Finished episodes of a run folder (run_format's parser), checked to be numbered 0, 1, 2, ..."""
    try:
        episodes = numbered_episodes(read_text(path, EPISODES_FILE), path)
    except RunFormatError as exc:
        raise RunFolderError(str(exc)) from None
    out: list[EpisodeResult] = []
    for n, e in episodes:
        if e.number != len(out):
            raise RunFolderError(f"{path}:{n}: episode {e.number} out of order (expected {len(out)})")
        out.append(EpisodeResult(e.number, e.goal_x, e.goal_y, e.travel_time, e.outcome))
    return out
