"""The ROS face of the simulator: Gazebo's topics and services (node `gazebo`) over a `Simulator`.

Two timing modes. Real time: a loop ticks the simulator at real_time_factor x wall speed (0 = as fast as it can) and
publishes /clock, /odom, /tf, /gazebo/model_states every tick and /scan every 6th tick. Lockstep: every /cmd_vel
message advances exactly one scan period (6 ticks, published as above but /clock only at the period's end) in the
subscriber's thread and ends with the scan; a reset publishes a scan at once. Nothing is published when nobody
listens, but the scan noise is drawn at every scan time all the same, so the noise sequence never depends on who is
connected. /clock never reads 0 (clock.clock_ticks: one tick at the start and after a reset, as Gazebo's first
step), and a new /clock subscriber is sent the current time at once, so that a use_sim_time node (a `rosbag
record`) starts without waiting for the next command of a lockstep client.
"""
import math
import socket
import struct
import sys
import threading
import time
import warnings
import xmlrpc.client
from typing import NoReturn

import rosgraph
import rosgraph.names
import rospy
import rospy.impl.simtime
import rospy.impl.tcpros_pubsub
from gazebo_msgs.msg import ModelState, ModelStates
from gazebo_msgs.srv import (
    DeleteModel,
    DeleteModelResponse,
    GetModelProperties,
    GetModelPropertiesResponse,
    GetModelState,
    GetModelStateResponse,
    GetWorldProperties,
    GetWorldPropertiesResponse,
    SetModelState,
    SetModelStateResponse,
    SpawnModel,
    SpawnModelResponse,
)
from geometry_msgs.msg import Pose, TransformStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_srvs.srv import Empty, EmptyResponse
from tf2_msgs.msg import TFMessage

from .clock import LOCKSTEP_TICKS, SCAN_PERIOD_TICKS, TICK, clock_ticks, ticks_to_stamp
from .errors import SimError
from .private_params import private_names, unknown_params_message
from .ros_extras import ANNOUNCED_PARAMS, Announcer
from .world import load_world

_NO_MASTER = ("gazebo_sim: no ROS master at {uri} (ROS_MASTER_URI); start one with `roscore` first, or use "
              "`roslaunch tb3_sim_bullet turtlebot3_stage_1.launch`, which starts one")


def master_online(timeout=3.0):
    old = socket.getdefaulttimeout()
    socket.setdefaulttimeout(timeout)
    try:
        return rosgraph.is_master_online()
    finally:
        socket.setdefaulttimeout(old)


def main(argv=None):
    """Entry point of nodes/gazebo_sim. Returns the exit code."""
    if not master_online():
        print(_NO_MASTER.format(uri=rosgraph.get_master_uri()), file=sys.stderr)
        return 1
    other = running_simulator(argv)
    if other:
        print(f"gazebo_sim: a simulator node {other} is already running on this master ({rosgraph.get_master_uri()}); "
              "a second one would replace it. Use the running one (e.g. `simulator:=false` on the workspace's infer "
              "launch files, or `rosrun turtlebot3_dqn tb3_drl.py ...`), or stop it first", file=sys.stderr)
        return 1
    rospy.init_node("gazebo", argv=argv)
    try:
        node = GazeboNode.from_params()
    except Exception as e:  # bad world file, bad parameter, no display for the GUI: one clear line
        rospy.logfatal(f"gazebo_sim: {e}")
        return 1
    try:
        node.run()
    finally:
        node.close()
    return 0


def running_simulator(argv=None, timeout=3.0):
    """The name of a live node with this node's name (default /gazebo) on the master, or "" (a node registering
    under a taken name makes the master shut the other one down: refuse before that)."""
    argv = list(argv or [])
    name = next((a.split(":=", 1)[1] for a in argv if a.startswith("__name:=")), "gazebo")
    full = rosgraph.names.ns_join(rosgraph.names.get_ros_namespace(argv=argv), name)
    old = socket.getdefaulttimeout()
    socket.setdefaulttimeout(timeout)
    try:
        uri = rosgraph.Master("/gazebo_sim_probe").lookupNode(full)
        xmlrpc.client.ServerProxy(uri).getPid("/gazebo_sim_probe")  # alive, not a stale registration
        return full
    except Exception:  # noqa: BLE001 - unknown node, or its URI does not answer: nothing running
        return ""
    finally:
        socket.setdefaulttimeout(old)


