"""Against a real master and the stage-3 simulator (lockstep, launched as a user would):
- the simulator announces the world it loaded (latched /gazebo/world and /gazebo/world_* parameters);
- tb3_drl.py refuses a model whose stage is another world, runs with `_allow_world_mismatch:=true`, and run.json
  records the simulator's world;
- the everyday ROS tools work: rosnode, rosmsg, rossrv, rosparam, rostopic (rqt_plot is not packaged in Debian)."""
import hashlib
import json
import subprocess

import pytest
import yaml

from tb3_sim_bullet.harness import WORKSPACE, RosMaster, start_simulator, stop_process

SAVE = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model"
STAGE_3_YAML = WORKSPACE / "src" / "tb3_sim_bullet" / "worlds" / "stage_3.yaml"


@pytest.fixture(scope="module")
def sim3():
    master = RosMaster().start()
    proc = start_simulator(master, 3, launch=True)
    yield master
    stop_process(proc)
    master.stop()


def tool(master, *argv, timeout=60):
    res = subprocess.run(list(argv), env=master.env, capture_output=True, text=True, timeout=timeout)
    assert res.returncode == 0, f"{' '.join(argv)}: {res.stdout[-1500:]}{res.stderr[-1500:]}"
    return res.stdout


def drl(master, tmp_path, model, *extra):
    goals = tmp_path / "goals.txt"
    goals.write_text("0.5 0.5\n")
    return subprocess.run(["rosrun", "turtlebot3_dqn", "tb3_drl.py", f"_model:={model}", f"_out:={tmp_path / 'run'}",
                           f"_goals:={goals}", "_max_steps:=5", *extra], env=master.env, capture_output=True, text=True,
                          timeout=300)


def test_the_simulator_announces_its_world(sim3):
    sha = hashlib.sha256(STAGE_3_YAML.read_bytes()).hexdigest()
    assert tool(sim3, "rosparam", "get", "/gazebo/world_name").strip() == "stage_3"
    assert tool(sim3, "rosparam", "get", "/gazebo/world_sha256").strip() == sha
    out = tool(sim3, "rostopic", "echo", "-n", "1", "/gazebo/world")  # latched: answers at once
    data = json.loads(yaml.safe_load(out.split("\n---")[0])["data"])
    assert data["name"] == "stage_3" and data["sha256"] == sha and data["path"] == str(STAGE_3_YAML)
    assert len(data["geometry"]["cylinders"]) == 4 and data["tracked"] == [f"obstacle_{i}" for i in range(1, 5)]


def test_a_model_of_another_stage_is_refused(sim3, tmp_path):
    res = drl(sim3, tmp_path, SAVE / "stage_1_d3qn.pt")
    assert res.returncode == 2, res.stdout + res.stderr
    err = res.stderr.strip().splitlines()[-1]
    assert "the run's task stage_1 is for world stage_1" in err and "'stage_3'" in err, err
    assert "_allow_world_mismatch:=true" in err, err
    assert not (tmp_path / "run" / "run.json").exists()


def test_the_override_runs_and_records_the_real_world(sim3, tmp_path):
    res = drl(sim3, tmp_path, SAVE / "stage_1_d3qn.pt", "_allow_world_mismatch:=true")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "world mismatch allowed" in res.stdout
    meta = json.loads((tmp_path / "run" / "run.json").read_text())
    assert meta["stage"] == 1 and meta["world_file"]["name"] == "stage_3"
    assert meta["world_file"]["path"] == "src/tb3_sim_bullet/worlds/stage_3.yaml"
    assert len(meta["world"]["cylinders"]) == 4 and meta["obstacles"] == [f"obstacle_{i}" for i in range(1, 5)]
    header = (tmp_path / "run" / "0.txt").read_text().splitlines()[0]
    assert "obstacle_4_x" in header  # the step file tracks the obstacles the robot really met


def test_matching_model_records_the_simulators_world(sim3, tmp_path):
    res = drl(sim3, tmp_path, SAVE / "stage_3_d3qn.pt")
    assert res.returncode == 0, res.stdout + res.stderr
    meta = json.loads((tmp_path / "run" / "run.json").read_text())
    assert meta["world_file"]["sha256"] == hashlib.sha256(STAGE_3_YAML.read_bytes()).hexdigest()
    assert meta["world_file"]["source"] == "simulator (/gazebo/world)"


def test_rosnode(sim3):
    assert "/gazebo" in tool(sim3, "rosnode", "list").split()
    info = tool(sim3, "rosnode", "info", "/gazebo")
    for topic in ("/scan", "/odom", "/clock", "/gazebo/world", "/cmd_vel"):
        assert topic in info, topic
    assert "/gazebo/reset_simulation" in info
    assert "/gazebo" in tool(sim3, "rosnode", "ping", "-c", "1", "/gazebo")


def test_rosmsg_and_rossrv(sim3):
    states = tool(sim3, "rosmsg", "show", "gazebo_msgs/ModelStates")
    assert "string[] name" in states and "geometry_msgs/Pose[] pose" in states
    assert tool(sim3, "rosmsg", "md5", "gazebo_msgs/ModelStates").strip() == "48c080191eb15c41858319b4d8a609c2"
    spawn = tool(sim3, "rossrv", "show", "gazebo_msgs/SpawnModel")
    assert "string model_xml" in spawn and "bool success" in spawn
    assert "gazebo_msgs/GetModelState" in tool(sim3, "rossrv", "list")


def test_rosparam(sim3):
    names = tool(sim3, "rosparam", "list").split()
    for p in ("/gazebo/lockstep", "/gazebo/world", "/gazebo/world_name", "/use_sim_time"):
        assert p in names, p
    assert tool(sim3, "rosparam", "get", "/gazebo/lockstep").strip() == "true"
    tool(sim3, "rosparam", "set", "/tb3_test/x", "3")
    assert tool(sim3, "rosparam", "get", "/tb3_test/x").strip() == "3"
    tool(sim3, "rosparam", "delete", "/tb3_test")
