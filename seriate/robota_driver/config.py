"""Configuration of the Robota arm link and of its device emulator (owner: robota_driver)."""

from __future__ import annotations

from dataclasses import dataclass

from ..configbase import param, section


@dataclass
class EmulatorConfig:
    device_id: int = param(0x52B07A01, lo=0, hi=2**32 - 1, doc="device id the emulator reports")
    tau: float = param(0.04, lo=0.001, hi=1.0, unit="s", doc="time constant of each servo's first-order response")
    default_speed: int = param(2000, lo=1, hi=65535, unit="count/s", doc="servo speed when a goal gives none")
    watchdog_period: float = param(0.5, lo=0.0, hi=60.0, unit="s", doc="watchdog period at power-up (0 = off)")
    tick: float = param(0.002, lo=0.0002, hi=0.05, unit="s", doc="longest wait of the pty server between updates")
    substep: float = param(0.001, lo=1e-5, hi=0.01, unit="s", doc="integration step of the servo dynamics")
    seed: int = param(0, lo=0, hi=2**31 - 1, doc="seed of the bit chosen when corrupting a reply")


@dataclass
class PlayConfig:
    """How ``seriate run`` plays motor targets on the arm (workspace map and waypoints)."""

    arm_x_min: float = param(0.08, lo=-0.3, hi=0.3, unit="m", doc="reachable box of the hand, arm base frame: x from")
    arm_x_max: float = param(0.14, lo=-0.3, hi=0.3, unit="m", doc="... x to")
    arm_y_min: float = param(-0.10, lo=-0.3, hi=0.3, unit="m", doc="... y from")
    arm_y_max: float = param(0.0, lo=-0.3, hi=0.3, unit="m", doc="... y to")
    arm_z_min: float = param(-0.11, lo=-0.3, hi=0.3, unit="m", doc="... z from (the table top maps here)")
    arm_z_max: float = param(-0.04, lo=-0.3, hi=0.3, unit="m", doc="... z to (world_z_span above the table maps here)")
    world_z_span: float = param(0.15, lo=0.01, hi=1.0, unit="m", doc="height above the table mapped onto the arm's z range")
    lift: float = param(0.10, lo=0.0, hi=0.5, unit="m", doc="hover height above a cup's frame, world")
    touch: float = param(0.03, lo=0.0, hi=0.5, unit="m", doc="hand height above a cup's frame when at it, world")
    waypoint_timeout: float = param(3.0, lo=0.1, hi=60.0, unit="s", doc="longest time spent reaching one waypoint")
    position_tolerance: float = param(0.003, lo=1e-4, hi=0.05, unit="m", doc="IK hand error counted as at the waypoint")
    tracking_tolerance: float = param(0.02, lo=1e-4, hi=1.0, unit="rad", doc="measured minus commanded joint angle counted as arrived")
    return_time: float = param(1.5, lo=0.0, hi=30.0, unit="s", doc="time spent going back to the start posture at the end")

    def check(self) -> None:
        from ..errors import ConfigError

        for axis in "xyz":
            lo, hi = getattr(self, f"arm_{axis}_min"), getattr(self, f"arm_{axis}_max")
            if not lo < hi:
                raise ConfigError(f"robota.play.arm_{axis}_min ({lo}) must be below arm_{axis}_max ({hi})")
        if self.touch > self.lift:
            raise ConfigError(f"robota.play.touch ({self.touch} m) must not be above robota.play.lift ({self.lift} m)")


@dataclass
class RobotaConfig:
    baudrate: int = param(1_000_000, lo=9600, hi=4_000_000, unit="baud", doc="serial line speed")
    timeout: float = param(0.05, lo=0.001, hi=5.0, unit="s", doc="reply timeout per request")
    retries: int = param(3, lo=0, hi=20, doc="retries of a corrupted or missing reply")
    rate: float = param(100.0, lo=1.0, hi=1000.0, unit="Hz", doc="joint target streaming rate")
    watchdog_period: float = param(0.5, lo=0.01, hi=60.0, unit="s", doc="device watchdog period the driver sets (torque off if the host is silent this long)")
    max_speed: float = param(2.0, lo=0.01, hi=20.0, unit="rad/s", doc="largest joint speed the driver asks of the servos")
    max_step: float = param(0.25, lo=0.001, hi=3.2, unit="rad", doc="largest goal distance from the present position in one command")
    strict_limits: bool = param(False, doc="refuse goals outside the calibrated limits instead of clamping them")
    emulator: EmulatorConfig = section(EmulatorConfig)
    play: PlayConfig = section(PlayConfig)