def timing_line(lockstep):
    """The one line that says at the start how time runs and which argument changes it."""
    if lockstep:
        return ("lockstep: each /cmd_vel message advances the simulation by one 0.2 s scan period, and it stands "
                "still in between; lockstep:=false (launch files) or _lockstep:=false (rosrun) runs it in real time")
    return ("real time: the simulation runs by itself at real_time_factor, as Gazebo; lockstep:=true (launch "
            "files) or _lockstep:=true (rosrun) advances it by one 0.2 s scan period per /cmd_vel message instead")


# every private param the node reads, read only through the helpers below (which refuse a name not listed here), so
# that the check for unknown params (`_bogus:=1`, a typo) cannot drift from what the node reads
PARAMS = ("world", "model", "x_pos", "y_pos", "yaw", "seed", "lidar_beams", "gui", "scripted_motion", "noise_seeding",
          "lockstep", "real_time_factor", "publish_scan_tf")


def _get(name, default):
    if name not in PARAMS:
        raise AssertionError(f"ros_bridge reads ~{name}, which PARAMS does not list")
    return rospy.get_param("~" + name, default)


def _param(name, typ, default, minimum=None):
    """A private param converted to `typ` (int: integral; float: finite; >= `minimum` when given), or a ValueError
    naming it (`_seed:=abc` is not an integer, `_x_pos:=nan` is not a finite number)."""
    value = _get(name, default)
    kind = "an integer" if typ is int else "a finite number"
    try:
        out = _number(value, typ)
    except (TypeError, ValueError, OverflowError):
        _refuse(name, f"_{name}:={value!r} is not {kind}")
    if minimum is not None and out < minimum:
        _refuse(name, f"_{name}:={value!r} must be {kind} >= {minimum}")
    return out


def _refuse(name, message) -> NoReturn:
    """ValueError(message), after deleting the refused param: the next start on this master does not inherit it."""
    if rospy.has_param("~" + name):
        rospy.delete_param("~" + name)
    raise ValueError(message)


def _number(value, typ):
    """`value` as an int (an int, an integral float or an integer's text) or a finite float; ValueError otherwise."""
    if isinstance(value, bool):
        raise ValueError(value)
    if typ is int:
        if isinstance(value, float):
            if not value.is_integer():
                raise ValueError(value)
            return int(value)
        return int(value)  # an int, or text: "1.5", "nan" and "abc" raise
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(value)
    return out


def _text(name, default):
    return str(_get(name, default) or "").strip()


def _flag(name, default):
    return bool(_get(name, default))


def _pose_param(name):
    """A spawn-pose param as a float; None when unset or empty (turtlebot3_world.launch's default: the world's)."""
    value = _get(name, None)
    return None if value is None or value == "" else _param(name, float, None)


def check_known_params():
    """Refuse private params the node does not read (PARAMS; the announced ones it sets itself are no unknown ones):
    ValueError naming them, after deleting them from the server so that the next start is not refused for them."""
    given = private_names(rospy.get_param_names(), rospy.get_name())
    announced = ANNOUNCED_PARAMS if rospy.get_name() == "/gazebo" else ()
    message = unknown_params_message(given, PARAMS, announced)
    if message:
        for name in given:
            if name not in PARAMS and name not in announced:
                rospy.delete_param("~" + name)
        raise ValueError(message)


def _low_latency_sockets():
    """Publish with TCP_NODELAY on every connection, not only for subscribers that ask for it.

    rospy sets TCP_NODELAY only when the subscriber requests it, and the reference scripts do not. Without it a
    message written while the previous one is unacknowledged waits (Nagle) for the subscriber's delayed ACK, up to
    40 ms, when the client runs on another machine; on loopback Linux acknowledges at once, so this makes no
    measurable difference there."""
    tp = rospy.impl.tcpros_pubsub
    original = tp._configure_pub_socket
    if getattr(original, "_tb3_nodelay", False):
        return

    def configure(sock, is_tcp_nodelay):
        original(sock, True)
    configure._tb3_nodelay = True
    tp._configure_pub_socket = configure


