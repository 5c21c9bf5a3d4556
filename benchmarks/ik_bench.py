"""Median microseconds per IK step: seriate's QP controller against pink (pin-pink), same problems.

Both solve the same differential IK at every step, with seriate's default parameters: a hand
frame task (position cost 1/m, orientation cost 0.5/rad; position only on the 5-DOF arm), a
posture task (cost 1e-3 towards the middle of the joint ranges), Levenberg-Marquardt damping
(lm_damping 1.0, constant 1e-6), joint position limits (gain 0.5) and the URDF's velocity limits,
dt = 10 ms. Pink runs on the whole model (all 32 joints of the humanoid); seriate moves the joints
that carry the hand (torso and arm), the others keep their value, as they do in pink where the
posture task holds them. One step = kinematics, Jacobians and QP (and the
integration of the step). Targets come from forward kinematics of seeded random configurations;
each target starts from the same home posture and runs until reached (1 mm, 0.01 rad) or 200
steps. The controllers alternate target by target, so machine load hits all alike. Success
criterion and tolerances are the same for all (reached: 1 mm and 0.01 rad at the end).

seriate runs twice: with its defaults (each step's box QP solved exactly by a warm-started active
set, seriate/control/box_qp.py, and by the persistent OSQP workspace when that does not settle
in 4 iterations; the table reports the share of steps that went to OSQP) and with
``active_set_iterations=0`` (every step through OSQP), for reference. The ratio is the default's.

    python benchmarks/ik_bench.py [--targets 100] [--seed 0]

Prints a table, then as its last line one JSON object; "ratio" is the worst, over the robots,
of our median step time over pink's (its fastest backend among daqp, proxqp, osqp).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import time
import warnings

import numpy as np
import pinocchio as pin

from seriate.control.base import Targets
from seriate.control.config import ControlConfig
from seriate.control.qp import QPController
from seriate.control.reference_robots import REFERENCE_ARMS, ReferenceArm, reference_urdf
from seriate.control.robot_model import RobotModel

DT = 0.01  # [s]
MAX_STEPS = 200
POSITION_TOL = 1e-3  # [m]
ROTATION_TOL = 1e-2  # [rad]
# the controller's defaults; velocity limits as in the URDF for both (pink has no speed cap)
CFG = ControlConfig(max_joint_speed=100.0)
OURS = "seriate qp (default)"  # active set, OSQP fallback: the figure the ratio is taken of
OSQP_ONLY = "seriate qp (osqp only)"  # every step through the OSQP workspace, for reference
ROBOTS = {  # bench name -> (reference arm, what pink runs on)
    "panda (7 DOF)": "panda",
    "so_arm (5 DOF)": "so_arm",
    "talos (32 DOF)": "talos_arm",
    # robots the tests never used (issue 12)
    "ur5 (6 DOF)": "ur5",
    "talos right arm": "talos_right_arm",
    "kinova (3 contin.)": "kinova",  # three continuous joints: nq 9, nv 6
}


class Ours:
    """seriate's controller: by default the exact active-set solve, OSQP when it does not settle."""

    def __init__(self, robot: RobotModel, arm: ReferenceArm, q_home: np.ndarray, osqp_only: bool = False):
        cfg = dataclasses.replace(CFG, active_set_iterations=0) if osqp_only else CFG
        self.name = OSQP_ONLY if osqp_only else OURS
        self.ctl = QPController(robot, arm.joints, arm.hand_frame, config=cfg)
        self.q_home = q_home
        self.steps = 0

    @property
    def osqp_share(self) -> float:
        """Fraction of the steps solved by OSQP."""
        return self.ctl.backend_steps / max(self.steps, 1)

    def run(self, targets: Targets, times: list) -> tuple[np.ndarray, int]:
        q, step, clock = self.q_home, self.ctl.step, time.perf_counter
        for k in range(1, MAX_STEPS + 1):
            t0 = clock()
            r = step(q, targets, DT)
            times.append(clock() - t0)
            self.steps += 1
            q = r.q
            if _reached(r.position_error, r.rotation_error):
                break
        return q, k


