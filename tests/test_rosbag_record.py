"""A plain `rosbag record -a` of a lockstep tb3_drl.py run, made with the README's recipe, holds every episode across
the resets, and `tb3_eval_gui --import-bag` turns it into the run folder tb3_drl.py wrote, byte for byte.

The recipe records with wall-clock record times (`/use_sim_time:=/rosbag_wall_clock` points the recorder's
use_sim_time lookup at a parameter nobody sets): with sim time the recorder exits at the first reset, which sets
sim time back to 0 ("Tried to insert a message with time less than ros::TIME_MIN"), as with Gazebo."""
import subprocess
import time

from tb3_sim_bullet.harness import WORKSPACE, RosMaster, start_node, start_simulator, stop_process

RECIPE = ["rosbag", "record", "-a", "/use_sim_time:=/rosbag_wall_clock"]
MODEL = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model" / "stage_3_d3qn.pt"
GOALS = "0.5 0.5\n-1.0 1.0\n1.0 -1.0\n0.2 0.9\n"  # stage 3; every episode starts with a reset (below)


def subscribed(master, node_prefix, topics):
    _pubs, subs, _srvs = master.system_state()
    have = {t for t, nodes in subs if any(n.startswith(node_prefix) for n in nodes)}
    return set(topics) <= have


def test_rosbag_record_all_of_a_lockstep_run_imports_as_the_run_folder(tmp_path):
    master = RosMaster().start()
    sim = rec = None
    try:
        sim = start_simulator(master, 3, launch=True, log_name="sim3")
        assert master.get_param("/use_sim_time") is True  # the launch file's setting, as for the user
        rec = start_node(RECIPE + ["-O", str(tmp_path / "all.bag")], master, log_name="rosbag", cwd=tmp_path)
        deadline = time.monotonic() + 60
        while not subscribed(master, "/record", ["/scan", "/odom", "/gazebo/markers"]):
            assert rec.poll() is None and time.monotonic() < deadline, "rosbag record did not subscribe in 60 s"
            time.sleep(0.2)
        (tmp_path / "goals.txt").write_text(GOALS)
        run = tmp_path / "run"
        res = subprocess.run(["rosrun", "turtlebot3_dqn", "tb3_drl.py", f"_model:={MODEL}", f"_out:={run}",
                              f"_goals:={tmp_path / 'goals.txt'}", "_reset_each_episode:=true"], env=master.env, capture_output=True, text=True,
                             timeout=300)
        assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
        outcomes = [ln.split()[-1] for ln in (run / "episodes.txt").read_text().splitlines()[1:]]
        assert len(outcomes) == 4 and "goal" in outcomes, outcomes
        for ep in range(4):  # each episode began with reset_simulation: sim time back to 0
            first = (run / f"{ep}.txt").read_text().splitlines()[1]
            assert float(first.split()[-1]) == 0.0, (ep, first)
        assert rec.poll() is None, "rosbag record died during the run"
        stop_process(rec)  # SIGINT: the recorder closes the bag (its C++ child may finish after the wrapper)
        rec = None
        bag = tmp_path / "all.bag"
        deadline = time.monotonic() + 60
        while not bag.is_file():
            assert time.monotonic() < deadline, \
                f"no closed bag 60 s after SIGINT: {sorted(p.name for p in tmp_path.iterdir())}"
            time.sleep(0.2)
        out = tmp_path / "from_bag"
        imp = subprocess.run(["rosrun", "tb3_eval_gui", "tb3_eval_gui", "--import-bag", str(bag), str(out)],
                             capture_output=True, text=True, timeout=120, env=master.env)
        assert imp.returncode == 0, imp.stdout + imp.stderr
        assert (out / "episodes.txt").read_text() == (run / "episodes.txt").read_text()
        for ep in range(len(outcomes)):
            assert (out / f"{ep}.txt").read_text() == (run / f"{ep}.txt").read_text(), f"step file {ep}"
    finally:
        for p in (rec, sim):
            if p is not None:
                stop_process(p)
        master.stop()
