"""Motion primitives of a humanoid in the scene: reach, shape the hand, grasp, carry, release.

A :class:`MotorServo` (the paper's motor servo, section 4) drives one robot: at every control
step it asks a :class:`~seriate.control.base.KinematicSolver` (whichever ``make_solver`` gives)
for the next joint positions towards the hand target and the gaze point, sends them to the
joints as position-control targets, steps the physics and calls the step callbacks. Targets are
given in the world frame and converted to the robot's base frame here.

Every primitive runs a segment with minimum-jerk time scaling (Flash & Hogan 1985) from where
the hand is to where it should go, then waits for the hand to arrive, and returns a
:class:`PrimitiveResult`: ``done``; ``unreachable`` (the solver stopped short, with the
remaining distance [m]); or ``timed_out``. The robot's joints are never set directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pinocchio as pin
import pybullet as p

from ..robots import ARM_JOINTS, EYE_JOINTS, EYE_LINK, HEAD_JOINTS, PALM_LINK, TRUNK_JOINTS
from .base import StepResult, Targets
from .config import ControlConfig
from .factory import make_solver
from .robot_model import RobotModel

DONE, UNREACHABLE, TIMED_OUT = "done", "unreachable", "timed_out"
GAZE_JOINTS = HEAD_JOINTS + EYE_JOINTS["left"] + EYE_JOINTS["right"]
IDLE_HOLD_TOLERANCE = 0.005  # [m] drift of the idle palm before its arm corrects it
EYE_FRAMES = (EYE_LINK["left"], EYE_LINK["right"])
#: Palm frame (+X out of the palm, +Z to the fingertips) facing down, fingers along world +X.
PALM_DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
_STALL_WINDOW = 0.25  # [s] over which an unreachable target shows no progress
_STALL_PROGRESS = 1e-3  # [m] least progress of the solver's error over the window
_ROTATION_TOLERANCE = 0.1  # [rad] hand rotation counted as shaped
_PALM_AXIS_DOWN = np.array([0.0, 0.0, -1.0])  # the palm's +X axis, facing down (world)


LEVEL = "level"  # rotation target: palm facing down, turning about the vertical left free


def level(R: np.ndarray) -> np.ndarray:
    """``R`` turned by the smallest rotation that makes the palm (+X) face straight down."""
    a = R[:, 0]
    s = np.array([-a[1], a[0], 0.0])  # a x (0, 0, -1)
    sin_t, cos_t = math.hypot(a[0], a[1]), -float(a[2])
    if sin_t < 1e-12:
        return R.copy() if cos_t > 0 else pin.exp3(np.array([math.pi, 0.0, 0.0])) @ R
    return pin.exp3(s / sin_t * math.atan2(sin_t, cos_t)) @ R


def palm_down(heading: float) -> np.ndarray:
    """Palm facing down with the fingers pointing along ``heading`` [rad] (world yaw)."""
    c, s = math.cos(heading), math.sin(heading)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ PALM_DOWN


def forearm_turned(R: np.ndarray, side: str, angle: float) -> np.ndarray:
    """``R`` turned by ``angle`` [rad] about the palm's finger axis (+Z, the forearm's axis with
    the wrist straight), supinating: the palm of a palm-down hand turns towards the body's midline
    (a turn of the left hand and of the right hand mirror each other)."""
    a = angle if side == "left" else -angle
    c, s = math.cos(a), math.sin(a)
    return R @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def min_jerk(s: float) -> float:
    """Minimum-jerk time scaling of the fraction ``s`` in [0, 1] of a segment's duration."""
    s = min(1.0, max(0.0, s))
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


@dataclass
class PrimitiveResult:
    """How a primitive ended; ``remaining`` [m] is the distance still to go (0 when done)."""

    primitive: str
    status: str
    remaining: float = 0.0
    duration: float = 0.0  # [s] simulated time the primitive took

    @property
    def ok(self) -> bool:
        return self.status == DONE

    def __str__(self) -> str:
        s = f"{self.primitive}: {self.status} after {self.duration:.2f} s"
        return s if self.ok else s + f", {self.remaining * 1000:.1f} mm to go"


