"""Run logs: CSV rows, TensorBoard events, truncation on resume."""

from __future__ import annotations

from pathlib import Path

from oi.runners.envs import EpisodeRecord
from oi.runners.metrics import RunLogger, read_episodes


def record(episode: int) -> EpisodeRecord:
    return EpisodeRecord(0, episode, 10 * episode, 1.5, 0.9, 5.0, 2, True)


def test_episodes_and_scalars_on_disk_and_truncated_on_resume(tmp_path: Path) -> None:
    logger = RunLogger(tmp_path)
    for k, frames in enumerate((100, 200, 300), start=1):
        logger.episode(frames, record(k))
        logger.scalars(frames, k, {"losses/value_loss": 0.5 * k})
    logger.close()
    rows = read_episodes(tmp_path / "episodes.csv")
    assert [(r["frames"], r["episode"], r["length"], r["success"]) for r in rows] == [
        (100, 1, 10, 1),
        (200, 2, 20, 1),
        (300, 3, 30, 1),
    ]
    assert list(tmp_path.glob("events.out.tfevents.*"))
    # resuming from a checkpoint at 200 frames drops what was logged after it
    RunLogger(tmp_path, resume_frames=200, tensorboard=False).close()
    assert [r["frames"] for r in read_episodes(tmp_path / "episodes.csv")] == [100, 200]
    scalars = (tmp_path / "scalars.csv").read_text().splitlines()
    assert scalars == ["frames,update,name,value", "100,1,losses/value_loss,0.5", "200,2,losses/value_loss,1"]


def _scalars_as_read(folder: Path, tag: str) -> list[tuple[int, float]]:
    """What a plain reader of the event files sees (every file, in order, no purge applied)."""
    from tensorboard.backend.event_processing.event_file_loader import EventFileLoader

    found = []
    for path in sorted(folder.glob("events.out.tfevents.*")):
        for event in EventFileLoader(str(path)).Load():
            for value in event.summary.value:
                if value.tag == tag:
                    found.append((int(event.step), round(float(value.tensor.float_val[0]), 3)))
    return found


def test_a_resumed_runs_tensorboard_files_hold_what_its_csv_holds(tmp_path: Path) -> None:
    import time

    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from oi.runners.metrics import read_events

    logger = RunLogger(tmp_path)
    for k, frames in enumerate((100, 200, 300), start=1):
        logger.episode(frames, record(k))
        logger.scalars(frames, k, {"losses/value_loss": 0.5 * k})
    logger.close()  # killed after 300 frames; the last checkpoint was at 200
    time.sleep(1.1)  # the next event file's name (its time stamp) sorts after this one's
    logger = RunLogger(tmp_path, resume_frames=200)
    for k, frames in ((3, 250), (4, 300)):
        logger.episode(frames, record(k))
        logger.scalars(frames, k, {"losses/value_loss": 10.0 + k})
    logger.close()
    csv_rows = [(int(r["frames"]), r["length"]) for r in read_episodes(tmp_path / "episodes.csv")]
    assert csv_rows == [(100, 10), (200, 20), (250, 30), (300, 40)]
    lengths = _scalars_as_read(tmp_path, "charts/episode_length")
    assert lengths == [(100, 10.0), (200, 20.0), (250, 30.0), (300, 40.0)]  # no overlap, nothing lost
    assert _scalars_as_read(tmp_path, "losses/value_loss") == [(100, 0.5), (200, 1.0), (250, 13.0),
                                                               (300, 14.0)]
    assert [(s, v) for t, s, v in read_events(tmp_path) if t == "losses/value_loss"] == \
        [(100, 0.5), (200, 1.0), (250, 13.0), (300, 14.0)]
    # TensorBoard itself shows the same (its purge of the restart removes nothing the CSV keeps)
    accumulator = EventAccumulator(str(tmp_path))
    accumulator.Reload()
    assert [(e.step, e.value) for e in accumulator.Scalars("charts/episode_length")] == \
        [(100, 10.0), (200, 20.0), (250, 30.0), (300, 40.0)]
