"""``seriate instruct --child FILE "look at ..." | "put ... in ..."``: words steer the child.

``"look at the small red cup"``: words steer the child's attention.

In a new layout (``--seed``), with no demonstration, the child with its learned words
(``--child``, grown by ``seriate demo --child FILE`` over narrated demonstrations) hears the
sentence and attends: its word units' response on the cups gives the linguistic top-down cue
V^T_word of eqs. 4-5 (docs/speech.md, seriate/speech/instruction.py). It prints which cup it
attended and when, and writes Figure 3 for it (``fig3_attention.png``) and ``instruct.json`` into
``--out``. The speaker gives no gaze cue (the words alone; the caretaker's resting gaze is not
followed). Bad input (an empty sentence, no word the child knows, a cup not on the table, a
missing child file) is one line, exit 2, and nothing runs.

``"put the small red cup in the big blue cup"``: words steer imitation. In a new layout in the
child's reach, without a demonstration, the child looks at its cups and hears the sentence; the
words it knows bind the moved cup and the recipient (``seriate/speech/goal.py``), which become
one target state given to multiple constraint satisfaction, and the child acts with its arm as
after a demonstration (``episode.imitate``: perception, retrieval, the QP controller, the
physics). Judged from the world state: is the cup the sentence names (by the grammar, never
given to the child) inside the recipient it names? Bad input besides the look's: a put sentence
of another form, "put" or "in" never heard, both phrases naming one cup (before any scene is
built); a phrase the child cannot bind to one cup, or both binding the same cup (after it has
looked, before it acts): one line, exit 2, no cup touched and nothing written.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HELP = ("the child hears a sentence in a new layout: attends the cup it names (\"look at ...\") or puts "
        "one cup in another (\"put ... in ...\"); needs --child FILE")
RESULT_FILE = "instruct.json"
ONSET_AFTER_READY = 1.0  # [s] the sentence starts this long after the child sits still at its cups
SECONDS = 7.0  # [s] of the static table the child watches (the sentence starts at 1 s)
MODEL = "mcs"  # the retrieval model the goal from words is given to (multiple constraint satisfaction)


def add_arguments(parser) -> None:
    parser.add_argument("sentence", help='what the child hears, e.g. "look at the small red cup" or '
                                         '"put the small red cup in the big blue cup"')
    parser.add_argument("--child", required=True, metavar="FILE",
                        help="the child's learned words (seriate demo --child FILE)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the new random layout (default 0)")
    parser.add_argument("--cups", type=int, default=None, metavar="N", help="number of cups, 2..8 (default 5)")
    parser.add_argument("--source", default="ground_truth", choices=("camera", "ground_truth"),
                        help="the child's frames (default ground_truth)")
    parser.add_argument("--config", default=None, metavar="FILE", help="TOML configuration file")
    parser.add_argument("--out", default=None, metavar="DIR", help="output folder (default: none written)")


def instruction_config(config=None, seed=None, cups=None, source="ground_truth"):
    """The configuration of an instruction: a random layout, the speaker's gaze not followed."""
    from ..config import load_config

    return load_config(config, {"world.n_cups": cups, "world.seed": seed, "world.layout": "random",
                                "camera.source": source, "model.attention.caretaker_gaze": False})


def instruct(cfg, learner, sentence: str, seed: int, seconds: float = SECONDS):
    """(Attended, table, target): the child in a new layout from ``seed`` hearing ``sentence``;
    ``target`` the cup the sentence names by the grammar (None if none or several)."""
    from ..speech.instruction import attend, check_sentence, named_cup, sentence_words, static_frames, table_of
    from ..words.config import WordsConfig

    words = sentence_words(sentence)
    check_sentence(words, learner.words, table_of(cfg.world.n_cups))  # bad input: before anything runs
    frames, table = static_frames(cfg, seed, seconds)
    att = attend(frames, learner, words, cfg.model, learner.cfg if learner.cfg else WordsConfig(), cfg.speech.known)
    return att, table, named_cup(words, table)


