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


def test_result_graph_widget_draws(qtbot, keep_window):
    from turtlebot3_dqn.ros.graphs import ResultGraph
    w = ResultGraph()
    keep_window(w)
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


def _training_csv(path, episodes):
    import csv

    from turtlebot3_dqn.learning.train_loop import CSV_COLUMNS
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, CSV_COLUMNS)
        w.writeheader()
        for e in episodes:
            w.writerow({"episode": e, "score": 10.0 * e, "max_q": float(e), "epsilon": 1.0, "steps": 5, "goals": 0,
                        "outcome": "collision", "sim_seconds": 1.0, "wall_seconds": 0.1})


def test_result_graph_draws_a_resumed_training_whole(qtbot, keep_window, tmp_path):
    from turtlebot3_dqn.ros.graphs import ResultGraph
    csv_path = tmp_path / "training.csv"
    _training_csv(csv_path, [1, 2, 3, 4])  # episode 4: a row of the earlier run past the checkpoint, dropped later
    w = ResultGraph()
    keep_window(w)
    w.show()
    w.set_info({"csv": str(csv_path), "first_episode": 4, "state": "running"})
    assert w.redraw()
    assert list(w.reward_curve.getData()[0]) == [1, 2, 3]  # the rows before the resumed episode only
    w.add([-5.0, 0.5, 4.0])
    w.add([-6.0, 0.6])  # without its number: the next one
    assert w.redraw()
    x, y = w.reward_curve.getData()
    assert list(x) == [1, 2, 3, 4, 5] and list(y) == [10.0, 20.0, 30.0, -5.0, -6.0]
    assert list(w.q_curve.getData()[1]) == [1.0, 2.0, 3.0, 0.5, 0.6]
    assert not w.redraw()


def test_result_graph_opened_late_fills_in_from_the_csv_and_without_it_starts_at_the_first_episode(qtbot, keep_window,
                                                                                                     tmp_path):
    from turtlebot3_dqn.ros.graphs import ResultGraph
    csv_path = tmp_path / "training.csv"
    _training_csv(csv_path, [1, 2, 3, 4, 5])
    late = ResultGraph()
    keep_window(late)
    late.set_info({"csv": str(csv_path), "first_episode": 1})
    late.add([60.0, 6.0, 6.0])
    assert late.redraw() and list(late.reward_curve.getData()[0]) == [1, 2, 3, 4, 5, 6]
    remote = ResultGraph()  # the training's CSV is on another machine: the curve starts at the resumed episode
    keep_window(remote)
    remote.set_info({"csv": str(tmp_path / "elsewhere" / "training.csv"), "first_episode": 120})
    remote.add([1.0, 2.0])
    assert remote.redraw() and list(remote.reward_curve.getData()[0]) == [120]


def test_training_watch_and_the_result_window_of_a_launch(qtbot, keep_window):
    from turtlebot3_dqn.ros.graphs import LaunchHold, ResultGraph, TrainingWatch
    alive = {"/trainer": "pid 1"}
    watch = TrainingWatch(alive.get, every=0.0)
    running = {"node": "/trainer", "state": "running"}
    assert not watch.over(None) and not watch.over(running)
    assert watch.over({**running, "state": "done"})
    del alive["/trainer"]  # the node went without a last message (killed)
    assert watch.over(running)

    w = ResultGraph()
    keep_window(w)
    lines = []
    hold = LaunchHold(w, lines.append)
    w.show()
    assert not hold.tick(running, over=False) and w.windowTitle() == "Result" and not lines
    assert not hold.tick({**running, "state": "done"}, over=True)  # over: the window stays, and says how to end
    assert w.windowTitle() == "Result (training done: close this window to end the launch)"
    assert lines == ["result_graph: the training is done; the graphs stay open: close the Result window (or press "
                     "Ctrl-C) to end the launch"]
    assert hold.tick({**running, "state": "done"}, over=True) is False and len(lines) == 1  # said once
    w.close()  # closed after the end: the node quits (and ends the launch)
    assert hold.tick({**running, "state": "done"}, over=True)

    w2 = ResultGraph()
    keep_window(w2)
    hold2 = LaunchHold(w2, lines.append)
    w2.show()
    w2.close()  # closed during the training: the node waits for its end
    assert not hold2.tick(running, over=False)
    assert lines[-1].startswith("result_graph: window closed; the launch ends when the training does")
    assert hold2.tick(running, over=True)
    w3 = ResultGraph()  # never shown (or closed before any training was seen): nothing to wait for
    keep_window(w3)
    assert LaunchHold(w3, lines.append).tick(None, over=False)


def test_action_graph_widget_draws(qtbot, keep_window):
    from turtlebot3_dqn.ros.graphs import ActionGraph
    w = ActionGraph()
    keep_window(w)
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
    want = f"drew {len(data)} episodes (1..{len(data)})" if node == "result_graph" else f"drew {len(data)} messages"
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
