"""Synthetic programs for tests and benchmarks: a smooth zigzag on a vertical panel.

The panel is in front of the robot at z ≈ ``z0`` (m, the reach direction, the sensor sits at
z ≈ 1.76 m at home), strokes along x (lateral, amplitude ``half_width``), rows going up and
down between ``y_lo`` and ``y_hi`` (y up). x(τ) = A·sin(2πfτ) with A·2πf = ``speed`` (m/s,
the peak stroke speed); y goes up and down once over the whole program (a cosine). The program
time τ(t) starts and ends at rest (a smooth ramp of ``ramp_s``), so a recording of it is a
rest-to-rest motion. The tool axis is +z (into the panel), roll zero.
"""
from __future__ import annotations

import numpy as np

from trainer.files.program import MotionProgram


def ramped_time(duration: float, rate_hz: float, ramp_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Sample times t (s) and the program time τ(t) (s) that starts and ends at rest: its rate
    rises over ``ramp_s`` (smoothstep), stays 1, and falls over the last ``ramp_s``."""
    n = int(round(duration * rate_hz)) + 1
    t = np.arange(n) / rate_hz

    def smooth(u):
        u = np.clip(u, 0.0, 1.0)
        return u * u * (3 - 2 * u)
    v = smooth(t / ramp_s) * smooth((t[-1] - t) / ramp_s)
    return t, np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])


def zigzag_program(duration: float = 20.0, rate_hz: float = 80.0, speed: float = 0.3,
                   half_width: float = 0.5, y_lo: float = 0.1, y_hi: float = 0.7, z0: float = 1.75,
                   ramp_s: float = 1.0, noise_std: float = 0.0, rng: np.random.Generator | None = None,
                   center_x: float = 0.0) -> MotionProgram:
    """A zigzag program sampled at ``rate_hz`` for ``duration`` s (see module docstring).

    ``noise_std``: m, Gaussian noise on the sample positions (needs ``rng``), like a recording's.
    """
    t, tau = ramped_time(duration, rate_hz, ramp_s)
    n = len(t)
    f = speed / (2 * np.pi * half_width)
    x = center_x + half_width * np.sin(2 * np.pi * f * tau)
    T = tau[-1]
    ph = tau / T
    y = y_lo + (y_hi - y_lo) * 0.5 * (1 - np.cos(2 * np.pi * ph))  # up, then down
    z = np.full(n, z0)
    pos = np.stack([x, y, z], axis=1)
    if noise_std > 0:
        if rng is None:
            raise ValueError("noise needs an rng")
        pos = pos + rng.normal(0.0, noise_std, pos.shape)
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    return MotionProgram(t=t, position=pos, quaternion=quat, sample_rate_hz=float(rate_hz),
                         meta={"synthetic": "zigzag", "speed_mps": speed})


def lissajous_program(duration: float = 12.0, rate_hz: float = 80.0, speed: float = 0.3,
                      half_width: float = 0.4, half_height: float = 0.25, y0: float = 0.4, z0: float = 1.75,
                      tilt_deg: float = 4.0, ramp_s: float = 1.0) -> MotionProgram:
    """A Lissajous sweep over the panel (x : y frequencies 3 : 2) at about ``speed`` m/s, with the
    gun tilting ±``tilt_deg`` about the lateral and the vertical axes as it goes (m, s, deg).

    x = A·sin(3φ + π/2), y = y0 + B·sin(2φ), φ(t) from a smooth ramp as :func:`zigzag_program`;
    the tool axis is +z turned by tilt·sin(2φ) about x, then tilt·cos(3φ) about y.
    """
    from scipy.spatial.transform import Rotation

    t, tau = ramped_time(duration, rate_hz, ramp_s)
    n = len(t)
    # φ rate so that the mean tool speed is about ``speed``: |d(x, y)/dφ| averages ≈ the ellipse's
    w = speed / np.sqrt(0.5 * ((3 * half_width) ** 2 + (2 * half_height) ** 2))
    ph = w * tau
    x = half_width * np.sin(3 * ph + np.pi / 2)
    y = y0 + half_height * np.sin(2 * ph)
    pos = np.stack([x, y, np.full(n, z0)], axis=1)
    tilt = np.radians(tilt_deg)
    rot = Rotation.from_euler("xy", np.stack([tilt * np.sin(2 * ph), tilt * np.cos(3 * ph)], axis=1))
    return MotionProgram(t=t, position=pos, quaternion=rot.as_quat(), sample_rate_hz=float(rate_hz),
                         meta={"synthetic": "lissajous", "speed_mps": speed, "tilt_deg": tilt_deg})
