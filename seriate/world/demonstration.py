"""The caretaker's scripted demonstrations of Greenfield et al. (1972) (paper, sections 1 and 6).

- pairing: one cup into another (the nearest pair, the proximity criterion);
- pot: two or more cups moved one by one into one cup (the largest);
- subassembly: a structure of two or more cups built, then moved as a unit into another cup;
- seriation: all N cups nested in size order, smallest first: cup0 into cup1, then cup1 (with
  cup0 inside) into cup2, ... (the paper's figure 5, which numbers from 1: "carry cup 1 to cup 2; carry 2 to cup 3").

Each move is reach, shape the hand (wrist rotation), grasp (a fixed constraint), lift, carry,
lower to near the floor of the recipient, release, retract; minimum-jerk segments, the arm
under position control, the caretaker's gaze (head and eyes) on the acting cup throughout.
The outcome is judged from the world state (``state.py``), not from the script.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..control import primitives as prim
from ..control.config import ControlConfig
from ..errors import ConfigError
from .config import STRATEGIES, DemoConfig
from .log import DemoLog
from .posture import rest_palm
from .state import INSIDE, WorldState, world_state

ACTOR = "caretaker"
#: [rad] the hand approaches a cup turned this much about its forearm from the grasp orientation;
#: shaping the hand turns it back (a clearly visible wrist rotation before every grasp, 6.1)
SHAPE_ANGLE = math.radians(45.0)


@dataclass(frozen=True)
class Move:
    """Carry ``target`` (with whatever is inside it) into ``recipient`` with ``hand``."""

    target: str
    recipient: str
    hand: str  # "left" or "right"


@dataclass
class DemoPlan:
    strategy: str
    moves: list[Move]
    structure: tuple[str, ...] = ()  # subassembly: the cups built first and moved as a unit


@dataclass
class MoveResult:
    move: Move
    ok: bool
    primitives: list[str]  # str() of each PrimitiveResult, in order
    carried: list[str] = field(default_factory=list)  # cups inside the target when grasped
    target_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m] target cup frame at the start
    recipient_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m] recipient cup frame at the start


@dataclass
class Outcome:
    strategy: str
    matches: bool  # did the final world state show the structure the strategy names?
    reason: str
    forest: list[dict]


@dataclass
class DemoResult:
    plan: DemoPlan
    moves: list[MoveResult]
    final: WorldState
    outcome: Outcome
    duration: float  # [s] simulated


# ---------------------------------------------------------------------------------- planning
def _hand_for(state: WorldState, a: str, b: str) -> str:
    """The hand on the side of the table where the move happens (caretaker frame = world)."""
    y = 0.5 * (state.cups[a].position[1] + state.cups[b].position[1])
    return "left" if y > 0.0 else "right"


def plan_demonstration(strategy: str, state: WorldState, cfg: DemoConfig | None = None) -> DemoPlan:
    """The moves of ``strategy`` for the cups of ``state`` (cup0 smallest)."""
    cfg = cfg if cfg is not None else DemoConfig()
    names = sorted(state.cups, key=lambda n: state.cups[n].index)
    n = len(names)
    if strategy not in STRATEGIES:
        raise ConfigError(f"unknown strategy {strategy!r}: allowed {', '.join(STRATEGIES)}")

    def mv(a: str, b: str) -> Move:
        return Move(a, b, _hand_for(state, a, b))

    if strategy == "seriation":
        return DemoPlan(strategy, [mv(a, b) for a, b in zip(names, names[1:])])
    if strategy == "pairing":
        pos = {k: np.asarray(state.cups[k].position[:2]) for k in names}
        a, b = min(((a, b) for i, a in enumerate(names) for b in names[i + 1:]),
                   key=lambda ab: float(np.linalg.norm(pos[ab[0]] - pos[ab[1]])))
        return DemoPlan(strategy, [mv(a, b)])
    if strategy == "pot":
        k = cfg.pot_cups
        if n < k + 1:
            raise ConfigError(f"the pot strategy moves demo.pot_cups = {k} cups into another: needs at least {k + 1} cups, have {n}")
        recipient = names[-1]
        rp = np.asarray(state.cups[recipient].position[:2])
        nearest = sorted(names[:-1], key=lambda c: float(np.linalg.norm(np.asarray(state.cups[c].position[:2]) - rp)))[:k]
        moved = sorted(nearest, key=lambda c: -state.cups[c].index)  # larger first: each fits in the last
        return DemoPlan(strategy, [mv(c, recipient) for c in moved])
    k = cfg.subassembly_cups
    if n < k + 1:
        raise ConfigError(f"the subassembly strategy builds demo.subassembly_cups = {k} cups and moves them into another: needs at least {k + 1} cups, have {n}")
    structure = names[:k]
    moves = [mv(a, b) for a, b in zip(structure, structure[1:])] + [mv(structure[-1], names[-1])]
    return DemoPlan(strategy, moves, tuple(structure))


# ------------------------------------------------------------------------------------ judging
def judge(plan: DemoPlan, results: list[MoveResult], state: WorldState) -> Outcome:
    """Does the final world state show the structure ``plan.strategy`` names?"""
    s, names = plan.strategy, sorted(state.cups, key=lambda n: state.cups[n].index)
    forest = state.forest()
    upright = all(c.tilt < math.radians(20) for c in state.cups.values())
    if not upright:
        return Outcome(s, False, "a cup fell over", forest)
    if s == "seriation":
        ok = state.chain_in_order(names)
        why = "all cups nested in size order" if ok else "the cups are not one chain nested in size order"
    elif s == "pairing":
        m = plan.moves[0]
        ok = state.parent.get(m.target) == m.recipient and state.relation.get(m.target) == INSIDE
        why = f"{m.target} is in {m.recipient}" if ok else f"{m.target} is not in {m.recipient}"
    elif s == "pot":
        r = plan.moves[0].recipient
        moved = [m.target for m in plan.moves]
        ok = state.parent.get(r) is None and all(state.inside(c, r) for c in moved)
        why = (f"{', '.join(moved)} moved one by one into {r}" if ok
               else f"not all of {', '.join(moved)} ended inside {r}")
    else:
        chain = list(plan.structure)
        last = plan.moves[-1]
        carried_ok = bool(results) and set(results[-1].carried) >= set(chain[:-1])
        ok = state.chain_in_order(chain + [last.recipient]) and carried_ok
        why = (f"structure {'+'.join(chain)} moved as a unit into {last.recipient}" if ok
               else f"the structure {'+'.join(chain)} did not end as a unit inside {last.recipient}")
    return Outcome(s, ok, why, forest)


# ------------------------------------------------------------------------------------ running
def _cup_centre(scene, name: str) -> Callable[[], np.ndarray]:
    cup = scene.cup(name)

    def centre() -> np.ndarray:
        pos, orn = scene.cup_pose(cup)
        return pos + np.array([0.0, 0.0, cup.spec.height / 2])
    return centre


def _container(state: WorldState, scene, target: str, recipient: str) -> str:
    """The innermost cup of the recipient's nest that can take ``target`` (pot: the last put in)."""
    chain = [recipient] + state.descendants(recipient)
    t_index = scene.cup(target).index
    fits = [c for c in chain if scene.cup(c).index > t_index and c != target]
    return max(fits, key=lambda c: len(state.ancestors(c))) if fits else recipient


