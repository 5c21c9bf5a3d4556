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
given to the child) inside the recipient it names? ``"put the red cup and the green cup in the
blue cup"`` (a conjunction, the caretaker's pot sentence): one target state per named cup, each
inside the recipient's structure, ordered by MCS's internal simulation; judged as the
demonstration's pot is, each named cup inside the recipient directly or inside a cup inside it.
``--then "put the cup with the red cup in it in the blue cup"``: more put sentences heard in order
on the same table; a relative clause's unit is the one the goals before it build
(``speech.goal.form_sequence_goals``); every goal is acted on in one imitation, each sentence
judged from the one final world.
Bad input besides the look's: a put sentence of another form (a relative clause too: a new
table has no unit of nested cups), "put", "in" or (a conjunction) "and" never heard, two
phrases naming one cup (before any scene is built); a phrase the child cannot bind to one
cup, or two binding the same cup (after it has looked, before it acts): one line, exit 2, no
cup touched and nothing written.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HELP = ("the child hears a sentence in a new layout: attends the cup it names (\"look at ...\") or puts "
        "cups in another (\"put ... [and ...] in ...\", --then for more sentences); needs --child FILE")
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
    parser.add_argument("--then", action="append", default=[], metavar="SENTENCE",
                        help='a put sentence heard after the ones before it, on the same table (repeatable), '
                             'e.g. --then "put the cup with the red cup in it in the blue cup"')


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
    """What the child did with a put sentence (one moved phrase, or several: a conjunction)."""

    words: tuple[str, ...]
    goals: list  # retrieval.Goal per moved phrase: the target states formed from the words
    moved: list  # speech.goal.Binding per moved phrase
    into: object  # speech.goal.Binding of the recipient phrase
    attended: object  # speech.instruction.Attended: its attention while it heard the sentence
    episode: object  # episode.EpisodeResult of the imitation
    named: tuple  # ((moved cups...), recipient) the sentence names by the grammar (None: not one cup)
    chains: list = None  # per moved phrase the Bindings of its unit (a relative clause: head first)
    named_units: tuple = None  # per moved phrase the cups its unit names by the grammar (outer first)

    @property
    def conjunction(self) -> bool:
        return len(self.goals) > 1

    @property
    def goal(self):
        """The one goal of a single put (the first of a conjunction's)."""
        return self.goals[0]

    @property
    def goal_named(self) -> bool | None:
        """Did the words bind the cups the sentence names?"""
        moved, into = self.named
        if None in moved or into is None:
            return None
        if self.units is not None and self.named_units is not None and tuple(self.units) != tuple(self.named_units):
            return False
        return tuple(b.cup for b in self.moved) == tuple(moved) and self.into.cup == into

    def shows(self) -> dict[str, str] | None:
        """Per cup the sentence names as moved, what the world shows of it and the named recipient:
        "directly" (its immediate container), "transitively" (inside a cup inside it), "no"."""
        final = self.episode.final
        moved, into = self.named
        if None in moved or into is None or final is None:
            return None
        out = {}
        for a in moved:
            if final.parent.get(a) == into and final.relation.get(a) == "inside":
                out[a] = "directly"
            elif final.inside(a, into):
                out[a] = "transitively"
            else:
                out[a] = "no"
        return out

    @property
    def units(self) -> list | None:
        """Per moved phrase the cups of its unit as the child bound them (outer first)."""
        return None if self.chains is None else [tuple(b.cup for b in c) for c in self.chains]

    @property
    def relative(self) -> bool:
        return any(len(u) > 1 for u in (self.named_units or ()))

    @property
    def built(self) -> bool | None:
        """Does the world show what the sentence names? A single put: the named cup directly inside
        the named recipient (the pairing's judge, ``world.demonstration.judge``). A conjunction:
        the recipient on the table and each named cup inside it, directly or inside a cup inside
        it (the pot's judge there: a pot of graded cups nests the later ones in the earlier). A
        relative clause: the unit's cups each directly inside the next, its head directly inside
        the recipient (the subassembly's judge)."""
        shows = self.shows()
        if shows is None:
            return None
        final = self.episode.final
        if self.relative:
            for chain in self.named_units:
                if None in chain or not all(final.parent.get(a) == b and final.relation.get(a) == "inside"
                                            for a, b in zip(chain[1:], chain)):
                    return False
            return all(v == "directly" for v in shows.values())
        if not self.conjunction:
            return all(v == "directly" for v in shows.values())
        return final.parent.get(self.named[1]) is None and all(v != "no" for v in shows.values())


def listen_seconds(words, words_cfg) -> float:
    """[s] the child sits still hearing a sentence: the onset, its words and the choice window."""
    from ..speech.instruction import LOOK_AFTER, ONSET

    return ONSET + len(words) * words_cfg.word_duration + LOOK_AFTER


def instruct_put(cfg, learner, sentence: str, seed: int, timings=None) -> PutResult:
    """The child in a new layout from ``seed`` hears the put ``sentence``, forms its goal from the
    words it knows and acts (InstructionError for bad input, raised before the arm moves)."""
    return instruct_puts(cfg, learner, [sentence], seed, timings)[0]


