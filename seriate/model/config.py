"""Parameters of the neural model, named as in the paper (owner: model).

The units update on the model's own clock (``seriate.model.units.Clock``), not per camera frame:
``tau`` values are the decay rates tau_ii of the paper per model tick of ``tick`` seconds
(``attention.tick``, ``recognition.tick``, ``assemblies.tick``: 1/30 s), in [0, 1): a time constant
of -tick / ln(tau) seconds (0.99 per 1/30 s: 3.3 s), whatever the camera's frame rate. Learning
rates are per model tick too (eta_OR of eq. 12 per ``recognition.tick``: a time constant of
-tick / ln(1 - eta_OR), 0.15 s), and so is every variation the layers read: events are integrals of
V^F checked once per ``recognition.tick`` (theta_F is a change of V^F, not a rate), and eq. 13's
|dV^F| is the variation over one ``assemblies.tick``, not over one camera frame. Thresholds are in
[0, 1], learning rates eta > 0.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..configbase import param, section
from ..errors import ConfigError


@dataclass
class AttentionConfig:
    """Section 5.1: contrast, saliency, winner-take-all and inhibition of return (eqs. 3-9)."""

    tau_inhibition: float = param(
        0.93, lo=0.0, hi=1.0, hi_open=True,
        doc="tau_ii of the inhibitory units per model tick (time constant -tick / ln tau: 0.46 s), eq. 7",
    )
    tick: float = param(
        1 / 30, lo=0.001, hi=1.0, unit="s", doc="the attention layer's update step (its clock, not the camera's)",
    )
    hold_time: float = param(
        0.6, lo=0.0, lo_open=True, hi=10.0, unit="s",
        doc="t0 = f(V^SA): the inhibitory unit fires when its unit has held the focus hold_time * V^SA (eq. 8)",
    )
    skin_contrast: float = param(
        2.0, lo=0.0, hi=3.0,
        doc="kappa: skin term added to the colour distance of skin objects inside eq. 3 (skin preference)",
    )
    gaze_cone: float = param(
        12.0, lo=0.0, lo_open=True, hi=90.0, unit="deg",
        doc="half-angle around the caretaker's gaze ray within which an object can be its target (eq. 5)",
    )
    joint_attention: float = param(
        1.0, lo=0.0, hi=1.0,
        doc="joint attention: share of the gaze-following weight w^T the child uses (eq. 4; 0: it does "
            "not follow the caretaker's gaze)",
    )
    caretaker_gaze: bool = param(
        True, doc="whether the caretaker's gaze is there to follow (false: no gaze ray reaches eq. 5)",
    )


@dataclass
class WeightsConfig:
    """Section 5.2: the grid of stimulus cases on which the six constraints are written.

    Colour distances are |colour - colour_context| (eq. 3 before the sigmoid), motion distances
    |motion - motion_context|; both in units of the normalised external units.
    """

    colour_lo: float = param(0.2, lo=0.0, hi=1.8, doc="smallest colour distance of an object to its context")
    colour_hi: float = param(0.6, lo=0.0, hi=1.8, doc="largest colour distance of an object to its context")
    static_hi: float = param(0.02, lo=0.0, hi=1.8, doc="largest motion distance of a static object (noise, context shift)")
    slow_lo: float = param(0.2, lo=0.0, hi=1.8, doc="smallest motion distance of a slow movement")
    slow_hi: float = param(0.3, lo=0.0, hi=1.8, doc="largest motion distance of a slow movement")
    fast_lo: float = param(0.5, lo=0.0, hi=1.8, doc="smallest motion distance of a fast movement")
    fast_hi: float = param(0.53, lo=0.0, hi=1.8, doc="largest motion distance of a fast movement")
    grid_points: int = param(3, lo=2, hi=9, doc="values per range in the stimulus grid")
    w_max: float = param(4.0, lo=0.0, lo_open=True, hi=100.0, doc="upper bound of every saliency weight")
    solver: str = param(
        "daqp", choices=("daqp", "osqp", "proxqp"),
        doc="qpsolvers backend for the margin LP (falls back to osqp when not installed)",
    )

    def check(self) -> None:
        pairs = [("colour_lo", "colour_hi"), ("static_hi", "slow_lo"), ("slow_lo", "slow_hi"),
                 ("slow_hi", "fast_lo"), ("fast_lo", "fast_hi")]
        for a, b in pairs:
            if getattr(self, a) > getattr(self, b):
                raise ConfigError(f"model.weights.{a} = {getattr(self, a)} must not exceed "
                                  f"model.weights.{b} = {getattr(self, b)}")


@dataclass
class RecognitionConfig:
    """Section 5.3.1-5.3.2: feature units, event detection, object recognition units (eqs. 10-12)."""

    theta_F: float = param(
        0.03, lo=0.0, lo_open=True, hi=1.0,
        doc="Theta^F: integrated variation of a feature unit (a change of V^F since its last event, not "
            "a rate) that makes an event (5.3.1); checked once per model tick (recognition.tick)",
    )
    eta_OR: float = param(
        0.2, lo=0.0, lo_open=True, hi=1.0, unit="per tick",
        doc="learning rate of the OR weights per model tick (recognition.tick; time constant "
            "-tick / ln(1 - eta_OR): 0.15 s), eq. 12",
    )
    tick: float = param(
        1 / 30, lo=0.001, hi=1.0, unit="s",
        doc="the OR layer's update step: eq. 12 learning and the event check of 5.3.1 run on this clock, "
            "not per camera frame",
    )
    colocation_radius: float = param(
        0.09, lo=0.0, lo_open=True, hi=1.0, unit="m",
        doc="objects closer than this are co-located and form one OR subnetwork (a hand and its cup)",
    )
    cup_radius: float = param(
        0.06, lo=0.0, lo_open=True, hi=1.0, unit="m",
        doc="two cups closer than this are co-located (one in or on the other; neighbours are not)",
    )
    part_margin: float = param(
        0.015, lo=0.0, hi=0.5, unit="m",
        doc="hysteresis of co-location: objects of one subnetwork part only beyond their co-location "
            "radius plus this",
    )
    contact_time: float = param(
        0.15, lo=0.0, hi=5.0, unit="s",
        doc="a hand meets a cup once seen within colocation_radius of it this long (a hand swinging "
            "past the cups touches nothing)",
    )
    vanish_time: float = param(
        0.4, lo=0.0, hi=5.0, unit="s",
        doc="an object unseen for less than this is still there as last seen (brief occlusions)",
    )
    focus_radius: float = param(
        0.2, lo=0.0, hi=2.0, unit="m", doc="the focus sees events of objects within this distance of it",
    )
    event_window: float = param(
        0.25, lo=0.0, hi=5.0, unit="s",
        doc="an event is integrated this long from its onset before a CA copies the new state",
    )
    contact_window: float = param(
        0.05, lo=0.0, hi=5.0, unit="s",
        doc="objects meeting, parting or nesting are integrated this long before a CA copies the state",
    )
    event_memory: float = param(
        1.2, lo=0.0, hi=10.0, unit="s",
        doc="an event not seen by the focus this long after its onset is lost",
    )
    object_concept: bool = param(
        True,
        doc="object concept: a structure of cups (a nest, a tower) is perceived, recognised and grasped "
            "as one object (an OR unit over the compound); without it only a cup standing alone is an object",
    )

    def check(self) -> None:
        for name in ("event_window", "contact_window"):
            if self.event_memory < getattr(self, name):
                raise ConfigError(f"model.recognition.event_memory = {self.event_memory} s must be at least "
                                  f"model.recognition.{name} = {getattr(self, name)} s")


@dataclass
class AssemblyConfig:
    """Sections 5.3.3 and 5.4: cell assemblies (eqs. 13-15) and precedence learning."""

    eta: float = param(0.001, lo=0.0, lo_open=True, hi=1.0, doc="learning rate of precedence links (sec. 5.4)")
    eta_CA: float = param(0.01, lo=0.0, lo_open=True, hi=1.0, doc="learning rate of the CA feature weights, eq. 13")
    tau: float = param(
        0.99, lo=0.0, hi=1.0, hi_open=True,
        doc="memory decay tau_ii of cell assemblies per model tick (time constant -tick / ln tau: 3.3 s), eq. 14",
    )
    tick: float = param(
        1 / 30, lo=0.001, hi=1.0, unit="s",
        doc="the cell assemblies' update step (eqs. 13, 14 and precedence learning run on this clock)",
    )
    theta_s: float = param(0.85, lo=0.0, hi=1.0, doc="feature satisfaction threshold, eq. 15")
    theta_active: float = param(0.01, lo=0.0, hi=1.0, doc="a CA is active above this activity, silent below")
    location_radius: float = param(
        0.04, lo=0.0, lo_open=True, hi=2.0, unit="m",
        doc="a CA perceives its members only within this distance of where it was made (one CA per location and event, 6.2)",
    )
    satisfaction: str = param(
        "every_feature", choices=("every_feature", "feature_sum", "paper_sum"),
        doc="A/B of eq. 15: the worst min/max over the object-feature entries, the entries' summed "
            "min over summed max, or min/max of the two scalar sums as in the paper",
    )
    capacity: int = param(64, lo=1, hi=100000, doc="initial capacity of the CA arrays (they grow by doubling)")


@dataclass
class ModelConfig:
    attention: AttentionConfig = section(AttentionConfig)
    weights: WeightsConfig = section(WeightsConfig)
    recognition: RecognitionConfig = section(RecognitionConfig)
    assemblies: AssemblyConfig = section(AssemblyConfig)
