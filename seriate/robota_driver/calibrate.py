"""The calibration procedure and its verification (behind ``tools/calibrate_robota.py``).

With torque off, an operator moves each joint through its whole range (the driver samples the
raw readings), holds the arm in the zero pose of the URDF (arm hanging, palm to the body), then
moves each joint a little in its positive direction so the sign is known, and confirms it. The
observed range, pulled in by a margin, becomes the joint's limits. :func:`verify` then moves the
arm under torque to known poses and reports how far each joint ended from its goal.

The operator is a person at a console (:class:`ConsoleOperator`) or, for the emulator, a
script moving the emulated joints by hand (:class:`EmulatorOperator`); the procedure is the same.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from .calibration import JointCalibration, RobotaCalibration
from .driver import RobotaDriver
from .emulator import RobotaEmulator
from .errors import CalibrationError

RAD_PER_COUNT = 2 * math.pi / 4096  # [rad] 12-bit encoders
MARGIN = 20  # [count] limits are this far inside the observed range
MIN_DIRECTION_MOVE = 30  # [count] a direction test must move the joint at least this much
SAMPLE_PERIOD = 0.02  # [s] between raw readings while a joint is moved


class Operator(Protocol):
    def say(self, text: str) -> None: ...
    def sweep(self, joint: int, name: str, sample: Callable[[], None]) -> None: ...
    def hold_zero_pose(self, sample: Callable[[], None]) -> None: ...
    def move_positive(self, joint: int, name: str, sample: Callable[[], None]) -> None: ...
    def confirm(self, question: str) -> bool: ...


class ConsoleOperator:
    """A person following prompts; Enter ends each step while the joints are being sampled."""

    def __init__(self, show: Callable[[str], None] = print, ask: Callable[[str], str] = input) -> None:
        self.show, self.ask = show, ask

    def say(self, text: str) -> None:
        self.show(text)

    def _until_enter(self, prompt: str, sample: Callable[[], None]) -> None:
        self.show(prompt + " [Enter when done]")
        done = threading.Event()
        failed: list[BaseException] = []

        def wait_for_enter() -> None:
            try:
                self.ask("")
            except BaseException as exc:  # EOF on a closed console: end the step, report it
                failed.append(exc)
            done.set()

        threading.Thread(target=wait_for_enter, daemon=True).start()
        while not done.is_set():
            sample()
            time.sleep(SAMPLE_PERIOD)
        if failed:
            raise CalibrationError(f"no answer from the console ({type(failed[0]).__name__}); calibration abandoned, nothing written")
        sample()

    def sweep(self, joint, name, sample):
        self._until_enter(f"Joint {joint + 1} ({name}): move it slowly to both ends of its range and back", sample)

    def hold_zero_pose(self, sample):
        self._until_enter("Hold the arm in the zero pose (hanging straight down, palm towards the body)", sample)

    def move_positive(self, joint, name, sample):
        self._until_enter(f"From the zero pose, move joint {joint + 1} ({name}) about 20 degrees in its positive direction and hold it", sample)

    def confirm(self, question: str) -> bool:
        """Yes (Enter, y, yes) or no; a closed or non-interactive console (EOF) is neither."""
        try:
            answer = self.ask(question + " [Y/n] ")
        except (EOFError, OSError) as exc:  # stdin closed, /dev/null, a pipe that ended
            self.show("")  # end the prompt's line
            raise CalibrationError(
                f"no answer from the console ({type(exc).__name__}) to {question!r}; stopped there, torque "
                "off (answer at a terminal, or pipe the answer in)") from None
        return answer.strip().lower() in ("", "y", "yes")


class EmulatorOperator:
    """Scripted hands on an emulated arm: sweeps each joint stop to stop, holds the true zero pose
    (within ``zero_error`` counts, as a person would) and moves joints in their true positive sense."""

    def __init__(self, emulator: RobotaEmulator, zero_error: int = 0, seed: int = 0) -> None:
        self.emulator = emulator
        self.rng = np.random.default_rng(seed)
        self.zero_error = zero_error
        self.log: list[str] = []

    def say(self, text: str) -> None:
        self.log.append(text)

    def sweep(self, joint, name, sample):
        spec = self.emulator.specs[joint]
        for raw in np.concatenate([np.linspace(spec.start, spec.hard_min - 100, 15), np.linspace(spec.hard_min - 100, spec.hard_max + 100, 30), np.linspace(spec.hard_max + 100, spec.start, 15)]):
            self.emulator.move_by_hand(joint, raw)
            sample()

    def _zero(self) -> None:
        for j, spec in enumerate(self.emulator.specs):
            self.emulator.move_by_hand(j, spec.zero + self.rng.integers(-self.zero_error, self.zero_error + 1))

    def hold_zero_pose(self, sample):
        self._zero()
        sample()

    def move_positive(self, joint, name, sample):
        self._zero()
        self.emulator.move_by_hand(joint, self.emulator.raw_for_angle(joint, 0.35))
        sample()

    def confirm(self, question: str) -> bool:
        self.log.append(question + " yes")
        return True


def calibrate(driver: RobotaDriver, operator: Operator, joint_names, margin: int = MARGIN,
              rad_per_count: float = RAD_PER_COUNT) -> RobotaCalibration:
    """Run the procedure on a connected arm (torque is switched off first); return the calibration."""
    names = tuple(joint_names)
    n = driver.n_joints
    if len(names) != n:
        raise CalibrationError(f"{len(names)} joint names given for an arm with {n} joints")
    driver.torque_off()
    operator.say("Torque is off on every joint: the arm moves freely.")
    lo = np.full(n, np.inf)
    hi = np.full(n, -np.inf)
    for j, name in enumerate(names):
        def sample(j=j):
            x = driver.read_state().raw[j]
            lo[j], hi[j] = min(lo[j], x), max(hi[j], x)
        operator.sweep(j, name, sample)
        if hi[j] - lo[j] < 4 * margin + MIN_DIRECTION_MOVE:
            raise CalibrationError(f"joint {name} moved only {hi[j] - lo[j]:.0f} counts during its sweep; move it through its whole range")
    zero = np.zeros(n)

    def sample_zero():
        zero[:] = driver.read_state().raw
    operator.hold_zero_pose(sample_zero)
    directions = []
    for j, name in enumerate(names):
        moved = np.zeros(n)

        def sample_moved():
            moved[:] = driver.read_state().raw
        operator.move_positive(j, name, sample_moved)
        delta = moved[j] - zero[j]
        if abs(delta) < MIN_DIRECTION_MOVE:
            raise CalibrationError(f"joint {name} moved only {delta:.0f} counts in the direction test; move it further (about 20 degrees)")
        d = 1 if delta > 0 else -1
        if not operator.confirm(f"Joint {name}: its reading {'grows' if d > 0 else 'falls'} with the angle (direction {d:+d}). Right?"):
            raise CalibrationError(f"direction of joint {name} not confirmed; calibration abandoned, nothing written")
        directions.append(d)
    joints = []
    for j, name in enumerate(names):
        raw_min, raw_max = int(math.ceil(lo[j])) + margin, int(math.floor(hi[j])) - margin
        z = int(round(zero[j]))
        if not raw_min <= z <= raw_max:
            raise CalibrationError(f"joint {name}: the zero pose ({z}) is not inside its range {raw_min}..{raw_max}; hold the zero pose again")
        joints.append(JointCalibration(name, raw_min, raw_max, z, directions[j], rad_per_count))
    return RobotaCalibration(device_id=driver.info.device_id, joints=tuple(joints))


@dataclass(frozen=True)
class PoseCheck:
    goal: np.ndarray  # [rad]
    measured: np.ndarray  # [rad] through the calibration, after settling
    error: np.ndarray  # [rad] measured - goal
    truth_error: np.ndarray | None = None  # [rad] true angle - goal (emulator only)


def verification_poses(cal: RobotaCalibration, q_lo=None, q_hi=None) -> list[np.ndarray]:
    """Zero pose (clamped into range) and poses at 25 % and 75 % of each joint's range."""
    lo = cal.q_min if q_lo is None else np.maximum(cal.q_min, q_lo)
    hi = cal.q_max if q_hi is None else np.minimum(cal.q_max, q_hi)
    return [np.clip(np.zeros(cal.n_joints), lo, hi), lo + 0.25 * (hi - lo), lo + 0.75 * (hi - lo)]


