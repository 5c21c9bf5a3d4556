"""Writes an episode's :class:`~seriate.recording.tape.Tape` and results as a Rerun recording
(``episode.rrd``) on one timeline, ``sim_time`` (simulated seconds; the imitation follows the
demonstration).

Entities:

- ``world/...``: the 3D scene: the table, each link of both humanoids (``world/caretaker/<link>``,
  ``world/child/<link>``: boxes and spheres from their URDFs, posed per frame), the cups
  (``world/cups/cupK``, coloured as in the simulator), ``world/caretaker_gaze`` (ray from the
  caretaker's head to the point it looks at), ``world/child_gaze`` (the child's optical axis to
  where it meets the table), ``world/acting_hand`` (the palms holding a cup);
- ``eye/<eye>/image`` (``eye/left/image``, and ``eye/right/image`` when the child renders both
  eyes, ``camera.eyes`` / ``camera.imitation_eyes``): each eye's images as rendered, with
  ``.../attended`` (outline and box of the eq. 6 winner) and ``.../saliency`` (each object in view
  with its saliency, eq. 9);
- ``attention/saliency/<object>``, ``attention/inhibition/<object>``, ``attention/output/<object>``:
  V^SA (eq. 9), V^I (eq. 7), V^SA-O (eq. 6) per object (watching: the model's trace; imitating:
  the child's perception);
- ``retrieval/goal<k>/<node>``: the activity (eq. 16) of each goal's shape, grasp, carry and nest
  nodes, and ``retrieval/commands``: the Figure 5 timeline's data;
- ``log/caretaker``, ``log/child``: the caretaker's moves and events, the child's actions in the
  paper's wording with the primitives' results;
- ``structure/graph``: the cell assemblies and precedence links at the end of watching
  (GraphNodes / GraphEdges, laid out by step as Figure 4), ``structure/summary`` as text.

Needs the ``viewer`` extra (``rerun-sdk``); :func:`require_rerun` says how to install it.
"""

from __future__ import annotations

import time
import uuid
from pathlib import Path

import numpy as np

from ..errors import SeriateError
from .tape import Tape, gaze_point, image_marks, structure_graph

RECORDING_FILE = "episode.rrd"
TIMELINE = "sim_time"
INSTALL_HINT = "the recording needs the viewer extra: pip install -e '.[viewer]' (or pip install 'rerun-sdk>=0.46,<0.47')"
NODES = ("shape", "grasp", "carry", "nest")


class RerunMissing(SeriateError):
    """rerun-sdk is not installed."""


def require_rerun():
    """The ``rerun`` module, or :class:`RerunMissing` with the one line that says how to install it."""
    try:
        import rerun as rr
    except ImportError:
        raise RerunMissing(INSTALL_HINT) from None
    return rr


def _rgba8(rgba) -> np.ndarray:
    return np.clip(np.round(np.asarray(rgba, float) * 255), 0, 255).astype(np.uint8)


def _name(object_id: str) -> str:
    return object_id.replace("caretaker.", "caretaker_").replace("child.", "child_")


def write_recording(path: str | Path, tape: Tape, res=None, watched=None) -> Path:
    """Write ``episode.rrd`` at ``path`` from the ``tape`` and the episode's results (``res``: an
    EpisodeResult; ``watched``: the demonstration and what was learned). Returns the path."""
    rr = require_rerun()
    t_wall = time.perf_counter()
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SeriateError(f"cannot write {str(path)!r}: {exc.strerror}") from None
    rec = rr.RecordingStream("seriate", recording_id=uuid.uuid4())
    rec.set_log_time_enabled(False)  # one timeline: simulated time
    rec.set_log_tick_enabled(False)
    rec.save(path, default_blueprint=_blueprint(eye_names(tape)))
    try:
        offset = _offset(tape, watched)
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for name, ph in tape.phases.items():
            _scene(rr, rec, ph, offset if name == "imitating" else 0.0)
            _eye(rr, rec, ph, offset if name == "imitating" else 0.0)
        _attention(rr, rec, tape, watched, res, offset)
        if res is not None:
            _retrieval(rr, rec, res, offset)
            _child_log(rr, rec, res, offset)
        if watched is not None:
            _caretaker_log(rr, rec, watched)
            if watched.learned is not None:
                _structure(rr, rec, watched.learned, _watch_end(tape, watched))
    finally:
        rec.flush()
        rec.disconnect()
    tape.write_time = time.perf_counter() - t_wall
    return path


