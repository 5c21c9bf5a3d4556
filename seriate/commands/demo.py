"""``seriate demo``: the whole episode. The caretaker demonstrates a nesting-cup strategy, the
child watches through its camera and learns, then imitates with its own arm; one run folder.

The run folder (``runs/<timestamp>/`` unless ``--out``) receives ``summary.json`` (configuration,
initial and final world state of the demonstration, its moves and outcome, and the child's part:
what it learned, what it did, the structure it built), ``demo_log.npz`` and ``events.json`` (the
demonstration), ``demo_motor_targets.json`` (the caretaker's moves as motor targets),
``motor_targets.json`` (the child's combining acts, what ``seriate run`` plays on the Robota arm),
``episode.json`` (the child's part with wall times by stage), Figures 3 and 4, the Figure 5
analogue and the child's camera animation (docs/demo_log.md); with ``--rerun`` also
``episode.rrd``, a Rerun recording of the whole episode (``seriate view RUN_FOLDER``). ``--no-imitation``: the caretaker
alone, as before the child took part (its moves are then ``motor_targets.json``). The
demonstration's files are written before the child imitates, so an imitation that fails (exit 2)
leaves them.

Exit code 0 when the demonstration's final world state shows the structure the strategy names,
1 when it does not, 2 on bad input. The child's outcome is a result, not an error: it is
printed and stored (``summary.json`` ``child.complete``).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

HELP = "the caretaker demonstrates, the child watches, learns and imitates (headless); writes a run folder"
SUMMARY_FILE = "summary.json"
MOTOR_TARGETS_FILE = "motor_targets.json"  # the child's acts (the caretaker's with --no-imitation)
DEMO_MOTOR_TARGETS_FILE = "demo_motor_targets.json"


def add_arguments(parser) -> None:
    from ..control.config import ControlConfig
    from ..imitation.config import MODELS

    parser.add_argument("--cups", type=int, default=None, metavar="N", help="number of cups, 2..8 (default 5)")
    parser.add_argument("--strategy", default=None,
                        help="seriation, pairing, pot or subassembly (default seriation)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the random layout (default 0)")
    parser.add_argument("--layout", default=None, help="random or standard (default random)")
    parser.add_argument("--model", default=None,
                        help=f"the child's retrieval model: {', '.join(MODELS)} (default mcs, the one that "
                             "completes the task)")
    parser.add_argument("--rescramble", action="store_true",
                        help="hand the cups back to the child in a new scrambled array before it imitates")
    parser.add_argument("--no-imitation", action="store_true",
                        help="the caretaker's demonstration alone (no child watching or imitating)")
    parser.add_argument("--no-speech", action="store_true",
                        help="the caretaker demonstrates in silence (default: it narrates, docs/speech.md)")
    parser.add_argument("--child", default=None, metavar="FILE",
                        help="the child's learned words: loaded before the episode if FILE exists (the words it "
                             "knows steer its attention while it watches), saved after (seriate words show --child FILE)")
    parser.add_argument("--source", default=None, choices=("camera", "ground_truth"),
                        help="the child's frames: its eye cameras (default) or the labelled ground truth")
    parser.add_argument("--solver", default=None, help=f"kinematic solver: dls or qp (default {ControlConfig().solver})")
    parser.add_argument("--config", default=None, metavar="FILE", help="TOML configuration file")
    parser.add_argument("--out", default=None, metavar="DIR", help="run folder (default runs/<timestamp>/)")
    parser.add_argument("--gui", action="store_true", help="open the PyBullet GUI (only with a display)")
    parser.add_argument("--rerun", action="store_true",
                        help="also write episode.rrd, a Rerun recording of the episode (seriate view RUN_FOLDER; "
                             "needs the viewer extra)")


def _run_folder(out: str | None) -> Path:
    if out:
        from ..outpath import output_folder

        return output_folder(out, "run folder")  # checked before the demonstration
    base = Path("runs") / time.strftime("%Y%m%d-%H%M%S")
    folder, k = base, 1
    while folder.exists():
        k += 1
        folder = base.with_name(f"{base.name}-{k}")
    return folder


def _write_json(path: Path, data) -> None:
    path.write_text(json.dumps(data, indent=1, sort_keys=False) + "\n")


def _can_draw() -> bool:
    try:
        import matplotlib  # noqa: F401
        import PIL  # noqa: F401
    except ImportError:
        return False
    return True


def run(args) -> int:
    from ..config import load_config
    from ..episode import Timings, demonstrate, describe_forest, run_episode
    from ..world.display import display_problem

    cfg = load_config(args.config, {
        "world.n_cups": args.cups, "demo.strategy": args.strategy, "world.seed": args.seed,
        "world.layout": args.layout, "control.solver": args.solver, "retrieval.model": args.model,
        "camera.source": args.source, "speech.enabled": False if getattr(args, "no_speech", False) else None,
    })
    gui = bool(args.gui)
    why = display_problem() if gui else None  # e.g. DISPLAY not set, or no X server behind it
    if why:
        print(f"seriate demo: no display ({why}); running headless")
        gui = False
    imitation = not args.no_imitation
    figures = imitation and _can_draw()
    tape = _tape(args, imitation)  # before anything runs: a missing extra is one line, exit 2
    folder = _run_folder(args.out)
    timings = Timings()
    wall0 = time.perf_counter()
    words = _load_child(args.child, cfg.words)
    watched = demonstrate(cfg, cfg.world.seed, timings, watch=imitation, keep_log=True, gui=gui, tape=tape,
                          listen=imitation, words=words)
    if args.child and watched.lexicon is not None:
        watched.lexicon.save(args.child)  # the child grows over several narrated episodes
        print(f"child's words saved to {args.child}: {len(watched.lexicon.words)} word forms")
    timings.total = timings.demonstration = time.perf_counter() - wall0
    result = watched.demo
    _write_folder(folder, cfg, watched)  # the demonstration first: a failing imitation loses nothing
    w, o = cfg.world, result.outcome
    print(f"{o.strategy} with {w.n_cups} cups ({w.layout} layout, seed {w.seed}): the caretaker did "
          f"{sum(m.ok for m in result.moves)}/{len(result.moves)} moves in {result.duration:.1f} s simulated")
    print(f"demonstration: {'matches' if o.matches else 'does NOT match'} the strategy: {o.reason}")
    print(f"caretaker's structure: {describe_forest(o.forest)}")
    _print_narration(result, watched.spoken)
    _print_word_cue(watched)
    sim = result.duration
    if imitation:
        sys.stdout.flush()
        res = run_episode(cfg, None, cfg.world.seed, rescramble=args.rescramble, keep_images=figures, gui=gui,
                          cache={"learned_seed": cfg.world.seed, "watched": watched}, timings=timings, tape=tape)
        recorded = _write_recording(folder, tape, res, watched) if tape is not None else None
        _write_folder(folder, cfg, watched, res, figures, recorded)  # after the recording: summary.json lists it
        _print_child(res, cfg)
        if recorded is not None:
            print(recorded[1])
        if not figures:
            print("figures: not drawn (they need matplotlib: pip install -e '.[plots]')")
        sim += res.imitation_time
    print(f"{sim:.1f} s simulated in {time.perf_counter() - wall0:.1f} s")
    print(f"run folder: {folder}")
    sys.stdout.flush()
    return 0 if o.matches else 1


def _load_child(path, words_cfg):
    """The child's word learner from ``--child FILE`` (None: a new child, or no --child), with
    the configuration's ``[words]`` parameters."""
    if not path:
        return None
    if not Path(path).exists():
        if not Path(path).parent.is_dir():
            from ..errors import SeriateError

            raise SeriateError(f"--child {path}: its folder {str(Path(path).parent)!r} does not exist")
        return None
    from ..words.learner import WordLearner

    return WordLearner.load(path, words_cfg)


