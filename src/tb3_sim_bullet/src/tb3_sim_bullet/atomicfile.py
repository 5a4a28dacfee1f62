"""Atomic file replacement: a new version of a file is written beside it and put in place with one `os.replace`, so
a reader (or a crash, a full disk, a kill) sees the old file or the complete new one, never a part of it.

    atomic_write(path, text_or_bytes)              # the whole content at once
    with AtomicFile(path, "w") as af:              # written through af.file; replaced on a clean exit,
        af.file.write(...)                         # the temp file removed on an exception
    with AtomicFile(path, name_only=True) as af:   # for writers that want a file name (QImage.save, bag writers)
        ok = writer.save(str(af.tmp))
        if not ok:
            af.discard()                           # the old file stays

The temp file is `.<name>.<random>.tmp` in the same directory (same file system, so the replace is atomic), created
with the permissions `open()` gives a new file (0666 less the umask). No rospy, no third-party imports.
"""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["AtomicFile", "atomic_write"]


class AtomicFile:
    """A new version of `path` in a temp file beside it; `commit()` puts it in place, `discard()` drops it.

    mode: "wb" (default) or "w" (text; `encoding` as for open()); fsync: flush the data to disk before the replace
    (a crash right after the replace then cannot leave an empty file under the final name); name_only: the temp file
    is created and closed at once, `file` is None, and the caller writes `tmp` by name."""

    def __init__(self, path, mode: str = "wb", *, fsync: bool = True, name_only: bool = False,
                 encoding: str | None = None):
        if mode not in ("w", "wb"):
            raise ValueError(f"AtomicFile mode must be 'w' or 'wb', not {mode!r}")
        self.path = Path(path)
        self.fsync = fsync
        self.done = False
        fd, self.tmp = _create_beside(self.path)
        if name_only:
            os.close(fd)
            self.file = None
        else:
            try:
                self.file = os.fdopen(fd, mode, encoding=encoding)
            except BaseException:
                os.close(fd)
                self.tmp.unlink(missing_ok=True)
                raise

    def commit(self) -> Path:
        """Flush (and fsync) the temp file and replace `path` with it; on an OSError the temp file is removed."""
        if self.done:
            raise ValueError(f"{self.path}: this new version was already committed or discarded")
        try:
            if self.file is not None:
                self.file.flush()
                if self.fsync:
                    os.fsync(self.file.fileno())
                self.file.close()
            elif self.fsync:
                fd = os.open(self.tmp, os.O_RDONLY)
                try:
                    os.fsync(fd)
                finally:
                    os.close(fd)
            os.replace(self.tmp, self.path)
        except BaseException:
            self.discard()
            raise
        self.done = True
        return self.path

    def discard(self) -> None:
        """Drop the new version (`path` stays as it was); a no-op after commit() or discard()."""
        if self.done:
            return
        self.done = True
        if self.file is not None:
            try:
                self.file.close()
            except OSError:
                pass  # a failed flush of data that is being thrown away
        self.tmp.unlink(missing_ok=True)

    def __enter__(self) -> AtomicFile:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.discard()
        elif not self.done:
            self.commit()


def atomic_write(path, data: bytes | str, *, fsync: bool = True, encoding: str = "utf-8") -> Path:
    """Replace `path` atomically by `data` (str is written in `encoding`); returns `path`."""
    with AtomicFile(path, "w" if isinstance(data, str) else "wb", fsync=fsync,
                    encoding=encoding if isinstance(data, str) else None) as af:
        assert af.file is not None  # not name_only
        af.file.write(data)
    return af.path


def _create_beside(path: Path):
    """(fd, temp path) of a new, exclusively created `.<name>.<random>.tmp` in path's directory."""
    while True:
        tmp = path.with_name(f".{path.name}.{os.urandom(4).hex()}.tmp")
        try:
            return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666), tmp
        except FileExistsError:
            continue