def instruct_puts(cfg, learner, sentences: list[str], seed: int, timings=None) -> list[PutResult]:
    """The child in a new layout from ``seed`` hears the put ``sentences`` in order, forms the
    goals of each from the words it knows (a relative clause's unit from the goals of the
    sentences before it), and acts on all of them, one table (InstructionError for bad input,
    raised before the arm moves). One PutResult per sentence, judged from the same final world."""
    import copy

    from ..episode import Timings, imitate
    from ..imitation.learning import Learned
    from ..imitation.perception import SignatureMemory
    from ..model.structure import LearnedStructure
    from ..speech.goal import check_put, form_sequence_goals
    from ..speech.instruction import InstructionError, attend, named_cup, reach_frames, sentence_words, table_of
    from ..words.config import WordsConfig
    from ..words.perception import saliency_weights

    said = [sentence_words(s) for s in sentences]
    table = table_of(cfg.world.n_cups)
    parsed = [check_put(w, learner.words, table, first=(k == 0)) for k, w in enumerate(said)]  # before anything
    named = _named_units(parsed, table)
    words = tuple(w for ws in said for w in ws)  # heard one after the other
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
    goals, bound = form_sequence_goals(learner, parsed, cups, V_E, cfg.speech.known, float(frames[-1].t))
    n = len(ids)
    structure = LearnedStructure(tuple(ids), [], np.zeros(0, bool), np.zeros((0, n), bool), np.zeros(0),
                                 np.zeros((0, 3)), np.zeros((0, 0)), np.zeros(0), saliency_weights(cfg.model),
                                 att.trace)
    learned = Learned(structure, memory, goals, len(frames))
    res = imitate(cfg, learned, MODEL, seed, None, True, timings or Timings())
    out, k = [], 0
    for ws, (units_b, into_b), (units_n, into_n) in zip(said, bound, named):
        mine = goals[k:k + len(units_b)]
        k += len(units_b)
        out.append(PutResult(ws, mine, [u[0] for u in units_b], into_b, att, res,
                             (tuple(u[0] for u in units_n), into_n), units_b, units_n))
    return out


def _named_units(parsed, table) -> list:
    """Per sentence ((the cups each unit names, outer first), recipient) by the grammar (for judging,
    never given to the child): a relative clause's head "the cup" is the cup the earlier sentences
    named the inner cup's recipient; None where a phrase names no single cup."""
    from ..speech.instruction import named_cup

    parent: dict = {}
    out = []
    for units, into in parsed:
        r = named_cup(into, table)
        named_units = []
        for unit in units:
            chain = [named_cup(unit[-1], table)]
            for head in reversed(unit[:-1]):
                chain.insert(0, named_cup(head, table) or parent.get(chain[0]))
            named_units.append(tuple(chain))
        for chain in named_units:
            parent[chain[0]] = r
        out.append((tuple(named_units), r))
    return out


def run(args) -> int:
    from ..errors import SeriateError
    from ..speech.instruction import LOOK_AFTER
    from ..words.learner import WordLearner

    if not Path(args.child).exists():
        raise SeriateError(f"--child {args.child}: no such child file (grow one with seriate demo --child FILE)")
    cfg = instruction_config(args.config, args.seed, args.cups, args.source)
    learner = WordLearner.load(args.child, cfg.words)  # the configuration's [words] parameters
    folder = None
    if args.out:
        from ..outpath import output_folder

        folder = output_folder(args.out, "output folder")
    seed = cfg.world.seed
    from ..speech.goal import is_put
    from ..speech.instruction import sentence_words

    if args.then and not all(is_put(sentence_words(s)) for s in [args.sentence, *args.then]):
        raise SeriateError("--then: only put sentences are heard one after another")
    if is_put(sentence_words(args.sentence)):
        return run_put(cfg, learner, [args.sentence, *args.then], seed, folder)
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


