"""A robot's kinematics on Pinocchio, loaded from a URDF with errors a user can act on."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ControlError, ModelFileError


@dataclass
class RobotModel:
    """Pinocchio model and data of one robot, with names and limits as numpy arrays.

    q is Pinocchio's configuration vector (``model.nq``); for the project's robots (revolute
    joints only, fixed base) it has one entry per joint, in ``joint_names`` order.
    """

    urdf_path: Path
    model: object  # pinocchio.Model
    data: object  # pinocchio.Data
    joint_names: tuple[str, ...]
    q_min: np.ndarray  # [rad]
    q_max: np.ndarray  # [rad]
    v_max: np.ndarray  # [rad] / [s]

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
        names = tuple(model.names[1:])
        return cls(
            urdf_path=p,
            model=model,
            data=model.createData(),
            joint_names=names,
            q_min=np.array(model.lowerPositionLimit, dtype=float),
            q_max=np.array(model.upperPositionLimit, dtype=float),
            v_max=np.array(model.velocityLimit, dtype=float),
        )

    def joint_indices(self, controlled_joints) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
        """Validate the joints a solver controls; return (names, indices in q, indices in v).

        Raises ControlError for an empty or repeated list, an unknown joint, or a joint with
        more than one degree of freedom (the solvers drive 1-DOF joints only).
        """
        model = self.model
        names = tuple(controlled_joints)
        if not names:
            raise ControlError("the solver needs at least one joint to control")
        if len(set(names)) != len(names):
            raise ControlError(f"controlled joints are listed twice: {sorted(names)}")
        idx_q, idx_v = [], []
        for name in names:
            if not model.existJointName(name):
                raise ControlError(
                    f"{self.urdf_path.name} has no joint {name!r}; joints: {', '.join(self.joint_names)}"
                )
            j = model.joints[model.getJointId(name)]
            if j.nq != 1 or j.nv != 1:
                raise ControlError(
                    f"joint {name!r} has {j.nq} configuration coordinates; the solvers drive "
                    "1-DOF revolute or prismatic joints only"
                )
            idx_q.append(j.idx_q)
            idx_v.append(j.idx_v)
        return names, np.array(idx_q), np.array(idx_v)

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise ModelFileError(f"{self.urdf_path.name} has no frame named {name!r}")
        return int(self.model.getFrameId(name))

    def frame_pose(self, q: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Position [m] (3,) and rotation (3, 3) of frame ``name`` in the robot's base frame."""
        import pinocchio as pin

        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        oMf = self.data.oMf[self.frame_id(name)]
        return np.array(oMf.translation), np.array(oMf.rotation)
