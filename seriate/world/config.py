"""Configuration of the simulated world and of the caretaker's demonstration (owner: world)."""

from __future__ import annotations

from dataclasses import dataclass

from ..configbase import param

STRATEGIES = ("seriation", "pairing", "pot", "subassembly")
LAYOUTS = ("standard", "random")


@dataclass
class WorldConfig:
    n_cups: int = param(5, lo=2, hi=8, doc="number of cups of graded sizes")
    layout: str = param("random", choices=LAYOUTS, doc="initial layout of the cups")
    seed: int = param(0, lo=0, hi=2**31 - 1, doc="seed of the random layout and of all noise")
    time_step: float = param(1 / 240, lo=1e-4, hi=0.02, unit="s", doc="physics time step")
    gravity: float = param(9.81, lo=0.0, hi=20.0, unit="m/s^2", doc="gravity magnitude")


@dataclass
class DemoConfig:
    strategy: str = param("seriation", choices=STRATEGIES, doc="structure the caretaker builds")
    move_duration: float = param(
        1.5, lo=0.2, hi=10.0, unit="s", doc="duration of one reach or carry segment"
    )