def run_put(cfg, learner, sentences: list[str], seed: int, folder) -> int:
    """``seriate instruct "put ... in ..." [--then "put ..."]``: print and write what the child did."""
    from ..errors import SeriateError
    from ..speech.instruction import table_of

    results = instruct_puts(cfg, learner, sentences, seed)
    table, r0 = table_of(cfg.world.n_cups), results[0]
    ep = r0.episode
    heard = '", then "'.join(" ".join(r.words) for r in results)
    print(f'the child hears "{heard}" ({cfg.world.n_cups} cups in its reach, new layout, seed {seed}, '
          f"no demonstration)")
    for r in results:
        if len(results) > 1:
            print(f'"{" ".join(r.words)}":')
        _print_goals(r, table)
    print(f"what it did: {ep.actions_text() or 'nothing'}" + (f" ({ep.error})" if ep.error else ""))
    print(f"the world shows: {ep.structure_text()}")
    for r in results:
        _print_judgement(r)
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
        files = [RESULT_FILE]
        gs = [g for r in results for g in r.goals]
        try:
            from ..imitation.figures import timeline_figure
            from ..model.figures import attention_figure

            named_ids = [r0.attended.object_ids.index(o) for o in dict.fromkeys([g.top for g in gs] + [gs[0].into])]
            title = f'Figure 3: the child hears "{heard}" (word cue dashed, words heard shaded)'
            attention_figure(r0.attended.structure, folder / "fig3_attention.png", objects=named_ids[:4], title=title)
            files.append("fig3_attention.png")
            if ep.retrieval_log:
                timeline_figure(ep.retrieval_log, gs, folder / "fig5_timeline.png",
                                f"{MODEL}, goal{'s' if len(gs) > 1 else ''} from words: {ep.actions_text()}")
                files.append("fig5_timeline.png")
        except SeriateError as exc:
            print(f"figures: not drawn ({exc})")
        out = {"seed": seed, "n_cups": cfg.world.n_cups, "model": MODEL}
        if len(results) == 1:
            out.update({"sentence": list(r0.words), **_sentence_json(r0)})
        else:
            out.update({"sentences": [list(r.words) for r in results],
                        "steps": [{"sentence": list(r.words), **_sentence_json(r)} for r in results],
                        "built": all(r.built for r in results)})
        out.update({
            "actions": ep.actions_text(),
            "commands": [{"t": round(c.t, 3), "words": c.words(), "ok": ok} for c, ok, _ in ep.commands],
            "structure": ep.structure_text(), "error": ep.error,
            "final_state": ep.final.to_dict() if ep.final is not None else None,
            "imitation_time": round(ep.imitation_time, 3), "files": files,
        })
        (folder / RESULT_FILE).write_text(json.dumps(out, indent=1) + "\n")
        print(f"output folder: {folder}")
    return 0


def _print_goals(r: PutResult, table) -> None:
    gs = r.goals

    def unit_text(g) -> str:
        inside = f", with {', '.join(g.unit[1:])} in it" if len(g.unit) > 1 else ""
        return f"{g.top} ({_colour(table, g.top)}{inside})"
    formed = "; ".join(f"{unit_text(g)} in {g.into} ({_colour(table, g.into)})"
                       + (f" that may hold {', '.join(g.recipient[1:])}" if len(g.recipient) > 1 else "") for g in gs)
    print(f"the goal{'s' if len(gs) > 1 else ''} it formed: {formed}")
    for k, chain in enumerate(r.chains):
        role = "moved cup" if len(r.chains) == 1 else f"moved cup {k + 1}"
        for j, bnd in enumerate(chain):
            print(f'  {role if j == 0 else "  inside it"} "{" ".join(bnd.phrase)}": {bnd.text()}')
    print(f'  recipient "{" ".join(r.into.phrase)}": {r.into.text()}')


def _print_judgement(r: PutResult) -> None:
    (moved, into), shows = r.named, r.shows()
    if r.built is None:
        print(f'"{" ".join(r.words)}" names no single cup for each phrase on this table: not judged')
    elif r.relative:
        chains = "; ".join(f"{u[0]} with {' in '.join(u[1:])} in it" for u in r.named_units)
        print(f"the sentence names {chains}, in {into}: "
              f"goal {'bound to them' if r.goal_named else 'NOT bound to them'}, "
              f"world {'shows the unit in it' if r.built else 'does NOT show the unit in it'}")
    elif len(r.goals) == 1:
        print(f"the sentence names {moved[0]} in {into}: "
              f"goal {'bound to them' if r.goal_named else 'NOT bound to them'}, "
              f"world {'shows the pair' if r.built else 'does NOT show the pair'}")
    else:
        inside = ", ".join(f"{c} {v if v != 'no' else 'NOT'} inside {into}" for c, v in shows.items())
        print(f"the sentence names {' and '.join(moved)} in {into}: goals "
              f"{'bound to them' if r.goal_named else 'NOT bound to them'}; the world: {inside}; "
              f"{'shows' if r.built else 'does NOT show'} what was asked")


def _sentence_json(r: PutResult) -> dict:
    (moved, into), g = r.named, r.goals[0]
    if len(r.goals) == 1 and not r.relative:  # the single form, as before
        out = {"goal": {"moved": g.top, "recipient": g.into, "described": g.describe()},
               "bindings": {"moved": r.moved[0].to_dict(), "recipient": r.into.to_dict()},
               "named": {"moved": moved[0], "recipient": into}}
    else:
        out = {"goals": [{"moved": x.top, "unit": list(x.unit), "recipient": x.into,
                          "recipient_structure": list(x.recipient), "described": x.describe()} for x in r.goals],
               "bindings": {"moved": [b.to_dict() for b in r.moved], "recipient": r.into.to_dict(),
                            "units": [[b.to_dict() for b in chain] for chain in r.chains]},
               "named": {"moved": list(moved), "units": [list(u) for u in r.named_units or ()], "recipient": into}}
    out.update({"goal_named": r.goal_named, "inside": r.shows(), "built": r.built})
    return out
