"""The workspace's infer launch files as a user runs them: a clean finish ends the launch without roslaunch's red
"REQUIRED process ... has died" line; next to a running simulator a second one refuses to start (the first keeps
running), and `simulator:=false` reuses the running one."""
import subprocess

from tb3_sim_bullet.harness import WORKSPACE, RosMaster, start_simulator, stop_process

MODEL = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model" / "stage_3_d3qn.pt"
LAUNCH = WORKSPACE / "launch" / "infer_stage_3.launch"


def infer(master, tmp_path, *extra, timeout=300):
    tmp_path.mkdir(parents=True, exist_ok=True)
    goals = tmp_path / "goals.txt"
    goals.write_text("0.5 0.5\n-1.0 1.0\n")
    return subprocess.run(["roslaunch", "--wait", str(LAUNCH), f"model:={MODEL}", f"out:={tmp_path / 'run'}",
                           f"goals:={goals}", *extra], env=master.env, capture_output=True, text=True,
                          timeout=timeout)


def ping(master, node):
    return subprocess.run(["rosnode", "ping", "-c", "1", node], env=master.env, capture_output=True, text=True,
                          timeout=30).returncode == 0


def test_a_clean_finish_ends_the_launch_quietly(tmp_path):
    master = RosMaster().start()
    try:
        res = infer(master, tmp_path)
        out = res.stdout + res.stderr
        assert res.returncode == 0, out[-3000:]
        assert len((tmp_path / "run" / "episodes.txt").read_text().splitlines()) == 3, out[-3000:]
        assert "summary:" in out
        assert "REQUIRED process" not in out and "has died" not in out, out[-3000:]
    finally:
        master.stop()


def test_a_second_simulator_refuses_and_a_running_one_is_reused(tmp_path):
    master = RosMaster().start()
    sim = start_simulator(master, 3, launch=True)
    try:
        res = infer(master, tmp_path / "a")
        out = res.stdout + res.stderr
        assert "a simulator node /gazebo is already running on this master" in out, out[-3000:]
        assert "simulator:=false" in out
        assert sim.poll() is None and ping(master, "/gazebo"), "the running simulator was replaced"
        res = infer(master, tmp_path / "b", "simulator:=false")
        out = res.stdout + res.stderr
        assert res.returncode == 0, out[-3000:]
        assert len((tmp_path / "b" / "run" / "episodes.txt").read_text().splitlines()) == 3, out[-3000:]
        assert "has died" not in out, out[-3000:]
        assert sim.poll() is None and ping(master, "/gazebo")
    finally:
        stop_process(sim)
        master.stop()
