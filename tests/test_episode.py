"""A whole episode in the physics simulation: the caretaker demonstrates a 3-cup seriation, the
child watches through its camera, learns, and imitates with its own arm (multiple constraint
satisfaction): the two-step embedding of the paper's Figure 5, judged from the world state.

The child's learning is proven to depend on its FeatureFrames only: the stream it saw is
recorded, and a subprocess in which ``seriate.world.demonstration`` (the caretaker's script) and
the simulator's world package cannot be imported learns the same goals from the file.
"""

import json
import subprocess
import sys
import textwrap

import pytest

import numpy as np

from seriate.config import load_config
from seriate.episode import ANIMATION_FPS, run_episode
from seriate.imitation.figures import ANIMATION_SCALE
from seriate.vision import CameraConfig
from seriate.errors import ConfigError, DataFileError

FIGURE_5 = ("shape the hand, grasp cup0, carry cup0 to cup1; "
            "shape the hand, grasp cup1, carry cup1 to cup2")


@pytest.fixture(scope="module")
def episode(tmp_path_factory):
    path = tmp_path_factory.mktemp("episode") / "watched.npz"
    cfg = load_config(None, {"world.n_cups": 3})
    return run_episode(cfg, "mcs", seed=0, record_stream=str(path), keep_images=True), path


def test_figure_5_two_step_embedding(episode):
    res, _ = episode
    assert res.demo_ok
    assert [g.describe() for g in res.learned.goals] == ["cup0 into cup1", "cup0+cup1 into cup2"]
    assert res.actions_text() == FIGURE_5
    assert res.complete, res.structure_text()
    assert res.structure_text() == "cup2[cup1[cup0]]"
    assert [a.method for a in res.acts] == ["pairing", "subassembly"]
    assert all(a.criteria["size"] for a in res.acts)
    row = res.row()
    assert row["complete"] and row["subassembly"] == 1 and row["pairing"] == 1
    # the retrieval timeline holds the activations of the goal chains
    assert res.retrieval_log and res.retrieval_log[-1]["V"].shape == (2, 4)
    # the child watched the demonstration at camera.fps and imitates at camera.imitation_fps:
    # retrieval ticks on each of those frames
    cam = CameraConfig()
    assert res.watched.frames == pytest.approx(res.demo_time * cam.fps, abs=2)
    assert np.median(np.diff([e["t"] for e in res.retrieval_log])) == pytest.approx(1 / cam.imitation_fps)


def test_the_imitation_plays_on_the_robota_arm(episode, tmp_path):
    """The child's combining acts become motor targets that `seriate run` plays on the arm."""
    from seriate.cli import main
    from seriate.episode import write_outputs
    from seriate.robota_driver.workspace import load_motor_targets

    res, _ = episode
    written = {p.name for p in write_outputs(res, tmp_path)}
    assert written == {"episode.json", "motor_targets.json", "fig3_attention.png", "fig4_structure.png",
                       "fig5_timeline.png", "child_camera.gif"}
    from PIL import Image

    with Image.open(tmp_path / "child_camera.gif") as gif:  # 10 frames per simulated second once it looks
        assert 0.5 * res.imitation_time * ANIMATION_FPS <= gif.n_frames <= res.imitation_time * ANIMATION_FPS + 1
        assert gif.size == (ANIMATION_SCALE * CameraConfig().width, ANIMATION_SCALE * CameraConfig().height)
    moves = load_motor_targets(tmp_path / "motor_targets.json")
    assert [(m["target"], m["recipient"]) for m in moves] == [("cup0", "cup1"), ("cup1", "cup2")]
    assert main(["run", "--robot", "robota", "--port", "emulator", "--from", str(tmp_path)]) == 0
    played = json.loads((tmp_path / "robota_run.json").read_text())
    assert played["reached"] == played["waypoints"] == 12, played


BLOCKER = textwrap.dedent('''
    import importlib.abc, json, sys
    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if name == "seriate.world" or name.startswith("seriate.world.") or name == "pybullet":
                raise ImportError(f"{name} is not importable here")
            return None
    sys.meta_path.insert(0, Block())
    from seriate.imitation.learning import learn_from_stream
    learned = learn_from_stream(sys.argv[1])
    try:
        import seriate.world.demonstration
        blocked = False
    except ImportError:
        blocked = True
    print(json.dumps({"blocked": blocked, "goals": [g.describe() for g in learned.goals],
                      "n_ca": len(learned.structure),
                      "world_loaded": any(m.startswith("seriate.world") for m in sys.modules)}))
''')


def test_learning_needs_only_the_frames(episode):
    res, path = episode
    out = subprocess.run([sys.executable, "-c", BLOCKER, str(path)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["blocked"] and not got["world_loaded"]
    assert got["goals"] == [g.describe() for g in res.learned.goals]
    assert got["n_ca"] == len(res.learned.structure)


def test_bad_input(tmp_path):
    cfg = load_config(None, {"world.n_cups": 3})
    with pytest.raises(ConfigError, match="unknown retrieval model"):
        run_episode(cfg, "sideways", 0)
    with pytest.raises(DataFileError, match="does not exist"):
        run_episode(cfg, "mcs", 0, stream=str(tmp_path / "missing.npz"))
    bad = tmp_path / "cut.npz"
    bad.write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(DataFileError, match="truncated"):
        run_episode(cfg, "mcs", 0, stream=str(bad))


def test_structure_in_one_line():
    from seriate.episode import describe_forest

    def cup(name, relation=None, *children):
        return {"cup": name, "relation": relation, "children": list(children)}
    forest = [cup("cup2", None, cup("cup1", "inside", cup("cup0", "inside"))), cup("cup4", None, cup("cup3", "on"))]
    assert describe_forest(forest) == "cup2[cup1[cup0]] cup4[cup3 on]"
    assert describe_forest([cup("cup0"), cup("cup1")]) == "cup0 cup1"
