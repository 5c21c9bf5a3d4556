"""Global inverse kinematics in configuration space: which branch a reach should head for.

A differential IK follows the gradient from where the arm is; a target that needs the arm on
another branch (beyond a joint limit from here: a reach over the shoulder, an elbow flipped)
ends in a local minimum against that limit. :func:`branch_solutions` is the cheap search, with
no motion, that the controller's ``plan`` (qp.py) runs before a reach when its own descent,
simulated, would not get there: projected Levenberg-Marquardt descents on a scratch
configuration (steps of at most ``trust_step`` [rad] per joint, clipped into the joint box) from
the current configuration, the middle of the box, the current configuration with each joint
mirrored about mid-range, and ``random_seeds`` seeded random configurations, until ``enough``
distinct solutions are found (a descent also stops when its error stalls). The solutions come
nearest first in time at the velocity limits, ``max_i |q_i - q0_i| / v_max_i``.
The joint box is convex, so the straight joint-space path to each stays inside the limits.
Deterministic: the random starts come from a fixed seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .tasks import axis_task

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_STALL_ITERATIONS = 10  # a descent stops when its |e|^2 fell by less than _STALL_PROGRESS
_STALL_PROGRESS = 0.01  # (a fraction) over this many iterations
_TURN = 2.0 * np.pi  # [rad] seeds of a joint with a wider (or no) range stay this close to q0


@dataclass(frozen=True)
class BranchSearch:
    """Parameters of the search (from ControlConfig, see config.py)."""

    iterations: int  # descent iterations per seed
    trust_step: float  # [rad] largest joint step of a descent iteration
    random_seeds: int
    enough: int  # the search stops once it has found this many distinct solutions
    seed: int
    distinct: float  # [rad] solutions closer than this in every joint count as one
    position_tolerance: float  # [m]
    rotation_tolerance: float  # [rad]
    orientation_cost: float  # [1/rad] per [1/m] of position
    damping: float  # constant LM damping
    budget: int = 1_000_000  # descent iterations of one search, over all its seeds


@dataclass
class BranchPlan:
    """What ``QPController.plan`` chose; ``q_ref`` None: head for no reference (see ``direct``)."""

    q_ref: np.ndarray | None  # (n,) [rad] controlled joints of the chosen solution
    direct: bool  # the simulated descent from the current configuration reaches the target
    solutions: int  # distinct solutions the search found (0 when direct: no search)
    simulations: int  # simulated reaches run (the direct one, then one per candidate tried)
    remaining: float  # [m] hand distance at the end of the chosen simulated reach
    seconds: float  # [s] wall time of the plan
    # [m] the hand distance of the best configuration the search found (nan: no search). Of an
    # unreachable target: the search's estimate of the closest reachable point's distance
    closest: float = float("nan")
    iterations: int = 0  # descent iterations the search ran


def descend(model, data, q_full, coords, iv, fid, hp, hr, q_lim, max_step, p: BranchSearch,
            max_iterations: int | None = None, ha=None):
    """Projected LM descent of the controlled joints (``coords``: their coordinates in q,
    robot_model.JointCoordinates; ``iv``: their indices in v) of ``q_full``; ``ha``: the palm
    axis (unit (3,), tasks.axis_task) instead of a rotation ``hr``, its turn about it free.

    Returns (q_full at the end, reached, hand distance [m] at the end, iterations run)."""
    q = q_full.copy()
    x = coords.get(q)
    max_iterations = p.iterations if max_iterations is None else max_iterations
    lo, hi = q_lim
    w = np.repeat([1.0, p.orientation_cost], 3) if hr is not None or ha is not None else None
    e2_before = np.inf  # |e|^2 _STALL_ITERATIONS iterations ago
    k_done = 0
    for k in range(max_iterations):
        J = pin.computeFrameJacobian(model, data, q, fid, _LWA)[:, iv]
        M = data.oMf[fid]
        e_p = hp - M.translation
        if ha is not None:  # the palm's axis (2 rows of freedom, as the controller's task)
            e_r, J_a, angle = axis_task(M.rotation, J, ha)
            ok = e_p @ e_p <= (0.5 * p.position_tolerance) ** 2 and angle <= 0.5 * p.rotation_tolerance
            e, J = np.concatenate([e_p, e_r]) * w, np.vstack([J[:3], J_a]) * w[:, None]
        elif hr is None:
            ok = e_p @ e_p <= (0.5 * p.position_tolerance) ** 2
            e, J = e_p, J[:3]
        else:
            e_r = pin.log3(hr @ M.rotation.T)
            ok = (e_p @ e_p <= (0.5 * p.position_tolerance) ** 2
                  and e_r @ e_r <= (0.5 * p.rotation_tolerance) ** 2)
            e, J = np.concatenate([e_p, e_r]) * w, J * w[:, None]
        if ok:
            return q, True, float(np.sqrt(e_p @ e_p)), k + 1
        e2 = float(e @ e)
        if k % _STALL_ITERATIONS == 0:
            if e2 > (1.0 - _STALL_PROGRESS) * e2_before:  # stuck (against a limit, or a minimum)
                break
            e2_before = e2
        mu = e2 + p.damping  # Levenberg-Marquardt (as the controller's lm_damping 1)
        dq = np.linalg.solve(J.T @ J + mu * np.eye(J.shape[1]), J.T @ e)
        s = float(np.max(np.abs(dq)))
        if s > max_step:
            dq *= max_step / s
        qc = np.clip(x + dq, lo, hi)
        if np.array_equal(qc, x):
            break
        k_done = k + 1
        x = qc
        coords.put(q, x)
    pin.framesForwardKinematics(model, data, q)
    M = data.oMf[fid]
    e_p = hp - M.translation
    ok = e_p @ e_p <= p.position_tolerance ** 2
    if ok and hr is not None:
        e_r = pin.log3(hr @ M.rotation.T)
        ok = e_r @ e_r <= p.rotation_tolerance ** 2
    if ok and ha is not None:
        ok = axis_task(M.rotation, np.zeros((6, 0)), ha)[2] <= p.rotation_tolerance
    return q, bool(ok), float(np.sqrt(e_p @ e_p)), k_done + 1


def reach_sphere(model, data, q, joint_ids, fid) -> tuple[np.ndarray, float] | None:
    """(centre [m] (3,), radius [m]) of a sphere the frame ``fid`` cannot leave when only the
    joints ``joint_ids`` move, or None when one of those on its chain is not revolute.

    Between two revolute joints of a chain (and from the last to the frame) the distance of the
    origins does not change with the angles, so the frame stays within the sum of those
    distances of the first moving joint's origin (which does not move). A hand target farther
    out is unreachable with certainty."""
    parent = model.frames[fid].parentJoint
    support = list(model.supports[parent])
    chain = sorted((j for j in joint_ids if j in support), key=support.index)
    if not chain:
        return None
    for j in chain:
        name = model.joints[j].shortname()
        if not name.startswith("JointModelR"):  # prismatic (or other): distances change
            return None
    pin.framesForwardKinematics(model, data, q)
    points = [data.oMi[j].translation.copy() for j in chain] + [data.oMf[fid].translation.copy()]
    radius = sum(float(np.linalg.norm(b - a)) for a, b in zip(points, points[1:]))
    return points[0], radius


def branch_solutions(model, data, q0, coords, iv, fid, hp, hr, q_lim, v_max, p: BranchSearch,
                     out_of_reach: bool = False, ha=None, moving: np.ndarray | None = None
                     ) -> tuple[list[np.ndarray], tuple[float, np.ndarray | None], int]:
    """Configurations (n,) [rad] of the controlled joints that put the hand on ``hp`` [m] (and
    ``hr``) within the limits ``q_lim`` (2, n), found by descents from the seeds (module
    docstring), nearest first in time at the velocity limits ``v_max`` [rad/s] from ``q0`` (nq,);
    the descents' end with the smallest hand distance, (distance [m], configuration (n,)), of
    which the arm could head for when no descent reaches the target; the iterations run.

    The search stops after ``p.budget`` descent iterations over all seeds (deterministic).
    ``out_of_reach``: the target is known to be unreachable (outside :func:`reach_sphere`), so
    only the closest point is looked for, from the deterministic seeds and 16 random ones.
    ``ha``: a palm-axis target (see :func:`descend`). ``moving`` (n,) bool: the joints that move
    the hand (None: all); the others (a head, the eyes) keep their value in every seed, since
    the hand's descent cannot move them (their Jacobian columns are zero)."""
    qc0 = coords.get(q0)
    # the box the seeds are drawn from: the limits, at most a turn either side of q0
    lo, hi = np.maximum(q_lim[0], qc0 - _TURN), np.minimum(q_lim[1], qc0 + _TURN)
    if moving is not None and not np.all(moving):
        lo, hi = np.where(moving, lo, qc0), np.where(moving, hi, qc0)
    seeds = [qc0, 0.5 * (lo + hi)]
    for i in range(len(qc0)):
        if moving is not None and not moving[i]:
            continue
        s = qc0.copy()
        s[i] = lo[i] + hi[i] - s[i]  # joint i mirrored about mid-range
        seeds.append(s)
    rng = np.random.default_rng(p.seed)
    seeds.extend(rng.uniform(lo, hi, size=(min(p.random_seeds, 16) if out_of_reach else p.random_seeds, len(qc0))))
    found: list[tuple[float, np.ndarray]] = []
    closest: tuple[float, np.ndarray | None] = (np.inf, None)
    q = q0.copy()
    used = 0
    for s in seeds:
        if used >= p.budget:
            break
        coords.put(q, s)
        sol, ok, dist, k = descend(model, data, q, coords, iv, fid, hp, hr, q_lim, p.trust_step, p,
                                   min(p.iterations, p.budget - used), ha)
        used += k
        if not ok and dist < closest[0]:
            closest = (dist, coords.get(sol).copy())
        if ok:
            qs = coords.get(sol).copy()
            t = float(np.max(np.abs(coords.difference(qs, qc0)) / v_max))  # [s] at the velocity limits
            if all(np.max(np.abs(coords.difference(qs, other))) > p.distinct for _, other in found):
                found.append((t, qs))
                if len(found) >= p.enough:
                    break
    found.sort(key=lambda f: f[0])
    return [qs for _, qs in found], closest, used
