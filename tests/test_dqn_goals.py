"""Goal samplers (reference respawnGoal), the goals-file parser and the seeded generator."""
import pytest

from turtlebot3_dqn.tasks import goals
from turtlebot3_dqn.tasks.preset import load_task, reference_task


def grid_points():
    return [(x / 10, y / 10) for x in range(-12, 13) for y in range(-12, 13)]


def test_grid_exclusions_leave_256_points():
    far = (100.0, 100.0)  # no last-goal constraint
    allowed = [p for p in grid_points() if goals.grid_goal_allowed(*p, far)]
    assert len(allowed) == 256
    # inclusive limits: x = 0.2 and x = 1.0 are excluded around cx = 0.6 (for y near 0.6)
    assert not goals.grid_goal_allowed(0.2, 0.6, far) and not goals.grid_goal_allowed(1.0, 0.6, far)
    assert goals.grid_goal_allowed(1.1, 0.6, far)
    assert not goals.grid_goal_allowed(0.4, 0.0, far) and goals.grid_goal_allowed(0.5, 0.0, far)


def test_grid_sampler_rules_and_seed():
    s = goals.GridGoals(7)
    assert s.initial() == (0.6, 0.0)
    last = (0.6, 0.0)
    seq = []
    for _ in range(300):
        g = s.next()
        assert g in grid_points()
        assert goals.grid_goal_allowed(*g, (1e9, 1e9))
        assert abs(g[0] - last[0]) >= 1 or abs(g[1] - last[1]) >= 1
        last = g
        seq.append(g)
    s2 = goals.GridGoals(7)
    s2.initial()
    assert [s2.next() for _ in range(300)] == seq
    s3 = goals.GridGoals(8)
    s3.initial()
    assert [s3.next() for _ in range(300)] != seq


def test_stage4_list_sampler_never_repeats_index():
    s = goals.ListGoals(1)
    assert s.initial() == (0.6, 0.0)
    prev = 0
    for _ in range(300):
        g = s.next()
        idx = goals.STAGE4_GOALS.index(g)
        assert idx != prev
        prev = idx
    assert len(goals.STAGE4_GOALS) == 13


def test_make_sampler_by_stage():
    assert isinstance(goals.make_sampler(reference_task(1)), goals.GridGoals)
    assert isinstance(goals.make_sampler(reference_task(3)), goals.GridGoals)
    assert isinstance(goals.make_sampler(reference_task(4)), goals.ListGoals)


def test_make_sampler_by_task():
    assert isinstance(goals.make_sampler(load_task("stage_2")), goals.GridGoals)
    assert isinstance(goals.make_sampler(load_task("stage_4")), goals.ListGoals)
    listed = goals.make_sampler(load_task("stage_1", overrides={"goals.sampler": "list"}), seed=1)
    assert isinstance(listed, goals.ListGoals)
    # the same seed gives the same sequence whether the task is the reference stage's or its preset by name
    a, b = goals.make_sampler(reference_task(3), seed=5), goals.make_sampler(load_task("stage_3"), seed=5)
    a.initial(), b.initial()
    assert [a.next() for _ in range(20)] == [b.next() for _ in range(20)]


def test_first_goal_is_the_task_field():
    s = goals.make_sampler(load_task("stage_1", overrides={"goals.first": [-1.0, 1.0]}), seed=0)
    assert s.initial() == (-1.0, 1.0)
    g = s.next()   # the >= 1 m shift is measured from the first goal
    assert abs(g[0] + 1.0) >= 1 or abs(g[1] - 1.0) >= 1
    assert goals.GridGoals(0, first=(0.2, -0.3)).initial() == (0.2, -0.3)
    assert goals.ListGoals(0, first=(1.9, -0.5)).initial() == (1.9, -0.5)


def test_load_goals(tmp_path):
    f = tmp_path / "goals.txt"
    f.write_text("# x y\n0.5 -1.2\n\n  1.0\t0.3   # comment\n-0.7 0\n")
    assert goals.load_goals(f) == [(0.5, -1.2), (1.0, 0.3), (-0.7, 0.0)]


@pytest.mark.parametrize("line", ["0.5", "0.5 1 2", "a b", "nan 1", "1 inf"])
def test_load_goals_error_names_file_and_line(tmp_path, line):
    f = tmp_path / "goals.txt"
    f.write_text(f"# header\n0.1 0.2\n{line}\n")
    with pytest.raises(goals.GoalsFileError, match=r"goals\.txt:3: "):
        goals.load_goals(f)


def test_load_goals_missing_and_empty(tmp_path):
    with pytest.raises(goals.GoalsFileError, match="cannot read"):
        goals.load_goals(tmp_path / "nope.txt")
    (tmp_path / "empty.txt").write_text("# nothing\n")
    with pytest.raises(goals.GoalsFileError, match="no goals"):
        goals.load_goals(tmp_path / "empty.txt")


def test_generate_goals_seeded_and_parseable(tmp_path):
    a = goals.generate_goals(99, seed=0, task=load_task("stage_1"))
    assert len(a) == 99 and a == goals.generate_goals(99, 0, reference_task(1))
    assert a != goals.generate_goals(99, 1, load_task("stage_1"))
    f = tmp_path / "g.txt"
    f.write_text(goals.format_goals(a, "test"))
    assert goals.load_goals(f) == a
    assert all(g in goals.STAGE4_GOALS for g in goals.generate_goals(20, 0, reference_task(4)))