def _own_clock():
    """With use_sim_time rospy subscribes this node to /clock, i.e. to itself: every tick would be sent back to us
    and parsed. Drop that subscription; run() sets this process's ROS time directly instead. Returns whether it
    did (so the caller knows to set the time)."""
    st = rospy.impl.simtime
    sub = getattr(st, "_clock_sub", None)
    if sub is None:
        return False
    sub.unregister()
    st._clock_sub = None
    return True


def _cork(publishers):
    """Hold back the publishers' TCP segments (Linux TCP_CORK) so that the six ticks of a lockstep period go out
    as one burst per connection: one wake-up of each subscriber instead of six."""
    socks = []
    if not hasattr(socket, "TCP_CORK"):
        return socks
    for pub in publishers:
        for c in list(getattr(pub.impl, "connections", ())):
            s = getattr(c, "socket", None)
            if s is not None:
                try:
                    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_CORK, 1)
                    socks.append(s)
                except OSError:
                    pass
    return socks


def _uncork(socks):
    for s in socks:
        try:
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_CORK, 0)
        except OSError:
            pass


_HEAD, _SEVEN, _SIX = struct.Struct("<3I"), struct.Struct("<7d"), struct.Struct("<6d")


class _FastOdometry(Odometry):
    """An Odometry whose frame ids and covariances are packed once (freeze()); same type, md5 and bytes."""
    __slots__ = ("_frames", "_pcov", "_tcov")

    def freeze(self):
        f, c = self.header.frame_id.encode(), self.child_frame_id.encode()
        self._frames = struct.pack(f"<I{len(f)}sI{len(c)}s", len(f), f, len(c), c)
        self._pcov = struct.pack("<36d", *self.pose.covariance)
        self._tcov = struct.pack("<36d", *self.twist.covariance)

    def serialize(self, buff):
        h = self.header
        buff.write(_HEAD.pack(h.seq, h.stamp.secs, h.stamp.nsecs))
        buff.write(self._frames)
        p, o = self.pose.pose.position, self.pose.pose.orientation
        buff.write(_SEVEN.pack(p.x, p.y, p.z, o.x, o.y, o.z, o.w))
        buff.write(self._pcov)
        lin, ang = self.twist.twist.linear, self.twist.twist.angular
        buff.write(_SIX.pack(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z))
        buff.write(self._tcov)


class _ClockToNewcomers(rospy.SubscribeListener):
    """Sends a new /clock subscriber the current time at once. In lockstep /clock is published only when a command
    advances the simulator, and a roscpp node under use_sim_time (`rosbag record`) waits for its first /clock
    before it does anything (rosbag: "Still waiting for valid time...")."""

    def __init__(self, node):
        super().__init__()
        self.node = node

    def peer_subscribe(self, topic_name, topic_publish, peer_publish):
        try:
            self.node.send_clock(peer_publish)
        except Exception as e:  # noqa: BLE001 - a failed courtesy message must not break the connection
            rospy.logdebug(f"gazebo_sim: /clock to a new subscriber: {type(e).__name__}: {e}")


