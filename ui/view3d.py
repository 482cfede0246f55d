"""The 3D view of the robot: OpenGL (pyqtgraph.opengl) or, without an OpenGL context, a software view.

Both draw :class:`trainer.engine.scene.RobotScene` — the URDF's boxes and cylinders posed from the
simulation's link poses each frame, the tool marker, the paint panel — plus the operator's
marker path, the robot's tool path and, in playback, the program as a ghost line. Both orbit
with the left mouse button and zoom with the wheel. A protective stop shows as a red sensor
housing (and the window's banner above the view, ``ui.safety_banner``).

:func:`make_view3d` picks the OpenGL view when a context can be made, else
:class:`SoftwareView3D` (a QPainter projection of the same triangles, painter's algorithm with
flat shading). ``TR400_NO_OPENGL=1`` forces the software view.
"""
from __future__ import annotations

import math
import os
import time

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

from trainer.engine.scene import GL_FROM_BASE, RobotScene, orbit_camera, project

CENTRE_BASE = np.array([0.17, 0.15, 1.1])  # m, base frame: what the camera looks at
CAMERA = (-140.0, 22.0, 3.4)               # azimuth (deg), elevation (deg), distance (m): the robot and
                                           # the paint panel's face (the zigzag on it) both in view
HOUSING_STOP_RGBA = (0.9, 0.1, 0.1, 1.0)
LIGHT = np.array([0.4, 0.3, 0.85]) / np.linalg.norm([0.4, 0.3, 0.85])  # viewer frame (z up)


def opengl_available() -> bool:
    """True if an OpenGL context can be made and made current on this platform."""
    if os.environ.get("TR400_NO_OPENGL"):
        return False
    app = QtGui.QGuiApplication.instance()
    if app is None or QtGui.QGuiApplication.platformName() in ("offscreen", "minimal", "vnc"):
        return False
    try:
        from PySide6.QtGui import QOffscreenSurface, QOpenGLContext

        import pyqtgraph.opengl  # noqa: F401  (needs PyOpenGL)
    except ImportError:
        return False
    ctx = QOpenGLContext()
    if not ctx.create():
        return False
    surf = QOffscreenSurface()
    surf.create()
    ok = ctx.makeCurrent(surf)
    if ok:
        ctx.doneCurrent()
    return bool(ok)


def make_view3d(scene: RobotScene, parent=None, prefer_opengl: bool = True):
    if prefer_opengl and opengl_available():
        return GLView3D(scene, parent)
    return SoftwareView3D(scene, parent)


GHOST_RGBA = (0.3, 0.3, 0.9, 0.6)      # the program's path in playback
GHOST_BAD_RGB = (220, 20, 20)          # its samples that cannot be played


def ghost_bad_mask(xyz, bad):
    """Boolean mask (n,) of the ghost's samples listed in ``bad`` (indices), or None."""
    if xyz is None or bad is None:
        return None
    mask = np.zeros(len(xyz), dtype=bool)
    idx = np.asarray(list(bad), dtype=int)
    mask[idx[(idx >= 0) & (idx < len(xyz))]] = True
    return mask


def ghost_colours(mask):
    """Per-vertex colours of the ghost line: blue, red where ``mask``; one colour if no mask."""
    if mask is None or not mask.any():
        return GHOST_RGBA
    c = np.tile(np.array(GHOST_RGBA, dtype=np.float32), (len(mask), 1))
    c[mask] = (*(np.array(GHOST_BAD_RGB) / 255.0), 1.0)
    return c


def _housing_indices(scene: RobotScene) -> list[int]:
    return [i for i, v in enumerate(scene.visuals) if v.link == 5]


