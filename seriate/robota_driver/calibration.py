"""The Robota arm's calibration: raw encoder counts <-> URDF joint angles, one record per joint.

A calibration file is JSON::

    {"format": "seriate-robota-calibration", "version": 1, "device_id": 1387297281,
     "joints": [{"name": "j1", "raw_min": 720, "raw_max": 3380, "raw_zero": 2048,
                 "direction": 1, "rad_per_count": 0.0015339807878856412}, ...]}

with, per joint, q = direction * (raw - raw_zero) * rad_per_count [rad]. Loading checks every
field (raw_min < raw_max, raw_zero inside, direction +-1, rad_per_count within
:data:`RAD_PER_COUNT_RANGE`); :meth:`RobotaCalibration.check_urdf` that its records name the
arm's joints in URDF order (:func:`urdf_joint_names`) and :meth:`RobotaCalibration.check_device`
that it belongs to the connected device.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..errors import ModelFileError
from ..paths import calibration_dir, urdf_dir
from .errors import CalibrationError
from .protocol import RAW_MAX

FORMAT = "seriate-robota-calibration"
VERSION = 1
_JOINT_KEYS = ("name", "raw_min", "raw_max", "raw_zero", "direction", "rad_per_count")
# [rad] per count: a full turn read with 16 bits (2 pi / 65536) to 10 bits (2 pi / 1024). The
# emulator's 12-bit encoders give 2 pi / 4096 = 0.00153; degrees per count (0.088 for 12 bits)
# are refused, as is anything that would make 4096 counts more than 4 turns.
RAD_PER_COUNT_RANGE = (2 * math.pi / 65536, 2 * math.pi / 1024)


def robota_urdf_path() -> Path:
    """The arm's URDF, whose actuated joints (in order) a calibration must list."""
    return urdf_dir() / "robota_arm.urdf"


def urdf_joint_names(urdf: str | os.PathLike | None = None) -> tuple[str, ...]:
    """Names of the URDF's actuated (non-fixed) joints, root to tip, children in file order.

    This is the order of the kinematic model (seriate.control.robot_model) and of a calibration's
    records. Raises ModelFileError if the file is missing or not a URDF.
    """
    path = Path(urdf) if urdf is not None else robota_urdf_path()
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise ModelFileError(f"the arm's URDF {str(path)!r} does not exist (run tools/generate_urdf.py)") from None
    except (OSError, ET.ParseError) as exc:
        raise ModelFileError(f"cannot read the arm's URDF {str(path)!r}: {exc}") from None
    joints = []  # (name, type, parent link, child link), file order
    for j in root.findall("joint"):
        parent, child = j.find("parent"), j.find("child")
        if not j.get("name") or parent is None or child is None:
            raise ModelFileError(f"{str(path)!r}: a <joint> lacks its name, <parent> or <child>")
        joints.append((j.get("name"), j.get("type", ""), parent.get("link"), child.get("link")))
    children = {c for _, _, _, c in joints}
    order: list[str] = []

    def walk(link: str) -> None:  # depth first from the root link, children in file order
        for name, kind, parent, child in joints:
            if parent == link:
                if kind != "fixed":
                    order.append(name)
                walk(child)

    for link in dict.fromkeys(p for _, _, p, _ in joints if p not in children):
        walk(link)
    return tuple(order)


@dataclass(frozen=True)
class JointCalibration:
    name: str
    raw_min: int  # [count] lowest allowed reading
    raw_max: int  # [count] highest allowed reading
    raw_zero: int  # [count] reading at URDF angle 0
    direction: int  # +1: the reading grows with the angle; -1: it falls
    rad_per_count: float  # [rad]

    @property
    def q_min(self) -> float:  # [rad]
        return min(self.to_q(self.raw_min), self.to_q(self.raw_max))

    @property
    def q_max(self) -> float:  # [rad]
        return max(self.to_q(self.raw_min), self.to_q(self.raw_max))

    def to_q(self, raw: float) -> float:
        return self.direction * (raw - self.raw_zero) * self.rad_per_count

    def to_raw(self, q: float) -> float:
        return self.raw_zero + self.direction * q / self.rad_per_count


