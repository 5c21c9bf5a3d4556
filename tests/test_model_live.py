"""Integration: the caretaker demonstrates in the simulator, the child watches through its camera,
the model learns from the FeatureFrames alone (simulator -> camera -> model).

The CI test runs one demonstration (seed 0) and checks the structure, the order of the first
move's steps and that the caretaker's hand visibly turns when it shapes. The acceptance (the
whole order, at least 19 of 20 seeds, through the cameras; the ground truth of the same
demonstrations is reported alongside) takes about 90 s (three minutes on a busy machine):
``SERIATE_LIVE_SEEDS=20 pytest tests/test_model_live.py -k seeds -s``, on seeds 400-419 (held out:
never used for tuning; 300-319 were used to diagnose seeds 315 and 317); ``SERIATE_SEED_BASE=0`` runs seeds 0-19 instead (the tuning seeds).
Measured: docs/model.md.
"""

import math
import os
from dataclasses import replace

import numpy as np
import pytest

from seriate.analysis.narration import expected_steps as demonstrated
from seriate.config import load_config
from seriate.model import PAPER_KINDS, ModelConfig, observe

SEED_BASE = int(os.environ.get("SERIATE_SEED_BASE", "400"))  # first acceptance seed: held out (docs/model.md)
MIN_SHAPING = math.radians(30.0)  # [rad] least wrist turn about the forearm when shaping the hand


def watch_demonstration(seed: int, n_cups: int = 3, sources: tuple = ("camera",), rates: tuple = (),
                        control_rate: float | None = None, rate_sources: tuple = ("camera",)):
    """Run a seriation demonstration; return the child's frames from each source (one demonstration
    watched by all of them), the plan, and the hand's turn about its forearm [rad] at each shaping.
    ``rates``: frame rates [Hz] at which each of ``rate_sources`` also watches (keys ``(source, fps)``);
    ``control_rate``: the caretaker's (``demo.control_rate``; 60 Hz lets one demonstration be
    watched at 15, 30 and 60 frames/s, the sources being polled after each control step)."""
    import pinocchio as pin

    from seriate.control import primitives as prim
    from seriate.vision.record import FeatureTap
    from seriate.world.demonstration import plan_demonstration, run_demonstration
    from seriate.world.scene import build_scene
    from seriate.world.state import world_state

    overrides = {"world.n_cups": n_cups, "world.seed": seed, "world.layout": "random", "demo.strategy": "seriation"}
    if control_rate is not None:
        overrides["demo.control_rate"] = control_rate
    cfg = load_config(overrides=overrides)
    turns: list[float] = []
    shape_hand = prim.shape_hand

    def measured_shape_hand(servo, side, *args, **kwargs):
        _, R0 = servo.palm_measured(side)
        res = shape_hand(servo, side, *args, **kwargs)
        _, R1 = servo.palm_measured(side)
        turns.append(abs(float(pin.log3(R0.T @ R1)[2])))  # palm +Z: the fingers, the forearm's axis
        return res

    scene = build_scene(cfg.world)
    prim.shape_hand = measured_shape_hand
    try:
        keys = list(sources) + [(s, f) for s in rate_sources for f in rates]
        taps = [FeatureTap(scene, replace(cfg.camera, source=k) if isinstance(k, str)
                           else replace(cfg.camera, source=k[0], fps=k[1])) for k in keys]
        plan = plan_demonstration(cfg.demo.strategy, world_state(scene), cfg.demo)

        def on_step(sc):
            for tap in taps:
                tap(sc)
        run_demonstration(scene, plan, cfg.control.solver, cfg.demo, cfg.control, on_step=on_step)
    finally:
        prim.shape_hand = shape_hand
        scene.close()
    return {k: tap.frames for k, tap in zip(keys, taps)}, plan, turns


def expected_steps(plan) -> tuple[list[tuple[str, frozenset]], str]:
    """(kind, cups) of each demonstrated step, and the hand of the first move."""
    return demonstrated(plan), f"caretaker.{plan.moves[0].hand}_hand"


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
    streams, plan, turns = watch_demonstration(seed=0)
    frames = streams["camera"]
    assert frames and frames[0].source == "camera"
    # the hand shapes (turns about its forearm) before every grasp: an event there is to learn
    assert len(turns) == len(plan.moves) and min(turns) >= MIN_SHAPING, np.degrees(turns)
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
                    reason="set SERIATE_LIVE_SEEDS=20 to run the 20-seed acceptance (about 90 s)")
def test_live_order_over_seeds():
    """Each seed's demonstration is run once and watched by the cameras and the ground truth."""
    n = int(os.environ["SERIATE_LIVE_SEEDS"])
    failures: dict[str, dict] = {"camera": {}, "ground_truth": {}}
    small_turns = {}
    seeds = range(SEED_BASE, SEED_BASE + n)
    for seed in seeds:
        streams, plan, turns = watch_demonstration(seed, sources=tuple(failures))
        if min(turns) < MIN_SHAPING:
            small_turns[seed] = np.degrees(turns)
        for source, frames in streams.items():
            problems = check(observe(frames, ModelConfig(), record=False), plan)
            if problems:
                failures[source][seed] = problems
    for source, fails in failures.items():
        print(f"{source}: order read back matches the demonstration in {n - len(fails)} of {n} seeds "
              f"{seeds.start}-{seeds.stop - 1} (failing seeds {sorted(fails)})")
    assert not small_turns, small_turns
    assert n - len(failures["camera"]) >= int(np.ceil(0.95 * n)), failures["camera"]


@pytest.mark.skipif(int(os.environ.get("SERIATE_LIVE_RATES_SEEDS", "0")) < 1,
                    reason="set SERIATE_LIVE_RATES_SEEDS=20 to run the frame-rate acceptance (issue 14, ~10 min)")
def test_live_order_alike_at_15_30_60_hz():
    """Issue 14: one demonstration per seed (the caretaker's control at 60 Hz) watched by each source
    at 15, 30 and 60 frames/s; the read-back of the demonstrated order must hold in as many seeds
    at 15 and at 60 Hz as at 30 Hz, within one seed in 20. Seeds from SERIATE_SEED_BASE (default
    400; the session-5 acceptance used 520, never looked at)."""
    n = int(os.environ["SERIATE_LIVE_RATES_SEEDS"])
    rates = (15.0, 30.0, 60.0)
    sources = ("camera", "ground_truth")
    fails = {(s, f): [] for s in sources for f in rates}
    seeds = range(SEED_BASE, SEED_BASE + n)
    for seed in seeds:
        streams, plan, _ = watch_demonstration(seed, sources=(), rates=rates, control_rate=60.0, rate_sources=sources)
        for key in fails:
            if check(observe(streams[key], ModelConfig(), record=False), plan):
                fails[key].append(seed)
        print(f"seed {seed}: " + ", ".join(f"{s} {f:g} Hz {'fail' if seed in v else 'ok'}"
                                           for (s, f), v in fails.items()), flush=True)
    for (s, f), v in fails.items():
        print(f"{s} at {f:g} Hz: order read back in {n - len(v)} of {n} seeds {seeds.start}-{seeds.stop - 1} "
              f"(failing {v})")
    ok = {f: n - len(fails[("camera", f)]) for f in rates}
    assert abs(ok[15.0] - ok[30.0]) <= int(np.ceil(n / 20)) and abs(ok[60.0] - ok[30.0]) <= int(np.ceil(n / 20)), ok
