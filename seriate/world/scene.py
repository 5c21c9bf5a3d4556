"""The simulated world in PyBullet: a table, N nesting cups, a caretaker and a child humanoid.

World frame: origin on the floor under the table centre, +Z up. The caretaker sits at -X facing
+X, the child at +X facing -X, so the caretaker's hands and the cups lie in the child's view
(paper, section 4 and figure 1a). Both humanoids are fixed at the hips, gravity on, every joint
under position control; the child's gaze posture (eyes on the cups' area) is held that way.

Robots act on the cups only through grasp constraints: their links collide with nothing (as in
the paper's simulation, "there is no collision avoidance module" and ground contact is not
modelled), while cups collide with each other and with the table. Joints are set with
``resetJointState`` only here, at build; afterwards they move only by motor commands. A robot
sleeps from the end of the build until its first command (``Scene.sleep_idle_robots``): the one
that only sits through a phase of an episode costs no physics.
The scene never renders (the vision package does).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pybullet as p

from ..errors import ModelFileError, SeriateError
from ..paths import urdf_dir
from ..robots import EYE_LINK, HAND_LINK, HUMANOID_JOINTS, PALM_LINK, CupSpec, cup_spec
from .config import WorldConfig
from .display import display_problem

ROBOTS = ("caretaker", "child")
SIDES = ("left", "right")
ROBOT_FILES = {"caretaker": "humanoid_caretaker.urdf", "child": "humanoid_child.urdf"}
TABLE_RGBA = (0.62, 0.45, 0.28, 1.0)
CONTACT_REST = 0.001  # [m] bodies rest about this far above what they stand on (contact margin)


class SceneError(SeriateError):
    """The scene cannot be built as configured (for example a GUI without a display)."""


@dataclass(frozen=True)
class CupBody:
    """Cup ``index`` (0 = smallest) in the scene; its URDF frame is at the floor's underside."""

    name: str
    index: int
    body_id: int
    spec: CupSpec
    inertial_pos: tuple[float, float, float]  # com frame in the cup frame [m]
    inertial_orn: tuple[float, float, float, float]


@dataclass
class RobotBody:
    """A humanoid in the scene; ``base_*`` is the pelvis (URDF root) frame in the world."""

    name: str
    body_id: int
    urdf_path: Path
    base_position: np.ndarray  # (3,) [m]
    base_orientation: np.ndarray  # (4,) quaternion xyzw
    joint_index: dict[str, int]  # joint name -> pybullet joint index
    link_index: dict[str, int]  # link name -> pybullet link index (-1: base)
    max_force: dict[str, float]  # joint name -> servo force limit [N m]
    base_rotation: np.ndarray = field(init=False)  # (3, 3)

    def __post_init__(self):
        self.base_rotation = np.array(p.getMatrixFromQuaternion(self.base_orientation)).reshape(3, 3)

    def to_base(self, point: np.ndarray) -> np.ndarray:
        """World point [m] -> robot base frame."""
        return self.base_rotation.T @ (np.asarray(point, dtype=float) - self.base_position)

    def to_world(self, point: np.ndarray) -> np.ndarray:
        """Robot base frame point [m] -> world."""
        return self.base_rotation @ np.asarray(point, dtype=float) + self.base_position

    def rotation_to_base(self, R: np.ndarray) -> np.ndarray:
        return self.base_rotation.T @ R

    def rotation_to_world(self, R: np.ndarray) -> np.ndarray:
        return self.base_rotation @ R


