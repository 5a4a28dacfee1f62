"""A real ROS 1 master and real nodes for the tests, the benchmarks and the demo, with timeouts on every wait.

`RosMaster` starts `rosmaster --core` on a free port with its own ROS_HOME and log dir and stops it by PID.
`start_node` runs a project node (rosrun / roslaunch / any argv) against that master; `stop_process` ends it
and its children. `wait_for_topic` / `wait_for_service` poll the master's graph until a deadline and raise
`TimeoutError` naming what they waited for. `start_simulator` starts the `gazebo` simulator node (rosrun or the
stage launch file) and returns once its services are up; `simulator_command` is its argv.

No rospy: the master is spoken to over XML-RPC, nodes run as child processes (`rosrun` / `roslaunch` need a sourced
workspace, as for a user). Import it as `tb3_sim_bullet.harness`: the workspace's .venv finds the package without
sourcing (tools/setup.sh), and a sourced workspace does too.
"""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import tempfile
import time
import xmlrpc.client
from contextlib import closing
from pathlib import Path
from typing import Any

# the workspace root (the harness runs from the source tree); re-exported for the tests (`as` marks the re-export)
from tb3_sim_bullet.paths import WORKSPACE as WORKSPACE


def free_port() -> int:
    with closing(socket.socket(socket.AF_INET, socket.SOCK_STREAM)) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class RosMaster:
    """A `rosmaster --core` of our own: free port, private ROS_HOME, killed by PID on stop()."""

    def __init__(self, home: str | None = None):
        self.port = free_port()
        self.home = Path(home or tempfile.mkdtemp(prefix="tb3_roshome_"))
        (self.home / "log").mkdir(parents=True, exist_ok=True)
        self.uri = f"http://127.0.0.1:{self.port}"
        self.proc: subprocess.Popen | None = None

    @property
    def env(self) -> dict:
        """Environment for a child process that talks to this master."""
        env = dict(os.environ)
        env.update(ROS_MASTER_URI=self.uri, ROS_HOSTNAME="127.0.0.1", ROS_IP="127.0.0.1",
                   ROS_HOME=str(self.home), ROS_LOG_DIR=str(self.home / "log"), PYTHONUNBUFFERED="1")
        return env

    def start(self, timeout: float = 20.0) -> RosMaster:
        log = open(self.home / "log" / "rosmaster.out", "wb")
        self.proc = subprocess.Popen(["rosmaster", "--core", "-p", str(self.port), "-w", "3"], env=self.env,
                                     stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"rosmaster exited with {self.proc.returncode}; see {log.name}")
            try:
                xmlrpc.client.ServerProxy(self.uri).getSystemState("/harness")
                # /rosout is not started by --core; set run_id like roscore does
                self.set_param("/run_id", f"tb3-test-{self.port}")
                return self
            except OSError:
                time.sleep(0.05)
        self.stop()
        raise TimeoutError(f"rosmaster on port {self.port} did not answer within {timeout} s")

    def set_param(self, name: str, value) -> None:
        xmlrpc.client.ServerProxy(self.uri).setParam("/harness", name, value)

    def _call(self, method: str, *args: Any) -> tuple[int, str, Any]:
        """One call of the ROS master API as caller /harness: its (status code, status message, value)."""
        code, msg, value = getattr(xmlrpc.client.ServerProxy(self.uri), method)("/harness", *args)
        return code, msg, value

    def delete_param(self, name: str) -> bool:
        """Delete a parameter or a whole namespace; False if it was not set."""
        code, _msg, _ = self._call("deleteParam", name)
        return code == 1

    def get_param(self, name: str):
        code, msg, value = self._call("getParam", name)
        if code != 1:
            raise KeyError(f"parameter {name}: {msg}")
        return value

    def system_state(self):
        code, msg, state = self._call("getSystemState")
        return state

    def topics(self) -> list[str]:
        code, msg, topics = self._call("getPublishedTopics", "")
        return [t for t, _ in topics]

    def services(self) -> list[str]:
        return [s for s, _ in self.system_state()[2]]

    def stop(self) -> None:
        if self.proc is not None:
            stop_process(self.proc)
            self.proc = None


def start_node(argv: list[str], master: RosMaster, log_name: str | None = None, env: dict | None = None,
               cwd: str | Path | None = None) -> subprocess.Popen:
    """Start a process (e.g. ["rosrun", "tb3_sim_bullet", "gazebo_sim", "_lockstep:=true"]) against `master`.

    Output goes to <ROS_HOME>/log/<log_name>.out; the process gets its own session so stop_process can
    end it with all its children (roslaunch starts several)."""
    full_env = master.env
    if env:
        full_env.update(env)
    name = log_name or Path(argv[0]).name + "_" + str(int(time.monotonic() * 1000))
    out = open(master.home / "log" / f"{name}.out", "wb")
    proc = subprocess.Popen(argv, env=full_env, stdout=out, stderr=subprocess.STDOUT, cwd=cwd,
                            start_new_session=True)
    proc.log_path = out.name  # type: ignore[attr-defined]
    return proc


def node_output(proc: subprocess.Popen) -> str:
    path = getattr(proc, "log_path", None)
    return Path(path).read_text(errors="replace") if path else ""


def stop_process(proc: subprocess.Popen, timeout: float = 10.0) -> None:
    """SIGINT the process group, then SIGTERM, then SIGKILL; never waits forever. A process that leads no group of
    its own (started without a new session) gets the signals itself."""
    if proc.poll() is not None:
        return
    for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            if proc.poll() is not None:
                return
            try:
                proc.send_signal(sig)
            except ProcessLookupError:
                return
        try:
            proc.wait(wait)
            return
        except subprocess.TimeoutExpired:
            continue


