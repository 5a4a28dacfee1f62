"""The training episode loop of the reference nodes (reference 6.3), shared by the ROS nodes and `train.py`.

    agent, start = make_agent(cfg)                 # fresh, or resumed from cfg.resume (weights, epsilon, episode)
    result = train(env, agent, cfg, start)         # env: env_core.Env over any backend

Per episode: reset; per step: epsilon-greedy action, env.step, remember, one minibatch update, until the episode
ends (a collision, a goal when the task ends episodes there, or the task's step limit: 501 steps in the reference
stages, 502 in stage 2), global_step += 1 except on the last step; at the end: target copy and epsilon decay, one
CSV row, one progress line, a checkpoint every `save_every` episodes and after the last one.

Files in `save_dir`: `training.csv` (columns CSV_COLUMNS), `<preset>_<episode>.{pt,json}` and
`<preset>_latest.{pt,json}` (see checkpoint.py; `stage_N_...` for the reference stages). Episodes are numbered from 1; a resumed run continues at the
checkpoint's episode + 1 and keeps the CSV rows before it.

A save dir that already holds a training is refused unless the run resumes (`resume`) or replaces it
(`overwrite`, which deletes only those files); the dir is locked while a training writes it (guard.FolderLock).
SIGINT / SIGTERM stop at once and save the last finished episode (`TrainResult.signum`); a failed write (full disk,
file-size limit) or a lost simulator ends with the last complete state on disk and `TrainingFault` (one line).
"""
from __future__ import annotations

import contextlib
import csv
import io
import os
import re
import socket
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tb3_sim_bullet.atomicfile import atomic_write

from turtlebot3_dqn.learning.agent import Agent, check_algorithm
from turtlebot3_dqn.learning.checkpoint import CheckpointError, check_writable, checkpoint_paths, load_checkpoint, save_checkpoint
from turtlebot3_dqn.envs.engine import Shutdown
from turtlebot3_dqn.learning.fast_agent import FastAgent
from turtlebot3_dqn.guard import FolderLock, GuardError, Interrupts, describe, raised_by_interrupt, remove_owned
from turtlebot3_dqn.tasks.preset import Task, TaskError, load_task

CSV_NAME = "training.csv"
CSV_COLUMNS = ("episode", "score", "max_q", "epsilon", "steps", "goals", "outcome", "sim_seconds", "wall_seconds")


def _opt(default, help_: str):
    return field(default=default, metadata={"help": help_})


@dataclass
class TrainConfig:
    """A training's settings; the defaults and help texts here are the ones train.py and the ROS nodes show."""
    task: object = _opt("stage_1", "task preset name or .yaml path (stage_1..stage_4 are the reference stages)")
    algorithm: str = _opt("d3qn", "dqn, d2qn, d3qn or dueling_dqn")
    episodes: int = _opt(3000, "number of the last episode")
    seed: int = _opt(0, "seeds the agent, the goal sampler and the lidar noise")
    save_dir: str = _opt("save_model", "checkpoints and training.csv go here")
    save_every: int = _opt(10, "checkpoint every N episodes (and after the last; 0: only after the last)")
    resume: str | None = _opt(None, "checkpoint (.pt/.json/stem) to continue from: weights, epsilon, episode")
    stop_at_success: float | None = _opt(None, "stop once goals / goal attempts over the last success_window "
                                               "episodes >= RATE")
    success_window: int = _opt(100, "episodes in the goal-rate window")
    plateau: int | None = _opt(None, "stop when, after epsilon decayed, that goal rate has not improved by 0.01 "
                                     "for N episodes")
    command: str = ""  # recorded in every checkpoint
    overwrite: bool = _opt(False, "replace a training already in the save dir (deletes only its own files)")
    tensorboard: bool = _opt(True, "also write TensorBoard event files beside training.csv")
    fast: bool = _opt(False, "fast update (batched_q: hand-written gradients, 2.3x env steps/s on stage 1, "
                             "bench/bench_train_throughput.py); the same update "
                             "rule, but not bit-identical to the default; recorded in the checkpoint's JSON")

    def resolved_task(self) -> Task:
        try:
            return load_task(self.task)
        except TaskError as e:
            raise CheckpointError(str(e)) from None


class TrainingFault(RuntimeError):
    """Training stopped by a fault (write error, lost simulator); the message says what was kept."""


