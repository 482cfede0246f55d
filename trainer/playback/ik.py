"""Fast 5-DOF inverse kinematics of the TR400 tool tip: plain-float and batched (numpy) Newton.

The same problem as :func:`robot_models.tr400.inverse_kinematics` — a tool point and tool axis
(roll free) — written for speed, and held equal to it by the tests:

- the tool tip is ``T·W`` with ``W`` fixed in the wrist frame 5 (W = M'·F', see frames.py);
- wrist (A1.1)–(A1.3), (A1.7), (A1.8): ``R5 = Ry(θ1)·Rx(θ3 + θ4)·Ry(θ5)``,
  ``p5 = Ry(θ1)·[D, a2 c2 − a3 s3, a2 s2 + a3 c3]``; tool point ``p = p5 + R5·o``, tool axis
  ``z = R5·w_z`` (o, w_x, w_y, w_z: translation and columns of W);
- residual r = [p − p_t (3, base frame, m); −y·z_t, x·z_t (2, rad)], x, y the tool's own x, y
  axes — zero when the axes coincide; its Jacobian is analytic from the joint axes
  (θ1 about base y; θ2 translates link 3, the parallelogram keeps its orientation; θ3 about x1
  through the elbow; θ4 about x1 through the wrist point; θ5 about y4 through it), as in
  ``tr400.sensor_jacobian``;
- Newton step J·Δθ = −r, steps larger than 0.3 rad are scaled down (stay on the guess's branch).
"""
from __future__ import annotations

import math

import numpy as np

from robot_models import tr400

MAX_STEP_RAD = 0.3   # rad, largest Newton step component (damping, as tr400.inverse_kinematics)


def _split(W: np.ndarray):
    W = np.asarray(W, dtype=float)
    return W[:3, 3].copy(), W[:3, 0].copy(), W[:3, 1].copy(), W[:3, 2].copy()


# ---------------------------------------------------------------- batched (numpy) ----------

def tool_frames(theta: np.ndarray, W: np.ndarray, arm: tr400.TR400Params):
    """Tool point p (n,3) m and axes x, y, z (n,3 each) in the base frame for θ (n,5) rad."""
    o, wx, wy, wz = _split(W)
    th = np.atleast_2d(np.asarray(theta, dtype=float))
    c1, s1 = np.cos(th[:, 0]), np.sin(th[:, 0])
    c2, s2 = np.cos(th[:, 1]), np.sin(th[:, 1])
    c3, s3 = np.cos(th[:, 2]), np.sin(th[:, 2])
    al = th[:, 2] + th[:, 3]
    ca, sa = np.cos(al), np.sin(al)
    c5, s5 = np.cos(th[:, 4]), np.sin(th[:, 4])

    def rot5(v):  # R5·v = Ry1·(Rx(α)·Ry5·v)
        q0 = c5 * v[0] + s5 * v[2]
        q1 = sa * s5 * v[0] + ca * v[1] - sa * c5 * v[2]
        q2 = -ca * s5 * v[0] + sa * v[1] + ca * c5 * v[2]
        return np.stack([c1 * q0 + s1 * q2, q1, -s1 * q0 + c1 * q2], axis=1)

    ly = arm.a2 * c2 - arm.a3 * s3
    lz = arm.a2 * s2 + arm.a3 * c3
    p5 = np.stack([c1 * arm.D + s1 * lz, ly, -s1 * arm.D + c1 * lz], axis=1)
    return p5 + rot5(o), rot5(wx), rot5(wy), rot5(wz), (c1, s1, c2, s2, ca, sa, p5)


