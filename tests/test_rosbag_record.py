"""A plain `rosbag record -a`, started as a user starts it beside a lockstep simulator (use_sim_time, as the launch
files set it), holds every episode of a tb3_drl.py run across its resets, from the first goal on, and
`tb3_eval_gui --import-bag` turns the bag into the run folder tb3_drl.py wrote.

Why it can: /clock never reads 0, also right after a reset (as in Gazebo, whose first /clock after World::Reset is one
physics step), so the recorder never stamps a message with time 0 ("Tried to insert a message with time less than
ros::TIME_MIN"); a new /clock subscriber gets the current time at once; tb3_drl.py steps the lockstep simulator while
it waits for the recorder to find its topics (the recorder looks once a second of sim time); the importer reads the
bag in written order (its sim-time record times go back at every reset). A recorder killed with SIGKILL stays
registered on the master and must not hold a run up."""
import json
import signal
import os
import subprocess
import time

from rosbags.rosbag1 import Reader

from tb3_sim_bullet.harness import WORKSPACE, RosMaster, start_node, start_simulator, stop_process

MODEL = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model" / "stage_3_d3qn.pt"
GOALS = "0.5 0.5\n-1.0 1.0\n1.0 -1.0\n0.2 0.9\n"  # stage 3; every episode starts with a reset (below)
# run.json fields that say how and when a folder was made (docs/file-formats.md); everything else is equal
MADE_BY = ("imported_from", "bag")


def recorders(master):
    _pubs, subs, _srvs = master.system_state()
    return {n for _t, nodes in subs for n in nodes if n.startswith("/record")}


def start_recorder(master, tmp_path, name):
    """`rosbag record -a -O NAME` as a user starts it, returned once its node is on the master (its /clock
    subscription), which is what a user's "start it before tb3_drl.py" amounts to."""
    before = recorders(master)
    rec = start_node(["rosbag", "record", "-a", "-O", str(tmp_path / name)], master, log_name=name, cwd=tmp_path)
    deadline = time.monotonic() + 60
    while not recorders(master) - before:
        assert rec.poll() is None and time.monotonic() < deadline, "rosbag record did not register in 60 s"
        time.sleep(0.1)
    return rec


def drl(master, run, goals, *extra):
    res = subprocess.run(["rosrun", "turtlebot3_dqn", "tb3_drl.py", f"_model:={MODEL}", f"_out:={run}",
                          f"_goals:={goals}", *extra], env=master.env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    return res


def close_bag(rec, bag):
    stop_process(rec)  # SIGINT: the recorder closes the bag (its C++ child may finish after the wrapper)
    deadline = time.monotonic() + 60
    while not bag.is_file():
        assert time.monotonic() < deadline, f"no closed bag 60 s after SIGINT: {sorted(bag.parent.iterdir())}"
        time.sleep(0.2)


def bag_messages(bag, topic):
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [raw for _c, _t, raw in reader.messages(connections=conns)] if conns else []


def test_plain_rosbag_record_of_a_lockstep_run_with_resets_imports_as_the_run_folder(tmp_path):
    master = RosMaster().start()
    sim = rec = None
    try:
        sim = start_simulator(master, 3, launch=True, log_name="sim3")
        assert master.get_param("/use_sim_time") is True  # the launch file's setting, as for the user
        rec = start_recorder(master, tmp_path, "all.bag")
        (tmp_path / "goals.txt").write_text(GOALS)
        run = tmp_path / "run"
        res = drl(master, run, tmp_path / "goals.txt", "_reset_each_episode:=true")
        assert "recorders connected: /record" in res.stdout and "still waiting" not in res.stdout, res.stdout
        assert "at most 50 steps per second of wall time while /record" in res.stdout, res.stdout  # recorder_rate
        outcomes = [ln.split()[-1] for ln in (run / "episodes.txt").read_text().splitlines()[1:]]
        assert len(outcomes) == 4 and "goal" in outcomes, outcomes
        for ep in range(4):  # each episode began with reset_simulation: sim time back to 0
            first = (run / f"{ep}.txt").read_text().splitlines()[1]
            assert float(first.split()[-1]) == 0.0, (ep, first)
        assert rec.poll() is None, "rosbag record died during the run"
        bag = tmp_path / "all.bag"
        close_bag(rec, bag)
        rec = None
        results = [json.loads(raw[4:].decode())["episode"] for raw in bag_messages(bag, "/tb3_drl/result")]
        assert sorted(results) == [0, 1, 2, 3]  # bag (record) time is sim time: it goes back at every reset
        goals = bag_messages(bag, "/tb3_drl/goal")
        assert goals and b"episode 0" in goals[0], "the first goal message is not in the bag"
        out = tmp_path / "from_bag"
        imp = subprocess.run(["rosrun", "tb3_eval_gui", "tb3_eval_gui", "--import-bag", str(bag), str(out)],
                             capture_output=True, text=True, timeout=120, env=master.env)
        assert imp.returncode == 0, imp.stdout + imp.stderr
        assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in run.iterdir())
        for name in ["episodes.txt"] + [f"{ep}.txt" for ep in range(4)]:
            assert (out / name).read_text() == (run / name).read_text(), name
        ours, imported = json.loads((run / "run.json").read_text()), json.loads((out / "run.json").read_text())
        assert imported["imported_from"]["bag"] == str(bag.resolve())
        assert {k: v for k, v in imported.items() if k not in MADE_BY} == \
            {k: v for k, v in ours.items() if k not in MADE_BY}
    finally:
        for p in (rec, sim):
            if p is not None:
                stop_process(p)
        master.stop()


def test_a_dead_recorder_left_on_the_master_does_not_hold_the_run_up(tmp_path):
    master = RosMaster().start()
    sim = rec = None
    try:
        sim = start_simulator(master, 3, launch=True, log_name="sim3")
        rec = start_recorder(master, tmp_path, "dead.bag")
        dead = recorders(master)
        os.killpg(rec.pid, signal.SIGKILL)  # the recorder and its C++ child, which stays registered
        rec.wait(10)
        rec = None
        assert recorders(master) == dead
        (tmp_path / "goals.txt").write_text("0.5 0.5\n")
        res = drl(master, tmp_path / "run", tmp_path / "goals.txt")
        name = sorted(dead)[0]
        assert f"not waiting for recorder {name}" in res.stdout, res.stdout
        assert "still waiting" not in res.stdout and "waiting (at most" not in res.stdout, res.stdout
    finally:
        for p in (rec, sim):
            if p is not None:
                stop_process(p)
        master.stop()


def test_the_pacer_spaces_steps_by_its_period_and_zero_is_no_limit():
    """tb3_drl.py's recorder_rate: a lockstep run waits between steps while a recorder is connected."""
    from turtlebot3_dqn.ros.recorders import Pacer
    now, slept = [0.0], []

    def sleep(dt):
        slept.append(round(dt, 9))
        now[0] += dt
    pacer = Pacer(50.0, clock=lambda: now[0], sleep=sleep)
    for work in (0.0, 0.005, 0.03, 0.0):  # the wall time each step takes by itself
        pacer.step()
        now[0] += work
    assert slept == [0.02, 0.015]  # a step that took longer than the period is not made up for later
    unpaced = Pacer(0.0, clock=lambda: now[0], sleep=sleep)
    for _ in range(3):
        unpaced.step()
    assert slept == [0.02, 0.015]
