"""Checkpoints: `<name>.pt` (state_dict of the online network) beside `<name>.json` (what it is and how it was made),
and for a save dir's `latest` one `<name>.state.pt`, the training state a resume goes on from
(learning/training_state.py).

The files are written to temporary files in the target directory first and then moved into place with `os.replace`
(the weights, the training state, then the .json), so a crash or a full disk never leaves a half-written checkpoint
under the final name.
Loading uses `torch.load(..., weights_only=True)` and checks algorithm, sizes and tensor shapes, raising
`CheckpointError` with the file name and the problem.
"""
from __future__ import annotations

import datetime as _dt
import json
import os
import re
import tempfile
from pathlib import Path

import torch

from tb3_sim_bullet.atomicfile import AtomicFile
from turtlebot3_dqn.learning.agent import ALGORITHMS, Agent, build_network
from turtlebot3_dqn.tasks.preset import Task, TaskError, reference_task, require_task, task_from_dict

FORMAT = "turtlebot3_dqn/2"  # /2 adds `task` (the resolved preset); /1 files map to their stage's reference preset
REQUIRED = ("algorithm", "state_size", "action_size", "epsilon", "episode")


class CheckpointError(Exception):
    pass


def checkpoint_paths(path) -> tuple[Path, Path]:
    """(`<name>.pt`, `<name>.json`) for a path given as `<name>`, `<name>.pt` or `<name>.json`."""
    path = Path(path)
    if path.suffix in (".pt", ".json"):
        path = path.with_suffix("")
    return path.with_name(path.name + ".pt"), path.with_name(path.name + ".json")


def state_path(path) -> Path:
    """`<name>.state.pt`, the training state beside a checkpoint given as `<name>`, `<name>.pt` or `<name>.json`."""
    pt, _ = checkpoint_paths(path)
    return pt.with_name(pt.name[:-len(".pt")] + ".state.pt")


def check_writable(directory) -> Path:
    """Create `directory` if needed and prove it can hold new files; CheckpointError otherwise."""
    directory = Path(directory)
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=directory, prefix=".probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise CheckpointError(f"save dir {directory} is not writable: {exc.strerror or exc}") from None
    return directory


def save_checkpoint(agent: Agent, path, episode: int, training_command: str = "", extra=None, state=None) -> Path:
    """Write `<path>.pt` + `<path>.json` atomically, and `<path>.state.pt` when a training `state` is given (else an
    old one is removed); returns the .pt path. The .json holds the resolved task."""
    pt, js = checkpoint_paths(path)
    st = state_path(path)
    task = agent.task
    meta = {
        "format": FORMAT,
        "algorithm": agent.algorithm,
        "preset": task.name,
        "stage": task.stage,
        "state_size": agent.state_size,
        "action_size": agent.action_size,
        "epsilon": float(agent.epsilon),
        "episode": int(episode),
        "global_step": int(agent.global_step),
        "seed": agent.seed,
        "training_command": training_command,
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "task": task.to_dict(),
    }
    if extra:
        meta.update(extra)
    check_writable(pt.parent)
    new_pt = new_js = new_st = None
    try:
        new_pt, new_js = AtomicFile(pt), AtomicFile(js)
        assert new_pt.file is not None and new_js.file is not None  # opened: AtomicFile without name_only
        torch.save(agent.state_dict_to_save(), new_pt.file)
        if state is not None:
            new_st = AtomicFile(st)
            assert new_st.file is not None
            torch.save(state, new_st.file)
        new_js.file.write((json.dumps(meta, indent=2) + "\n").encode())
        new_pt.commit()  # the weights first: a .json always describes weights that are there
        if new_st is not None:
            new_st.commit()  # a state of another episode than the .json's is not used (training_state.read_state)
        new_js.commit()
        if state is None:
            st.unlink(missing_ok=True)
    except OSError as exc:
        raise CheckpointError(f"cannot write checkpoint {pt}: {exc.strerror or exc}") from None
    except RuntimeError as exc:  # torch's zip writer reports a short write (full disk, ulimit -f) this way
        raise CheckpointError(f"cannot write checkpoint {pt}: the write was cut short (a full disk or a file-size "
                              f"limit, ulimit -f?): {' '.join(str(exc).split())}") from None
    finally:
        for new in (new_pt, new_js, new_st):
            if new is not None:
                new.discard()
    return pt


def checkpoint_task(meta: dict, where):
    """The task a checkpoint was trained on: its recorded `task`, or for a file made before presets (format /1,
    no `task`) the reference preset of its stage."""
    if "task" in meta:
        try:
            return task_from_dict(meta["task"], f"{where}: task")
        except TaskError as e:
            raise CheckpointError(str(e)) from None
    try:
        task = reference_task(meta["stage"])
    except (TaskError, ValueError, TypeError, KeyError):
        raise CheckpointError(f"{where}: no task recorded and stage {meta.get('stage')!r} is not a reference stage "
                              f"(1-4)") from None
    # a /1 file records its network and learning settings: they must be the reference preset's
    recorded = {"network.hidden": ("hidden", meta.get("hidden")), "network.dropout": ("dropout", meta.get("dropout"))}
    cfg = meta.get("agent_config") or {}
    for old, new in (("learning_rate", "learning.optimizer.lr"), ("discount", "learning.discount"),
                     ("epsilon_decay", "learning.epsilon.decay"), ("epsilon_min", "learning.epsilon.min"),
                     ("batch_size", "learning.batch_size"), ("memory_size", "learning.memory_size"),
                     ("train_start", "learning.train_start"), ("target_update", "learning.target.online_until_step"),
                     ("extra_terminal_rows", "learning.extra_terminal_rows")):
        recorded[new] = (f"agent_config.{old}", cfg.get(old))
    plain = task.to_dict()
    for dotted, (old, value) in recorded.items():
        if value is None:
            continue
        have = plain
        for k in dotted.split("."):
            have = have[k]
        if (list(value) if isinstance(value, (list, tuple)) else value) != have:
            raise CheckpointError(f"{where}: made before task presets with {old} = {value!r}, but the reference "
                                  f"preset {task.name} has {dotted} = {have!r}; this file cannot be mapped to a preset")
    return task


