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
class RobotaConfig:
    baudrate: int = param(1_000_000, lo=9600, hi=4_000_000, unit="baud", doc="serial line speed")
    timeout: float = param(0.05, lo=0.001, hi=5.0, unit="s", doc="reply timeout per request")
    retries: int = param(3, lo=0, hi=20, doc="retries of a corrupted or missing reply")
    rate: float = param(100.0, lo=1.0, hi=1000.0, unit="Hz", doc="joint target streaming rate")
    watchdog_period: float = param(0.2, lo=0.01, hi=60.0, unit="s", doc="device watchdog period the driver sets (torque off if the host is silent this long)")
    max_speed: float = param(2.0, lo=0.01, hi=20.0, unit="rad/s", doc="largest joint speed the driver asks of the servos")
    max_step: float = param(0.25, lo=0.001, hi=3.2, unit="rad", doc="largest goal distance from the present position in one command")
    strict_limits: bool = param(False, doc="refuse goals outside the calibrated limits instead of clamping them")
    emulator: EmulatorConfig = section(EmulatorConfig)
