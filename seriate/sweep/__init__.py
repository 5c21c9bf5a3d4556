"""Parameter studies (``seriate sweep``): many episodes over axes of settings, on Dask distributed.

- :mod:`.spec`: the sweep file (TOML) or flags -> validated parameter points and episodes, each
  keyed by a hash of everything that shapes it;
- :mod:`.tasks`: what a worker runs: a group of episodes that share one demonstration, each
  result written as one file, atomically;
- :mod:`.runner`: the cluster (an embedded ``LocalCluster`` on 127.0.0.1, or ``--scheduler``),
  submission, progress, resume, interruption;
- :mod:`.results`: ``results.csv``, ``points.csv`` (means with 95 % confidence intervals), tables;
- :mod:`.figures`: strategy, criterion and completion figures along the axes.
"""