def _tape(args, imitation: bool):
    """A ``recording.Tape`` for ``--rerun`` (None without it); refuses what cannot be recorded."""
    if not getattr(args, "rerun", False):
        return None
    from ..errors import SeriateError
    from ..recording import Tape
    from ..recording.rerun_log import require_rerun

    if not imitation:
        raise SeriateError("--rerun records the child watching and imitating: drop --no-imitation")
    t0 = time.perf_counter()
    require_rerun()
    return Tape(import_time=time.perf_counter() - t0)


def _write_recording(folder: Path, tape, res, watched) -> tuple[Path, str]:
    """Write episode.rrd; its path and the line that reports it."""
    from ..recording.rerun_log import RECORDING_FILE, write_recording

    path = write_recording(folder / RECORDING_FILE, tape, res, watched)
    return path, (f"recording: {path} ({path.stat().st_size / 1e6:.1f} MB; {tape.capture_time:.1f} s to gather, "
                  f"{tape.write_time:.1f} s to write, {tape.import_time:.1f} s to load rerun); "
                  f"open it with: seriate view {folder}")


def _write_folder(folder: Path, cfg, watched, res=None, figures: bool = False, recorded=None) -> None:
    """The demonstration's files and summary.json; with the child's episode ``res`` its files too
    (motor_targets.json then holds the child's acts)."""
    from ..episode import child_record, write_outputs
    from ..errors import SeriateError
    from ..world.demonstration import motor_targets
    from ..world.log import EVENTS_FILE, LOG_FILE

    result = watched.demo
    files = [SUMMARY_FILE, LOG_FILE, EVENTS_FILE, DEMO_MOTOR_TARGETS_FILE, MOTOR_TARGETS_FILE]
    try:
        folder.mkdir(parents=True, exist_ok=True)
        watched.log.save(folder)
        if watched.spoken:  # the narration in the word learner's format (seriate words learn --utterances)
            from ..speech.narrator import UTTERANCES_FILE, utterances_json

            _write_json(folder / UTTERANCES_FILE, utterances_json(sorted((s.utterance for s in watched.spoken),
                                                                          key=lambda u: u.t)))
            files.append(UTTERANCES_FILE)
        _write_json(folder / DEMO_MOTOR_TARGETS_FILE, motor_targets(result))
        if res is None:
            _write_json(folder / MOTOR_TARGETS_FILE, motor_targets(result))
        else:
            files += [p.name for p in write_outputs(res, folder, figures) if p.name not in files]
            if recorded is not None:  # episode.rrd (--rerun)
                files.append(recorded[0].name)
        _write_json(folder / SUMMARY_FILE, {
            "config": cfg.to_dict(),
            "initial_state": watched.initial.to_dict(),
            "final_state": result.final.to_dict(),
            "moves": [
                {"target": m.move.target, "recipient": m.move.recipient, "hand": m.move.hand, "ok": m.ok,
                 "carried": m.carried, "primitives": m.primitives}
                for m in result.moves
            ],
            "outcome": {"strategy": result.outcome.strategy, "matches": result.outcome.matches,
                        "reason": result.outcome.reason, "structure": result.outcome.forest},
            "simulated_time": round(result.duration, 6),
            "child": child_record(res) if res is not None else None,
            "files": files,
        })
    except OSError as exc:
        raise SeriateError(f"cannot write the run folder {str(folder)!r}: {exc.strerror}") from None


