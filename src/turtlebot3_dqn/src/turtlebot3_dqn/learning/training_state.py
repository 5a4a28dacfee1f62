"""A checkpoint's training state, `<name>.state.pt` beside `<name>.pt` and `<name>.json`: everything a training
needs beyond its weights and its JSON to go on as if it had not stopped, taken at an episode end.

    state = capture(agent, env, run_state)      # train_loop._Run, after every episode (no replay rows: cheap)
    save_checkpoint(..., state=with_memory(state, agent.memory))   # the `latest` checkpoint only
    state, why = read_state(checkpoint, meta, agent, cfg)           # on resume (train_loop.make_agent)
    restore(agent, state, where)                # the agent's part; train_loop puts the env's and the run's parts in

Content: plain containers, ints, floats, bools, strings and tensors only, so `torch.load(..., weights_only=True)`
reads it (the numpy generators' states are their plain `bit_generator.state` dicts):
    format, episode, seed, algorithm, fast
    agent    online, target (state_dicts), optimizer (torch.optim's state_dict; the fast path's: its slices of the
             running averages, its step count and its dropout generator's state), rng (the agent's numpy generator:
             random actions and minibatches), torch_rng (torch's global generator, the default path's dropout; not
             in a fast one), epsilon, global_step, episodes_done
    memory   capacity, size, next, and the filled rows in ring order: states and next_states (float32), actions
             (int64), rewards (float64), dones (bool)
    env      engine.Env.training_state: sampler, goal, init_goal, goal_spawned, exploration_rng, backend
             (the in-process simulator's reset count)
    run      window (the goal-rate window's records), best_rate, best_at (the plateau clock)
A state is used only by a resume of the same kind (default or --fast) with the same seed, from the checkpoint it was
saved with (its episode, global_step and weights are those of the .pt and .json); otherwise read_state says why not
and the training resumes as from a checkpoint without one.
"""
from __future__ import annotations

import torch

from turtlebot3_dqn.learning.checkpoint import CheckpointError, state_path
from turtlebot3_dqn.learning.fast_agent import FastAgent

FORMAT = "turtlebot3_dqn.training_state/1"
FIELDS = {"format": str, "episode": int, "seed": int, "algorithm": str, "fast": bool, "agent": dict,
          "memory": dict, "env": dict, "run": dict}
AGENT_FIELDS = {"online": dict, "target": dict, "optimizer": dict, "rng": dict, "epsilon": float,
                "global_step": int, "episodes_done": int}
ENV_FIELDS = {"goal": list, "init_goal": bool, "goal_spawned": bool, "exploration_rng": dict}
RUN_FIELDS = {"window": list, "best_rate": float, "best_at": int}


def capture(agent, env, run_state: dict, episode: int) -> dict:
    """The training state at the end of `episode` (without the replay rows: with_memory adds them); marks the
    replay memory, so that `rewind` can go back to this point."""
    agent.memory.mark()
    return {"format": FORMAT, "episode": int(episode), "seed": int(agent.seed), "algorithm": agent.algorithm,
            "fast": isinstance(agent, FastAgent), "agent": agent.snapshot(),
            "env": env.training_state() if env is not None else None, "run": run_state}


def with_memory(state: dict, memory) -> dict:
    return {**state, "memory": memory.snapshot()}


def rewind(agent, state: dict) -> None:
    """Put the agent back where `state` (a capture of this agent) found it: a training interrupted mid-episode
    saves its last finished episode as it was."""
    agent.restore(state["agent"])
    agent.memory.rewind()


def _check(d, fields: dict, where, prefix: str = "") -> None:
    for name, typ in fields.items():
        value = d.get(name) if isinstance(d, dict) else None
        ok = isinstance(value, typ) and not (typ is int and isinstance(value, bool)) or (
            typ is float and isinstance(value, int) and not isinstance(value, bool))
        if not ok:
            raise CheckpointError(f"{where}: training state field {prefix}{name} is "
                                  f"{type(value).__name__ if value is not None else 'missing'}, expected "
                                  f"{typ.__name__}; delete the file to resume without it")


def read_state(checkpoint, meta: dict, agent, cfg) -> tuple[dict | None, str]:
    """(state, "") of the checkpoint's training state when the resume of `agent` (loaded from `checkpoint`,
    `meta` its JSON) under `cfg` can use it, else (None, why not). A file that cannot be read is a CheckpointError
    naming it."""
    path = state_path(checkpoint)
    if not path.is_file():
        return None, (f"it has no training state (no {path.name}: only a save dir's latest checkpoint has one, and "
                      f"only one made since checkpoints have training states)")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for truncated / foreign files
        raise CheckpointError(f"corrupt training state {path}: {' '.join(str(exc).split())}; delete it to resume "
                              f"without it") from None
    _check(state, FIELDS, path)
    if state["format"] != FORMAT:
        raise CheckpointError(f"{path}: training state format {state['format']!r}, expected {FORMAT!r}")
    _check(state["agent"], AGENT_FIELDS, path, "agent.")
    _check(state["env"], ENV_FIELDS, path, "env.")
    _check(state["run"], RUN_FIELDS, path, "run.")
    recorded = (state["episode"], state["agent"]["global_step"])
    if recorded != (int(meta["episode"]), int(meta.get("global_step", 0))):
        return None, (f"its training state {path.name} is of episode {recorded[0]} (global step {recorded[1]}), the "
                      f"checkpoint of episode {meta['episode']} (global step {meta.get('global_step')}): it belongs "
                      f"to another save")
    online = agent.online.state_dict()
    saved = state["agent"]["online"]
    if set(saved) != set(online) or not all(isinstance(saved[k], torch.Tensor) and saved[k].shape == v.shape
                                            and torch.equal(saved[k], v) for k, v in online.items()):
        return None, (f"its training state {path.name} holds other weights than the checkpoint: it belongs to "
                      f"another save")
    if state["seed"] != cfg.seed:
        return None, f"its training state is of seed {state['seed']}, and this training has seed {cfg.seed}"
    if state["fast"] != bool(cfg.fast):
        kinds = ("a --fast training", "a default one") if state["fast"] else ("a default training", "a --fast one")
        return None, f"its training state is of {kinds[0]}, and this is {kinds[1]}"
    return state, ""


def restore(agent, state: dict, where) -> None:
    """Put the agent's part of a read_state() into `agent` (the checkpoint's, wrapped as FastAgent for --fast) and
    keep the env's and the run's parts for train_loop (`agent.resumed`)."""
    try:
        agent.restore(state["agent"])
        agent.memory.load(state["memory"])
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        raise CheckpointError(f"{where}: the training state does not fit the agent: {' '.join(str(exc).split())}; "
                              f"delete it to resume without it") from None
    agent.memory.mark()
    agent.resumed = {"env": state["env"], "run": state["run"]}