class Pink:
    def __init__(self, model, arm: ReferenceArm, q_home: np.ndarray, q_posture: np.ndarray, solver: str):
        import pink
        from pink.tasks import FrameTask, PostureTask

        self.pink, self.solver, self.model = pink, solver, model
        self.name = f"pink ({solver})"
        self.data = model.createData()
        self.q_home = q_home
        self.frame = arm.hand_frame
        self.hand = FrameTask(
            arm.hand_frame, position_cost=CFG.position_cost,
            orientation_cost=CFG.orientation_cost if arm.pose_task else 0.0,
            lm_damping=CFG.lm_damping, gain=CFG.task_gain,
        )
        self.posture = PostureTask(cost=CFG.posture_cost)
        self.posture.set_target(q_posture)
        self.failures = 0  # steps where the backend found no solution (the target then counts as missed)

    def run(self, targets: Targets, times: list) -> tuple[np.ndarray, int]:
        pink = self.pink
        self.hand.set_target(pin.SE3(
            targets.hand_rotation if targets.hand_rotation is not None else np.eye(3), targets.hand_position
        ))
        cfg = pink.Configuration(self.model, self.data, self.q_home)
        tasks, clock = [self.hand, self.posture], time.perf_counter
        for k in range(1, MAX_STEPS + 1):
            t0 = clock()
            try:
                v = pink.solve_ik(cfg, tasks, DT, solver=self.solver, damping=CFG.damping, safety_break=False)
            except pink.exceptions.NoSolutionFound:
                self.failures += 1
                break
            cfg.integrate_inplace(v, DT)
            times.append(clock() - t0)
            pe, re = _errors(cfg.get_transform_frame_to_world(self.frame), targets)
            if _reached(pe, re):
                break
        return cfg.q, k


def _errors(T, targets: Targets) -> tuple[float, float]:
    pe = float(np.linalg.norm(T.translation - targets.hand_position))
    re = float("nan")
    if targets.hand_rotation is not None:
        re = float(np.linalg.norm(pin.log3(targets.hand_rotation @ T.rotation.T)))
    return pe, re


def _reached(pe: float, re: float) -> bool:
    return pe <= POSITION_TOL and not (re > ROTATION_TOL)


def _targets(robot: RobotModel, arm: ReferenceArm, ctl: QPController, q_home, n, seed) -> list[Targets]:
    rng = np.random.default_rng(seed)
    out = []
    lo, hi = np.maximum(ctl.q_min, -np.pi), np.minimum(ctl.q_max, np.pi)  # a continuous joint: one turn
    for _ in range(n):
        q = q_home.copy()
        ctl._coords.put(q, rng.uniform(lo, hi))
        p, R = robot.frame_pose(q, arm.hand_frame)
        out.append(Targets(hand_position=p, hand_rotation=R if arm.pose_task else None))
    return out


def _final_errors(robot: RobotModel, arm: ReferenceArm, q, targets: Targets) -> tuple[float, float]:
    p, R = robot.frame_pose(q, arm.hand_frame)
    pe = float(np.linalg.norm(p - targets.hand_position))
    re = 0.0 if targets.hand_rotation is None else float(np.linalg.norm(pin.log3(targets.hand_rotation @ R.T)))
    return pe, re


