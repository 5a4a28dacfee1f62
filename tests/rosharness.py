"""The tests' name for tools/rosproc.py (one implementation, shared with the demo and the benchmarks)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from rosproc import *  # noqa: E402,F401,F403
from rosproc import WORKSPACE, RosMaster, free_port, node_output, start_node, stop_process  # noqa: E402,F401
