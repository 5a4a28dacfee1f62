"""The workspace foundation: message md5sums, the harness's master, and the CLI tools against it."""
import subprocess
import sys
import importlib

import pytest

from rosharness import RosMaster, WORKSPACE, start_node, stop_process, wait_for_topic

# Appendix B of the reference: these sums are what lets Gazebo clients and our simulator interoperate.
EXPECTED_MD5 = {
    "gazebo_msgs.msg.ModelState": "9330fd35f2fcd82d457e54bd54e10593",
    "gazebo_msgs.msg.ModelStates": "48c080191eb15c41858319b4d8a609c2",
    "gazebo_msgs.srv.SpawnModel": "9ed9c82c96abe1a00c3e8cdaeee24413",
    "gazebo_msgs.srv.DeleteModel": "9ce56b4e9e54616de25d796dc972a262",
    "gazebo_msgs.srv.SetModelState": "5b3ab0281d4f5445def017e3a2e4a07b",
    "gazebo_msgs.srv.GetModelState": "4c515e936d3319c9610c559c60bfc3d4",
}


@pytest.mark.parametrize("qualname,md5", sorted(EXPECTED_MD5.items()))
def test_gazebo_msgs_md5sums(qualname, md5):
    module, name = qualname.rsplit(".", 1)
    cls = getattr(importlib.import_module(module), name)
    assert cls._md5sum == md5


def test_gazebo_msgs_import_in_sourced_workspace():
    """`python -c 'import gazebo_msgs.msg'` inside the sourced workspace, as a user would."""
    cmd = f"source {WORKSPACE}/devel/setup.bash && {sys.executable} -c 'import gazebo_msgs.msg, gazebo_msgs.srv; print(gazebo_msgs.msg.__file__)'"
    out = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "devel" in out.stdout


def test_rostopic_list_against_harness_master(fresh_master):
    proc = start_node(["rostopic", "pub", "-r", "5", "/harness_chatter", "std_msgs/String", "data: hi"], fresh_master)
    try:
        wait_for_topic(fresh_master, "/harness_chatter", timeout=20, proc=proc)
        out = subprocess.run(["rostopic", "list"], env=fresh_master.env, capture_output=True, text=True, timeout=30)
        assert out.returncode == 0, out.stderr
        assert "/harness_chatter" in out.stdout.split()
    finally:
        stop_process(proc)
    assert proc.poll() is not None


def test_master_stops_by_pid():
    master = RosMaster().start()
    pid = master.proc.pid
    master.stop()
    with pytest.raises(ProcessLookupError):
        import os
        os.kill(pid, 0)


def test_packages_found_by_rospack():
    out = subprocess.run(["rospack", "list-names"], capture_output=True, text=True, timeout=60)
    names = set(out.stdout.split())
    assert {"gazebo_msgs", "tb3_sim_bullet", "turtlebot3_dqn", "tb3_eval_gui"} <= names


NODES = sorted(
    (p.parent.parent.name, p.name) for p in (WORKSPACE / "src").glob("*/nodes/*")
    if p.is_file() and p.stat().st_mode & 0o111 and p.parent.parent.name != "tb3_eval_gui")


@pytest.mark.parametrize("pkg,node", NODES)
def test_every_node_without_a_master_says_so_in_one_line(pkg, node, tmp_path):
    import os
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:9", ROS_HOME=str(tmp_path))
    res = subprocess.run(["rosrun", pkg, node], env=env, capture_output=True, text=True, timeout=60)
    assert res.returncode == 1, res.stdout + res.stderr
    lines = [l for l in res.stderr.splitlines() if l.strip() and "pybullet build time" not in l]
    assert len(lines) == 1 and "no ROS master" in lines[0] and "Traceback" not in res.stderr, res.stderr


@pytest.mark.parametrize("launch", sorted(p.name for p in (WORKSPACE / "launch").glob("*.launch")))
def test_workspace_launch_files_resolve(launch):
    """Each top-level launch file resolves (includes, args, eval) and starts the simulator plus its node."""
    path = WORKSPACE / "launch" / launch
    args = ["model:=/tmp/m.pt", "out:=/tmp/out"] if launch.startswith("infer") else []
    res = subprocess.run(["roslaunch", "--nodes", str(path), *args], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    nodes = set(res.stdout.split())
    assert "/gazebo" in nodes
    assert ("/tb3_drl" if launch.startswith("infer") else f"/turtlebot3_dqn_stage_{launch[-8]}") in nodes
    params = subprocess.run(["roslaunch", "--dump-params", str(path), *args], capture_output=True, text=True,
                            timeout=60).stdout
    assert "/gazebo/lockstep: true" in params  # lockstep is the workspace default
