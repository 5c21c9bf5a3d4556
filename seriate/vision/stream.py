"""Record a FeatureFrame stream to one ``.npz`` file and replay it.

The file holds the per-frame arrays stacked along a first time axis (``t`` (T,), ``visible``
(T, n), ``units`` (T, n, 6, 3), ``colour_context``, ``motion_context``, ``skin``, ``positions``,
``gaze_origin`` / ``gaze_direction`` (T, 3)) and a JSON ``meta`` string: format version, object
ids, kinds, the recording's source and any caller metadata (e.g. the camera configuration).
Replayed frames carry ``source = "replay:<recorded source>"``. Missing, truncated or
inconsistent files raise :class:`~seriate.errors.DataFileError`.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from ..errors import DataFileError
from .frame import FeatureFrame

FORMAT = "seriate.featurestream/1"
_PER_OBJECT = {  # name: trailing shape after (T, n)
    "visible": (),
    "units": (6, 3),
    "colour_context": (3,),
    "motion_context": (3,),
    "skin": (),
    "positions": (3,),
}


class StreamRecorder:
    """Collects frames of one object set; ``save(path)`` writes them (atomically)."""

    def __init__(self, meta: dict[str, Any] | None = None):
        self.meta = dict(meta or {})
        self.frames: list[FeatureFrame] = []

    def add(self, frame: FeatureFrame) -> None:
        if self.frames and (frame.object_ids != self.frames[0].object_ids or frame.kinds != self.frames[0].kinds):
            raise DataFileError(
                f"frame at t = {frame.t} s has objects {frame.object_ids}, the stream has "
                f"{self.frames[0].object_ids}: one stream holds one object set"
            )
        self.frames.append(frame)

    def __len__(self) -> int:
        return len(self.frames)

    def save(self, path: str | Path) -> Path:
        return save_stream(path, self.frames, self.meta)


def save_stream(path: str | Path, frames: list[FeatureFrame], meta: dict[str, Any] | None = None) -> Path:
    if not frames:
        raise DataFileError("no frames to record: a feature stream needs at least one frame")
    f0 = frames[0]
    arrays = {
        "t": np.array([f.t for f in frames], dtype=float),
        "gaze_origin": np.stack([np.asarray(f.gaze_origin, dtype=float) for f in frames]),
        "gaze_direction": np.stack([np.asarray(f.gaze_direction, dtype=float) for f in frames]),
    }
    for name in _PER_OBJECT:
        arrays[name] = np.stack([np.asarray(getattr(f, name)) for f in frames])
    header = {
        "format": FORMAT,
        "object_ids": list(f0.object_ids),
        "kinds": list(f0.kinds),
        "source": f0.source,
        "meta": meta or {},
    }
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_suffix(path.suffix + ".npz")
    tmp = path.with_name(path.name + ".part")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tmp.open("wb") as fh:
            np.savez_compressed(fh, meta=np.array(json.dumps(header)), **arrays)
        os.replace(tmp, path)
    except OSError as exc:
        raise DataFileError(f"cannot write feature stream {str(path)!r}: {exc.strerror}") from None
    return path


def read_meta(path: str | Path) -> dict[str, Any]:
    """The stream's header: format, object_ids, kinds, source, meta."""
    return _load(path)[0]


def load_stream(path: str | Path) -> list[FeatureFrame]:
    header, arrays = _load(path)
    return list(_frames(header, arrays))


def replay(path: str | Path) -> Iterator[FeatureFrame]:
    """Frames of a recorded stream, in time order."""
    header, arrays = _load(path)
    yield from _frames(header, arrays)


def _frames(header: dict[str, Any], a: dict[str, np.ndarray]) -> Iterator[FeatureFrame]:
    ids, kinds = tuple(header["object_ids"]), tuple(header["kinds"])
    src = "replay:" + str(header["source"])
    for i in range(a["t"].shape[0]):
        yield FeatureFrame(
            t=float(a["t"][i]),
            object_ids=ids,
            kinds=kinds,
            visible=a["visible"][i].astype(bool),
            units=a["units"][i],
            colour_context=a["colour_context"][i],
            motion_context=a["motion_context"][i],
            skin=a["skin"][i].astype(bool),
            positions=a["positions"][i],
            gaze_origin=a["gaze_origin"][i],
            gaze_direction=a["gaze_direction"][i],
            source=src,
        )


def _load(path: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"feature stream {str(path)!r} does not exist")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise DataFileError(f"feature stream {str(path)!r} is truncated or not a .npz file ({exc})") from None
    try:
        header = json.loads(str(arrays.pop("meta")))
    except (KeyError, json.JSONDecodeError):
        raise DataFileError(f"feature stream {str(path)!r} has no readable 'meta' header") from None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise DataFileError(
            f"feature stream {str(path)!r} is not a {FORMAT} file (format {header.get('format')!r})"
            if isinstance(header, dict) else f"feature stream {str(path)!r} has a malformed header"
        )
    missing = [k for k in ("t", "gaze_origin", "gaze_direction", *_PER_OBJECT) if k not in arrays]
    if missing:
        raise DataFileError(f"feature stream {str(path)!r} lacks arrays {missing}")
    T, n = arrays["t"].shape[0], len(header.get("object_ids", []))
    if len(header.get("kinds", [])) != n:
        raise DataFileError(f"feature stream {str(path)!r}: {n} object ids but {len(header.get('kinds', []))} kinds")
    want = {"t": (T,), "gaze_origin": (T, 3), "gaze_direction": (T, 3)}
    want.update({k: (T, n) + s for k, s in _PER_OBJECT.items()})
    for k, shape in want.items():
        if arrays[k].shape != shape:
            raise DataFileError(
                f"feature stream {str(path)!r}: array {k!r} has shape {arrays[k].shape}, expected {shape}"
            )
    return header, arrays
