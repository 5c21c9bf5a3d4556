"""The demonstration log: written deterministically, read back, damaged files refused."""

import dataclasses

import numpy as np
import pytest

from seriate.errors import DataFileError
from seriate.robots import HUMANOID_JOINTS
from seriate.world.config import WorldConfig
from seriate.world.demonstration import plan_demonstration, run_demonstration
from seriate.world.log import HANDS, DemoLog, load_log
from seriate.world.scene import build_scene
from seriate.world.state import world_state


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    scene = build_scene(dataclasses.replace(WorldConfig(), n_cups=2, seed=6))
    try:
        log = DemoLog(scene)
        res = run_demonstration(scene, plan_demonstration("pairing", world_state(scene)), "dls", log=log)
        assert res.outcome.matches
    finally:
        scene.close()
    folder = tmp_path_factory.mktemp("run")
    log.save(folder)
    return folder, log


def test_log_reads_back(run_folder):
    folder, log = run_folder
    a, events = load_log(folder)
    T = len(a["t"])
    assert T == len(log.rows["t"]) > 100
    assert a["cup_pos"].shape == (T, 2, 3) and a["cup_quat"].shape == (T, 2, 4)
    assert a["hand_pos"].shape == (T, len(HANDS), 3)
    assert a["q_caretaker"].shape == (T, len(HUMANOID_JOINTS)) == a["q_child"].shape
    assert np.all(np.diff(a["t"]) > 0)
    assert list(a["joint_names"]) == list(HUMANOID_JOINTS)
    assert [e["kind"] for e in events] == ["grasp", "release", "nest"]
    # the child holds its gaze posture: its joints barely move during the demonstration
    assert np.max(np.ptp(a["q_child"], axis=0)) < 0.02
    # the caretaker's joints move smoothly (no teleporting): small change per control step
    assert np.max(np.abs(np.diff(a["q_caretaker"], axis=0))) < 0.2


def test_save_is_deterministic(run_folder, tmp_path):
    folder, log = run_folder
    log.save(tmp_path)
    for f in ("demo_log.npz", "events.json"):
        assert (tmp_path / f).read_bytes() == (folder / f).read_bytes()


def test_damaged_logs_are_refused(run_folder, tmp_path):
    folder, _ = run_folder
    with pytest.raises(DataFileError, match="missing"):
        load_log(tmp_path)
    data = (folder / "demo_log.npz").read_bytes()
    (tmp_path / "demo_log.npz").write_bytes(data[: len(data) // 3])
    (tmp_path / "events.json").write_text((folder / "events.json").read_text())
    with pytest.raises(DataFileError, match="truncated"):
        load_log(tmp_path)
    (tmp_path / "demo_log.npz").write_bytes(data)
    (tmp_path / "events.json").write_text("[{")
    with pytest.raises(DataFileError):
        load_log(tmp_path)
