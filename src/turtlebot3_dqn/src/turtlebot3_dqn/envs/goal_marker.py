"""`Respawn`: the goal marker over ROS (the reference's respawnGoal.py, section 5), without busy-waiting.

    respawn = Respawn(timeout=10.0)
    respawn.spawn_goal(x, y); respawn.delete_goal()

Where the goal goes is the episode engine's business (env_core.Env with a sampler of goals.py); this class only puts
the marker there and takes it away.

The goal SDF is the one shipped with the simulator (`tb3_sim_bullet/models/goal_box/model.sdf`, found with rospkg or
`tb3_sim_bullet.paths`), spawned as model `goal` through /gazebo/spawn_sdf_model. After a spawn or delete the
respawner waits on /gazebo/model_states (persistent subscriber, condition variable) until the goal shows up / is
gone, for at most `timeout` s. When the simulator publishes no model_states meanwhile (lockstep between steps,
paused), /gazebo/get_model_state is asked instead.
"""
from __future__ import annotations

import threading
import time
from pathlib import Path

import rospy
from gazebo_msgs.msg import ModelStates
from gazebo_msgs.srv import DeleteModel, GetModelState, SpawnModel
from geometry_msgs.msg import Pose

GOAL_NAME = "goal"


def goal_sdf_path() -> Path:
    try:  # tb3_sim_bullet's own lookup, or (a ROS install without its Python package on the path) rospkg's
        from tb3_sim_bullet.paths import goal_box_sdf
        return Path(goal_box_sdf())
    except ImportError:
        import rospkg
        return Path(rospkg.RosPack().get_path("tb3_sim_bullet")) / "models" / "goal_box" / "model.sdf"


class RespawnError(RuntimeError):
    pass


class Respawn:
    def __init__(self, timeout: float = 10.0, quiet_period: float = 0.05):
        self.modelPath = str(goal_sdf_path())
        self.model = Path(self.modelPath).read_text()
        self.modelName = GOAL_NAME
        self.timeout = float(timeout)
        self.quiet_period = float(quiet_period)
        self._cond = threading.Condition()
        self._states_count = 0
        self.check_model = False  # reference name: is a model `goal` listed in the last model_states
        self.sub_model = rospy.Subscriber("gazebo/model_states", ModelStates, self.checkModel, queue_size=5)
        for name in ("gazebo/spawn_sdf_model", "gazebo/delete_model", "gazebo/get_model_state"):
            try:
                rospy.wait_for_service(name, timeout=self.timeout)
            except rospy.ROSException:
                raise RespawnError(f"service /{name} not available after {self.timeout:.0f} s") from None
        self.spawn_proxy = rospy.ServiceProxy("gazebo/spawn_sdf_model", SpawnModel)
        self.delete_proxy = rospy.ServiceProxy("gazebo/delete_model", DeleteModel)
        self.get_state_proxy = rospy.ServiceProxy("gazebo/get_model_state", GetModelState)

    def checkModel(self, model) -> None:  # noqa: N802 - reference name
        with self._cond:
            self.check_model = self.modelName in model.name
            self._states_count += 1
            self._cond.notify_all()

    def _listed_by_service(self) -> bool:
        try:
            return bool(self.get_state_proxy(self.modelName, "").success)
        except rospy.ServiceException:
            return not self.check_model  # cannot tell; let the topic decide

    def _wait_listed(self, listed: bool, what: str) -> None:
        """Wait until /gazebo/model_states agrees that the goal is (not) there.

        A simulator that publishes no model_states meanwhile (lockstep between steps, paused) is asked through
        /gazebo/get_model_state instead, after `quiet_period` s without a message."""
        start = time.monotonic()
        next_ask = start + self.quiet_period
        with self._cond:
            count0 = self._states_count
            while not (self._states_count > count0 and self.check_model == listed):
                now = time.monotonic()
                if now >= next_ask:
                    self._cond.release()
                    try:
                        agrees = self._listed_by_service() == listed
                    finally:
                        self._cond.acquire()
                    if agrees and self._states_count == count0:
                        return
                    next_ask = time.monotonic() + 10 * self.quiet_period
                if now - start > self.timeout or rospy.is_shutdown():
                    raise RespawnError(f"goal not {what} in /gazebo/model_states after {self.timeout:.0f} s")
                self._cond.wait(0.01)

    def spawn_goal(self, x: float, y: float) -> None:
        pose = Pose()
        pose.position.x, pose.position.y = float(x), float(y)
        try:
            resp = self.spawn_proxy(self.modelName, self.model, "robotos_name_space", pose, "world")
        except rospy.ServiceException as exc:
            raise RespawnError(f"spawn_sdf_model failed: {exc}") from None
        if not resp.success:
            raise RespawnError(f"spawn_sdf_model refused the goal: {resp.status_message}")
        self._wait_listed(True, "listed")

    def delete_goal(self) -> None:
        try:
            resp = self.delete_proxy(self.modelName)
        except rospy.ServiceException as exc:
            raise RespawnError(f"delete_model failed: {exc}") from None
        if resp.success:
            self._wait_listed(False, "removed")
        # success False: there was no goal (first call), nothing to wait for
