"""Integration: the caretaker demonstrates in the simulator, the child watches through its camera,
the model learns from the FeatureFrames alone (simulator -> camera -> model).

The CI test runs one demonstration (seed 0) and checks the structure and the order of the first
move's steps. The acceptance (the whole order, at least 19 of 20 seeds) takes a few minutes:
``SERIATE_LIVE_SEEDS=20 pytest tests/test_model_live.py -k seeds -s``. Measured: see docs/model.md.
"""

import os

import numpy as np
import pytest

from seriate.config import load_config
from seriate.model import PAPER_KINDS, ModelConfig, observe


def watch_demonstration(seed: int, n_cups: int = 3, source: str = "camera"):
    """Run a seriation demonstration; return the child's frames and the expected steps."""
    from seriate.vision.record import FeatureTap
    from seriate.world.demonstration import plan_demonstration, run_demonstration
    from seriate.world.scene import build_scene
    from seriate.world.state import world_state

    cfg = load_config(overrides={"world.n_cups": n_cups, "world.seed": seed, "camera.source": source,
                                 "world.layout": "random", "demo.strategy": "seriation"})
    scene = build_scene(cfg.world)
    try:
        tap = FeatureTap(scene, cfg.camera)
        plan = plan_demonstration(cfg.demo.strategy, world_state(scene), cfg.demo)
        run_demonstration(scene, plan, cfg.control.solver, cfg.demo, cfg.control, on_step=tap)
    finally:
        scene.close()
    return tap.frames, plan


def expected_steps(plan) -> tuple[list[tuple[str, frozenset]], str]:
    """(kind, cups) of each demonstrated step, and the hand of the first move."""
    contents: dict[str, set] = {}
    steps = []
    for mv in plan.moves:
        held = {mv.target} | contents.get(mv.target, set())
        into = held | {mv.recipient} | contents.get(mv.recipient, set())
        steps += [("grasp", frozenset(held)), ("carry", frozenset(held)), ("nest", frozenset(into))]
        contents[mv.recipient] = contents.get(mv.recipient, set()) | held
    return steps, f"caretaker.{plan.moves[0].hand}_hand"


def check(structure, plan) -> list[str]:
    """What differs between the structure and the demonstration (empty: it matches)."""
    problems = []
    want, hand = expected_steps(plan)
    got = structure.demonstrated_steps()
    if got != want:
        problems.append(f"steps read back {got}, demonstrated {want}")
    order = structure.precedence_order(PAPER_KINDS)
    grasps = [j for j, i in enumerate(order) if structure.kinds[i] == "grasp"]
    h = structure.object_ids.index(hand)
    shaped = bool(grasps) and any(structure.kinds[i] == "shape" and structure.members[i, h]
                                  for i in order[: grasps[0]])
    if not shaped:
        problems.append(f"no shaping of {hand} read before the first grasp")
    return problems


def test_live_camera_demonstration_is_learnt():
    frames, plan = watch_demonstration(seed=0)
    assert frames and frames[0].source == "camera"
    st = observe(frames, ModelConfig())
    ids = frames[0].object_ids
    seen = [o for k, o in enumerate(ids) if frames[0].visible[k]]
    visible = {st.describe(i) for i in range(len(st)) if st.visible[i]}
    for o in seen:  # static cups and hands, at the first parsing of the scene
        assert f"visible({o})" in visible
    assert {f"cup{k}" for k in range(3)} <= set(seen)
    hidden = [st.kinds[i] for i in range(len(st)) if not st.visible[i]]
    for kind in PAPER_KINDS:  # hand shaping, grasp, carry, the nested state
        assert kind in hidden, kind
    # the first move's grasp, carry and nested state, then the second nested state, read back
    # from the precedence weights in the demonstrated order (the whole order over 20 seeds: below)
    want, _ = expected_steps(plan)
    got = st.demonstrated_steps()
    first = [got.index(s) for s in want[:3]]
    assert first == sorted(first), got
    assert got.index(want[2]) < len(got) - 1 - got[::-1].index(want[5]), got
    assert np.isfinite(st.W_P).all() and st.W_P.max() > 0


@pytest.mark.skipif(int(os.environ.get("SERIATE_LIVE_SEEDS", "0")) < 1,
                    reason="set SERIATE_LIVE_SEEDS=20 to run the 20-seed acceptance (about 4 minutes)")
def test_live_order_over_seeds():
    n = int(os.environ["SERIATE_LIVE_SEEDS"])
    failures = {}
    for seed in range(n):
        frames, plan = watch_demonstration(seed)
        problems = check(observe(frames, ModelConfig(), record=False), plan)
        if problems:
            failures[seed] = problems
    hits = n - len(failures)
    print(f"order read back matches the demonstration in {hits} of {n} seeds")
    assert hits >= int(np.ceil(0.95 * n)), failures