def residual_jacobian(theta, pt, zt, W, arm):
    """Residual r (n,5) and Jacobian J (n,5,5) of the tool-tip problem at θ (n,5)."""
    p, x, y, z, (c1, s1, c2, s2, ca, sa, p5) = tool_frames(theta, W, arm)
    n = p.shape[0]
    r = np.empty((n, 5))
    r[:, :3] = p - pt
    r[:, 3] = -np.einsum("ij,ij->i", y, zt)
    r[:, 4] = np.einsum("ij,ij->i", x, zt)
    zero = np.zeros(n)
    one = np.ones(n)
    x1 = np.stack([c1, zero, -s1], axis=1)
    elbow = np.stack([s1 * arm.a2 * s2, arm.a2 * c2, c1 * arm.a2 * s2], axis=1)
    y4 = np.stack([s1 * sa, ca, c1 * sa], axis=1)
    ey = np.stack([zero, one, zero], axis=1)
    J = np.empty((n, 5, 5))
    for i, (w, pt_axis) in enumerate(((ey, None), (None, None), (x1, elbow), (x1, p5), (y4, p5))):
        if i == 1:
            J[:, :3, 1] = np.stack([s1 * arm.a2 * c2, -arm.a2 * s2, c1 * arm.a2 * c2], axis=1)
            J[:, 3:, 1] = 0.0
            continue
        lever = p if pt_axis is None else p - pt_axis
        J[:, :3, i] = np.cross(w, lever)
        J[:, 3, i] = -np.einsum("ij,ij->i", np.cross(w, y), zt)
        J[:, 4, i] = np.einsum("ij,ij->i", np.cross(w, x), zt)
    return r, J


def solve_batch(guess, pt, zt, W, arm, tol=1e-10, max_iter=15):
    """Newton on every row at once. Returns (θ (n,5), converged (n,) bool, |r| (n,))."""
    th = np.array(guess, dtype=float, copy=True)
    pt = np.asarray(pt, dtype=float)
    zt = np.asarray(zt, dtype=float)
    n = th.shape[0]
    active = np.arange(n)
    res = np.full(n, np.inf)
    conv = np.zeros(n, dtype=bool)
    for _ in range(max_iter + 1):
        if active.size == 0:
            break
        r, J = residual_jacobian(th[active], pt[active], zt[active], W, arm)
        nr = np.sqrt(np.einsum("ij,ij->i", r, r))
        res[active] = nr
        done = nr < tol
        conv[active[done]] = True
        keep = ~done
        active, r, J = active[keep], r[keep], J[keep]
        if active.size == 0 or _ == max_iter:
            break
        ok = np.abs(np.linalg.det(J)) > 1e-14
        step = np.zeros_like(r)
        if ok.any():
            step[ok] = -np.linalg.solve(J[ok], r[ok][:, :, None])[:, :, 0]
        big = np.max(np.abs(step), axis=1)
        scale = np.where(big > MAX_STEP_RAD, MAX_STEP_RAD / np.maximum(big, 1e-300), 1.0)
        th[active] += step * scale[:, None]
        bad = ~ok
        if bad.any():  # singular Jacobian: stop those rows, they stay unconverged
            active = active[~bad]
    return th, conv, res


# ---------------------------------------------------------------- plain floats -------------

def _solve5(A, b):
    """Gaussian elimination with partial pivoting on a 5×5 list-of-lists; None if singular."""
    M = [row[:] + [bi] for row, bi in zip(A, b)]
    for k in range(5):
        piv, big = k, abs(M[k][k])
        for i in range(k + 1, 5):
            if abs(M[i][k]) > big:
                piv, big = i, abs(M[i][k])
        if big < 1e-14:
            return None
        if piv != k:
            M[k], M[piv] = M[piv], M[k]
        rk = M[k]
        inv = 1.0 / rk[k]
        for i in range(k + 1, 5):
            ri = M[i]
            f = ri[k] * inv
            if f != 0.0:
                for j in range(k, 6):
                    ri[j] -= f * rk[j]
    x = [0.0] * 5
    for k in range(4, -1, -1):
        s = M[k][5]
        for j in range(k + 1, 5):
            s -= M[k][j] * x[j]
        x[k] = s / M[k][k]
    return x


