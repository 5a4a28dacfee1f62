"""envs/vector.py: environment i of a VectorEnv gives, bit for bit, what a lone in-process env of that seed gives for
the same actions: states, rewards, terminal flags, episode ends, robot and obstacle poses, sim time, across resets."""
import numpy as np
import pytest

from turtlebot3_dqn.envs.inprocess import make_env
from turtlebot3_dqn.envs.vector import VectorEnv
from turtlebot3_dqn.tasks.preset import load_task

SEEDS = (0, 3, 11)
STEPS = 220


def actions_for(task, seed):
    """A fixed action sequence per seed: mostly forward, with turns, so the robot meets walls and obstacles."""
    rng = np.random.default_rng([seed, 99])
    forward = task.action_size // 2
    return [forward if rng.random() < 0.6 else int(rng.integers(task.action_size)) for _ in range(STEPS)]


def snapshot(env):
    sim = env.backend.sim
    return (sim.robot_pose(), tuple(state for _name, state, _twist in sim.model_states()), sim.time, env.ended,
            env.outcome, env.goals_reached, (env.goal_x, env.goal_y))


def lone_run(task, seed, noise_seeding):
    env = make_env(task, seed=seed, noise_seeding=noise_seeding)
    try:
        out = [(env.reset().tobytes(), snapshot(env))]
        for action in actions_for(task, seed):
            state, reward, terminal = env.step(action)
            out.append((state.tobytes(), float(reward), bool(terminal), snapshot(env)))
            if env.ended:
                out.append((env.reset().tobytes(), snapshot(env)))
        return out
    finally:
        env.backend.close()


def vector_run(task, noise_seeding):
    venv = VectorEnv(task, SEEDS, noise_seeding=noise_seeding)
    try:
        out = {seed: [] for seed in SEEDS}
        states = venv.reset()
        for i, seed in enumerate(SEEDS):
            out[seed].append((states[i].tobytes(), snapshot(venv.envs[i])))
        plans = [actions_for(task, seed) for seed in SEEDS]
        for t in range(STEPS):
            states, rewards, terminals = venv.step([plan[t] for plan in plans])
            ended = np.flatnonzero(venv.ended)
            for i, seed in enumerate(SEEDS):
                out[seed].append((states[i].tobytes(), float(rewards[i]), bool(terminals[i]),
                                  snapshot(venv.envs[i])))
            if len(ended):
                again = venv.reset(ended)
                for j, i in enumerate(ended):
                    out[SEEDS[i]].append((again[j].tobytes(), snapshot(venv.envs[i])))
        return out
    finally:
        venv.close()


@pytest.mark.parametrize("preset, noise_seeding", [("stage_1", "fixed"), ("stage_2", "per_reset"),
                                                    ("stage_3", "per_reset"), ("stage_4", "fixed"),
                                                    ("seed003_case3", "per_reset")])
def test_vector_env_equals_lone_envs_bit_for_bit(preset, noise_seeding):
    task = load_task(preset)
    vector = vector_run(task, noise_seeding)
    for seed in SEEDS:
        lone = lone_run(task, seed, noise_seeding)
        assert len(vector[seed]) == len(lone), f"seed {seed}: the episodes ended at other steps"
        for k, (a, b) in enumerate(zip(vector[seed], lone)):
            assert a == b, f"{preset} seed {seed}: record {k} differs"
    # the run did meet the world: the robots moved, the goal tasks' episodes ended (collisions, goals), and the
    # seeds' runs are not the same run
    assert vector[SEEDS[0]][-1][-1][0] != vector[SEEDS[0]][0][-1][0]
    ends = [sum(1 for rec in vector[seed] if len(rec) == 4 and rec[3][3]) for seed in SEEDS]
    assert sum(ends) >= 1 or not task.has_goal
    assert vector[SEEDS[0]][5] != vector[SEEDS[1]][5]


def test_step_refuses_a_wrong_number_of_actions():
    venv = VectorEnv(load_task("stage_1"), [0, 1])
    try:
        venv.reset()
        with pytest.raises(ValueError, match="1 actions for 2 environments"):
            venv.step([2])
    finally:
        venv.close()
