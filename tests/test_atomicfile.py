"""tb3_sim_bullet.atomicfile: a file is replaced whole or not at all, and no temp file is left behind."""
import os

import pytest

from tb3_sim_bullet.atomicfile import AtomicFile, atomic_write


def leftovers(d):
    return sorted(p.name for p in d.iterdir() if p.name.endswith(".tmp"))


def test_atomic_write_text_and_bytes(tmp_path):
    f = tmp_path / "a.json"
    assert atomic_write(f, "{}\n") == f and f.read_text() == "{}\n"
    atomic_write(f, b"\x00\x01", fsync=False)
    assert f.read_bytes() == b"\x00\x01" and leftovers(tmp_path) == []


def test_permissions_are_those_of_a_new_file(tmp_path):
    old = os.umask(0o022)
    try:
        atomic_write(tmp_path / "p", "x")
    finally:
        os.umask(old)
    assert (tmp_path / "p").stat().st_mode & 0o777 == 0o644


def test_an_exception_keeps_the_old_file(tmp_path):
    f = tmp_path / "run.json"
    f.write_text("old")
    with pytest.raises(RuntimeError):
        with AtomicFile(f, "w") as af:
            af.file.write("half")
            raise RuntimeError("cut short")
    assert f.read_text() == "old" and leftovers(tmp_path) == []


def test_two_files_committed_in_order(tmp_path):
    a, b = AtomicFile(tmp_path / "m.pt"), AtomicFile(tmp_path / "m.json", "w")
    a.file.write(b"weights")
    b.file.write("{}")
    assert not (tmp_path / "m.pt").exists()  # nothing under the final names before commit
    a.commit()
    b.commit()
    assert (tmp_path / "m.pt").read_bytes() == b"weights" and (tmp_path / "m.json").read_text() == "{}"
    with pytest.raises(ValueError):
        a.commit()


def test_name_only_for_writers_that_want_a_file_name(tmp_path):
    f = tmp_path / "shot.png"
    with AtomicFile(f, name_only=True) as af:
        assert af.file is None and af.tmp.parent == tmp_path and af.tmp.name.startswith(".shot.png.")
        af.tmp.write_bytes(b"png")
    assert f.read_bytes() == b"png"
    with AtomicFile(f, name_only=True) as af:
        af.tmp.write_bytes(b"broken")
        af.discard()  # the writer reported failure
    assert f.read_bytes() == b"png" and leftovers(tmp_path) == []


def test_missing_directory_is_an_oserror(tmp_path):
    with pytest.raises(FileNotFoundError):
        atomic_write(tmp_path / "no" / "such", "x")
