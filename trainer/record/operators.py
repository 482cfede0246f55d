"""Simulated operator motions: where the operator holds the tool marker, over time.

Every motion gives the pose C(t) of the tool-marker frame in the TR400 base frame (4×4,
m), the marker's rod (the gun axis) along the frame's z axis. Built-ins:

- ``zigzag``: paint strokes over a 1.0 m × 0.6 m vertical panel in front of the robot, the
  gun axis normal to the panel, 0.3 m/s by default, semicircular turns between strokes;
- ``circle``, ``figure8``, ``line``: closed or back-and-forth curves in the same plane;
- ``step``: a step of the marker (Appendix A4.2), along one base axis;
- ``hold``: the marker held still.

Speeds ramp up smoothly from rest (and down at the end) so the operator's acceleration is
finite. ``spray(t)`` is the gun trigger (flow fraction 0…1): the zigzag sprays along its
strokes while it cruises and not in the turns; line, circle and figure8 while they cruise (not
while starting, stopping or reversing); step and hold do not paint. ``speed`` scales any motion in time. A program file (CSV or motion file) can be
played as an operator too (:class:`ProgramOperator`).
"""
from __future__ import annotations

import bisect
import math

import numpy as np

from trainer.errors import ConfigError

#: Centre of the stroke plane in the base frame (m), in front of the robot at home, and
#: the gun axis (normal to the panel, pointing at it). Assumption: the operator holds the
#: gun 0.25 m from a panel at z = 1.95 m.
PANEL_CENTRE = np.array([0.17, 0.40, 1.70])
PANEL_NORMAL = np.array([0.0, 0.0, 1.0])
RAMP_S = 0.4  # s, smooth start/stop of every built-in motion


def _smooth_distance(t: float, v: float, length: float, ramp: float = RAMP_S) -> float:
    """Arc length travelled at time t: accelerate over ``ramp`` (cosine), cruise at v, stop at ``length``.

    The acceleration is continuous (raised-cosine speed ramp), so the operator's path is C¹ in
    velocity, like a hand's.
    """
    if t <= 0.0:
        return 0.0
    ramp_len = 0.5 * v * ramp  # distance covered while ramping
    if length <= 2 * ramp_len:  # too short to cruise: scale the ramp down
        ramp = length / v
        ramp_len = 0.5 * v * ramp
    cruise = (length - 2 * ramp_len) / v
    total = 2 * ramp + cruise
    if t >= total:
        return length
    if t < ramp:
        # ∫ v (1 − cos(πτ/ramp))/2 dτ
        return 0.5 * v * (t - ramp / math.pi * math.sin(math.pi * t / ramp))
    if t < ramp + cruise:
        return ramp_len + v * (t - ramp)
    tau = total - t
    return length - 0.5 * v * (tau - ramp / math.pi * math.sin(math.pi * tau / ramp))


def _motion_time(v: float, length: float, ramp: float = RAMP_S) -> float:
    ramp_len = 0.5 * v * ramp
    if length <= 2 * ramp_len:
        return 2 * length / v
    return 2 * ramp + (length - 2 * ramp_len) / v