def _blueprint(eyes: tuple[str, ...] = ("left",)):
    """The viewer's layout: the scene and the logs; the child's eyes and its attention; retrieval
    and the learned structure."""
    import rerun.blueprint as rrb

    views = [rrb.Spatial2DView(origin=f"eye/{e}/image", name=f"child's {e} eye (attended outlined)")
             for e in eyes or ("left",)]
    eye_view = views[0] if len(views) == 1 else rrb.Horizontal(*views)

    return rrb.Blueprint(rrb.Horizontal(
        rrb.Vertical(rrb.Spatial3DView(origin="world", name="scene"),
                     rrb.TextLogView(origin="log", name="caretaker's moves, child's actions"), row_shares=[3, 1]),
        rrb.Vertical(eye_view,
                     rrb.TimeSeriesView(origin="attention/saliency", name="saliency V_SA (eq. 9)"),
                     rrb.TimeSeriesView(origin="attention/inhibition", name="inhibition V_I (eq. 7)")),
        rrb.Vertical(rrb.TimeSeriesView(origin="retrieval", name="goal node activity (eq. 16)"),
                     rrb.TextLogView(origin="retrieval/commands", name="commands (Figure 5)"),
                     rrb.GraphView(origin="structure/graph", name="learned structure (Figure 4)"),
                     rrb.TextDocumentView(origin="structure/summary", name="what the child learned"),
                     row_shares=[2, 1, 2, 1]),
        column_shares=[3, 2, 2]), collapse_panels=False)


def _watch_end(tape: Tape, watched) -> float:
    ph = tape.phases.get("watching")
    end = float(ph.samples[-1].t) if ph is not None and ph.samples else 0.0
    if watched is not None and watched.demo is not None:
        end = max(end, float(watched.demo.duration))
    return end


def _offset(tape: Tape, watched) -> float:
    """[s] where the imitation starts on the timeline: after the demonstration."""
    return _watch_end(tape, watched)


def _times(rr, t) -> list:
    return [rr.TimeColumn(TIMELINE, duration=np.asarray(t, float))]


HANDS = ("caretaker left", "caretaker right", "child left", "child right")


def _columns(rr, rec, entity: str, t: np.ndarray, columns) -> None:
    rec.send_columns(entity, indexes=_times(rr, t), columns=columns)