def _print_narration(result, spoken) -> None:
    """The caretaker's moves, each with what it said while doing it."""
    if not spoken:
        return
    for i in [*range(len(result.moves)), -1]:
        said = "; ".join(f'"{s.text()}" ({s.utterance.t:.1f} s)' for s in spoken if s.move == i)
        if i >= 0:
            m = result.moves[i]
            print(f"  move {i + 1}: {m.move.target} -> {m.move.recipient} ({m.move.hand} hand)"
                  + (f"  caretaker: {said}" if said else ""))
        elif said:
            print(f"  at rest: caretaker: {said}")


def _print_word_cue(watched) -> None:
    """How long the words the child knows pointed its attention at each object while it watched
    (the cue V^T_word of eq. 4 at 0.5 or more); nothing when no word it knows was heard."""
    import numpy as np

    learned = watched.learned
    tr = learned.structure.trace if learned is not None else {}
    if "V_T_word" not in tr or len(tr["t"]) < 2:
        return
    dt = np.diff(tr["t"], append=tr["t"][-1])
    on = (tr["V_T_word"] >= 0.5) * dt[:, None]
    names = learned.structure.object_ids
    parts = [f"{names[i]} {on[:, i].sum():.1f} s" for i in np.argsort(-on.sum(axis=0), kind="stable") if on[:, i].sum() > 0]
    print("the words the child knows steered its attention while it watched (word cue of eq. 4 >= 0.5): "
          + (", ".join(parts) if parts else "on no object"))


def _print_child(res, cfg) -> None:
    learned = res.learned
    eyes = {"both": "both eye cameras", "left": "its left eye camera", "right": "its right eye camera"}
    src = eyes[cfg.camera.eyes] if cfg.camera.source == "camera" else "the ground-truth source"
    print(f"the child watched through {src} ({res.watched.frames} frames) and learned "
          f"{len(learned.structure)} cell assemblies; goals: {'; '.join(g.describe() for g in learned.goals) or 'none'}")
    how = "in a new scrambled array" if res.rescramble else "as the demonstration began"
    print(f"the child imitates ({res.model}, cups handed back {how}): {res.actions_text() or 'no action'}")
    verdict = "complete seriation" if res.complete else "not a complete seriation"
    print(f"child's structure: {res.structure_text()} ({verdict}; {res.imitation_time:.1f} s simulated)"
          + (f"; {res.error}" if res.error else ""))
    for c in res.sentences:
        print(f'  the child says: "{c.text()}" ({c.act}: {c.method}, calls for {c.calls_for}; said {c.structure})')
    if res.watched is not None and res.watched.lexicon is not None and not res.sentences:
        print("  the child says nothing: no word it has learned names a cup of its acts")
