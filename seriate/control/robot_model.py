"""A robot's kinematics on Pinocchio, loaded from a URDF (or taken as a built model) with errors
a user can act on.

Pinocchio's configuration ``q`` (``model.nq``) is not always one number per joint: a continuous
joint (a revolute joint without limits, ``JointModelRUB*``) holds ``(cos theta, sin theta)``
with one velocity (``nq = 2``, ``nv = 1``). :class:`JointCoordinates` maps the controlled joints
between ``q`` and one coordinate per joint (the angle of a continuous joint), which is what the
solvers' steps, limits and posture are written in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ControlError, ModelFileError


@dataclass
class RobotModel:
    """Pinocchio model and data of one robot, with names and limits as numpy arrays.

    q is Pinocchio's configuration vector (``model.nq``); q_min, q_max are its bounds (for a
    continuous joint they bound cos and sin, not the angle, and the solvers ignore them).
    """

    urdf_path: Path | None  # None: a model built in code (from_model)
    model: object  # pinocchio.Model
    data: object  # pinocchio.Data
    joint_names: tuple[str, ...]
    q_min: np.ndarray  # [rad]
    q_max: np.ndarray  # [rad]
    v_max: np.ndarray  # [rad] / [s]
    name: str = "robot"  # how errors name the robot (the URDF's file name)

    @classmethod
    def from_urdf(cls, urdf_path: str | Path) -> "RobotModel":
        import pinocchio as pin

        p = Path(urdf_path)
        if not p.is_file():
            raise ModelFileError(f"robot description {str(p)!r} does not exist")
        try:
            model = pin.buildModelFromUrdf(str(p))
        except (RuntimeError, ValueError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise ModelFileError(f"robot description {str(p)!r} is malformed: {first}") from None
        robot = cls.from_model(model, name=p.name)
        robot.urdf_path = p
        return robot

    @classmethod
    def from_model(cls, model, name: str | None = None) -> "RobotModel":
        """A robot from an existing ``pinocchio.Model`` (a reduced model, a model built in code).

        The model is used as it is (not copied); ``name`` names it in error messages (default:
        ``model.name``).
        """
        import pinocchio as pin

        if not isinstance(model, pin.Model):
            raise ControlError(f"RobotModel.from_model needs a pinocchio.Model, got {type(model).__name__}")
        if model.njoints < 2:
            raise ControlError(f"pinocchio model {model.name!r} has no joints")
        return cls(
            urdf_path=None,
            model=model,
            data=model.createData(),
            joint_names=tuple(model.names[1:]),
            q_min=np.array(model.lowerPositionLimit, dtype=float),
            q_max=np.array(model.upperPositionLimit, dtype=float),
            v_max=np.array(model.velocityLimit, dtype=float),
            name=name or model.name or "robot",
        )

    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration (nq,): zero angles, cos = 1 for continuous joints."""
        import pinocchio as pin

        return np.array(pin.neutral(self.model))

    def joint_indices(self, controlled_joints, continuous: bool = False
                      ) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
        """Validate the joints a solver controls; return (names, indices in q, indices in v).

        Raises ControlError for an empty or repeated list, an unknown joint, or a joint with
        more than one degree of freedom. Continuous joints (nq = 2, nv = 1; their index in q is
        that of the cosine) are accepted with ``continuous``, refused otherwise.
        """
        return self.coordinates(controlled_joints, continuous)[:3]

    def coordinates(self, controlled_joints, continuous: bool = True) -> tuple:
        """(names, indices in q, indices in v, :class:`JointCoordinates`) of the controlled joints."""
        model = self.model
        names = tuple(controlled_joints)
        if not names:
            raise ControlError("the solver needs at least one joint to control")
        if len(set(names)) != len(names):
            raise ControlError(f"controlled joints are listed twice: {sorted(names)}")
        idx_q, idx_v, cont = [], [], []
        for name in names:
            if not model.existJointName(name):
                raise ControlError(f"{self.name} has no joint {name!r}; joints: {', '.join(self.joint_names)}")
            j = model.joints[model.getJointId(name)]
            is_cont = j.nq == 2 and j.nv == 1  # Pinocchio's unbounded revolute: (cos, sin)
            if j.nv != 1 or not (j.nq == 1 or (continuous and is_cont)):
                kind = "a continuous joint" if is_cont else f"a joint with {j.nq} configuration coordinates"
                raise ControlError(
                    f"joint {name!r} is {kind}; this solver drives 1-DOF revolute or prismatic "
                    f"joints{' and continuous joints' if continuous else ' only'}"
                )
            idx_q.append(j.idx_q)
            idx_v.append(j.idx_v)
            cont.append(is_cont)
        iq, iv = np.array(idx_q), np.array(idx_v)
        return names, iq, iv, JointCoordinates(iq, np.array(cont, dtype=bool))

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            frames = ", ".join(f.name for f in self.model.frames if f.name != "universe")
            raise ModelFileError(f"{self.name} has no frame named {name!r}; frames: {frames}")
        return int(self.model.getFrameId(name))

    def frame_pose(self, q: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Position [m] (3,) and rotation (3, 3) of frame ``name`` in the robot's base frame."""
        import pinocchio as pin

        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        oMf = self.data.oMf[self.frame_id(name)]
        return np.array(oMf.translation), np.array(oMf.rotation)


class JointCoordinates:
    """One coordinate per controlled joint [rad or m] <-> Pinocchio's configuration q (nq,).

    A 1-DOF joint's coordinate is its entry of q; a continuous joint's is its angle
    ``atan2(sin, cos)`` in (-pi, pi], written back as ``(cos, sin)`` (what ``pin.integrate``
    does for that joint). ``any``: some controlled joint is continuous.
    """

    def __init__(self, idx_q: np.ndarray, continuous: np.ndarray):
        self.idx_q = idx_q
        self.continuous = continuous
        self.any = bool(continuous.any())
        self._plain = np.flatnonzero(~continuous)
        self._iq_plain = idx_q[~continuous]
        self._cont = np.flatnonzero(continuous)
        self._iq_cos = idx_q[continuous]
        # per joint (index in q, index of the sine in q for a continuous joint, else 0)
        self._items = [(i, i + 1 if c else 0) for i, c in zip(idx_q.tolist(), continuous.tolist())]

    def get_list(self, q: list) -> list:
        """The same from q as a list of Python floats (math.atan2: the numbers of :meth:`get`)."""
        atan2 = math.atan2
        return [atan2(q[j], q[i]) if j else q[i] for i, j in self._items]

    def put_list(self, q: list, x: list) -> None:
        """Write the coordinates x (a list of n) into q, a list of nq Python floats (in place)."""
        cos, sin = math.cos, math.sin
        for (i, j), v in zip(self._items, x):
            if j:
                q[i] = cos(v)
                q[j] = sin(v)
            else:
                q[i] = v

    def get(self, q: np.ndarray) -> np.ndarray:
        """(n,) coordinates of the controlled joints at q."""
        if not self.any:
            return q[self.idx_q]
        x = q[self.idx_q]
        x[self._cont] = np.arctan2(q[self._iq_cos + 1], q[self._iq_cos])
        return x

    def put(self, q: np.ndarray, x: np.ndarray) -> None:
        """Write the coordinates x (n,) of the controlled joints into q (in place)."""
        if not self.any:
            q[self.idx_q] = x
            return
        q[self._iq_plain] = x[self._plain]
        a = x[self._cont]
        q[self._iq_cos] = np.cos(a)
        q[self._iq_cos + 1] = np.sin(a)

    def difference(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """a - b (n,), the angle of a continuous joint wrapped into [-pi, pi)."""
        d = a - b
        if self.any:
            c = self._cont
            d[c] = (d[c] + np.pi) % (2.0 * np.pi) - np.pi
        return d
