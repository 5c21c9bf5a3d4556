"""Retrieval (eqs. 16, 17) and the three models on a structure learned from a scripted stream,
acting on a small symbolic world (the commands change it as the arm would)."""

import numpy as np
import pytest

from seriate.analysis import classify_acts
from seriate.errors import ConfigError
from seriate.imitation.config import RetrievalConfig
from seriate.model.observer import observe
from seriate.model.retrieval import Percept, Retrieval, extract_goals, simulate
from seriate.model.scripted import ScriptedDemonstration
from seriate.world.state import WorldState

_LEARNED = {}


def learned(n, seed=1):
    if (n, seed) not in _LEARNED:
        _LEARNED[(n, seed)] = observe(ScriptedDemonstration(n, seed=seed), record=False)
    return _LEARNED[(n, seed)]


def cups(n):
    return [f"cup{k}" for k in range(n)]


class SymbolicWorld:
    """Cups on a line; shape / grasp / carry change it as the child's arm would."""

    def __init__(self, n, order=None):
        order = order or list(range(n))
        self.pos = {f"cup{k}": np.array([0.25, -0.2 + 0.1 * i, 0.75]) for i, k in enumerate(order)}
        self.parent = {c: None for c in self.pos}
        self.held = {"left": None, "right": None}
        self.shaped = {"left": False, "right": False}
        self.t = 0.0

    def root(self, c):
        while self.parent[c] is not None:
            c = self.parent[c]
        return c

    def inner(self, c):  # innermost cup of c's structure (where a new cup lands)
        kids = [k for k, p in self.parent.items() if p == c]
        return self.inner(kids[0]) if kids else c

    def percept(self, compound=True):
        return Percept(self.t, dict(self.parent), {c: True for c in self.pos},
                       {c: self.pos[self.root(c)] for c in self.pos},
                       {"left": np.array([0.35, -0.1, 0.8]), "right": np.array([0.35, 0.1, 0.8])},
                       dict(self.held), dict(self.shaped), compound=compound)

    def execute(self, cmd):
        if cmd.action == "shape":
            self.shaped[cmd.hand] = True
        elif cmd.action == "grasp":
            self.held[cmd.hand] = cmd.target
        else:
            self.parent[cmd.target] = self.inner(self.root(cmd.recipient))
            self.held[cmd.hand], self.shaped[cmd.hand] = None, False

    def state(self):
        d = {c: {"index": int(c[3:]), "position": list(self.pos[c]), "orientation": [0, 0, 0, 1], "tilt": 0.0,
                 "parent": self.parent[c], "relation": "inside" if self.parent[c] else None, "hidden": False}
             for c in self.pos}
        return WorldState.from_dict({"t": self.t, "cups": d, "hidden": [], "held": {}})


def stage_config(name):
    """The retrieval section and the object concept of a developmental stage (seriate/stages.py)."""
    from seriate.config import Config
    from seriate.stages import apply_stage

    cfg = apply_stage(Config(), name)
    return cfg.retrieval, cfg.model.recognition.object_concept


def imitate(n, model, seed=0, order=None, rcfg=None, compound=True):
    s = learned(n)
    goals = extract_goals(s, cups(n), {c: k for k, c in enumerate(cups(n))})
    world = SymbolicWorld(n, order)
    r = Retrieval(goals, cups(n), model, rcfg, seed=seed)
    words, states = [], [world.state()]
    for _ in range(2000):
        cmd = r.tick(world.percept(compound))
        world.t += 1 / 30
        if cmd is not None:
            words.append(cmd.words())
            world.execute(cmd)
            if cmd.action == "carry":
                states.append(world.state())
        if r.finished:
            break
    return words, states, r


def test_goals_from_a_learned_seriation():
    goals = extract_goals(learned(3), cups(3), {c: k for k, c in enumerate(cups(3))})
    assert [(g.unit, g.recipient) for g in goals] == [(("cup0",), ("cup1",)), (("cup1", "cup0"), ("cup2",))]
    assert all(len(ca) >= 1 for g in goals for ca in g.cas[1:])


def test_mcs_reproduces_figure_5_order():
    words, states, r = imitate(3, "mcs")
    assert words == ["shape the hand", "grasp cup0", "carry cup0 to cup1",
                     "shape the hand", "grasp cup1", "carry cup1 to cup2"]
    assert states[-1].chain_in_order(cups(3))
    # sequential activation: the grasp node is active only after the hand shaping was satisfied
    assert r.log and max(float(e["V"].max()) for e in r.log) > 0.5