class ScalarIK:
    """Plain-float Newton for one sample at a time (the warm-started sequential pass)."""

    def __init__(self, W: np.ndarray, arm: tr400.TR400Params):
        o, wx, wy, wz = _split(W)
        self.o, self.wx, self.wy, self.wz = (tuple(float(v) for v in a) for a in (o, wx, wy, wz))
        self.a2, self.a3, self.D = float(arm.a2), float(arm.a3), float(arm.D)

    def residual_jacobian(self, th, pt, zt):
        t1, t2, t3, t4, t5 = th
        c1, s1 = math.cos(t1), math.sin(t1)
        c2, s2 = math.cos(t2), math.sin(t2)
        c3, s3 = math.cos(t3), math.sin(t3)
        ca, sa = math.cos(t3 + t4), math.sin(t3 + t4)
        c5, s5 = math.cos(t5), math.sin(t5)

        def rot5(v):
            q0 = c5 * v[0] + s5 * v[2]
            q1 = sa * s5 * v[0] + ca * v[1] - sa * c5 * v[2]
            q2 = -ca * s5 * v[0] + sa * v[1] + ca * c5 * v[2]
            return (c1 * q0 + s1 * q2, q1, -s1 * q0 + c1 * q2)

        a2, a3 = self.a2, self.a3
        ly = a2 * c2 - a3 * s3
        lz = a2 * s2 + a3 * c3
        p5 = (c1 * self.D + s1 * lz, ly, -s1 * self.D + c1 * lz)
        ro = rot5(self.o)
        p = (p5[0] + ro[0], p5[1] + ro[1], p5[2] + ro[2])
        x, y = rot5(self.wx), rot5(self.wy)
        zx, zy, zz = zt
        r = [p[0] - pt[0], p[1] - pt[1], p[2] - pt[2],
             -(y[0] * zx + y[1] * zy + y[2] * zz), x[0] * zx + x[1] * zy + x[2] * zz]

        def cross(a, b):
            return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])

        x1 = (c1, 0.0, -s1)
        elbow = (s1 * a2 * s2, a2 * c2, c1 * a2 * s2)
        y4 = (s1 * sa, ca, c1 * sa)
        J = [[0.0] * 5 for _ in range(5)]
        axes = (((0.0, 1.0, 0.0), (0.0, 0.0, 0.0)), None, (x1, elbow), (x1, p5), (y4, p5))
        for i, ax in enumerate(axes):
            if ax is None:
                J[0][i], J[1][i], J[2][i] = s1 * a2 * c2, -a2 * s2, c1 * a2 * c2
                J[3][i] = J[4][i] = 0.0
                continue
            w, q = ax
            v = cross(w, (p[0] - q[0], p[1] - q[1], p[2] - q[2]))
            wy_ = cross(w, y)
            wx_ = cross(w, x)
            J[0][i], J[1][i], J[2][i] = v
            J[3][i] = -(wy_[0] * zx + wy_[1] * zy + wy_[2] * zz)
            J[4][i] = wx_[0] * zx + wx_[1] * zy + wx_[2] * zz
        return r, J

    def solve(self, guess, pt, zt, tol=1e-10, max_iter=20):
        """(θ list, converged bool, |r|) from ``guess``; pt, zt: 3-tuples (m, unit)."""
        th = [float(v) for v in guess]
        nr = math.inf
        for it in range(max_iter + 1):
            r, J = self.residual_jacobian(th, pt, zt)
            nr = math.sqrt(sum(v * v for v in r))
            if nr < tol:
                return th, True, nr
            if it == max_iter:
                break
            step = _solve5(J, [-v for v in r])
            if step is None:
                return th, False, nr
            big = max(abs(v) for v in step)
            if big > MAX_STEP_RAD:
                f = MAX_STEP_RAD / big
                step = [v * f for v in step]
            th = [a + b for a, b in zip(th, step)]
        return th, False, nr
