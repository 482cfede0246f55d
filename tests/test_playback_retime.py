"""Playback planning: path preparation, the hydraulic limits and toppra retiming."""
import numpy as np
import pytest

from robot_models import tr400
from robot_models.hydraulics import HydraulicsParams
from trainer.errors import ConfigError, PlaybackError
from trainer.playback import plan_playback, frame_from_flag
from trainer.playback import retime as rt
from trainer.playback.limits import LimitModel, LimitParams
from trainer.playback.prepare import prepare_path, remove_near_duplicates
from trainer.playback.synthetic import zigzag_program

ARM = tr400.TR400Params()


@pytest.fixture(scope="module")
def plan():
    return plan_playback(zigzag_program(12.0, 80), arm=ARM, timing="optimal")


def test_limits_follow_the_hydraulics():
    hp = HydraulicsParams()
    lm = LimitModel(hp, ARM, LimitParams(flow_fraction=1.0, pressure_fraction=1.0))
    th = np.zeros((1, 5))
    cyl = hp.servo_params(1)
    # (A3.21): kv/(A·a) at θ = 0; (A3.9), (A3.14): ps·A·a
    assert lm.vmax(th)[0, 1] == pytest.approx(cyl.kv / (cyl.A * cyl.a))
    assert lm.tau_max(th)[0, 2] == pytest.approx(cyl.ps * cyl.A * cyl.a)
    th2 = np.array([[0, 0.5, 0.3, 0, 0]])
    assert lm.vmax(th2)[0, 1] == pytest.approx(cyl.kv / (cyl.A * cyl.a * np.cos(0.5)))
    vane = hp.servo_params(0)
    assert lm.vmax(th)[0, 0] == pytest.approx(vane.kv / vane.D)
    # supply pressure moves the torque limit, not the flow limit
    hp2 = HydraulicsParams(ps=14e6)
    lm2 = LimitModel(hp2, ARM, LimitParams(1.0, 1.0))
    assert lm2.tau_max(th)[0, 1] == pytest.approx(2 * lm.tau_max(th)[0, 1])
    assert lm2.vmax(th)[0, 1] == pytest.approx(lm.vmax(th)[0, 1])
    # mass matrix: (7.16) coupling J12·sin(θ2 − θ3), symmetric positive definite
    M = lm.mass_matrix(th2)[0]
    assert np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)
    J12 = tr400.inertia_terms(ARM)["J12"]
    assert M[1, 2] == pytest.approx((J12 + (ARM.m_wrist + ARM.m_sensor) * ARM.a2 * ARM.a3) * np.sin(0.2))


def test_near_duplicates_removed():
    th = np.zeros((10, 5))
    th[5:, 0] = np.linspace(0.1, 0.5, 5)
    th[2, 0] = 1e-7
    keep = remove_near_duplicates(th, 1e-5)
    assert keep[0] == 0 and keep[-1] == 9 and 2 not in keep and {5, 6, 7, 8}.issubset(keep)


def test_smoothing_reports_its_deviation_and_filters_noise():
    clean = zigzag_program(10.0, 80)
    noisy = zigzag_program(10.0, 80, noise_std=5e-5, rng=np.random.default_rng(3))
    p_clean = plan_playback(clean, arm=ARM, timing="recorded")
    pp = prepare_path(noisy.t, plan_playback(noisy, arm=ARM, timing="recorded").joint_path.theta,
                      p_clean.frames.wrist_to_tool, ARM, tol_rad=1e-4)
    assert pp.deviation_rad > 0 and pp.deviation_m > 0
    # the smoothed path is nearer the clean path than the noisy samples are
    smooth = pp.path(noisy.t - pp.t0)
    noisy_th = plan_playback(noisy, arm=ARM, timing="recorded").joint_path.theta
    clean_th = p_clean.joint_path.theta
    assert np.sqrt(np.mean((smooth - clean_th) ** 2)) < 0.6 * np.sqrt(np.mean((noisy_th - clean_th) ** 2))
    # at least twice as many gridpoints as waypoints (toppra's guidance)
    assert len(pp.gridpoints) >= 2 * len(pp.knots)


def test_optimal_within_limits_and_not_longer_than_recorded(plan):
    traj = plan.trajectory
    assert traj.duration <= plan.recorded_duration_s
    assert traj.velocity_ratio <= 1.0 + 1e-6 and traj.acceleration_ratio <= 1.0 + 1e-6
    # a limit is reached: the timing is as fast as the limits allow …
    assert max(traj.velocity_ratio, traj.acceleration_ratio) > 0.98
    # … and 10 % faster (times / 1.1) breaks a limit
    vr, ar = rt.check_limits(traj.time_scaled(1.1), plan.limits)
    assert max(vr, ar) > 1.05
    f = plan.figures
    for key in ("retime_wall_s", "ik_s", "prepare_s", "raw_toppra_s", "max_joint_velocity_ratio",
                "max_joint_acceleration_ratio", "unreachable_samples", "smoothing_deviation_m"):
        assert key in f


