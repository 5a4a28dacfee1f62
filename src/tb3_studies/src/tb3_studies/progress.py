"""A sweep's progress: one line per finished trial, and one progress indicator.

On a terminal: tqdm's bar when tqdm is installed, else a one-line counter redrawn in place (finished of total,
which trials run and for how long); the trial lines print above it. On a pipe or a file: the trial lines only, and
every `heartbeat` seconds one line saying what the sweep still waits for.
"""
from __future__ import annotations

import shutil
import sys
import time


def minutes(seconds: float) -> str:
    s = int(seconds)
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    def __init__(self, total: int, stream=None, heartbeat: float = 60.0):
        self.total, self.done = total, 0
        self.stream = stream or sys.stdout
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.heartbeat, self._last_beat = heartbeat, time.monotonic()
        self._start = time.monotonic()
        self._bar = None
        self._drawn = False
        if self.tty:
            try:
                from tqdm import tqdm  # here, not at the top: tqdm is optional (without it, a counter)
                self._bar = tqdm(total=total, unit="trial", file=self.stream, dynamic_ncols=True, leave=True)
            except ImportError:
                pass

    def trial(self, text: str) -> None:
        """One finished (or skipped) trial: `[k/N] text`."""
        self.done += 1
        line = f"[{self.done}/{self.total}] {text}"
        if self._bar is not None:
            self._bar.write(line, file=self.stream)
            self._bar.update(1)
            return
        self._clear()
        print(line, file=self.stream, flush=True)

    def note(self, text: str) -> None:
        """A line that is not a trial's (the start, Ray's address, the end)."""
        if self._bar is not None:
            self._bar.write(text, file=self.stream)
            return
        self._clear()
        print(text, file=self.stream, flush=True)

    def waiting(self, running: dict) -> None:
        """`running`: {trial name: seconds it has run}; redraws the counter, or says it now and then on a pipe."""
        if not running:
            return
        now = time.monotonic()
        shown = ", ".join(f"{n} {minutes(s)}" for n, s in sorted(running.items(), key=lambda kv: -kv[1]))
        if self._bar is not None:
            self._bar.set_postfix_str(f"running {shown}", refresh=True)
        elif self.tty:
            width = shutil.get_terminal_size((100, 20)).columns - 1
            text = (f"[{self.done}/{self.total}] {minutes(now - self._start)} elapsed, waiting for "
                    f"{len(running)} running: {shown}")
            self.stream.write("\r" + text[:width].ljust(width))
            self.stream.flush()
            self._drawn = True
        elif now - self._last_beat >= self.heartbeat:
            self._last_beat = now
            print(f"... {self.done}/{self.total} finished, {minutes(now - self._start)} elapsed; waiting for "
                  f"{len(running)} running trials: {shown}", file=self.stream, flush=True)

    def _clear(self) -> None:
        if self._drawn:
            width = shutil.get_terminal_size((100, 20)).columns - 1
            self.stream.write("\r" + " " * width + "\r")
            self._drawn = False

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        self._clear()
