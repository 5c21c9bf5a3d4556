"""The caretaker's demonstrations end in the structures they name, judged from the world state."""

import dataclasses

import numpy as np
import pybullet as p
import pytest

from seriate.world.config import DemoConfig, WorldConfig
from seriate.world.demonstration import judge, motor_targets, plan_demonstration, run_demonstration
from seriate.world.log import DemoLog
from seriate.world.scene import build_scene
from seriate.world.state import world_state


def demo(strategy, n_cups=5, seed=0, layout="random", on_step=None, log=False):
    scene = build_scene(dataclasses.replace(WorldConfig(), n_cups=n_cups, seed=seed, layout=layout))
    try:
        lg = DemoLog(scene) if log else None
        plan = plan_demonstration(strategy, world_state(scene))
        res = run_demonstration(scene, plan, on_step=on_step, log=lg)
        return res, lg
    finally:
        scene.close()


@pytest.mark.parametrize("seed", range(20))
def test_seriation_of_five_cups_for_twenty_random_layouts(seed):
    res, _ = demo("seriation", seed=seed)
    assert res.outcome.matches, (res.outcome.reason, [m.primitives for m in res.moves])
    assert res.final.chain_in_order([f"cup{k}" for k in range(5)])
    assert res.final.hidden == ("cup0", "cup1", "cup2", "cup3")  # all inside cup4, below its rim
    assert all(m.ok for m in res.moves)


def test_pairing_puts_one_cup_into_another():
    res, _ = demo("pairing", seed=7)
    (move,) = res.plan.moves
    assert res.outcome.matches
    assert res.final.parent[move.target] == move.recipient
    others = [c for c in res.final.cups if c != move.target]
    assert all(res.final.parent[c] is None for c in others)


def test_pot_moves_cups_one_by_one_into_one_cup():
    res, _ = demo("pot", seed=8)
    assert res.outcome.matches
    r = res.plan.moves[0].recipient
    assert len(res.plan.moves) == 2 and all(m.recipient == r for m in res.plan.moves)
    assert all(res.final.inside(m.target, r) for m in res.plan.moves)
    assert all(m.carried == [] for m in res.moves)  # each cup moved on its own


def test_subassembly_moves_a_structure_as_a_unit():
    res, _ = demo("subassembly", seed=9)
    assert res.outcome.matches
    last = res.moves[-1]
    assert last.carried == ["cup0"]  # cup1 was carried with cup0 inside it
    assert res.final.chain_in_order(["cup0", "cup1", last.move.recipient])


def test_standard_layout_seriation_of_eight_cups():
    res, _ = demo("seriation", n_cups=8, layout="standard")
    assert res.outcome.matches, res.outcome.reason


def test_the_hand_holds_the_cup_it_carries_and_the_gaze_follows_it():
    seen = {"held": set(), "ticks": 0}

    seen["gaze_angle"] = []

    def watch(scene):
        seen["ticks"] += 1
        target = scene.cup(seen["target"]) if "target" in seen else None
        if target is not None and seen["ticks"] % 3 == 0:  # the caretaker's eyes on the acting cup
            c = scene.cup_pose(target)[0] + [0, 0, target.spec.height / 2]
            for side in ("left", "right"):
                pos, orn = scene.link_pose("caretaker", scene.eye_link("caretaker", side))
                axis = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 0]
                d = (c - pos) / np.linalg.norm(c - pos)
                seen["gaze_angle"].append(np.degrees(np.arccos(np.clip(axis @ d, -1, 1))))
        if seen["ticks"] % 10 == 0:
            st = world_state(scene)
            if st.held["caretaker.left"] or st.held["caretaker.right"]:
                seen["held"].add(st.held["caretaker.left"] or st.held["caretaker.right"])

    scene0 = build_scene(dataclasses.replace(WorldConfig(), n_cups=3, seed=1))
    seen["target"] = plan_demonstration("pairing", world_state(scene0)).moves[0].target
    scene0.close()
    res, log = demo("pairing", n_cups=3, seed=1, on_step=watch, log=True)
    move = res.plan.moves[0]
    assert move.target == seen["target"]
    angles = np.array(seen["gaze_angle"])
    assert len(angles) > 50 and np.median(angles) < 3.0 and np.percentile(angles, 95) < 10.0
    assert seen["held"] == {move.target}
    a = log.arrays()
    k = [str(n) for n in a["cup_names"]].index(move.target)
    moving = a["move"] == 0
    # gaze target = the acting cup (its centre) while the move is under way
    d = np.linalg.norm(a["gaze_target"][moving] - a["cup_pos"][moving, k], axis=1)
    assert np.nanmax(d) < 0.05
    held = a["held"][:, list(a["hand_names"]).index(f"caretaker.{move.hand}")]
    assert set(np.unique(held)) == {-1, k}
    kinds = [e["kind"] for e in log.events]
    assert kinds == ["grasp", "release", "nest"]


def test_motor_targets_are_object_coordinates():
    res, _ = demo("pot", seed=3)
    mt = motor_targets(res)
    assert [m["action"] for m in mt] == ["carry", "carry"]
    for m, r in zip(mt, res.moves):
        assert m["target"] == r.move.target and m["recipient"] == r.move.recipient
        assert len(m["target_xyz"]) == 3 and len(m["recipient_xyz"]) == 3


def test_judge_refuses_a_wrong_structure():
    res, _ = demo("pairing", n_cups=3, seed=2)
    wrong = plan_demonstration("seriation", res.final)
    assert not judge(wrong, res.moves, res.final).matches


def test_strategies_that_need_more_cups():
    from seriate.errors import ConfigError

    scene = build_scene(dataclasses.replace(WorldConfig(), n_cups=2))
    try:
        st = world_state(scene)
        for s in ("pot", "subassembly"):
            with pytest.raises(ConfigError, match="at least 3 cups"):
                plan_demonstration(s, st, DemoConfig())
    finally:
        scene.close()


def test_seriation_with_the_dls_solver():
    scene = build_scene(dataclasses.replace(WorldConfig(), seed=21))
    try:
        res = run_demonstration(scene, plan_demonstration("seriation", world_state(scene)), solver="dls")
    finally:
        scene.close()
    assert res.outcome.matches, res.outcome.reason


@pytest.mark.parametrize("seed", [15, 28])
def test_the_caretakers_palms_move_smoothly_to_the_end(seed):
    """No palm faster than a minimum-jerk reach gets (~1.1 m/s peak): going back to rest, a hand
    that had not acted used to turn palm down at the joints' speed limits, and both palms dropped
    10-26 cm in 0.2 s beside the structure (2.3 and 3.2 m/s on these seeds)."""
    res, lg = demo("seriation", n_cups=3, seed=seed, log=True)
    assert res.outcome.matches
    t = np.asarray(lg.rows["t"])
    palms = np.asarray(lg.rows["hand_pos"])[:, :2]  # caretaker.left, caretaker.right
    speed = np.linalg.norm(np.diff(palms, axis=0), axis=2) / np.diff(t)[:, None]  # [m/s]
    assert speed.max() < 1.5, (speed.max(), t[1:][speed.max(axis=1).argmax()])
