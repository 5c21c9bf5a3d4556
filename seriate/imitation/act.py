"""The child's arm carrying out retrieval commands (the paper's motor servo, sections 4 and 5).

A command gives the target and recipient cups; their coordinates are taken from what the
child's camera shows now (``Perception.cup_geometry``: the perceived centre and extents), and
the child's arm executes the command through the motion primitives of
``seriate.control.primitives`` under position control in the physics simulation:

- ``shape``: reach above the target cup and turn the hand (the wrist rotation of a grasp);
- ``grasp``: descend to the perceived rim and close the grasp. Whether a grasp closes is the
  world's verdict, not the child's: only if the palm is really at the cup's rim (within its rim
  radius plus ``grasp_reach``) does the physics fix the cup to the hand;
- ``carry``: lift above every cup, carry over the recipient, lower until the carried cup meets
  something, release, let it settle, withdraw the hand.

The executor keeps the child's proprioception: which cup each hand grips, whether it is shaped.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np

from ..control import primitives as prim
from ..control.config import ControlConfig
from .config import ImitationConfig

ACTOR = "child"
FLOOR = 0.0025  # [m] a cup's floor top above its underside (cups share it; robots.cups)
# [Hz] the child's control rate. The servo's position target steps once per control step, and
# each step kicks the arm (the palm's speed jumps to ~1.7x the mean and decays within the step);
# at 30 Hz the kicks hammered inner cups through the floors and out of carried nests (5-cup seeds
# 0-29 at 120 Hz physics, imitation only: 24/30 complete at 30 Hz, 27/30 at 60 Hz).
CONTROL_RATE = 60.0


class Executor:
    def __init__(self, scene, cfg: ImitationConfig, control: ControlConfig | None = None,
                 on_step: list[Callable] | None = None):
        self.scene, self.cfg = scene, cfg
        control = dataclasses.replace(control or ControlConfig(), orientation_cost=cfg.orientation_cost,
                                      horizon_cost=cfg.horizon_cost)  # its eyes are the model's camera
        # the caretaker's servo pins its idle palm in the world while the acting arm's solver
        # moves the trunk; for the seated child (palms start in its lap) that contorts the idle
        # arm and its next reach stalls. The child's idle arm simply rides with the trunk. Each
        # segment is planned first (QP: a branch to head for where the hand would stall).
        self.servo = prim.MotorServo(scene, ACTOR, cfg.solver, control, scene.steps_per_control(CONTROL_RATE), on_step,
                                     hold_idle=False, plan=True)
        self.held: dict[str, str | None] = {"left": None, "right": None}  # learned ids
        self.shaped = {"left": False, "right": False}
        self.look: np.ndarray | None = None  # [m] where the eyes look now (world)
        self._look_goal: np.ndarray | None = None  # [m] where they are going
        self._follow: Callable[[], np.ndarray] | None = None  # a moving point the eyes follow
        self.servo.gaze = self._gaze

    def hands(self) -> dict[str, np.ndarray]:
        """Palm positions [m] (proprioception: the commanded configuration)."""
        return {s: self.servo.palm_reference(s)[0] for s in ("left", "right")}

    def look_at(self, point) -> None:
        """Turn the gaze to ``point`` [m] (smoothly: see :meth:`_gaze`)."""
        p = np.asarray(point, float)
        if np.all(np.isfinite(p)):
            self._follow = None
            self._look_goal = p
            if self.look is None:
                self.look = p

    def _gaze(self) -> np.ndarray | None:
        """The gaze point of this control step: it moves towards its goal (or the followed
        point) at most ``gaze_speed``. The hand's solver moves the trunk for the gaze too: a
        gaze that jumped to the recipient as a carry began yawed the trunk at its velocity
        limit and jolted the held nest (inner cups were thrown into their container's wall)."""
        goal = self._follow() if self._follow is not None else self._look_goal
        if goal is None or self.look is None:
            return self.look
        d = goal - self.look
        n = float(np.linalg.norm(d))
        step = self.cfg.gaze_speed * self.servo.dt
        self.look = goal.copy() if n <= step else self.look + d * (step / n)
        return self.look

    def execute(self, cmd, perception, geometry_memory: dict) -> tuple[bool, list[str]]:
        """Carry out ``cmd``; (done, the primitives' reports)."""
        c, side = self.cfg, cmd.hand
        done: list[str] = []

        def run(r: prim.PrimitiveResult) -> bool:
            done.append(str(r))
            return r.ok

        centre, radius, height = perception.cup_geometry(cmd.target, geometry_memory)
        if not np.all(np.isfinite(centre)):
            return False, ["target not in view"]
        top = centre[2] + height / 2
        self.look_at(centre)
        grasp_pt = np.array([centre[0], centre[1], top + c.grasp_height])
        if cmd.action == "shape":
            ok = run(prim.reach(self.servo, side, grasp_pt + [0, 0, c.approach_height], c.move_duration,
                                c.reach_tolerance, c.segment_timeout))
            heading = self.servo.heading(side, centre)
            run(prim.shape_hand(self.servo, side, prim.palm_down(heading), c.hand_duration,
                                c.reach_tolerance, c.segment_timeout))  # best effort, as the caretaker's
            self.shaped[side] = ok
            return ok, done
        if cmd.action == "grasp":
            ok = run(prim.reach(self.servo, side, grasp_pt, c.hand_duration, c.reach_tolerance, c.segment_timeout))
            cup = self.scene.cup(perception.seen_id(cmd.target))
            self._settle(side)
            if not (ok and self._palm_at_rim(side, cup)):
                done.append("grasp: the hand is not at the cup")
                self.shaped[side] = False
                return False, done
            ok = run(prim.grasp(self.servo, side, cup, self.servo.palm_measured(side)[0], c.grasp_reach))
            if ok:
                self.held[side] = cmd.target
            return ok, done
        return self._carry(cmd, perception, geometry_memory, done)

    def _settle(self, side: str) -> None:
        """Hold still until the hand is where it was commanded (rotation within
        ``settle_angle``), at most ``settle_time``: a grasp fixes the cup at the hand's pose."""
        c, servo = self.cfg, self.servo
        for _ in range(max(1, int(round(c.settle_time / servo.dt)))):
            R_ref = servo.palm_reference(side)[1]
            R_act = servo.palm_measured(side)[1]
            cosang = 0.5 * (float(np.trace(R_ref @ R_act.T)) - 1.0)
            if np.arccos(np.clip(cosang, -1.0, 1.0)) <= c.settle_angle:
                return
            servo.hold(servo.dt)

    def _palm_at_rim(self, side: str, cup) -> bool:
        """The physics: is the palm at the cup's rim, so that a grasp can close?"""
        pos, orn = self.scene.cup_pose(cup)
        R = np.array(__import__("pybullet").getMatrixFromQuaternion(orn)).reshape(3, 3)
        rim = pos + R[:, 2] * cup.spec.height
        palm, _ = self.servo.palm_measured(side)
        return float(np.linalg.norm(palm - rim)) <= cup.spec.rim_radius + self.cfg.grasp_reach

    def _carry(self, cmd, perception, memory, done) -> tuple[bool, list[str]]:
        c, side, servo = self.cfg, cmd.hand, self.servo
        if self.held.get(side) != cmd.target:
            return False, done + ["carry: the hand holds nothing"]
        cup = self.scene.cup(perception.seen_id(cmd.target))
        r_centre, r_radius, r_height = perception.cup_geometry(cmd.recipient, memory)
        if not np.all(np.isfinite(r_centre)):  # never seen: put the cup back down where it is
            here, _ = self.scene.cup_pose(cup)
            r_centre, r_height = np.array([here[0], here[1], here[2]]), 0.0
            done.append("recipient not in view: the cup is put down")
            ok_recipient = False
        else:
            ok_recipient = True
        # the eyes follow the carried cup, as the caretaker's do (never jump to the recipient)
        t_centre = perception.cup_geometry(cmd.target, memory)[0]
        if np.all(np.isfinite(t_centre)):
            offset = servo.palm_reference(side)[0] - t_centre  # [m] the grip: palm above the seen cup
            self._follow = lambda: servo.palm_reference(side)[0] - offset
        geo = perception.geometry()
        vis = np.asarray(perception.frame.visible, bool) & np.array([k == "cup" for k in perception.frame.kinds])
        tops = geo.centre[vis, 2] + geo.height[vis] / 2
        held_pos, _ = self.scene.cup_pose(cup)  # where the held cup is: the arm's own grip (proprioception)
        carry_z = max(float(np.max(tops)) if tops.size else r_centre[2], held_pos[2]) + c.carry_clearance
        bottom = r_centre[2] - r_height / 2
        seat = np.array([r_centre[0], r_centre[1], bottom + FLOOR + c.release_clearance])
        inside = self._riding(cup)
        ok = run_all(done, prim.carry(servo, side, np.array([held_pos[0], held_pos[1], carry_z]), c.hand_duration,
                                      c.reach_tolerance, c.segment_timeout, "lift"))
        over = prim.carry(servo, side, np.array([seat[0], seat[1], carry_z]), c.move_duration,
                          c.place_tolerance, c.segment_timeout)  # right above the seat before lowering
        ok = run_all(done, over) and ok
        if not over.ok and over.remaining > c.put_down_distance:
            # the arm stretched out across the body stalls (trunk and elbow at their limits): bring
            # the cup in towards the body, then out over the recipient again
            here, _ = self.scene.cup_pose(cup)
            mid = 0.5 * (here[:2] + seat[:2])
            body = servo.body.base_position[:2] - mid
            mid = mid + body / max(float(np.linalg.norm(body)), 1e-9) * c.detour
            run_all(done, prim.carry(servo, side, np.array([mid[0], mid[1], carry_z]), c.move_duration,
                                     c.reach_tolerance, c.segment_timeout, "detour"))
            over = prim.carry(servo, side, np.array([seat[0], seat[1], carry_z]), c.move_duration,
                              c.place_tolerance, c.segment_timeout)
            ok = run_all(done, over)
        if not over.ok and over.remaining > c.put_down_distance:
            # not over the recipient: put it back where it was lifted (in reach; not onto a cup
            # the stalled arm happens to hold it over)
            run_all(done, prim.carry(servo, side, np.array([held_pos[0], held_pos[1], carry_z]), c.move_duration,
                                     c.reach_tolerance, c.segment_timeout, "back"))
            here, _ = self.scene.cup_pose(cup)
            seat = np.array([here[0], here[1], self.scene.table_top_z + c.release_clearance])
            ok = False
        # never let go in the air: lower until the cup meets something, then release; a cup caught
        # on a rim is felt there (the touch is off its axis): move it away from the touch, again
        for attempt in range(c.lower_attempts):
            low = prim.carry(servo, side, seat, c.hand_duration, c.reach_tolerance, c.segment_timeout,
                             "lower", stop_on_contact=True, carrying=inside)
            run_all(done, low)
            touch = self._caught(cup, inside, seat)
            if touch is None or attempt == c.lower_attempts - 1:
                break
            here, _ = self.scene.cup_pose(cup)
            away = here[:2] - touch[:2]
            away = away / max(float(np.linalg.norm(away)), 1e-9) * c.nudge
            up = np.array([here[0] + away[0], here[1] + away[1], here[2] + c.nudge_lift])
            run_all(done, prim.carry(servo, side, up, c.hand_duration, c.reach_tolerance, c.segment_timeout, "nudge"))
            seat = np.array([up[0], up[1], seat[2]])
        run_all(done, prim.release(servo, side))
        self.look_at(r_centre)
        if ok_recipient:
            perception.placed(cmd.target, cmd.recipient)
        self.held[side] = None
        self.shaped[side] = False
        servo.hold(c.release_settle)
        palm, _ = servo.palm_reference(side)
        run_all(done, prim.reach(servo, side, palm + np.array([0.0, 0.0, c.approach_height]), c.hand_duration,
                                 c.reach_tolerance, c.segment_timeout))
        return ok and ok_recipient, done

    def _caught(self, cup, riding: tuple, seat: np.ndarray):
        """Where the lowered cup touches something, if it stopped above its seat (caught on a
        rim: the touch is felt off the cup's axis); None when it went down."""
        import pybullet as p

        here, _ = self.scene.cup_pose(cup)
        if here[2] <= seat[2] + self.cfg.caught_height:
            return None
        skip = {k.body_id for k in riding}
        pts = [cp[5] for cp in p.getContactPoints(bodyA=cup.body_id, physicsClientId=self.scene.client)
               if cp[2] not in skip]
        if not pts:
            return None
        return np.mean(np.array(pts), axis=0)

    def ready(self) -> None:
        """Both hands up from the lap to above the table edge in front of the child (setup)."""
        c = self.cfg
        for side, y in (("left", -c.ready_side), ("right", c.ready_side)):
            goal = np.array([c.ready_x, y, self.scene.table_top_z + c.ready_height])
            for attempt in range(3):  # from the lap the solver can stall: come up in steps
                r = prim.reach(self.servo, side, goal, c.move_duration, c.reach_tolerance, c.segment_timeout)
                if r.ok:
                    break
                here = self.servo.palm_measured(side)[0]
                prim.reach(self.servo, side, 0.5 * (here + goal) + np.array([0.0, 0.0, 0.05]), c.move_duration,
                           c.reach_tolerance, c.segment_timeout)

    def _riding(self, cup) -> tuple:
        """The cups riding in the held cup: touching it (or them) while it hangs in the air. Their
        contact is felt all along, so lowering stops only on a new contact (the hand's touch)."""
        import pybullet as p

        c = self.scene.client
        bodies = {k.body_id: k for k in self.scene.cups}
        riding, todo = set(), [cup.body_id]
        while todo:
            b = todo.pop()
            for cp in p.getContactPoints(bodyA=b, physicsClientId=c):
                o = cp[2]
                if o in bodies and o != cup.body_id and o not in riding:
                    riding.add(o)
                    todo.append(o)
        return tuple(bodies[b] for b in riding)


def run_all(done: list[str], r: prim.PrimitiveResult) -> bool:
    done.append(str(r))
    return r.ok


__all__ = ["Executor", "ACTOR"]
