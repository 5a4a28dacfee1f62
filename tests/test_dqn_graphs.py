"""result_graph / action_graph: as widgets (pytest-qt, offscreen) and as real nodes against a real master."""
import os
import time

import numpy as np
import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

from tb3_sim_bullet.harness import node_output, wait_for_topic  # noqa: E402


def _image_array(widget):
    from pyqtgraph import functions as fn
    from pyqtgraph.Qt import QtGui
    img = widget.grab().toImage().convertToFormat(QtGui.QImage.Format.Format_RGBA8888)
    return fn.ndarray_from_qimage(img)[..., :3].copy()


_KEPT = []  # shown graph windows, hidden and kept after their test


@pytest.fixture
def keep_hidden():
    """A window to show during a test, then hidden and kept alive instead of closed and deleted: pytest-qt's
    deleteLater of a pyqtgraph window with plot titles and curves let a later test's event processing crash in
    LabelItem.resizeEvent / PlotCurveItem.paint on the freed items."""
    shown = []
    yield shown.append
    for w in shown:
        w.hide()
        _KEPT.append(w)


def test_result_graph_widget_draws(qtbot, keep_hidden):
    from turtlebot3_dqn.ros.graphs import ResultGraph
    w = ResultGraph()
    keep_hidden(w)
    w.show()
    before = _image_array(w)
    assert not w.redraw()   # nothing new
    for score, q in ((-200.0, 1.0), (150.0, 5.0), (400.0, 12.0)):
        w.add([score, q])
    assert w.redraw()
    x, y = w.reward_curve.getData()
    assert list(x) == [1, 2, 3] and list(y) == [-200.0, 150.0, 400.0]
    assert list(w.q_curve.getData()[1]) == [1.0, 5.0, 12.0]
    qtbot.wait(50)
    after = _image_array(w)
    assert after.shape == before.shape and np.any(after != before)
    red = (after[..., 0] > 200) & (after[..., 1] < 80) & (after[..., 2] < 80)
    assert red.sum() > 50   # the red reward curve is on screen
    assert w.windowTitle() == "Result"


def test_action_graph_widget_draws(qtbot, keep_hidden):
    from turtlebot3_dqn.ros.graphs import ActionGraph
    w = ActionGraph()
    keep_hidden(w)
    w.show()
    w.add([0.0, 12.345, -1.239])
    assert w.redraw()
    assert list(w.bars.opts["height"]) == [100, 0, 0, 0, 0]
    assert w.total_text.text() == "12.35" and w.reward_text.text() == "-1.24"
    ticks = dict(w.plot.getAxis("bottom")._tickLevels[0])
    assert ticks[0] == "Left" and ticks[2] == "Front" and ticks[4] == "Right"
    w.add([4.0, 10.0, 2.0])
    w.redraw()
    assert list(w.bars.opts["height"]) == [0, 0, 0, 0, 100]


@pytest.mark.parametrize("node,topic,data", [("result_graph", "/result", [[-150.0, 2.0], [80.0, 3.0], [300.0, 9.0]]),
                                             ("action_graph", "/get_action", [[1.0, 3.0, 3.0], [2.0, 8.0, 5.0]])])
def test_graph_node_starts_and_draws_offscreen(nodes, rospy_node, tmp_path, node, topic, data):
    from std_msgs.msg import Float32MultiArray
    snap = tmp_path / f"{node}.png"
    proc = nodes.start(["rosrun", "turtlebot3_dqn", node, f"_snapshot:={snap}"], env={"QT_QPA_PLATFORM": "offscreen"},
                       log_name=node)
    pub = rospy_node.Publisher(topic, Float32MultiArray, queue_size=10)
    deadline = time.monotonic() + 90  # a loaded 2-core machine: starting Qt + rospy can take tens of seconds
    while pub.get_num_connections() == 0:
        assert proc.poll() is None, node_output(proc)
        assert time.monotonic() < deadline, f"{node} did not subscribe to {topic}:\n{node_output(proc)}"
        time.sleep(0.05)
    for d in data:
        pub.publish(Float32MultiArray(data=d))
        time.sleep(0.05)
    want = f"drew {len(data)} messages"
    while want not in node_output(proc):
        assert proc.poll() is None, node_output(proc)
        assert time.monotonic() < deadline, f"no '{want}' from {node}:\n{node_output(proc)}"
        time.sleep(0.1)
    time.sleep(0.3)
    assert snap.is_file() and snap.stat().st_size > 1000
    from pyqtgraph.Qt import QtGui
    img = QtGui.QImage(str(snap))
    assert img.width() > 300 and img.height() > 300
    pub.unregister()