def _scene(rr, rec, ph, offset: float) -> None:
    """The parts' shapes once, their poses as one column each; gaze rays, gaze points and the
    acting hands as columns partitioned per frame (an empty frame shows nothing)."""
    if not ph.samples:
        return
    t = ph.times() + offset
    poses = np.stack([s.poses for s in ph.samples])  # (T, parts, 7)
    rec.set_time(TIMELINE, duration=float(t[0]))
    for k, part in enumerate(ph.parts):
        boxes = [s for s in part.shapes if s.kind == "box"]
        spheres = [s for s in part.shapes if s.kind == "sphere"]
        if boxes:
            rec.log(part.path, rr.Boxes3D(
                centers=[s.position for s in boxes], half_sizes=[np.asarray(s.size) / 2 for s in boxes],
                quaternions=[rr.Quaternion(xyzw=s.quaternion) for s in boxes],
                colors=[_rgba8(s.rgba) for s in boxes], fill_mode="solid"), static=True)
        if spheres:
            rec.log(part.path + ("/spheres" if boxes else ""), rr.Ellipsoids3D(
                centers=[s.position for s in spheres], half_sizes=[s.size for s in spheres],
                colors=[_rgba8(s.rgba) for s in spheres], fill_mode="solid"), static=True)
        _columns(rr, rec, part.path, t, rr.Transform3D.columns(translation=poses[:, k, :3], quaternion=poses[:, k, 3:]))
    heads = [k for k, part in enumerate(ph.parts) if part.path == "world/caretaker/head"]
    gaze_strips, gaze_n, child_strips, child_pts, child_n, hand_pts, hand_labels, hand_n = [], [], [], [], [], [], [], []
    for s in ph.samples:
        ok = bool(heads) and bool(np.all(np.isfinite(s.gaze_target)))
        if ok:
            gaze_strips.append([s.poses[heads[0], :3], s.gaze_target])
        gaze_n.append(int(ok))
        ok = bool(np.all(np.isfinite(s.eye)) and np.all(np.isfinite(s.forward)))
        if ok:
            g = gaze_point(s.eye, s.forward, ph.table_z)
            child_strips.append([s.eye, g])
            child_pts.append(g)
        child_n.append(int(ok))
        hands = [i for i, h in enumerate(HANDS) if h.replace(" ", ".") in s.held]
        hand_pts += [s.palms[i] for i in hands]
        hand_labels += [HANDS[i] + " hand" for i in hands]
        hand_n.append(len(hands))
    if any(gaze_n):
        _columns(rr, rec, "world/caretaker_gaze", t, rr.LineStrips3D.columns(strips=gaze_strips).partition(gaze_n))
        rec.log("world/caretaker_gaze", rr.LineStrips3D.from_fields(colors=[(255, 140, 0)], radii=0.003), static=True)
    if any(child_n):
        _columns(rr, rec, "world/child_gaze", t, rr.LineStrips3D.columns(strips=child_strips).partition(child_n))
        rec.log("world/child_gaze", rr.LineStrips3D.from_fields(colors=[(0, 160, 255)], radii=0.002), static=True)
        _columns(rr, rec, "world/child_gaze/point", t, rr.Points3D.columns(positions=child_pts).partition(child_n))
        rec.log("world/child_gaze/point", rr.Points3D.from_fields(colors=[(0, 160, 255)], radii=0.012), static=True)
    if any(hand_n):
        _columns(rr, rec, "world/acting_hand", t,
                 rr.Points3D.columns(positions=hand_pts, labels=hand_labels).partition(hand_n))
        rec.log("world/acting_hand", rr.Points3D.from_fields(colors=[(255, 0, 200)], radii=0.025), static=True)


def eye_names(tape: Tape) -> tuple[str, ...]:
    """The eyes with images in any phase, in order ("left", "right")."""
    out: list[str] = []
    for ph in tape.phases.values():
        out += [e for e in ph.eyes if e not in out]
    return tuple(out)


def _eye(rr, rec, ph, offset: float) -> None:
    """Each eye's images as one column (``eye/<eye>/image``); each object's saliency and the
    attended object's outline and box as columns partitioned per image."""
    shots = [s for s in ph.samples if s.images]
    if not shots:
        return
    t = np.array([s.t for s in shots]) + offset
    for k, eye in enumerate(ph.eyes):
        _eye_images(rr, rec, f"eye/{eye}/image", t, [s.images[k] for s in shots],
                    [s.labels[k] if len(s.labels) > k else None for s in shots], shots, ph.object_ids)