def run_demonstration(scene, plan: DemoPlan, solver: str | None = None, demo: DemoConfig | None = None,
                      control: ControlConfig | None = None, on_step: Callable | None = None,
                      log: DemoLog | None = None, on_event: Callable | None = None) -> DemoResult:
    """Execute ``plan`` with the caretaker; ``on_step(scene)`` after every control step.

    solver: "dls" or "qp" (default: ``control.solver``). ``on_event(kind, scene, **data)``: told
    when the caretaker turns its gaze to a cup (``"gaze"``, ``cup``; ``rest=True`` at the end) and
    when a move starts (``"move"``, ``move``); it must only read the scene (the narrator of
    ``seriate.speech``). What it returns for a gaze, if anything, is a pause [s]: the caretaker
    keeps its arms still (gaze on the cup) that long before it goes on."""
    demo = demo if demo is not None else DemoConfig()
    control = control if control is not None else ControlConfig()
    solver = solver if solver is not None else control.solver
    callbacks = ([log.record] if log is not None else []) + ([on_step] if on_step is not None else [])
    callbacks.append(_sleeper(demo.sleep_every))
    servo = prim.MotorServo(scene, ACTOR, solver, control, scene.steps_per_control(demo.control_rate), callbacks)
    t0 = scene.time
    results = []
    for i, move in enumerate(plan.moves):
        if log is not None:
            log.move = i
        results.append(_execute(scene, servo, move, demo, log, on_event))
        following = plan.moves[i + 1] if i + 1 < len(plan.moves) else None
        if following is not None and following.hand != move.hand:
            # the other hand acts next: this one goes back to rest, out of the way of the cups
            # and of the child's view (it would otherwise hover over the structure it built)
            _to_rest(scene, servo, move.hand, demo)
    if log is not None:
        log.move = -1
    _rest(scene, servo, demo, plan, log, on_event)
    final = world_state(scene)
    return DemoResult(plan, results, final, judge(plan, results, final), scene.time - t0)


def _sleeper(every: int) -> Callable:
    """A step callback that lets the cups at rest sleep, every ``every`` control steps."""
    count = [0]

    def sleep(scene) -> None:
        count[0] += 1
        if count[0] % every == 0:
            scene.sleep_resting()
    return sleep


def _gaze(servo, log, point_fn) -> None:
    def g():
        pt = point_fn()
        if log is not None:
            log.gaze_target = pt
        return pt
    servo.gaze = g


