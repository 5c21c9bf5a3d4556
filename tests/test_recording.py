"""The episode's recording without the viewer extra: what is gathered (the tape) and how it is
marked, the scene capture, and the one-line errors of `seriate view` / `seriate demo --rerun`
when rerun-sdk is missing. (tests/test_recording_rerun.py writes and reads back a real .rrd.)"""

import json
import sys

import numpy as np
import pytest

from seriate.recording.tape import Tape, gaze_point, image_marks, structure_graph


def test_image_marks_centres_saliency_and_outline():
    labels = np.full((10, 12), 9, np.int16)  # 9: background / other
    labels[2:5, 1:4] = 0  # object 0: 3 x 3
    labels[6:9, 6:11] = 2  # object 2: 3 x 5
    m = image_marks(labels, ("cup0", "cup1", "cup2"), np.array([0.2, 0.9, 0.7]), focus=2)
    assert m["names"] == ["cup0", "cup2"]  # cup1 is not in view
    np.testing.assert_allclose(m["centres"], [[2.0, 3.0], [8.0, 7.0]])  # (column, row)
    np.testing.assert_allclose(m["saliency"], [0.2, 0.7])
    assert m["box"] == (6.0, 6.0, 11.0, 9.0)
    assert len(m["outline"]) == 2 * 5 + 2 * 1  # the ring of a 3 x 5 block
    assert all(labels[int(r), int(c)] == 2 for c, r in m["outline"])
    none = image_marks(labels, ("cup0", "cup1", "cup2"), np.zeros(3), focus=1)  # attended but hidden
    assert none["box"] is None and len(none["outline"]) == 0


def test_gaze_point_on_the_table():
    eye = np.array([0.5, 0.0, 1.0])
    down = np.array([-1.0, 0.0, -1.0]) / np.sqrt(2)
    np.testing.assert_allclose(gaze_point(eye, down, 0.75), [0.25, 0.0, 0.75])
    up = np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(gaze_point(eye, up, 0.75, reach=2.0), [0.5, 0.0, 3.0])


def test_structure_graph_is_laid_out_by_step():
    from seriate.model import ModelConfig, observe
    from seriate.model.figures import step_columns
    from seriate.model.scripted import ScriptedDemonstration

    st = observe(ScriptedDemonstration(3, seed=0), ModelConfig())
    g = structure_graph(st)
    assert g["ids"] == [f"CA{i}" for i in range(len(st))]
    assert all(a in g["ids"] and b in g["ids"] for a, b in g["edges"]) and g["edges"]
    assert np.all((g["weights"] > 0) & (g["weights"] <= 1.0)) and g["weights"].max() == pytest.approx(1.0)
    for c, members in enumerate(step_columns(st)):
        assert np.all(g["positions"][members, 0] == 200.0 * c)
    assert g["target"].sum() >= 2  # a 3-cup seriation: two target states at least


def test_images_are_kept_at_the_tape_rate():
    tape = Tape(image_fps=10.0)
    ph = tape.begin("watching", [], table_z=0.7)
    kept = []
    for k in range(31):  # 1 s at 30 frames/s
        t = k / 30
        want = tape.wants_image("watching", t)
        kept.append(want)
        from seriate.recording.tape import Sample

        ph.samples.append(Sample(t, np.zeros((0, 7)), np.zeros((4, 3)), (), np.full(3, np.nan), np.zeros(3),
                                 np.zeros(3), -1, np.zeros(1), np.zeros(1), np.zeros((1, 3)),
                                 (np.zeros((2, 2, 3), np.uint8),) if want else ()))
    assert sum(kept) == 11 and kept[0] and kept[3] and not kept[1]
    with pytest.raises(ValueError):
        tape.begin("dreaming", [], 0.7)