def verify(driver: RobotaDriver, poses, settle: float = 1.5, truth: Callable[[], np.ndarray] | None = None) -> list[PoseCheck]:
    """Move under torque to each pose (streaming at the configured rate) and measure the error."""
    period = 1.0 / driver.config.rate
    checks = []
    driver.torque_on()
    try:
        for goal in poses:
            goal = np.asarray(goal, dtype=float)
            t_end = time.monotonic() + settle
            while time.monotonic() < t_end:
                state = driver.command(goal)
                time.sleep(period)
            state = driver.read_state()
            t_err = truth() - goal if truth is not None else None
            checks.append(PoseCheck(goal, state.q, state.q - goal, t_err))
    finally:
        driver.torque_off()
    return checks


def report(checks: list[PoseCheck], names) -> str:
    lines = ["pose  " + " ".join(f"{n[:14]:>15}" for n in names) + "   max |error| [mrad]"]
    for i, c in enumerate(checks):
        lines.append(f"{i:>4}  " + " ".join(f"{g:+8.3f} {1000 * e:+6.1f}" for g, e in zip(c.goal, c.error)) + f"   {1000 * np.max(np.abs(c.error)):.1f}")
        if c.truth_error is not None:
            lines.append("  true error vs the emulator's angles [mrad]: " + " ".join(f"{1000 * e:+.1f}" for e in c.truth_error))
    return "\n".join(lines)
