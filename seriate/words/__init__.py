"""Cross-situational word learning grounded in the child's attention (sections 3, 5.3.2, 8).

The child of ``seriate.model`` hears utterances (lists of word forms with time stamps) while it
watches; its word units associate with its OR units and feature units through what it attends.
``seriate.words.yu_smith`` runs Yu & Smith (2007) with it. Imports nothing of PyBullet (the
camera displays of ``stimuli`` import it on use).
"""

from .config import WordsConfig, YuSmithConfig
from .learner import WordLearner

__all__ = ["WordLearner", "WordsConfig", "YuSmithConfig"]
