"""runs.selection: which checkpoints are candidates (every N episodes, the last, and `upto`: as if the training had
stopped at that episode)."""
from pathlib import Path

from turtlebot3_dqn.runs.selection import candidates



def make(folder: Path, episodes) -> None:
    for e in episodes:
        (folder / f"stage_3_{e}.pt").write_bytes(b"")
    (folder / "stage_3_latest.pt").write_bytes(b"")


def test_candidates_every_n_the_last_and_upto(tmp_path):
    make(tmp_path, [25, 50, 75, 100, 110])
    assert [e for e, _ in candidates(tmp_path, "stage_3", 50)] == [50, 100, 110]
    assert [e for e, _ in candidates(tmp_path, "stage_3", 25)] == [25, 50, 75, 100, 110]
    # upto: the later checkpoints are not there for the rule, and the last is the last one up to it
    assert [e for e, _ in candidates(tmp_path, "stage_3", 50, upto=90)] == [50, 75]
    assert [e for e, _ in candidates(tmp_path, "stage_3", 25, upto=100)] == [25, 50, 75, 100]
    assert [e for e, _ in candidates(tmp_path, "stage_3", 0, upto=60)] == [50]