def _execute(scene, servo, move: Move, demo: DemoConfig, log: DemoLog | None,
             on_event: Callable | None = None) -> MoveResult:
    side, tol, tmo = move.hand, demo.reach_tolerance, demo.segment_timeout
    target = scene.cup(move.target)
    done: list[str] = []
    _gaze(servo, log, _cup_centre(scene, move.target))
    if on_event is not None:
        on_event("move", scene, move=move)
        _pause(servo, on_event("gaze", scene, cup=move.target))

    def run(res: prim.PrimitiveResult) -> bool:
        done.append(str(res))
        return res.ok

    state = world_state(scene)
    carried = [c for c in state.descendants(move.target)]
    xyz = (state.cups[move.target].position, state.cups[move.recipient].position)
    pos, _ = scene.cup_pose(target)
    grasp_pt = pos + np.array([0.0, 0.0, target.spec.height + demo.grasp_height])
    above = grasp_pt + np.array([0.0, 0.0, demo.approach_height])
    heading = servo.heading(side, pos)
    grasp_rot = prim.palm_down(heading)  # palm down, fingers along the approach
    ok = run(prim.reach(servo, side, above, demo.move_duration, tol, tmo,
                        rotation=prim.forearm_turned(grasp_rot, side, SHAPE_ANGLE)))
    if ok:  # shaping the hand: the wrist turns SHAPE_ANGLE about the forearm to the grasp orientation
        run(prim.shape_hand(servo, side, grasp_rot, demo.hand_duration, tol, tmo))
    ok = (ok and run(prim.reach(servo, side, grasp_pt, demo.hand_duration, tol, tmo))
          and run(prim.grasp(servo, side, target, grasp_pt, demo.grasp_tolerance)))
    if not ok:
        return MoveResult(move, False, done, carried, *xyz)
    if log is not None:
        log.event("grasp", robot=ACTOR, hand=side, cup=move.target, carrying=carried)
    state = world_state(scene)
    moving = {move.target, *carried}
    top = max(np.asarray(c.rim_centre)[2] for n, c in state.cups.items() if n not in moving)
    carry_z = max(top, pos[2]) + demo.carry_clearance  # [m] carried cup's underside while carrying
    into = scene.cup(_container(state, scene, move.target, move.recipient))
    ok = (run(prim.carry(servo, side, np.array([pos[0], pos[1], carry_z]), demo.hand_duration, tol, tmo, "lift"))
          and run(prim.carry_into(servo, side, into, carry_z, demo.release_clearance, demo.move_duration,
                                  demo.hand_duration, tol, tmo, tuple(scene.cup(c) for c in carried))))
    run(prim.release(servo, side))
    if log is not None:
        log.event("release", robot=ACTOR, hand=side, cup=move.target)
    before = state
    servo.hold(demo.release_settle)
    scene.sleep_resting()
    after = world_state(scene)
    if log is not None:
        for c in after.cups:
            if after.parent[c] != before.parent[c] and after.parent[c] is not None:
                log.event("nest", cup=c, into=after.parent[c], relation=after.relation[c])
    palm, _ = servo.palm_reference(side)
    ok = run(prim.reach(servo, side, palm + np.array([0.0, 0.0, demo.approach_height]),
                        demo.hand_duration, tol, tmo)) and ok
    return MoveResult(move, ok, done, carried, *xyz)


def _pause(servo, seconds) -> None:
    """The caretaker waits ``seconds`` (what ``on_event`` returned: the narrator saying what it
    looks at), arms still, gaze where it was turned."""
    if seconds:
        servo.hold(float(seconds))


def _rest(scene, servo, demo: DemoConfig, plan: DemoPlan, log: DemoLog | None,
          on_event: Callable | None = None) -> None:
    """Back to the rest posture, looking at the structure built."""
    last = plan.moves[-1].recipient if plan.moves else scene.cups[-1].name
    _gaze(servo, log, _cup_centre(scene, last))
    if on_event is not None:
        _pause(servo, on_event("gaze", scene, cup=last, rest=True))
    for side in ("left", "right"):
        _to_rest(scene, servo, side, demo)


def _to_rest(scene, servo, side: str, demo: DemoConfig) -> None:
    """Palm of ``side`` to its rest position, palm down. A hand already there stays as it is:
    one that has not acted holds the build posture's palm, which is not palm down, and sent to
    rest it turned at the joints' speed limits, the trunk with it, so that both palms dropped
    10-26 cm for ~0.2 s beside the structure (read by the child as a grasp)."""
    goal = rest_palm(scene, ACTOR, side, demo)
    if float(np.linalg.norm(servo.palm_reference(side)[0] - goal)) <= demo.reach_tolerance:
        return
    prim.reach(servo, side, goal, demo.move_duration, demo.reach_tolerance, demo.segment_timeout)


def motor_targets(result: DemoResult) -> list[dict]:
    """The moves as motor targets in object coordinates, world frame [m] (docs/demo_log.md)."""
    return [
        {"action": "carry", "target": r.move.target, "target_xyz": [round(x, 6) for x in r.target_xyz],
         "recipient": r.move.recipient, "recipient_xyz": [round(x, 6) for x in r.recipient_xyz],
         "hand": r.move.hand}
        for r in result.moves
    ]


__all__ = ["Move", "DemoPlan", "MoveResult", "Outcome", "DemoResult", "plan_demonstration",
           "run_demonstration", "judge", "motor_targets"]
