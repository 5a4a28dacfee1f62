"""Command line: `tb3_eval_gui [RUN | NAME=RUN,RUN,... | GROUP_FOLDER ...]` opens the window, `--report OUT ...`
writes the report headless, `--screenshot FILE ...` renders the window to a PNG and exits, `--import-bag BAG OUT`
turns a ROS 1 bag into a run folder."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .bag_import import BagImportError, import_bag
from .groups import parse_specs
from .report import parse_episodes, write_report

TABS = ("episode", "statistics", "runs", "comparison", "messages")
COVERAGE = ("union", "episode", "off")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="tb3_eval_gui",
        description="Compare tb3_drl.py run folders: path length, path curvature, travel time, collisions, "
                    "success. Without --report or --import-bag, opens the window.")
    p.add_argument("runs", nargs="*", metavar="RUN",
                   help="run folders (episodes.txt, 0.txt, ..., run.json), or groups of runs of one algorithm over "
                        "training seeds: NAME=RUN,RUN,... or a folder whose subfolders are run folders")
    p.add_argument("--report", metavar="OUT", help="write summary.csv, summary.md, episodes.csv, paths.png and "
                                                   "distributions.png into OUT, without a window")
    p.add_argument("--episodes", metavar="LIST", help="episodes drawn in the report's paths.png, e.g. 0,1,2 or 0-5 "
                                                      "(default: the first six)")
    p.add_argument("--over", choices=("success", "all"), default="success",
                   help="aggregate the path metrics over reached goals (default) or all episodes")
    p.add_argument("--screenshot", metavar="FILE", help="render the window to the PNG FILE and exit (works "
                                                        "offscreen and under xvfb-run)")
    p.add_argument("--episode", type=int, metavar="N", help="--screenshot: the episode number shown (default: first)")
    p.add_argument("--step", type=int, metavar="K", help="--screenshot: the step shown (default: the last)")
    p.add_argument("--tab", choices=TABS, help="--screenshot: the tab shown on the right (default: episode)")
    p.add_argument("--size", default="1250x820", metavar="WxH", help="--screenshot: window size (default 1250x820)")
    p.add_argument("--coverage", choices=COVERAGE, help="--screenshot with wander runs: the coverage map of all "
                                                        "episodes (union, the default), of the episode shown, or none")
    p.add_argument("--coverage-run", metavar="LABEL", help="--screenshot: the wander run whose coverage map is drawn "
                                                           "(default: the first)")
    p.add_argument("--import-bag", nargs=2, metavar=("BAG", "OUT"), help="convert a ROS 1 bag of a run into the "
                                                                         "run folder OUT")
    p.add_argument("--step-period", type=float, default=None, metavar="S",
                   help="--import-bag: sample one step every S sim seconds when the bag has no /scan (default 0.2)")
    p.add_argument("--label", help="--import-bag: label written to run.json (default: from the bag or its name)")
    return p


def _fail(msg: str) -> int:
    print(f"tb3_eval_gui: error: {msg}", file=sys.stderr)
    return 2


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    if args.import_bag:
        try:
            out = import_bag(args.import_bag[0], args.import_bag[1], step_period=args.step_period,
                             label=args.label)
        except (BagImportError, OSError, ValueError) as exc:
            return _fail(str(exc))
        print(f"run folder written: {out}")
        if not args.report and not args.runs:
            return 0
    if args.report:
        if not args.runs:
            return _fail("--report needs at least one RUN folder")
        try:
            files = write_report(args.report, args.runs, parse_episodes(args.episodes), args.over)
        except (ValueError, OSError) as exc:
            return _fail(str(exc))
        for f in files:
            print(f)
        return 0
    if args.screenshot:
        try:
            size = tuple(int(v) for v in args.size.lower().split("x"))
            if len(size) != 2 or min(size) < 200:
                raise ValueError
        except ValueError:
            return _fail(f"--size {args.size!r}: expected WIDTHxHEIGHT, each at least 200, e.g. 1250x820")
        return screenshot(args.runs, args.screenshot, args.episode, args.step, size, args.over, args.tab,
                          args.coverage, args.coverage_run)
    if any(v is not None for v in (args.episode, args.step, args.tab, args.coverage, args.coverage_run)):
        return _fail("--episode, --step, --tab, --coverage and --coverage-run go with --screenshot")
    return run_window(args.runs, args.over)


def _app():
    from .render import ensure_app  # local: Qt (render, app, PyQt5) loads only for the window and --screenshot
    return ensure_app()


def screenshot(runs, path, episode=None, step=None, size=(1250, 820), subset: str = "success", tab=None,
               coverage=None, coverage_run=None) -> int:
    """Open the window on `runs`, show episode `episode` at step `step`, write it to the PNG `path` and exit.
    With wander runs open, `coverage` ("union", "episode" or "off") and `coverage_run` (a run label) choose the
    coverage map. An existing FILE is replaced only when it is a PNG (a screenshot from before); anything else is
    refused."""
    out = Path(path)
    if out.suffix.lower() != ".png":
        return _fail(f"--screenshot {path}: the file name must end in .png")
    if out.is_dir():
        return _fail(f"--screenshot {path}: is a directory")
    if out.exists():
        with open(out, "rb") as fh:
            if fh.read(8) != b"\x89PNG\r\n\x1a\n":
                return _fail(f"--screenshot {path}: exists and is not a PNG; refusing to replace it")
    if not out.parent.is_dir():
        return _fail(f"--screenshot {path}: no such directory {out.parent}")
    if not runs:
        return _fail("--screenshot needs at least one RUN folder or group")
    try:
        parse_specs(runs)
    except ValueError as exc:
        return _fail(str(exc))
    app = _app()
    from .app import MainWindow  # local: Qt (see _app)
    win = MainWindow(runs, subset)
    try:
        if not win.models:
            return _fail("no run could be opened" + (f": {win.messages[0]}" if win.messages else ""))
        win.resize(*size)
        win.show()
        app.processEvents()
        win.fit()
        if episode is not None:
            if episode not in win.numbers:
                return _fail(f"--episode {episode}: no such episode (the runs hold {win.numbers[0]} to "
                             f"{win.numbers[-1]})")
            win.ep_slider.setValue(win.numbers.index(episode))
        if step is not None:
            last = win.step_slider.maximum()
            if not 0 <= step <= last:
                return _fail(f"--step {step}: episode {win.episode} has steps 0 to {last}")
            win.step_slider.setValue(step)
        if coverage is not None or coverage_run is not None:
            if not win.wander_models:
                return _fail("--coverage / --coverage-run: no wander run is open (coverage maps are for runs "
                             "whose run.json task.objective is wander)")
            try:
                win.set_coverage(None if coverage in (None, "off") else coverage, coverage_run, coverage != "off")
            except ValueError as exc:
                return _fail(f"--coverage-run: {exc}")
        if tab:
            win.tabs.setCurrentIndex(TABS.index(tab))
        app.processEvents()
        if not win.grab().save(str(out), "PNG"):
            return _fail(f"--screenshot {path}: cannot write the PNG")
    finally:
        win.close()
    for m in win.messages:
        print(f"tb3_eval_gui: warning: {m}", file=sys.stderr)
    print(out)
    return 0


def run_window(runs, subset: str = "success") -> int:
    from PyQt5 import QtWidgets  # local: Qt (see _app)

    from .app import MainWindow
    try:
        parse_specs(runs)
    except ValueError as exc:
        return _fail(str(exc))
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(sys.argv[:1])
    win = MainWindow(runs, subset)
    previous = sys.excepthook

    def hook(etype, value, tb):  # a failing slot is shown in the window, not fatal
        previous(etype, value, tb)
        try:
            win.report_exception(value)
        except Exception:  # noqa: BLE001
            pass

    sys.excepthook = hook
    win.show()
    try:
        return app.exec_()
    finally:
        sys.excepthook = previous


if __name__ == "__main__":
    sys.exit(main())
