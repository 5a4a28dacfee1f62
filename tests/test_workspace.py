"""The workspace foundation: message md5sums, the harness's master, and the CLI tools against it."""
import subprocess
import sys
import importlib

import pytest

from tb3_sim_bullet.harness import RosMaster, WORKSPACE, start_node, stop_process, wait_for_topic

# Appendix B of the reference: these sums are what lets Gazebo clients and our simulator interoperate.
EXPECTED_MD5 = {
    "gazebo_msgs.msg.ModelState": "9330fd35f2fcd82d457e54bd54e10593",
    "gazebo_msgs.msg.ModelStates": "48c080191eb15c41858319b4d8a609c2",
    "gazebo_msgs.srv.SpawnModel": "9ed9c82c96abe1a00c3e8cdaeee24413",
    "gazebo_msgs.srv.DeleteModel": "9ce56b4e9e54616de25d796dc972a262",
    "gazebo_msgs.srv.SetModelState": "5b3ab0281d4f5445def017e3a2e4a07b",
    "gazebo_msgs.srv.GetModelState": "4c515e936d3319c9610c559c60bfc3d4",
    "gazebo_msgs.srv.GetWorldProperties": "36bb0f2eccf4d8be971410c22818ba3f",
    "gazebo_msgs.srv.GetModelProperties": "5717f7bd34ed990fa80e28b3015027a3",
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


NOT_NODES = {"robot_urdf", "launch_note"}  # tb3_sim_bullet's launch-file helpers: print a URDF or a line, no master
NODES = sorted(
    (p.parent.parent.name, p.name) for p in (WORKSPACE / "src").glob("*/nodes/*")
    if p.is_file() and p.stat().st_mode & 0o111 and p.parent.parent.name != "tb3_eval_gui" and p.name not in NOT_NODES)


def test_robot_urdf_needs_no_master(tmp_path):
    import os
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:9", ROS_HOME=str(tmp_path))
    res = subprocess.run(["rosrun", "tb3_sim_bullet", "robot_urdf", "--model", "waffle_pi"], env=env,
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and '<robot name="turtlebot3_waffle_pi">' in res.stdout, res.stderr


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


# ---------------------------------------------------------------------------------------------------------------
# the workspace's Python without a sourced workspace: the .venv's .pth (tools/setup.sh) finds src/*/src

def unsourced_env():
    """This environment without what `source devel/setup.bash` gives Python (PYTHONPATH)."""
    import os
    return {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}


def test_packages_import_from_the_venv_without_sourcing(tmp_path):
    code = ("import sys, tb3_sim_bullet.harness, tb3_sim_bullet.atomicfile, turtlebot3_dqn.tasks.preset, tb3_eval_gui\n"
            "mods = [tb3_sim_bullet.harness, tb3_sim_bullet.atomicfile, turtlebot3_dqn.tasks.preset, tb3_eval_gui]\n"
            "print('\\n'.join(m.__file__ for m in mods)); print('rospy' in sys.modules)\n")
    res = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=unsourced_env(), capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    *files, rospy_loaded = res.stdout.split()
    assert all(f.startswith(str(WORKSPACE / "src")) for f in files), files
    assert rospy_loaded == "False"  # the harness and the file helper are rospy-free


SCRIPTS = sorted(p.relative_to(WORKSPACE) for d in ("bench", "tools") for p in (WORKSPACE / d).glob("*.py")
                 if p.name != "targets.py")


@pytest.mark.parametrize("script", SCRIPTS, ids=str)
def test_bench_and_tools_scripts_run_from_anywhere_without_sourcing(script, tmp_path):
    res = subprocess.run([sys.executable, str(WORKSPACE / script), "--help"], cwd=tmp_path, env=unsourced_env(),
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and res.stdout.startswith("usage:"), res.stdout[-1000:] + res.stderr[-2000:]


def test_simulator_command():
    from tb3_sim_bullet.harness import simulator_command
    assert simulator_command(2, seed=3, params={"real_time_factor": 4.0, "gui": False}) == [
        "rosrun", "tb3_sim_bullet", "gazebo_sim", "__name:=gazebo", "_world:=stage_2", "_lockstep:=true", "_seed:=3",
        "_real_time_factor:=4.0", "_gui:=false"]
    assert simulator_command(3, world="/w/x.yaml", lockstep=False, lidar_beams=360, name="sim_b")[3:] == [
        "__name:=sim_b", "_world:=/w/x.yaml", "_lockstep:=false", "_seed:=0", "_lidar_beams:=360"]
    assert simulator_command(4, launch=True, params={"rviz": True}) == [
        "roslaunch", "--wait", "tb3_sim_bullet", "turtlebot3_stage_4.launch", "lockstep:=true", "seed:=0", "rviz:=true"]
    with pytest.raises(ValueError, match="gazebo"):
        simulator_command(1, launch=True, name="other")


def test_start_simulator_drops_stale_private_params(fresh_master):
    """Parameters a previous `gazebo` left on the server are not inherited by the next one."""
    import time
    from tb3_sim_bullet.harness import node_output, start_simulator
    fresh_master.set_param("/gazebo/x_pos", 1.5)
    fresh_master.set_param("/gazebo/lidar_beams", 7)
    proc = start_simulator(fresh_master, 1, use_sim_time=True)
    try:
        with pytest.raises(KeyError):
            fresh_master.get_param("/gazebo/x_pos")
        assert fresh_master.get_param("/gazebo/lockstep") is True and fresh_master.get_param("/use_sim_time") is True
        deadline = time.monotonic() + 30
        while "beams" not in node_output(proc):  # the node's start-up line
            assert time.monotonic() < deadline, node_output(proc)
            time.sleep(0.1)
        assert "24 beams" in node_output(proc)  # the node's default, not the stale 7
    finally:
        stop_process(proc)