class OperatorMotion:
    """Base class: ``pose(t)`` is the marker pose C(t) (4×4, base frame, m); ``duration`` in s."""

    name = "motion"
    duration: float = math.inf

    def pose(self, t: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def position(self, t: float) -> np.ndarray:
        return self.pose(t)[:3, 3]

    def poses(self, t) -> np.ndarray:
        """``pose`` at each of the times t (N,) s: (N, 4, 4) (for the painter's coat)."""
        return np.array([self.pose(float(x)) for x in np.asarray(t, dtype=float)]).reshape(-1, 4, 4)

    def spray(self, t: float) -> float:
        """The gun trigger at time t: flow fraction 0…1 (a painting motion sprays throughout)."""
        return 1.0


class _PlanarPath(OperatorMotion):
    """A path in the stroke plane, traversed at constant speed with smooth ramps.

    The path is tabulated once over its arc length (``_points``, 1 mm spacing or finer) and
    interpolated, so ``pose`` does no more than a table look-up and a blend.
    """

    def __init__(self, points: np.ndarray, speed_mps: float, rotation: np.ndarray, loop_count: int = 1):
        if not speed_mps > 0:
            raise ConfigError(f"operator speed must be positive, got {speed_mps}")
        seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
        self._s = np.concatenate([[0.0], np.cumsum(seg)])
        self._pts = points
        self.length = float(self._s[-1])
        self.speed = float(speed_mps)
        self._R = rotation
        self._H = np.eye(4)
        self._H[:3, :3] = rotation
        self._s_list = self._s.tolist()
        self._pt_list = points.tolist()
        self.duration = _motion_time(self.speed, self.length)

    def pose(self, t: float) -> np.ndarray:
        s = _smooth_distance(t, self.speed, self.length)
        # linear interpolation in the arc-length table (bisect on lists: this runs every control period)
        sl = self._s_list
        i = bisect.bisect_right(sl, s) - 1
        i = 0 if i < 0 else (len(sl) - 2 if i > len(sl) - 2 else i)
        f = (s - sl[i]) / (sl[i + 1] - sl[i]) if sl[i + 1] > sl[i] else 0.0
        a, b = self._pt_list[i], self._pt_list[i + 1]
        H = self._H.copy()
        H[:3, 3] = (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]))
        return H

    def poses(self, t) -> np.ndarray:
        """``pose`` at each of the times t (N,) s, the table look-up and blend done at once."""
        s = np.array([_smooth_distance(float(x), self.speed, self.length) for x in np.asarray(t, dtype=float)])
        H = np.tile(self._H, (len(s), 1, 1))
        for c in range(3):
            H[:, c, 3] = np.interp(s, self._s, self._pts[:, c])
        return H

    def spray(self, t: float) -> float:
        """On while the motion cruises, off while it speeds up and stops (a painter triggers the
        gun in motion: at rest it would pile paint on one spot)."""
        return 1.0 if RAMP_S <= t <= self.duration - RAMP_S else 0.0


def _panel_rotation(normal=PANEL_NORMAL) -> np.ndarray:
    """Marker orientation with z along the panel normal and y as close to base up as possible."""
    z = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    y = np.array([0.0, 1.0, 0.0]) - z[1] * z
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    return np.column_stack([x, y, z])


def _in_plane(u: np.ndarray, v: np.ndarray, centre=PANEL_CENTRE) -> np.ndarray:
    """Points centre + u·x̂ + v·ŷ of the stroke plane (u lateral, v up), (N, 3)."""
    R = _panel_rotation()
    return centre[None, :] + np.outer(u, R[:, 0]) + np.outer(v, R[:, 1])


def zigzag_points(width=1.0, height=0.6, strokes=7, step=0.002) -> np.ndarray:
    """Stroke pattern: horizontal strokes from the top down joined by semicircular turns."""
    return _zigzag(width, height, strokes, step)[0]


def _zigzag(width, height, strokes, step):
    """The zigzag's points (N, 3) and the arc-length intervals (m) of its straight strokes."""
    gap = height / (strokes - 1)
    r = gap / 2
    stroke_rows = []  # (first, end) point index of each stroke
    us, vs = [], []
    top = height / 2
    half = width / 2 - r  # strokes end where the turn begins, keeping within the panel width
    for k in range(strokes):
        v = top - k * gap
        left_to_right = k % 2 == 0
        a, b = (-half, half) if left_to_right else (half, -half)
        n = max(2, int(abs(b - a) / step))
        stroke_rows.append((sum(map(len, us)), sum(map(len, us)) + n))
        us.append(np.linspace(a, b, n, endpoint=False))
        vs.append(np.full(n, v))
        if k < strokes - 1:
            m = max(8, int(math.pi * r / step))
            phi = np.linspace(math.pi / 2, -math.pi / 2, m, endpoint=False)
            side = 1.0 if left_to_right else -1.0
            us.append(b + side * r * np.cos(phi))
            vs.append(v - r + r * np.sin(phi))
    us.append([b])  # the end point of the last stroke
    vs.append([top - (strokes - 1) * gap])
    pts = _in_plane(np.concatenate(us), np.concatenate(vs))
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return pts, [(float(s[i]), float(s[j])) for i, j in stroke_rows]


