"""The episode's recording for the Rerun viewer (``seriate demo --rerun``, ``seriate view``).

- :mod:`.tape`: what is recorded, gathered as the episode runs (pure numpy, no Rerun);
- :mod:`.capture`: reads the simulation into the tape at each frame of the child's camera;
- :mod:`.rerun_log`: writes the tape and the episode's results as ``episode.rrd`` (needs the
  ``viewer`` extra, ``rerun-sdk``);
- :mod:`.viewer`: opens a recording in the Rerun viewer, natively or as a web viewer, with the
  viewer's usage analytics off.

Nothing here feeds back into the child: the recording reads the world, the child's camera and
its model's state, and writes a file.
"""

from .tape import Tape

__all__ = ["Tape"]
