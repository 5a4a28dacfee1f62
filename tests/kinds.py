"""Test kinds (the markers unit / ros / gui / slow, registered in pytest.ini), given centrally at collection; a check
that only `ros` tests start a rosmaster and only `gui` tests an X server or a QApplication; the xdist grouping and
order; the suite's wall time.

A test is
- `ros` if it uses a master fixture (ros_master, fresh_master, nodes, rospy_node, or any fixture built on them), if
  its code or the code of a fixture of tests/ it uses calls `RosMaster(` or `start_simulator(`, or if it is listed in
  ROS_BY_NAME (a command that starts its own master, e.g. tools/demo.py --ros);
- `gui` if it uses qtbot / qapp / display (Xvfb), if its code sets QT_QPA_PLATFORM or DISPLAY or draws with Qt
  (GUI_CODE: the report's figures, the eval CLI), or if it is listed in GUI_BY_NAME;
- `slow` if tests/durations.txt gives it SLOW_SECONDS or more (measured in a `make test` on the 2-core machine) or it
  is listed in SLOW; `make test-fast` leaves them out;
- `unit` if it is none of these.
A marker written on a test itself is kept (a test marked `slow` in its file is slow; one marked `unit` is not
re-marked, so the check below holds it to it). Lists here are by node id without parameters ("file.py::test" or
"file.py::Class::test") or by file ("file.py").

The check: while a test not marked `ros` runs, `rosmaster` on PATH is a shim that records the call and exits 1 (it
catches a master started by the harness, by roslaunch / roscore or by a child process such as tools/demo.py --ros); for a
test not marked `gui`, so is `Xvfb`, and a QApplication made during the test (the first in its process) is caught
too. The test then fails and names what it started; so a `unit` test starts none of them.

xdist (`--dist loadgroup`): tests that use a module- or class-scoped fixture of tests/ (one simulator, one finished
training, one master per module) are put into one xdist group per module, so that the fixture is made once, on one
worker. The tests (a group as one) start longest first by tests/durations.txt, so that no long one starts last
(`--no-loadscope-reorder` keeps this order). `--record-durations=FILE` rewrites that file from a run.
"""
from __future__ import annotations

import inspect
import os
import stat
import sys
import time
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
KINDS = ("unit", "ros", "gui", "slow")

ROS_FIXTURES = {"ros_master", "fresh_master", "nodes", "rospy_node"}
ROS_CALLS = ("RosMaster(", "start_simulator(")
GUI_FIXTURES = {"qtbot", "qapp", "display"}
GUI_CODE = ("QT_QPA_PLATFORM", "DISPLAY", "write_report(", "ensure_app(", "tb3_eval_gui import cli",
            "tb3_eval_gui.cli")  # Qt: the report's figures and the CLI draw with Qt (offscreen)

# commands that start a master of their own (not seen in the test's code)
ROS_BY_NAME = {
    "test_readme_demo.py::test_demo_ros_fast_variant_end_to_end",   # tools/demo.py --ros starts masters
}
GUI_BY_NAME: set[str] = set()

SLOW: set[str] = set()  # slow whatever durations.txt says
SLOW_SECONDS = 2.0
DURATIONS_FILE = TESTS / "durations.txt"
UNKNOWN_SECONDS = 0.5  # a test not in durations.txt (under 2 s when it was written, or new)


def read_durations(path: Path = DURATIONS_FILE) -> dict[str, float]:
    """file.py::test -> seconds, from lines `SECONDS  file.py::test` (# comments)."""
    out = {}
    for n, line in enumerate(path.read_text().splitlines() if path.exists() else (), 1):
        if line.strip() and not line.lstrip().startswith("#"):
            try:
                sec, name = line.split()
                out[name] = float(sec)
            except ValueError:
                raise ValueError(f"{path}:{n}: expected `SECONDS  file.py::test`, got {line!r}") from None
    return out


DURATIONS = read_durations()

