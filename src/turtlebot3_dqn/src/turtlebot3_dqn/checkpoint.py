"""Checkpoints: `<name>.pt` (state_dict of the online network) beside `<name>.json` (what it is and how it was made).

Both files are written to temporary files in the target directory first and then moved into place with
`os.replace`, so a crash or a full disk never leaves a half-written checkpoint under the final name.
Loading uses `torch.load(..., weights_only=True)` and checks algorithm, sizes and tensor shapes, raising
`CheckpointError` with the file name and the problem.
"""
from __future__ import annotations

import datetime as _dt
import json
import os
import tempfile
from pathlib import Path

import torch

from .agent import ALGORITHMS, Agent, AgentConfig, build_network
from .stages import ACTION_SIZE, get_stage

FORMAT = "turtlebot3_dqn/1"
REQUIRED = ("algorithm", "stage", "state_size", "action_size", "hidden", "dropout", "epsilon", "episode")


class CheckpointError(Exception):
    pass


def checkpoint_paths(path) -> tuple[Path, Path]:
    """(`<name>.pt`, `<name>.json`) for a path given as `<name>`, `<name>.pt` or `<name>.json`."""
    path = Path(path)
    if path.suffix in (".pt", ".json"):
        path = path.with_suffix("")
    return path.with_name(path.name + ".pt"), path.with_name(path.name + ".json")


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


def _atomic_write(path: Path, write) -> str:
    """Write to a temp file beside `path` via write(fileobj); return the temp name (caller replaces it)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
    except BaseException:
        os.unlink(tmp)
        raise
    return tmp


def save_checkpoint(agent: Agent, path, stage: int, episode: int, training_command: str = "", extra=None) -> Path:
    """Write `<path>.pt` + `<path>.json` atomically; returns the .pt path."""
    pt, js = checkpoint_paths(path)
    meta = {
        "format": FORMAT,
        "algorithm": agent.algorithm,
        "stage": int(stage),
        "state_size": agent.state_size,
        "action_size": agent.action_size,
        "hidden": list(agent.config.hidden),
        "dropout": agent.config.dropout,
        "epsilon": float(agent.epsilon),
        "episode": int(episode),
        "global_step": int(agent.global_step),
        "seed": agent.seed,
        "training_command": training_command,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "agent_config": agent.config_dict(),
    }
    if extra:
        meta.update(extra)
    check_writable(pt.parent)
    tmp_pt = tmp_js = None
    try:
        tmp_pt = _atomic_write(pt, lambda f: torch.save(agent.online.state_dict(), f))
        tmp_js = _atomic_write(js, lambda f: f.write((json.dumps(meta, indent=2) + "\n").encode()))
        os.replace(tmp_pt, pt)
        tmp_pt = None
        os.replace(tmp_js, js)
        tmp_js = None
    except OSError as exc:
        raise CheckpointError(f"cannot write checkpoint {pt}: {exc.strerror or exc}") from None
    except RuntimeError as exc:  # torch's zip writer reports a short write (full disk, ulimit -f) this way
        raise CheckpointError(f"cannot write checkpoint {pt}: the write was cut short (a full disk or a file-size "
                              f"limit, ulimit -f?): {' '.join(str(exc).split())}") from None
    finally:
        for tmp in (tmp_pt, tmp_js):
            if tmp and os.path.exists(tmp):
                os.unlink(tmp)
    return pt


def read_checkpoint(path, stage=None, algorithm: str | None = None):
    """(meta, state_dict) of a checkpoint, checked against `stage` (state size) and `algorithm` when given."""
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
    try:
        own = get_stage(meta["stage"]).state_size
    except (ValueError, TypeError, KeyError):
        raise CheckpointError(f"{js}: stage {meta['stage']!r} is not a stage (1-4)") from None
    if meta["state_size"] != own:
        raise CheckpointError(f"{js}: stage {meta['stage']} contradicts state_size {meta['state_size']} (stage "
                              f"{meta['stage']} states have {own} values); the metadata does not describe the "
                              f"weights")
    if meta["action_size"] != ACTION_SIZE:
        raise CheckpointError(f"{js}: action_size {meta['action_size']} but the environment has {ACTION_SIZE} actions")
    if stage is not None:
        expected = get_stage(stage).state_size
        if meta["state_size"] != expected:
            raise CheckpointError(f"{js}: state_size {meta['state_size']} (made on stage {meta['stage']}) does not "
                                  f"match stage {int(stage)}, whose state has {expected} values")
    try:
        state_dict = torch.load(pt, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for truncated / foreign files
        raise CheckpointError(f"corrupt checkpoint weights {pt}: {exc}") from None
    if not isinstance(state_dict, dict):
        raise CheckpointError(f"corrupt checkpoint weights {pt}: not a state_dict")
    net = build_network(meta["algorithm"], meta["state_size"], meta["action_size"], meta["hidden"], meta["dropout"])
    try:
        net.load_state_dict(state_dict)
    except RuntimeError as exc:
        raise CheckpointError(f"{pt} does not fit a {meta['algorithm']} network of state size "
                              f"{meta['state_size']}: {' '.join(str(exc).split())}") from None
    return meta, state_dict


def load_checkpoint(path, stage=None, algorithm: str | None = None, seed: int | None = None,
                    config: AgentConfig | None = None):
    """An Agent carrying the checkpoint's weights (online and target), epsilon and global_step; and its metadata.

    For inference call `agent.greedy_action(state)` (eval mode, no dropout, no exploration)."""
    meta, state_dict = read_checkpoint(path, stage, algorithm)
    if config is None:
        config = AgentConfig(hidden=tuple(meta["hidden"]), dropout=meta["dropout"])
    agent = Agent(meta["state_size"], meta["action_size"], meta["algorithm"],
                  seed=meta.get("seed", 0) if seed is None else seed, config=config)
    agent.online.load_state_dict(state_dict)
    agent.update_target()
    agent.epsilon = float(meta["epsilon"])
    agent.global_step = int(meta.get("global_step", 0))
    return agent, meta
