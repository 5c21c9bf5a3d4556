"""One whole episode: the caretaker demonstrates, the child watches and learns, the child imitates.

1. Demonstration: a world from the seed (random layout); the caretaker builds the structure of
   ``cfg.demo.strategy`` (default a full seriation); at every control step the child's frame
   source (its eye cameras, or the labelled ground-truth source) is polled and each FeatureFrame
   goes to the child's learner (``imitation.learning``). Only frames reach the child.
2. Imitation: the cups are handed to the child (``imitation.layout``: the demonstration's array
   turned towards it, or a new scrambled one with ``rescramble``) in a fresh world; the child's
   camera (``camera.imitation_fps``, ``camera.imitation_eyes``: 10 frames/s, one eye; it decides
   only at decision points) feeds its perception, retrieval (``model.retrieval``, the chosen
   model) ticks on every frame and its commands are executed by the child's arm (``imitation.act``).
3. Judging, from the simulator's world state (never shown to the child): the combining acts and
   their methods and criteria (``analysis``), and whether all cups ended nested in the
   demonstrated order.

``run_episode`` returns an :class:`EpisodeResult`; ``row()`` is its line of the experiment CSV,
``child_record`` its deterministic record; ``write_outputs`` writes episode.json, the child's
motor_targets.json, Figures 3, 4, the Figure 5 analogue and the camera animation (``seriate
demo``, ``seriate experiment --figures``).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from .analysis import classify_act, summarise, with_criteria
from .analysis.summary import EpisodeCounts
from .errors import ConfigError
from .imitation.config import MODELS, ImitationConfig, RetrievalConfig

CHILD_LEFT_SIGN = -1.0  # the child faces -X: its left hand is on world -Y
SETTLE_TIME = 0.5  # [s] the child looks at its cups before it acts
LOOK_TIME = 3.0  # [s] the longest the child looks for its cups before it gives up
ANIMATION_FPS = 10.0  # [frames/s] of simulated time kept from the child's camera for the animation


@dataclass
class Timings:
    """Wall time [s] by stage."""

    physics: float = 0.0
    rendering: float = 0.0
    features: float = 0.0
    model: float = 0.0
    total: float = 0.0
    demonstration: float = 0.0  # the demonstration phase's share of ``total``

    @property
    def ik_and_control(self) -> float:
        """Everything else: kinematic solvers, primitives, world states, bookkeeping."""
        return max(0.0, self.total - self.physics - self.rendering - self.features - self.model)


@dataclass
class EpisodeResult:
    model: str
    seed: int
    n_cups: int
    rescramble: bool
    demo_ok: bool
    learned: object  # imitation.learning.Learned
    commands: list = field(default_factory=list)  # [Command, ok, primitives]; a carry's ok: a cup was combined
    acts: list = field(default_factory=list)  # analysis.CombiningAct with criteria
    counts: EpisodeCounts = field(default_factory=EpisodeCounts)
    complete: bool = False
    final: object = None  # WorldState after imitation
    states: list = field(default_factory=list)  # WorldState at each act boundary
    demo_time: float = 0.0  # [s] simulated
    imitation_time: float = 0.0  # [s] simulated
    timings: Timings = field(default_factory=Timings)
    retrieval_log: list = field(default_factory=list)
    frames: list = field(default_factory=list)  # (t, FeatureFrame) of the imitation, if kept
    error: str = ""
    lost_frames: int = 0  # frames the camera refused to render (eye clearance probe)
    images: list = field(default_factory=list)  # the child's first eye's images at ~ANIMATION_FPS
    image_times: list = field(default_factory=list)  # [s] simulated time of each of ``images``
    image_masks: list = field(default_factory=list)  # (H, W) bool: the attended object's pixels (eq. 6), or None
    _frame_count: int = 0
    vision_errors: list = field(default_factory=list)
    # the child's combining acts as motor targets in object coordinates, world frame [m], in the
    # format of the demonstration's motor_targets.json (docs/demo_log.md), for `seriate run`;
    # read off the world state for the record only, never fed back to the child
    motor_targets: list = field(default_factory=list)
    watched: object = None  # Watched: the demonstration and what was learned (None: from a stream)
    act_times: list = field(default_factory=list)  # [s] simulated time at the end of each of ``acts``
    sentences: list = field(default_factory=list)  # speech.describer.ChildSentence: the child describes its acts

    @property
    def simulated_time(self) -> float:
        return self.demo_time + self.imitation_time

    def actions_text(self) -> str:
        """The child's actions in the paper's wording, e.g. "shape the hand, grasp cup0, ..."."""
        steps, cur = [], []
        for cmd, ok, _ in self.commands:
            cur.append(cmd.words() + ("" if ok else " (failed)"))
            if cmd.action == "carry" or not ok:
                steps.append(", ".join(cur))
                cur = []
        if cur:
            steps.append(", ".join(cur))
        return "; ".join(steps)

    def structure_text(self) -> str:
        return describe_forest(self.final.forest()) if self.final is not None else ""

    def row(self) -> dict:
        r = {"model": self.model, "seed": self.seed, "n_cups": self.n_cups, "rescramble": self.rescramble,
             "complete": self.complete, "actions": self.actions_text(), "structure": self.structure_text(),
             "simulated_time": round(self.simulated_time, 3), "wall_time": round(self.timings.total, 3),
             "error": self.error}
        r.update(self.counts.as_row(with_chance=True))
        return r


def describe_forest(forest: list[dict]) -> str:
    """A nesting forest (``WorldState.forest()``) in one line: "cup2[cup1[cup0]] cup4[cup3 on]"
    (cup0 inside cup1 inside cup2; cup3 standing on cup4's rim)."""
    def tree(t: dict) -> str:
        inner = ", ".join(tree(c) for c in t["children"])
        return t["cup"] + (f"[{inner}]" if inner else "") + (" on" if t.get("relation") == "on" else "")
    return " ".join(tree(t) for t in forest)


def _timed(obj, name: str, timings: Timings, slot: str) -> None:
    """Wrap the bound method ``obj.name`` so that its wall time adds to ``timings.slot``."""
    fn = getattr(obj, name)

    def wrapper(*a, **kw):
        t0 = time.perf_counter()
        try:
            return fn(*a, **kw)
        finally:
            setattr(timings, slot, getattr(timings, slot) + time.perf_counter() - t0)
    setattr(obj, name, wrapper)


def _instrument(source, timings: Timings) -> None:
    if hasattr(source, "render") and hasattr(source, "extract"):
        _timed(source, "render", timings, "rendering")
        _timed(source, "extract", timings, "features")
    else:
        _timed(source, "measure", timings, "features")


def sections(cfg) -> tuple[RetrievalConfig, ImitationConfig]:
    r = getattr(cfg, "retrieval", None) or RetrievalConfig()
    i = getattr(cfg, "imitation", None) or ImitationConfig()
    return r, i


def imitation_camera(camera):
    """The child's camera while it imitates: ``camera.imitation_fps`` and ``camera.imitation_eyes``
    (it decides only at decision points; the demonstration is watched at ``camera.fps``)."""
    return dataclasses.replace(camera, fps=camera.imitation_fps, eyes=camera.imitation_eyes)


@dataclass
class Watched:
    """Phase 1: the demonstration and what the child learned from watching it."""

    learned: object  # imitation.learning.Learned; None when nobody watched
    demo: object  # world.demonstration.DemoResult
    xy: np.ndarray  # (n, 2) [m] the cups' initial centres
    initial: object  # WorldState before the demonstration
    log: object = None  # world.log.DemoLog, when kept
    frames: int = 0  # FeatureFrames the child saw
    spoken: list = field(default_factory=list)  # speech.narrator.Spoken: the caretaker's utterances
    lexicon: object = None  # words.WordLearner: the child's words after listening (``listen``)
    cups_seen: tuple = ((), None)  # (cup ids, (n, 3, 3) their colour/size/shape units) as first seen whole


def demonstrate(cfg, seed: int, timings: Timings, record_stream: str | None = None, watch: bool = True,
                keep_log: bool = False, gui: bool = False, tape=None, listen: bool = False,
                words=None) -> Watched:
    """Phase 1: the caretaker demonstrates ``cfg.demo.strategy`` in a world from ``seed``; the
    child (``watch``) learns from the frames of its source. ``keep_log``: record the
    demonstration's DemoLog (docs/demo_log.md). ``tape``: a ``recording.Tape`` that gathers the
    scene, the child's eye and attention at each of its frames (``seriate demo --rerun``).
    ``listen`` (with ``watch``): the child's word learner (``words``, a ``words.WordLearner`` to
    continue, or a new one) hears the caretaker's narration over the frames it watched. While it
    watches, the words it already knows (``words``) steer its attention: each frame the words
    said so far, heard as their onsets pass, give the cue V^T_word of eq. 4
    (``words.child.WordCue``, a copy of ``words`` that only listens), recorded in the trace for
    Figure 3; with no word heard (no narration, no child, a child that knows no word) eq. 4 is
    as without it, bit for bit."""
    from .imitation.learning import ChildLearner
    from .vision import source_from_scene
    from .vision.stream import StreamRecorder
    from .world.demonstration import plan_demonstration, run_demonstration
    from .world.log import DemoLog
    from .world.scene import build_scene
    from .world.state import world_state

    retrieval, _ = sections(cfg)
    world = dataclasses.replace(cfg.world, seed=seed)
    scene = build_scene(world, gui=gui)
    learner, frames, kept = None, [0], []
    hearing = None  # words.child.WordCue: the words the child knows steer its attention (eq. 4)
    said = [0]  # the narrator's utterances given to ``hearing`` so far
    try:
        _timed(scene, "step", timings, "physics")
        log = DemoLog(scene) if keep_log else None
        on_step = None
        if watch:
            source = source_from_scene(scene, cfg.camera, scene.dt)
            _instrument(source, timings)
            learner = ChildLearner(cfg.model)
            recorder = StreamRecorder({"seed": seed}) if record_stream else None
            capture = None
            if tape is not None:
                from .recording.capture import SceneCapture

                capture = SceneCapture(scene, tape, "watching", log)

            def on_step(sc) -> None:
                frame = source.poll(sc.time)
                if frame is None:
                    return
                frames[0] += 1
                if listen:
                    kept.append(frame)
                t0 = time.perf_counter()
                cue = None
                if hearing is not None:  # the words said so far, heard as their onsets pass
                    spoken = narrator.spoken
                    if said[0] < len(spoken):
                        hearing.say([s.utterance for s in spoken[said[0]:]])
                        said[0] = len(spoken)
                    cue = hearing.step(frame)
                learner.step(frame, word=cue)
                timings.model += time.perf_counter() - t0
                if recorder is not None:
                    recorder.add(frame)
                if capture is not None:
                    obs = learner.observer
                    capture.sample(frame.t, source, obs.attention.focus, obs.trace.V_SA[-1] if obs.trace.V_SA else None,
                                   obs.attention.V_I, frame.positions, frame.object_ids)

        initial = world_state(scene)
        xy = np.array([initial.cups[c.name].position[:2] for c in sorted(scene.cups, key=lambda c: c.index)])
        plan = plan_demonstration(cfg.demo.strategy, initial, cfg.demo)
        narrator = None
        if cfg.speech.enabled:  # the caretaker narrates (seriate.speech; reads the scene only)
            from .speech.narrator import Narrator

            narrator = Narrator(cfg.speech, scene, plan, seed, log)
            if watch and listen and words is not None and words.words:  # a child that knows words
                import copy

                from .words.child import WordCue

                hearing = WordCue(copy.deepcopy(words), cfg.model, cfg.speech.known)
        demo = run_demonstration(scene, plan, cfg.control.solver, cfg.demo, cfg.control, on_step=on_step, log=log,
                                 on_event=narrator.on_event if narrator is not None else None)
        spoken = narrator.spoken if narrator is not None else []
        lexicon, cups_seen = None, ((), None)
        if listen and kept:  # the child hears the narration while it watches (seriate.words)
            from .words.child import listen_and_watch
            from .words.perception import word_units_of

            t0 = time.perf_counter()
            lexicon = listen_and_watch(kept, narrator.utterances() if narrator is not None else [], words, cfg.model,
                                       cfg.words)
            timings.model += time.perf_counter() - t0
            whole = next((f for f in kept if all(v for v, k in zip(f.visible, f.kinds) if k == "cup")), kept[0])
            is_cup = np.array([k == "cup" for k in whole.kinds])
            cups_seen = (tuple(o for o, c in zip(whole.object_ids, is_cup) if c), word_units_of(whole.units)[is_cup])
        learned = None
        if learner is not None:
            t0 = time.perf_counter()
            learned = learner.result(retrieval)
            timings.model += time.perf_counter() - t0
            if "V_T_word" in learned.structure.trace:  # Figure 3 shades the time words were heard
                end = float(learned.structure.trace["t"][-1])
                learned.structure.trace["heard"] = [(a, min(b, end)) for a, b in hearing.spans if a <= end]
            if recorder is not None:
                if spoken:  # the narration rides along in the stream's header (docs/speech.md)
                    from .speech.narrator import utterances_json

                    recorder.meta["utterances"] = utterances_json(narrator.utterances())
                recorder.save(record_stream)
    finally:
        scene.close()
    return Watched(learned, demo, xy, initial, log, frames[0], spoken, lexicon, cups_seen)


def attended_mask(source, image, focus: int):
    """(H, W) bool: the pixels of object ``focus`` (the saliency winner, eq. 6) in an eye image
    of the camera ``source``; None without a focus."""
    if focus < 0 or not hasattr(source, "lut"):
        return None
    return source.lut(image.seg).reshape(image.seg.shape) == focus


def imitate(cfg, learned, model: str, seed: int, demo_xy: np.ndarray, rescramble: bool,
            timings: Timings, keep_frames: bool = False, keep_images: bool = False,
            gui: bool = False, tape=None) -> EpisodeResult:
    """Phase 2: the child imitates what it learned in a fresh world with the cups in its reach.
    ``tape``: a ``recording.Tape`` that gathers the scene, the child's eye and attention."""
    from .imitation.act import Executor
    from .imitation.layout import child_layout
    from .imitation.perception import Perception
    from .model.retrieval import Retrieval
    from .vision import source_from_scene
    from .vision.errors import VisionError
    from .world.scene import build_scene
    from .world.state import world_state

    rcfg, icfg = sections(cfg)
    world = dataclasses.replace(cfg.world, seed=seed, motor_gain=icfg.motor_gain)
    xy = child_layout(world, icfg, demo_xy, rescramble, seed)
    scene = build_scene(world, gui=gui, cup_positions=xy)
    res = EpisodeResult(model, seed, world.n_cups, rescramble, True, learned)
    t_start = scene.time
    try:
        camera = imitation_camera(cfg.camera)
        source = source_from_scene(scene, camera, scene.dt)
        _timed(scene, "step", timings, "physics")
        _instrument(source, timings)
        image_every = max(1, int(round(camera.fps / ANIMATION_FPS)))
        perception = Perception(learned.memory, cfg.model, learned.structure.weights, cfg.camera.max_size,
                                cfg.camera.workspace_min, cfg.camera.workspace_max)
        retrieval = Retrieval(learned.goals, learned.memory.cups(), model, rcfg, seed)
        state = {"busy": False, "pending": None, "started": False}
        executor: Executor | None = None
        capture = None
        if tape is not None:
            from .recording.capture import SceneCapture

            capture = SceneCapture(scene, tape, "imitating")

        def on_step(sc) -> None:
            try:
                frame = source.poll(sc.time)
            except VisionError as exc:  # the eye's clearance probe refused this frame: it is lost
                res.lost_frames += 1
                res.vision_errors.append(str(exc))
                return
            if frame is None:
                return
            t0 = time.perf_counter()
            perception.update(frame)
            if capture is not None:  # the recording's time is not the model's
                t1 = time.perf_counter()
                capture.sample(frame.t, source, perception.attention.focus, perception.saliency,
                               perception.attention.V_I, frame.positions, frame.object_ids)
                t0 += time.perf_counter() - t1
            if not (state["started"] and perception.bound):  # still looking at the cups
                timings.model += time.perf_counter() - t0
                return
            pc = perception.percept(sc.time, executor.hands(), executor.held, executor.shaped)
            cmd = retrieval.tick(pc, busy=state["busy"] or state["pending"] is not None)
            if cmd is not None:
                state["pending"] = cmd
            timings.model += time.perf_counter() - t0
            if keep_frames:
                res.frames.append(frame)
            if keep_images:
                res._frame_count += 1
                shots = getattr(source, "last_images", None)
                if shots and res._frame_count % image_every == 0:
                    res.images.append(shots[0].rgb.copy())
                    res.image_times.append(float(sc.time))
                    res.image_masks.append(attended_mask(source, shots[0], perception.attention.focus))

        executor = Executor(scene, icfg, cfg.control, [on_step])
        area = xy.mean(axis=0)
        executor.look_at(np.array([area[0], area[1], scene.table_top_z]))
        executor.ready()
        executor.servo.hold(SETTLE_TIME)
        state["started"] = True
        waited = 0.0
        while not perception.bound and waited < LOOK_TIME:  # the child looks until it sees its cups
            executor.servo.hold(executor.servo.dt)
            waited += executor.servo.dt
        if not perception.bound:
            res.error = "the child did not see all its cups"
            retrieval.finished = True
        memory: dict = {}
        acts_begun = 0
        before, hand_xy = None, None
        while not retrieval.finished and acts_begun <= icfg.max_acts:
            if scene.time - t_start > icfg.max_time:
                res.error = f"the imitation took longer than imitation.max_time = {icfg.max_time} s"
                break
            cmd = state["pending"]
            if cmd is None:
                executor.servo.hold(executor.servo.dt)
                continue
            state["pending"], state["busy"] = None, True
            if cmd.action == "shape":
                acts_begun += 1
                before = world_state(scene)
                hand_xy = executor.hands()[cmd.hand][:2]
            ok, prims = executor.execute(cmd, perception, memory)
            state["busy"] = False
            entry = [cmd, ok, prims]
            res.commands.append(entry)
            if cmd.action == "carry":
                after = world_state(scene)
                act = classify_act(before, after) if before is not None else None
                if act is not None:
                    res.acts.append(with_criteria(act, before, cmd.hand, hand_xy, CHILD_LEFT_SIGN))
                    res.act_times.append(float(after.t))
                    res.motor_targets.append({
                        "action": "carry", "target": act.target,
                        "target_xyz": [round(float(x), 6) for x in before.cups[act.target].position],
                        "recipient": act.recipient,
                        "recipient_xyz": [round(float(x), 6) for x in before.cups[act.recipient].position],
                        "hand": cmd.hand})
                res.states.append(after)
                # reported by its outcome: the unit combined with another cup (a segment that timed
                # out a few mm short still put the cup there)
                entry[1] = act is not None
            if not ok and cmd.action != "carry":  # a carry is judged by what the child sees next
                retrieval.failed()
        res.final = world_state(scene)
        names = [c.name for c in sorted(scene.cups, key=lambda c: c.index)]
        upright = all(c.tilt < np.radians(20) for c in res.final.cups.values())
        res.complete = bool(upright and res.final.chain_in_order(names))
        res.counts = summarise(res.acts)
        res.retrieval_log = retrieval.log
        res.imitation_time = scene.time - t_start
    finally:
        scene.close()
    return res


def run_episode(cfg, model: str | None = None, seed: int = 0, rescramble: bool = False,
                keep_frames: bool = False, record_stream: str | None = None,
                cache: dict | None = None, stream: str | None = None,
                keep_images: bool = False, keep_log: bool = False, gui: bool = False,
                timings: Timings | None = None, tape=None) -> EpisodeResult:
    """The whole episode for ``model`` (default ``retrieval.model``, "mcs") and ``seed``.

    cache: a dict in which the demonstration phase of this seed is kept (and found), so that
    several models imitate the same demonstration; its timings then count once.
    stream: a recorded FeatureFrame stream (``seriate.vision.stream``) to learn from instead of
    watching a live demonstration (DataFileError if it is missing or truncated).
    keep_log: keep the demonstration's DemoLog (``res.watched.log``); gui: PyBullet's GUI.
    timings: add this episode's wall times to these (e.g. those of a demonstration in ``cache``).
    tape: a ``recording.Tape`` gathering what ``recording.rerun_log`` writes (both phases)."""
    rcfg, _ = sections(cfg)
    model = model or rcfg.model
    if model not in MODELS:
        raise ConfigError(f"unknown retrieval model {model!r}: allowed {', '.join(MODELS)}")
    timings = timings if timings is not None else Timings()
    wall0 = time.perf_counter() - timings.total
    watched = None
    if stream is not None:  # learn from a recorded FeatureFrame stream; the cups come rescrambled
        from .imitation.learning import learn_from_stream

        learned, xy = learn_from_stream(stream, cfg.model, rcfg), None
        rescramble = True
    else:
        if cache is not None and cache.get("learned_seed") == seed:
            watched = cache["watched"]
        else:
            watched = demonstrate(cfg, seed, timings, record_stream, keep_log=keep_log, gui=gui, tape=tape)
            timings.demonstration = time.perf_counter() - wall0
            if cache is not None:
                cache["learned_seed"], cache["watched"] = seed, watched
        learned, xy = watched.learned, watched.xy
    res = imitate(cfg, learned, model, seed, xy, rescramble, timings, keep_frames, keep_images, gui, tape)
    res.watched = watched
    if watched is not None and watched.lexicon is not None:  # the child says what it did (seriate.speech)
        from .speech.describer import describe_acts

        cups, V_E = watched.cups_seen
        res.sentences = describe_acts(res.acts, res.act_times, watched.lexicon, list(cups), V_E, cfg.speech.known)
    res.demo_ok = bool(watched.demo.outcome.matches) if watched is not None else True
    res.demo_time = float(watched.demo.duration) if watched is not None else 0.0
    timings.total = time.perf_counter() - wall0
    res.timings = timings
    return res


def same_structure(a, b) -> bool:
    """Do world states ``a`` and ``b`` show the same nesting forest (each cup's parent and relation)?"""
    return all(a.parent.get(c) == b.parent.get(c) and a.relation.get(c) == b.relation.get(c) for c in a.cups)


def child_record(res: EpisodeResult) -> dict:
    """The child's part of an episode, deterministic (no wall times): what it learned, what it
    did in the paper's wording, the combining acts, the structure it built and the outcome."""
    demo = res.watched.demo if res.watched is not None else None
    return {
        "model": res.model, "seed": res.seed, "n_cups": res.n_cups, "rescramble": res.rescramble,
        "frames_watched": res.watched.frames if res.watched is not None else None,
        "goals": [g.describe() for g in res.learned.goals],
        "actions": res.actions_text(),
        "commands": [{"t": round(c.t, 3), "words": c.words(), "ok": ok, "primitives": p}
                     for c, ok, p in res.commands],
        "acts": [{"method": a.method, "unit": list(a.unit), "recipient": a.recipient,
                  "relation": a.relation, "criteria": a.criteria} for a in res.acts],
        "counts": res.counts.as_row(),
        "sentences": [c.to_dict() for c in res.sentences],
        "structure": res.structure_text(),
        "complete": res.complete,
        "same_structure_as_demonstration": (same_structure(res.final, demo.final)
                                            if demo is not None and res.final is not None else None),
        "final_state": res.final.to_dict() if res.final is not None else None,
        "imitation_time": round(res.imitation_time, 6),
        "lost_frames": res.lost_frames,
        "error": res.error,
    }


EPISODE_FILE = "episode.json"
MOTOR_TARGETS_FILE = "motor_targets.json"


def write_outputs(res: EpisodeResult, folder, figures: bool = True) -> list:
    """Into ``folder``: episode.json (``child_record`` plus the wall times by stage),
    motor_targets.json (the child's combining acts, for ``seriate run``), transcript.txt when the
    child listened to the narration (``demonstrate(listen=True)``: seriate demo) and, with ``figures``
    (matplotlib), Figures 3 and 4 of what the child learned, the Figure 5 analogue
    (fig5_timeline.png) and child_camera.gif."""
    import json
    from pathlib import Path

    from .errors import SeriateError

    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        out = [folder / EPISODE_FILE]
        out[0].write_text(json.dumps({
            **child_record(res), "demo_time": res.demo_time, "wall_time": round(res.timings.total, 3),
            "timings": {**res.timings.__dict__, "ik_and_control": res.timings.ik_and_control},
        }, indent=1) + "\n")
        out.append(folder / MOTOR_TARGETS_FILE)
        out[-1].write_text(json.dumps(res.motor_targets, indent=1) + "\n")
        spoken = res.watched.spoken if res.watched is not None else []
        if res.watched is not None and res.watched.lexicon is not None:  # the child listened (seriate demo)
            from .speech.describer import TRANSCRIPT_FILE, transcript

            out.append(folder / TRANSCRIPT_FILE)
            out[-1].write_text(transcript(spoken, res.sentences, res.demo_time))
    except OSError as exc:
        raise SeriateError(f"cannot write {str(folder)!r}: {exc.strerror}") from None
    if figures:
        out += write_figures(res, folder)
    return out


def write_figures(res: EpisodeResult, folder) -> list:
    """Figures 3 and 4 (``model.figures``), fig5_timeline.png and child_camera.gif into ``folder``."""
    from pathlib import Path

    from .imitation.figures import camera_animation, timeline_figure
    from .model.figures import write_figures as model_figures

    folder = Path(folder)
    out = model_figures(res.learned.structure, folder)
    if res.retrieval_log:
        out.append(timeline_figure(res.retrieval_log, res.learned.goals, folder / "fig5_timeline.png",
                                   f"{res.model}, {res.n_cups} cups, seed {res.seed}: {res.actions_text()}"))
    if res.images:
        out.append(camera_animation(res.images, folder / "child_camera.gif", times=res.image_times or None,
                                    masks=res.image_masks or None))
    return out