def read_checkpoint(path, task: Task | None = None, algorithm: str | None = None):
    """(meta, state_dict, task) of a checkpoint, checked against `task` (the state and action sizes must fit) and
    `algorithm` when given."""
    pt, js = checkpoint_paths(path)
    for f in (pt, js):
        if not f.is_file():
            raise CheckpointError(f"checkpoint file {f} does not exist")
    try:
        meta = json.loads(js.read_text())
        if not isinstance(meta, dict):
            raise ValueError("not a JSON object")
    except (ValueError, OSError) as exc:
        raise CheckpointError(f"corrupt checkpoint metadata {js}: {exc}") from None
    missing = [k for k in REQUIRED if k not in meta]
    if missing:
        raise CheckpointError(f"checkpoint metadata {js} lacks {', '.join(missing)}")
    if meta["algorithm"] not in ALGORITHMS:
        raise CheckpointError(f"{js}: unknown algorithm {meta['algorithm']!r}; known: {', '.join(ALGORITHMS)}")
    if algorithm is not None and algorithm != meta["algorithm"]:
        raise CheckpointError(f"{js}: checkpoint is {meta['algorithm']!r}, asked for {algorithm!r}")
    own = checkpoint_task(meta, js)
    if (meta["state_size"], meta["action_size"]) != (own.state_size, own.action_size):
        raise CheckpointError(f"{js}: task {own.name} contradicts state_size {meta['state_size']} / action_size "
                              f"{meta['action_size']} (its states have {own.state_size} values, {own.action_size} "
                              f"actions); the metadata does not describe the weights")
    if task is not None:
        require_task(task, "read_checkpoint")
        if (task.state_size, task.action_size) != (own.state_size, own.action_size):
            raise CheckpointError(f"{js}: made on task {own.name} ({own.state_size} state values, "
                                  f"{own.action_size} actions), which does not fit task {task.name} "
                                  f"({task.state_size} state values, {task.action_size} actions)")
    try:
        state_dict = torch.load(pt, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for truncated / foreign files
        raise CheckpointError(torch_load_error(pt, exc)) from None
    if not isinstance(state_dict, dict):
        raise CheckpointError(f"corrupt checkpoint weights {pt}: not a state_dict")
    net = build_network(meta["algorithm"], own.state_size, own.action_size, own.network)
    try:
        net.load_state_dict(state_dict)
    except RuntimeError as exc:
        raise CheckpointError(f"{pt} does not fit the {meta['algorithm']} network of task {own.name}: "
                              f"{' '.join(str(exc).split())}") from None
    return meta, state_dict, own


def torch_load_error(pt: Path, exc: Exception) -> str:
    """torch.load's error as one line. A file the safe loader refuses (it holds code or objects other than tensors):
    torch's reason, without its advice to load with weights_only=False or to allowlist the file's globals (either
    would run whatever the file holds; this project never does) and without its pointer to the documentation."""
    text = re.sub(r"\x1b\[[0-9;]*m", "", str(exc))
    if "Weights only load failed" not in text:
        return f"corrupt checkpoint weights {pt}: {' '.join(text.split())}"
    found = re.search(r"WeightsUnpickler error:(.*)", text, re.S)
    advice = ("weights_only", "Weights only load failed", "Check the documentation of torch.load")
    kept = [p for p in re.split(r"\n\s*\n", found.group(1) if found else text)
            if p.strip() and not any(a in p for a in advice)]
    reason = re.split(r"\.?\s+Please use `torch\.serialization", " ".join(" ".join(kept).split()))[0].rstrip(".")
    return (f"corrupt checkpoint weights {pt}: refused by the tensors-only loader: "
            f"{reason or 'it holds objects other than tensors'}")


def load_checkpoint(path, task: Task | None = None, algorithm: str | None = None, seed: int | None = None):
    """(agent, meta): an Agent on the checkpoint's own task carrying its weights (online and target), epsilon,
    global_step and episode count. `task`, when given, must fit the checkpoint (see read_checkpoint); the agent
    keeps the recorded task, so a model always runs with the task it was trained on.

    For inference call `agent.greedy_action(state)` (eval mode, no dropout, no exploration)."""
    meta, state_dict, own = read_checkpoint(path, task, algorithm)
    agent = Agent(own, meta["algorithm"], seed=meta.get("seed", 0) if seed is None else seed)
    agent.online.load_state_dict(state_dict)
    agent.update_target()
    agent.epsilon = float(meta["epsilon"])
    agent.global_step = int(meta.get("global_step", 0))
    agent.episodes_done = int(meta["episode"])
    return agent, meta
