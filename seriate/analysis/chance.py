"""Each criterion against chance: how often a choice fits it when any possible choice is made.

A criterion's share alone means little: in a tight layout most choices are contiguous whatever
the child does. For one combining act, the *chance* of a criterion is the share of the choices
possible in that same world state (the same hand, from the same start) that fit it: every
(moved structure, recipient) pair of distinct structures standing on the table (a structure is
named by its outer cup and moves with what is in it). Over many acts,

    lift = (acts that fit the criterion) / (sum of the acts' chances),

the observed count over the count expected if each choice were drawn at random among the possible
ones; > 1: the criterion drives the choice. :func:`lift` gives it with a 95 % confidence interval
from a bootstrap over episodes (the acts of one episode are not independent).

Functions the experiment and sweep tables call:
- ``choice_chance(before, act, hand, hand_xy, left_sign, midline_y)`` -> {criterion: share};
- ``with_criteria`` (``criteria.py``) fills both ``act.criteria`` and ``act.chance``;
- ``summarise`` (``summary.py``) sums ``chance_<criterion>`` per episode (``EpisodeCounts.chance``;
  ``as_row(with_chance=True)`` adds the columns);
- ``lift(rows)`` over per-episode rows ({criterion: fits, "chance_<criterion>": sum}) ->
  {criterion: :class:`Lift`}; ``lift_of_acts(episodes)`` over lists of acts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

import numpy as np

from .acts import PAIRING, POT, SUBASSEMBLY, CombiningAct
from .criteria import CONTIGUITY, PROXIMITY, SIZE, choice_criteria

CRITERIA = (PROXIMITY, CONTIGUITY, SIZE)


def possible_choices(before) -> list[CombiningAct]:
    """Every combining act possible in world state ``before``: a structure standing on the table
    (its outer cup with what is in or on it) into or onto another."""
    roots = [c for c in before.cups if before.parent.get(c) is None]
    out = []
    for o in roots:
        unit = (o, *before.descendants(o))
        for r in roots:
            if r == o:
                continue
            tree = (r, *before.descendants(r))
            method = SUBASSEMBLY if len(unit) >= 2 else (POT if len(tree) >= 2 else PAIRING)
            out.append(CombiningAct(method, unit, r, "inside", tree))
    return out


def choice_chance(before, act: CombiningAct, hand: str, hand_xy, left_sign: float,
                  midline_y: float = 0.0) -> dict[str, float]:
    """The share of the choices possible in ``before`` that fit each criterion (the act's hand,
    from where it started). The recipient of a possible choice is its structure's outer cup (the
    size criterion then asks whether the structure's outer cup is the next size up)."""
    options = possible_choices(before)
    if not options:
        return {c: float("nan") for c in CRITERIA}
    fits = np.array([[bool(v) for v in choice_criteria(before, o, hand, hand_xy, left_sign, midline_y)
                      .as_dict().values()] for o in options], float)
    return {c: float(fits[:, k].mean()) for k, c in enumerate(CRITERIA)}


@dataclass(frozen=True)
class Lift:
    """Observed / chance of one criterion over many acts, with its confidence interval."""

    criterion: str
    acts: int
    observed: float  # share of the acts that fit the criterion
    chance: float  # mean chance share over the same acts
    lift: float  # observed / chance
    lo: float  # confidence interval of the lift
    hi: float

    def as_dict(self) -> dict[str, float]:
        return {"criterion": self.criterion, "acts": self.acts, "observed": self.observed,
                "chance": self.chance, "lift": self.lift, "lift_lo": self.lo, "lift_hi": self.hi}


def lift(rows: Sequence[Mapping], n_boot: int = 2000, level: float = 0.95, seed: int = 0) -> dict[str, Lift]:
    """Lift per criterion over per-episode rows, each with ``acts``, the count of acts fitting
    each criterion (key: the criterion) and the sum of their chances (``chance_<criterion>``);
    the interval is a percentile bootstrap over the episodes (``n_boot`` resamples)."""
    rows = [r for r in rows if int(r.get("acts", 0) or 0) > 0]
    rng = np.random.default_rng(seed)
    out: dict[str, Lift] = {}
    n_acts = np.array([float(r["acts"]) for r in rows])
    for c in CRITERIA:
        obs = np.array([float(r.get(c, 0) or 0) for r in rows])
        ch = np.array([float(r.get(f"chance_{c}", np.nan)) for r in rows])
        ok = np.isfinite(ch)
        obs, ch, n = obs[ok], ch[ok], n_acts[ok]
        if n.sum() == 0 or ch.sum() <= 0:
            out[c] = Lift(c, int(n.sum()), float("nan"), float("nan"), float("nan"), float("nan"), float("nan"))
            continue
        value = float(obs.sum() / ch.sum())
        idx = rng.integers(0, len(n), size=(n_boot, len(n)))
        den = ch[idx].sum(axis=1)
        boots = np.divide(obs[idx].sum(axis=1), den, out=np.full(n_boot, np.nan), where=den > 0)
        a = (1.0 - level) / 2.0
        lo, hi = np.nanquantile(boots, [a, 1.0 - a])
        out[c] = Lift(c, int(n.sum()), float(obs.sum() / n.sum()), float(ch.sum() / n.sum()), value,
                      float(lo), float(hi))
    return out


def episode_row(acts: Iterable[CombiningAct]) -> dict[str, float]:
    """One episode's acts as a row for :func:`lift` (acts with ``criteria`` and ``chance``)."""
    acts = list(acts)
    row: dict[str, float] = {"acts": len(acts)}
    for c in CRITERIA:
        row[c] = sum(int(bool(a.criteria.get(c, False))) for a in acts)
        row[f"chance_{c}"] = sum(float(a.chance.get(c, np.nan)) for a in acts)
    return row


def lift_of_acts(episodes: Iterable[Iterable[CombiningAct]], **kw) -> dict[str, Lift]:
    """:func:`lift` over episodes given as lists of acts."""
    return lift([episode_row(e) for e in episodes], **kw)


__all__ = ["Lift", "choice_chance", "episode_row", "lift", "lift_of_acts", "possible_choices"]