def _lit_shader():
    """A head-light shader: faces towards the camera are bright (pyqtgraph's 'shaded' is lit from behind).

    A new program each call, for one view: a compiled program belongs to the OpenGL context it
    was compiled in (pyqtgraph compiles it at its first use and keeps the id), so one program
    shared by two views' contexts draws nothing in the second.
    """
    from pyqtgraph.opengl.shaders import FragmentShader, ShaderProgram, VertexShader

    return ShaderProgram("tr400-lit", [
        VertexShader("""
            uniform mat4 u_mvp;
            uniform mat3 u_normal;
            attribute vec4 a_position;
            attribute vec3 a_normal;
            attribute vec4 a_color;
            varying vec4 v_color;
            varying vec3 v_normal;
            void main() {
                v_normal = normalize(u_normal * a_normal);
                v_color = a_color;
                gl_Position = u_mvp * a_position;
            }
        """),
        FragmentShader("""
            #ifdef GL_ES
            precision mediump float;
            #endif
            varying vec4 v_color;
            varying vec3 v_normal;
            void main() {
                float p = abs(dot(normalize(v_normal), normalize(vec3(0.35, 0.55, 1.0))));
                vec3 rgb = v_color.rgb * (0.35 + 0.7 * p);
                gl_FragColor = vec4(min(rgb, vec3(1.0)), v_color.a);
            }
        """),
    ])


def _gl_window_class():
    """pyqtgraph's GL view on a QOpenGLWindow (a native child window in a container).

    A QOpenGLWidget makes Qt compose the *whole* top-level window through OpenGL; with a
    software OpenGL (Mesa llvmpipe) that costs ~40 ms per repaint of any widget. In a window
    container the rest of the window stays raster and only the 3D view uses OpenGL.
    """
    from PySide6.QtOpenGL import QOpenGLWindow
    from pyqtgraph.opengl.GLViewWidget import GLViewMixin

    class GLViewWindow(GLViewMixin, QOpenGLWindow):
        def devicePixelRatioF(self):
            return float(self.devicePixelRatio())

    return GLViewWindow


def rigid_groups(scene: RobotScene) -> list[list[int]]:
    """Indices of ``scene.visuals`` that move as one rigid body, one list per body, in order of
    first appearance: the fixed base with the paint panel, each robot link, the marker.

    Two visuals belong together when they share a URDF link (``Visual.link``); the panel (link
    −1, fixed in the base frame) joins the base.
    """
    groups: dict[int, list[int]] = {}
    for i, v in enumerate(scene.visuals):
        groups.setdefault(v.link, []).append(i)
    return list(groups.values())


def merged_mesh(scene: RobotScene, indices, segments: int = 24):
    """One triangle mesh of the visuals ``indices`` in the frame of the first one's parent.

    Returns (vertices (n, 3) m, faces (k, 3) int, face colours (k, 4) 0..1, owners (k,) — the
    visual index of each face, ``inv_origin``): the 4×4 that takes the first visual's pose
    (``RobotScene.world_poses``) to the body's pose, so ``H_body = H_first @ inv_origin`` poses
    the whole mesh with one transform.
    """
    from trainer.engine.scene import visual_mesh

    verts, faces, cols, owners = [], [], [], []
    n = 0
    for i in indices:
        vis = scene.visuals[i]
        v, f = visual_mesh(vis, segments)
        verts.append(v @ vis.origin[:3, :3].T + vis.origin[:3, 3])
        faces.append(np.asarray(f) + n)
        cols.append(np.repeat([vis.rgba], len(f), axis=0))
        owners.append(np.full(len(f), i))
        n += len(v)
    inv_origin = np.linalg.inv(scene.visuals[indices[0]].origin)
    return (np.concatenate(verts), np.concatenate(faces), np.concatenate(cols).astype(np.float32),
            np.concatenate(owners), inv_origin)


