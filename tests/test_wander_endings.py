"""tools/wander_endings.py: the clearance to a world's boxes and cylinders, and the still time at an episode's end."""
import math
import sys

import pytest

from tb3_sim_bullet.harness import WORKSPACE

sys.path.insert(0, str(WORKSPACE / "tools"))
import wander_endings as we  # noqa: E402

WORLD = {"cylinders": [{"center": [0.0, 0.0], "radius": 0.15}],
         "boxes": [{"center": [2.0, 0.0], "size": [1.0, 0.2], "yaw": math.pi / 2}]}  # 0.2 wide along x, 1 m along y


def test_clearance_to_a_cylinder_and_a_rotated_box():
    assert we.clearance(0.0, 0.35, WORLD) == pytest.approx(0.2)
    assert we.clearance(1.5, 0.0, WORLD) == pytest.approx(0.4)  # the box's west face at x 1.9
    assert we.clearance(2.0, 0.9, WORLD) == pytest.approx(0.4)  # its north end at y 0.5
    assert we.clearance(2.0, 0.0, WORLD) == pytest.approx(-0.1)  # inside: minus the depth
    assert we.clearance(0.0, 0.0, {}) == math.inf


def test_still_at_the_end_counts_the_steps_without_motion():
    assert we.still_at_end([(0, 0), (0.1, 0), (0.2, 0), (0.2, 0), (0.2, 0.0005)]) == pytest.approx(0.4)
    assert we.still_at_end([(0, 0), (0.1, 0)]) == 0.0
    assert we.still_at_end([(0.3, 0.3)] * 4) == pytest.approx(0.6)  # still all along


import wander_probe as wp  # noqa: E402


def test_probe_summarises_a_greedy_wander_episode_of_a_checkpoint(tmp_path, capsys):
    """An untrained DQN on seed 003 case 1 (its weights from seed 5), one greedy episode in wander_test."""
    from turtlebot3_dqn.learning.agent import Agent
    from turtlebot3_dqn.learning.checkpoint import save_checkpoint
    from turtlebot3_dqn.tasks.preset import load_task

    task = load_task("seed003_case1")
    pt = save_checkpoint(Agent(task, "dqn", seed=5), tmp_path / "seed003_case1_0", episode=0)
    r = wp.probe(pt, "wander_test", seed=0, tail=40)
    assert r["outcome"] in ("collision", "timeout") and 1 <= r["steps"] <= task.termination.max_steps
    assert r["tail_steps"] == min(40, r["steps"]) == sum(r["tail"].values())
    assert set(r["tail"]) <= set(wp.ACTION_NAMES) and list(r["q"]) == list(wp.ACTION_NAMES)
    assert 0 <= r["changes"] < r["tail_steps"] and 0 <= r["blocked"] <= r["tail_steps"]
    assert 0.0 < r["min_sector"] <= task.state.clip
    assert wp.probe(pt, "wander_test", seed=0, tail=40) == r  # greedy and seeded: the same episode again
    assert wp.main([str(pt), "--tail", "40"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{pt}: {r['outcome']} after {r['steps']} steps; last {r['tail_steps']} actions: ")


def test_probe_refuses_a_missing_checkpoint_naming_it(tmp_path, capsys):
    assert wp.main([str(tmp_path / "none.pt")]) == 2
    assert f"wander_probe: {tmp_path / 'none.pt'}: checkpoint file" in capsys.readouterr().err


import wander_returns as wr  # noqa: E402


def test_returns_of_wandering_and_stopping_policies_part_at_the_first_turn():
    """seed 003 case 3 in its training world, one episode each: the approach-and-stop policy is the reactive one
    until the first turn, so their returns from the first state differ by discount ** turn times the difference
    from the turn; stopping from the spawn point never collides and lasts the step limit."""
    from turtlebot3_dqn.tasks.preset import load_task

    discounts = [0.8, 1.0]
    r = wr.returns("seed003_case3", None, 1, discounts)
    assert list(r) == ["reactive", "approach_stop", "stop", "random"]
    (turn,) = r["reactive"]["first_turn"]
    assert turn is not None and turn > 0
    for i, g in enumerate(discounts):
        diff_start = r["reactive"]["G"][i] - r["approach_stop"]["G"][i]
        diff_turn = r["reactive"]["G_turn"][i] - r["approach_stop"]["G_turn"][i]
        assert diff_start == pytest.approx(g ** turn * diff_turn, abs=1e-6)
    assert r["reactive"]["G"][1] == pytest.approx(r["reactive"]["sum"])
    max_steps = load_task("seed003_case3").termination.max_steps
    assert r["stop"]["steps"] == r["approach_stop"]["steps"] == max_steps and r["stop"]["collisions"] == 0
    text = wr.table(r, discounts, 1)
    assert text.count("\n| ") == 4 and f"step [{turn}]" in text


def test_returns_refuses_a_discount_outside_0_to_1(capsys):
    with pytest.raises(SystemExit):
        wr.main(["seed003_case3", "--discounts", "0.8", "1.5"])
    assert "--discounts must lie in (0, 1], got [1.5]" in capsys.readouterr().err