def test_goal_sequence():
    s = goals.GoalSequence([(1, 2), (3, 4)])
    assert s.initial() == (1.0, 2.0) and s.next() == (3.0, 4.0)
    with pytest.raises(IndexError):
        s.next()


def test_free_space_goals_are_unseen_reachable_and_the_shipped_file_is_their_draw():
    """goals_stage_4_free.txt is `python -m turtlebot3_dqn.goals --free-space --stage 4 --count 99 --seed 0`: points
    of the plaza's free space, clear of every obstacle, away from the spawn and from each of the 13 training goals."""
    import io
    from contextlib import redirect_stdout

    import numpy as np

    from tb3_sim_bullet.free_space import obstacle_distance
    from tb3_sim_bullet.paths import WORKSPACE
    from tb3_sim_bullet.world import load_world
    task = reference_task(4)
    drawn = goals.free_space_goals(99, 0, task)
    assert drawn == goals.free_space_goals(99, 0, task) != goals.free_space_goals(99, 1, task)
    assert goals.load_goals(WORKSPACE / "goals_stage_4_free.txt") == drawn
    out = io.StringIO()
    with redirect_stdout(out):
        assert goals.main(["--free-space", "--stage", "4", "--count", "99", "--seed", "0"]) == 0
    assert out.getvalue().splitlines()[1:] == (WORKSPACE / "goals_stage_4_free.txt").read_text().splitlines()[1:]
    pts = np.array(drawn)
    world = load_world("stage_4")
    cell_half_diagonal = 0.05 / 2 ** 0.5  # a point lies anywhere in a cell whose centre is clear by FREE_CLEARANCE
    assert obstacle_distance(pts, world.geometry()).min() > goals.FREE_CLEARANCE - cell_half_diagonal
    assert np.hypot(pts[:, 0] - world.robot.x, pts[:, 1] - world.robot.y).min() >= goals.FREE_MIN_FROM_SPAWN
    train = np.array(goals.STAGE4_GOALS)
    assert min(np.hypot(train[:, 0] - x, train[:, 1] - y).min() for x, y in drawn) >= goals.FREE_MIN_FROM_TRAIN
    assert np.abs(pts).max() < 2.5 and len(set(drawn)) == 99  # inside the plaza's walls, no point twice


def test_the_free_sampler_draws_anywhere_clear_apart_and_resumes(tmp_path):
    """goals.sampler free (stage_4_free, the base of stage 4's search): seeded draws over the plaza's free space,
    clear of the obstacles, away from the spawn and 1 m from the last goal; its state puts a resumed training back
    where it stood; the engine of a training uses it."""
    import numpy as np

    from tb3_sim_bullet.free_space import obstacle_distance
    from tb3_sim_bullet.world import load_world
    from turtlebot3_dqn.envs.inprocess import make_env
    task = load_task("stage_4_free")
    assert task.goals.sampler == "free" and task.goals.test_file == "goals_stage_4.txt"
    s = goals.make_sampler(task, seed=3)
    assert isinstance(s, goals.FreeGoals) and s.initial() == goals.FIRST_GOAL
    drawn = [s.next() for _ in range(200)]
    again = goals.make_sampler(task, seed=3)
    again.initial()
    assert [again.next() for _ in range(200)] == drawn and goals.generate_goals(200, 3, task) == drawn
    assert goals.generate_goals(200, 4, task) != drawn
    pts = np.array(drawn)
    world = load_world("stage_4")
    assert obstacle_distance(pts, world.geometry()).min() > goals.FREE_CLEARANCE - 0.05 / 2 ** 0.5
    assert np.hypot(pts[:, 0] - world.robot.x, pts[:, 1] - world.robot.y).min() >= goals.FREE_MIN_FROM_SPAWN
    steps = np.hypot(*np.diff(np.vstack([goals.FIRST_GOAL, pts]), axis=0).T)
    assert steps.min() >= goals.FREE_MIN_SHIFT
    # far more than the reference's 13 points, spread over the plaza: every quadrant holds a quarter or so
    assert len(set(drawn)) == 200 and all(30 < n < 70 for n in np.histogram2d(pts[:, 0], pts[:, 1], bins=2)[0].ravel())
    state = s.state()
    ahead = [s.next() for _ in range(5)]
    s.restore(state)
    assert [s.next() for _ in range(5)] == ahead
    with pytest.raises(ValueError, match="kind 'list', expected 'free'"):
        s.restore({"kind": "list"})
    env = make_env(task, seed=3)
    try:
        assert isinstance(env.sampler, goals.FreeGoals)
    finally:
        env.backend.close()


def test_an_unknown_goal_sampler_is_refused_naming_the_known_ones():
    from turtlebot3_dqn.tasks.preset import TaskError
    with pytest.raises(TaskError, match="goals.sampler.*must be one of grid, list, free"):
        load_task("stage_4", {"goals.sampler": "anywhere"})