@pytest.mark.parametrize("which", ["flow_fraction", "pressure_fraction"])
def test_shrinking_a_limit_lengthens_the_optimal_timing(plan, which):
    base = plan.trajectory.duration
    params = LimitParams()
    setattr(params, which, getattr(params, which) * 0.8)
    lm = LimitModel(None, ARM, params)
    slower = rt.retime(plan.prepared, lm, "optimal")
    assert slower.duration > base * 1.01
    assert max(slower.velocity_ratio, slower.acceleration_ratio) <= 1.0 + 1e-6


def test_the_tracking_bandwidth_bounds_the_wrist_acceleration(plan):
    """A lower wrist bandwidth (joints 4, 5) lengthens the optimal timing, and the timing found
    keeps every joint's |θ̈| within ω_b·θ̇max on the dense grid."""
    params = LimitParams(tracking_bandwidth=(100.0, 100.0, 100.0, 3.0, 3.0))
    lm = LimitModel(None, ARM, params)
    slower = rt.retime(plan.prepared, lm, "optimal")
    assert slower.duration > plan.trajectory.duration * 1.01
    t = np.linspace(0, slower.duration, 4000)
    th, _, ddq = slower.sample(t)
    assert np.max(np.abs(ddq) / lm.track_amax(th)) <= 1.0 + 1e-3
    with pytest.raises(ValueError):
        LimitModel(None, ARM, LimitParams(tracking_bandwidth=(1.0, 2.0)))


def test_recorded_and_scaled_timing(plan):
    rec = rt.retime(plan.prepared, plan.limits, "recorded")
    # the recording (0.3 m/s) is well within the limits: its timing is kept
    assert rec.duration == pytest.approx(plan.recorded_duration_s, rel=2e-3)
    t = np.linspace(0.5, rec.duration - 0.5, 50)
    th, _, _ = rec.sample(t)
    assert np.max(np.abs(th - plan.prepared.path(t))) < 2e-3
    sc = rt.retime(plan.prepared, plan.limits, "scaled", time_factor=2.0)
    assert sc.duration == pytest.approx(2 * plan.recorded_duration_s, rel=2e-3)
    # recorded timing 10× faster than the limits allow → slowed where a limit would break
    fast = rt.retime(plan.prepared, plan.limits, "scaled", time_factor=0.02)
    assert fast.duration > 0.02 * plan.recorded_duration_s * 1.5
    assert max(fast.velocity_ratio, fast.acceleration_ratio) <= 1.0 + 1e-6


def test_trajectory_sampling_consistent(plan):
    traj = plan.trajectory
    t = np.linspace(0, traj.duration, 2001)
    th, dth, ddth = traj.sample(t)
    assert th.shape == (2001, 5)
    one = traj.sample(t[700])
    assert np.allclose(one[0], th[700]) and np.allclose(one[1], dth[700])
    # velocity is the derivative of the position
    fd = np.gradient(th, t, axis=0)
    assert np.max(np.abs(fd[5:-5] - dth[5:-5])) < 0.02 * np.max(np.abs(dth))
    assert np.allclose(dth[0], 0) and np.allclose(dth[-1], 0, atol=1e-9)
    # ends: first and last program pose
    assert np.allclose(th[0], plan.prepared.path(0.0), atol=1e-12)


def test_velocity_scale_slows_down(plan):
    slow = plan_playback(zigzag_program(12.0, 80), arm=ARM, velocity_scale=0.5, timing="optimal")
    assert slow.duration == pytest.approx(2 * plan.duration, rel=0.03)
    with pytest.raises(ConfigError):
        plan_playback(zigzag_program(1.0, 80), arm=ARM, velocity_scale=1.5)
    with pytest.raises(ConfigError):
        plan_playback(zigzag_program(1.0, 80), arm=ARM, timing="fastest")


def test_toppra_failure_is_reported_with_its_place(plan, monkeypatch):
    # a timing whose speed cap is undefined: toppra finds no controllable set
    monkeypatch.setitem(rt.SPEED_CAPS, "undefined", lambda g, prep, f: np.full(len(g), np.nan))
    with pytest.raises(rt.RetimeInfeasible) as exc:
        rt.retime(plan.prepared, plan.limits, "undefined", max_attempts=1)
    assert isinstance(exc.value, PlaybackError) and "path position s =" in str(exc.value)


