"""A real episode recorded: the tape the episode gathers (always), and with the viewer extra
(rerun-sdk) the episode.rrd written from it and read back: the entities are there (both eyes'
images when the child renders both) and the one timeline covers the episode; `seriate demo
--rerun` lists episode.rrd in summary.json."""

import numpy as np
import pytest

from seriate.config import load_config
from seriate.episode import run_episode
from seriate.recording import Tape


BOTH_EYES = {"world.n_cups": 2, "camera.eyes": "both"}  # it watches with both eyes, imitates with the left


@pytest.fixture(scope="module")
def recorded():
    cfg = load_config(None, BOTH_EYES)
    tape = Tape()
    res = run_episode(cfg, "mcs", seed=0, keep_log=True, tape=tape)
    return tape, res


def test_recording_does_not_change_the_episode(recorded):
    import json

    from seriate.episode import child_record

    _, res = recorded
    plain = run_episode(load_config(None, BOTH_EYES), "mcs", seed=0, keep_log=True)
    assert json.dumps(child_record(plain), sort_keys=True) == json.dumps(child_record(res), sort_keys=True)


def test_the_episode_fills_the_tape(recorded):
    tape, res = recorded
    watch, imit = tape.phases["watching"], tape.phases["imitating"]
    assert len(watch.samples) == res.watched.frames  # one sample per frame the child saw
    assert imit.samples and imit.times()[-1] <= res.imitation_time + 1.0
    images = [s for s in watch.samples if s.image is not None]
    span = watch.times()[-1] - watch.times()[0]
    assert abs(len(images) - span * tape.image_fps) <= 2  # 10 images per simulated second
    assert watch.eyes == ("left", "right") and imit.eyes == ("left",)  # each eye the child rendered
    assert all(len(s.images) == len(s.labels) == 2 for s in images)
    assert all(lab.shape == im.shape[:2] for s in images for im, lab in zip(s.images, s.labels))
    assert not np.array_equal(images[0].images[0], images[0].images[1])  # two viewpoints
    assert any(s.focus >= 0 for s in watch.samples)  # the child attended to something
    assert any("caretaker" in h for s in watch.samples for h in s.held)  # the caretaker's acting hand
    assert any(np.all(np.isfinite(s.gaze_target)) for s in watch.samples)  # and its gaze
    assert watch.object_ids == res.learned.structure.object_ids


def test_the_recording_is_written_and_read_back(recorded, tmp_path):
    rr = pytest.importorskip("rerun")
    import pyarrow as pa
    from seriate.recording.rerun_log import TIMELINE, write_recording

    tape, res = recorded
    path = write_recording(tmp_path / "episode.rrd", tape, res, res.watched)
    entities: dict[str, int] = {}
    timed: dict[str, int] = {}  # rows on the timeline (not the static ones)
    t_min, t_max = np.inf, -np.inf
    for chunk in rr.chunk.RrdReader(path).store().stream():
        entities[chunk.entity_path] = entities.get(chunk.entity_path, 0) + chunk.num_rows
        assert set(chunk.timeline_names) <= {TIMELINE}  # one timeline, simulated time
        if TIMELINE in chunk.timeline_names:
            timed[chunk.entity_path] = timed.get(chunk.entity_path, 0) + chunk.num_rows
            column = chunk.to_record_batch().column(TIMELINE)
            t = np.asarray(column.cast(pa.int64()).to_numpy(zero_copy_only=False), dtype=float) / 1e9  # [ns] -> [s]
            t_min, t_max = min(t_min, t.min()), max(t_max, t.max())
    for e in ("/world/table", "/world/cups/cup0", "/world/cups/cup1", "/world/caretaker/head", "/world/child/head",
              "/world/caretaker_gaze", "/world/child_gaze", "/world/acting_hand", "/eye/left/image",
              "/eye/left/image/attended", "/eye/left/image/saliency", "/eye/left/image/attended/outline",
              "/eye/right/image", "/eye/right/image/attended", "/eye/right/image/saliency", "/attention/saliency/cup0",
              "/attention/inhibition/cup1", "/retrieval/goal1/shape", "/retrieval/commands", "/log/caretaker",
              "/log/child", "/structure/graph", "/structure/summary"):
        assert e in entities, e
    assert entities["/world/cups/cup0"] >= len(tape.phases["watching"].samples)  # posed per frame
    shots = {ph: sum(1 for s in tape.phases[ph].samples if s.images) for ph in ("watching", "imitating")}
    assert timed["/eye/left/image"] == shots["watching"] + shots["imitating"]
    assert timed["/eye/right/image"] == shots["watching"]  # the right eye rendered only while watching
    assert t_min <= 0.5
    assert t_max >= res.demo_time + res.imitation_time - 1.0  # covers the imitation after the demonstration
    assert t_max <= res.demo_time + res.imitation_time + 1.0


def test_demo_rerun_lists_the_recording_in_the_summary(tmp_path, capsys):
    pytest.importorskip("rerun")
    import json

    from seriate.cli import main

    out = tmp_path / "run"
    assert main(["demo", "--cups", "2", "--source", "ground_truth", "--no-speech", "--rerun", "--out", str(out)]) == 0
    files = json.loads((out / "summary.json").read_text())["files"]
    assert "episode.rrd" in files and (out / "episode.rrd").stat().st_size > 0
    assert all((out / f).exists() for f in files)  # every file listed was written
    assert "recording: " in capsys.readouterr().out
