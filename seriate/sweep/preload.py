"""Dask worker preload (``dask worker --preload seriate.sweep.preload``; the embedded cluster
uses it): import pybullet once, without its C-level banner on the worker's stderr."""

from ..quiet import quiet_import_pybullet

quiet_import_pybullet()


def dask_setup(worker) -> None:  # called by Dask with the worker; nothing more to set up
    return None
