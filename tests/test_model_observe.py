"""The whole model watching a scripted 3-cup, two-step embedding demonstration."""

import subprocess
import sys
import textwrap
import types

import numpy as np
import pytest

from seriate.config import load_config
from seriate.errors import ConfigError
from seriate.model import PAPER_KINDS, ModelConfig, observe
from seriate.model.errors import StreamError
from seriate.model.scripted import ScriptedDemonstration
from seriate.model.units import FEATURES


@pytest.fixture(scope="module")
def seed0():
    demo = ScriptedDemonstration(3, seed=0)
    return demo, observe(demo, ModelConfig())


def test_structure_has_visible_and_hidden_cell_assemblies(seed0):
    demo, st = seed0
    visible = [st.describe(i) for i in range(len(st)) if st.visible[i]]
    assert visible == [f"visible({o})" for o in demo.object_ids]  # static cups and hands, first parsing
    hidden = [st.kinds[i] for i in range(len(st)) if not st.visible[i]]
    for kind in PAPER_KINDS:  # hand shaping, grasp, carry, the nested state
        assert hidden.count(kind) >= 2, kind  # one per step
    assert np.all(st.created_t[st.visible] == 0.0)
    assert np.all(np.diff(st.created_t) >= 0)  # rows in order of construction


def test_events_are_learnt_where_and_when_they_happened(seed0):
    demo, st = seed0
    first, second = demo.steps
    shape = [i for i in st.hidden(("shape",))]
    nest = [i for i in st.hidden(("nest",))]
    assert first.t_shape < st.created_t[shape[0]] < first.t_grasp + 0.5
    assert first.t_nest <= st.created_t[nest[0]] < first.t_nest + 1.0
    assert second.t_nest <= st.created_t[nest[1]] < second.t_nest + 1.0
    i = nest[0]
    assert st.members[i, demo.object_ids.index("cup0")] and st.members[i, demo.object_ids.index("cup1")]


def test_order_read_back_from_precedence_weights_in_20_of_20_seeds():
    hits = 0
    for seed in range(20):
        demo = ScriptedDemonstration(3, seed=seed)
        st = observe(demo, ModelConfig(), record=False)
        hits += st.demonstrated_order() == demo.expected_order()
    assert hits == 20


def test_precedence_is_read_from_weights_not_construction(seed0):
    """Shuffling the rows of the structure must not change the order read back."""
    demo, st = seed0
    perm = np.random.default_rng(0).permutation(len(st))
    shuffled = type(st)(
        object_ids=st.object_ids, kinds=[st.kinds[i] for i in perm], visible=st.visible[perm],
        members=st.members[perm], created_t=st.created_t[perm], location=st.location[perm],
        W_P=st.W_P[np.ix_(perm, perm)], V=st.V[perm],
    )
    assert shuffled.demonstrated_order() == demo.expected_order()
    zeroed = type(st)(**{**vars(shuffled), "W_P": np.zeros_like(shuffled.W_P)})
    assert zeroed.demonstrated_order() != demo.expected_order()


def test_trace_records_attention_and_activities(seed0):
    demo, st = seed0
    tr = st.trace
    T = len(tr["t"])
    assert T == int(round(demo.duration * demo.fps))
    assert tr["V_SA_O"].shape == (T, len(demo.object_ids)) and np.all(tr["V_SA_O"].sum(axis=1) == 1)
    assert tr["V_CA"].shape == (T, len(st)) and tr["V_CA"].max() <= 1.0


def test_stream_errors():
    demo = ScriptedDemonstration(3, seed=1)
    frames = list(demo)
    with pytest.raises(StreamError, match="empty"):
        observe([])
    other = ScriptedDemonstration(2, seed=1)
    with pytest.raises(StreamError, match="object set must stay fixed"):
        observe(frames[:3] + list(other)[:1])
    with pytest.raises(StreamError, match="times must increase"):
        observe(frames[:3] + frames[2:3])


@pytest.mark.parametrize("key,value", [("model.assemblies.theta_s", 1.5), ("model.assemblies.eta", 0.0),
                                       ("model.assemblies.tau", 1.0), ("model.recognition.theta_F", 0.0),
                                       ("model.attention.tau_inhibition", 1.0),
                                       ("model.recognition.event_window", 5.0)])
def test_out_of_range_parameters_name_the_parameter(key, value):
    with pytest.raises(ConfigError, match=key.split(".")[-1]):
        load_config(overrides={key: value})


def test_feature_layout_matches_the_vision_interface():
    from seriate.vision.frame import FEATURES as VISION_FEATURES

    assert FEATURES == VISION_FEATURES