@dataclass
class PutResult:
    """What the child did with a put sentence."""

    words: tuple[str, ...]
    goal: object  # retrieval.Goal: the target state formed from the words
    moved: object  # speech.goal.Binding of the moved phrase
    into: object  # speech.goal.Binding of the recipient phrase
    attended: object  # speech.instruction.Attended: its attention while it heard the sentence
    episode: object  # episode.EpisodeResult of the imitation
    named: tuple  # (moved cup, recipient) the sentence names by the grammar (None: not one cup)

    @property
    def goal_named(self) -> bool | None:
        """Did the words bind the cups the sentence names?"""
        if None in self.named:
            return None
        return (self.moved.cup, self.into.cup) == tuple(self.named)

    @property
    def built(self) -> bool | None:
        """Does the world show the named moved cup directly inside the named recipient?"""
        final = self.episode.final
        if None in self.named or final is None:
            return None
        a, b = self.named
        return final.parent.get(a) == b and final.relation.get(a) == "inside"


def listen_seconds(words, words_cfg) -> float:
    """[s] the child sits still hearing a sentence: the onset, its words and the choice window."""
    from ..speech.instruction import LOOK_AFTER, ONSET

    return ONSET + len(words) * words_cfg.word_duration + LOOK_AFTER


def instruct_put(cfg, learner, sentence: str, seed: int, timings=None) -> PutResult:
    """The child in a new layout from ``seed`` hears the put ``sentence``, forms its goal from the
    words it knows and acts (InstructionError for bad input, raised before the arm moves)."""
    import copy

    from ..episode import Timings, imitate
    from ..imitation.learning import Learned
    from ..imitation.perception import SignatureMemory
    from ..model.structure import LearnedStructure
    from ..speech.goal import check_put, form_goal
    from ..speech.instruction import InstructionError, attend, named_cup, reach_frames, sentence_words, table_of
    from ..words.config import WordsConfig
    from ..words.perception import saliency_weights

    words = sentence_words(sentence)
    table = table_of(cfg.world.n_cups)
    moved, into = check_put(words, learner.words, table)  # bad input: before anything runs
    wcfg = learner.cfg if learner.cfg else WordsConfig()
    frames, table = reach_frames(cfg, seed, listen_seconds(words, wcfg))
    if not frames:
        raise InstructionError("the child saw nothing (no frames)")
    memory = SignatureMemory(frames[0].object_ids, frames[0].kinds)  # each cup as the child saw it
    for f in frames:
        memory.add(f)
    cups = memory.cups()
    ids = list(memory.object_ids)
    V_E = memory.mean()[[ids.index(c) for c in cups]].reshape(len(cups), 3, 3)  # colour, size, shape units
    att = attend(frames, copy.deepcopy(learner), words, cfg.model, wcfg, cfg.speech.known,
                 onset=float(frames[0].t) + ONSET_AFTER_READY)
    goal, a, b = form_goal(learner, moved, into, cups, V_E, cfg.speech.known, float(frames[-1].t))
    n = len(ids)
    structure = LearnedStructure(tuple(ids), [], np.zeros(0, bool), np.zeros((0, n), bool), np.zeros(0),
                                 np.zeros((0, 3)), np.zeros((0, 0)), np.zeros(0), saliency_weights(cfg.model),
                                 att.trace)
    learned = Learned(structure, memory, [goal], len(frames))
    res = imitate(cfg, learned, MODEL, seed, None, True, timings or Timings())
    return PutResult(words, goal, a, b, att, res, (named_cup(moved, table), named_cup(into, table)))


def run(args) -> int:
    from ..errors import SeriateError
    from ..speech.instruction import LOOK_AFTER
    from ..words.config import WordsConfig
    from ..words.learner import WordLearner

    if not Path(args.child).exists():
        raise SeriateError(f"--child {args.child}: no such child file (grow one with seriate demo --child FILE)")
    learner = WordLearner.load(args.child, WordsConfig())
    folder = None
    if args.out:
        from ..outpath import output_folder

        folder = output_folder(args.out, "output folder")
    cfg = instruction_config(args.config, args.seed, args.cups, args.source)
    seed = cfg.world.seed
    from ..speech.goal import is_put
    from ..speech.instruction import sentence_words

    if is_put(sentence_words(args.sentence)):
        return run_put(cfg, learner, args.sentence, seed, folder)
    att, table, target = instruct(cfg, learner, args.sentence, seed)
    (a, b), = att.heard
    print(f'the child hears "{" ".join(att.words)}" from {a:.1f} s to {b:.1f} s ({cfg.world.n_cups} cups, '
          f"new layout, seed {seed})")
    if att.choice is None:
        print("the child attended no cup")
    else:
        print(f"the child attended {att.choice} ({next(c.colour for c in table if c.name == att.choice)}): "
              f"first at {att.first:.2f} s, {att.dwell[att.choice]:.2f} s in the focus until {b + LOOK_AFTER:.1f} s")
    print("  time in the focus: " + ", ".join(f"{o} {d:.2f} s" for o, d in sorted(att.dwell.items())))
    if target is not None:
        print(f"the sentence names {target}: {'attended' if att.choice == target else 'NOT attended'}")
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
        files = [RESULT_FILE]
        try:
            from ..model.figures import attention_figure

            title = (f'Figure 3: the child hears "{" ".join(att.words)}" and attends {att.choice}'
                     f" (word cue dashed, words heard shaded)")
            from ..model.figures import competitors

            named = [att.object_ids.index(o) for o in (att.choice, target) if o]
            objs = list(dict.fromkeys(named + competitors(att.structure, 3)))[:4]
            attention_figure(att.structure, folder / "fig3_attention.png", objects=objs, title=title)
            files.append("fig3_attention.png")
        except SeriateError as exc:
            print(f"figure 3: not drawn ({exc})")
        (folder / RESULT_FILE).write_text(json.dumps({
            "sentence": list(att.words), "seed": seed, "n_cups": cfg.world.n_cups, "heard": [a, b],
            "choice": att.choice, "first": att.first, "dwell": att.dwell, "target": target,
            "correct": (att.choice == target) if target else None, "files": files,
        }, indent=1) + "\n")
        print(f"output folder: {folder}")
    return 0