class Zigzag(_PlanarPath):
    """The zigzag; the gun is on along the straight strokes across the panel while the motion
    cruises, off in the turns at the strokes' ends and while it speeds up or stops."""

    name = "zigzag"

    def __init__(self, speed_mps: float = 0.3, width: float = 1.0, height: float = 0.6, strokes: int = 7):
        pts, self._strokes = _zigzag(width, height, strokes, 0.002)
        super().__init__(pts, speed_mps, _panel_rotation())

    def spray(self, t: float) -> float:
        if t < RAMP_S or t > self.duration - RAMP_S:
            return 0.0
        s = _smooth_distance(t, self.speed, self.length)
        return 1.0 if any(a <= s < b for a, b in self._strokes) else 0.0


class Circle(_PlanarPath):
    name = "circle"

    def __init__(self, speed_mps: float = 0.3, radius: float = 0.2, turns: int = 2):
        phi = np.linspace(0, 2 * math.pi * turns, int(2000 * turns) + 1)
        super().__init__(_in_plane(radius * np.sin(phi), radius * (1 - np.cos(phi)) - radius * 0.0), speed_mps,
                         _panel_rotation())


class Figure8(_PlanarPath):
    name = "figure8"

    def __init__(self, speed_mps: float = 0.3, width: float = 0.6, height: float = 0.3, loops: int = 2):
        phi = np.linspace(0, 2 * math.pi * loops, int(3000 * loops) + 1)
        super().__init__(_in_plane(0.5 * width * np.sin(phi), 0.5 * height * np.sin(2 * phi)), speed_mps,
                         _panel_rotation())