@dataclass(frozen=True)
class RobotaCalibration:
    device_id: int
    joints: tuple[JointCalibration, ...]
    version: int = VERSION

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def q_min(self) -> np.ndarray:  # [rad]
        return np.array([j.q_min for j in self.joints])

    @property
    def q_max(self) -> np.ndarray:  # [rad]
        return np.array([j.q_max for j in self.joints])

    @property
    def raw_limits(self) -> tuple[tuple[int, int], ...]:
        return tuple((j.raw_min, j.raw_max) for j in self.joints)

    def to_q(self, raw) -> np.ndarray:
        """Joint angles [rad] from raw readings [count]."""
        return np.array([j.to_q(r) for j, r in zip(self.joints, raw)], dtype=float)

    def to_raw(self, q) -> np.ndarray:
        """Raw positions [count] (float, not rounded) for joint angles ``q`` [rad]."""
        return np.array([j.to_raw(float(x)) for j, x in zip(self.joints, q)], dtype=float)

    def check_device(self, device_id: int, n_joints: int, source: str = "calibration") -> None:
        """Raise CalibrationError unless this calibration is for the connected device."""
        if device_id != self.device_id:
            raise CalibrationError(
                f"{source} is for device id {self.device_id:#010x} but the connected arm is "
                f"{device_id:#010x}; calibrate this arm with tools/calibrate_robota.py"
            )
        if n_joints != self.n_joints:
            raise CalibrationError(f"{source} has {self.n_joints} joints but the arm has {n_joints}")

    def check_urdf(self, joint_names, source: str = "calibration", urdf: str = "the arm's URDF") -> None:
        """Raise CalibrationError unless the records name ``joint_names`` one each, in that order."""
        want, got = list(joint_names), [j.name for j in self.joints]
        if got == want:
            return
        if len(got) != len(want):
            raise CalibrationError(f"{source} has {len(got)} joints but the arm has {len(want)} in {urdf}: {want}")
        unknown = [n for n in got if n not in want]
        if unknown:
            raise CalibrationError(f"{source}: joint records {unknown} name no joint of {urdf}; its joints, in order: {want}")
        i = next(k for k, (g, w) in enumerate(zip(got, want)) if g != w)
        raise CalibrationError(
            f"{source}: joint records are out of order: record {i} is {got[i]!r} but joint {i} of {urdf} is "
            f"{want[i]!r}; one record per joint in URDF order: {want}")

    def to_dict(self) -> dict:
        return {"format": FORMAT, "version": self.version, "device_id": self.device_id,
                "joints": [asdict(j) for j in self.joints]}


