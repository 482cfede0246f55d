"""The step experiment of Appendix A4.2: the tool marker jumps, one servo follows.

The marker is moved once, at t = 0, to where the sensor would be if servo ``servo`` alone
turned by the Δθ that moves the sensor origin ``size`` m (a step "for one servo"), and held
there. It runs in the shared session loop
(:class:`trainer.engine.session.Session`): every control period the joint errors come from the true
marker deviation ᴹD through the inverse Jacobian (A1.24), (A1.14) — tool tracking with a perfect
sensor (:class:`StepReference`); every physics step the servo controller, the hydraulic servos
and PyBullet run, with the session's supervision, and a probe samples the response.

The response is the tool (sensor-frame origin) displacement along the step direction,
normalised by the step size, sampled every physics step (1 ms). Figures: rise time (10 %→90 %),
overshoot (fraction of the step), settling time (last exit from a ±5 % band), peak chamber
pressure, and the dominant oscillation frequency (rad/s) of the response after its first
peak (None if the residual oscillation is below 1 % of the step).
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from robot_models import tr400

from trainer.config import Config
from trainer.engine.loop import ReferenceSource
from trainer.errors import ConfigError

SETTLING_BAND = 0.05  # -, ±5 % of the step


@dataclass
class StepResult:
    """Time series of a step run (1 ms) and its figures. Arrays: t (n,), y (n,) normalised
    response, theta (n, 5) rad, u (n, 5), p (n, 5, 2) Pa."""

    preset: str
    servo: int
    size_m: float
    t: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    u: np.ndarray
    p: np.ndarray
    figures: dict = field(default_factory=dict)
    stopped: str | None = None

    def report(self) -> dict:
        return {"preset": self.preset, "servo": self.servo, "step_size_m": self.size_m,
                **self.figures, "stopped": self.stopped}


def step_direction(theta, servo: int, arm) -> np.ndarray:
    """Unit vector (sensor frame) along which servo ``servo`` (1-based) moves the sensor origin."""
    J = tr400.sensor_jacobian(theta, arm)
    v = J[:3, servo - 1]
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        raise ConfigError(f"servo {servo} does not move the sensor origin at this pose; step another servo")
    return v / n


class StepReference(ReferenceSource):
    """Session reference of the step experiment: the marker held at one pose C, a perfect sensor.

    Joint errors from the true marker deviation ᴹD through (A1.24), (A1.14) — tool tracking with
    the sensor's measurement and inversion left out, as the step isolates the servo.
    """

    def __init__(self, C: np.ndarray, duration: float):
        self.C = np.asarray(C, dtype=float)
        self.duration = float(duration)
        self.last_p = None

    def error(self, ctx, t: float, theta):
        ctx.set_marker_pose(self.C)
        D = tr400.invert_pose(ctx.true_sensor_pose()) @ self.C
        return tr400.joint_error(theta, tr400.delta_vector(D), ctx.arm), None


class StepRun:
    """One step experiment, run by the shared session loop (:class:`trainer.engine.session.Session`)
    with a :class:`StepReference` and a 1 ms probe that samples the response."""

    def __init__(self, cfg: Config, servo: int = 3, size: float = 0.01, preset: str | None = None,
                 theta0=None):
        from trainer.config import apply_override

        if servo not in (1, 2, 3, 4, 5):
            raise ConfigError(f"servo must be 1..5, got {servo}", parameter="servo")
        if not (0 < abs(size) < 0.012):
            raise ConfigError(f"step size must be within the sensor's 12 mm radial range, got {size * 1e3:.1f} mm")
        self.cfg = copy.deepcopy(cfg)
        self.servo = servo
        self.size = float(size)
        self.preset = str(preset or cfg.control.preset)
        apply_override(self.cfg, f"control.preset={self.preset}")
        arm = self.cfg.arm
        self.theta0 = tr400.home_theta(arm) if theta0 is None else np.asarray(theta0, dtype=float)
        S0 = tr400.sensor_pose(self.theta0, arm)
        self.origin = S0[:3, 3].copy()
        # the marker goes where the sensor would be after servo `servo` alone moved by Δθ, with
        # Δθ such that the sensor origin moves `size` (so e is Δθ on that servo only)
        dth = self.size / float(np.linalg.norm(tr400.sensor_jacobian(self.theta0, arm)[:3, servo - 1]))
        target = self.theta0.copy()
        target[servo - 1] += dth
        C = tr400.sensor_pose(target, arm)
        self.delta_theta = dth
        self.direction_base = (C[:3, 3] - self.origin) / np.linalg.norm(C[:3, 3] - self.origin)
        self.size = float(np.linalg.norm(C[:3, 3] - self.origin)) * math.copysign(1.0, self.size)
        self.direction_base *= math.copysign(1.0, self.size)
        self.C = C
        self._rows: list = []

    def _probe(self, session) -> None:
        pos = session.true_sensor_pose()[:3, 3]
        y = float((pos - self.origin) @ self.direction_base) / self.size
        self._rows.append((session.t, y, np.array(session.joint_state()[0]), np.array(session.valve_commands(), dtype=float), session.bank.pressures))

    def run(self, duration: float) -> StepResult:
        from trainer.engine.session import Session

        self._rows = []
        session = Session(self.cfg, StepReference(self.C, duration), start_theta=self.theta0,
                          probes=[self._probe], true_marker=False)
        try:
            session.run(duration)
        finally:
            session.close()
        rows = self._rows
        n = len(rows)
        t = np.array([r[0] for r in rows]) if n else np.zeros(0)
        y = np.array([r[1] for r in rows]) if n else np.zeros(0)
        TH = np.array([r[2] for r in rows]).reshape(n, 5)
        U = np.array([r[3] for r in rows]).reshape(n, 5)
        P = np.array([r[4] for r in rows]).reshape(n, 5, 2)
        stopped = None if session.stop is None else f"protective stop at t = {session.stop.time_s:.3f} s: {session.stop.reason}"
        res = StepResult(self.preset, self.servo, self.size, t, y, TH, U, P, stopped=stopped)
        res.figures = step_figures(t, y, P, self.servo, ps=self.cfg.hydraulics.ps)
        return res

    def close(self) -> None:
        pass


def step_figures(t: np.ndarray, y: np.ndarray, P: np.ndarray, servo: int, ps: float) -> dict:
    """Rise, overshoot, settling, peak pressure, oscillation of a normalised step response."""
    out = {"rise_time_s": None, "overshoot": None, "settling_time_s": None,
           "peak_pressure_pa": float(P[:, servo - 1].max()) if len(P) else None,
           "max_pressure_all_pa": float(P.max()) if len(P) else None,
           "min_pressure_all_pa": float(P.min()) if len(P) else None,
           "oscillation_rad_s": None, "final_value": None, "supply_pressure_pa": ps}
    if len(y) < 10 or not np.all(np.isfinite(y)):
        return out
    out["final_value"] = float(np.mean(y[-max(len(y) // 10, 1):]))
    i10 = np.flatnonzero(y >= 0.1)
    i90 = np.flatnonzero(y >= 0.9)
    if len(i10) and len(i90):
        out["rise_time_s"] = float(t[i90[0]] - t[i10[0]])
    out["overshoot"] = float(max(y.max() - 1.0, 0.0))
    outside = np.flatnonzero(np.abs(y - 1.0) > SETTLING_BAND)
    if len(outside) == 0:
        out["settling_time_s"] = float(t[0])
    elif outside[-1] < len(y) - 1:
        out["settling_time_s"] = float(t[outside[-1] + 1])
    # dominant oscillation after the first peak (or after 90 % if there is none): from the
    # zero crossings of the residual, counted while it exceeds 1 % of the step
    start = int(np.argmax(y)) if out["overshoot"] > 0.0 else (i90[0] if len(i90) else len(y) // 2)
    r = y[start:] - out["final_value"]
    big = np.flatnonzero(np.abs(r) > 0.01)
    if len(big) >= 2:
        r = r[: big[-1] + 1]
        sgn = np.signbit(r)
        cross = np.flatnonzero(sgn[1:] != sgn[:-1])
        if len(cross) >= 2:
            half = float(np.mean(np.diff(t[start + cross]))) if len(cross) >= 2 else None
            if half and half > 0:
                out["oscillation_rad_s"] = math.pi / half
    return out


def run_step(cfg: Config, servo: int = 3, size: float = 0.01, preset: str | None = None,
             duration: float = 1.0) -> StepResult:
    """Run one step experiment and return its result (closes the simulation)."""
    if not duration > 0:
        raise ConfigError(f"duration must be positive, got {duration}", parameter="duration")
    run = StepRun(cfg, servo=servo, size=size, preset=preset)
    try:
        return run.run(duration)
    finally:
        run.close()


def plot_steps(results: list[StepResult], path: str, title: str | None = None, log_time: bool = False) -> None:
    """Draw the responses (and the stepping servo's pressure difference) to a PNG; ``log_time``:
    logarithmic time axis (to show 10 ms and 1 s responses together)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, axp) = plt.subplots(2, 1, figsize=(10, 7.5), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1.4]})
    for r in results:
        f = r.figures
        rise = f.get("rise_time_s")
        lab = f"{r.preset}: rise {rise * 1e3:.0f} ms" if rise is not None else f"{r.preset}: no rise"
        if f.get("overshoot") is not None:
            lab += f", overshoot {100 * f['overshoot']:.0f} %"
        if r.stopped:
            lab += " (stopped)"
        ax.plot(r.t * 1e3, r.y * r.size_m * 1e3, lw=1.3, label=lab)
        j = r.servo - 1
        axp.plot(r.t * 1e3, (r.p[:, j, 0] - r.p[:, j, 1]) / 1e5, lw=1.0)
    if results:
        s = results[0].size_m * 1e3
        ax.axhline(s, color="k", lw=0.6, ls="--")
        ax.axhspan(s * (1 - SETTLING_BAND), s * (1 + SETTLING_BAND), color="0.9", zorder=0)
        lo = min(-0.2 * s, min(float(np.min(r.y)) * s for r in results))
        hi = max(2.0 * s, 1.0)
        ax.set_ylim(max(lo, -1.0 * s), min(max(float(np.max(r.y)) * s for r in results) * 1.05, hi))
    ax.set_ylabel("tool displacement along the step [mm]")
    ax.set_title(title or f"Step of the tool marker, servo {results[0].servo if results else ''} (A4.2)")
    ax.grid(True, alpha=0.4)
    ax.legend(fontsize=8, loc="upper left", ncol=2)
    axp.set_ylabel("p1 − p2 [bar]")
    axp.set_xlabel("time [ms]" + (" (log scale)" if log_time else ""))
    if log_time:
        axp.set_xscale("log")
        axp.set_xlim(1.0, max(float(r.t[-1]) for r in results) * 1e3)
    axp.grid(True, alpha=0.4)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