_SHIMMED = {"rosmaster": "ros", "Xvfb": "gui"}  # program on PATH -> the kind a test needs to start it


def _name(item) -> str:
    """file.py::[Class::]test without parameters."""
    return item.nodeid.split("[", 1)[0].split("/")[-1]


def _code(func) -> str:
    try:
        return inspect.getsource(func)
    except (OSError, TypeError):
        return ""


def _local_fixture_defs(item):
    """The fixture definitions of tests/ that the item uses (directly or through other fixtures)."""
    info = getattr(item, "_fixtureinfo", None)
    for defs in (info.name2fixturedefs.values() if info else ()):
        for d in defs:
            f = inspect.unwrap(d.func)
            try:
                if Path(inspect.getfile(f)).resolve().parent == TESTS:
                    yield d
            except TypeError:
                continue


def kinds_of(item) -> set[str]:
    names = set(getattr(item, "fixturenames", ()))
    code = [_code(getattr(item, "function", None))] + [_code(inspect.unwrap(d.func)) for d in _local_fixture_defs(item)]
    kinds = {m.name for m in item.iter_markers() if m.name in KINDS}
    name = _name(item)
    file = name.split("::", 1)[0]
    if "unit" in kinds:  # written on the test: the check holds it to that
        return kinds
    if names & ROS_FIXTURES or any(c in src for src in code for c in ROS_CALLS) or name in ROS_BY_NAME or \
            file in ROS_BY_NAME:
        kinds.add("ros")
    if names & GUI_FIXTURES or any(c in code[0] for c in GUI_CODE) or name in GUI_BY_NAME or file in GUI_BY_NAME:
        kinds.add("gui")
    if name in SLOW or file in SLOW or DURATIONS.get(name, 0.0) >= SLOW_SECONDS:
        kinds.add("slow")
    if not kinds:
        kinds.add("unit")
    return kinds


def _group(item) -> str | None:
    """The module's xdist group if the test uses a module/class-scoped fixture of tests/."""
    if any(d.scope in ("module", "class", "package") for d in _local_fixture_defs(item)):
        return item.nodeid.split("::", 1)[0]
    return None


def modify_items(config, items) -> None:
    for item in items:
        for kind in sorted(kinds_of(item)):
            if not item.get_closest_marker(kind):
                item.add_marker(getattr(pytest.mark, kind))
        group = _group(item)
        if group and not item.get_closest_marker("xdist_group"):
            item.add_marker(pytest.mark.xdist_group(group))
    # longest first; a group is one unit (its members keep their order)
    unit = {}
    cost: dict[str, float] = {}
    for item in items:
        m = item.get_closest_marker("xdist_group")
        unit[item.nodeid] = u = f"group:{m.args[0] if m.args else m.kwargs.get('name')}" if m else item.nodeid
        cost[u] = cost.get(u, 0.0) + DURATIONS.get(_name(item), UNKNOWN_SECONDS)
    items.sort(key=lambda it: -cost[unit[it.nodeid]])  # stable


# --------------------------------------------------------------------------------------------------------------
# the check: only ros tests start rosmaster, only gui tests Xvfb or Qt (so unit tests none)