def bench_robot(label: str, key: str, n_targets: int, seed: int, pink_solvers: list[str]) -> dict:
    arm = REFERENCE_ARMS[key]
    robot = RobotModel.from_urdf(reference_urdf(arm.urdf))
    ours = Ours(robot, arm, q_home=None)
    q_home = np.clip(pin.neutral(robot.model), robot.q_min, robot.q_max)
    ours.ctl._coords.put(q_home, ours.ctl.q_posture)  # (cos, sin) of a continuous joint
    ours.q_home = q_home
    osqp_only = Ours(robot, arm, q_home, osqp_only=True)
    q_posture = q_home.copy()  # pink's posture target: mid-range for our joints, home elsewhere
    targets = _targets(robot, arm, ours.ctl, q_home, n_targets, seed)
    peers = [Pink(robot.model, arm, q_home, q_posture, s) for s in pink_solvers]
    runners = [ours, osqp_only] + peers
    rows = {}
    for runner in runners:
        rows[runner.name] = dict(times=[], pos=[], rot=[], steps=[], reached=0)
    for tg in targets:  # alternate target by target
        for runner in runners:
            row = rows[runner.name]
            q, k = runner.run(tg, row["times"])
            pe, re = _final_errors(robot, arm, q, tg)
            row["pos"].append(pe)
            row["rot"].append(re)
            row["steps"].append(k)
            row["reached"] += _reached(pe, re if tg.hand_rotation is not None else float("nan"))
    out = {"robot": label, "nv": robot.model.nv, "controlled": len(arm.joints), "runs": {}}
    for name, row in rows.items():
        out["runs"][name] = {
            "median_us": float(np.median(row["times"]) * 1e6),
            "success": row["reached"] / n_targets,
            "median_pos_err_mm": float(np.median(row["pos"]) * 1e3),
            "median_rot_err_rad": float(np.median(row["rot"])),
            "median_steps": float(np.median(row["steps"])),
            "solver_failures": getattr(next(r for r in runners if r.name == name), "failures", 0),
        }
    out["osqp_share"] = {r.name: r.osqp_share for r in (ours, osqp_only)}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--targets", type=int, default=100, help="random targets per robot")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    logging.getLogger().setLevel(logging.ERROR)  # pink logs every configuration limit it touches
    warnings.filterwarnings("ignore")
    import qpsolvers

    pink_solvers = [s for s in ("daqp", "proxqp", "osqp") if s in qpsolvers.available_solvers]
    results = [bench_robot(label, key, args.targets, args.seed, pink_solvers) for label, key in ROBOTS.items()]

    print(f"{'robot':16} {'controller':24} {'median us/step':>14} {'success':>8} {'pos err mm':>10} "
          f"{'rot err rad':>11} {'steps':>6}")
    summary = []
    for res in results:
        runs = res["runs"]
        ours = runs[OURS]
        pink_name = min((n for n in runs if n.startswith("pink")), key=lambda n: runs[n]["median_us"])
        for name, r in runs.items():
            print(f"{res['robot']:16} {name:24} {r['median_us']:14.1f} {r['success']:8.2f} "
                  f"{r['median_pos_err_mm']:10.3f} {r['median_rot_err_rad']:11.4f} {r['median_steps']:6.0f}")
        ratio = ours["median_us"] / runs[pink_name]["median_us"]
        print(f"{'':16} -> ours / {pink_name} = {ratio:.3f}; osqp only / {pink_name} = "
              f"{runs[OSQP_ONLY]['median_us'] / runs[pink_name]['median_us']:.3f}; steps through OSQP: "
              f"{res['osqp_share'][OURS]:.1%} (default)")
        summary.append({
            "robot": res["robot"], "ours_us": round(ours["median_us"], 2),
            "pink_us": round(runs[pink_name]["median_us"], 2), "pink_backend": pink_name,
            "ratio": round(ratio, 3), "ours_success": ours["success"], "pink_success": runs[pink_name]["success"],
            "osqp_only_us": round(runs[OSQP_ONLY]["median_us"], 2), "osqp_only_success": runs[OSQP_ONLY]["success"],
            "ours_osqp_share": round(res["osqp_share"][OURS], 4),
            "pink_all_us": {n: round(r["median_us"], 2) for n, r in runs.items() if n.startswith("pink")},
        })
    worst = max(s["ratio"] for s in summary)
    print(json.dumps({"benchmark": "ik_bench", "targets_per_robot": args.targets, "robots": summary,
                      "ratio": round(worst, 3), "target": 0.25}))  # issue 12: a quarter of pink's time
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