@pytest.mark.parametrize("n", [3, 5])
def test_stages_strategies(n):
    """The combining methods along the stages' parameters (no rule names a method): a child
    without the object concept cannot move a nest as a unit, so no subassembly before 30m."""
    methods = {}
    for stage, model in (("12m", "forward"), ("20m", "callback"), ("30m", "mcs")):
        rcfg, compound = stage_config(stage)
        ms = []
        for seed in range(6):
            rng = np.random.default_rng(seed)
            _, states, _ = imitate(n, model, seed=seed, order=list(rng.permutation(n)), rcfg=rcfg,
                                   compound=compound)
            ms += [a.method for a in classify_acts(states)]
        methods[stage] = ms
    assert "subassembly" not in methods["12m"] and "subassembly" not in methods["20m"]
    assert methods["12m"] and methods["20m"]
    assert methods["30m"].count("subassembly") == 6 * (n - 2)
    print(methods)


def test_object_concept_makes_subassembly_possible():
    """The same forward child with and without the object concept: only with it is a structure
    it built an object it can move (a subassembly can then occur)."""
    found = {}
    for compound in (False, True):
        ms = []
        for seed in range(8):
            rng = np.random.default_rng(seed)
            _, states, _ = imitate(5, "forward", seed=seed, order=list(rng.permutation(5)), compound=compound)
            ms += [a.method for a in classify_acts(states)]
        found[compound] = ms
    assert "subassembly" not in found[False]
    assert "subassembly" in found[True]


def test_simulation_orders_goals_and_fails_when_impossible():
    goals = extract_goals(learned(3), cups(3), {c: k for k, c in enumerate(cups(3))})
    plan = simulate(list(reversed(goals)), {c: None for c in cups(3)})
    assert [g.k for g in plan] == [0, 1]
    # cup2 already inside cup0's... an impossible start: cup1 holds cup2, nothing can be done
    assert simulate(goals, {"cup0": None, "cup1": None, "cup2": "cup1"}) is None


def test_bad_model_and_parameters():
    with pytest.raises(ConfigError, match="unknown retrieval model"):
        Retrieval([], cups(3), "backward")
    with pytest.raises(ConfigError, match="theta_p"):
        Retrieval([], cups(3), "mcs", RetrievalConfig(theta_p=1.5))


def test_a_unit_keeps_the_cups_hidden_in_it():
    """A grasp CA that saw only the outer cup of a carried nest (the inner ones hidden inside it)
    still moves them: the unit takes the cups earlier steps put into it, and MCS can plan."""
    import copy

    s = copy.deepcopy(learned(5))
    sizes = {c: k for k, c in enumerate(cups(5))}
    full = extract_goals(s, cups(5), sizes)
    ids = list(s.object_ids)
    for ca in full[2].cas[1]:  # the grasp of step 3 sees cup2 alone
        for c in ("cup0", "cup1"):
            s.members[ca][ids.index(c)] = False
    partial = extract_goals(s, cups(5), sizes)
    assert [g.unit for g in partial] == [g.unit for g in full]
    assert partial[2].unit == ("cup2", "cup1", "cup0") and partial[3].unit[0] == "cup3"
    assert [g.k for g in simulate(partial, {c: None for c in cups(5)})] == [0, 1, 2, 3]


def test_goals_survive_nearly_equal_perceived_sizes():
    """Perceived sizes of neighbouring cups can come out in the wrong order (cup2 seen a little
    larger than cup3): the outer cup of a unit is the one nothing was put into it from, and a
    grasp of the unit moved by the step before is that step seen again."""
    sizes = {"cup0": 0.0, "cup1": 1.0, "cup2": 3.0, "cup3": 2.9, "cup4": 4.0}
    goals = extract_goals(learned(5), cups(5), sizes)
    assert [(g.top, g.into) for g in goals] == [("cup0", "cup1"), ("cup1", "cup2"), ("cup2", "cup3"), ("cup3", "cup4")]
    assert [len(g.unit) for g in goals] == [1, 2, 3, 4]


