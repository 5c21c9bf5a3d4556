"""``seriate instruct --child FILE "look at the small red cup"``: words steer the child's attention.

In a new layout (``--seed``), with no demonstration, the child with its learned words
(``--child``, grown by ``seriate demo --child FILE`` over narrated demonstrations) hears the
sentence and attends: its word units' response on the cups gives the linguistic top-down cue
V^T_word of eqs. 4-5 (docs/speech.md, seriate/speech/instruction.py). It prints which cup it
attended and when, and writes Figure 3 for it (``fig3_attention.png``) and ``instruct.json`` into
``--out``. The speaker gives no gaze cue (the words alone; the caretaker's resting gaze is not
followed). Bad input (an empty sentence, no word the child knows, a cup not on the table, a
missing child file) is one line, exit 2, and nothing runs.
"""

from __future__ import annotations

import json
from pathlib import Path

HELP = "the child hears a sentence in a new layout and attends the cup it names (needs --child FILE)"
RESULT_FILE = "instruct.json"
SECONDS = 7.0  # [s] of the static table the child watches (the sentence starts at 1 s)


def add_arguments(parser) -> None:
    parser.add_argument("sentence", help='what the child hears, e.g. "look at the small red cup"')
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