def owns_training_file(name: str, prefix: str = r"stage_\d+") -> bool:
    """The names a training of checkpoint prefix `prefix` (a regex) writes in its save dir (and `overwrite` may
    delete); anything else is the user's."""
    return bool(re.fullmatch(rf"training\.csv|\.training\.csv\..*\.tmp|{prefix}_(\d+|latest)\.(pt|json)|"
                             rf"\.{prefix}_(\d+|latest)\.(pt|json)\..*\.tmp|\.probe-.*|"
                             rf"events\.out\.tfevents\.[^/]*", name))


class EventLog:
    """TensorBoard event files beside training.csv: per episode the total reward, goals, average max Q, epsilon, steps,
    env steps per second and the last loss. Written synchronously (tensorboard's record writer, no thread), and best
    effort: without the tensorboard package, or when a write fails (a full disk), it says so once and stops; the CSV
    and the checkpoints are the training's record. A resumed training marks its first episode, so TensorBoard drops
    the later steps of the earlier files."""

    TAGS = {"score": "reward/total", "goals": "episode/goals", "max_q": "q/average_max", "epsilon": "exploration/epsilon",
            "steps": "episode/steps", "steps_per_s": "speed/env_steps_per_s", "loss": "learning/last_loss"}

    def __init__(self, save_dir: Path, first_episode: int, log):
        self.log, self._file, self._writer = log, None, None
        try:
            from tensorboard.compat.proto.event_pb2 import Event, SessionLog
            from tensorboard.compat.proto.summary_pb2 import Summary
            from tensorboard.summary.writer.record_writer import RecordWriter
        except ImportError as exc:
            log(f"warning: no TensorBoard event files ({exc}); pip install tensorboard")
            return
        self._Event, self._Summary = Event, Summary
        name = f"events.out.tfevents.{int(time.time())}.{socket.gethostname()}.{os.getpid()}.0"
        try:
            self._file = open(save_dir / name, "ab")
            self._writer = RecordWriter(self._file)
            self._put(Event(wall_time=time.time(), file_version="brain.Event:2"))
            if first_episode > 1:  # what SummaryWriter(purge_step=...) writes
                self._put(Event(wall_time=time.time(), step=first_episode,
                                session_log=SessionLog(status=SessionLog.START)))
        except OSError as exc:
            self._fail(exc)

    def _put(self, event) -> None:
        self._writer.write(event.SerializeToString())
        self._writer.flush()

    def _fail(self, exc: OSError) -> None:
        self.log(f"warning: TensorBoard event files stopped: {exc.strerror or exc}")
        self.close()

    def write(self, episode: int, values: dict) -> None:
        if self._writer is None:
            return
        summary = self._Summary(value=[self._Summary.Value(tag=tag, simple_value=float(values[key]))
                                       for key, tag in self.TAGS.items() if values.get(key) is not None])
        try:
            self._put(self._Event(wall_time=time.time(), step=episode, summary=summary))
        except OSError as exc:
            self._fail(exc)

    def close(self) -> None:
        f, self._file, self._writer = self._file, None, None
        if f is not None:
            try:
                f.close()
            except OSError:
                pass


def check_config(cfg: TrainConfig, first_episode: int = 1) -> None:
    """Values the loop cannot work with, refused by flag name before any file is touched (ValueError)."""
    if cfg.episodes < first_episode:
        raise ValueError(f"--episodes {cfg.episodes}: nothing to train" + (
            f" (the checkpoint is at episode {first_episode - 1}; --episodes is the number of the last episode)"
            if first_episode > 1 else "; it must be >= 1 (the number of the last episode)"))
    if cfg.save_every < 0:
        raise ValueError(f"--save-every {cfg.save_every} must be >= 0 (0: only after the last episode)")
    if cfg.success_window < 1:
        raise ValueError(f"--success-window {cfg.success_window} must be >= 1")
    if cfg.plateau is not None and cfg.plateau < 1:
        raise ValueError(f"--plateau {cfg.plateau} must be >= 1")
    if cfg.stop_at_success is not None and not 0.0 <= cfg.stop_at_success <= 1.0:
        raise ValueError(f"--stop-at-success {cfg.stop_at_success} must be a rate between 0 and 1")