class Scene:
    """A built world. Use :func:`build_scene`; ``close()`` disconnects the physics client."""

    def __init__(self, cfg: WorldConfig, client: int):
        self.cfg = cfg
        self.client = client
        self.dt = cfg.time_step  # [s]
        self.time = 0.0  # [s] simulated time since the scene was built
        self.steps = 0
        self.table_id = -1
        self.table_top_z = cfg.table_height  # [m]
        self.cups: list[CupBody] = []
        self.robots: dict[str, RobotBody] = {}
        self.grasps: dict[tuple[str, str], tuple[str, int]] = {}  # (robot, side) -> (cup, constraint)
        self._rest_probe: dict[int, tuple[np.ndarray, tuple, float]] = {}  # body -> (pos, orn, time)
        self._holds_nest: dict[tuple[str, str], bool] = {}  # (robot, side) -> its cup touches others
        self._substeps = 0  # physics sub-steps per time step now (0: one step, PyBullet's default)
        self._motor_args: dict[tuple, tuple] = {}  # (robot, joint names) -> command's fixed lists
        self._idle: set[str] = set()  # robots asleep since the build, never commanded (sleep_idle_robots)

    @staticmethod
    def build(cfg: WorldConfig, gui: bool = False, cup_positions: np.ndarray | None = None) -> "Scene":
        """Same as :func:`build_scene`."""
        return build_scene(cfg, gui, cup_positions)

    # -- stepping ---------------------------------------------------------------------------
    def steps_per_control(self, rate: float) -> int:
        """Physics steps per control step for a servo running at ``rate`` [Hz]: the physics rate
        must be a whole multiple of it (a controller is only ever sampled on physics steps)."""
        steps = round(1.0 / (rate * self.dt)) if rate > 0 else 0
        if steps < 1 or abs(steps * rate * self.dt - 1.0) > 1e-6:
            raise SeriateError(
                f"a control rate of {rate:g} Hz does not divide the physics rate {1.0 / self.dt:g} Hz "
                f"(world.time_step = {self.dt:g} s): use {1.0 / self.dt:g} Hz divided by a whole number")
        return steps

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` time steps."""
        for _ in range(n):
            p.stepSimulation(physicsClientId=self.client)
        self.steps += n
        self.time = self.steps * self.dt

    def close(self) -> None:
        if self.client >= 0:
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
            self.client = -1

    def __enter__(self) -> "Scene":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- lookup -----------------------------------------------------------------------------
    def cup(self, name: str) -> CupBody:
        for c in self.cups:
            if c.name == name:
                return c
        raise KeyError(f"no cup {name!r} in the scene; cups: {[c.name for c in self.cups]}")

    def hand_link(self, robot: str, side: str) -> int:
        """PyBullet link index of the hand (the skin-coloured geometry) of ``robot``."""
        return self.robots[robot].link_index[HAND_LINK[side]]

    def palm_link(self, robot: str, side: str) -> int:
        """PyBullet link index of the palm (grasp) frame of ``robot``."""
        return self.robots[robot].link_index[PALM_LINK[side]]

    def eye_link(self, robot: str, side: str) -> int:
        """PyBullet link index of an eye (camera frame: optical axis +X, image up +Z)."""
        return self.robots[robot].link_index[EYE_LINK[side]]

    # -- poses ------------------------------------------------------------------------------
    def cup_pose(self, cup: CupBody) -> tuple[np.ndarray, np.ndarray]:
        """Position [m] and quaternion xyzw of the cup frame (centre of the floor's underside)."""
        pos, orn = p.getBasePositionAndOrientation(cup.body_id, physicsClientId=self.client)
        inv_pos, inv_orn = p.invertTransform(cup.inertial_pos, cup.inertial_orn)
        wp, wo = p.multiplyTransforms(pos, orn, inv_pos, inv_orn)
        return np.array(wp), np.array(wo)

    def link_pose(self, robot: str, link: int) -> tuple[np.ndarray, np.ndarray]:
        """World position [m] and quaternion xyzw of a robot link's URDF frame."""
        body = self.robots[robot]
        if link < 0:
            return body.base_position.copy(), body.base_orientation.copy()
        s = p.getLinkState(body.body_id, link, computeForwardKinematics=True, physicsClientId=self.client)
        return np.array(s[4]), np.array(s[5])

    def joint_positions(self, robot: str, names: tuple[str, ...] = HUMANOID_JOINTS) -> np.ndarray:
        """Measured joint positions [rad] of ``robot`` in the order of ``names``."""
        body = self.robots[robot]
        states = p.getJointStates(body.body_id, [body.joint_index[n] for n in names],
                                  physicsClientId=self.client)
        return np.array([s[0] for s in states])

    # -- actuation --------------------------------------------------------------------------
    def command(self, robot: str, names: tuple[str, ...], q: np.ndarray, dq: np.ndarray | None = None) -> None:
        """Position-control targets [rad] (and target velocities [rad/s], default 0) for the
        joints ``names`` of ``robot``. With the velocity of the reference the servo follows a
        moving reference smoothly instead of braking towards each new target."""
        body = self.robots[robot]
        if robot in self._idle:  # its first command since the build: it moves from now on
            self._idle.discard(robot)
            p.changeDynamics(body.body_id, -1, activationState=p.ACTIVATION_STATE_WAKE_UP
                             | p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=self.client)
        key = (robot, tuple(names))
        fixed = self._motor_args.get(key)
        if fixed is None:  # the per-joint arguments that never change (a servo sends every physics step)
            n = len(names)
            fixed = self._motor_args[key] = (
                [body.joint_index[j] for j in names], [body.max_force[j] for j in names],
                [self.cfg.motor_gain] * n, [self.cfg.motor_damping] * n, [0.0] * n)
        joints, forces, kp, kd, zeros = fixed
        p.setJointMotorControlArray(
            body.body_id, joints, p.POSITION_CONTROL,
            targetPositions=np.asarray(q, dtype=float).tolist(),
            targetVelocities=zeros if dq is None else np.asarray(dq, dtype=float).tolist(),
            forces=forces, positionGains=kp, velocityGains=kd, physicsClientId=self.client,
        )

    def grasp(self, robot: str, side: str, cup: CupBody) -> int:
        """Fix ``cup`` to the palm of ``robot``'s ``side`` hand where it is now; constraint id."""
        if (robot, side) in self.grasps:
            raise SceneError(f"{robot}'s {side} hand already holds {self.grasps[(robot, side)][0]}")
        body = self.robots[robot]
        palm = self.palm_link(robot, side)
        pp, po = self.link_pose(robot, palm)
        cp, co = p.getBasePositionAndOrientation(cup.body_id, physicsClientId=self.client)
        inv_pp, inv_po = p.invertTransform(pp, po)
        rel_p, rel_o = p.multiplyTransforms(inv_pp, inv_po, cp, co)  # cup com frame in the palm frame
        cid = p.createConstraint(
            body.body_id, palm, cup.body_id, -1, p.JOINT_FIXED, (0, 0, 0),
            parentFramePosition=rel_p, childFramePosition=(0, 0, 0),
            parentFrameOrientation=rel_o, childFrameOrientation=(0, 0, 0, 1),
            physicsClientId=self.client,
        )
        p.changeConstraint(cid, maxForce=self.cfg.grasp_force, physicsClientId=self.client)
        self.grasps[(robot, side)] = (cup.name, cid)
        self.wake(cup)
        cups = {c.body_id for c in self.cups}
        self._holds_nest[(robot, side)] = any(
            cp[2] in cups for cp in p.getContactPoints(bodyA=cup.body_id, physicsClientId=self.client))
        self._sub_step()
        return cid

    def release(self, robot: str, side: str) -> str | None:
        """Remove the grasp constraint of that hand; the name of the cup it held (or None)."""
        held = self.grasps.pop((robot, side), None)
        if held is None:
            return None
        p.removeConstraint(held[1], physicsClientId=self.client)
        self.wake(self.cup(held[0]))
        self._holds_nest.pop((robot, side), None)
        self._sub_step()
        return held[0]

    def _sub_step(self) -> None:
        """``world.nest_substeps`` physics sub-steps per time step while a hand holds a cup that
        touches other cups (a nest, or a cup lifted out of one), a single step otherwise. A carried
        nest is a stack of contacts hanging from a constraint; at 120 Hz its inner cups crept
        through the carried cup's floor (~5 mm in 1 s of a carry: the 8-cup standard seriation
        failed in 3 of 4 runs with its cups shifted by 0.5 mm; a 3 mm floor or 50 solver
        iterations did not help), at 240 Hz they hold (20 of 20, tests/test_demo_robustness.py).
        Sub-stepping only then spends the finer step only where it is needed (a 5-cup seriation
        costs ~55 % more CPU at 240 Hz throughout)."""
        k = self.cfg.nest_substeps if any(self._holds_nest.values()) else 0  # 0: PyBullet's one step
        if k != self._substeps:
            p.setPhysicsEngineParameter(numSubSteps=k, physicsClientId=self.client)
            self._substeps = k

    def sleep_idle_robots(self) -> None:
        """Put every robot not yet commanded to sleep, holding its build posture, until its first
        :meth:`command` wakes it for good. In each phase of an episode one humanoid only sits
        (the child while the caretaker demonstrates, the caretaker while the child imitates),
        yet its 30 joint servos cost as much physics per step as the acting one's (~0.2 ms of
        the ~0.47 ms a step costs with every cup asleep). Its links collide with nothing, so
        freezing it changes nothing that touches a cup; it is at rest after the build's settle."""
        for name, body in self.robots.items():
            p.changeDynamics(body.body_id, -1, activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING,
                             physicsClientId=self.client)
            p.changeDynamics(body.body_id, -1, activationState=p.ACTIVATION_STATE_SLEEP, physicsClientId=self.client)
            self._idle.add(name)

    def wake(self, cup: CupBody) -> None:
        """Wake ``cup``: a sleeping cup is frozen until something moving touches it."""
        p.changeDynamics(cup.body_id, -1, activationState=p.ACTIVATION_STATE_WAKE_UP,
                         physicsClientId=self.client)

    def sleep_resting(self) -> list[str]:
        """Put the cups at rest to sleep now instead of after Bullet's 2 s: a resting nest of
        compound cups then costs nothing until something moving touches it (which wakes it).
        Only when every cup not held, and not in a pile touching a held cup, is at rest: slower
        than ``rest_speed`` / ``rest_spin`` now, or settled (a nest whose inner cups rock on the
        contacts but go nowhere: moved at most ``rest_drift`` / ``rest_turn`` since the probe
        taken at least ``rest_window`` ago). Returns the names of the cups put to sleep."""
        c = self.client
        bodies = {cup.body_id for cup in self.cups}
        moving = {self.cup(name).body_id for name, _ in self.grasps.values()}
        todo = list(moving)
        while todo:  # the pile connected to a held cup moves with it
            b = todo.pop()
            for cp in p.getContactPoints(bodyA=b, physicsClientId=c):
                if cp[2] in bodies and cp[2] not in moving:
                    moving.add(cp[2])
                    todo.append(cp[2])
        rest, at_rest = [], True
        for cup in self.cups:
            if cup.body_id in moving:
                self._rest_probe.pop(cup.body_id, None)
                continue
            if not self._resting(cup.body_id):
                at_rest = False
            rest.append(cup)
        if not at_rest:
            return []
        for cup in rest:
            p.changeDynamics(cup.body_id, -1, activationState=p.ACTIVATION_STATE_SLEEP, physicsClientId=c)
        return [cup.name for cup in rest]

    def _resting(self, body: int) -> bool:
        c, cfg = self.client, self.cfg
        v, w = p.getBaseVelocity(body, physicsClientId=c)
        slow = max(map(abs, v)) < cfg.rest_speed and max(map(abs, w)) < cfg.rest_spin
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=c)
        pos = np.asarray(pos)
        probe = self._rest_probe.get(body)
        if probe is None or self.time - probe[2] >= cfg.rest_window:
            self._rest_probe[body] = (pos, orn, self.time)
        if slow or probe is None or self.time - probe[2] < cfg.rest_window:
            return slow
        turn = 2.0 * math.acos(min(1.0, abs(p.getDifferenceQuaternion(probe[1], orn)[3])))  # [rad]
        return bool(np.linalg.norm(pos - probe[0]) <= cfg.rest_drift and turn <= cfg.rest_turn)


# ---------------------------------------------------------------------------------------- build
def _check_urdf(path: Path, joints: tuple[str, ...] = (), links: tuple[str, ...] = ()) -> None:
    """Refuse a missing or malformed URDF before PyBullet prints its own errors."""
    if not path.is_file():
        raise ModelFileError(
            f"robot or cup description {str(path)!r} does not exist (URDF folder: {str(urdf_dir())!r}; "
            "set SERIATE_URDF_DIR or regenerate with tools/generate_urdf.py)"
        )
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ModelFileError(f"description {str(path)!r} is malformed: {exc}") from None
    if root.tag != "robot" or root.find("link") is None:
        raise ModelFileError(f"description {str(path)!r} is not a URDF robot with links")
    have_j = {j.get("name") for j in root.iter("joint")}
    have_l = {lk.get("name") for lk in root.iter("link")}
    missing = [j for j in joints if j not in have_j] + [lk for lk in links if lk not in have_l]
    if missing:
        raise ModelFileError(f"description {str(path)!r} lacks {', '.join(missing[:6])}")


def _inertial_frame(path: Path) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """Centre-of-mass frame of a one-link URDF in its link frame (PyBullet reports the base of a
    maximal-coordinates body at its centre of mass, and getDynamicsInfo has no offset for it)."""
    origin = ET.parse(path).getroot().find("link/inertial/origin")
    try:
        xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
    except ValueError as exc:
        raise ModelFileError(f"description {str(path)!r} has a malformed inertial origin: {exc}") from None
    if len(xyz) != 3 or len(rpy) != 3:
        raise ModelFileError(f"description {str(path)!r} has a malformed inertial origin")
    return (xyz[0], xyz[1], xyz[2]), tuple(p.getQuaternionFromEuler(rpy))


def _load(path: Path, client: int, **kw) -> int:
    try:
        return p.loadURDF(str(path), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client, **kw)
    except p.error as exc:
        raise ModelFileError(f"PyBullet cannot load {str(path)!r}: {exc}") from None


def _robot_body(name: str, path: Path, pos, orn, client: int) -> RobotBody:
    bid = _load(path, client, basePosition=pos, baseOrientation=orn, useFixedBase=True)
    joint_index, link_index, max_force = {}, {p.getBodyInfo(bid, physicsClientId=client)[0].decode(): -1}, {}
    for j in range(p.getNumJoints(bid, physicsClientId=client)):
        info = p.getJointInfo(bid, j, physicsClientId=client)
        link_index[info[12].decode()] = j
        if info[2] == p.JOINT_REVOLUTE:
            joint_index[info[1].decode()] = j
            max_force[info[1].decode()] = float(info[10])
    missing = [j for j in HUMANOID_JOINTS if j not in joint_index]
    if missing:
        raise ModelFileError(f"{path.name} lacks the revolute joints {', '.join(missing[:6])}")
    return RobotBody(name, bid, path, np.array(pos, dtype=float), np.array(orn, dtype=float),
                     joint_index, link_index, max_force)


def robot_placements(cfg: WorldConfig) -> dict[str, tuple[tuple, tuple]]:
    """Pelvis position [m] and orientation (xyzw) of each robot in the world."""
    yaw_child = p.getQuaternionFromEuler((0.0, 0.0, math.pi))
    return {
        "caretaker": ((-cfg.caretaker_distance, 0.0, cfg.caretaker_seat_height), (0.0, 0.0, 0.0, 1.0)),
        "child": ((cfg.child_distance, 0.0, cfg.child_seat_height), tuple(yaw_child)),
    }


def build_scene(cfg: WorldConfig, gui: bool = False, cup_positions: np.ndarray | None = None) -> "Scene":
    """Build the world of ``cfg``: table, robots in their build postures, cups at rest.

    cup_positions: (n_cups, 2) [m] centres on the table; by default from ``layout.make_layout``.
    Raises ModelFileError (missing or malformed URDF), LayoutError, SceneError.
    """
    from .layout import make_layout
    from .posture import build_postures

    root = urdf_dir()
    paths = {r: root / ROBOT_FILES[r] for r in ROBOTS}
    needed_links = tuple(HAND_LINK.values()) + tuple(PALM_LINK.values()) + tuple(EYE_LINK.values())
    for r in ROBOTS:
        _check_urdf(paths[r], HUMANOID_JOINTS, needed_links)
    cup_paths = [root / "cups" / f"cup{k}.urdf" for k in range(cfg.n_cups)]
    for cp in cup_paths:
        _check_urdf(cp)
    if cup_positions is None:
        cup_positions = make_layout(cfg)
    cup_positions = np.asarray(cup_positions, dtype=float)
    why = display_problem() if gui else None
    if why:
        raise SceneError(f"no display ({why}): cannot open the PyBullet GUI")

    client = p.connect(p.GUI if gui else p.DIRECT)
    if client < 0:
        raise SceneError("cannot start a PyBullet physics client")
    scene = Scene(cfg, client)
    try:
        _populate(scene, cfg, paths, cup_paths, cup_positions, build_postures)
    except BaseException:
        scene.close()
        raise
    return scene


def _populate(scene: Scene, cfg: WorldConfig, paths, cup_paths, cup_positions, build_postures) -> None:
    c = scene.client
    p.resetSimulation(physicsClientId=c)
    p.setGravity(0.0, 0.0, -cfg.gravity, physicsClientId=c)
    p.setPhysicsEngineParameter(fixedTimeStep=cfg.time_step, numSolverIterations=cfg.solver_iterations,
                                contactBreakingThreshold=cfg.contact_breaking_threshold,
                                deterministicOverlappingPairs=1, physicsClientId=c)
    # table top: a static box whose upper face is at table_height
    half = (cfg.table_length / 2, cfg.table_width / 2, cfg.table_thickness / 2)
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=TABLE_RGBA, physicsClientId=c)
    scene.table_id = p.createMultiBody(0.0, col, vis, basePosition=(0.0, 0.0, cfg.table_height - half[2]),
                                       physicsClientId=c)
    p.changeDynamics(scene.table_id, -1, lateralFriction=cfg.table_friction, physicsClientId=c)
    scene.table_top_z = cfg.table_height

    for name, (pos, orn) in robot_placements(cfg).items():
        body = _robot_body(name, paths[name], pos, orn, c)
        scene.robots[name] = body
        for link in range(-1, p.getNumJoints(body.body_id, physicsClientId=c)):
            p.setCollisionFilterGroupMask(body.body_id, link, 0, 0, physicsClientId=c)

    for k, (cpath, xy) in enumerate(zip(cup_paths, cup_positions)):
        # a cup is one rigid body (maximal coordinates): it can sleep once at rest, which makes a
        # nest of compound cups (25 shapes each, many contacts) cost nothing until it moves again
        bid = _load(cpath, c, basePosition=(float(xy[0]), float(xy[1]), cfg.table_height + CONTACT_REST),
                    useMaximalCoordinates=True)
        p.changeDynamics(bid, -1, lateralFriction=cfg.cup_friction,
                         activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING, physicsClientId=c)
        ipos, iorn = _inertial_frame(cpath)
        scene.cups.append(CupBody(f"cup{k}", k, bid, cup_spec(k), ipos, iorn))

    for name, q in build_postures(scene).items():
        body = scene.robots[name]
        for j, v in q.items():
            p.resetJointState(body.body_id, body.joint_index[j], float(v), physicsClientId=c)
        names = tuple(q)
        scene.command(name, names, np.array([q[j] for j in names]))
    scene.step(int(round(cfg.settle_time / cfg.time_step)))
    scene.sleep_idle_robots()


__all__ = ["Scene", "CupBody", "RobotBody", "SceneError", "build_scene", "robot_placements", "ROBOTS", "SIDES"]
