"""The Franka Panda from ``pybullet_data`` with a cylindrical pusher rod, and its kinematics and control.

Closed Panda fingers make a poorly defined pusher (two boxes with rounded pads: pushes turn the object and
move it too far), so the simulator pushes with a rod. :func:`panda_urdf_path` writes a modified copy of
``franka_panda/panda.urdf`` to the cache folder:

* mesh paths are made absolute (into ``pybullet_data``), so the copy loads from anywhere;
* the finger joints become fixed (closed fingers; two fewer degrees of freedom to simulate);
* a link ``pushctl_rod`` is added: a cylinder of the given radius and length fixed to the hand, pointing
  away from the hand along its ``z`` axis (down while pushing), starting just inside the closed fingertips;
* a massless link ``pushctl_tip`` marks the centre of the rod's lower end (the inverse-kinematics target).

:class:`PandaArm` loads it (fixed base at the world origin) and offers kinematic placement, inverse
kinematics of the rod tip with the rod vertical, and joint position control.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pushdata.sim.body import write_cached

__all__ = ["HOME_JOINTS", "ROD_TOP_IN_HAND", "FINGERTIP_IN_HAND", "FINGER_CLEARANCE_M", "panda_urdf_path",
           "TrapezoidProfile", "PandaArm"]

HOME_JOINTS = (0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398)
"""Arm joint angles (rad) of the home pose: hand pointing down about 0.3 m above the table, clear of objects."""
ROD_TOP_IN_HAND = 0.10
"""Distance (m) along the hand's ``z`` axis from the hand frame to the rod's upper end."""
FINGERTIP_IN_HAND = 0.1122
"""Distance (m) along the hand's ``z`` axis from the hand frame to the closed fingertips."""
FINGER_CLEARANCE_M = 0.005
"""Gap (m) the closed fingertips keep above anything the rod pushes past: the object's top and the obstacles'."""
_CATCH_UP_TIME = 0.1  # s the arm may take past the end of a profile to reach the last waypoint
_CATCH_UP_TOLERANCE = 1e-3  # rad of joint error counted as "reached"
_ARM_JOINT_NAMES = tuple(f"panda_joint{k}" for k in range(1, 8))
_ROD_MASS = 0.05


def _pybullet_data_dir() -> Path:
    import pybullet_data

    return Path(pybullet_data.getDataPath())


def panda_urdf_path(pusher_radius: float, pusher_length: float) -> Path:
    """Write (once) and return the Panda URDF with a pusher rod of ``pusher_radius`` x ``pusher_length`` (m)."""
    source = _pybullet_data_dir() / "franka_panda" / "panda.urdf"
    tree = ET.parse(source)
    robot = tree.getroot()
    mesh_dir = source.parent
    for mesh in robot.iter("mesh"):
        name = mesh.get("filename", "")
        if name.startswith("package://"):
            mesh.set("filename", str(mesh_dir / name[len("package://"):]))
    for joint in robot.findall("joint"):
        if joint.get("name") in ("panda_finger_joint1", "panda_finger_joint2"):
            joint.set("type", "fixed")
            for tag in ("axis", "limit", "mimic"):
                for child in joint.findall(tag):
                    joint.remove(child)
    radius, length = float(pusher_radius), float(pusher_length)
    inertia_r = _ROD_MASS * (3 * radius**2 + length**2) / 12.0
    inertia_z = _ROD_MASS * radius**2 / 2.0
    rod = ET.fromstring(f"""
<link name="pushctl_rod">
  <inertial><origin xyz="0 0 0"/><mass value="{_ROD_MASS}"/>
    <inertia ixx="{inertia_r:.9g}" ixy="0" ixz="0" iyy="{inertia_r:.9g}" iyz="0" izz="{inertia_z:.9g}"/></inertial>
  <visual><geometry><cylinder radius="{radius!r}" length="{length!r}"/></geometry>
    <material name="pushctl_rod_grey"><color rgba="0.3 0.3 0.3 1"/></material></visual>
  <collision><geometry><cylinder radius="{radius!r}" length="{length!r}"/></geometry></collision>
</link>""")
    rod_joint = ET.fromstring(f"""
<joint name="pushctl_rod_joint" type="fixed">
  <parent link="panda_hand"/><child link="pushctl_rod"/>
  <origin rpy="0 0 0" xyz="0 0 {ROD_TOP_IN_HAND + length / 2.0!r}"/>
</joint>""")
    tip = ET.fromstring("""
<link name="pushctl_tip"><inertial><origin xyz="0 0 0"/><mass value="0"/>
  <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>""")
    tip_joint = ET.fromstring(f"""
<joint name="pushctl_tip_joint" type="fixed">
  <parent link="pushctl_rod"/><child link="pushctl_tip"/><origin rpy="0 0 0" xyz="0 0 {length / 2.0!r}"/>
</joint>""")
    for element in (rod, rod_joint, tip, tip_joint):
        robot.append(element)
    text = ET.tostring(robot, encoding="unicode")
    return write_cached("panda-rod", ".urdf", text)


