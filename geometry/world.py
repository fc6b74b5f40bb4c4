"""A PyBullet world for one scene: table, surfaces, boxes and the Panda; fast collision queries.

Each `World` owns its own PyBullet DIRECT client (no global client), so several can live in one
process. Surfaces and boxes standing in the scene are static collision boxes (mass 0); the arm
is the only dynamic body, plus the held box while one is attached. Bullet computes contacts only
between pairs that involve a dynamic body, so one `performCollisionDetection` + two
`getContactPoints` calls cover exactly the pairs that matter: arm links vs everything, arm self
collision (the URDF self-collision flag, parent/child pairs excluded by Bullet, plus the rigidly
joined link7/hand pair excluded here), and the held box vs everything but the hand and fingers.
The robot base is never checked against the table it stands on.

A contact counts as a collision when the signed distance is below `-tolerance` (default 0.5 mm),
so a box resting on a surface (distance 0) is not a collision; `collision(q, margin=m)` instead
counts everything nearer than m (a clearance test, used by free-space motions), and
`clearance(q, cap)` returns the distance to the nearest thing, capped at `cap`.

History independence: Bullet's contact breaking threshold is `CONTACT_BREAKING` (6 mm, above
every margin asked for), so its persistent manifolds may keep stale points from earlier queries
and its GJK warm-starts from the last separating axis: the raw depths depend (slightly, ~1% of
them) on what was checked before. The broad pass is only used to find *candidate* pairs: the
current closest point of every pair nearer than the threshold is always in its manifold, so
every pair that may be nearer than the asked distance is among the pairs with some point that
near; each candidate is then measured again with `getClosestPoints` on that link pair, which
builds a fresh algorithm every call. Answers depend only on the configuration (tested against a
fresh World); states with no candidate (most free ones) cost no extra query.

Collision filter pairs (held box vs hand and fingers, base vs table) are set back to "collide"
before their body is removed: PyBullet keys them by body id, keeps them after the body is gone
and reuses ids, so a box picked a few times and put down again used to pass through the hand.

Limitation: static bodies are not checked against each other, and the robot's base link is
static, so a surface or standing box that intersects the base (never a valid scene) is not
reported.

Building a World costs ~50-100 ms (URDF collision meshes; visual meshes are skipped unless
`visual=True`); reuse one with `reset(scene)` or `set_box_pose` instead of rebuilding: a reset
World answers exactly as a fresh one (tested).
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, replace

import numpy as np

from geometry.bullet import c_output_silenced
from geometry.grasps import Grasp, box_matrix, invert, matrix_pose, pose_matrix
from geometry.robot import (
    ARM_LINK_NAMES,
    FINGER_LINKS,
    HAND_LINK,
    LINK_NAMES,
    TCP_LINK,
    Panda,
    p,
)
from geometry.scene import Box, Pose, Scene, Surface
from geometry.state import BoxState, Held

COLLISION_TOL = 5e-4
CLEARANCE = 5e-3
"""Clearance (m) that free-space motions keep from everything (see `geometry.motion`)."""
CONTACT_BREAKING = CLEARANCE + 1e-3
"""Bullet reports contact points up to this distance; it must exceed every margin asked for."""


@dataclass(frozen=True)
class Collision:
    """What touched what: names of the two parts (robot links by URDF name) and the distance;
    `touching`: every solid the robot (or the box it holds) was that near at the same
    configuration, with the depth (m, >= 0) it went into each, deepest first. A check that
    fails on the deepest pair says through it what else was in the way (a neighbour and a
    shelf at once), which a later state may or may not remove."""

    a: str
    b: str
    distance: float
    touching: tuple[tuple[str, float], ...] = ()

    @property
    def names(self) -> tuple[str, str]:
        return (self.a, self.b)

    @property
    def arm(self) -> bool:
        """Whether one side is a link of the arm (not the hand or a finger)."""
        return self.a in ARM_LINK_NAMES or self.b in ARM_LINK_NAMES

    def __str__(self) -> str:
        return f"{self.a} with {self.b} ({-self.distance * 1000:.1f} mm deep)"


@dataclass
class _Held:
    name: str
    box: Box
    grasp: Grasp
    body: int
    hand_T_box: np.ndarray
    offset: tuple[list[float], list[float]]   # hand_T_box as (pos, quat) for PyBullet


def _quat_yaw(yaw: float) -> list[float]:
    return [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]


class World:
    """PyBullet world of a scene. Use as a context manager or call `close()`."""

    table_body: int   # the table's body id, set by `_build_surfaces`

    def __init__(self, scene: Scene, *, tolerance: float = COLLISION_TOL, visual: bool = False):
        """`visual=True` also loads the Panda's visual meshes (for camera pictures)."""
        with c_output_silenced():
            self.client = p.connect(p.DIRECT)
        # Bullet keeps contact points between queries while bodies move less than this; a small
        # value drops them at once, so each query's answer depends only on the configuration
        # (with the default 2 cm, 1% of penetration depths depended on the previous query).
        p.setPhysicsEngineParameter(contactBreakingThreshold=CONTACT_BREAKING,
                                    physicsClientId=self.client)
        self.tolerance = tolerance
        self.scene = scene
        self._names: dict[int, str] = {}
        self._static_surfaces: list[int] = []
        self._boxes: dict[str, int] = {}
        self._box_defs: dict[str, Box] = {}
        self._box_poses: dict[str, Pose] = {}
        self._shapes: dict[tuple[float, ...], int] = {}
        self.held: _Held | None = None
        self.n_checks = 0   # collision queries answered so far (for statistics)
        self.robot = Panda(self.client, visual=visual)
        self._arm_levers, self._hand_chain = self._lever_bounds()
        self._levers = self._arm_levers
        self._names[self.robot.body] = "panda"
        # link7 and the hand are rigidly joined through the collision-less link8
        p.setCollisionFilterPair(self.robot.body, self.robot.body, 6, HAND_LINK, 0,
                                 physicsClientId=self.client)
        self._build_surfaces(scene)
        for b in scene.boxes:
            if b.name in scene.placements:
                self.add_box(b, scene.placements[b.name])

    # ---- building ------------------------------------------------------------------------

    def _shape(self, size) -> int:
        key = tuple(round(float(s), 9) for s in size)
        if key not in self._shapes:
            self._shapes[key] = p.createCollisionShape(
                p.GEOM_BOX, halfExtents=[s / 2 for s in key], physicsClientId=self.client)
        return self._shapes[key]

    def _static(self, size, pos, yaw: float, name: str, mass: float = 0.0) -> int:
        body = p.createMultiBody(mass, self._shape(size), -1, list(pos), _quat_yaw(yaw),
                                 physicsClientId=self.client)
        self._names[body] = name
        return body

    def _build_surfaces(self, scene: Scene) -> None:
        if self._static_surfaces:   # filter pairs outlive bodies and ids are reused: undo it
            p.setCollisionFilterPair(self.robot.body, self.table_body, -1, -1, 1,
                                     physicsClientId=self.client)
        for body in self._static_surfaces:
            p.removeBody(body, physicsClientId=self.client)
            self._names.pop(body, None)
        self._static_surfaces = []
        for s in scene.all_surfaces():
            body = self._static(s.size, s.center, s.yaw, s.name)
            self._static_surfaces.append(body)
        self.table_body = self._static_surfaces[0]
        p.setCollisionFilterPair(self.robot.body, self.table_body, -1, -1, 0,
                                 physicsClientId=self.client)

    def reset(self, scene: Scene) -> None:
        """Make this world show `scene` (surfaces rebuilt only if they differ); drop any hold."""
        if self.held is not None:
            self._drop_held()
        if scene.all_surfaces() != self.scene.all_surfaces():
            self._build_surfaces(scene)
        self.scene = scene
        wanted = {b.name: b for b in scene.boxes if b.name in scene.placements}
        for name in list(self._boxes):
            if name not in wanted or self._box_defs[name].size != wanted[name].size:
                self.remove_box(name)
        for name, b in wanted.items():
            if name in self._boxes:
                self.set_box_pose(name, scene.placements[name])
            else:
                self.add_box(b, scene.placements[name])

    # ---- boxes ---------------------------------------------------------------------------

    def add_box(self, box: Box | str, pose: Pose) -> None:
        if isinstance(box, str):
            box = self.scene.box(box)
        if box.name in self._boxes:
            raise ValueError(f"box {box.name!r} is already in the world")
        self._boxes[box.name] = self._static(box.size, pose.position, pose.yaw, box.name)
        self._box_defs[box.name] = box
        self._box_poses[box.name] = pose

    def remove_box(self, name: str) -> None:
        body = self._boxes.pop(name)
        p.removeBody(body, physicsClientId=self.client)
        self._names.pop(body, None)
        self._box_poses.pop(name, None)
        self._box_defs.pop(name, None)

    def set_box_pose(self, name: str, pose: Pose) -> None:
        p.resetBasePositionAndOrientation(self._boxes[name], list(pose.position),
                                          _quat_yaw(pose.yaw), physicsClientId=self.client)
        self._box_poses[name] = pose

    def box_pose(self, name: str) -> Pose:
        return self._box_poses[name]

    def box_def(self, name: str) -> Box:
        if self.held is not None and self.held.name == name:
            return self.held.box
        return self._box_defs.get(name) or self.scene.box(name)

    def has_box(self, name: str) -> bool:
        return name in self._boxes

    def placements(self) -> dict[str, Pose]:
        """Where every standing box is now (the held one is not included)."""
        return dict(self._box_poses)

    def state(self) -> BoxState:
        """Where the boxes stand and what the hand holds, now."""
        held = Held(self.held.name, self.held.grasp) if self.held is not None else None
        return BoxState.of(self._box_poses, held)

    def surfaces(self) -> tuple[Surface, ...]:
        return self.scene.all_surfaces()

    # ---- holding -------------------------------------------------------------------------

    def attach(self, box_name: str, grasp: Grasp) -> None:
        """The standing box `box_name` becomes held with `grasp`; it moves with the hand."""
        if self.held is not None:
            raise ValueError(f"already holding {self.held.name!r}")
        box = self._box_defs[box_name]
        self.remove_box(box_name)
        body = p.createMultiBody(1.0, self._shape(box.size), -1, [0, 0, -10], [0, 0, 0, 1],
                                 physicsClientId=self.client)
        self._names[body] = box.name
        for link in (HAND_LINK, *FINGER_LINKS):
            p.setCollisionFilterPair(body, self.robot.body, -1, link, 0,
                                     physicsClientId=self.client)
        hand_T_box = invert(grasp.box_T_hand)
        offset = matrix_pose(hand_T_box)
        self.held = _Held(box.name, box, grasp, body, hand_T_box,
                          (offset[0].tolist(), offset[1].tolist()))
        self._move_held()
        # the held box is rigid with the hand: its farthest corner from the hand link's origin
        # extends every joint's lever arm through the hand
        hand = np.array(p.getLinkState(self.robot.body, HAND_LINK,
                                       computeForwardKinematics=True,
                                       physicsClientId=self.client)[4])
        corners = box_corners(box, self.held_box_pose())
        rho = float(np.max(np.linalg.norm(corners - hand, axis=1)))
        self._levers = np.maximum(self._arm_levers, self._hand_chain + rho)

    def attach_new(self, box: Box, grasp: Grasp) -> None:
        """Hold a box that is not standing in the world (e.g. a plan starting with a full hand)."""
        self.add_box(box, Pose(0.0, 0.0, -10.0))
        self.attach(box.name, grasp)

    def held_box_pose(self) -> Pose:
        """The held box's pose implied by the current hand pose (assumes an upright grasp)."""
        assert self.held is not None
        pos, quat = self.robot.tcp_pose()
        T = pose_matrix(pos, quat) @ self.held.hand_T_box
        yaw = math.atan2(T[1, 0], T[0, 0])
        return Pose(float(T[0, 3]), float(T[1, 3]), float(T[2, 3]), yaw)

    def _move_held(self) -> None:
        h = self.held
        assert h is not None
        s = p.getLinkState(self.robot.body, TCP_LINK, computeForwardKinematics=True,
                           physicsClientId=self.client)
        bp, bq = p.multiplyTransforms(s[4], s[5], h.offset[0], h.offset[1],
                                      physicsClientId=self.client)
        p.resetBasePositionAndOrientation(h.body, bp, bq, physicsClientId=self.client)

    def _drop_held(self) -> None:
        h = self.held
        assert h is not None
        # PyBullet keeps filter pairs by body id after the body is gone, and reuses ids: a box
        # added later (e.g. this one put down again) would silently pass through the hand
        for link in (HAND_LINK, *FINGER_LINKS):
            p.setCollisionFilterPair(h.body, self.robot.body, -1, link, 1,
                                     physicsClientId=self.client)
        p.removeBody(h.body, physicsClientId=self.client)
        self._names.pop(h.body, None)
        self.held = None
        self._levers = self._arm_levers

    def detach(self, pose: Pose | None = None) -> Pose:
        """Release the held box where the hand has it (or at `pose`, e.g. the exact target)."""
        assert self.held is not None, "not holding anything"
        box = self.held.box
        at = pose if pose is not None else self.held_box_pose()
        self._drop_held()
        self.add_box(box, at)
        return at

    # ---- arm -----------------------------------------------------------------------------

    def set_q(self, q) -> None:
        self.robot.set_q(q)
        if self.held is not None:
            self._move_held()

    def collision(self, q=None, margin: float = 0.0) -> Collision | None:
        """The deepest collision of the arm (and held box) at `q` (or the current q), else None.

        With `margin` = 0 a collision is a penetration deeper than `tolerance`; with
        `margin` > 0 (at most `CONTACT_BREAKING`) anything nearer than `margin` counts, so
        `collision(q, margin=m) is None` means every part is at least m from everything.
        The deepest rather than the first, so that the answer does not depend on the order of
        Bullet's pair cache (which depends on the world's history)."""
        limit = margin if margin > 0.0 else -self.tolerance
        worst, d = self.nearest(q, limit)
        return None if worst is None or d >= limit else worst

    def clearance(self, q=None, cap: float = CLEARANCE) -> float:
        """Distance (m) from the arm (and held box) at `q` to the nearest obstacle or non-adjacent
        own link, capped at `cap` (<= `CONTACT_BREAKING`); negative when penetrating."""
        return min(self.nearest(q, cap)[1], cap)

    def nearest(self, q=None, limit: float = CLEARANCE) -> tuple[Collision | None, float]:
        """The nearest pair at `q` if it is nearer than `limit` (<= `CONTACT_BREAKING`), with
        its distance measured afresh; (None, inf) when nothing is that near."""
        if limit > CONTACT_BREAKING + 1e-12:
            raise ValueError(f"margin {limit} m beyond the contact threshold {CONTACT_BREAKING}")
        if q is not None:
            self.set_q(q)
        self.n_checks += 1
        cid = self.client
        p.performCollisionDetection(physicsClientId=cid)
        pairs = set()
        for cp in p.getContactPoints(bodyA=self.robot.body, physicsClientId=cid):
            if cp[8] < limit:
                pairs.add((cp[1], cp[2], cp[3], cp[4]))
        if self.held is not None:
            for cp in p.getContactPoints(bodyA=self.held.body, physicsClientId=cid):
                if cp[8] < limit:
                    pairs.add((cp[1], cp[2], cp[3], cp[4]))
        if not pairs:
            return None, math.inf
        best, dist = None, math.inf
        depth: dict[str, float] = {}  # the other solid of each pair (a link for a self-contact)
        for a, b, la, lb in sorted(pairs):
            for cp in p.getClosestPoints(a, b, CONTACT_BREAKING, linkIndexA=la, linkIndexB=lb,
                                         physicsClientId=cid):
                if cp[8] < dist:
                    best, dist = cp, cp[8]
                if cp[8] < limit:
                    other = self._part(b, lb)
                    depth[other] = max(depth.get(other, 0.0), max(-float(cp[8]), 0.0))
        if best is None:
            return None, dist
        touching = tuple(sorted(depth.items(), key=lambda kv: (-kv[1], kv[0])))
        return replace(self._describe(best), touching=touching), dist

    def hand_contact(self, q, depth: float) -> Collision | None:
        """The first solid that the hand or a finger at `q` goes more than `depth` (m) into
        (the arm's links and the held box are not asked; a self-contact is not counted);
        None if none."""
        self.set_q(q)
        self.n_checks += 1
        cid = self.client
        p.performCollisionDetection(physicsClientId=cid)
        for link in (HAND_LINK, *FINGER_LINKS):
            for cp in p.getContactPoints(bodyA=self.robot.body, linkIndexA=link,
                                         physicsClientId=cid):
                if cp[2] != self.robot.body and cp[8] < -depth:
                    return self._describe(cp)
        return None

    def _part(self, body: int, link: int) -> str:
        if body == self.robot.body:
            return LINK_NAMES.get(link, f"panda_link{link}")
        return self._names.get(body, f"body{body}")

    def _describe(self, cp) -> Collision:
        return Collision(self._part(cp[1], cp[3]), self._part(cp[2], cp[4]), float(cp[8]))

    def body_names(self) -> dict[int, str]:
        return dict(self._names)

    # ---- displacement bounds -------------------------------------------------------------

    def lever_arms(self) -> np.ndarray:
        """Per arm joint i, an upper bound R_i (m) on the distance from joint i's axis to any
        point of the links it moves and of the held box, in every configuration.

        A point at distance r from a revolute axis moves at most r |dq| when the joint turns by
        dq, so along a straight joint-space line qa -> qb no point of the arm or the held box
        moves more than sum_i R_i |qb_i - qa_i| (`geometry.motion.displacement_bound`)."""
        return self._levers.copy()

    def _lever_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(R_i for the arm alone, chain length from each joint's origin to the hand's origin).

        R_i = max over links k moved by joint i of (sum of the fixed distances between the
        joint origins on the way from i to k) + rho_k, where rho_k bounds the distance from
        link k's origin to its collision geometry (the farthest corner of its AABB in the link
        frame; the AABB contains the geometry). The axis of joint i passes through the origin
        of link i, so by the triangle inequality R_i bounds the distance in any configuration.
        """
        rb, cid = self.robot.body, self.client
        n = p.getNumJoints(rb, physicsClientId=cid)
        states = p.getLinkStates(rb, list(range(n)), computeForwardKinematics=True,
                                 physicsClientId=cid)
        origin = [np.array(s[4]) for s in states]
        parent = [p.getJointInfo(rb, k, physicsClientId=cid)[16] for k in range(n)]
        rho = np.zeros(n)
        for k in range(n):
            if p.getCollisionShapeData(rb, k, physicsClientId=cid):
                lo, hi = (np.array(v) for v in p.getAABB(rb, k, physicsClientId=cid))
                corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                                    for z in (lo[2], hi[2])])
                rho[k] = float(np.max(np.linalg.norm(corners - origin[k], axis=1)))

        def chain(i: int, k: int) -> float | None:
            """Path length of joint origins from link i down to link k, None if k is not
            moved by joint i."""
            length = 0.0
            while k != i:
                if k < 0:
                    return None
                length += float(np.linalg.norm(origin[k] - origin[parent[k]]))
                k = parent[k]
            return length

        arms, hand = np.zeros(7), np.zeros(7)
        for i in range(7):
            for k in range(i, n):
                length = chain(i, k)
                if length is not None:
                    arms[i] = max(arms[i], length + rho[k])
            hand[i] = chain(i, HAND_LINK)
        return arms, hand

    # ---- lifetime ------------------------------------------------------------------------

    def close(self) -> None:
        if self.client is not None and self.client >= 0:
            with contextlib.suppress(p.error):
                p.disconnect(physicsClientId=self.client)
            self.client = -1

    def __enter__(self) -> World:  # noqa: PYI034
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def box_corners(box: Box, pose: Pose) -> np.ndarray:
    """The 8 corners of a box at a pose, world frame (for displacement bounds and checks)."""
    T = box_matrix(pose)
    hx, hy, hz = (s / 2 for s in box.size)
    pts = np.array([[sx * hx, sy * hy, sz * hz, 1.0] for sx in (-1, 1) for sy in (-1, 1)
                    for sz in (-1, 1)])
    return (T @ pts.T).T[:, :3]
