"""The Franka Emika Panda: its joints and limits, the grasp frame, forward and inverse kinematics.

The model is `franka_panda/panda.urdf` from `pybullet_data`, fixed base at the world origin.

The *hand frame* used everywhere in this package (grasps, FK, IK) is the URDF link
`panda_grasptarget`: 0.105 m along the `panda_hand` z axis, i.e. the point midway between the two
finger pads. Its z axis is the approach direction (out of the palm, along the fingers), its y axis
is the direction in which the fingers open and close, x = y cross z. Geometry of the hand in that
frame, measured on the URDF's collision shapes with closest-point probes:

- inner faces of the open fingers (0.04 m each) at |y| ~ 0.039 m: a box side up to
  `MAX_GRASP_WIDTH` = 0.070 m fits between them with ~4 mm clearance on each side;
- finger tips reach `FINGERTIP_BEYOND_TCP` = 0.011 m beyond the frame origin along z;
- the palm starts `PALM_BEHIND_TCP` = 0.035 m behind it and is 0.068 m thick along x,
  0.19 m wide along y; a finger is 0.024 m thick along x.

Fingers stay fully open (0.04 m each, opening 0.08 m) while approaching and carrying.
"""

from __future__ import annotations

import os

import numpy as np

from geometry.bullet import p, pybullet_data

URDF = "franka_panda/panda.urdf"
DATA_PATH = pybullet_data.getDataPath()

JOINT_NAMES: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
ARM_JOINTS: tuple[int, ...] = tuple(range(7))
FINGER_JOINTS: tuple[int, int] = (9, 10)
HAND_LINK = 8          # panda_hand
TCP_LINK = 11          # panda_grasptarget: the hand frame of this package
FINGER_LINKS: tuple[int, int] = (9, 10)
LINK_NAMES: dict[int, str] = {
    -1: "panda_link0", 0: "panda_link1", 1: "panda_link2", 2: "panda_link3", 3: "panda_link4",
    4: "panda_link5", 5: "panda_link6", 6: "panda_link7", 7: "panda_link8", 8: "panda_hand",
    9: "panda_leftfinger", 10: "panda_rightfinger", 11: "panda_grasptarget",
}
ARM_LINK_NAMES: frozenset[str] = frozenset(LINK_NAMES[i] for i in range(-1, HAND_LINK))
"""The arm's links, base to flange (panda_link0 ... panda_link8): not the hand or fingers."""

LOWER = np.array([-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671])
UPPER = np.array([2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223, 2.9671])
HOME_Q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
"""The 'ready' pose: hand above the table in front of the robot, pointing down."""

FINGER_OPEN = 0.04
GRIPPER_OPENING = 0.08
MAX_GRASP_WIDTH = 0.070
FINGERTIP_BEYOND_TCP = 0.011
PALM_BEHIND_TCP = 0.035
PALM_HALF_THICKNESS = 0.034
FINGER_HALF_THICKNESS = 0.012

IK_POS_TOL = 1e-3      # metres
SHOULDER = np.array([0.0, 0.0, 0.333])
MAX_REACH = 1.19
"""No hand pose farther than this from the shoulder (joint 2) is reachable (generous bound)."""
LIBRARY_SIZE = 3000
LIBRARY_SEED = 20230529
IK_ANG_TOL = np.radians(1.0)
_LIMIT_EPS = 1e-6

IK_ITERATIONS = 50
IK_REFINE = 3
_IK_DAMPING = [0.01] * 9   # every movable joint (7 arm + 2 fingers)


def within_limits(q: np.ndarray) -> bool:
    return bool(np.all(q >= LOWER - _LIMIT_EPS) and np.all(q <= UPPER + _LIMIT_EPS))


def _wrap_into_limits(q: np.ndarray) -> np.ndarray:
    """Revolute joints: shift by 2 pi where that brings a joint inside its limits."""
    q = q.copy()
    for i in range(7):
        if q[i] > UPPER[i] + _LIMIT_EPS and q[i] - 2 * np.pi >= LOWER[i]:
            q[i] -= 2 * np.pi
        elif q[i] < LOWER[i] - _LIMIT_EPS and q[i] + 2 * np.pi <= UPPER[i]:
            q[i] += 2 * np.pi
    return q


def quat_angle(qa, qb) -> float:
    """Angle in radians between two orientations given as (x, y, z, w) quaternions."""
    d = abs(float(np.dot(qa, qb)))
    return 2.0 * float(np.arccos(min(1.0, d)))


