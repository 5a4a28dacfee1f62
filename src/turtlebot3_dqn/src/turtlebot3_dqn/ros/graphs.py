"""`result_graph` and `action_graph` (reference 6.6) with current pyqtgraph (QtWidgets imports, not QtGui).

result_graph: window "Result": "Total reward" (red) and "Average max Q-value" (green) per episode from `result`.
action_graph: window "Action State": five bars (the chosen action at 100) and the total reward / reward of the
step from `get_action`.
ROS callbacks only store data; a QTimer redraws in the GUI thread. Private param `~snapshot` (a PNG path) makes the
node save its window after each redraw that showed new data (for headless checks). The reference's pickled
`graph.txt` is not written (use the training CSV and `python -m turtlebot3_dqn.curves`).
"""
from __future__ import annotations

import os
import threading

import pyqtgraph as pg
from pyqtgraph.Qt import QtCore, QtWidgets

from tb3_sim_bullet.atomicfile import AtomicFile

ACTION_LABELS = {0: "Left", 2: "Front", 4: "Right"}  # action 0 is the left (CCW) turn


class ResultGraph(QtWidgets.QMainWindow):
    def __init__(self):
        super().__init__()
        self.setWindowTitle("Result")
        self.resize(600, 650)
        self._lock = threading.Lock()
        self.scores, self.max_qs = [], []
        self._drawn = 0
        layout = pg.GraphicsLayoutWidget()
        self.setCentralWidget(layout)
        self.reward_plot = layout.addPlot(row=0, col=0, title="Total reward")
        self.q_plot = layout.addPlot(row=1, col=0, title="Average max Q-value")
        for plot in (self.reward_plot, self.q_plot):
            plot.showGrid(x=True, y=True, alpha=0.3)
            plot.setLabel("bottom", "episode")
        self.reward_curve = self.reward_plot.plot(pen=pg.mkPen("r", width=2))
        self.q_curve = self.q_plot.plot(pen=pg.mkPen("g", width=2))

    def add(self, data) -> None:
        """A `result` message's data [score, max Q]; thread-safe."""
        with self._lock:
            self.scores.append(float(data[0]))
            self.max_qs.append(float(data[1]))

    def redraw(self) -> bool:
        with self._lock:
            scores, qs = list(self.scores), list(self.max_qs)
        if len(scores) == self._drawn:
            return False
        episodes = list(range(1, len(scores) + 1))
        self.reward_curve.setData(episodes, scores)
        self.q_curve.setData(episodes, qs)
        self._drawn = len(scores)
        return True


class ActionGraph(QtWidgets.QMainWindow):
    def __init__(self, action_size: int = 5):
        super().__init__()
        self.setWindowTitle("Action State")
        self.resize(500, 450)
        self._lock = threading.Lock()
        self.action: int | None = None  # None until the first get_action message
        self.score, self.reward, self.count = 0.0, 0.0, 0
        self._drawn = 0
        central = QtWidgets.QWidget()
        self.setCentralWidget(central)
        box = QtWidgets.QVBoxLayout(central)
        self.plot = pg.PlotWidget()
        self.plot.setYRange(0, 100)
        self.plot.setXRange(-0.5, action_size - 0.5)
        ticks = [(i, ACTION_LABELS.get(i, str(i))) for i in range(action_size)]
        self.plot.getAxis("bottom").setTicks([ticks])
        self.bars = pg.BarGraphItem(x=list(range(action_size)), height=[0] * action_size, width=0.6, brush="b")
        self.plot.addItem(self.bars)
        box.addWidget(self.plot)
        row = QtWidgets.QHBoxLayout()
        self.total_text = QtWidgets.QLineEdit(readOnly=True)
        self.reward_text = QtWidgets.QLineEdit(readOnly=True)
        for label, field in (("Total reward", self.total_text), ("Reward", self.reward_text)):
            row.addWidget(QtWidgets.QLabel(label))
            row.addWidget(field)
        box.addLayout(row)
        self.action_size = action_size

    def add(self, data) -> None:
        """A `get_action` message's data [action, score, reward]; thread-safe."""
        with self._lock:
            self.action, self.score, self.reward = int(data[0]), float(data[-2]), float(data[-1])
            self.count += 1

    def redraw(self) -> bool:
        with self._lock:
            action, score, reward, count = self.action, self.score, self.reward, self.count
        if count == self._drawn or action is None:
            return False
        heights = [100 if i == action else 0 for i in range(self.action_size)]
        self.bars.setOpts(height=heights)
        self.total_text.setText(f"{score:.2f}")
        self.reward_text.setText(f"{reward:.2f}")
        self._drawn = count
        return True


def run_graph_node(kind: str) -> int:
    """Node body of `result_graph` / `action_graph`."""
    import rospy  # here, not at the top: the windows are drawn and tested without ROS; only the node needs it
    from std_msgs.msg import Float32MultiArray

    if not os.environ.get("DISPLAY") and not os.environ.get("QT_QPA_PLATFORM"):
        os.environ["QT_QPA_PLATFORM"] = "offscreen"
    rospy.init_node("result_graph" if kind == "result" else "action_graph")
    snapshot = rospy.get_param("~snapshot", "")
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication([])
    window = ResultGraph() if kind == "result" else ActionGraph()
    topic = "result" if kind == "result" else "get_action"
    rospy.Subscriber(topic, Float32MultiArray, lambda msg: window.add(msg.data), queue_size=50)
    window.show()

    def tick():
        if rospy.is_shutdown():
            app.quit()
            return
        if window.redraw():
            if snapshot:
                try:
                    with AtomicFile(snapshot, name_only=True, fsync=False) as png:
                        if not window.grab().save(str(png.tmp), "PNG"):
                            png.discard()  # the last snapshot stays
                except OSError:
                    pass  # as a failed save: no snapshot this time
            n = len(window.scores) if kind == "result" else window.count
            # quiet by default (action_graph redraws about five times a second); with ~snapshot the line says
            # which data the PNG holds
            (rospy.loginfo if snapshot else rospy.logdebug)("%s_graph: drew %d messages", kind, n)

    timer = QtCore.QTimer()
    timer.timeout.connect(tick)
    timer.start(200)
    app.exec_()
    return 0
