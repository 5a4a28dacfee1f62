"""Training writes TensorBoard event files beside training.csv; a resumed training does not repeat episodes."""
import csv

from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from turtlebot3_dqn import train as train_cli


def scalars(folder, tag):
    acc = EventAccumulator(str(folder))
    acc.Reload()
    return [(e.step, e.value) for e in acc.Scalars(tag)]


def test_event_files_hold_the_csv_columns_and_a_resume_purges_later_steps(tmp_path):
    save = tmp_path / "run"
    assert train_cli.main(["--stage", "1", "--episodes", "4", "--save-dir", str(save), "--save-every", "2",
                           "--quiet"]) == 0
    assert list(save.glob("events.out.tfevents.*"))
    rows = list(csv.DictReader(open(save / "training.csv")))
    score = scalars(save, "reward/total")
    assert [s for s, _ in score] == [1, 2, 3, 4]
    assert [round(v, 2) for _, v in score] == [round(float(r["score"]), 2) for r in rows]
    assert [v for _, v in scalars(save, "episode/steps")] == [float(r["steps"]) for r in rows]
    assert all(v > 0 for _, v in scalars(save, "speed/env_steps_per_s"))
    assert len(scalars(save, "learning/last_loss")) == 4
    # resume from episode 2 up to 5: episodes 3 and 4 are written again, once
    assert train_cli.main(["--stage", "1", "--episodes", "5", "--save-dir", str(save), "--quiet",
                           "--resume", str(save / "stage_1_2.pt")]) == 0
    assert [s for s, _ in scalars(save, "reward/total")] == [1, 2, 3, 4, 5]
    # --overwrite deletes the event files too (they are the training's own)
    assert train_cli.main(["--stage", "1", "--episodes", "1", "--save-dir", str(save), "--overwrite", "--quiet",
                           "--no-tensorboard"]) == 0
    assert not list(save.glob("events.out.tfevents.*"))
