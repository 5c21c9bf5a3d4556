"""The QP controller on robots the tests never tuned on (issue 12): ur5, Talos' right arm,
Baxter's left arm and Kinova (three continuous joints), from example-robot-data.

Per robot: N reachable pose targets (forward kinematics of seeded random configurations, a
continuous joint within one turn) and M unreachable position targets (random directions, 1.05
to 1.6 times the radius of the sphere the hand cannot leave, global_ik.reach_sphere), each from
the middle of the joint ranges through ``solve_to`` (plan first), 10 ms steps, at most 1500
steps (Kinova's joints turn at 0.63 rad/s). Prints reached, the worst limit excess [rad] over
every step, the plan's median and largest time, and for the unreachable targets how far the hand
ended from the closest point the search found (remaining - closest, mm) and from the sphere's
lower bound on the distance (remaining - (d - radius), mm: an upper bound on the gap to the true
closest point).

    nice -n 10 python benchmarks/unseen_robots.py [--reachable 200] [--unreachable 50] [--seed 0]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from seriate.control.base import Targets
from seriate.control.convergence import ConvergenceMonitor, Status
from seriate.control.global_ik import reach_sphere
from seriate.control.qp import QPController
from seriate.control.reference_robots import load_reference_arm

ROBOTS = ("ur5", "talos_right_arm", "baxter_left_arm", "kinova")
DT, MAX_STEPS = 0.01, 1500


def run(name: str, n_reach: int, n_unreach: int, seed: int) -> dict:
    robot, arm = load_reference_arm(name)
    ctl = QPController(robot, arm.joints, arm.hand_frame)
    q0 = robot.neutral()
    ctl._coords.put(q0, ctl.q_posture)
    lo, hi = np.maximum(ctl.q_min, -np.pi), np.minimum(ctl.q_max, np.pi)
    rng = np.random.default_rng(seed)
    worst, reached, plan_s = 0.0, 0, []

    def reach(targets):
        nonlocal worst
        plan = ctl.plan(q0, targets, DT, MAX_STEPS)
        plan_s.append(plan.seconds if plan is not None else 0.0)
        mon = ConvergenceMonitor.from_config(ctl.cfg, MAX_STEPS)
        q, out = q0, None
        while out is None:
            r = ctl.step(q, targets, DT)
            x = ctl._coords.get(r.q)
            worst = max(worst, float(np.max(x - ctl.q_max)), float(np.max(ctl.q_min - x)),
                        float(np.max(np.abs(r.dq) - ctl.v_max)))
            q = r.q
            out = mon.update(r)
        return plan, out

    for _ in range(n_reach):
        q = q0.copy()
        ctl._coords.put(q, rng.uniform(lo, hi))
        p, R = robot.frame_pose(q, arm.hand_frame)
        _, out = reach(Targets(hand_position=p, hand_rotation=R))
        reached += out.status is Status.DONE
    centre, radius = reach_sphere(robot.model, robot.model.createData(), q0, ctl._joint_ids, ctl._hand_id)
    gaps, bound_gaps, statuses = [], [], []
    for _ in range(n_unreach):
        d = rng.normal(size=3)
        t = centre + d / np.linalg.norm(d) * radius * rng.uniform(1.05, 1.6)
        plan, out = reach(Targets(hand_position=t))
        statuses.append(out.status.value)
        gaps.append((out.remaining - plan.closest) * 1e3)
        bound_gaps.append((out.remaining - (np.linalg.norm(t - centre) - radius)) * 1e3)
    res = {
        "robot": name, "reached": reached, "of": n_reach, "worst_limit_excess_rad": worst,
        "plan_median_s": float(np.median(plan_s)), "plan_max_s": float(np.max(plan_s)),
        "unreachable_reported": statuses.count("unreachable"), "unreachable_of": n_unreach,
        "gap_to_closest_found_mm_max": float(np.max(gaps)) if gaps else float("nan"),
        "over_2mm_from_closest_found": int(np.sum(np.array(gaps) > 2.0)),
        "gap_to_sphere_bound_mm_median": float(np.median(bound_gaps)) if gaps else float("nan"),
    }
    print(json.dumps(res), flush=True)
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reachable", type=int, default=200)
    ap.add_argument("--unreachable", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--robots", default=",".join(ROBOTS))
    args = ap.parse_args()
    for name in args.robots.split(","):
        run(name, args.reachable, args.unreachable, args.seed)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