class Line(OperatorMotion):
    """Straight lateral strokes of ``length`` m, back and forth; each pass starts and ends at rest.

    A painter reverses at the end of a stroke by stopping, so every pass has its own smooth
    speed profile (:func:`_smooth_distance`) — a reversal at full speed would be a step in
    velocity that no hand makes.
    """

    name = "line"

    def __init__(self, speed_mps: float = 0.3, length: float = 0.6, passes: int = 2):
        if not speed_mps > 0:
            raise ConfigError(f"operator speed must be positive, got {speed_mps}")
        self.speed, self.length, self.passes = float(speed_mps), float(length), int(passes)
        self._pass_time = _motion_time(self.speed, self.length)
        self.duration = self.passes * self._pass_time
        self._H = np.eye(4)
        self._H[:3, :3] = _panel_rotation()
        self._x = self._H[:3, 0].copy()
        self._start = PANEL_CENTRE - 0.5 * self.length * self._x

    def spray(self, t: float) -> float:
        """On while a pass cruises, off while it starts and stops (at the reversals)."""
        k = min(int(max(t, 0.0) // self._pass_time), self.passes - 1)
        tau = t - k * self._pass_time
        return 1.0 if RAMP_S <= tau <= self._pass_time - RAMP_S else 0.0

    def pose(self, t: float) -> np.ndarray:
        k = min(int(max(t, 0.0) // self._pass_time), self.passes - 1)
        s = _smooth_distance(t - k * self._pass_time, self.speed, self.length)
        u = s if k % 2 == 0 else self.length - s
        H = self._H.copy()
        H[:3, 3] = self._start + u * self._x
        return H


class Step(OperatorMotion):
    """A step of the marker at ``t_step`` by ``size_m`` along base ``axis`` (Appendix A4.2)."""

    name = "step"

    def __init__(self, size_m: float = 0.01, axis=(0.0, 1.0, 0.0), t_step: float = 0.2, duration: float = 1.5):
        self.size = float(size_m)
        self.axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
        self.t_step = float(t_step)
        self.duration = float(duration)
        self._H0 = np.eye(4)
        self._H0[:3, :3] = _panel_rotation()
        self._H0[:3, 3] = PANEL_CENTRE

    def spray(self, t: float) -> float:
        return 0.0  # a sensor experiment, not painting

    def pose(self, t: float) -> np.ndarray:
        H = self._H0.copy()
        if t >= self.t_step:
            H[:3, 3] += self.size * self.axis
        return H


class Hold(OperatorMotion):
    name = "hold"

    def __init__(self, duration: float = 5.0, pose: np.ndarray | None = None):
        self.duration = float(duration)
        if pose is None:
            pose = np.eye(4)
            pose[:3, :3] = _panel_rotation()
            pose[:3, 3] = PANEL_CENTRE
        self._H = np.asarray(pose, dtype=float)

    def pose(self, t: float) -> np.ndarray:
        return self._H.copy()

    def spray(self, t: float) -> float:
        return 0.0  # held still: the gun off (it would pile paint on one spot)


class ProgramOperator(OperatorMotion):
    """An operator that moves the marker along a recorded program (linear position, slerp rotation),
    with the program's trigger (held from each sample; a program without one sprays throughout)."""

    name = "file"

    def __init__(self, program):
        from scipy.spatial.transform import Rotation, Slerp  # (here: the window lists operators without scipy)

        self._t = np.asarray(program.t, dtype=float) - float(program.t[0])
        self._p = np.asarray(program.position, dtype=float)
        self._slerp = Slerp(self._t, Rotation.from_quat(program.quaternion)) if len(self._t) > 1 else None
        self._q0 = Rotation.from_quat(program.quaternion[0])
        self.duration = float(self._t[-1])
        self._spray = None if program.spray is None else np.asarray(program.spray, dtype=float)
        self.spray_assumed = program.spray is None  # no trigger in the file: the gun on throughout

    def spray(self, t: float) -> float:
        if self._spray is None:
            return 1.0
        i = int(np.searchsorted(self._t, min(max(t, 0.0), self.duration), side="right")) - 1
        return float(self._spray[max(i, 0)])

    def pose(self, t: float) -> np.ndarray:
        tc = min(max(t, 0.0), self.duration)
        H = np.eye(4)
        H[:3, :3] = (self._slerp(tc) if self._slerp is not None else self._q0).as_matrix()
        for i in range(3):
            H[i, 3] = np.interp(tc, self._t, self._p[:, i])
        return H


class TimeScaled(OperatorMotion):
    """Any motion played ``factor`` times faster (``--speed K``)."""

    def __init__(self, inner: OperatorMotion, factor: float):
        if not factor > 0:
            raise ConfigError(f"speed must be positive, got {factor}", parameter="speed")
        self.inner, self.factor = inner, float(factor)
        self.name = inner.name
        self.duration = inner.duration / self.factor
        self.spray_assumed = getattr(inner, "spray_assumed", False)

    def pose(self, t: float) -> np.ndarray:
        return self.inner.pose(t * self.factor)

    def poses(self, t) -> np.ndarray:
        return self.inner.poses(np.asarray(t, dtype=float) * self.factor)

    def spray(self, t: float) -> float:
        return self.inner.spray(t * self.factor)


BUILTINS = {"zigzag": Zigzag, "circle": Circle, "figure8": Figure8, "line": Line, "step": Step, "hold": Hold}


def make_operator(name: str, speed: float = 1.0) -> OperatorMotion:
    """A built-in motion by name, or a CSV / motion file by path; ``speed`` scales it in time.

    For the speed-parametrised built-ins (zigzag, circle, figure8, line) ``speed`` multiplies
    the path speed (0.3 m/s by default) — the same thing as time scaling.
    """
    if name in BUILTINS:
        motion = BUILTINS[name]()
    else:
        from trainer.files.motion_file import load_operator_file  # a file path

        motion = ProgramOperator(load_operator_file(name))
    return motion if speed == 1.0 else TimeScaled(motion, speed)