@dataclass(frozen=True)
class TrapezoidProfile:
    """A symmetric trapezoidal speed profile over ``distance`` (m): accelerate, cruise, decelerate.

    Args:
        distance: path length (m).
        speed: cruise speed (m/s); lowered to ``sqrt(distance * acceleration)`` when the path is too short.
        acceleration: m/s^2, for speeding up and slowing down.
    """

    distance: float
    speed: float
    acceleration: float
    duration: float = field(init=False)

    def __post_init__(self) -> None:
        peak = min(self.speed, math.sqrt(max(self.distance, 0.0) * self.acceleration))
        object.__setattr__(self, "speed", peak)
        duration = peak / self.acceleration + self.distance / peak if self.distance > 0 else 0.0
        object.__setattr__(self, "duration", duration)

    def at(self, t: float) -> tuple[float, float]:
        """Distance travelled (m) and speed (m/s) at time ``t`` (s), clamped to ``[0, duration]``."""
        if self.duration <= 0.0:
            return 0.0, 0.0
        t = min(max(t, 0.0), self.duration)
        ramp, accel = self.speed / self.acceleration, self.acceleration
        if t < ramp:
            return 0.5 * accel * t * t, accel * t
        if t <= self.duration - ramp:
            return 0.5 * accel * ramp * ramp + self.speed * (t - ramp), self.speed
        left = self.duration - t
        return self.distance - 0.5 * accel * left * left, accel * left