def wait_for_topic(master: RosMaster, topic: str, timeout: float = 20.0, proc: subprocess.Popen | None = None) -> None:
    _wait(lambda: topic in master.topics(), f"topic {topic} to be published", timeout, proc)


def wait_for_service(master: RosMaster, service: str, timeout: float = 20.0,
                     proc: subprocess.Popen | None = None) -> None:
    _wait(lambda: service in master.services(), f"service {service} to be advertised", timeout, proc)


def _wait(cond, what: str, timeout: float, proc: subprocess.Popen | None) -> None:
    deadline = time.monotonic() + timeout
    while True:  # asks at least once, also with timeout 0
        if cond():
            return
        if proc is not None and proc.poll() is not None:
            raise RuntimeError(f"process exited ({proc.returncode}) while waiting for {what}:\n"
                               f"{node_output(proc)[-3000:]}")
        if time.monotonic() >= deadline:
            break
        time.sleep(0.05)
    tail = node_output(proc)[-3000:] if proc is not None else ""
    raise TimeoutError(f"waited {timeout} s for {what}" + (f"; node output:\n{tail}" if tail else ""))


def use_master_in_this_process(master: RosMaster) -> None:
    """Point this process's rospy at `master` (call before rospy.init_node)."""
    for k in ("ROS_MASTER_URI", "ROS_HOSTNAME", "ROS_IP", "ROS_HOME", "ROS_LOG_DIR"):
        os.environ[k] = master.env[k]


SIMULATOR_SERVICES = ("reset_simulation", "get_model_state")  # the node's first and last advertised services


def _arg(value) -> str:
    return ("true" if value else "false") if isinstance(value, bool) else str(value)


def simulator_command(stage: int = 1, *, world: str | None = None, lockstep: bool = True, seed=0,
                      lidar_beams: int | None = None, params: dict | None = None, launch: bool = False,
                      name: str = "gazebo") -> list[str]:
    """The argv that starts the simulator node (what `start_simulator` runs; for tests that expect it to fail).

    rosrun (default): `rosrun tb3_sim_bullet gazebo_sim __name:=NAME _world:=stage_N _lockstep:=.. _seed:=..
    [_lidar_beams:=..] [_KEY:=VALUE for params]`; parameters left out take the node's defaults (see the package
    README). launch=True: `roslaunch --wait tb3_sim_bullet turtlebot3_stage_N.launch lockstep:=.. seed:=.. [world:=..]
    [lidar_beams:=..] [KEY:=VALUE]` (params must be arguments of the launch file, e.g. rviz, real_time_factor)."""
    world_name = world if world is not None else f"stage_{stage}"
    opts = {"lockstep": lockstep, "seed": seed}
    if lidar_beams is not None:
        opts["lidar_beams"] = lidar_beams
    opts.update(params or {})
    if launch:
        if name != "gazebo":
            raise ValueError("the stage launch files name the simulator node `gazebo`")
        if world is not None:
            opts["world"] = world
        return (["roslaunch", "--wait", "tb3_sim_bullet", f"turtlebot3_stage_{stage}.launch"]
                + [f"{k}:={_arg(v)}" for k, v in opts.items()])
    return (["rosrun", "tb3_sim_bullet", "gazebo_sim", f"__name:={name}", f"_world:={world_name}"]
            + [f"_{k}:={_arg(v)}" for k, v in opts.items()])


def start_simulator(master: RosMaster, stage: int = 1, *, world: str | None = None, lockstep: bool = True, seed=0,
                    lidar_beams: int | None = None, use_sim_time: bool | None = None, params: dict | None = None,
                    launch: bool = False, name: str = "gazebo", timeout: float = 60.0, log_name: str | None = None,
                    env: dict | None = None) -> subprocess.Popen:
    """Start the simulator node on `master` and return it once its services are up (/NAME/reset_simulation and
    /NAME/get_model_state); stopped again, and the error raised, if it does not come up within `timeout` s.

    world: stage_1..stage_4 or a world .yaml (default stage_<stage>); lockstep: each /cmd_vel advances one scan
    period; seed: lidar noise seed; lidar_beams: None = the node's default (24); params: further node parameters
    (real_time_factor, scripted_motion, gui, x_pos, y_pos, yaw, noise_seeding, ...; with launch=True: launch file
    arguments such as rviz, rviz_config, robot_description); use_sim_time: True / False sets /use_sim_time on the
    master first, None leaves it as it is (the launch files set it true: launch=True refuses False); launch: start
    through `roslaunch tb3_sim_bullet turtlebot3_stage_<stage>.launch`, as a user does; name: the node's name
    (its services are /NAME/...); env: extra environment (e.g. DISPLAY for rviz).

    The node's private parameters (/NAME/...) left on the parameter server by an earlier simulator are deleted first,
    so that nothing given here is inherited from it. Stop it with `stop_process`."""
    if launch and use_sim_time is False:
        raise ValueError("the stage launch files set /use_sim_time true; use launch=False for use_sim_time=False")
    argv = simulator_command(stage, world=world, lockstep=lockstep, seed=seed, lidar_beams=lidar_beams,
                             params=params, launch=launch, name=name)
    master.delete_param(f"/{name}")
    if use_sim_time is not None:
        master.set_param("/use_sim_time", bool(use_sim_time))
    label = Path(world).stem if world is not None else f"stage_{stage}"
    proc = start_node(argv, master, log_name=log_name or f"simulator_{name}_{label}_{int(time.monotonic() * 1000)}",
                      env=env)
    try:
        deadline = time.monotonic() + timeout
        for service in SIMULATOR_SERVICES:
            wait_for_service(master, f"/{name}/{service}", timeout=max(0.0, deadline - time.monotonic()), proc=proc)
    except BaseException:
        stop_process(proc)
        raise
    return proc
