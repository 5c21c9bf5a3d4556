"""The child hears an instruction and attends (issue 16: words steer attention).

``seriate instruct --child FILE "look at the small red cup"``: in a new layout, with no
demonstration and no gaze from the speaker, the child's word learner hears the sentence
(``words.word_duration`` per word form, from ``onset``); at each tick the active word units'
response on the objects in view (``WordLearner.response``: OR association plus feature match) gives
the linguistic top-down cue V^T_word (``model.attention.word_cue``), weighted by w_word in eq. 4,
and the model's attention (eqs. 3-9) does the rest: the named cup wins the focus when the words
set it apart, against the skin of the hands at rest (constraint 8) and the other cups. Nothing
is learned while it listens.

The cup it *attended* is the cup its focus dwelt on longest while it heard the sentence and for
``after`` seconds after its last word (the choice of the Yu & Smith test, docs/words.md).

What the command checks before anything runs (bad input, one line, exit 2): an empty sentence; a
sentence of which the child knows no word form; a colour or size the sentence names that no cup
on the table has (read from the table: the cups' colours and sizes relative to the others, the
grammar of :mod:`seriate.speech.grammar`), e.g. "the cyan cup" with five cups, or "the big red
cup" when the red cup is the smallest.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import SeriateError
from .grammar import CupView, size_word

LOOK_AFTER = 2.0  # [s] the choice window runs this long past the sentence's last word
ONSET = 1.0  # [s] the sentence starts after the child has looked at the table this long


class InstructionError(SeriateError):
    """A sentence the child cannot follow on this table (one line, exit 2)."""


def sentence_words(sentence: str) -> tuple[str, ...]:
    """The word forms of a sentence: lower case, letters only."""
    return tuple(re.findall(r"[a-z]+", sentence.lower()))


def check_sentence(words: tuple[str, ...], known: list[str], table: list[CupView]) -> list[str]:
    """The words the child knows; raises :class:`InstructionError` for bad input."""
    if not words:
        raise InstructionError("the sentence is empty: say what to look at, e.g. \"look at the small red cup\"")
    heard = [w for w in words if w in known]
    if not heard:
        raise InstructionError(f"the child knows none of the words of \"{' '.join(words)}\" "
                               f"(it knows {len(known)} word forms: {', '.join(sorted(known)[:12])}"
                               f"{', ...' if len(known) > 12 else ''})")
    check_phrase(words, table)
    return heard


def check_phrase(words: tuple[str, ...], table: list[CupView]) -> None:
    """Raises :class:`InstructionError` when the colour or size-colour pair a phrase names fits no
    cup on the table (read from the table by the grammar, never given to the child)."""
    from ..robots.cups import CUP_COLOURS

    colours = {name for name, _ in CUP_COLOURS}
    named_colours = [w for w in words if w in colours]
    on_table = {c.colour: c for c in table}
    for w in named_colours:
        if w not in on_table:
            raise InstructionError(f"there is no {w} cup on the table (its cups: "
                                   f"{', '.join(c.colour for c in sorted(table, key=lambda c: c.index))})")
    sizes = [w for w in words if w in ("small", "big")]
    if sizes:
        fits = [c for c in table if (not named_colours or c.colour in named_colours)
                and all(size_word(c, table) == s for s in sizes)]
        if not fits:
            what = " ".join(sizes + named_colours)
            raise InstructionError(f"there is no {what} cup on the table"
                                   + (f" (the {named_colours[0]} cup is {size_word(on_table[named_colours[0]], table) or 'neither small nor big'})"
                                      if named_colours else ""))


def named_cup(words: tuple[str, ...], table: list[CupView]) -> str | None:
    """The cup the sentence names on this table by the grammar's colour and size words (for
    judging the child's choice, never given to the child), or None if it names none or several."""
    from ..robots.cups import CUP_COLOURS

    colours = {name for name, _ in CUP_COLOURS}
    fits = [c for c in table
            if all(c.colour == w for w in words if w in colours)
            and all(size_word(c, table) == w for w in words if w in ("small", "big"))]
    if not any(w in colours or w in ("small", "big") for w in words) or len(fits) != 1:
        return None
    return fits[0].name


@dataclass
class Attended:
    """What the child attended while it heard the sentence."""

    words: tuple[str, ...]
    heard: tuple[tuple[float, float], ...]  # [s] (start, end) of the sentence
    object_ids: tuple[str, ...]
    choice: str | None  # the cup its focus dwelt on longest in the choice window
    first: float  # [s] when the focus first landed on the choice in the window (nan: never)
    dwell: dict[str, float]  # [s] each cup's time in the focus in the window
    trace: dict = field(default_factory=dict)  # t, V_SA_O, V_I, V_T, V_T_word (Figure 3)

    @property
    def structure(self):
        """Duck-typed for ``model.figures.attention_figure`` (object_ids, trace)."""
        import types

        return types.SimpleNamespace(object_ids=list(self.object_ids), trace=self.trace)