def _int(source: str, where: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise CalibrationError(f"{source}: {where} = {value!r} must be a whole number")
    return value


def from_dict(data, source: str = "calibration") -> RobotaCalibration:
    """Validate plain data (as read from JSON); raise CalibrationError naming the bad field."""
    if not isinstance(data, dict):
        raise CalibrationError(f"{source}: expected a JSON object, got {type(data).__name__}")
    if data.get("format") != FORMAT:
        raise CalibrationError(f"{source}: 'format' must be {FORMAT!r}, got {data.get('format')!r}")
    version = data.get("version")
    if version != VERSION:
        raise CalibrationError(f"{source}: calibration version {version!r} is not supported (this seriate reads version {VERSION})")
    device_id = _int(source, "device_id", data.get("device_id"))
    if not 0 <= device_id < 2**32:
        raise CalibrationError(f"{source}: device_id {device_id} is not a 32-bit unsigned number")
    joints = data.get("joints")
    if not isinstance(joints, list) or not joints:
        raise CalibrationError(f"{source}: 'joints' must be a non-empty list")
    out = []
    for i, j in enumerate(joints):
        where = f"joints[{i}]"
        if not isinstance(j, dict):
            raise CalibrationError(f"{source}: {where} must be an object")
        missing = [k for k in _JOINT_KEYS if k not in j]
        extra = sorted(set(j) - set(_JOINT_KEYS))
        if missing or extra:
            raise CalibrationError(f"{source}: {where} has missing keys {missing} or unknown keys {extra}; expected {list(_JOINT_KEYS)}")
        name = j["name"]
        if not isinstance(name, str) or not name:
            raise CalibrationError(f"{source}: {where}.name must be a non-empty string")
        lo = _int(source, f"{where}.raw_min", j["raw_min"])
        hi = _int(source, f"{where}.raw_max", j["raw_max"])
        zero = _int(source, f"{where}.raw_zero", j["raw_zero"])
        direction = _int(source, f"{where}.direction", j["direction"])
        rpc = j["rad_per_count"]
        if not 0 <= lo < hi <= RAW_MAX:
            raise CalibrationError(f"{source}: {where} ({name}) needs 0 <= raw_min < raw_max <= {RAW_MAX}, got {lo}..{hi}")
        if not lo <= zero <= hi:
            raise CalibrationError(f"{source}: {where} ({name}) raw_zero {zero} is outside its range {lo}..{hi}")
        if direction not in (1, -1):
            raise CalibrationError(f"{source}: {where} ({name}) direction must be 1 or -1, got {direction}")
        rlo, rhi = RAD_PER_COUNT_RANGE
        if isinstance(rpc, bool) or not isinstance(rpc, (int, float)) or not math.isfinite(rpc) or not rlo <= rpc <= rhi:
            raise CalibrationError(
                f"{source}: {where} ({name}) rad_per_count must be a number of radians in [{rlo:.4g}, {rhi:.4g}] "
                f"(2 pi/65536 .. 2 pi/1024: a turn read with 16 to 10 bits), got {rpc!r}")
        out.append(JointCalibration(name, lo, hi, zero, direction, float(rpc)))
    names = [j.name for j in out]
    if len(set(names)) != len(names):
        raise CalibrationError(f"{source}: joint names repeat: {names}")
    return RobotaCalibration(device_id=device_id, joints=tuple(out), version=version)


def load_calibration(path: str | os.PathLike) -> RobotaCalibration:
    """Read and validate a calibration file; every problem is a CalibrationError."""
    p = Path(path)
    source = f"calibration file {str(p)!r}"
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CalibrationError(f"{source} does not exist; run tools/calibrate_robota.py --port PORT to make one") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CalibrationError(f"cannot read {source}: {exc}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CalibrationError(f"{source} is not valid JSON (line {exc.lineno}: {exc.msg})") from None
    return from_dict(data, source)


def save_calibration(cal: RobotaCalibration, path: str | os.PathLike) -> Path:
    """Write atomically (temporary file in the same folder, then os.replace)."""
    p = Path(path)
    from_dict(cal.to_dict(), "calibration to save")  # never write an invalid file
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=p.name + ".", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(cal.to_dict(), fh, indent=2)
            fh.write("\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return p


def default_calibration_path(device_id: int) -> Path:
    """Where tools/calibrate_robota.py writes the calibration of ``device_id`` by default."""
    return calibration_dir() / f"robota_{device_id:08x}.json"


def find_calibration(device_id: int) -> Path:
    """The calibration file for ``device_id`` among the project's files (``calibration/``).

    ``robota_<id>.json`` first, then any file there whose ``device_id`` matches (such as the
    shipped ``robota_emulator.json``). Raises CalibrationError if there is none.
    """
    folder = calibration_dir()
    first = default_calibration_path(device_id)
    if first.is_file():
        return first
    for p in sorted(folder.glob("*.json")):
        try:
            if json.loads(p.read_text(encoding="utf-8")).get("device_id") == device_id:
                return p
        except (OSError, ValueError, AttributeError):
            continue
    raise CalibrationError(
        f"no calibration for device {device_id:#010x} in {str(folder)!r}; run "
        f"tools/calibrate_robota.py --port PORT, or pass --calibration FILE"
    )
