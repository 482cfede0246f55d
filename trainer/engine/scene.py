"""The 3D scene of the robot as plain geometry: URDF visuals → triangle meshes posed per frame.

Qt-free, so that both the OpenGL view and the software (QPainter) fallback of the desktop
application draw the same thing, and so that it is tested without Qt.

- :func:`parse_visuals` reads the ``<visual>`` elements of a URDF (``robot_models.urdf``):
  boxes and cylinders with their origin (xyz m, rpy rad, URDF fixed-axis X-Y-Z) and colour.
- :func:`urdf_link_poses` is forward kinematics of the URDF's serial chain (base-frame 4×4
  poses of links 0..5 from the URDF joint angles q), used when no simulation is running;
  while one runs, the application takes the poses from PyBullet (``ArmSim.link_pose``).
- :func:`box_mesh`, :func:`cylinder_mesh`: vertices (n, 3) m and triangle faces (m, 3).
- :data:`GL_FROM_BASE`: the base frame is y-up; 3D viewers orbit about z, so the view draws
  everything through this rotation (view x = base z (reach), view y = base x, view z = base y (up)).
- The paint panel (:data:`PANEL_*`) is the vertical surface the built-in strokes paint.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

#: Base frame (y up) → viewer frame (z up); the same rotation as ``trainer.engine.sim.BASE_TO_WORLD``.
GL_FROM_BASE = np.array([
    [0.0, 0.0, 1.0, 0.0],
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
])

#: Paint panel in the base frame (m): a vertical plate at reach z, lateral x, height y.
#: Assumption: 0.25 m beyond the stroke plane of ``trainer.record.operators.PANEL_CENTRE``.
PANEL_Z_M = 1.95
PANEL_X_M = (0.17 - 0.6, 0.17 + 0.6)
PANEL_Y_M = (0.4 - 0.4, 0.4 + 0.4)
PANEL_THICKNESS_M = 0.01


@dataclass
class Visual:
    """One visual primitive: ``link`` −1 for the fixed base (or a free body), else the URDF link index.

    ``kind``: "box" (size = (x, y, z) m) or "cylinder" (size = (radius, length) m, along local z);
    ``origin``: 4×4 pose in the link frame; ``rgba``: colour 0..1.
    """

    link: int
    kind: str
    size: tuple
    origin: np.ndarray
    rgba: tuple


@dataclass
class Joint:
    name: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    kind: str


def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF rpy (fixed axes X, then Y, then Z): R = Rz(y)·Ry(p)·Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def axis_rotation(axis, angle: float) -> np.ndarray:
    """Rotation matrix about a unit ``axis`` by ``angle`` rad (Rodrigues)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * (K @ K)


def _origin(el) -> np.ndarray:
    H = np.eye(4)
    o = el.find("origin") if el is not None else None
    if o is not None:
        H[:3, 3] = [float(v) for v in o.get("xyz", "0 0 0").split()]
        H[:3, :3] = rpy_matrix(*[float(v) for v in o.get("rpy", "0 0 0").split()])
    return H


def _materials(root) -> dict:
    mats = {}
    for m in root.iter("material"):
        c = m.find("color")
        if c is not None and m.get("name"):
            mats[m.get("name")] = tuple(float(v) for v in c.get("rgba").split())
    return mats


def _link_order(root) -> list[str]:
    """URDF link names in PyBullet's link index order: the child of joint j is link j."""
    return [j.find("child").get("link") for j in root.findall("joint")]


def parse_visuals(urdf_text: str, link: int | None = None) -> list[Visual]:
    """The box/cylinder visuals of a URDF; ``link`` forces one link index for all (a free body)."""
    root = ET.fromstring(urdf_text)
    mats = _materials(root)
    order = _link_order(root)
    out = []
    for ln in root.findall("link"):
        idx = link if link is not None else (order.index(ln.get("name")) if ln.get("name") in order else -1)
        for v in ln.findall("visual"):
            g = v.find("geometry")
            mat = v.find("material")
            rgba = mats.get(mat.get("name"), (0.7, 0.7, 0.7, 1.0)) if mat is not None else (0.7, 0.7, 0.7, 1.0)
            box, cyl = g.find("box"), g.find("cylinder")
            if box is not None:
                out.append(Visual(idx, "box", tuple(float(s) for s in box.get("size").split()), _origin(v), rgba))
            elif cyl is not None:
                out.append(Visual(idx, "cylinder", (float(cyl.get("radius")), float(cyl.get("length"))),
                                  _origin(v), rgba))
    return out


def parse_joints(urdf_text: str) -> list[Joint]:
    root = ET.fromstring(urdf_text)
    joints = []
    for j in root.findall("joint"):
        ax = j.find("axis")
        joints.append(Joint(j.get("name"), j.find("parent").get("link"), j.find("child").get("link"),
                            _origin(j), np.array([float(v) for v in (ax.get("xyz") if ax is not None else "1 0 0").split()]),
                            j.get("type")))
    return joints


def urdf_link_poses(joints: list[Joint], q) -> list[np.ndarray]:
    """Base-frame 4×4 poses of links 0..n−1 (children of the joints, in order) for URDF angles ``q`` (rad)."""
    poses = {}
    out = []
    qi = iter(np.asarray(q, dtype=float))
    for j in joints:
        parent = poses.get(j.parent, np.eye(4))
        H = parent @ j.origin
        if j.kind in ("revolute", "continuous"):
            R = np.eye(4)
            R[:3, :3] = axis_rotation(j.axis, next(qi))
            H = H @ R
        poses[j.child] = H
        out.append(H)
    return out