class MotorServo:
    """Drives ``robot`` of ``scene`` through a kinematic solver per hand, under position control.

    Each hand's solver moves the trunk, that arm, the neck and the eyes (hand task + gaze task);
    the gaze-only solver moves the neck and eyes. ``gaze`` is called at every control step and
    returns the world point to look at (or None to keep the eyes where they are).
    """

    def __init__(self, scene, robot: str, solver: str = "dls", control: ControlConfig | None = None,
                 control_steps: int = 4, on_step: list[Callable] | None = None, hold_idle: bool = True,
                 plan: bool = False):
        self.scene = scene
        self.robot = robot
        self.body = scene.robots[robot]
        self.model = RobotModel.from_urdf(self.body.urdf_path)
        self.names = self.model.joint_names
        cfg = control if control is not None else ControlConfig()
        self.solvers = {
            side: make_solver(solver, self.model, TRUNK_JOINTS + ARM_JOINTS[side] + GAZE_JOINTS,
                              hand_frame=PALM_LINK[side], eye_frames=EYE_FRAMES, config=cfg)
            for side in ("left", "right")
        }
        self.gaze_solver = make_solver(solver, self.model, GAZE_JOINTS, eye_frames=EYE_FRAMES, config=cfg)
        # the idle arm alone, to hold its palm where it was left while the acting arm's solver
        # moves the trunk (without it the idle hand swings with the trunk, under the table)
        self.hold_solvers = {
            side: make_solver(solver, self.model, ARM_JOINTS[side], hand_frame=PALM_LINK[side], config=cfg)
            for side in ("left", "right")
        }
        self.control_steps = control_steps
        self.hold_idle = hold_idle  # correct the idle arm against the trunk's motion (_hold_idle)
        # before each segment, the solver's plan (QPController.plan, when it has one and
        # control.global_ik is on) simulates it and, if the hand would stall, picks a branch
        self.plan_segments = plan and cfg.global_ik
        self._gaze_point: np.ndarray | None = None  # [m] world, the last control step's gaze point
        self.dt = control_steps * scene.dt  # [s] control period
        self.q_ref = scene.joint_positions(robot, self.names)  # commanded configuration [rad]
        # each step's posture reference is where the arm is: the posture task then only damps
        # the step (least motion), it never pulls the null space towards a far posture in one
        # step when the task errors, and with them the Levenberg-Marquardt damping, vanish
        index = {n: i for i, n in enumerate(self.names)}
        self._posture_index = {
            id(s): np.array([index[j] for j in s.controlled_joints])
            for s in (*self.solvers.values(), self.gaze_solver, *self.hold_solvers.values())
        }
        self.gaze: Callable[[], np.ndarray | None] = lambda: None
        self.on_step = list(on_step or [])
        self._palm_ids = {s: self.model.frame_id(PALM_LINK[s]) for s in ("left", "right")}
        self.last: StepResult | None = None
        self._held = {s: self.palm_reference(s)[0] for s in ("left", "right")}  # [m] world

    # -- poses ------------------------------------------------------------------------------
    def frame_world(self, frame: str) -> np.ndarray:
        """World position [m] of a frame of the robot in the commanded configuration."""
        return self.body.to_world(self.model.frame_pose(self.q_ref, frame)[0])

    def heading(self, side: str, point: np.ndarray) -> float:
        """Yaw [rad] of the horizontal direction from ``side``'s shoulder to ``point``."""
        sh = self.frame_world(f"{side}_upper_arm")
        return math.atan2(point[1] - sh[1], point[0] - sh[0])

    def palm_reference(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """World position [m] and rotation of the palm in the commanded configuration."""
        pos, R = self.model.frame_pose(self.q_ref, PALM_LINK[side])
        return self.body.to_world(pos), self.body.rotation_to_world(R)

    def palm_measured(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """World position [m] and rotation of the palm as simulated."""
        pos, orn = self.scene.link_pose(self.robot, self.scene.palm_link(self.robot, side))
        return pos, np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)

    # -- one control step ---------------------------------------------------------------------
    def tick(self, side: str | None = None, position: np.ndarray | None = None,
             rotation: np.ndarray | str | None = None) -> StepResult:
        """One control step: hand ``side`` towards ``position``/``rotation`` (world), eyes on gaze.

        ``rotation`` LEVEL: the palm faces down, its turn about the vertical free (the solver's
        2-D ``hand_axis`` task: a full rotation target would hold the turn where it is)."""
        g = self._gaze_point = self.gaze()
        targets = self._targets(position, rotation, g)
        if side is not None and (position is not None or rotation is not None):
            r = self._step(self.solvers[side], targets)
            if self.hold_idle:
                r = self._hold_idle("right" if side == "left" else "left", r)
            self._held[side] = self.body.to_world(self.model.frame_pose(r.q, PALM_LINK[side])[0])
        elif g is not None:
            r = self._step(self.gaze_solver, Targets(gaze_point=targets.gaze_point))
        else:
            r = StepResult(q=self.q_ref, dq=np.zeros(len(self.names)))
        dq = (r.q - self.q_ref) / self.dt  # [rad/s] the reference's velocity over this step
        q0, self.q_ref = self.q_ref, r.q
        self.last = r
        # the joints' position targets move along the step at its velocity, one physics step at
        # a time, as a servo drive interpolates its set-point: a target that jumped once per
        # control step kicked the palm to ~1.7x its mean speed at every step, and a carried
        # nest's inner cup was pushed through its container's wall (5-cup seed 108 shifted 0.5 mm)
        n = self.control_steps
        for i in range(1, n + 1):
            self.scene.command(self.robot, self.names, q0 + (i / n) * (r.q - q0), dq)
            self.scene.step(1)
        for f in self.on_step:
            f(self.scene)
        return r

    def _targets(self, position, rotation, g) -> Targets:
        """The solver's targets (base frame) of a hand ``position``/``rotation`` and gaze ``g`` (world)."""
        level_ = isinstance(rotation, str)
        return Targets(
            hand_position=None if position is None else self.body.to_base(position),
            hand_rotation=None if rotation is None or level_ else self.body.rotation_to_base(rotation),
            gaze_point=None if g is None else self.body.to_base(g),
            hand_axis=self.body.rotation_to_base(_PALM_AXIS_DOWN[:, None])[:, 0] if level_ else None,
        )

    def plan(self, side: str, points: list, rotations: list):
        """Before a segment of ``side``'s hand through ``points`` (world) with ``rotations`` (as
        :meth:`tick`), the gaze held where it is: the solver's plan (QPController.plan: simulated
        through the segment; a branch to head for if the hand would stall), or None."""
        solver = self.solvers[side]
        if not self.plan_segments or not hasattr(solver, "plan") or not points:
            return None
        path = [self._targets(x, r, self._gaze_point) for x, r in zip(points, rotations)]
        solver.q_posture = self.q_ref[self._posture_index[id(solver)]]  # as _step sets it
        return solver.plan(self.q_ref, path[-1], self.dt, None, path[:-1])

    def _hold_idle(self, side: str, r: StepResult) -> StepResult:
        """Correct ``r`` so that the idle ``side``'s palm stays where it was left (world frame)."""
        held = self._held[side]
        pos = self.body.to_world(self.model.frame_pose(r.q, PALM_LINK[side])[0])
        if float(np.linalg.norm(pos - held)) <= IDLE_HOLD_TOLERANCE:
            return r
        solver = self.hold_solvers[side]
        solver.q_posture = r.q[self._posture_index[id(solver)]]
        fix = solver.step(r.q, Targets(hand_position=self.body.to_base(held)), self.dt)
        return StepResult(q=fix.q, dq=r.dq, position_error=r.position_error,
                          rotation_error=r.rotation_error, gaze_error=r.gaze_error, info=r.info)

    def _step(self, solver, targets: Targets) -> StepResult:
        solver.q_posture = self.q_ref[self._posture_index[id(solver)]]
        return solver.step(self.q_ref, targets, self.dt)

    def hold(self, duration: float) -> None:
        """Keep the arms still for ``duration`` [s] (the gaze still follows)."""
        for _ in range(max(1, int(round(duration / self.dt)))):
            self.tick()


def _interp_rotation(R0: np.ndarray, R1: np.ndarray, s: float) -> np.ndarray:
    return pin.exp3(s * pin.log3(R1 @ R0.T)) @ R0


def _segment(servo: MotorServo, side: str, goal: np.ndarray, rotation, duration: float,
             stop: Callable[[], bool] | None = None) -> tuple[np.ndarray | None, bool]:
    """Palm reference of ``side`` from where it is to ``goal`` [m] with minimum-jerk time scaling
    over ``duration`` [s]; ``rotation`` as in :func:`move_palm`. Returns the final reference
    rotation (None when left free) and whether ``stop()`` ended the segment early."""
    p0, R0 = servo.palm_reference(side)
    free = isinstance(rotation, str)
    R1 = R0 if rotation is None else (None if free else rotation)
    n = max(1, int(math.ceil(duration / servo.dt)))
    points = [p0 + min_jerk(i / n) * (goal - p0) for i in range(1, n + 1)]
    rotations = [LEVEL if free else _interp_rotation(R0, R1, min_jerk(i / n)) for i in range(1, n + 1)]
    servo.plan(side, points, rotations)  # the branch to head for, if the hand would stall (QP)
    for point, rot in zip(points, rotations):
        servo.tick(side, point, rot)
        if stop is not None and stop():
            return R1, True
    return R1, False


def move_palm(servo: MotorServo, side: str, goal: np.ndarray, rotation: np.ndarray | None,
              duration: float, tolerance: float, timeout: float, name: str = "move") -> PrimitiveResult:
    """Palm of ``side`` to world ``goal`` [m] (and ``rotation``), minimum jerk over ``duration`` [s].

    Then waits up to ``timeout`` [s] for the simulated palm to come within ``tolerance`` [m].
    ``rotation=None`` keeps the palm's current orientation; ``LEVEL`` turns the palm to face down
    and leaves its turn about the vertical free (a cup held from above stays upright).
    """
    t0 = servo.scene.time
    goal = np.asarray(goal, dtype=float)
    free = isinstance(rotation, str)
    R1, _ = _segment(servo, side, goal, rotation, duration)
    history: list[tuple[float, float]] = []
    window = max(2, int(round(_STALL_WINDOW / servo.dt)))
    deadline = servo.scene.time + timeout
    while True:
        actual, R_act = servo.palm_measured(side)
        dist = float(np.linalg.norm(actual - goal))
        if free:  # only the palm's facing counts
            rot_ok = math.acos(max(-1.0, min(1.0, -float(R_act[2, 0])))) < _ROTATION_TOLERANCE
        else:
            rot_ok = rotation is None or _angle(R_act, R1) < _ROTATION_TOLERANCE
        if dist <= tolerance and rot_ok:
            return PrimitiveResult(name, DONE, 0.0, servo.scene.time - t0)
        model_err = servo.last.position_error if servo.last is not None else float("nan")
        rot_err = servo.last.rotation_error if servo.last is not None else float("nan")
        history.append((model_err, rot_err))
        if len(history) > window:
            (e0, r0), (e1, r1) = history[-window - 1], history[-1]
            stalled_p = e0 - e1 < _STALL_PROGRESS and e1 > tolerance
            stalled_r = rotation is not None and r0 - r1 < _STALL_PROGRESS and r1 > _ROTATION_TOLERANCE
            if stalled_p or stalled_r:
                return PrimitiveResult(name, UNREACHABLE, max(e1, dist), servo.scene.time - t0)
        if servo.scene.time >= deadline:
            return PrimitiveResult(name, TIMED_OUT, dist, servo.scene.time - t0)
        servo.tick(side, goal, LEVEL if free else R1)


def _angle(R: np.ndarray, R_target: np.ndarray) -> float:
    c = 0.5 * (float(np.trace(R_target @ R.T)) - 1.0)
    return math.acos(max(-1.0, min(1.0, c)))


def reach(servo: MotorServo, side: str, point: np.ndarray, duration: float, tolerance: float,
          timeout: float, rotation=LEVEL) -> PrimitiveResult:
    """Palm of ``side`` to ``point`` [m], facing down (``rotation``: see :func:`move_palm`)."""
    return move_palm(servo, side, point, rotation, duration, tolerance, timeout, "reach")


def shape_hand(servo: MotorServo, side: str, rotation: np.ndarray, duration: float, tolerance: float,
               timeout: float) -> PrimitiveResult:
    """Turn the hand to ``rotation`` (world) where it is: the wrist rotation before a grasp (the
    demonstration approaches with the hand turned about the forearm, :func:`forearm_turned`, so
    that shaping is a clearly visible turn)."""
    here, _ = servo.palm_reference(side)
    return move_palm(servo, side, here, rotation, duration, tolerance, timeout, "shape")


def grasp(servo: MotorServo, side: str, cup, grasp_point: np.ndarray, tolerance: float) -> PrimitiveResult:
    """Fix ``cup`` to the palm if the simulated palm is within ``tolerance`` [m] of ``grasp_point``."""
    actual, _ = servo.palm_measured(side)
    dist = float(np.linalg.norm(actual - grasp_point))
    if dist > tolerance:
        return PrimitiveResult("grasp", UNREACHABLE, dist)
    servo.scene.grasp(servo.robot, side, cup)
    return PrimitiveResult("grasp", DONE)


def _held(servo: MotorServo, side: str):
    held = servo.scene.grasps.get((servo.robot, side))
    if held is None:
        raise ValueError(f"{servo.robot}'s {side} hand holds nothing")
    return servo.scene.cup(held[0])


def carry(servo: MotorServo, side: str, point: np.ndarray, duration: float, tolerance: float,
          timeout: float, name: str = "carry", stop_on_contact: bool = False,
          carrying: tuple = (), rotation=LEVEL) -> PrimitiveResult:
    """Bring the held cup's frame (centre of its underside) to ``point`` [m], hand orientation kept.

    With ``stop_on_contact`` the segment ends (done) as soon as the held cup touches another cup
    or the table, other than the cups ``carrying`` inside it: lowering a cup into or onto
    another stops where it meets it. ``rotation``: see :func:`move_palm` (by default the palm
    faces down and may turn about the vertical, which keeps a cup held from above upright).
    """
    cup = _held(servo, side)
    carried = {c.body_id for c in carrying}
    palm, _ = servo.palm_measured(side)
    cup_pos, _ = servo.scene.cup_pose(cup)
    goal = np.asarray(point, dtype=float) + (palm - cup_pos)
    if not stop_on_contact:
        return move_palm(servo, side, goal, rotation, duration, tolerance, timeout, name)
    t0 = servo.scene.time
    free = isinstance(rotation, str)
    R1, touched = _segment(servo, side, goal, rotation, duration, stop=lambda: _touching(servo.scene, cup, carried))
    if touched:
        return PrimitiveResult(name, DONE, 0.0, servo.scene.time - t0)
    res = move_palm(servo, side, goal, rotation if free else R1, 0.0, tolerance, timeout, name)
    res.duration = servo.scene.time - t0
    return res


def carry_into(servo: MotorServo, side: str, recipient, carry_z: float, clearance: float, duration: float,
               lower_duration: float, tolerance: float, timeout: float, carrying: tuple = ()) -> PrimitiveResult:
    """Carry the held cup over ``recipient`` at height ``carry_z`` [m] (its underside), then lower
    it until it is ``clearance`` [m] above the recipient's floor or meets something."""
    pos, _ = servo.scene.cup_pose(recipient)
    return _carry_down(servo, side, "carry_into", pos + np.array([0.0, 0.0, recipient.spec.floor_top + clearance]),
                       carry_z, duration, lower_duration, tolerance, timeout, carrying)


def carry_onto(servo: MotorServo, side: str, recipient, carry_z: float, clearance: float, duration: float,
               lower_duration: float, tolerance: float, timeout: float, carrying: tuple = ()) -> PrimitiveResult:
    """Carry the held cup over ``recipient`` and lower it onto its rim (a tower)."""
    pos, _ = servo.scene.cup_pose(recipient)
    return _carry_down(servo, side, "carry_onto", pos + np.array([0.0, 0.0, recipient.spec.height + clearance]),
                       carry_z, duration, lower_duration, tolerance, timeout, carrying)


def _carry_down(servo, side, name, seat, carry_z, duration, lower_duration, tolerance, timeout, carrying):
    t0 = servo.scene.time
    over = carry(servo, side, np.array([seat[0], seat[1], max(carry_z, seat[2])]), duration, tolerance, timeout)
    if not over.ok:
        over.primitive = name
        return over
    down = carry(servo, side, seat, lower_duration, tolerance, timeout, name, stop_on_contact=True,
                 carrying=carrying)
    down.duration = servo.scene.time - t0
    return down


def _touching(scene, cup, ignore: set[int]) -> bool:
    """Does the held ``cup`` touch anything but the cups it carries?"""
    return any(cp[2] not in ignore for cp in p.getContactPoints(bodyA=cup.body_id, physicsClientId=scene.client))


def release(servo: MotorServo, side: str) -> PrimitiveResult:
    """Remove the grasp constraint of ``side``'s hand."""
    if servo.scene.release(servo.robot, side) is None:
        return PrimitiveResult("release", UNREACHABLE, 0.0)
    return PrimitiveResult("release", DONE)