class _FairLock:
    """A lock whose holder can see that others are waiting (the free-running loop then yields to them)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._count_lock = threading.Lock()
        self.waiting = 0

    def __enter__(self):
        with self._count_lock:
            self.waiting += 1
        self._lock.acquire()
        with self._count_lock:
            self.waiting -= 1
        return self

    def __exit__(self, *exc):
        self._lock.release()


class GazeboNode:
    def __init__(self, sim, lockstep=False, real_time_factor=1.0, publish_scan_tf=True):
        self.sim = sim
        self.lockstep = bool(lockstep)
        self.rtf = float(real_time_factor)
        if not (self.rtf >= 0.0 and math.isfinite(self.rtf)):
            raise ValueError(f"~real_time_factor must be a finite number >= 0, got {real_time_factor}")
        self._scan_every = SCAN_PERIOD_TICKS
        self.paused = False
        self._lock = _FairLock()
        self._reanchor = True      # the real-time pacing restarts from now (after reset / unpause)
        self._set_time = _own_clock()
        _low_latency_sockets()
        self._build_messages(publish_scan_tf)
        self._advertise()

    def _build_messages(self, publish_scan_tf):
        """The published messages, built once and refilled (publish serialises synchronously, so reuse is safe)."""
        sim = self.sim
        self._stamp = rospy.Time(0, 0)
        self._clock = Clock(clock=rospy.Time(*ticks_to_stamp(clock_ticks(0))))  # /clock: never 0 (clock_ticks)
        odom = _FastOdometry()
        odom.header.frame_id, odom.child_frame_id = "odom", "base_footprint"
        odom.header.stamp = self._stamp
        cov = [0.0] * 36
        for i, c in enumerate((1e-5, 1e-5, 1e12, 1e12, 1e12, 1e-3)):
            cov[7 * i] = c
        odom.pose.covariance = tuple(cov)
        odom.twist.covariance = tuple(cov)   # gazebo_ros_diff_drive uses the same diagonal for both
        odom.freeze()
        self._odom = odom
        base = TransformStamped()
        base.header.frame_id, base.child_frame_id, base.header.stamp = "odom", "base_footprint", self._stamp
        scan_tf = TransformStamped()
        lds = sim.robot_model.lds
        scan_tf.header.frame_id, scan_tf.child_frame_id, scan_tf.header.stamp = "base_footprint", lds.frame, self._stamp
        mx, my, mz = sim.robot_model.scan_offset
        scan_tf.transform.translation.x, scan_tf.transform.translation.y, scan_tf.transform.translation.z = mx, my, mz
        scan_tf.transform.rotation.w = 1.0
        self._tf_base = base
        # without the scan transform when robot_state_publisher publishes the URDF's (base_link -> base_scan)
        self._tf = TFMessage(transforms=[base, scan_tf] if publish_scan_tf else [base])
        cfg = sim.lidar
        scan = LaserScan()
        scan.header.frame_id, scan.header.stamp = lds.frame, self._stamp
        scan.angle_min, scan.angle_max, scan.angle_increment = cfg.angle_min, cfg.angle_max, cfg.angle_increment
        scan.time_increment, scan.scan_time = 0.0, 0.0
        scan.range_min, scan.range_max = cfg.range_min, cfg.range_max
        scan.intensities = [0.0] * cfg.samples
        self._scan = scan
        self._ms = ModelStates()
        self._ms_names = None

    def _advertise(self):
        """Gazebo's publishers, the extras (/gazebo/world, /joint_states, /gazebo/markers), subscribers and
        services."""
        with warnings.catch_warnings():
            # queue_size=None: synchronous writes from the simulating thread, the lowest latency for lockstep
            warnings.simplefilter("ignore")
            self.pub_clock = rospy.Publisher("/clock", Clock, queue_size=None,
                                             subscriber_listener=_ClockToNewcomers(self))
            self.pub_odom = rospy.Publisher("odom", Odometry, queue_size=None)
            self.pub_scan = rospy.Publisher("scan", LaserScan, queue_size=None)
            self.pub_tf = rospy.Publisher("/tf", TFMessage, queue_size=None)
            self.pub_states = rospy.Publisher("~model_states", ModelStates, queue_size=None)
        self._extras = Announcer(self.sim)
        self._subs = [
            # every command: one period each
            rospy.Subscriber("cmd_vel", Twist, self._on_cmd_vel, queue_size=None, tcp_nodelay=True),
            rospy.Subscriber("~set_model_state", ModelState, self._on_set_model_state_topic, queue_size=10,
                             tcp_nodelay=True),
        ]
        self._srvs = [
            rospy.Service("~reset_simulation", Empty, lambda req: self._reset(True)),
            rospy.Service("~reset_world", Empty, lambda req: self._reset(False)),
            rospy.Service("~pause_physics", Empty, lambda req: self._pause(True)),
            rospy.Service("~unpause_physics", Empty, lambda req: self._pause(False)),
            rospy.Service("~spawn_sdf_model", SpawnModel, self._spawn),
            rospy.Service("~delete_model", DeleteModel, self._delete),
            rospy.Service("~set_model_state", SetModelState, self._set_state),
            rospy.Service("~get_world_properties", GetWorldProperties, self._world_properties),
            rospy.Service("~get_model_properties", GetModelProperties, self._model_properties),
            rospy.Service("~get_model_state", GetModelState, self._get_state),
        ]

    @classmethod
    def from_params(cls):
        # local: pybullet prints its build banner on import, which the one-line "no ROS master" refusal of main()
        # must not carry; it loads once a node is really built
        from .simulator import Simulator
        check_known_params()
        seed, beams = _param("seed", int, 0, minimum=0), _param("lidar_beams", int, 24, minimum=1)
        real_time_factor = _param("real_time_factor", float, 1.0, minimum=0)
        pose = _pose_param("x_pos"), _pose_param("y_pos"), _pose_param("yaw")  # all checked before the world loads
        world = load_world(_text("world", "stage_1"))
        world = world.with_robot_pose(*pose)
        model = _text("model", "")
        if model:  # the launch files' `model` (TURTLEBOT3_MODEL) replaces the world's robot
            world = world.with_robot_model(model)
        sim = Simulator(world, seed=seed, lidar_beams=beams, gui=_flag("gui", False),
                        scripted_motion=_flag("scripted_motion", True), noise_seeding=_text("noise_seeding", "fixed"))
        try:
            node = cls(sim, lockstep=_flag("lockstep", False), real_time_factor=real_time_factor,
                       publish_scan_tf=_flag("publish_scan_tf", True))
        except Exception:
            sim.close()
            raise
        mode = "lockstep" if node.lockstep else f"real time x{node.rtf:g}" if node.rtf else "as fast as possible"
        rospy.loginfo(f"gazebo_sim: world {world.name} ({world.path}), robot {sim.robot_name} "
                      f"({sim.robot_model.name}), {mode}, seed {sim.seed}, "
                      f"{sim.lidar.samples} beams, scripted motion {'on' if sim.scripted_motion else 'off'}, "
                      f"lidar noise reseeded {sim.noise_seeding.replace('_', ' ')}")
        rospy.loginfo("gazebo_sim: " + timing_line(node.lockstep))
        return node

    # -- publishing (called with the lock held) --------------------------------------------------------------------
    def _listeners(self):
        """Which tick topics have subscribers (asked once per lockstep period, once per tick otherwise)."""
        return (self.pub_clock.get_num_connections() > 0, self.pub_odom.get_num_connections() > 0,
                self.pub_tf.get_num_connections() > 0, self.pub_states.get_num_connections() > 0)

    def _set_ros_time(self):
        if self._set_time:
            c = self._clock.clock
            rospy.rostime._set_rostime(rospy.Time(c.secs, c.nsecs))

    def send_clock(self, peer_publish):
        """Send the current /clock to one new subscriber (see _ClockToNewcomers)."""
        with self._lock:
            peer_publish(Clock(clock=rospy.Time(*ticks_to_stamp(clock_ticks(self.sim.ticks)))))

    def _publish_tick(self, listeners=None):
        st, ticks = self._stamp, self.sim.ticks
        st.secs, st.nsecs = ticks_to_stamp(ticks)
        c = self._clock.clock
        c.secs, c.nsecs = ticks_to_stamp(clock_ticks(ticks))
        if listeners is None:
            listeners = self._listeners()
            self._set_ros_time()
        clock, odom, tf, states = listeners
        if clock:
            self.pub_clock.publish(self._clock)
        if odom or tf:
            x, y, yaw = self.sim.robot_pose()
            qz, qw = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
            if odom:
                o = self._odom
                pp, q = o.pose.pose.position, o.pose.pose.orientation
                pp.x, pp.y, q.z, q.w = x, y, qz, qw
                vx, vy, w = self.sim.robot_twist()
                t = o.twist.twist
                t.linear.x, t.linear.y, t.angular.z = vx, vy, w
                self.pub_odom.publish(o)
            if tf:
                tr = self._tf_base.transform
                tr.translation.x, tr.translation.y, tr.rotation.z, tr.rotation.w = x, y, qz, qw
                self.pub_tf.publish(self._tf)
        if states:
            self._publish_model_states()

    def _publish_model_states(self):
        states = self.sim.model_states()
        names = [s[0] for s in states]
        ms = self._ms
        if names != self._ms_names:
            self._ms_names = names
            ms.name = names
            ms.pose = [Pose() for _ in names]
            ms.twist = [Twist() for _ in names]
        for (_, p, v), pose, tw in zip(states, ms.pose, ms.twist):
            pose.position.x, pose.position.y, pose.position.z = p[0], p[1], p[2]
            o = pose.orientation
            o.x, o.y, o.z, o.w = p[3], p[4], p[5], p[6]
            tw.linear.x, tw.linear.y, tw.linear.z = v[0], v[1], v[2]
            tw.angular.x, tw.angular.y, tw.angular.z = v[3], v[4], v[5]
        self.pub_states.publish(ms)

    def _publish_scan(self):
        ranges = self.sim.scan()  # always: the noise sequence must not depend on who listens
        try:
            self._extras.publish(self._stamp)
        except Exception as e:  # the extras must never cost a client its scan
            rospy.logwarn_throttle(5.0, f"gazebo_sim: markers / joint states: {type(e).__name__}: {e}")
        if self.pub_scan.get_num_connections():
            self._scan.ranges = ranges.tolist()
            self.pub_scan.publish(self._scan)

    def _advance_period(self):
        listeners = self._listeners()
        corked = _cork([self.pub_clock, self.pub_odom, self.pub_tf, self.pub_states])
        # /clock only at the period's end: nothing waits on sim time inside a lockstep period, and a use_sim_time
        # client (every rospy node under the launch files) would otherwise parse six clock messages per step
        inner = (False,) + tuple(listeners[1:])
        try:
            for i in range(LOCKSTEP_TICKS):
                self.sim.tick()
                self._publish_tick(listeners if i == LOCKSTEP_TICKS - 1 else inner)
        finally:
            _uncork(corked)  # the period's messages leave as one burst per connection, before the scan
        self._set_ros_time()
        self._publish_scan()

    # -- inputs -----------------------------------------------------------------------------------------------
    def _on_cmd_vel(self, msg):
        v, w = msg.linear.x, msg.angular.z
        finite = math.isfinite(v) and math.isfinite(w)
        if not finite:
            rospy.logwarn_throttle(5.0, f"gazebo_sim: ignoring non-finite cmd_vel (v={v}, w={w}); the last "
                                              "command is kept")
        with self._lock:
            if finite:
                self.sim.set_cmd(v, w)
            if self.lockstep and not self.paused:
                self._advance_period()  # one period per message, so a lockstep client always gets its scan

    def _on_set_model_state_topic(self, msg):
        ok, why = self._apply_model_state(msg)
        if not ok:
            rospy.logwarn_throttle(5.0, f"gazebo_sim: /gazebo/set_model_state: {why}")

    def _apply_model_state(self, ms):
        p, o, t = ms.pose.position, ms.pose.orientation, ms.twist
        try:
            with self._lock:
                note = self.sim.set_model_state(
                    ms.model_name, (p.x, p.y, p.z, o.x, o.y, o.z, o.w),
                    (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z),
                    reference_frame=ms.reference_frame)
            if note:
                rospy.loginfo(f"gazebo_sim: {note}")
            return True, "SetModelState: set model state done"
        except SimError as e:
            return False, f"SetModelState: {e}"
        except Exception as e:  # never let a request kill the simulator
            return False, f"SetModelState: {type(e).__name__}: {e}"

    def _model_list_changed(self):
        """In lockstep time only moves on /cmd_vel; a client waiting on model_states to see a spawn or a delete
        (the reference's Respawn does) is told at once."""
        if self.lockstep and self.pub_states.get_num_connections():
            self._publish_model_states()

    # -- services ---------------------------------------------------------------------------------------------
    def _reset(self, reset_time):
        try:
            with self._lock:
                self.sim.reset(reset_time=reset_time)
                self._reanchor = True
                self._publish_tick()
                if self.lockstep:
                    self._publish_scan()
        except Exception as e:
            rospy.logerr(f"gazebo_sim: reset failed: {type(e).__name__}: {e}")
        return EmptyResponse()

    def _pause(self, paused):
        with self._lock:
            self.paused = paused
            self._reanchor = True
        return EmptyResponse()

    def _spawn(self, req):
        p, o = req.initial_pose.position, req.initial_pose.orientation
        try:
            with self._lock:
                self.sim.spawn_sdf(req.model_name, req.model_xml, (p.x, p.y, p.z, o.x, o.y, o.z, o.w),
                                   reference_frame=req.reference_frame)
                self._model_list_changed()
            return SpawnModelResponse(True, f"SpawnModel: Successfully spawned entity {req.model_name}")
        except SimError as e:
            return SpawnModelResponse(False, f"SpawnModel: Failure - {e}")
        except Exception as e:
            return SpawnModelResponse(False, f"SpawnModel: Failure - {type(e).__name__}: {e}")

    def _delete(self, req):
        try:
            with self._lock:
                self.sim.delete_model(req.model_name)
                self._model_list_changed()
            return DeleteModelResponse(True, f"DeleteModel: successfully deleted model {req.model_name}")
        except SimError as e:
            return DeleteModelResponse(False, f"DeleteModel: {e}")
        except Exception as e:
            return DeleteModelResponse(False, f"DeleteModel: {type(e).__name__}: {e}")

    def _set_state(self, req):
        ok, why = self._apply_model_state(req.model_state)
        return SetModelStateResponse(ok, why)

    def _world_properties(self, req):
        """As gazebo_ros: the sim time of the state (0 right after a reset, before the first step), every model by
        name, and rendering_enabled true (gazebo_ros always says so)."""
        with self._lock:
            sim_time, names = self.sim.time, self.sim.model_names()
        return GetWorldPropertiesResponse(sim_time=sim_time, model_names=names, rendering_enabled=True, success=True,
                                          status_message="GetWorldProperties: got properties")

    def _model_properties(self, req):
        """As gazebo_ros (properties.py says what the bodies, collisions and joints of a model are here); no model
        has a parent, a child model or a canonical body name."""
        try:
            with self._lock:
                props = self.sim.model_properties(req.model_name)
        except SimError:
            return GetModelPropertiesResponse(success=False,
                                              status_message="GetModelProperties: model does not exist")
        return GetModelPropertiesResponse(body_names=list(props.body_names), geom_names=list(props.geom_names),
                                          joint_names=list(props.joint_names), is_static=props.is_static,
                                          success=True, status_message="GetModelProperties: got properties")

    def _get_state(self, req):
        resp = GetModelStateResponse()
        try:
            with self._lock:
                pose, tw = self.sim.get_model_state(req.model_name, req.relative_entity_name)
                secs, nsecs = ticks_to_stamp(self.sim.ticks)
        except SimError as e:
            resp.success, resp.status_message = False, f"GetModelState: {e}"
            return resp
        except Exception as e:
            resp.success, resp.status_message = False, f"GetModelState: {type(e).__name__}: {e}"
            return resp
        resp.header.stamp = rospy.Time(secs, nsecs)
        resp.header.frame_id = req.relative_entity_name
        pp, o = resp.pose.position, resp.pose.orientation
        pp.x, pp.y, pp.z, o.x, o.y, o.z, o.w = pose
        t = resp.twist
        t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z = tw
        resp.success, resp.status_message = True, "GetModelState: got properties"
        return resp

    # -- main loop --------------------------------------------------------------------------------------------
    def run(self):
        with self._lock:
            self._publish_tick()
            if self.lockstep:
                self._publish_scan()
        if self.lockstep:
            while not rospy.is_shutdown():
                time.sleep(0.1)  # the work happens in the /cmd_vel callback
            return
        period = self.sim_tick_wall()
        anchor_wall, anchor_tick = 0.0, 0
        while not rospy.is_shutdown():
            if self.paused:
                time.sleep(0.01)
                continue
            with self._lock:
                if self.paused:
                    continue
                self.sim.tick()
                self._publish_tick()
                if self.sim.ticks % self._scan_every == 0:
                    self._publish_scan()
                ticks = self.sim.ticks
                if self._reanchor:
                    anchor_wall, anchor_tick, self._reanchor = time.monotonic(), ticks, False
            if period:
                delay = anchor_wall + (ticks - anchor_tick) * period - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                elif delay < -0.25:
                    self._reanchor = True  # fell behind (e.g. the machine is busy): do not rush to catch up
            elif self._lock.waiting:
                time.sleep(0.0002)  # let a waiting service / subscriber thread take the lock

    def sim_tick_wall(self):
        """Wall seconds per tick at the set real-time factor (0 = as fast as possible)."""
        return TICK / self.rtf if self.rtf > 0 else 0.0

    def close(self):
        for s in self._srvs:
            s.shutdown("closing")
        for s in self._subs:
            s.unregister()
        self.sim.close()