def test_mcs_tries_a_failed_goal_with_the_other_hand():
    goals = extract_goals(learned(3), cups(3), {c: k for k, c in enumerate(cups(3))})
    world = SymbolicWorld(3)
    r = Retrieval(goals, cups(3), "mcs")

    def next_command():
        for _ in range(200):
            cmd = r.tick(world.percept())
            world.t += 1 / 30
            if cmd is not None:
                return cmd
        return None

    first = next_command()
    assert first is not None and first.action == "shape"
    r.failed()  # the arm could not do it
    again = next_command()
    assert again is not None and again.target == first.target and again.hand != first.hand
    r.failed()  # failed with both hands: given up (max_attempts = 2)
    assert goals[0].k in r.given_up


def test_mcs_leaves_out_a_target_state_that_fits_no_order():
    """A wrongly learned target state (a structure into the smallest cup) makes the whole set
    unsatisfiable; MCS meets all the others and still completes the seriation."""
    from dataclasses import replace

    goals = extract_goals(learned(3), cups(3), {c: k for k, c in enumerate(cups(3))})
    bogus = replace(goals[1], k=2, unit=("cup2", "cup1"), recipient=("cup0",))
    assert simulate(goals + [bogus], {c: None for c in cups(3)}) is None
    world = SymbolicWorld(3)
    r = run_mcs(None, world, r=Retrieval(goals + [bogus], cups(3), "mcs"))
    assert world.state().chain_in_order(cups(3)) and {g.k for g in r.unmet} == {2}


def run_mcs(goals, world, fail_carries=0, model="mcs", r=None):
    """Run MCS (or ``r``, a Retrieval already set up) on the symbolic world; the first
    ``fail_carries`` carries fail (the cup is put back on the table where it was: the world said no)."""
    r = r if r is not None else Retrieval(goals, sorted(world.pos), model)
    failed = 0
    for _ in range(4000):
        cmd = r.tick(world.percept())
        world.t += 1 / 30
        if cmd is not None:
            if cmd.action == "carry" and failed < fail_carries:
                failed += 1
                world.held[cmd.hand], world.shaped[cmd.hand] = None, False
            else:
                world.execute(cmd)
        if r.finished:
            break
    return r


@pytest.mark.parametrize("n_bogus", [1, 2, 3])
def test_mcs_pursues_the_goals_it_can_meet_with_any_number_of_wrong_ones(n_bogus):
    """Wrongly learned target states (5 cups): MCS simulates the order that meets the most stored
    goals and carries it out: the seriation is completed, the wrong goals are left unmet."""
    from dataclasses import replace

    goals = extract_goals(learned(5), cups(5), {c: k for k, c in enumerate(cups(5))})
    wrong = [replace(goals[1], k=4, unit=("cup4",), recipient=("cup0",)),
             replace(goals[2], k=5, unit=("cup4", "cup3"), recipient=("cup1",)),
             replace(goals[0], k=6, unit=("cup3",), recipient=("cup0",))][:n_bogus]
    assert simulate(goals + wrong, {c: None for c in cups(5)}) is None
    world = SymbolicWorld(5)
    r = run_mcs(goals + wrong, world)
    assert world.state().chain_in_order(cups(5))
    assert {g.k for g in r.unmet} == {g.k for g in wrong}


def test_mcs_replans_after_failed_acts():
    """A carry that fails (the cup back on the table) does not stop MCS: it re-simulates from
    what it sees and completes the seriation (4 cups); failed with both hands (max_attempts 2),
    the goal is given up and MCS still meets the goals that remain (partial completion)."""
    goals = extract_goals(learned(4), cups(4), {c: k for k, c in enumerate(cups(4))})
    world = SymbolicWorld(4)
    r = run_mcs(goals, world, fail_carries=1)
    assert world.state().chain_in_order(cups(4)), r.done
    world = SymbolicWorld(4)
    r = run_mcs(goals, world, fail_carries=2)
    assert r.given_up == {0} and r.done == [1, 2]
    assert world.parent == {"cup0": None, "cup1": "cup2", "cup2": "cup3", "cup3": None}


def test_mcs_partial_completion_when_a_goal_is_given_up():
    """A goal failed with both hands is given up; MCS still meets every goal that does not need it
    (partial completion, not paralysis)."""
    goals = extract_goals(learned(5), cups(5), {c: k for k, c in enumerate(cups(5))})
    world = SymbolicWorld(5)
    r = Retrieval(goals, cups(5), "mcs")
    r.given_up.add(goals[0].k)  # cup0 into cup1 cannot be done
    run_mcs(None, world, r=r)
    # without cup0 in cup1 the later units are still structures: cup1 into cup2 and on
    assert world.parent["cup1"] is not None and world.parent["cup2"] is not None and r.done