def _eye_images(rr, rec, entity: str, t, images, labels_per_image, shots, object_ids) -> None:
    h, w = images[0].shape[:2]
    rec.log(entity, rr.Image.from_fields(format=rr.components.ImageFormat(
        width=w, height=h, color_model="RGB", channel_datatype="U8")), static=True)
    _columns(rr, rec, entity, t, rr.Image.columns(buffer=np.stack(images).reshape(len(images), -1)))
    if any(lab is None for lab in labels_per_image):
        return
    pts, radii, labels, n_pts, edge, n_edge, box_min, box_size, box_label, n_box = ([] for _ in range(10))
    for s, lab in zip(shots, labels_per_image):
        marks = image_marks(lab, object_ids, s.V_SA, s.focus)
        pts += list(marks["centres"])
        radii += list(1.0 + 6.0 * np.clip(marks["saliency"], 0, 1))
        labels += [f"{_name(n)} {v:.2f}" for n, v in zip(marks["names"], marks["saliency"])]
        n_pts.append(len(marks["names"]))
        edge += list(marks["outline"] + 0.5)
        n_edge.append(len(marks["outline"]))
        if marks["box"] is not None:
            x0, y0, x1, y1 = marks["box"]
            box_min.append(((x0 + x1) / 2, (y0 + y1) / 2))
            box_size.append(((x1 - x0) / 2, (y1 - y0) / 2))
            box_label.append(f"attended: {_name(object_ids[s.focus])}")
        n_box.append(int(marks["box"] is not None))
    if any(n_pts):
        _columns(rr, rec, f"{entity}/saliency", t,
                 rr.Points2D.columns(positions=pts, radii=radii, labels=labels).partition(n_pts))
        rec.log(f"{entity}/saliency", rr.Points2D.from_fields(colors=[(0, 200, 255)]), static=True)
    if any(n_box):
        _columns(rr, rec, f"{entity}/attended", t,
                 rr.Boxes2D.columns(centers=box_min, half_sizes=box_size, labels=box_label).partition(n_box))
        rec.log(f"{entity}/attended", rr.Boxes2D.from_fields(colors=[(255, 255, 255)]), static=True)
        _columns(rr, rec, f"{entity}/attended/outline", t, rr.Points2D.columns(positions=edge).partition(n_edge))
        rec.log(f"{entity}/attended/outline", rr.Points2D.from_fields(colors=[(255, 255, 255)], radii=0.5),
                static=True)


def _series(rr, rec, entity: str, t: np.ndarray, values: np.ndarray, name: str) -> None:
    rec.log(entity, rr.SeriesLines(names=[name]), static=True)
    rec.send_columns(entity, indexes=_times(rr, t), columns=rr.Scalars.columns(scalars=np.asarray(values, float)))


def _attention(rr, rec, tape: Tape, watched, res, offset: float) -> None:
    """V^SA, V^I and V^SA-O per object: while watching from the model's trace, while imitating
    from the child's perception."""
    learned = watched.learned if watched is not None else (res.learned if res is not None else None)
    tr = learned.structure.trace if learned is not None else {}
    ids = learned.structure.object_ids if learned is not None else ()
    if tr and len(tr.get("t", ())):
        t = np.asarray(tr["t"], float)
        for i, oid in enumerate(ids):
            n = _name(oid)
            _series(rr, rec, f"attention/saliency/{n}", t, tr["V_SA"][:, i], f"V_SA {n} (eq. 9)")
            _series(rr, rec, f"attention/inhibition/{n}", t, tr["V_I"][:, i], f"V_I {n} (eq. 7)")
            _series(rr, rec, f"attention/output/{n}", t, tr["V_SA_O"][:, i], f"V_SA-O {n} (eq. 6)")
    ph = tape.phases.get("imitating")
    if ph is not None and ph.samples:
        t = ph.times() + offset
        S = np.stack([s.V_SA for s in ph.samples])
        Inh = np.stack([s.V_I for s in ph.samples])
        focus = np.array([s.focus for s in ph.samples])
        for i, oid in enumerate(ph.object_ids):
            n = _name(oid)
            _series(rr, rec, f"attention/saliency/{n}", t, S[:, i], f"V_SA {n} (eq. 9)")
            _series(rr, rec, f"attention/inhibition/{n}", t, Inh[:, i], f"V_I {n} (eq. 7)")
            _series(rr, rec, f"attention/output/{n}", t, (focus == i).astype(float), f"V_SA-O {n} (eq. 6)")