class GLView3D(QtWidgets.QWidget):
    """OpenGL view: one GLMeshItem per rigid body (the base with the panel, each link, the
    marker — :func:`rigid_groups`), posed with one ``setTransform`` per body each frame.

    One item per body rather than per primitive (8 instead of 26): each GLMeshItem paint costs
    ~0.4 ms of PyOpenGL calls from Python whatever its size, so the frame's cost follows the
    number of items, not of triangles.
    """

    kind = "opengl"

    def __init__(self, scene: RobotScene, parent=None, native_window: bool = True):
        super().__init__(parent)
        import pyqtgraph.opengl as gl

        self.scene = scene
        self.gl = gl
        if native_window:
            self.view = _gl_window_class()()
            self.container = QtWidgets.QWidget.createWindowContainer(self.view, self)
        else:
            self.view = gl.GLViewWidget()
            self.container = self.view
        self.view.setBackgroundColor((235, 238, 242))
        az, el, dist = CAMERA
        self.view.setCameraPosition(distance=dist, elevation=el, azimuth=az)
        c = GL_FROM_BASE[:3, :3] @ CENTRE_BASE
        self.view.opts["center"] = QtGui.QVector3D(*c)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.container)
        grid = gl.GLGridItem()
        grid.setSize(6, 6)
        grid.setSpacing(0.5, 0.5)
        grid.setColor((150, 150, 160, 120))
        grid.translate(1.0, 0.0, -1.0)
        self.view.addItem(grid)
        self.shader = _lit_shader()  # this view's own: compiled in its own context
        self.items = []       # one GLMeshItem per rigid body, in the order of self.groups
        self.groups = rigid_groups(scene)
        self._inv_origin = []  # per body: first visual's pose → the body's pose
        self._colours = []     # per body: face colours (k, 4), as built
        housing = _housing_indices(scene)
        self._housing = []     # per body with housing faces: (body, face mask)
        for g in self.groups:
            verts, faces, cols, owners, inv = merged_mesh(scene, g, 24)
            md = gl.MeshData(vertexes=verts, faces=faces, faceColors=cols.copy())
            item = gl.GLMeshItem(meshdata=md, shader=self.shader, smooth=False, glOptions="opaque")
            self.view.addItem(item)
            self.items.append(item)
            self._inv_origin.append(inv)
            self._colours.append(cols)
            mask = np.isin(owners, housing)
            if mask.any():
                self._housing.append((len(self.items) - 1, mask))
        self._stopped = False
        self.marker_path = gl.GLLinePlotItem(pos=np.zeros((2, 3)), color=(0.1, 0.5, 0.1, 1.0), width=2,
                                             antialias=True)
        self.tool_path = gl.GLLinePlotItem(pos=np.zeros((2, 3)), color=(0.85, 0.2, 0.1, 1.0), width=2,
                                           antialias=True)
        self.ghost = gl.GLLinePlotItem(pos=np.zeros((2, 3)), color=GHOST_RGBA, width=3, antialias=True)
        self.ghost_bad = None
        for it in (self.marker_path, self.tool_path, self.ghost):
            it.setGLOptions("translucent")
            it.hide()
            self.view.addItem(it)
        self.frames = 0

    def update_scene(self, link_poses, marker_pose=None) -> None:
        """Pose every visual: ``link_poses`` base-frame 4×4 of links 0..5, marker pose or None."""
        from pyqtgraph import Transform3D

        poses = self.scene.world_poses(link_poses, marker_pose)
        for item, g, inv in zip(self.items, self.groups, self._inv_origin):
            H = poses[g[0]]
            if H is None:
                item.hide()
                continue
            item.setTransform(Transform3D(*(GL_FROM_BASE @ H @ inv).ravel()))
            if not item.visible():
                item.show()
        self.frames += 1

    def body_pose(self, k: int) -> np.ndarray:
        """Base-frame 4×4 of body ``k``'s mesh as drawn now (its item's transform, back from GL)."""
        M = np.array(self.items[k].transform().data(), dtype=float).reshape(4, 4).T  # Qt: column-major
        return GL_FROM_BASE.T @ M

    @staticmethod
    def _gl_points(xyz):
        return np.asarray(xyz, dtype=float) @ GL_FROM_BASE[:3, :3].T

    def set_paths(self, marker_xyz=None, tool_xyz=None) -> None:
        """Operator's marker path and the robot's tool path, base-frame points (n, 3) m."""
        for item, xyz in ((self.marker_path, marker_xyz), (self.tool_path, tool_xyz)):
            if xyz is None or len(xyz) < 2:
                item.hide()
            else:
                item.setData(pos=self._gl_points(xyz))
                item.show()

    def set_ghost(self, xyz=None, bad=None) -> None:
        """The program's path in playback (ghost line), base-frame points (n, 3) m, or None;
        ``bad``: indices of samples that cannot be played, drawn red."""
        self.ghost_bad = ghost_bad_mask(xyz, bad)
        if xyz is None or len(xyz) < 2:
            self.ghost.hide()
        else:
            self.ghost.setData(pos=self._gl_points(xyz), color=ghost_colours(self.ghost_bad))
            self.ghost.show()

    def set_stop(self, reason: str | None) -> None:
        stopped = reason is not None
        if stopped != self._stopped:
            for k, mask in self._housing:
                cols = self._colours[k].copy()
                if stopped:
                    cols[mask] = HOUSING_STOP_RGBA
                self.items[k].opts["meshdata"].setFaceColors(cols)
                self.items[k].meshDataChanged()
            self._stopped = stopped

    def grab_image(self) -> QtGui.QImage:
        return self.view.grabFramebuffer()