def box_mesh(size) -> tuple[np.ndarray, np.ndarray]:
    """Box centred at the origin: vertices (8, 3) m, faces (12, 3), outward winding."""
    sx, sy, sz = (0.5 * float(s) for s in size)
    v = np.array([[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)])
    # vertex index = 4·ix + 2·iy + iz
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    f = []
    for a, b, c, d in quads:
        f += [(a, b, c), (a, c, d)]
    return v, np.array(f, dtype=int)


def cylinder_mesh(radius: float, length: float, segments: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Closed cylinder along z, centred at the origin: vertices (2n + 2, 3) m, faces (4n, 3)."""
    n = int(segments)
    phi = 2 * math.pi * np.arange(n) / n
    ring = np.column_stack([radius * np.cos(phi), radius * np.sin(phi)])
    h = 0.5 * float(length)
    v = np.vstack([np.column_stack([ring, np.full(n, -h)]), np.column_stack([ring, np.full(n, h)]),
                   [[0, 0, -h], [0, 0, h]]])
    f = []
    for k in range(n):
        k1 = (k + 1) % n
        f += [(k, k1, n + k1), (k, n + k1, n + k), (2 * n, k1, k), (2 * n + 1, n + k, n + k1)]
    return v, np.array(f, dtype=int)


def visual_mesh(vis: Visual, segments: int = 16) -> tuple[np.ndarray, np.ndarray]:
    if vis.kind == "box":
        return box_mesh(vis.size)
    return cylinder_mesh(vis.size[0], vis.size[1], segments)


def panel_visual() -> Visual:
    """The paint panel as a fixed box visual (base frame)."""
    H = np.eye(4)
    H[:3, 3] = [0.5 * sum(PANEL_X_M), 0.5 * sum(PANEL_Y_M), PANEL_Z_M + 0.5 * PANEL_THICKNESS_M]
    size = (PANEL_X_M[1] - PANEL_X_M[0], PANEL_Y_M[1] - PANEL_Y_M[0], PANEL_THICKNESS_M)
    return Visual(-1, "box", size, H, (0.85, 0.86, 0.80, 1.0))


class RobotScene:
    """Everything the 3D view draws: robot visuals, marker visuals, the panel; and how to pose them.

    ``params``: :class:`robot_models.tr400.TR400Params`. ``world_poses(link_poses, marker_pose)``
    gives the base-frame 4×4 pose of every visual (robot, then marker, then panel).
    """

    def __init__(self, params=None):
        from robot_models.urdf import marker_urdf, robot_urdf

        text = robot_urdf(params)
        self.robot_visuals = parse_visuals(text)
        self.joints = parse_joints(text)
        self.marker_visuals = parse_visuals(marker_urdf(), link=-2)
        self.panel = panel_visual()
        self.visuals = self.robot_visuals + self.marker_visuals + [self.panel]
        self.n_links = len(self.joints)

    def link_poses_from_theta(self, theta) -> list[np.ndarray]:
        """Link poses from the dissertation's θ (rad) by the URDF chain (no PyBullet needed)."""
        from trainer.engine.sim import theta_to_q

        return urdf_link_poses(self.joints, theta_to_q(theta))

    def world_poses(self, link_poses, marker_pose=None) -> list[np.ndarray]:
        """Base-frame pose of each visual in ``self.visuals`` order (marker hidden far away if None)."""
        out = []
        for v in self.robot_visuals:
            parent = np.eye(4) if v.link < 0 else link_poses[v.link]
            out.append(parent @ v.origin)
        M = marker_pose if marker_pose is not None else None
        for v in self.marker_visuals:
            out.append(None if M is None else M @ v.origin)
        out.append(self.panel.origin)
        return out


def triangles(scene: RobotScene, poses, segments: int = 12):
    """All faces of the posed scene in the base frame: (tri (k, 3, 3) m, rgba (k, 4)).

    For the software renderer; visuals with a pose of None are skipped.
    """
    tris, cols = [], []
    for vis, H in zip(scene.visuals, poses):
        if H is None:
            continue
        v, f = visual_mesh(vis, segments)
        w = v @ H[:3, :3].T + H[:3, 3]
        tris.append(w[f])
        cols.append(np.repeat([vis.rgba], len(f), axis=0))
    if not tris:
        return np.zeros((0, 3, 3)), np.zeros((0, 4))
    return np.concatenate(tris), np.concatenate(cols)


def orbit_camera(azimuth_deg: float, elevation_deg: float, distance: float, centre) -> np.ndarray:
    """View matrix (4×4) of a camera orbiting ``centre`` (viewer frame, z up), looking at it."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    c = np.asarray(centre, dtype=float)
    eye = c + distance * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    f = c - eye
    f /= np.linalg.norm(f)
    up = np.array([0.0, 0.0, 1.0])
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    V = np.eye(4)
    V[0, :3], V[1, :3], V[2, :3] = s, u, -f
    V[:3, 3] = -V[:3, :3] @ eye
    return V


def project(points_base: np.ndarray, view: np.ndarray, focal_px: float, cx: float, cy: float):
    """Perspective projection of base-frame points (…, 3) m: (screen x, screen y, depth m)."""
    P = points_base @ GL_FROM_BASE[:3, :3].T
    cam = P @ view[:3, :3].T + view[:3, 3]
    z = np.maximum(-cam[..., 2], 1e-3)
    return cx + focal_px * cam[..., 0] / z, cy - focal_px * cam[..., 1] / z, z
