"""A real ROS 1 master and real nodes for tests, benchmarks and the demo, with timeouts on every wait.

`RosMaster` starts `rosmaster --core` on a free port with its own ROS_HOME and log dir and stops it by PID.
`start_node` runs a project node (rosrun / roslaunch / any argv) against that master; `stop_process` ends it
and its children. `wait_for_topic` / `wait_for_service` poll the master's graph until a deadline and raise
`TimeoutError` naming what they waited for.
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

WORKSPACE = Path(__file__).resolve().parents[1]  # tools/ -> workspace root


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

    def start(self, timeout: float = 20.0) -> "RosMaster":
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

    def get_param(self, name: str):
        code, msg, value = xmlrpc.client.ServerProxy(self.uri).getParam("/harness", name)
        if code != 1:
            raise KeyError(f"parameter {name}: {msg}")
        return value

    def system_state(self):
        code, msg, state = xmlrpc.client.ServerProxy(self.uri).getSystemState("/harness")
        return state

    def topics(self) -> list[str]:
        code, msg, topics = xmlrpc.client.ServerProxy(self.uri).getPublishedTopics("/harness", "")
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
    """SIGINT the process group, then SIGTERM, then SIGKILL; never waits forever."""
    if proc.poll() is not None:
        return
    for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
        try:
            os.killpg(proc.pid, sig)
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
    while time.monotonic() < deadline:
        if cond():
            return
        if proc is not None and proc.poll() is not None:
            raise RuntimeError(f"process exited ({proc.returncode}) while waiting for {what}:\n{node_output(proc)[-3000:]}")
        time.sleep(0.05)
    tail = node_output(proc)[-3000:] if proc is not None else ""
    raise TimeoutError(f"waited {timeout} s for {what}" + (f"; node output:\n{tail}" if tail else ""))


def use_master_in_this_process(master: RosMaster) -> None:
    """Point this process's rospy at `master` (call before rospy.init_node)."""
    for k in ("ROS_MASTER_URI", "ROS_HOSTNAME", "ROS_IP", "ROS_HOME", "ROS_LOG_DIR"):
        os.environ[k] = master.env[k]


def start_lockstep_simulator(master: RosMaster, stage: int, timeout: float = 60.0) -> subprocess.Popen:
    """`roslaunch tb3_sim_bullet turtlebot3_stage_N.launch lockstep:=true` on `master`, returned once its
    reset service is up (stopped again if it does not come up)."""
    proc = start_node(["roslaunch", "--wait", "tb3_sim_bullet", f"turtlebot3_stage_{stage}.launch", "lockstep:=true"],
                      master, log_name=f"simulator_stage_{stage}")
    try:
        wait_for_service(master, "/gazebo/reset_simulation", timeout=timeout, proc=proc)
    except BaseException:
        stop_process(proc)
        raise
    return proc