def open_save_dir(cfg: TrainConfig) -> tuple[Path, FolderLock]:
    """Lock the save dir and check it may be written: a training already there needs resume or overwrite."""
    save_dir = check_writable(cfg.save_dir)
    prefix = re.escape(cfg.resolved_task().checkpoint_prefix)
    owns = lambda name: owns_training_file(name, prefix)  # noqa: E731
    try:
        lock = FolderLock(save_dir, "save dir", cfg.command or None)
    except GuardError as e:
        raise CheckpointError(str(e)) from None
    ours = sorted(p.name for p in save_dir.iterdir() if owns(p.name) and not p.name.startswith("."))
    if ours and not cfg.resume and not cfg.overwrite:
        lock.release()
        rows = _count_rows(save_dir / CSV_NAME)
        latest = checkpoint_name(save_dir, cfg.resolved_task(), "latest").with_suffix(".pt")
        hint = f"continue it with --resume {latest}, " if latest.exists() else ""
        raise CheckpointError(f"save dir {save_dir} holds a training ({describe(ours)}"
                              + (f"; training.csv has {rows} rows" if rows else "") + f"); nothing was changed: "
                              f"{hint}replace it with --overwrite (deletes only those files), or use another "
                              f"--save-dir")
    if cfg.overwrite:
        keep = checkpoint_paths(cfg.resume) if cfg.resume else ()
        remove_owned(save_dir, owns, keep)
    return save_dir, lock


def _count_rows(path: Path) -> int:
    try:
        with open(path, newline="") as f:
            return max(0, sum(1 for _ in f) - 1)
    except OSError:
        return 0


@dataclass
class TrainResult:
    first_episode: int
    last_episode: int
    checkpoints: list
    csv_path: Path
    stopped: str  # "done", "success", "plateau", "interrupted"
    global_step: int
    wall_seconds: float
    env_steps: int
    signum: int | None = None  # the signal that interrupted the run

    @property
    def exit_code(self) -> int:
        return 128 + self.signum if self.signum else 0


def checkpoint_name(save_dir, task: Task, episode) -> Path:
    return Path(save_dir) / f"{task.checkpoint_prefix}_{episode}"


def task_difference(a: Task, b: Task) -> str | None:
    """The first field (dotted) in which two resolved tasks differ, or None."""
    def walk(x, y, prefix):
        if isinstance(x, dict) and isinstance(y, dict):
            for k in sorted(set(x) | set(y)):
                d = walk(x.get(k), y.get(k), f"{prefix}{k}.")
                if d:
                    return d
            return None
        return None if x == y else f"{prefix.rstrip('.')} ({x!r} vs {y!r})"
    da, db = a.to_dict(), b.to_dict()
    da.pop("description", None), db.pop("description", None)
    return walk(da, db, "")


def make_agent(cfg: TrainConfig):
    """(agent, first_episode): a fresh agent, or the one in cfg.resume with its weights, epsilon and global_step.
    A resumed training goes on with the task its checkpoint records, which must be cfg's task."""
    check_algorithm(cfg.algorithm)
    task = cfg.resolved_task()
    if cfg.resume:
        agent, meta = load_checkpoint(cfg.resume, task=task, algorithm=cfg.algorithm, seed=cfg.seed)
        diff = task_difference(agent.task, task)
        if diff:
            raise CheckpointError(f"{cfg.resume}: the checkpoint was trained on task {agent.task.name}, which "
                                  f"differs from task {task.name} in {diff}; resume with the same preset")
        first = int(meta["episode"]) + 1
        agent.rng = np.random.default_rng([cfg.seed, first])  # not the stream episode 1 already used
        return (FastAgent.from_agent(agent) if cfg.fast else agent), first
    return (FastAgent if cfg.fast else Agent)(task, cfg.algorithm, seed=cfg.seed), 1


def success_rate(window) -> float:
    """Goals per goal attempt over (goals, ended_without_goal) episode records: every goal is a success and every
    episode end (collision or timeout) a failed attempt."""
    goals = sum(g for g, _ in window)
    attempts = goals + sum(f for _, f in window)
    return goals / attempts if attempts else 0.0