def test_optimal_zigzag_succeeds_at_the_first_attempt_with_the_documented_cap(plan):
    t = plan.trajectory.timings
    assert t["attempts"] == 1 and t["speed_cap_factor"] == 1.0
    assert np.max(plan.trajectory.sd_grid) <= rt.SD_CAP * (1 + 1e-9)


def test_a_speed_cap_per_gridpoint_bounds_the_path_speed(plan, monkeypatch):
    """The hook a new timing uses: ṡ ≤ cap(s) per gridpoint — here the recorded speed in the
    first half of the path and time-optimal in the second."""
    half = 0.5 * plan.prepared.path.path_interval[1]
    monkeypatch.setitem(rt.SPEED_CAPS, "half", lambda g, prep, f: np.where(g < half, 1.0, rt.SD_CAP))
    traj = rt.retime(plan.prepared, plan.limits, "half")
    first = traj.s_grid < half
    assert np.all(traj.sd_grid[first] <= 1.0 + 1e-9)
    assert traj.sd_grid[~first].max() > 2.0
    rec = rt.retime(plan.prepared, plan.limits, "recorded")
    assert plan.duration < traj.duration < rec.duration


def test_limits_hold_between_gridpoints(plan):
    """The reported ratios are those of a grid ten times finer than toppra's; a check at 40
    points per step finds nothing above 1 either."""
    traj = plan.trajectory
    vr, ar = rt.step_ratios(traj, plan.limits, dense=40)
    assert vr.max() <= 1.0 and ar.max() <= 1.0
    assert max(vr.max(), ar.max()) == pytest.approx(max(traj.velocity_ratio, traj.acceleration_ratio), abs=2e-3)


def test_a_timing_that_breaks_a_limit_between_gridpoints_is_tightened_and_retimed(plan, monkeypatch):
    """On a coarse grid toppra's timing breaks the torque limit inside steps; the retry tightens
    and refines until the dense check holds."""
    prep = plan.prepared
    grid = np.linspace(0.0, prep.path.path_interval[1], 60)
    monkeypatch.setattr(prep, "gridpoints", grid)
    first = rt.run_toppra(prep, plan.limits, grid, rt.SD_CAP, 1e-2)[0]
    once = rt.JointTrajectory.from_speeds(prep.path, grid, first)
    assert max(rt.check_limits(once, plan.limits)) > 1.0  # the problem exists on this grid
    traj = rt.retime(prep, plan.limits, "optimal")
    assert traj.timings["attempts"] > 1
    assert max(traj.velocity_ratio, traj.acceleration_ratio) <= 1.0
    assert max(rt.check_limits(traj, plan.limits)) <= 1.0


def test_frame_change_plan_is_within_limits():
    p = plan_playback(zigzag_program(12.0, 80), frame=frame_from_flag("0.1,0.05,-0.1,0,10,0"), arm=ARM)
    err_p, err_a = p.tool_pose_error(p.joint_path.theta)
    assert err_p.max() < 1e-8 and err_a.max() < 1e-8
    assert p.figures["max_joint_velocity_ratio"] <= 1.0 + 1e-6
    assert p.figures["max_joint_acceleration_ratio"] <= 1.0 + 1e-6
    assert np.allclose(p.desired_marker_poses[:, :3, 3], (p.frames.B @ np.c_[zigzag_program(12.0, 80).position,
                                                                           np.ones(961)].T).T[:, :3])


def test_recorded_timing_lists_each_stretch_a_limit_slowed():
    """A program recorded faster than the robot can go (4 m/s strokes) at recorded timing:
    slowed only where a limit binds, each stretch listed; their lost time is the extra duration."""
    prog = zigzag_program(6.0, 80, speed=4.0)
    plan = plan_playback(prog, arm=ARM)
    f = plan.figures
    limit = [x for x in f["slowed"] if x["why"] == "limit"]
    assert limit and all(0 < x["factor"] < 1 and x["lost_s"] > 0 for x in limit)
    assert plan.duration > prog.duration * 1.05
    assert sum(x["lost_s"] for x in f["slowed"]) == pytest.approx(plan.duration - prog.duration, rel=0.05, abs=0.02)
    assert max(f["max_joint_velocity_ratio"], f["max_joint_acceleration_ratio"]) <= 1.0
    # where no limit binds, the recorded speed: ṡ = 1
    s = plan.trajectory.sd_grid
    assert np.mean(np.isclose(s, 1.0, atol=1e-6)) > 0.2


def test_the_command_offers_every_timing_and_defaults_to_recorded():
    import argparse

    from trainer.cli import playback as cli

    sub = argparse.ArgumentParser().add_subparsers()
    cli.register(sub)
    act = next(a for a in sub.choices["playback"]._actions if a.dest == "timing")
    assert set(act.choices) == set(rt.TIMINGS) and act.default == rt.DEFAULT_TIMING == "recorded"
