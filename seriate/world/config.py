"""Configuration of the simulated world and of the caretaker's demonstration (owner: world).

World frame: origin at the centre of the floor under the table, +Z up. The caretaker sits at
-X facing +X, the child sits at +X facing -X (paper, figure 1a); the cups stand on the
caretaker's half of the table, between the two.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..configbase import param
from ..errors import ConfigError

STRATEGIES = ("seriation", "pairing", "pot", "subassembly")
LAYOUTS = ("standard", "random")


@dataclass
class WorldConfig:
    n_cups: int = param(5, lo=2, hi=8, doc="number of cups of graded sizes")
    layout: str = param("random", choices=LAYOUTS, doc="initial layout of the cups")
    seed: int = param(0, lo=0, hi=2**31 - 1, doc="seed of the random layout and of all noise")
    time_step: float = param(
        1 / 120, lo=1e-4, hi=0.02, unit="s",
        doc="physics time step (120 Hz, sub-stepped while a nest is carried: world.nest_substeps)",
    )
    gravity: float = param(9.81, lo=0.0, hi=20.0, unit="m/s^2", doc="gravity magnitude")
    solver_iterations: int = param(
        20, lo=5, hi=500, doc="constraint-solver iterations per physics step (PyBullet)"
    )
    nest_substeps: int = param(
        2, lo=1, hi=16,
        doc="physics sub-steps per time step while a hand holds a cup touching other cups (a carried nest)",
    )
    contact_breaking_threshold: float = param(
        0.002, lo=1e-4, hi=0.05, unit="m",
        doc="contact points farther apart than this are dropped (PyBullet's default 0.02 keeps many)",
    )
    table_height: float = param(0.72, lo=0.3, hi=1.2, unit="m", doc="height of the table top")
    table_length: float = param(
        0.8, lo=0.2, hi=3.0, unit="m", doc="table extent along X, from caretaker to child"
    )
    table_width: float = param(1.0, lo=0.2, hi=3.0, unit="m", doc="table extent along Y")
    table_thickness: float = param(0.04, lo=0.005, hi=0.2, unit="m", doc="thickness of the table top")
    table_friction: float = param(0.8, lo=0.0, hi=5.0, doc="lateral friction of the table top")
    cup_friction: float = param(0.6, lo=0.0, hi=5.0, doc="lateral friction of the cups")
    caretaker_distance: float = param(
        0.60, lo=0.1, hi=3.0, unit="m", doc="caretaker's pelvis behind the table centre (along -X)"
    )
    caretaker_seat_height: float = param(
        0.50, lo=0.0, hi=2.0, unit="m", doc="height of the caretaker's pelvis (seated)"
    )
    child_distance: float = param(
        0.62, lo=0.1, hi=3.0, unit="m", doc="child's pelvis behind the table centre (along +X)"
    )
    child_seat_height: float = param(
        0.63, lo=0.0, hi=2.0, unit="m", doc="height of the child's pelvis (on a high chair)"
    )
    layout_near: float = param(
        0.22, lo=0.0, hi=2.0, unit="m", doc="near edge of the cups' area, ahead of the caretaker's pelvis"
    )
    layout_depth: float = param(0.36, lo=0.0, hi=2.0, unit="m", doc="extent of the cups' area along X")
    layout_width: float = param(0.66, lo=0.0, hi=3.0, unit="m", doc="extent of the cups' area along Y")
    cup_gap: float = param(
        0.03, lo=0.0, hi=0.5, unit="m", doc="smallest gap between the rims of two cups in a layout"
    )
    settle_time: float = param(
        0.25, lo=0.0, hi=5.0, unit="s", doc="physics time let run at build so that the cups come to rest"
    )
    rest_speed: float = param(
        0.003, lo=0.0, hi=1.0, unit="m/s", doc="a cup slower than this (every axis) is at rest and may sleep"
    )
    rest_spin: float = param(
        0.03, lo=0.0, hi=10.0, unit="rad/s", doc="a cup turning slower than this is at rest and may sleep"
    )
    rest_drift: float = param(
        0.001, lo=0.0, hi=0.05, unit="m",
        doc="a cup that moved at most this over rest_window is settled (a rocking nest) and may sleep",
    )
    rest_turn: float = param(
        0.03, lo=0.0, hi=1.0, unit="rad", doc="... and turned at most this over rest_window",
    )
    rest_window: float = param(
        0.08, lo=0.0, lo_open=True, hi=5.0, unit="s", doc="time over which rest_drift and rest_turn are judged",
    )
    motor_gain: float = param(
        0.2, lo=0.0, lo_open=True, hi=1.0, doc="position gain of the joint servos (PyBullet positionGain)"
    )
    motor_damping: float = param(
        1.0, lo=0.0, hi=10.0, doc="velocity gain of the joint servos (PyBullet velocityGain)"
    )
    grasp_force: float = param(
        60.0, lo=0.1, hi=1000.0, unit="N", doc="largest force of a grasp constraint"
    )

    def check(self) -> None:
        if self.layout_near + self.layout_depth > self.caretaker_distance + self.table_length / 2:
            raise ConfigError(
                "world.layout_near + world.layout_depth reaches past the far edge of the table "
                f"({self.layout_near} + {self.layout_depth} > caretaker_distance + table_length / 2 = "
                f"{self.caretaker_distance + self.table_length / 2} m)"
            )


@dataclass
class DemoConfig:
    strategy: str = param("seriation", choices=STRATEGIES, doc="structure the caretaker builds")
    move_duration: float = param(
        1.0, lo=0.2, hi=10.0, unit="s", doc="duration of one reach or carry segment"
    )
    hand_duration: float = param(
        0.4, lo=0.05, hi=10.0, unit="s",
        doc="duration of a short segment: shaping the hand, descending, lifting, lowering",
    )
    release_settle: float = param(
        0.3, lo=0.0, hi=5.0, unit="s", doc="time let run after a release, before the next move"
    )
    control_rate: float = param(
        30.0, lo=1.0, hi=1000.0, unit="Hz",
        doc="the caretaker's control rate; the physics rate (1 / world.time_step) must be a whole multiple of it",
    )
    sleep_every: int = param(
        3, lo=1, hi=1000, doc="control steps between checks that put cups at rest to sleep"
    )
    approach_height: float = param(
        0.06, lo=0.0, hi=0.5, unit="m", doc="palm above the rim before descending to grasp"
    )
    grasp_height: float = param(
        0.008, lo=0.0, hi=0.1, unit="m", doc="palm above the rim of the grasped cup"
    )
    carry_clearance: float = param(
        0.05, lo=0.0, hi=0.5, unit="m", doc="carried cup's bottom above every rim while carrying"
    )
    release_clearance: float = param(
        0.004, lo=0.0, hi=0.1, unit="m", doc="carried cup's bottom above its resting place at release"
    )
    reach_tolerance: float = param(
        0.01, lo=0.0, lo_open=True, hi=0.2, unit="m", doc="palm this close to a target counts as there"
    )
    grasp_tolerance: float = param(
        0.02, lo=0.0, lo_open=True, hi=0.2, unit="m", doc="palm this close to the grasp point can grasp"
    )
    segment_timeout: float = param(
        1.0, lo=0.0, hi=20.0, unit="s", doc="extra time a segment may take after its nominal duration"
    )
    pot_cups: int = param(2, lo=2, hi=7, doc="cups moved one by one into the recipient (pot)")
    subassembly_cups: int = param(
        2, lo=2, hi=7, doc="cups in the structure moved as a unit (subassembly)"
    )
    rest_forward: float = param(
        0.22, lo=0.0, hi=1.0, unit="m", doc="rest position of the palms ahead of the pelvis"
    )
    rest_side: float = param(
        0.22, lo=0.0, hi=1.0, unit="m", doc="rest position of the palms beside the body axis"
    )
    rest_height: float = param(
        0.12, lo=0.0, hi=1.0, unit="m", doc="rest position of the palms above the table"
    )
