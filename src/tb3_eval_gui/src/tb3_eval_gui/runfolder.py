"""Reader for run folders written by tb3_drl.py: `episodes.txt`, `<episode>.txt` step files and `run.json`.

Format (docs/design.md, "Run folders"):
- `episodes.txt`: `# episode goal_x goal_y travel_time succeeded outcome`, then one line per episode. The five-column
  form of seed 000 (no outcome) is accepted; its outcome is `goal` if succeeded else `collision` (the paper's reading).
- `<episode>.txt`: `# robot_x robot_y <label>_x <label>_y ... t`, one line per step. Without `t` the times are unknown.
- `run.json`: label, model, stage, settings, `obstacles` (labels in step-file order), `world` (geometry for drawing).
`#` lines and blank lines are skipped anywhere; a missing trailing newline is fine. Every problem raises
`RunFormatError` naming the file and, where there is one, the line, with one exception: a malformed LAST line of
episodes.txt without its newline is a line torn by a killed writer (the writer itself drops it on resume), so it is
left out with a warning. The files are only read, never changed.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

FORMAT = "tb3_run/1"
OUTCOMES = ("goal", "collision", "timeout")
_BOOLS = {"true": True, "false": False, "1": True, "0": False}


class RunFormatError(ValueError):
    """A run folder or one of its files is missing or malformed; `path` and `line` say where."""

    def __init__(self, path, message: str, line: int | None = None):
        self.path = str(path)
        self.line = line
        self.reason = message
        where = f"{self.path}:{line}" if line is not None else self.path
        super().__init__(f"{where}: {message}")


@dataclass(frozen=True)
class Episode:
    """One line of episodes.txt."""
    number: int
    goal_x: float
    goal_y: float
    travel_time: float
    succeeded: bool
    outcome: str


@dataclass
class Steps:
    """The steps of one episode: robot (N, 2), obstacles (N, K, 2), t (N,) or None when the file has no times."""
    robot: np.ndarray
    obstacles: np.ndarray
    t: np.ndarray | None
    labels: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.robot)


@dataclass
class Run:
    """A run folder: its episodes (file order), run.json contents, and step files read on demand (cached)."""
    path: Path
    label: str
    info: dict
    episodes: list[Episode]
    obstacle_labels: tuple[str, ...] | None
    warnings: list[str] = field(default_factory=list)
    _steps: dict = field(default_factory=dict, repr=False)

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
        return self.path / f"{number}.txt"

    def steps(self, number: int) -> Steps:
        """The steps of episode `number` (RunFormatError if its file is missing or malformed)."""
        if number not in self._steps:
            self._steps[number] = read_steps(self.step_file(number), self.obstacle_labels)
        return self._steps[number]


def _data_lines(text: str):
    """(line number, stripped text) of the non-blank lines, and the first `#` line before any data (the header)."""
    header = None
    rows = []
    for lineno, raw in enumerate(text.splitlines(), 1):
        s = raw.strip()
        if not s:
            continue
        if s[0] == "#":
            if header is None and not rows:
                header = (lineno, s[1:].split())
            continue
        rows.append((lineno, s))
    return header, rows


def _read_text(path: Path, what: str) -> str:
    if not path.exists():
        raise RunFormatError(path, f"missing {what}")
    if not path.is_file():
        raise RunFormatError(path, f"{what} is not a file")
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RunFormatError(path, f"cannot read {what}: {exc}") from None


def read_episodes(path, warnings: list[str] | None = None) -> list[Episode]:
    """Parse episodes.txt (6 columns, or seed 000's 5). A torn last line (malformed, no final newline) is left out
    and described in `warnings` (an error when `warnings` is None)."""
    path = Path(path)
    text = _read_text(path, "episodes.txt")
    _, rows = _data_lines(text)
    episodes, seen = [], {}
    torn = (warnings is not None and bool(rows) and not text.endswith(("\n", "\r"))
            and rows[-1][0] == len(text.splitlines()))
    for i, (lineno, s) in enumerate(rows):
        if torn and i == len(rows) - 1:
            try:
                episodes.append(_episode(path, lineno, s, seen))
            except RunFormatError as exc:
                warnings.append(f"{path}:{lineno}: torn last line left out ({exc.reason}); a killed run stops "
                                f"mid-line and tb3_drl.py drops that line when it resumes")
            continue
        episodes.append(_episode(path, lineno, s, seen))
    return episodes


def _episode(path: Path, lineno: int, s: str, seen: dict) -> Episode:
    """One data line of episodes.txt; `seen` maps episode numbers to their line (updated)."""
    f = s.split()
    if len(f) not in (5, 6):
        raise RunFormatError(path, f"expected 6 fields 'episode goal_x goal_y travel_time succeeded outcome', "
                                   f"got {len(f)}: {s!r}", lineno)
    try:
        number = int(f[0])
    except ValueError:
        raise RunFormatError(path, f"episode number {f[0]!r} is not an integer", lineno) from None
    if number < 0:
        raise RunFormatError(path, f"episode number {number} is negative", lineno)
    vals = []
    for name, tok in zip(("goal_x", "goal_y", "travel_time"), f[1:4]):
        try:
            v = float(tok)
        except ValueError:
            raise RunFormatError(path, f"{name} {tok!r} is not a number", lineno) from None
        if not math.isfinite(v):
            raise RunFormatError(path, f"{name} {tok!r} is not finite", lineno)
        vals.append(v)
    ok = _BOOLS.get(f[4].lower())
    if ok is None:
        raise RunFormatError(path, f"succeeded {f[4]!r} is not True or False", lineno)
    if len(f) == 6:
        outcome = f[5].lower()
        if outcome not in OUTCOMES:
            raise RunFormatError(path, f"outcome {f[5]!r} is not one of {', '.join(OUTCOMES)}", lineno)
        if ok != (outcome == "goal"):
            raise RunFormatError(path, f"succeeded={f[4]} contradicts outcome={f[5]}", lineno)
    else:
        outcome = "goal" if ok else "collision"
    if number in seen:
        raise RunFormatError(path, f"episode {number} repeated (first on line {seen[number]})", lineno)
    seen[number] = lineno
    return Episode(number, vals[0], vals[1], vals[2], ok, outcome)


def _columns(path: Path, header, ncols: int, labels) -> tuple[tuple[str, ...], bool]:
    """Obstacle labels and whether the last column is t, from the header, else run.json labels, else parity."""
    if header is not None and header[1][:1] == ["robot_x"]:
        hline, names = header
        if len(names) != ncols:
            raise RunFormatError(path, f"header names {len(names)} columns but the data lines have {ncols}", hline)
        has_t = names[-1] == "t"
        obs = names[2:-1] if has_t else names[2:]
        if len(obs) % 2:
            raise RunFormatError(path, f"header {' '.join(names)!r}: obstacle columns must come in x y pairs", hline)
        return tuple(n[:-2] if n.endswith("_x") else n for n in obs[0::2]), has_t
    if labels is not None:
        k = len(labels)
        if ncols == 2 + 2 * k + 1:
            return tuple(labels), True
        if ncols == 2 + 2 * k:
            return tuple(labels), False
        raise RunFormatError(path, f"{ncols} columns do not fit robot x y, {k} obstacles and t")
    has_t = ncols % 2 == 1
    k = (ncols - 2 - int(has_t)) // 2
    return tuple(f"obstacle_{i + 1}" for i in range(k)), has_t


def _find_bad_line(path: Path, rows, ncols: int):
    for lineno, s in rows:
        f = s.split()
        if len(f) != ncols:
            raise RunFormatError(path, f"expected {ncols} numbers, got {len(f)}: {s!r}", lineno)
        for tok in f:
            try:
                v = float(tok)
            except ValueError:
                raise RunFormatError(path, f"{tok!r} is not a number", lineno) from None
            if not math.isfinite(v):
                raise RunFormatError(path, f"{tok!r} is not finite", lineno)
    raise RunFormatError(path, "malformed step file")  # not reached


def read_steps(path, labels=None) -> Steps:
    """Parse one step file; `labels` (from run.json) is used when the file has no header."""
    path = Path(path)
    header, rows = _data_lines(_read_text(path, "step file"))
    if not rows:
        k = len(labels) if labels is not None else 0
        if header is not None and header[1][:1] == ["robot_x"]:
            k = max(0, (len(header[1]) - 2 - int(header[1][-1] == "t")) // 2)
        return Steps(np.zeros((0, 2)), np.zeros((0, k, 2)), np.zeros(0), tuple(labels or ()))
    ncols = len(rows[0][1].split())
    if ncols < 2:
        raise RunFormatError(path, f"expected at least robot_x robot_y, got {ncols} field(s)", rows[0][0])
    obs_labels, has_t = _columns(path, header, ncols, labels)
    tokens = " ".join(s for _, s in rows).split()
    try:
        data = np.array(tokens, dtype=float)
    except ValueError:
        _find_bad_line(path, rows, ncols)
    if data.size != ncols * len(rows) or not np.all(np.isfinite(data)):
        _find_bad_line(path, rows, ncols)
    data = data.reshape(len(rows), ncols)
    k = len(obs_labels)
    t = data[:, -1].copy() if has_t else None
    return Steps(data[:, :2].copy(), data[:, 2:2 + 2 * k].reshape(len(rows), k, 2), t, obs_labels)


def read_run_json(path) -> dict:
    path = Path(path)
    text = _read_text(path, "run.json")
    try:
        info = json.loads(text)
    except json.JSONDecodeError as exc:
        raise RunFormatError(path, f"not valid JSON: {exc.msg}", exc.lineno) from None
    if not isinstance(info, dict):
        raise RunFormatError(path, "run.json must hold a JSON object", 1)
    return info


def is_run_folder(path) -> bool:
    p = Path(path)
    return p.is_dir() and (p / "episodes.txt").is_file()


def read_run(path) -> Run:
    """Open a run folder. A folder without episodes.txt is not a run; run.json is optional (warned when missing)."""
    path = Path(path).expanduser()
    if not path.exists():
        raise RunFormatError(path, "no such run folder")
    if not path.is_dir():
        raise RunFormatError(path, "not a run folder (not a directory)")
    warnings = []
    if not (path / "episodes.txt").exists():
        if (path / "run.json").exists():
            raise RunFormatError(path / "episodes.txt", "missing episodes.txt (run.json is there: a run that "
                                                        "has not finished its first episode?)")
        raise RunFormatError(path, "not a run folder: no episodes.txt (expected episodes.txt, run.json and "
                                   "0.txt, 1.txt, ... as written by tb3_drl.py)")
    info = {}
    if (path / "run.json").exists():
        info = read_run_json(path / "run.json")
        fmt = info.get("format")
        if fmt is not None and not str(fmt).startswith("tb3_run/"):
            warnings.append(f"{path / 'run.json'}: unknown format {fmt!r} (expected {FORMAT})")
    else:
        warnings.append(f"{path}: no run.json, so no label, stage or world geometry")
    episodes = read_episodes(path / "episodes.txt", warnings)
    if not episodes:
        warnings.append(f"{path / 'episodes.txt'}: no episodes (empty run)")
    labels = info.get("obstacles")
    if labels is not None and not (isinstance(labels, list) and all(isinstance(x, str) for x in labels)):
        raise RunFormatError(path / "run.json", "'obstacles' must be a list of labels")
    label = info.get("label") or path.name
    return Run(path, str(label), info, episodes, tuple(labels) if labels is not None else None, warnings)
