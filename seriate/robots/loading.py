"""Loading the generated URDFs into PyBullet the right way, with errors a user can act on.

``load`` passes ``URDF_USE_INERTIA_FROM_FILE`` (without it PyBullet recomputes every inertia
from the collision shapes, and links without any get ~1e-8 kg m^2) and turns a missing or
malformed file into :class:`~seriate.errors.ModelFileError`. ``link_frame`` returns a link's URDF
frame, also for the base, whose pose PyBullet reports at its centre of mass.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ModelFileError


def load(path: str | Path, position=(0.0, 0.0, 0.0), orientation=(0.0, 0.0, 0.0, 1.0), *,
         fixed_base: bool, client: int = 0) -> int:
    """Body id of the URDF at ``path`` loaded with its link frame at ``position`` [m] and
    ``orientation`` (quaternion x, y, z, w); robots take ``fixed_base=True``."""
    import pybullet as p

    f = Path(path)
    if not f.is_file():
        raise ModelFileError(f"robot or cup description {str(f)!r} does not exist")
    try:
        return p.loadURDF(str(f), list(position), list(orientation), useFixedBase=fixed_base,
                          flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
    except p.error as exc:
        raise ModelFileError(f"robot or cup description {str(f)!r} is malformed: {exc}") from None


def link_indices(body: int, client: int = 0) -> dict[str, int]:
    """PyBullet index of every link, by URDF link name (-1 for the base link)."""
    import pybullet as p

    out = {p.getBodyInfo(body, physicsClientId=client)[0].decode(): -1}
    for i in range(p.getNumJoints(body, physicsClientId=client)):
        out[p.getJointInfo(body, i, physicsClientId=client)[12].decode()] = i
    return out


def joint_indices(body: int, client: int = 0) -> dict[str, int]:
    """PyBullet index of every revolute joint, by URDF joint name."""
    import pybullet as p

    out = {}
    for i in range(p.getNumJoints(body, physicsClientId=client)):
        info = p.getJointInfo(body, i, physicsClientId=client)
        if info[2] == p.JOINT_REVOLUTE:
            out[info[1].decode()] = i
    return out


def link_frame(body: int, link: int, client: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """World position [m] (3,) and rotation (3, 3) of the URDF frame of ``link`` (-1: base)."""
    import pybullet as p

    if link < 0:
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
        local = p.getDynamicsInfo(body, -1, physicsClientId=client)[3:5]  # inertial in link
        pos, orn = p.multiplyTransforms(pos, orn, *p.invertTransform(*local))
    else:
        st = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=client)
        pos, orn = st[4], st[5]
    return np.array(pos), np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
