"""Strategy analysis of the child's combining acts (paper, section 1; Greenfield et al., 1972).

``classify_acts(states, hand_positions)`` reads a world-state log (one :class:`WorldState` per
act boundary) and names each combining act pairing, pot or subassembly, and each choice of cup
by the criteria it fits: proximity, contiguity, size. ``summarise`` counts them per episode.
"""

from .acts import CombiningAct, classify_act, classify_acts, combining_acts
from .chance import Lift, choice_chance, lift, lift_of_acts, possible_choices
from .criteria import Criteria, choice_criteria, with_criteria
from .summary import METHODS, CRITERIA, EpisodeCounts, summarise

__all__ = [
    "CombiningAct", "Criteria", "Lift", "choice_chance", "lift", "lift_of_acts", "possible_choices", "EpisodeCounts", "METHODS", "CRITERIA", "choice_criteria",
    "classify_act", "classify_acts", "combining_acts", "summarise", "with_criteria",
]