class RampReference(StepReference):
    """Session reference of a ramp: the marker moves as if servo ``servo`` alone turned at a
    constant rate from θ0 (``rate`` rad/s), so the sensor origin starts moving at ``speed`` m/s
    (the Section 5.2 tracking example, 10 cm/s). A perfect sensor, as in :class:`StepReference`."""

    def __init__(self, theta0, servo: int, rate: float, arm, duration: float):
        super().__init__(tr400.sensor_pose(theta0, arm), duration)
        self.theta0 = np.asarray(theta0, dtype=float)
        self.servo, self.rate, self.arm = servo, float(rate), arm

    def pose_at(self, t: float) -> np.ndarray:
        th = self.theta0.copy()
        th[self.servo - 1] += self.rate * t
        return tr400.sensor_pose(th, self.arm)

    def error(self, ctx, t: float, theta):
        self.C = self.pose_at(t)
        return super().error(ctx, t, theta)


def run_ramp(cfg: Config, servo: int = 3, speed: float = 0.1, preset: str | None = None,
             duration: float = 0.6) -> dict:
    """Track a marker ramp of ``speed`` m/s on servo ``servo``: the tracking error (m) between the
    sensor origin and the marker, every physics step. Figures: ``rms_error_m`` over the second
    half of the run (the ramp's steady tracking), ``max_error_m`` and ``stopped``."""
    from trainer.config import apply_override
    from trainer.engine.session import Session

    cfg = copy.deepcopy(cfg)
    if preset is not None:
        apply_override(cfg, f"control.preset={preset}")
    arm = cfg.arm
    theta0 = tr400.home_theta(arm)
    rate = speed / float(np.linalg.norm(tr400.sensor_jacobian(theta0, arm)[:3, servo - 1]))
    ref = RampReference(theta0, servo, rate, arm, duration)
    rows: list = []

    def probe(session) -> None:
        pos = session.true_sensor_pose()[:3, 3]
        rows.append((session.t, float(np.linalg.norm(ref.pose_at(session.t)[:3, 3] - pos))))

    session = Session(cfg, ref, start_theta=theta0, probes=[probe], true_marker=False)
    try:
        session.run(duration)
    finally:
        session.close()
    t = np.array([r[0] for r in rows])
    err = np.array([r[1] for r in rows])
    late = err[t >= duration / 2] if len(t) else err
    ok = len(late) and np.all(np.isfinite(late))
    return {"preset": str(cfg.control.preset), "servo": servo, "speed_mps": speed,
            "rms_error_m": float(np.sqrt(np.mean(late ** 2))) if ok else None,
            "max_error_m": float(err.max()) if len(err) and np.all(np.isfinite(err)) else None,
            "stopped": None if session.stop is None else session.stop.reason, "t": t, "error_m": err}