class Panda:
    """The arm inside one PyBullet client: joint setting and kinematics, no collision logic."""

    _library: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # constant IK seed table

    def __init__(self, client: int, *, visual: bool = False):
        flags = p.URDF_USE_SELF_COLLISION
        if not visual:  # the visual meshes cost ~0.4 s to load and only matter for pictures
            flags |= p.URDF_IGNORE_VISUAL_SHAPES
        self.client = client
        self.body = p.loadURDF(
            os.path.join(DATA_PATH, URDF), basePosition=(0, 0, 0), useFixedBase=True,
            flags=flags, physicsClientId=client,
        )
        for j in FINGER_JOINTS:
            p.resetJointState(self.body, j, FINGER_OPEN, physicsClientId=client)
        self._joints = list(ARM_JOINTS)
        self.set_q(HOME_Q)

    def set_q(self, q) -> None:
        p.resetJointStatesMultiDof(
            self.body, self._joints, [[float(x)] for x in q], physicsClientId=self.client
        )

    def get_q(self) -> np.ndarray:
        states = p.getJointStates(self.body, self._joints, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def tcp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Hand frame (panda_grasptarget) of the joint values set last: (pos, quat xyzw)."""
        s = p.getLinkState(self.body, TCP_LINK, computeForwardKinematics=True,
                           physicsClientId=self.client)
        return np.array(s[4]), np.array(s[5])

    def fk(self, q) -> tuple[np.ndarray, np.ndarray]:
        self.set_q(q)
        return self.tcp_pose()

    def _nearest_seeds(self, pos: np.ndarray, quat: np.ndarray, k: int) -> list[np.ndarray]:
        """k configurations of the seed library whose hand pose is nearest the target."""
        if k <= 0:
            return []
        lib = Panda._library
        if lib is None:
            lib = Panda._library = self._build_library()
        qs, ps, quats = lib
        d = np.linalg.norm(ps - pos, axis=1) + 0.2 * 2.0 * np.arccos(
            np.minimum(1.0, np.abs(quats @ quat)))
        idx = np.argpartition(d, k)[:k]
        return [qs[i] for i in idx[np.lexsort((idx, d[idx]))]]

    def _build_library(self):
        """A fixed table of joint configurations and their hand poses (IK seeds).

        The same for every Panda (fixed seed), so it is computed once per process.
        """
        rng = np.random.default_rng(LIBRARY_SEED)
        qs = rng.uniform(LOWER, UPPER, size=(LIBRARY_SIZE, 7))
        ps = np.zeros((LIBRARY_SIZE, 3))
        quats = np.zeros((LIBRARY_SIZE, 4))
        saved = self.get_q()
        for i, q in enumerate(qs):
            ps[i], quats[i] = self.fk(q)
        self.set_q(saved)
        return qs, ps, quats

    def _solve_from(self, seed: np.ndarray, pos, quat) -> np.ndarray:
        self.set_q(seed)
        sol = p.calculateInverseKinematics(
            self.body, TCP_LINK, list(pos), list(quat), jointDamping=_IK_DAMPING,
            maxNumIterations=IK_ITERATIONS, residualThreshold=1e-7, physicsClientId=self.client,
        )
        return np.array(sol[:7])

    def _error(self, q: np.ndarray, pos, quat) -> tuple[float, float] | None:
        """(position error m, angle error rad) of q, or None if q is out of limits or
        the errors exceed IK_POS_TOL / IK_ANG_TOL."""
        if not within_limits(q):
            return None
        fp, fq = self.fk(q)
        e = (float(np.linalg.norm(fp - np.asarray(pos))), quat_angle(fq, quat))
        return e if e[0] < IK_POS_TOL and e[1] < IK_ANG_TOL else None

    def ik(self, pos, quat, rng: np.random.Generator | None = None, *, restarts: int = 8,
           seeds: list | None = None) -> np.ndarray | None:
        """A joint configuration that puts the hand frame at (pos, quat), or None.

        Tries the given seeds first (e.g. the current arm configuration, for continuity), then
        HOME_Q, then `restarts` more: half the configurations of a fixed seed library whose hand
        pose is nearest the target, half random draws from `rng`. From each seed one PyBullet
        damped-least-squares solve (joint damping 0.01: with PyBullet's default damping only
        about half of reachable poses converge). A solution counts only if it is within the
        joint limits and its FK is within 1 mm and 1 degree of the target; it is then polished
        by up to `IK_REFINE` more solves from itself (the first solve leaves 10% of solutions
        0.3-1 mm off; polished, they are ~1e-7 m off, which matters when a box is put down
        exactly onto a surface). Targets farther than `MAX_REACH` from the shoulder are
        rejected at once.
        """
        pos = np.asarray(pos, dtype=float)
        quat = np.asarray(quat, dtype=float)
        if float(np.linalg.norm(pos - SHOULDER)) > MAX_REACH:
            return None
        cand_seeds: list[np.ndarray] = [np.asarray(s, dtype=float) for s in (seeds or [])]
        cand_seeds.append(HOME_Q)
        if rng is None:
            rng = np.random.default_rng(0)
        n_near = (restarts + 1) // 2
        cand_seeds.extend(self._nearest_seeds(pos, quat, n_near))
        for _ in range(restarts - n_near):
            cand_seeds.append(rng.uniform(LOWER, UPPER))
        for seed in cand_seeds:
            q = _wrap_into_limits(self._solve_from(seed, pos, quat))
            err = self._error(q, pos, quat)
            if err is None:
                continue
            for _ in range(IK_REFINE):      # polish: a few more solves from the solution
                if err[0] < 1e-6 and err[1] < 1e-5:
                    break
                q2 = _wrap_into_limits(self._solve_from(q, pos, quat))
                e2 = self._error(q2, pos, quat)
                if e2 is None or e2[0] + 0.1 * e2[1] >= err[0] + 0.1 * err[1]:
                    break
                q, err = q2, e2
            return q
        return None
