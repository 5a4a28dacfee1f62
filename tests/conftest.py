"""Shared fixtures: a real rosmaster on a free port, started nodes stopped at teardown, an in-process rospy client;
and the test kinds (unit / ros / gui / slow), their check and the xdist grouping, from tests/kinds.py."""
import pytest

import turtlebot3_dqn  # noqa: F401  (first: pins torch's and MKL's portable kernels before any test computes)

# The workspace's packages come from the .venv (tools/setup.sh writes a .pth) or a sourced workspace; the test
# helpers of tests/ and bench/ are on sys.path through pytest.ini (`pythonpath`).
from tb3_sim_bullet.harness import RosMaster, start_node, stop_process, use_master_in_this_process

import kinds
from kinds import _kind_is_right  # noqa: F401  (autouse: only ros tests start rosmaster, only gui tests Xvfb / Qt)


def pytest_addoption(parser):
    kinds.add_options(parser)


def pytest_configure(config):
    if not hasattr(config, "workerinput"):  # the controller (or a run without xdist) prints the suite's wall time
        config.pluginmanager.register(kinds.Clock(config.getoption("--record-durations")), "tb3-clock")


def pytest_collection_modifyitems(config, items):
    kinds.modify_items(config, items)


def _not_unit(request):
    if not request.node.get_closest_marker("ros"):
        pytest.fail(f"{request.node.nodeid} uses a rosmaster but is not marked ros (see tests/kinds.py)", pytrace=False)


_KEPT_WINDOWS = []  # windows shown by tests, hidden and kept until the worker exits: see keep_window


@pytest.fixture
def keep_window(qtbot):
    """`keep_window(w)`: a window the test shows, hidden and kept alive after the test instead of closed and deleted.
    pytest-qt's addWidget closes and deleteLater()s it; a pyqtgraph window's items were then freed while Qt still had
    paint or resize events queued for them, and a later test's event processing crashed on them (AxisItem "wrapped
    C/C++ object has been deleted" in GraphicsView.paintEvent, then a segfault of the xdist worker, beside a CPU hog;
    LabelItem.resizeEvent / PlotCurveItem.paint before). A hidden widget gets no such events."""
    shown = []
    yield shown.append
    for w in shown:
        w.hide()
        _KEPT_WINDOWS.append(w)
    qtbot.wait(0)  # the hide events are handled here, inside this test's teardown


@pytest.fixture(scope="session")
def ros_master():
    """One real master for the session (one per xdist worker); tests must stop the nodes they start (use `nodes`)."""
    master = RosMaster().start()
    use_master_in_this_process(master)
    yield master
    master.stop()


@pytest.fixture
def fresh_master(request):
    """A master of the test's own (for tests that need an empty graph or parameter server)."""
    _not_unit(request)
    master = RosMaster().start()
    yield master
    master.stop()


@pytest.fixture
def nodes(request, ros_master):
    """`nodes.start(argv, ...)` starts a process against the session master; all are stopped at teardown."""
    _not_unit(request)
    started = []

    class Starter:
        master = ros_master

        def start(self, argv, master=None, **kw):
            proc = start_node(argv, master or ros_master, **kw)
            started.append(proc)
            return proc

    yield Starter()
    for proc in reversed(started):
        stop_process(proc)


@pytest.fixture(scope="session")
def rospy_node(ros_master):
    """This test process as a rospy node on the session master (rospy allows one init per process)."""
    import rospy
    rospy.init_node("pytest_client", anonymous=True, disable_signals=True)
    yield rospy
    rospy.signal_shutdown("tests finished")