class SoftwareView3D(QtWidgets.QWidget):
    """Software view: the scene's triangles projected and filled with QPainter (no OpenGL)."""

    kind = "software"
    note = "software view (no OpenGL)"  # the line at its foot (the start-up says OpenGL is loading)

    def __init__(self, scene: RobotScene, parent=None):
        super().__init__(parent)
        self.scene = scene
        self.setMinimumSize(240, 200)
        self.azimuth, self.elevation, self.distance = CAMERA
        self._poses = scene.world_poses(scene.link_poses_from_theta(np.zeros(5)), None)
        self._paths = (None, None)
        self._ghost = None
        self.ghost_bad = None
        self._stop = None
        self._drag = None
        self.frames = 0
        self.min_frame_s = 1.0 / 15
        self._last_paint = 0.0
        self._housing = set(_housing_indices(scene))
        # unposed meshes, once
        from trainer.engine.scene import visual_mesh

        self._meshes = [visual_mesh(v, 10) for v in scene.visuals]
        floor = []
        for k in np.linspace(-2.0, 4.0, 13):
            floor.append(((k, -1.0, -2.0), (k, -1.0, 4.0)))  # x lines (base frame: y is up)
            floor.append(((-2.0, -1.0, k), (4.0, -1.0, k)))
        self._floor = np.array(floor)

    # same interface as GLView3D
    def update_scene(self, link_poses, marker_pose=None) -> None:
        self._poses = self.scene.world_poses(link_poses, marker_pose)
        self.frames += 1
        now = time.perf_counter()
        if now - self._last_paint >= self.min_frame_s:  # software drawing is slow: at most ~15 fps
            self._last_paint = now
            self.update()

    def set_paths(self, marker_xyz=None, tool_xyz=None) -> None:
        self._paths = (marker_xyz, tool_xyz)

    def set_ghost(self, xyz=None, bad=None) -> None:
        self._ghost = xyz
        self.ghost_bad = ghost_bad_mask(xyz, bad)
        self.update()

    def set_stop(self, reason: str | None) -> None:
        if reason != self._stop:
            self._stop = reason
            self.update()

    def grab_image(self) -> QtGui.QImage:
        return self.grab().toImage()

    # camera
    def mousePressEvent(self, ev):
        self._drag = ev.position()

    def mouseMoveEvent(self, ev):
        if self._drag is not None:
            d = ev.position() - self._drag
            self._drag = ev.position()
            self.azimuth -= 0.4 * d.x()
            self.elevation = min(85.0, max(-10.0, self.elevation + 0.4 * d.y()))
            self.update()

    def mouseReleaseEvent(self, ev):
        self._drag = None

    def wheelEvent(self, ev):
        self.distance = min(15.0, max(1.0, self.distance * (0.999 ** ev.angleDelta().y())))
        self.update()

    def _camera(self):
        V = orbit_camera(self.azimuth, self.elevation, self.distance, GL_FROM_BASE[:3, :3] @ CENTRE_BASE)
        f = 0.5 * min(self.width(), self.height()) / math.tan(math.radians(30))
        return V, f, 0.5 * self.width(), 0.5 * self.height()

    def paintEvent(self, ev):
        p = QtGui.QPainter(self)
        p.setRenderHint(QtGui.QPainter.Antialiasing, True)
        p.fillRect(self.rect(), QtGui.QColor(235, 238, 242))
        V, f, cx, cy = self._camera()
        # floor grid
        p.setPen(QtGui.QPen(QtGui.QColor(170, 170, 180), 1))
        sx, sy, _ = project(self._floor.reshape(-1, 3), V, f, cx, cy)
        for k in range(0, len(sx), 2):
            p.drawLine(QtCore.QPointF(sx[k], sy[k]), QtCore.QPointF(sx[k + 1], sy[k + 1]))
        tri, rgba = self._triangles()
        if len(tri):
            X, Y, Z = project(tri, V, f, cx, cy)
            n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]) @ GL_FROM_BASE[:3, :3].T
            n = n / np.maximum(np.linalg.norm(n, axis=1), 1e-12)[:, None]
            eye = np.linalg.inv(V)[:3, 3]
            centroid = tri.mean(axis=1) @ GL_FROM_BASE[:3, :3].T
            facing = np.einsum("ij,ij->i", n, eye - centroid) > 0
            shade = 0.45 + 0.55 * np.abs(n @ LIGHT)
            keep = np.nonzero(facing)[0]
            order = keep[np.argsort(-Z[keep].mean(axis=1))]
            rgb = (np.clip(rgba[:, :3] * shade[:, None], 0.0, 1.0) * 255).astype(int)
            p.setPen(QtCore.Qt.NoPen)
            QPointF, QColor = QtCore.QPointF, QtGui.QColor
            Xl, Yl, rgbl = X.tolist(), Y.tolist(), rgb.tolist()
            for k in order.tolist():
                c = rgbl[k]
                p.setBrush(QColor(c[0], c[1], c[2]))
                x, y = Xl[k], Yl[k]
                p.drawPolygon([QPointF(x[0], y[0]), QPointF(x[1], y[1]), QPointF(x[2], y[2])])
        if self._ghost is not None and self.ghost_bad is not None and self.ghost_bad.any():
            xs, ys, _ = project(np.asarray(self._ghost)[self.ghost_bad], V, f, cx, cy)
            p.setPen(QtGui.QPen(QtGui.QColor(*GHOST_BAD_RGB), 4))
            p.drawPoints(QtGui.QPolygonF([QtCore.QPointF(a, b) for a, b in zip(xs, ys)]))
        for xyz, colour, width in ((self._ghost, QtGui.QColor(70, 70, 230, 150), 3),
                                   (self._paths[0], QtGui.QColor(25, 130, 25), 2),
                                   (self._paths[1], QtGui.QColor(215, 50, 25), 2)):
            if xyz is not None and len(xyz) > 1:
                xs, ys, _ = project(np.asarray(xyz), V, f, cx, cy)
                p.setPen(QtGui.QPen(colour, width))
                p.drawPolyline(QtGui.QPolygonF([QtCore.QPointF(a, b) for a, b in zip(xs, ys)]))
        p.setPen(QtGui.QColor(90, 90, 90))
        p.drawText(8, self.height() - 8, f"{self.note} — drag to orbit, wheel to zoom")
        p.end()

    def _triangles(self):
        """Posed triangles (k, 3, 3) m in the base frame and their colours (k, 4)."""
        tris, cols = [], []
        for i, (vis, H, (v, f)) in enumerate(zip(self.scene.visuals, self._poses, self._meshes)):
            if H is None:
                continue
            w = v @ H[:3, :3].T + H[:3, 3]
            tris.append(w[f])
            rgba = HOUSING_STOP_RGBA if (self._stop is not None and i in self._housing) else vis.rgba
            cols.append(np.repeat([rgba], len(f), axis=0))
        if not tris:
            return np.zeros((0, 3, 3)), np.zeros((0, 4))
        return np.concatenate(tris), np.concatenate(cols)
