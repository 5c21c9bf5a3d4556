"""The caretaker's demonstrations are robust, not lucky: every initial cup centre shifted by up
to 0.5 mm (seeded), the demonstration still builds its structure, judged from the world state.

An outcome that flips under a sub-millimetre shift sits on a knife edge, and there the last bits
of floating point of another CPU or numpy build flip it too (the 8-cup standard seriation did:
a loaded nest crept through its carried container's floor at 120 Hz physics). Random layouts use
seeds 100-119, which no demonstration setting was tuned on.
"""

import dataclasses
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

import pytest

from seriate.world.config import WorldConfig
from seriate.world.demonstration import plan_demonstration, run_demonstration
from seriate.world.layout import make_layout, perturb_layout
from seriate.world.scene import build_scene
from seriate.world.state import world_state

RUNS = 20
SHIFT = 0.0005  # [m] largest shift of a cup centre


def perturbed_demo(n_cups: int, layout: str, seed: int, k: int, strategy: str = "seriation"):
    cfg = dataclasses.replace(WorldConfig(), n_cups=n_cups, seed=seed, layout=layout)
    xy = perturb_layout(cfg, make_layout(cfg), SHIFT, seed=1000 + k)
    scene = build_scene(cfg, cup_positions=xy)
    try:
        return run_demonstration(scene, plan_demonstration(strategy, world_state(scene)))
    finally:
        scene.close()


def _outcome(args) -> tuple[int, int, bool, str]:
    n_cups, layout, k = args
    seed = 0 if layout == "standard" else 100 + k
    res = perturbed_demo(n_cups, layout, seed, k)
    return k, seed, res.outcome.matches, res.outcome.reason


@pytest.mark.parametrize("n_cups,layout", [(8, "standard"), (3, "random"), (5, "random"), (8, "random")])
def test_seriation_survives_submillimetre_shifts_of_the_cups(n_cups, layout):
    # the runs are independent (each builds its own physics client): one process per core
    with ProcessPoolExecutor(max_workers=max(1, min(2, os.cpu_count() or 1)),
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        outcomes = list(pool.map(_outcome, [(n_cups, layout, k) for k in range(RUNS)]))
    failed = [(k, seed, why) for k, seed, ok, why in outcomes if not ok]
    assert len(outcomes) == RUNS
    assert len(failed) <= 1, f"{len(failed)} of {RUNS} perturbed runs failed: {failed}"


def test_a_perturbation_moves_every_cup_by_at_most_the_radius_and_is_seeded():
    import numpy as np

    cfg = dataclasses.replace(WorldConfig(), n_cups=8, layout="standard")
    xy = make_layout(cfg)
    a, b = perturb_layout(cfg, xy, SHIFT, seed=3), perturb_layout(cfg, xy, SHIFT, seed=3)
    assert np.array_equal(a, b)
    d = np.linalg.norm(a - xy, axis=1)
    assert d.max() <= SHIFT and d.min() > 0.0
    assert not np.array_equal(a, perturb_layout(cfg, xy, SHIFT, seed=4))