def _retrieval(rr, rec, res, offset: float) -> None:
    """Figure 5's data: each goal's node activities (eq. 16) and the commands."""
    log = res.retrieval_log
    if not log:
        return
    t = np.array([e["t"] for e in log], float) + offset
    V = np.stack([e["V"] for e in log])
    goals = res.learned.goals
    for g in range(V.shape[1]):
        desc = goals[g].describe() if g < len(goals) else f"goal {g + 1}"
        for node, name in enumerate(NODES):
            _series(rr, rec, f"retrieval/goal{g + 1}/{name}", t, V[:, g, node], f"goal {g + 1} ({desc}): {name}")
    for e, tk in zip(log, t):
        if e["command"]:
            rec.set_time(TIMELINE, duration=float(tk))
            rec.log("retrieval/commands", rr.TextLog(e["command"]))


def _child_log(rr, rec, res, offset: float) -> None:
    for cmd, ok, prims in res.commands:
        rec.set_time(TIMELINE, duration=float(cmd.t + offset))
        text = f"child, {cmd.hand} hand: {cmd.words()} ({'done' if ok else 'failed'}); " + "; ".join(prims or [])
        rec.log("log/child", rr.TextLog(text, level="INFO" if ok else "WARN"))
    if res.error:
        rec.set_time(TIMELINE, duration=float(offset + res.imitation_time))
        rec.log("log/child", rr.TextLog(f"child stopped: {res.error}", level="WARN"))


def _caretaker_log(rr, rec, watched) -> None:
    log = watched.log
    starts: dict[int, float] = {}
    if log is not None and log.rows.get("move"):
        for tk, mv in zip(log.rows["t"], log.rows["move"]):
            if mv >= 0 and mv not in starts:
                starts[mv] = float(tk)
    for k, m in enumerate(watched.demo.moves):
        rec.set_time(TIMELINE, duration=starts.get(k, 0.0))
        text = (f"caretaker, {m.move.hand} hand: move {k + 1}, {m.move.target} into {m.move.recipient} "
                f"({'done' if m.ok else 'failed'}); " + "; ".join(m.primitives or []))
        rec.log("log/caretaker", rr.TextLog(text, level="INFO" if m.ok else "WARN"))
    for e in (log.events if log is not None else []):
        rec.set_time(TIMELINE, duration=float(e["t"]))
        if e["kind"] == "nest":
            text = f"{e['cup']} {'into' if e.get('relation') == 'inside' else 'on'} {e['into']} (seen in the physics)"
        else:
            text = f"{e.get('robot', '')} {e.get('hand', '')} hand: {e['kind']} {e.get('cup', '')}"
        rec.log("log/caretaker", rr.TextLog(text, level="DEBUG"))


def _structure(rr, rec, learned, t_end: float) -> None:
    s = learned.structure
    if len(s) == 0:
        return
    g = structure_graph(s)
    rec.set_time(TIMELINE, duration=float(t_end))
    colours = [(90, 90, 90) if tgt else ((255, 255, 255) if vis else (170, 200, 230))
               for vis, tgt in zip(g["visible"], g["target"])]
    rec.log("structure/graph", rr.GraphNodes(g["ids"], labels=g["labels"], positions=g["positions"], colors=colours),
            rr.GraphEdges(g["edges"], graph_type="directed"))
    lines = ["# What the child learned", "", "Cell assemblies in order of construction:", "", "```"]
    lines += s.summary() + ["```", "", "Goals (target states): " + ("; ".join(x.describe() for x in learned.goals) or "none"),
                            "", "Precedence links drawn (w_ji / strongest >= 0.1):", ""]
    lines += [f"- {a} -> {b}: {w:.2f}" for (a, b), w in zip(g["edges"], g["weights"])]
    rec.log("structure/summary", rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN))