def _shim_dir(root: Path, progs) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    for prog in progs:
        p = root / prog
        p.write_text("#!/bin/sh\n"
                     f'echo "{prog} ({_SHIMMED[prog]}) $*" >> "$TB3_KIND_SHIM_LOG"\n'
                     f'echo "{prog}: refused: a test not marked {_SHIMMED[prog]} may not start it (see tests/kinds.py)" >&2\n'
                     "exit 1\n")
        p.chmod(p.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return root


@pytest.fixture(autouse=True)
def _kind_is_right(request, tmp_path_factory, monkeypatch):
    """A test not marked ros may not start rosmaster; one not marked gui may not start Xvfb or make a QApplication."""
    node = request.node
    shimmed = [p for p, kind in _SHIMMED.items() if not node.get_closest_marker(kind)]
    if not shimmed:
        yield
        return
    shims = _shim_dir(tmp_path_factory.getbasetemp() / "kind-shims" / "-".join(shimmed), shimmed)
    log = tmp_path_factory.mktemp("kind-shim-log") / "calls.txt"
    monkeypatch.setenv("PATH", f"{shims}{os.pathsep}{os.environ.get('PATH', '')}")
    monkeypatch.setenv("TB3_KIND_SHIM_LOG", str(log))
    check_qt = not node.get_closest_marker("gui")
    qt = sys.modules.get("PyQt5.QtWidgets")
    had_app = qt is not None and qt.QApplication.instance() is not None
    yield
    started = log.read_text().splitlines() if log.exists() else []
    qt = sys.modules.get("PyQt5.QtWidgets")
    if check_qt and not had_app and qt is not None and qt.QApplication.instance() is not None:
        started.append("a QApplication (gui)")
    if started:
        marks = ", ".join(k for k in KINDS if node.get_closest_marker(k))
        pytest.fail(f"{node.nodeid} is marked {marks} but started {'; '.join(started)}: give it the right kind "
                    "(see tests/kinds.py)", pytrace=False)


# --------------------------------------------------------------------------------------------------------------
# the suite's wall time, and long tests that are not marked slow

def add_options(parser) -> None:
    parser.addoption("--record-durations", metavar="FILE", default=None,
                     help="write each test's seconds (setup + call + teardown, mean over parameters) to FILE, for "
                          "tests of 2 s or more (the format of tests/durations.txt)")


class Clock:
    def __init__(self, record: str | None = None):
        self.t0 = time.monotonic()
        self.long: list[tuple[float, str]] = []
        self.record = record
        self.seconds: dict[str, float] = {}

    @pytest.hookimpl
    def pytest_runtest_logreport(self, report):
        self.seconds[report.nodeid] = self.seconds.get(report.nodeid, 0.0) + report.duration
        if report.when == "call" and report.duration >= 15 and "slow" not in report.keywords:
            self.long.append((report.duration, report.nodeid))

    def write_durations(self, path: str) -> None:
        per: dict[str, list[float]] = {}
        for nodeid, sec in self.seconds.items():
            per.setdefault(nodeid.split("[", 1)[0].split("/")[-1], []).append(sec)
        rows = sorted(((sum(v) / len(v), k) for k, v in per.items() if sum(v) / len(v) >= 2), reverse=True)
        head = [line for line in DURATIONS_FILE.read_text().splitlines() if line.startswith("#")] \
            if DURATIONS_FILE.exists() else []
        Path(path).write_text("\n".join(head + [f"{sec:7.1f}  {name}" for sec, name in rows]) + "\n")

    @pytest.hookimpl(trylast=True)
    def pytest_terminal_summary(self, terminalreporter):
        tr = terminalreporter
        if self.record:
            self.write_durations(self.record)
            tr.write_line(f"wrote the tests' durations to {self.record}")
        if self.long:
            tr.write_line("tests of 15 s or more not marked slow (rewrite tests/durations.txt, see tests/kinds.py):")
            for d, nodeid in sorted(self.long, reverse=True):
                tr.write_line(f"  {d:6.1f} s  {nodeid}")
        if tr.config.option.collectonly:
            return
        counts = ", ".join(f"{len(tr.stats[k])} {k}" for k in ("passed", "failed", "error", "skipped", "xfailed")
                           if tr.stats.get(k))
        workers = getattr(tr.config.option, "numprocesses", None)
        line = (f"{counts or 'no tests'} in {time.monotonic() - self.t0:.0f} s wall"
                + (f" on {workers} workers" if workers else ""))
        tr.write_line(f"suite: {line}")
        if os.environ.get("TB3_SUITE_SUMMARY"):  # the Makefile prints it as its last line
            Path(os.environ["TB3_SUITE_SUMMARY"]).write_text(line + "\n")
