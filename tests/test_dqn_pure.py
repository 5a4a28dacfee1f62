"""The maths, parsing and training modules of turtlebot3_dqn import no rospy (ARCHITECTURE: rules of the house)."""
import subprocess
import sys

PURE = ["task", "state_reward", "rewards", "goals", "agent", "replay", "checkpoint", "env_core", "inprocess",
        "train_loop", "train", "curves", "movers", "options", "inference", "drl_run", "evaluate", "experiment",
        "selection", "trial", "trial_runners", "progress", "sweep_spec", "sweep_report", "sweep",
        "run_format"]


def test_pure_modules_import_without_rospy():
    code = ("import sys; sys.modules['rospy'] = None\n"   # any `import rospy` now raises ImportError
            + "".join(f"import turtlebot3_dqn.{m}\n" for m in PURE) + "print('ok')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip().endswith("ok"), out.stderr[-2000:]


def test_launch_files_parse():
    for n in (1, 2, 3, 4):
        out = subprocess.run(["roslaunch", "--nodes", "turtlebot3_dqn", f"turtlebot3_dqn_stage_{n}.launch", "movers:=true"],
                             capture_output=True, text=True, timeout=60)
        assert out.returncode == 0, out.stderr
        nodes = out.stdout.split()
        assert f"/turtlebot3_dqn_stage_{n}" in nodes
        assert ("/moving_obstacle" in nodes) == (n == 3)
        assert ("/combination_obstacle_1" in nodes and "/combination_obstacle_2" in nodes) == (n == 4)
    out = subprocess.run(["roslaunch", "--nodes", "turtlebot3_dqn", "result_graph.launch"], capture_output=True,
                         text=True, timeout=60)
    assert out.stdout.split() == ["/result_graph", "/action_graph"]
    out = subprocess.run(["roslaunch", "--dump-params", "turtlebot3_dqn", "turtlebot3_dqn_stage_2.launch",
                          "algorithm:=d3qn"], capture_output=True, text=True, timeout=60)
    assert "/stage_number: 2" in out.stdout and "/turtlebot3_dqn_stage_2/algorithm: d3qn" in out.stdout
