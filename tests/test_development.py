"""Developmental parameters as mechanisms: stages as presets, the model's own clock (the same child
at any frame rate), joint attention in eq. 4."""

import types

import numpy as np
import pytest

from seriate.config import Config
from seriate.errors import SeriateError
from seriate.imitation.config import RetrievalConfig
from seriate.model.attention import Attention
from seriate.model.config import AttentionConfig, ModelConfig
from seriate.model.observer import observe
from seriate.model.retrieval import Retrieval, extract_goals
from seriate.model.scripted import ScriptedDemonstration, scene_frame
from seriate.model.units import Clock
from seriate.model.weights import solve_weights
from seriate.stages import STAGES, Stage, StageError, apply_stage


def test_stages_are_presets_of_the_three_parameters():
    assert list(STAGES) == ["12m", "20m", "30m"]
    assert [s.retrieval_model for s in STAGES.values()] == ["forward", "callback", "mcs"]
    for name, st in STAGES.items():
        assert isinstance(st, Stage) and st.name == name and st.why
        cfg = apply_stage(Config(), name)
        assert cfg.retrieval.model == st.retrieval_model
        for dotted, value in st.overrides.items():
            obj = cfg
            for part in dotted.split("."):
                obj = getattr(obj, part)
            assert obj == value, dotted
    # the object concept comes only with the last stage; joint attention grows
    assert [apply_stage(Config(), n).model.recognition.object_concept for n in STAGES] == [False, False, True]
    ja = [apply_stage(Config(), n).model.attention.joint_attention for n in STAGES]
    assert ja == sorted(ja) and ja[-1] == 1.0
    with pytest.raises(StageError, match="unknown stage '40m': allowed 12m, 20m, 30m"):
        apply_stage(Config(), "40m")
    assert issubclass(StageError, SeriateError)


@pytest.mark.parametrize("fps", [15.0, 60.0])
def test_clock_counts_model_ticks_not_frames(fps):
    c = Clock(1 / 30)
    n = sum(c.steps(k / fps) for k in range(int(fps) * 3 + 1))
    assert n == 1 + 90  # three seconds: 90 ticks of 1/30 s after the first, at any frame rate


def _inhibition_after(fps):
    """V^I of the attended cup one second after its inhibitory unit fired (eq. 7)."""
    cfg = ModelConfig()
    w = solve_weights(cfg.weights, cfg.attention.skin_contrast)
    objs = [dict(id="cup0", kind="cup", position=(0.0, 0.3, 0.78)),
            dict(id="cup1", kind="cup", position=(0.2, 0.3, 0.78), colour=(0.9, 0.1, 0.1))]
    att = Attention(AttentionConfig(), w, 2)
    fired, out, t = None, None, 0.0
    while t < 8.0:
        s = att.step(scene_frame(t, objs, frame_type=types.SimpleNamespace))
        if fired is None and s.V_I.max() > 0:
            fired, k = t, int(np.argmax(s.V_I))
        if fired is not None and t >= fired + 1.0:
            out = s.V_I[k]
            break
        t += 1.0 / fps
    return out


def test_inhibition_decays_alike_at_15_30_60_hz():
    v = {fps: _inhibition_after(fps) for fps in (15.0, 30.0, 60.0)}
    assert v[30.0] is not None and v[30.0] > 0
    assert v[15.0] == pytest.approx(v[30.0], rel=0.25) and v[60.0] == pytest.approx(v[30.0], rel=0.25)


@pytest.mark.parametrize("seed", [0])
def test_demonstrated_order_read_back_alike_at_15_30_60_hz(seed):
    steps = {}
    for fps in (15.0, 30.0, 60.0):
        s = observe(ScriptedDemonstration(3, seed=seed, fps=fps), record=False)
        cups = [f"cup{k}" for k in range(3)]
        goals = extract_goals(s, cups, {c: k for k, c in enumerate(cups)})
        steps[fps] = ([g.describe() for g in goals], s.demonstrated_steps())
    assert steps[15.0] == steps[30.0] == steps[60.0]


def test_retrieval_waits_in_seconds():
    """The child stops after ``idle_time`` seconds with nothing to do, at any tick rate."""
    from test_retrieval import SymbolicWorld, cups, learned

    goals = extract_goals(learned(3), cups(3), {c: k for k, c in enumerate(cups(3))})
    times = {}
    for fps in (10.0, 30.0):
        world = SymbolicWorld(3)
        world.parent = {"cup0": "cup1", "cup1": "cup2", "cup2": None}  # already done: nothing to do
        r = Retrieval(goals, cups(3), "mcs", RetrievalConfig(idle_time=2.0))
        k = 0
        while not r.finished and k < 1000:
            r.tick(world.percept())
            world.t += 1.0 / fps
            k += 1
        times[fps] = world.t
    assert times[10.0] == pytest.approx(2.0, abs=0.15) and times[30.0] == pytest.approx(2.0, abs=0.15)


