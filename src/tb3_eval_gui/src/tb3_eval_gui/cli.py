"""Command line: `tb3_eval_gui [RUN ...]` opens the window, `--report OUT RUN [RUN ...]` writes the report
headless, `--import-bag BAG OUT` turns a ROS 1 bag into a run folder."""
from __future__ import annotations

import argparse
import sys


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="tb3_eval_gui",
        description="Compare tb3_drl.py run folders: path length, path curvature, travel time, collisions, "
                    "success. Without --report or --import-bag, opens the window.")
    p.add_argument("runs", nargs="*", metavar="RUN", help="run folders (episodes.txt, 0.txt, ..., run.json)")
    p.add_argument("--report", metavar="OUT", help="write summary.csv, summary.md, episodes.csv, paths.png and "
                                                   "distributions.png into OUT, without a window")
    p.add_argument("--episodes", metavar="LIST", help="episodes drawn in the report's paths.png, e.g. 0,1,2 or 0-5 "
                                                      "(default: the first six)")
    p.add_argument("--over", choices=("success", "all"), default="success",
                   help="aggregate the path metrics over reached goals (default) or all episodes")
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
        from .bag_import import BagImportError, import_bag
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
        from .report import parse_episodes, write_report
        try:
            files = write_report(args.report, args.runs, parse_episodes(args.episodes), args.over)
        except (ValueError, OSError) as exc:
            return _fail(str(exc))
        for f in files:
            print(f)
        return 0
    return run_window(args.runs, args.over)


def run_window(runs, subset: str = "success") -> int:
    from PyQt5 import QtWidgets
    from .app import MainWindow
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
