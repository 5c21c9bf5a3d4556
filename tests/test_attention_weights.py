"""The saliency weights solved from the six constraints of section 5.2, checked numerically."""

import dataclasses

import numpy as np
import pytest

from seriate.config import load_config
from seriate.errors import ConfigError, SeriateError
from seriate.model.config import WeightsConfig
from seriate.model.errors import InfeasibleWeightsError
from seriate.model.units import F
from seriate.model.weights import CONSTRAINTS, constraint_rows, solve_weights, stimulus

KAPPA = 2.0  # model.attention.skin_contrast default


@pytest.fixture(scope="module")
def w():
    return solve_weights(WeightsConfig(), KAPPA)


def saliency(w, kind, d_colour, d_motion, gazed):
    """V^SA of eq. 4 for one stimulus case, from the solved weights."""
    return float(F(stimulus(kind, d_colour, d_motion, gazed, KAPPA) @ w.vector))


def test_weights_are_reported_with_positive_margins(w):
    assert set(w.margins) == set(CONSTRAINTS)
    assert all(m > 1e-3 for m in w.margins.values())
    assert 0 <= w.w_colour <= 4 and 0 <= w.w_motion <= 4 and 0 <= w.w_T <= 4
    text = w.report()
    assert "w_T" in text and all(c in text for c in CONSTRAINTS)


def test_each_constraint_holds_on_a_finer_grid(w):
    """The weights come from a 3-point grid; every constraint also holds on a 7-point grid (the
    worst cases of these monotone inequalities sit at the ends of the ranges)."""
    fine = constraint_rows(dataclasses.replace(WeightsConfig(), grid_points=7), KAPPA)
    for name, rows in fine.items():
        assert np.min(rows @ w.vector) > 0, name


def test_the_six_constraints_on_saliency_values(w):
    c = WeightsConfig()
    colours = (c.colour_lo, (c.colour_lo + c.colour_hi) / 2, c.colour_hi)
    static, slow, fast = (0.0, c.static_hi), (c.slow_lo, c.slow_hi), (c.fast_lo, c.fast_hi)
    for d1 in colours:
        for d2 in colours:
            for s1 in static:
                for s2 in static:
                    # 1 skin colour preference: a static hand beats any static cup
                    assert saliency(w, "hand", d1, s1, 0) > saliency(w, "cup", d2, s2, 0)
                    # 5 gaze vs skin: a gazed static cup beats a static hand outside the focus
                    assert saliency(w, "cup", d1, s1, 1) > saliency(w, "hand", d2, s2, 0)
                for m in slow + fast:
                    # 2 moving stimuli beat static ones, hands included
                    for ka in ("cup", "hand"):
                        for kb in ("cup", "hand"):
                            assert saliency(w, ka, d1, m, 0) > saliency(w, kb, d2, s1, 0)
                    # 4 gaze vs moving objects: a gazed static cup beats a moving cup outside it
                    assert saliency(w, "cup", d1, s1, 1) > saliency(w, "cup", d2, m, 0)
            for m in slow + fast:
                # 3 a hand beats a cup moving at a comparable speed...
                assert saliency(w, "hand", d1, m, 0) > saliency(w, "cup", d2, m, 0)
                # 6 ...and a cup moving in the gazed focus beats a hand moving at its speed
                assert saliency(w, "cup", d1, m, 1) > saliency(w, "hand", d2, m, 0)
            for f in fast:
                for s in slow:
                    # 3 a fast cup beats a slower hand
                    assert saliency(w, "cup", d1, f, 0) > saliency(w, "hand", d2, s, 0)
                for s in static:
                    # 6 a fast (acting) hand beats a gazed static cup
                    assert saliency(w, "hand", d1, f, 0) > saliency(w, "cup", d2, s, 1)


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_solvers_agree(w, solver):
    other = solve_weights(WeightsConfig(solver=solver), KAPPA)
    assert other.vector == pytest.approx(w.vector, abs=2e-3)


def test_infeasible_grid_fails_with_a_clear_message():
    bad = WeightsConfig(slow_lo=0.2, slow_hi=0.5, fast_lo=0.5, fast_hi=0.9)
    with pytest.raises(InfeasibleWeightsError) as err:
        solve_weights(bad, KAPPA)
    assert isinstance(err.value, SeriateError)
    assert "constraint" in str(err.value) and "model.weights" in str(err.value)


def test_grid_ranges_must_be_ordered():
    with pytest.raises(ConfigError, match="colour_lo"):
        solve_weights(WeightsConfig(colour_lo=0.7, colour_hi=0.6), KAPPA)
    with pytest.raises(ConfigError, match="slow_hi"):
        load_config(overrides={"model.weights.slow_hi": 0.6})