def attend(frames, learner, words: tuple[str, ...], model_cfg, words_cfg, known_scale: float,
           onset: float = ONSET, after: float = LOOK_AFTER) -> Attended:
    """Run the child's attention over ``frames`` (a static table) hearing ``words`` from ``onset``.

    ``learner`` (a ``words.WordLearner``) only listens: its word units follow eq. 14's form, its
    associations do not change. Each word's pull is its response times its selectivity
    (:func:`seriate.words.child.word_weights`)."""
    from ..model.attention import Attention, word_cue
    from ..words.config import memory_tau
    from ..words.perception import saliency_weights, word_units_of

    from ..words.child import WordClock, heard_response, listen_step, word_weights

    heard = [(onset + k * words_cfg.word_duration, w) for k, w in enumerate(words) if w in learner.words]
    weight = word_weights(learner)  # the learner only listens: its weights stay as they are
    end = onset + len(words) * words_cfg.word_duration
    window = (onset, end + after)
    att = columns = None
    trace = {k: [] for k in ("t", "V_SA_O", "V_I", "V_T", "V_T_word")}
    clock = WordClock(learner, heard)
    for frame in frames:
        if att is None:
            att = Attention(model_cfg.attention, saliency_weights(model_cfg), len(frame.object_ids))
            columns = learner.add_objects(frame.object_ids)
            # the words that pull are the cups' names in the child's own lexicon (one per cup, the word
            # it would say for it: describer.cup_names, as the put instruction reads a phrase)
            from .describer import FRAME_WORDS, cup_names

            cups = [o for o, k in zip(frame.object_ids, frame.kinds) if k == "cup"]
            V_E = word_units_of(frame.units)[[frame.object_ids.index(c) for c in cups]]
            names = cup_names(learner, cups, V_E, known_scale, exclude=FRAME_WORDS)
            weight = weight * np.isin(learner.words, list(names.values()))
        t = float(frame.t)
        dt = clock.tick(t)
        n = len(frame.object_ids)
        listen_step(learner, t, dt, memory_tau(model_cfg, words_cfg, dt) if dt > 0 else 1.0, n, columns)
        cue = None
        if learner.V.size and learner.V.max() > 0:
            R = heard_response(learner, word_units_of(frame.units), columns, weight)
            R = np.where(np.asarray(frame.visible, bool), R, np.nan)
            cue = word_cue(R, known_scale)
        s = att.step(frame, word=cue)
        trace["t"].append(t)
        trace["V_SA_O"].append(s.V_SA_O)
        trace["V_I"].append(s.V_I)
        trace["V_T"].append(s.V_T)
        trace["V_T_word"].append(s.V_T_word if s.V_T_word is not None else np.zeros(n))
    if att is None:
        raise InstructionError("the child saw nothing (no frames)")
    tr = {k: np.array(v) for k, v in trace.items()}
    tr["heard"] = [(onset, end)]
    ids, kinds = tuple(frame.object_ids), tuple(frame.kinds)  # the last frame's (a static table)
    t = tr["t"]
    in_window = (t >= window[0]) & (t <= window[1])
    dts = np.diff(t, append=t[-1] + (t[-1] - t[-2] if len(t) > 1 else 0.0))
    dwell = {}
    for i, o in enumerate(ids):
        if kinds[i] != "cup":
            continue
        dwell[o] = float(np.sum(dts[in_window] * tr["V_SA_O"][in_window, i]))
    choice = max(dwell, key=lambda o: dwell[o]) if dwell and max(dwell.values()) > 0 else None
    first = float("nan")
    if choice is not None:
        hit = np.flatnonzero(in_window & (tr["V_SA_O"][:, ids.index(choice)] > 0))
        first = float(t[hit[0]]) if hit.size else float("nan")
    return Attended(words, ((onset, end),), ids, choice, first, dwell, tr)


def table_of(n_cups: int) -> list[CupView]:
    """The table of a world of ``n_cups`` cups (cup0 .. cup<n-1>) as the grammar sees it."""
    from ..robots.cups import cup_spec

    return [CupView(s.name, s.colour, s.index) for s in map(cup_spec, range(n_cups))]


def table_views(scene) -> list[CupView]:
    """The cups on the table as the grammar sees them."""
    return [CupView(c.name, c.spec.colour, c.index) for c in scene.cups]


def static_frames(cfg, seed: int, seconds: float):
    """(frames, table) of a new layout from ``seed``: the cups at rest, nobody moving, seen
    through the child's source (``cfg.camera.source``) for ``seconds``."""
    import dataclasses

    from ..vision import source_from_scene
    from ..world.scene import build_scene

    scene = build_scene(dataclasses.replace(cfg.world, seed=seed))
    try:
        source = source_from_scene(scene, cfg.camera, scene.dt)
        table = table_views(scene)
        frames = []
        while scene.time < seconds:
            scene.step()
            f = source.poll(scene.time)
            if f is not None:
                frames.append(f)
    finally:
        scene.close()
    return frames, table


def reach_frames(cfg, seed: int, seconds: float):
    """(frames, table) of a new layout from ``seed`` in the child's reach, as ``episode.imitate``
    builds it (``imitation.layout.child_layout`` without a demonstration: a random array in the
    child's area): the child turns its eyes to its cups and raises its hands to the ready pose as
    it does before imitating, then sits still for ``seconds``; the frames are those of its
    source (``cfg.camera.source``) while it sits still. No cup is touched."""
    import dataclasses

    from ..episode import SETTLE_TIME, sections
    from ..imitation.act import Executor
    from ..imitation.layout import child_layout
    from ..vision import source_from_scene
    from ..world.scene import build_scene

    _rcfg, icfg = sections(cfg)
    world = dataclasses.replace(cfg.world, seed=seed, motor_gain=icfg.motor_gain)
    xy = child_layout(world, icfg, None, True, seed)
    scene = build_scene(world, cup_positions=xy)
    frames, keep = [], [False]
    try:
        source = source_from_scene(scene, cfg.camera, scene.dt)
        table = table_views(scene)

        def on_step(sc) -> None:
            f = source.poll(sc.time)
            if f is not None and keep[0]:
                frames.append(f)

        executor = Executor(scene, icfg, cfg.control, [on_step])
        area = xy.mean(axis=0)
        executor.look_at(np.array([area[0], area[1], scene.table_top_z]))
        executor.ready()
        executor.servo.hold(SETTLE_TIME)
        keep[0] = True
        executor.servo.hold(seconds)
    finally:
        scene.close()
    return frames, table