def _colour(table, cup) -> str:
    return next((c.colour for c in table if c.name == cup), "?")


def run_put(cfg, learner, sentence: str, seed: int, folder) -> int:
    """``seriate instruct "put ... in ..."``: print and write what the child did."""
    from ..errors import SeriateError
    from ..speech.instruction import table_of

    r = instruct_put(cfg, learner, sentence, seed)
    table, ep, g = table_of(cfg.world.n_cups), r.episode, r.goal
    print(f'the child hears "{" ".join(r.words)}" ({cfg.world.n_cups} cups in its reach, new layout, seed {seed}, '
          f"no demonstration)")
    print(f"the goal it formed: {g.top} ({_colour(table, g.top)}) in {g.into} ({_colour(table, g.into)})")
    for role, bnd in (("moved cup", r.moved), ("recipient", r.into)):
        print(f'  {role} "{" ".join(bnd.phrase)}": {bnd.text()}')
    print(f"what it did: {ep.actions_text() or 'nothing'}" + (f" ({ep.error})" if ep.error else ""))
    print(f"the world shows: {ep.structure_text()}")
    a, b = r.named
    if r.built is None:
        print("the sentence names no single pair of cups on this table: not judged")
    else:
        print(f"the sentence names {a} in {b}: goal {'bound to them' if r.goal_named else 'NOT bound to them'}, "
              f"world {'shows the pair' if r.built else 'does NOT show the pair'}")
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
        files = [RESULT_FILE]
        try:
            from ..imitation.figures import timeline_figure
            from ..model.figures import attention_figure

            named = [r.attended.object_ids.index(o) for o in dict.fromkeys((g.top, g.into))]
            title = f'Figure 3: the child hears "{" ".join(r.words)}" (word cue dashed, words heard shaded)'
            attention_figure(r.attended.structure, folder / "fig3_attention.png", objects=named, title=title)
            files.append("fig3_attention.png")
            if ep.retrieval_log:
                timeline_figure(ep.retrieval_log, [g], folder / "fig5_timeline.png",
                                f"{MODEL}, goal from words: {ep.actions_text()}")
                files.append("fig5_timeline.png")
        except SeriateError as exc:
            print(f"figures: not drawn ({exc})")
        (folder / RESULT_FILE).write_text(json.dumps({
            "sentence": list(r.words), "seed": seed, "n_cups": cfg.world.n_cups, "model": MODEL,
            "goal": {"moved": g.top, "recipient": g.into, "described": g.describe()},
            "bindings": {"moved": r.moved.to_dict(), "recipient": r.into.to_dict()},
            "named": {"moved": a, "recipient": b}, "goal_named": r.goal_named,
            "actions": ep.actions_text(),
            "commands": [{"t": round(c.t, 3), "words": c.words(), "ok": ok} for c, ok, _ in ep.commands],
            "structure": ep.structure_text(), "built": r.built, "error": ep.error,
            "final_state": ep.final.to_dict() if ep.final is not None else None,
            "imitation_time": round(ep.imitation_time, 3), "files": files,
        }, indent=1) + "\n")
        print(f"output folder: {folder}")
    return 0
