"""Speech in the cup task (issue 16): the caretaker narrates its demonstration from a small
grammar (``narrator``), and the child describes its own combining acts in the words it has
learned, in the sentence structure of its strategy (``describer``). ``grammar`` holds the
sentence forms, ``config`` the one typed section ``speech``. Imports nothing of PyBullet."""

from .config import SpeechConfig
from .grammar import cup_words, look_sentence, put_sentence

__all__ = ["SpeechConfig", "cup_words", "look_sentence", "put_sentence"]
