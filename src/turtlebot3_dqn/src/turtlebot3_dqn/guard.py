"""Protecting a user's files (no rospy): folder locks, which files a format owns, and signals as exit codes.

Shared by tb3_drl.py, `evaluate` (run folders) and the training loop (save dirs):

- `FolderLock(folder, what)`: an fcntl lock on `<folder>/.tb3_lock` (pid and command written into it, the file
  removed on release); a second writer gets `GuardError` naming the first one's pid and command. The kernel drops
  the lock when the process dies, so a killed run leaves at most an unlocked file, which the next writer takes.
- `foreign_files(folder, owns)`: the entries a format does not own (the user's notes, a goals file, ...): they are
  never deleted; `remove_owned(folder, owns, keep)` deletes only the owned ones.
- `Interrupts`: SIGINT / SIGTERM raise `Interrupted` (a KeyboardInterrupt) in the main thread, except inside
  `deferred()` blocks (bookkeeping that must not be torn), where the signal is acted on at the block's end.
  `exit_code` is 130 / 143, as a shell reports a process killed by that signal.
- `ctrl_c_exits_130(prog, __name__)`: around an entry point's imports and its main(): a Ctrl-C before the entry
  point's loop takes the signals over (torch's import alone takes seconds) is one line and exit 130, not a
  KeyboardInterrupt traceback.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import signal
import sys
import threading
from pathlib import Path

LOCK_NAME = ".tb3_lock"


class GuardError(RuntimeError):
    """A folder that must not be written (in use, or holding files that are not ours)."""


class FolderLock:
    """Exclusive lock on a folder for the life of this object (or process)."""

    def __init__(self, folder: str | Path, what: str = "folder", command: str | None = None):
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = os.pread(fd, 4096, 0).decode("utf-8", "replace").strip() or "another process"
                os.close(fd)
                raise GuardError(f"{what} {self.folder} is in use by {holder}; wait for it to finish or use "
                                 f"another {what}") from None
            try:  # the holder may have removed the file between our open and flock: lock the file now there
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        self._fd: int | None = fd
        info = f"pid {os.getpid()} ({command or ' '.join(sys.argv)})"
        os.ftruncate(fd, 0)
        os.pwrite(fd, info.encode(), 0)

    def release(self) -> None:
        """Unlock and remove the lock file (the folder is left as the writer made it)."""
        if self._fd is not None:
            try:
                os.unlink(self.path)
            except OSError:
                pass
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


def foreign_files(folder: str | Path, owns) -> list[str]:
    """Names in `folder` that `owns(name)` does not claim (the lock file is always ours)."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir() if p.name != LOCK_NAME and not owns(p.name))


def remove_owned(folder: str | Path, owns, keep=()) -> list[str]:
    """Delete the files of `folder` the format owns, except the paths in `keep`; returns the names removed."""
    keep = {Path(k).resolve() for k in keep if k}
    removed = []
    for p in sorted(Path(folder).iterdir()):
        if p.name != LOCK_NAME and owns(p.name) and p.is_file() and p.resolve() not in keep:
            p.unlink()
            removed.append(p.name)
    return removed


def describe(names: list[str], limit: int = 3) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f" and {len(names) - limit} more" if len(names) > limit else "")


STARTUP_SIGNALS: list[int] = []  # SIGINTs ctrl_c_exits_130 saw; Interrupts takes them over (a swallowed one too)


@contextlib.contextmanager
def ctrl_c_exits_130(prog: str, module_name: str):
    """The block's KeyboardInterrupt (or an error raised while one unwound) becomes `prog: interrupted` on stderr and
    SystemExit(130), when the module runs as the program (`module_name == "__main__"`); imported by another module
    (a test, a trial) it is left alone. Wrap the entry module's imports and its main() call in it.

    The SIGINT is also remembered: library code that swallows the KeyboardInterrupt (an import that catches
    BaseException, a `__del__` whose error Python only prints) cannot make the program go on as if no Ctrl-C came;
    the block then ends the program the same way."""
    came = STARTUP_SIGNALS
    previous = None
    if module_name == "__main__" and threading.current_thread() is threading.main_thread():
        def remember(signum, frame):
            came.append(signum)
            signal.default_int_handler(signum, frame)
        previous = signal.signal(signal.SIGINT, remember)
    try:
        yield
    except SystemExit:
        raise
    except BaseException as exc:
        if module_name != "__main__" or not _interrupt_in(exc):
            raise
        _exit_interrupted(prog)
    finally:
        if previous is not None and signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
            signal.signal(signal.SIGINT, previous)
    if came:
        _exit_interrupted(prog)


def _exit_interrupted(prog: str):
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not turn this line into a traceback
    print(f"{prog}: interrupted", file=sys.stderr, flush=True)
    raise SystemExit(130) from None


def _in_chain(exc: BaseException | None, kind: type) -> bool:
    """Whether `exc` is a `kind` or was raised while one unwound (its cause or context chain)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, kind):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _interrupt_in(exc: BaseException | None) -> bool:
    return _in_chain(exc, KeyboardInterrupt)


class Interrupted(KeyboardInterrupt):
    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def raised_by_interrupt(exc: BaseException | None) -> bool:
    """Whether `exc` is an Interrupted or was raised while one unwound: a signal that lands inside library code
    (rospy's publish lock, for one) can turn into that code's own error in its `finally`, with our Interrupted as
    the error's context; such an error is the interrupt, not a fault."""
    return _in_chain(exc, Interrupted)


class Interrupts:
    """Install with `with Interrupts() as intr:`; `intr.signum` is the first signal received (or None)."""

    def __init__(self, signals=(signal.SIGINT, signal.SIGTERM)):
        self.signals = signals
        self.signum = None
        self._depth = 0
        self._pending = False
        self._old = {}

    def __enter__(self):
        for s in self.signals:
            self._old[s] = signal.signal(s, self._handler)
        if STARTUP_SIGNALS and self.signum is None and signal.SIGINT in self.signals:
            self.signum = STARTUP_SIGNALS[0]  # a Ctrl-C during start-up that some library swallowed: check() stops
        # a file-size limit (ulimit -f) must be a write error the caller reports, not a silent kill
        self._old[signal.SIGXFSZ] = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        return self

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)

    def _handler(self, signum, _frame):
        if self.signum is None:
            self.signum = signum
        if self._depth:
            self._pending = True
            return
        raise Interrupted(signum)

    def check(self):
        """Raise Interrupted if a signal came and no deferred block is open. Called at every step by the loops: a
        signal's exception can be lost (raised while the main thread runs code that swallows it), its flag cannot."""
        if self.signum is not None and not self._depth:
            self._pending = False
            raise Interrupted(self.signum)

    @contextlib.contextmanager
    def deferred(self):
        """A block a signal must not tear (a CSV row, a checkpoint): the signal takes effect after it."""
        self._depth += 1
        try:
            yield
        finally:
            self._depth -= 1
            if not self._depth and self._pending:
                self._pending = False
                raise Interrupted(self.signum)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum if self.signum else 0

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name if self.signum else ""