def test_model_runs_without_the_simulator():
    """The model imports nothing from PyBullet or seriate.world (of seriate.vision only the
    FeatureFrame interface) and learns from frames alone."""
    code = textwrap.dedent("""
        import sys, types
        sys.modules["pybullet"] = None  # any import of pybullet now fails
        sys.modules["pybullet_data"] = None
        import seriate.model
        from seriate.model import observe
        from seriate.model.scripted import ScriptedDemonstration
        from seriate.model import figures
        demo = ScriptedDemonstration(3, seed=2, frame_type=types.SimpleNamespace)
        st = observe(demo, record=False)
        assert st.demonstrated_order() == demo.expected_order(), st.demonstrated_order()
        # of the vision package only the FeatureFrame interface (numpy alone)
        bad = [m for m in sys.modules if m.startswith(("seriate.world", "seriate.vision"))
               and m not in ("seriate.vision", "seriate.vision.frame")]
        assert not bad, bad
        print("ok")
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_frames_of_any_type_with_the_fields_work():
    demo = ScriptedDemonstration(3, seed=5, frame_type=types.SimpleNamespace)
    assert observe(demo, record=False).demonstrated_order() == demo.expected_order()


def test_only_the_focused_subnetwork_satisfies_its_assemblies():
    """V^SA-O of eq. 15 is the focus on the CA's own subnetwork: a resting hand 15 cm from the
    focused one (within focus_radius, where events are still seen) satisfies none of its CAs."""
    from seriate.model.observer import Observer
    from seriate.model.scripted import scene_frame

    objs = [dict(id="cup0", kind="cup", position=(0.0, 0.3, 0.78)),
            dict(id="left", kind="hand", position=(0.3, 0.45, 0.9)),
            dict(id="right", kind="hand", position=(0.3, 0.3, 0.9))]
    obs = Observer(ModelConfig(), ("cup0", "left", "right"), ("cup", "hand", "hand"), record=False)
    focused = set()
    for k in range(90):
        att = obs.step(scene_frame(k / 30, objs))
        ca = obs.assemblies
        sat = {int(np.flatnonzero(ca.members[i])[0]) for i in range(ca.m) if ca.S[i] > 0}
        if k > 0:  # (at its creation a CA satisfies: a copy of what the focus sees)
            assert sat <= {att.focus}, (k, att.focus, sat)
            focused.add(att.focus)
    assert {1, 2} <= focused  # both hands had the focus (inhibition of return), each in its turn


def test_a_distinct_feature_event_assembly_for_each_place():
    """One CA per kind of feature event between changes of a subnetwork, but per place (6.2)."""
    from seriate.model.assemblies import CellAssemblies
    from seriate.model.config import AssemblyConfig

    ca = CellAssemblies(AssemblyConfig(), 1)
    mem, drive = np.array([True]), np.full((1, 5), 0.5)
    ca.add(mem, drive, drive, np.zeros(3), "visible", 0.0, visible=True)
    ca.add(mem, drive, drive, np.zeros(3), "shape", 0.5)
    assert ca.made_since_structure(mem, "shape", np.array([0.01, 0.0, 0.0]))
    assert not ca.made_since_structure(mem, "shape", np.array([0.3, 0.0, 0.0]))
    assert not ca.made_since_structure(mem, "reach", np.zeros(3))


def test_an_event_gathers_what_follows_until_the_focus_consumes_it():
    """A hand sets off (motion), and its wrist turn (rotation) comes after the set-off's
    event_window closed but before the focus came back to it: the turn is part of the same
    event, which is read as the hand's shaping (camera seed 317 lost it: a reach, no shape)."""
    from seriate.model.observer import Observer, event_kind
    from seriate.model.recognition import EV_FEATURE, F_MOTION, F_ROTATION

    cfg = ModelConfig()
    obs = Observer(cfg, ("caretaker.left_hand",), ("hand",), record=False)

    def rec(feature):
        fe = np.zeros((1, 5), bool)
        if feature is not None:
            fe[0, feature] = True
        return types.SimpleNamespace(events=np.array([EV_FEATURE if feature is not None else 0]),
                                     feature_events=fe, net=np.array([0]))

    window = cfg.recognition.event_window
    obs._register_events(rec(F_MOTION), 1.0)  # the set-off opens the event
    obs._register_events(rec(None), 1.0 + window / 2)
    obs._register_events(rec(F_ROTATION), 1.0 + 1.5 * window)  # after the window: still pending
    assert obs.pending_t[0] == 1.0  # one event, due at its onset + event_window
    feats = obs.pending_features[[0]]
    assert feats[0, F_MOTION] and feats[0, F_ROTATION]
    assert event_kind(int(obs.pending_cause[0]), feats, np.array([True]), np.array([False]),
                      np.array([True])) == "shape"
    # an event the focus never consumes is forgotten after event_memory, and the next one opens anew
    later = 1.0 + cfg.recognition.event_memory + 0.1
    obs._register_events(rec(F_MOTION), later)
    assert obs.pending_t[0] == later and not obs.pending_features[0, F_ROTATION]