def _open_csv(path: Path, first_episode: int):
    """Open the CSV log for appending; rows of episodes >= first_episode (left by a run that went on) are dropped."""
    kept = []
    if first_episode > 1 and path.exists():
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                try:
                    if int(row["episode"]) < first_episode:
                        kept.append(row)
                except (KeyError, ValueError):
                    continue
    buf = io.StringIO()
    writer = csv.DictWriter(buf, CSV_COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(kept)
    atomic_write(path, buf.getvalue(), fsync=False)
    return CsvLog(path)


class CsvLog:
    """training.csv opened for appending whole rows: a row that cannot be written completely (full disk, file-size
    limit) is cut off again, so the file always ends with a complete row."""

    def __init__(self, path: Path):
        self.path = path
        self._f = open(path, "ab", buffering=0)

    def writerow(self, row: dict) -> None:
        buf = io.StringIO()
        csv.DictWriter(buf, CSV_COLUMNS, extrasaction="ignore", lineterminator="\n").writerow(row)
        data = buf.getvalue().encode()
        end = self._f.seek(0, os.SEEK_END)
        try:
            view = memoryview(data)
            while view:
                view = view[self._f.write(view):]
        except OSError as exc:
            try:
                os.ftruncate(self._f.fileno(), end)
            except OSError:
                pass
            raise TrainingFault(f"cannot write {self.path}: {exc.strerror or exc}") from None

    def close(self) -> None:
        self._f.close()


def run_episode(env, agent: Agent, on_step=None):
    """One training episode; returns a dict with score, max_q, steps, goals, outcome, sim_seconds."""
    state = env.reset()
    score, max_qs = 0.0, []
    while True:
        action = agent.act(state)
        max_qs.append(float(np.max(agent.q_value)))
        next_state, reward, terminal = env.step(action)
        agent.remember(state, action, reward, next_state, terminal)  # a timeout is not terminal (reference)
        agent.train_step()
        score += reward
        state = next_state
        if on_step:
            on_step(action, score, reward)
        if env.ended:
            break
        agent.global_step += 1
    return {"score": score, "max_q": float(np.mean(max_qs)), "steps": env.steps, "goals": env.goals_reached,
            "outcome": env.outcome, "sim_seconds": env.stamp}


def record_episode(row: dict, episode: int, epsilon: float, wall: float, csv_log, events, loss) -> dict:
    """run_episode's row completed and rounded as training.csv holds it, written there and to the event file."""
    row.update(episode=episode, epsilon=round(epsilon, 6), wall_seconds=round(wall, 3), score=round(row["score"], 4),
               max_q=round(row["max_q"], 4), sim_seconds=round(row["sim_seconds"], 3))
    csv_log.writerow(row)
    if events is not None:
        events.write(episode, dict(row, steps_per_s=row["steps"] / max(wall, 1e-9), loss=loss))
    return row


def train(env, agent: Agent, cfg: TrainConfig, first_episode: int = 1, log=print, on_step=None, on_episode=None,
          should_stop=None) -> TrainResult:
    """Run episodes first_episode..cfg.episodes; see the module docstring. Ctrl-C saves the last finished episode.

    on_step(action, score, reward) and on_episode(score, max_q) are the ROS node's `get_action` / `result`."""
    task = cfg.resolved_task()
    if (agent.state_size, agent.action_size) != (task.state_size, task.action_size):
        raise CheckpointError(f"agent state / action size {agent.state_size} / {agent.action_size} does not match "
                              f"task {task.name} ({task.state_size} / {task.action_size})")
    if (env.task.state_size, env.task.action_size) != (task.state_size, task.action_size):
        raise CheckpointError(f"environment task {env.task.name} does not fit the training's task {task.name}")
    try:
        check_config(cfg, first_episode)
    except ValueError as e:
        raise CheckpointError(str(e)) from None
    save_dir, lock = open_save_dir(cfg)
    agent.optimizer  # made here, before the clock starts (torch's first optimizer import takes seconds)
    signals = Interrupts() if threading.current_thread() is threading.main_thread() else None
    try:
        if signals is None:
            return _train(env, agent, cfg, task, save_dir, first_episode, log, on_step, on_episode, should_stop,
                          None)
        with signals:
            return _train(env, agent, cfg, task, save_dir, first_episode, log, on_step, on_episode, should_stop,
                          signals)
    finally:
        lock.release()


def _train(env, agent, cfg, task, save_dir, first_episode, log, on_step, on_episode, should_stop, signals):
    deferred = signals.deferred if signals is not None else contextlib.nullcontext
    csv_path = save_dir / CSV_NAME
    try:
        csv_log = _open_csv(csv_path, first_episode)
        events = EventLog(save_dir, first_episode, log) if cfg.tensorboard else None
    except OSError as exc:
        raise CheckpointError(f"cannot write {csv_path}: {exc.strerror or exc}") from None
    window = deque(maxlen=cfg.success_window)
    checkpoints, stopped, episode_done = [], "done", first_episode - 1
    t_start, env_steps = time.monotonic(), 0
    best_rate, best_at = -1.0, first_episode
    fault = None
    step_hook = on_step
    if signals is not None:
        def step_hook(action, score, reward):
            signals.check()  # a signal whose exception was lost still stops the run within one step
            if on_step:
                on_step(action, score, reward)

    def save(episode):
        for name in (episode, "latest"):
            path = save_checkpoint(agent, checkpoint_name(save_dir, task, name), episode, cfg.command,
                                   extra={"fast": True} if cfg.fast else None)
        checkpoints.append(checkpoint_name(save_dir, task, episode))
        return path

    try:
        for e in range(first_episode, cfg.episodes + 1):
            if should_stop and should_stop():
                stopped = "interrupted"
                break
            if signals is not None:
                signals.check()
            t0 = time.monotonic()
            epsilon = agent.epsilon
            row = run_episode(env, agent, step_hook)
            with deferred():  # the episode's row, counters and checkpoint are written whole or not at all
                agent.end_episode()
                wall = time.monotonic() - t0
                env_steps += row["steps"]
                record_episode(row, e, epsilon, wall, csv_log, events, agent.last_loss)
                episode_done = e
                window.append((row["goals"], 1))
                rate = success_rate(window)
                if on_episode:
                    on_episode(row["score"], row["max_q"])
                log(f"ep {e}/{cfg.episodes} score {row['score']:.2f} max_q {row['max_q']:.2f} goals {row['goals']} "
                    f"{row['outcome']} steps {row['steps']} eps {epsilon:.3f} sim {row['sim_seconds']:.1f}s "
                    f"wall {wall:.1f}s ({row['steps'] / max(wall, 1e-9):.0f} steps/s) goal_rate {rate:.2f} "
                    f"memory {len(agent.memory)} global_step {agent.global_step}")
                if cfg.save_every and e % cfg.save_every == 0:
                    save(e)
            if (cfg.stop_at_success is not None and len(window) == window.maxlen
                    and rate >= cfg.stop_at_success):
                log(f"goal rate {rate:.3f} over the last {len(window)} episodes >= {cfg.stop_at_success}; stopping")
                stopped = "success"
                break
            if (len(window) == window.maxlen and rate >= best_rate + 0.01) or agent.epsilon > agent.config.epsilon.min:
                best_rate, best_at = max(best_rate, rate), e  # the plateau clock starts once exploration has decayed
            if cfg.plateau and len(window) == window.maxlen and e - best_at >= cfg.plateau:
                log(f"goal rate plateaued: best {best_rate:.3f} at episode {best_at}, no gain of 0.01 in "
                    f"{cfg.plateau} episodes; stopping")
                stopped = "plateau"
                break
    except (KeyboardInterrupt, Shutdown):
        stopped = "interrupted"
        log(f"interrupted during episode {episode_done + 1}; saving episode {episode_done}")
    except Exception as exc:  # a write error, a lost simulator or master: keep what is finished, then report
        if raised_by_interrupt(exc):
            stopped = "interrupted"
            log(f"interrupted during episode {episode_done + 1}; saving episode {episode_done}")
        else:
            stopped, fault = "failed", exc
    finally:
        csv_log.close()
        if events is not None:
            events.close()
    if episode_done >= first_episode and (not checkpoints or checkpoints[-1] != checkpoint_name(
            save_dir, task, episode_done)):
        try:
            with deferred():
                save(episode_done)
        except CheckpointError as exc:
            if fault is None:
                fault = exc
    if fault is not None:
        kept = (f"the last complete state is episode {_episode_of(checkpoints[-1])} ({checkpoints[-1]}.pt; "
                f"resuming from it drops the later rows of {csv_path})" if checkpoints else
                f"no checkpoint could be written; {csv_path} holds the finished episodes")
        raise TrainingFault(f"{' '.join(str(fault).split())}; stopped after episode {episode_done}; {kept}") from None
    if checkpoints:
        log(f"checkpoint {checkpoints[-1]}.pt")
    return TrainResult(first_episode, episode_done, checkpoints, csv_path, stopped, agent.global_step,
                       time.monotonic() - t_start, env_steps, signals.signum if signals is not None else None)


def _episode_of(stem) -> str:
    return str(stem).rsplit("_", 1)[-1]