class PandaArm:
    """The Panda with its pusher rod in one PyBullet client.

    Args:
        client_id: the PyBullet client to load into.
        pusher_radius: rod radius (m).
        pusher_length: rod length (m).
        pusher_friction: lateral friction coefficient of the rod.

    Attributes:
        body: PyBullet body id. ``arm_joints``: the 7 joint indices. ``rod_link``, ``tip_link``: link indices.
        lower, upper: joint limits (rad, ``(7,)``). ``max_forces``: joint effort limits (N m, ``(7,)``).
        down: quaternion ``(x, y, z, w)`` of the tip frame with the rod vertical (pointing down).
    """

    def __init__(self, client_id: int, pusher_radius: float, pusher_length: float, pusher_friction: float) -> None:
        import pybullet as p

        self._p = p
        self._client = client_id
        path = panda_urdf_path(pusher_radius, pusher_length)
        self.body = p.loadURDF(str(path), [0.0, 0.0, 0.0], useFixedBase=True,
                               flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_USE_IMPLICIT_CYLINDER,
                               physicsClientId=client_id)
        names: dict[str, int] = {}
        link_names: dict[str, int] = {}
        lower, upper, forces = [], [], []
        for j in range(p.getNumJoints(self.body, physicsClientId=client_id)):
            info = p.getJointInfo(self.body, j, physicsClientId=client_id)
            names[info[1].decode()] = j
            link_names[info[12].decode()] = j
        self.arm_joints = [names[n] for n in _ARM_JOINT_NAMES]
        for j in self.arm_joints:
            info = p.getJointInfo(self.body, j, physicsClientId=client_id)
            lower.append(info[8])
            upper.append(info[9])
            forces.append(info[10])
        self.lower = np.array(lower)
        self.upper = np.array(upper)
        self.max_forces = np.array(forces)
        self.rod_link = link_names["pushctl_rod"]
        self.tip_link = link_names["pushctl_tip"]
        self.links = list(range(p.getNumJoints(self.body, physicsClientId=client_id)))
        for link in [-1, *self.links]:
            p.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0,
                             activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=client_id)
        p.changeDynamics(self.body, self.rod_link, lateralFriction=float(pusher_friction), spinningFriction=0.0,
                         rollingFriction=0.0, restitution=0.0, physicsClientId=client_id)
        self.home = np.array(HOME_JOINTS)
        self.down = np.array(p.getQuaternionFromEuler([math.pi, 0.0, 0.0]))
        self.set_joints(self.home)

    # ------------------------------------------------------------------ kinematics
    def set_joints(self, q: np.ndarray) -> None:
        """Place the arm at joint angles ``q`` (rad, ``(7,)``) with zero velocity and hold it there."""
        p = self._p
        for j, value in zip(self.arm_joints, q):
            p.resetJointState(self.body, j, float(value), 0.0, physicsClientId=self._client)
        self.command(np.asarray(q, dtype=float), np.zeros(7), kp=1.0, kd=1.0)

    def joint_positions(self) -> np.ndarray:
        """Current arm joint angles (rad, ``(7,)``)."""
        states = self._p.getJointStates(self.body, self.arm_joints, physicsClientId=self._client)
        return np.array([s[0] for s in states])

    def tip_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World position ``(3,)`` (m) and quaternion ``(4,)`` of the rod tip for the current joint angles."""
        state = self._p.getLinkState(self.body, self.tip_link, computeForwardKinematics=True,
                                     physicsClientId=self._client)
        return np.array(state[4]), np.array(state[5])

    def solve_ik(self, target_world: np.ndarray, seed: np.ndarray, *, iterations: int = 20,
                 tolerance: float = 1e-4) -> tuple[np.ndarray, float]:
        """Joint angles putting the rod tip at ``target_world`` (m, ``(3,)``) with the rod vertical.

        Runs PyBullet's damped-least-squares IK from ``seed`` and refines it (at most ``iterations`` calls)
        until the tip is within ``tolerance`` metres. Leaves the arm placed at the solution (kinematically).

        Returns:
            ``(q, error)``: joint angles ``(7,)`` (rad, clipped to the limits) and the tip's distance (m)
            from the target.
        """
        p = self._p
        q = np.asarray(seed, dtype=float)
        self.set_joints(q)
        target = [float(v) for v in target_world]
        error = math.inf
        for _ in range(iterations):
            solution = p.calculateInverseKinematics(
                self.body, self.tip_link, target, self.down.tolist(), maxNumIterations=50,
                residualThreshold=1e-6, physicsClientId=self._client,
            )
            q = np.clip(np.array(solution[:7]), self.lower, self.upper)
            self.set_joints(q)
            error = float(np.linalg.norm(self.tip_pose()[0] - np.asarray(target_world)))
            if error < tolerance:
                break
        return q, error

    def solve_path(self, targets_world: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
        """IK of a sequence of rod-tip targets ``(K, 3)`` (m), each seeded with the previous solution.

        The first is seeded with the home pose, so the result depends on the targets only. Stops at the
        first target missed by more than ``tolerance`` (m).

        Returns:
            ``(q (k, 7), errors (k,))`` for the first ``k <= K`` targets (rad, m).
        """
        q = self.home
        solutions, errors = [], []
        for target in targets_world:
            q, error = self.solve_ik(target, q)
            solutions.append(q)
            errors.append(error)
            if error > tolerance:
                break
        return np.array(solutions), np.array(errors)

    # ------------------------------------------------------------------ control
    def command(self, q_target: np.ndarray, qd_target: np.ndarray, *, kp: float, kd: float) -> None:
        """Joint position control towards ``q_target`` (rad) with feed-forward ``qd_target`` (rad/s)."""
        self._p.setJointMotorControlArray(
            self.body, self.arm_joints, self._p.POSITION_CONTROL, targetPositions=q_target.tolist(),
            targetVelocities=qd_target.tolist(), forces=self.max_forces.tolist(), positionGains=[kp] * 7,
            velocityGains=[kd] * 7, physicsClientId=self._client,
        )

    def follow_path(self, q_waypoints: np.ndarray, s_waypoints: np.ndarray, profile: TrapezoidProfile, *,
                    time_step: float, kp: float, kd: float, step: Callable[[], None]) -> int:
        """Drive the joints along a path under position control, one physics step at a time.

        The joint targets interpolate ``q_waypoints`` ``(K, 7)`` linearly in the path coordinate
        ``s_waypoints`` ``(K,)`` (m, from 0 to ``profile.distance``), which advances with ``profile``; the
        feed-forward joint velocities follow from it. After the profile, the last waypoint is held until
        the joints are within ``1e-3`` rad of it (at most 0.1 s).

        Args:
            q_waypoints: joint angles (rad) at the waypoints.
            s_waypoints: increasing path coordinates (m) of the waypoints.
            profile: the speed profile along the path.
            time_step: physics step (s).
            kp, kd: position and velocity gains of the joint motors.
            step: advances the physics by one step.

        Returns:
            The number of physics steps taken.
        """
        if profile.duration <= 0.0:
            return 0
        dq_ds = np.diff(q_waypoints, axis=0) / np.diff(s_waypoints)[:, None]
        n_profile = math.ceil(profile.duration / time_step - 1e-9)
        n_max = n_profile + math.ceil(_CATCH_UP_TIME / time_step)
        last = len(s_waypoints) - 2
        for k in range(1, n_max + 1):
            s, speed = profile.at(k * time_step)
            seg = min(int(np.searchsorted(s_waypoints, s, side="right")) - 1, last)
            frac = (s - s_waypoints[seg]) / (s_waypoints[seg + 1] - s_waypoints[seg])
            q_target = q_waypoints[seg] + frac * (q_waypoints[seg + 1] - q_waypoints[seg])
            self.command(q_target, dq_ds[seg] * speed, kp=kp, kd=kd)
            step()
            if k >= n_profile and np.abs(self.joint_positions() - q_waypoints[-1]).max() < _CATCH_UP_TOLERANCE:
                return k
        return n_max