def test_joint_attention_scales_gaze_following():
    """Eq. 4 with the child's share of w^T: the gazed cup's saliency grows with joint attention;
    without the caretaker's gaze there is no cue to follow."""
    cfg = ModelConfig()
    w = solve_weights(cfg.weights, cfg.attention.skin_contrast)
    objs = [dict(id="cup0", kind="cup", position=(0.0, 0.3, 0.78)),
            dict(id="cup1", kind="cup", position=(0.2, 0.3, 0.78))]
    f = scene_frame(0.0, objs, gaze_at=0, frame_type=types.SimpleNamespace)
    sal = {ja: Attention(AttentionConfig(joint_attention=ja), w, 2).step(f).V_SA[0] for ja in (0.0, 0.5, 1.0)}
    assert sal[0.0] < sal[0.5] < sal[1.0]
    absent = Attention(AttentionConfig(caretaker_gaze=False), w, 2).step(f)
    assert absent.V_T.sum() == 0.0 and absent.V_SA[0] == pytest.approx(sal[0.0])


def _goal(k, unit, recipient, t):
    from seriate.model.retrieval import Goal

    return Goal(k, ((), (), (), ()), (1.0, 1.0, 1.0, 1.0), tuple(unit), tuple(recipient), 0.1 * (k + 1), t)


@pytest.mark.parametrize("demo", ["pot", "pairing"])
def test_mcs_imitates_pot_and_pairing_as_demonstrated(demo):
    """Target states of a pot demonstration (cup0 then cup1 into cup2) and of a pairing (cup0 into
    cup2): the 30m child builds the demonstrated structure, not a seriation."""
    from test_retrieval import SymbolicWorld

    goals = [_goal(0, ["cup0"], ["cup2"], 5.0)]
    want = {"cup0": "cup2", "cup1": None, "cup2": None}
    if demo == "pot":
        goals.append(_goal(1, ["cup1"], ["cup2", "cup0"], 10.0))
        want = {"cup0": "cup2", "cup1": "cup2", "cup2": None}
    world = SymbolicWorld(3)
    world.execute = lambda cmd, w=world: _into_outer(w, cmd)
    cfg = apply_stage(Config(), "30m")
    r = Retrieval(goals, ["cup0", "cup1", "cup2"], "mcs", cfg.retrieval)
    for _ in range(3000):
        cmd = r.tick(world.percept(cfg.model.recognition.object_concept))
        world.t += 1 / 30
        if cmd is not None:
            world.execute(cmd)
        if r.finished:
            break
    assert world.parent == want and sorted(r.done) == [g.k for g in goals]


def _into_outer(world, cmd):
    """A pot: a cup put into a structure sits beside the cups already there (inside its outer cup)."""
    if cmd.action == "shape":
        world.shaped[cmd.hand] = True
    elif cmd.action == "grasp":
        world.held[cmd.hand] = cmd.target
    else:
        world.parent[cmd.target] = world.root(cmd.recipient)
        world.held[cmd.hand], world.shaped[cmd.hand] = None, False


@pytest.mark.skipif(not __import__("os").environ.get("SERIATE_ACCEPTANCE"),
                    reason="live episodes (~1-2 min each): set SERIATE_ACCEPTANCE=1")
@pytest.mark.parametrize("strategy", ["pot", "pairing"])
def test_live_mcs_imitates_pot_and_pairing_as_demonstrated(strategy):
    """The 30m (MCS) child after a pot or a pairing demonstration builds what it was shown (ground
    truth source, 3 cups, seeds SERIATE_SEED_BASE.. + 3, held out from tuning)."""
    from seriate.config import load_config
    from seriate.episode import run_episode, same_structure

    base = int(__import__("os").environ.get("SERIATE_SEED_BASE", "200"))
    cfg = apply_stage(load_config(None, {"world.n_cups": 3, "camera.source": "ground_truth",
                                         "demo.strategy": strategy}), "30m")
    same = 0
    for seed in range(base, base + 3):
        res = run_episode(cfg, "mcs", seed)
        same += bool(res.demo_ok and same_structure(res.final, res.watched.demo.final))
    assert same >= 2


@pytest.mark.skipif(int(__import__("os").environ.get("SERIATE_MCS_RATES_SEEDS", "0")) < 1,
                    reason="live episodes at 15, 30 and 60 Hz (~1 min each): set SERIATE_MCS_RATES_SEEDS=20")
def test_live_mcs_completes_alike_at_15_30_60_hz():
    """Issue 14: the MCS child (3 cups, the camera, the caretaker's control at 60 Hz) completes the
    seriation as often at camera.fps 15 and 60 as at 30 Hz, within one seed in 20;
    camera.imitation_fps a third of camera.fps (its 10 Hz default at 30). Seeds from
    SERIATE_SEED_BASE (default 400; the session-5 acceptance used 520, never looked at)."""
    import os

    from seriate.config import load_config
    from seriate.episode import run_episode

    n = int(os.environ["SERIATE_MCS_RATES_SEEDS"])
    base = int(os.environ.get("SERIATE_SEED_BASE", "400"))
    done = {}
    for fps in (15.0, 30.0, 60.0):
        cfg = load_config(None, {"world.n_cups": 3, "camera.source": "camera", "demo.control_rate": 60.0,
                                 "camera.fps": fps, "camera.imitation_fps": fps / 3})
        fails = [seed for seed in range(base, base + n) if not run_episode(cfg, "mcs", seed).complete]
        done[fps] = n - len(fails)
        print(f"MCS at camera.fps {fps:g}: complete in {done[fps]} of {n} seeds {base}-{base + n - 1} "
              f"(failing {fails})", flush=True)
    tol = int(np.ceil(n / 20))
    assert abs(done[15.0] - done[30.0]) <= tol and abs(done[60.0] - done[30.0]) <= tol, done
