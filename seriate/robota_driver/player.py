"""Play hand waypoints on the Robota arm: IK on its URDF, joint targets streamed at a fixed rate.

Each control tick (``RobotaConfig.rate``, 100 Hz by default, on a fixed schedule that catches
up after a short delay of the host) takes one step of the QP controller
(``seriate.control``, position task on the ``hand`` frame) from the last commanded configuration
towards the current waypoint, sends the result through the driver (which clamps it into the
calibrated limits and caps step and speed) and logs the state the arm replies with. A waypoint is
reached when the IK hand error is below ``position_tolerance`` and every joint is within
``tracking_tolerance`` of its command, or abandoned after ``waypoint_timeout``. The IK's joint
limits are the intersection of the URDF's and the calibration's, its speed cap the driver's.
"""

from __future__ import annotations

import csv
import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..control.base import Targets
from ..control.config import ControlConfig
from ..control.factory import make_solver
from ..control.robot_model import RobotModel
from .errors import CalibrationError
from .config import RobotaConfig
from .driver import RobotaDriver
from .workspace import Waypoint

HAND_FRAME = "hand"
LOG_NPZ, LOG_CSV = "robota_log.npz", "robota_log.csv"
CATCH_UP = 5  # [periods] a tick later than this restarts the schedule; less late ones catch up


@dataclass
class PlayLog:
    t: list = field(default_factory=list)  # [s] since the start
    waypoint: list = field(default_factory=list)
    target: list = field(default_factory=list)  # [m] arm frame
    hand_ik: list = field(default_factory=list)  # [m] hand of the commanded configuration
    q_cmd: list = field(default_factory=list)  # [rad]
    q_meas: list = field(default_factory=list)  # [rad]
    raw: list = field(default_factory=list)  # [count]
    torque: list = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.array(v, dtype=float if k not in ("waypoint", "torque") else int) for k, v in vars(self).items()}


@dataclass
class PlayResult:
    reached: list[bool]  # per waypoint
    cycles: int
    duration: float  # [s]
    rate: float  # [Hz] cycles per second achieved
    max_period: float  # [s] longest gap between two commands
    max_tracking: float  # [rad] largest |measured - commanded| once a waypoint was reached
    log: PlayLog


def arm_model(urdf: str | Path, driver: RobotaDriver) -> RobotModel:
    """The arm's kinematics with the joint limits narrowed to the calibrated ranges."""
    model = RobotModel.from_urdf(urdf)
    cal = driver.calibration
    if cal is None:
        raise CalibrationError("no calibration loaded; the arm cannot be driven")
    names = [j.name for j in cal.joints]
    if list(model.joint_names) != names:
        raise CalibrationError(f"calibration joints {names} do not match the URDF's {list(model.joint_names)}")
    lo, hi = np.maximum(model.q_min, cal.q_min), np.minimum(model.q_max, cal.q_max)
    if np.any(lo >= hi):
        raise CalibrationError(f"calibrated ranges do not overlap the URDF's limits at joints {np.flatnonzero(lo >= hi).tolist()}")
    model.model.lowerPositionLimit = lo
    model.model.upperPositionLimit = hi
    model.q_min, model.q_max = lo, hi
    return model


def play(driver: RobotaDriver, model: RobotModel, path: list[Waypoint], config: RobotaConfig,
         control: ControlConfig | None = None, log: PlayLog | None = None,
         on_torque_on: Callable[[], None] | None = None) -> PlayResult:
    """Drive the hand through ``path`` (torque on first, back to the start posture at the end).

    ``log`` (a fresh PlayLog if None) is filled as the arm moves, so a caller that passes one
    keeps what was played when the run is cut short (an error, Ctrl-C, SIGTERM).
    """
    play_cfg = config.play
    ctrl = control or ControlConfig()
    ctrl = dataclasses.replace(ctrl, max_joint_speed=min(ctrl.max_joint_speed, config.max_speed))
    ik = make_solver("qp", model, model.joint_names, hand_frame=HAND_FRAME, config=ctrl)
    dt = 1.0 / config.rate  # [s]
    log = PlayLog() if log is None else log
    start = driver.torque_on()
    if on_torque_on is not None:
        on_torque_on()
    q_start = np.clip(start.q, model.q_min, model.q_max)
    q = q_start.copy()
    reached: list[bool] = []
    t0 = time.monotonic()
    next_tick = t0
    last_cmd = t0
    max_period = 0.0
    max_tracking = 0.0

    def tick(q_goal, k, target):
        nonlocal next_tick, last_cmd, max_period
        state = driver.command(q_goal)
        now = time.monotonic()
        max_period = max(max_period, now - last_cmd)
        last_cmd = now
        hand = model.frame_pose(q_goal, HAND_FRAME)[0]
        log.t.append(now - t0)
        log.waypoint.append(k)
        log.target.append(target)
        log.hand_ik.append(hand)
        log.q_cmd.append(q_goal.copy())
        log.q_meas.append(state.q.copy())
        log.raw.append(state.raw.copy())
        log.torque.append(state.torque_mask)
        next_tick += dt
        pause = next_tick - time.monotonic()
        if pause > 0:
            time.sleep(pause)
        elif pause < -CATCH_UP * dt:
            next_tick = time.monotonic()  # far behind (a stall): restart the schedule from now
        return state

    for k, wp in enumerate(path):
        targets = Targets(hand_position=wp.arm)
        t_wp = time.monotonic()
        ok = False
        while True:
            r = ik.step(q, targets, dt)
            q = r.q
            state = tick(q, k, wp.arm)
            tracking = float(np.max(np.abs(state.q - q)))
            if r.position_error < play_cfg.position_tolerance and tracking < play_cfg.tracking_tolerance:
                ok = True
                max_tracking = max(max_tracking, tracking)
                break
            if time.monotonic() - t_wp > play_cfg.waypoint_timeout:
                break
        reached.append(ok)
    # back to where the arm started, in joint space
    n_back = int(round(play_cfg.return_time * config.rate))
    q_end = q.copy()
    for i in range(1, n_back + 1):
        tick(q_end + (q_start - q_end) * i / n_back, len(path), np.full(3, np.nan))
    duration = time.monotonic() - t0
    cycles = len(log.t)
    return PlayResult(reached, cycles, duration, cycles / duration if duration > 0 else 0.0, max_period, max_tracking, log)


def write_log(folder: Path, log: PlayLog, joint_names) -> tuple[Path, Path]:
    """``robota_log.npz`` (all arrays) and ``robota_log.csv`` (time, waypoint, commanded and measured angles)."""
    arrays = log.arrays()
    npz = folder / LOG_NPZ
    np.savez_compressed(npz, joint_names=np.array(list(joint_names)), **arrays)
    path_csv = folder / LOG_CSV
    with path_csv.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "waypoint", "torque_mask"] + [f"cmd_{n}_rad" for n in joint_names] + [f"meas_{n}_rad" for n in joint_names])
        for i in range(len(log.t)):
            w.writerow([f"{log.t[i]:.6f}", log.waypoint[i], log.torque[i]]
                       + [f"{x:.6f}" for x in log.q_cmd[i]] + [f"{x:.6f}" for x in log.q_meas[i]])
    return npz, path_csv
