"""Configuration of the Robota arm link (owner: robota_driver)."""

from __future__ import annotations

from dataclasses import dataclass

from ..configbase import param


@dataclass
class RobotaConfig:
    baudrate: int = param(1_000_000, lo=9600, hi=4_000_000, unit="baud", doc="serial line speed")
    timeout: float = param(0.05, lo=0.001, hi=5.0, unit="s", doc="reply timeout per request")
    retries: int = param(3, lo=0, hi=20, doc="retries of a corrupted or missing reply")
    rate: float = param(100.0, lo=1.0, hi=1000.0, unit="Hz", doc="joint target streaming rate")
