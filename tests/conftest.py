"""Shared fixtures: a real rosmaster on a free port, started nodes stopped at teardown, an in-process rospy client."""
import pytest

# The workspace's packages come from the .venv (tools/setup.sh writes a .pth) or a sourced workspace; the test
# helpers of tests/ and bench/ are on sys.path through pytest.ini (`pythonpath`).
from tb3_sim_bullet.harness import RosMaster, start_node, stop_process, use_master_in_this_process


@pytest.fixture(scope="session")
def ros_master():
    """One real master for the session; tests must stop the nodes they start (use `nodes`)."""
    master = RosMaster().start()
    use_master_in_this_process(master)
    yield master
    master.stop()


@pytest.fixture
def fresh_master():
    """A master of the test's own (for tests that need an empty graph or parameter server)."""
    master = RosMaster().start()
    yield master
    master.stop()


@pytest.fixture
def nodes(ros_master):
    """`nodes.start(argv, ...)` starts a process against the session master; all are stopped at teardown."""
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
