"""The demonstration log: a time series per control step plus an event list (docs/demo_log.md).

``demo_log.npz`` (numpy arrays; T control steps, N cups, J = 30 joints in
``seriate.robots.HUMANOID_JOINTS`` order, H = 4 hands in ``HANDS`` order)::

    t            (T,)       [s] simulated time after the step
    cup_pos      (T, N, 3)  [m] cup frames (centre of the underside), world
    cup_quat     (T, N, 4)  cup orientations, quaternion xyzw
    hand_pos     (T, H, 3)  [m] palm (grasp) frames, world
    hand_quat    (T, H, 4)  palm orientations, xyzw
    q_caretaker  (T, J)     [rad] measured joint positions
    q_child      (T, J)     [rad]
    gaze_target  (T, 3)     [m] the point the caretaker looks at (NaN: none)
    move         (T,)       index of the move under way (-1: none)
    held         (T, H)     index of the cup each hand holds (-1: none)
    cup_names, hand_names, joint_names: the labels of the axes above

``events.json``: ``[{"t": s, "kind": "grasp" | "release" | "nest" | "utterance", ...}, ...]`` in
time order (utterances: the caretaker's narration, ``seriate.speech.narrator``).
Files are written deterministically: the same run gives byte-identical files.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pybullet as p

from ..errors import DataFileError
from ..robots import HUMANOID_JOINTS

HANDS = ("caretaker.left", "caretaker.right", "child.left", "child.right")
LOG_FILE = "demo_log.npz"
EVENTS_FILE = "events.json"
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)
_FIELDS = ("t", "cup_pos", "cup_quat", "hand_pos", "hand_quat", "q_caretaker", "q_child",
           "gaze_target", "move", "held")


class DemoLog:
    """Collects one row per control step (``record``) and the events (``event``)."""

    def __init__(self, scene):
        self.scene = scene
        self.rows: dict[str, list] = {k: [] for k in _FIELDS}
        self.events: list[dict] = []
        self.gaze_target: np.ndarray | None = None
        self.move = -1
        self._cups = [(c.body_id, p.invertTransform(c.inertial_pos, c.inertial_orn)) for c in scene.cups]
        self._hands = []
        for h in HANDS:
            robot, side = h.split(".")
            self._hands.append((robot, side, scene.palm_link(robot, side)))
        self._joint_ids = {
            r: [b.joint_index[j] for j in HUMANOID_JOINTS] for r, b in scene.robots.items()
        }
        self._cup_index = {c.name: c.index for c in scene.cups}

    def record(self, scene=None) -> None:
        """Append the current state (call after every control step)."""
        s, c = self.scene, self.scene.client
        pos, quat = [], []
        for bid, (ip, io_) in self._cups:
            bp, bo = p.getBasePositionAndOrientation(bid, physicsClientId=c)
            wp, wo = p.multiplyTransforms(bp, bo, ip, io_)
            pos.append(wp)
            quat.append(wo)
        hp, hq, held = [], [], []
        by_robot: dict[str, list] = {}
        for robot, side, link in self._hands:
            by_robot.setdefault(robot, []).append(link)
        states = {
            r: p.getLinkStates(s.robots[r].body_id, links, computeForwardKinematics=True, physicsClientId=c)
            for r, links in by_robot.items()
        }
        counters = {r: 0 for r in by_robot}
        for robot, side, _ in self._hands:
            st = states[robot][counters[robot]]
            counters[robot] += 1
            hp.append(st[4])
            hq.append(st[5])
            g = s.grasps.get((robot, side))
            held.append(self._cup_index[g[0]] if g else -1)
        r = self.rows
        r["t"].append(s.time)
        r["cup_pos"].append(pos)
        r["cup_quat"].append(quat)
        r["hand_pos"].append(hp)
        r["hand_quat"].append(hq)
        for robot, key in (("caretaker", "q_caretaker"), ("child", "q_child")):
            js = p.getJointStates(s.robots[robot].body_id, self._joint_ids[robot], physicsClientId=c)
            r[key].append([x[0] for x in js])
        r["gaze_target"].append(self.gaze_target if self.gaze_target is not None else (np.nan,) * 3)
        r["move"].append(self.move)
        r["held"].append(held)

    def event(self, kind: str, **data) -> dict:
        e = {"t": round(self.scene.time, 6), "kind": kind, **data}
        self.events.append(e)
        return e

    def utter(self, event: dict) -> None:
        """An utterance event (it may start a little before its event: kept in time order at save)."""
        self.events.append(event)

    def arrays(self) -> dict[str, np.ndarray]:
        n, h = len(self.scene.cups), len(HANDS)
        shapes = {"cup_pos": (n, 3), "cup_quat": (n, 4), "hand_pos": (h, 3), "hand_quat": (h, 4),
                  "q_caretaker": (len(HUMANOID_JOINTS),), "q_child": (len(HUMANOID_JOINTS),),
                  "gaze_target": (3,), "held": (h,)}
        out = {}
        for k in _FIELDS:
            dtype = np.int32 if k in ("move", "held") else np.float64
            a = np.array(self.rows[k], dtype=dtype)
            out[k] = a.reshape((len(self.rows[k]),) + shapes.get(k, ()))
        out["cup_names"] = np.array([c.name for c in self.scene.cups])
        out["hand_names"] = np.array(HANDS)
        out["joint_names"] = np.array(HUMANOID_JOINTS)
        return out

    def save(self, folder: str | Path) -> tuple[Path, Path]:
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        log_path = folder / LOG_FILE
        write_npz(log_path, self.arrays())
        ev_path = folder / EVENTS_FILE
        events = sorted(self.events, key=lambda e: e["t"])  # stable: the others are in order already
        ev_path.write_text(json.dumps(events, indent=1) + "\n")
        return log_path, ev_path


def write_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez_compressed`` with fixed member dates, so equal arrays give equal bytes."""
    with zipfile.ZipFile(path, "w") as zf:
        for name, arr in arrays.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.ascontiguousarray(arr), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, buf.getvalue())


def load_log(folder: str | Path) -> tuple[dict[str, np.ndarray], list[dict]]:
    """Read ``demo_log.npz`` and ``events.json`` from a run folder (DataFileError if unreadable)."""
    folder = Path(folder)
    try:
        with np.load(folder / LOG_FILE, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        events = json.loads((folder / EVENTS_FILE).read_text())
    except FileNotFoundError as exc:
        raise DataFileError(f"demonstration log missing: {exc.filename}") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise DataFileError(f"demonstration log in {str(folder)!r} is unreadable or truncated: {exc}") from None
    missing = [k for k in _FIELDS if k not in arrays]
    if missing:
        raise DataFileError(f"demonstration log in {str(folder)!r} lacks {', '.join(missing)}")
    return arrays, events


__all__ = ["DemoLog", "HANDS", "LOG_FILE", "EVENTS_FILE", "load_log", "write_npz"]