def test_scene_capture_reads_every_part_and_its_pose():
    import pybullet as p

    from seriate.config import load_config
    from seriate.recording.capture import SceneCapture
    from seriate.world.scene import build_scene

    scene = build_scene(load_config(None, {"world.n_cups": 2}).world)
    try:
        tape = Tape()
        cap = SceneCapture(scene, tape, "watching")
        paths = [part.path for part in cap.phase.parts]
        assert "world/table" in paths and "world/cups/cup0" in paths and "world/cups/cup1" in paths
        assert "world/caretaker/head" in paths and "world/child/head" in paths
        assert sum(x.startswith("world/child/") for x in paths) >= 10  # one part per link with a visual
        cup0 = cap.phase.parts[paths.index("world/cups/cup0")]
        colour = p.getVisualShapeData(scene.cup("cup0").body_id, physicsClientId=scene.client)[0][7]
        assert cup0.shapes[0].rgba == pytest.approx(colour) and len(cup0.shapes) == 25  # floor + 24 walls
        scene.step()
        cap.sample(scene.time, object(), -1, None, None, np.zeros((2, 3)), ("cup0", "cup1"))
        body = scene.cup("cup0").body_id
        p.resetBasePositionAndOrientation(body, (0.1, 0.2, 0.9), (0, 0, 0, 1), physicsClientId=scene.client)
        scene.step()
        cap.sample(scene.time, object(), -1, None, None, np.zeros((2, 3)), ("cup0", "cup1"))
        s0, s1 = cap.phase.samples
        k = paths.index("world/cups/cup0")
        assert s0.poses.shape == (len(paths), 7) and s1.t > s0.t
        assert np.linalg.norm(s1.poses[k, :3] - s0.poses[k, :3]) > 0.05
        assert s1.image is None and np.all(np.isnan(s1.eye))  # a source without images: no eye
        assert tape.capture_time > 0
    finally:
        scene.close()


@pytest.fixture
def no_rerun(monkeypatch):
    """As if the viewer extra were not installed."""
    monkeypatch.setitem(sys.modules, "rerun", None)
    monkeypatch.setitem(sys.modules, "rerun_cli", None)


def test_view_without_the_extra_says_how_to_install(tmp_path, capsys, no_rerun):
    from seriate.cli import main

    (tmp_path / "episode.rrd").write_bytes(b"")
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install" in err[0] and "viewer" in err[0]
    assert main(["view", "--web", str(tmp_path)]) == 2
    assert "pip install" in capsys.readouterr().err


def test_demo_rerun_without_the_extra_fails_before_running(tmp_path, capsys, no_rerun):
    from seriate.cli import main

    out = tmp_path / "run"
    assert main(["demo", "--cups", "2", "--rerun", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install" in err[0]
    assert not (out / "summary.json").exists()  # nothing ran


def test_view_refuses_a_folder_without_a_recording(tmp_path, capsys):
    from seriate.cli import main

    assert main(["view", str(tmp_path)]) == 2
    assert "no episode.rrd" in capsys.readouterr().err
    (tmp_path / "mcs-seed0").mkdir()  # an experiment's folder: its episodes' recordings are named
    (tmp_path / "mcs-seed0" / "episode.rrd").write_bytes(b"")
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mcs-seed0" in err[0]
    assert main(["view", str(tmp_path / "nowhere")]) == 2
    assert main(["view", "--web", "--port", "70000", str(tmp_path)]) == 2


def test_the_viewer_runs_with_its_analytics_off(tmp_path, monkeypatch):
    from seriate.recording import viewer

    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "user-config"))
    calls = []

    def fake_run(cmd, env, **kw):  # what `rerun analytics disable` writes
        calls.append(cmd)
        cfg = tmp_path / "cache" / "seriate" / "rerun" / "config" / "rerun" / "analytics.json"
        assert env["XDG_CONFIG_HOME"] == str(cfg.parent.parent)
        cfg.parent.mkdir(parents=True, exist_ok=True)
        cfg.write_text(json.dumps({"analytics_enabled": False, "analytics_id": "x"}))

    env, note = viewer.analytics_off_env(tmp_path / "rerun", run=fake_run)
    assert calls == [[str(tmp_path / "rerun"), "analytics", "disable"]] and note == ""
    assert env["XDG_CONFIG_HOME"].startswith(str(tmp_path / "cache"))  # not the user's own settings
    assert not (tmp_path / "user-config").exists()
    viewer.analytics_off_env(tmp_path / "rerun", run=fake_run)
    assert len(calls) == 1  # already off: not run again

    from seriate.errors import SeriateError

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "other"))
    with pytest.raises(SeriateError, match="not starting"):  # a disable that did not take: no viewer
        viewer.analytics_off_env(tmp_path / "rerun", run=lambda *a, **k: None)
    cmd = viewer.viewer_command(tmp_path / "rerun", tmp_path / "episode.rrd", web=True, port=9191)
    assert cmd[cmd.index("--bind") + 1] == "127.0.0.1" and "9191" in cmd
    assert viewer.web_address(9191).startswith("http://127.0.0.1:9191/")
