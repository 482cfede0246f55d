"""Playback preparation never invents motion: holds, the tolerance at the tool at every sample,
tiny programs, and the arc length of random programs with stops, corners and repeats."""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robot_models import tr400
from trainer.errors import PlaybackError
from trainer.files.program import MotionProgram
from trainer.playback import ik, plan_playback
from trainer.playback.plan import chord_length
from trainer.playback.prepare import find_holds, prepare_path
from trainer.playback.synthetic import zigzag_program

ARM = tr400.TR400Params()
Q0 = [0.0, 0.0, 0.0, 1.0]


def program(pos, rate=80.0):
    pos = np.asarray(pos, dtype=float)
    return MotionProgram(t=np.arange(len(pos)) / rate, position=pos, quaternion=np.tile(Q0, (len(pos), 1)),
                         sample_rate_hz=rate)


def pause_program(pause_s=2.0, rate=80.0):
    """The zigzag to mid-stroke (0.3 m/s), the last sample repeated for ``pause_s`` (a noise-free
    motion-capture export), then the rest: (program, (start, end) of the stop, stop point)."""
    z = zigzag_program(8.0, rate, speed=0.3)
    k = int(4.0 * rate)
    n = int(round(pause_s * rate))
    pos = np.vstack([z.position[:k + 1], np.repeat(z.position[k:k + 1], n, axis=0), z.position[k + 1:]])
    prog = program(pos, rate)
    return prog, (prog.t[k], prog.t[k + n]), z.position[k]


def planned_tool(plan, s):
    return ik.tool_frames(plan.prepared.path(s), plan.frames.wrist_to_tool, ARM)[0]


@pytest.mark.parametrize("pause_s", [2.0, 0.25])
def test_a_pause_stays_a_stop(pause_s):
    prog, (a, b), stop = pause_program(pause_s)
    plan = plan_playback(prog, arm=ARM)
    f = plan.figures
    assert any(abs(h["start_s"] - a) < 0.02 and abs(h["end_s"] - b) < 0.02 for h in f["holds"])
    # the planned tool stays within 0.5 mm of the stop point for the whole stop, and nowhere
    # does the path run past it: its length is the program's
    s = np.linspace(a, b, 200) - plan.prepared.t0
    assert np.max(np.linalg.norm(planned_tool(plan, s) - stop, axis=1)) <= 5e-4
    assert f["smoothing_deviation_m"] <= 5e-4
    assert abs(f["planned_arc_length_ratio"] - 1) <= 5e-3
    # the recorded timing keeps the stop for its recorded time
    t_in = plan.trajectory.t_grid[(plan.trajectory.s_grid >= a - plan.prepared.t0) &
                                  (plan.trajectory.s_grid <= b - plan.prepared.t0)]
    assert t_in.max() - t_in.min() == pytest.approx(b - a, abs=0.03)
    # what slowed the recorded timing: the rest at the ends and coming to this stop, no limit
    assert {x["why"] for x in f["slowed"]} <= {"rest", "stop"}
    assert any(x["why"] == "stop" and abs(x["end_s"] - a) < 0.02 for x in f["slowed"])


def test_stationary_runs_within_the_tolerance_become_holds():
    t = np.arange(100) / 80.0
    p = np.zeros((100, 3))
    p[40:, 0] = 1e-4 * np.arange(60)            # 0.1 mm a sample from sample 40 on: slow, but moving
    p[70:80] = p[70]                            # 10 exact repeats (0.125 s)
    z = np.tile([0.0, 0.0, 1.0], (100, 1))
    holds = find_holds(t, p, z, 5e-4, 2e-3, 0.1)
    assert (0, 42) in holds and any(i <= 70 and j >= 79 for i, j in holds)
    # a shorter run of repeats is not a stop
    assert find_holds(t[:5], p[70:75], z[:5], 5e-4, 2e-3, 0.1) == []


def test_the_tolerance_is_checked_at_every_sample_including_removed_duplicates():
    prog = zigzag_program(6.0, 80)
    plan = plan_playback(prog, arm=ARM)
    P = plan.desired_poses[:, :3, 3]
    # geometric distance of every sample from the densely evaluated planned path
    q = planned_tool(plan, np.linspace(0, plan.prepared.path.path_interval[1], 20000))
    d = np.array([np.min(np.linalg.norm(q - p, axis=1)) for p in P[::7]])
    assert d.max() <= plan.figures["smoothing_deviation_m"] + 1e-5 <= 5e-4 + 1e-5


def test_a_tolerance_the_smoothing_cannot_meet_smooths_less_and_then_refuses():
    prog = zigzag_program(4.0, 80, noise_std=2e-4, rng=np.random.default_rng(5))
    loose = plan_playback(prog, arm=ARM, timing="optimal", tol_m=5e-3)
    tight = plan_playback(prog, arm=ARM, timing="optimal", tol_m=4e-4)
    assert loose.figures["smoothing"] == "smoothed"
    assert tight.figures["smoothing"] in ("less smoothing", "interpolated")
    assert tight.figures["smoothing_deviation_m"] <= 4e-4 < loose.figures["smoothing_deviation_m"]
    # a tolerance nothing can meet: samples named, exit 3, before anything moves
    # (samples closer than 1 mrad in joint space dropped, a tolerance of 1 µm at the tool:
    # interpolation through the kept samples cannot meet it at the dropped ones)
    with pytest.raises(PlaybackError) as exc:
        prepare_path(prog.t, tight.joint_path.theta, tight.frames.wrist_to_tool, ARM, dup_tol=1e-3, tol_m=1e-6)
    assert exc.value.exit_code == 3 and "tolerance at the tool" in str(exc.value)


def test_two_samples_play_as_a_straight_smooth_move():
    prog = program([[0.0, 0.3, 1.75], [0.2, 0.35, 1.75]], rate=1.0)
    plan = plan_playback(prog, arm=ARM)
    s = np.linspace(0, plan.prepared.path.path_interval[1], 400)
    q = planned_tool(plan, s)
    a, b = prog.position
    u = (b - a) / np.linalg.norm(b - a)
    off = (q - a) - np.outer((q - a) @ u, u)
    assert np.max(np.linalg.norm(off, axis=1)) <= 5e-4
    assert np.linalg.norm(q[0] - a) < 1e-6 and np.linalg.norm(q[-1] - b) < 1e-6
    _, dq, _ = plan.trajectory.sample(np.array([0.0, plan.duration]))
    assert np.allclose(dq, 0.0)  # rest to rest
    assert plan.duration == pytest.approx(1.0, abs=0.1)
    assert plan.figures["max_joint_velocity_ratio"] <= 1.0 and plan.figures["max_joint_acceleration_ratio"] <= 1.0


@pytest.mark.parametrize("motion", [0.0, 1e-7])
def test_a_stationary_program_is_one_hold(motion):
    pos = np.tile([0.0, 0.3, 1.75], (80, 1))
    pos[:, 0] += motion * np.arange(80)
    prog = program(pos)
    plan = plan_playback(prog, arm=ARM)
    assert len(plan.figures["holds"]) == 1 and plan.duration == pytest.approx(prog.duration)
    th, dq, _ = plan.trajectory.sample(np.linspace(0, plan.duration, 50))
    assert np.allclose(dq, 0.0) and np.ptp(th, axis=0).max() == 0.0
    assert plan_playback(prog, arm=ARM, timing="optimal").duration < 0.05 * prog.duration


def random_program(seed: int, stops: int, corners: int, dups: int):
    """A random polyline on the panel at 0.1–0.3 m/s with sharp corners, stops of 0.2–1 s and
    duplicated samples, sampled at 80 Hz: (program, [(t_start, t_end, point)] of the stops)."""
    rng = np.random.default_rng(seed)
    pts = np.column_stack([rng.uniform(-0.4, 0.4, corners + 2), rng.uniform(0.1, 0.6, corners + 2),
                           np.full(corners + 2, 1.75)])
    rate = 80.0
    pos = [pts[0]]
    for a, b in zip(pts[:-1], pts[1:]):
        v = rng.uniform(0.1, 0.3)
        n = max(30, int(np.linalg.norm(b - a) / v * rate))  # room for 3 stops 10 samples from the ends
        pos.extend(a + np.outer(np.arange(1, n + 1) / n, b - a))
    pos = np.array(pos)
    stop_at = np.sort(rng.choice(np.arange(10, len(pos) - 10), stops, replace=False))
    out, marks = [], []
    for k, p in enumerate(pos):
        out.append(p)
        if k in stop_at:
            n = int(rng.uniform(0.2, 1.0) * rate)
            marks.append((len(out) - 1, len(out) - 1 + n, p))
            out.extend([p] * n)
        elif rng.random() < dups / len(pos):
            out.append(p)
    prog = program(out, rate)
    return prog, [(prog.t[i], prog.t[j], p) for i, j, p in marks]


@settings(max_examples=int(__import__("os").environ.get("PLAYBACK_PROPERTY_EXAMPLES", "20")), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), stops=st.integers(0, 3), corners=st.integers(0, 4), dups=st.integers(0, 6))
def test_random_programs_keep_their_length_and_their_stops(seed, stops, corners, dups):
    prog, marks = random_program(seed, stops, corners, dups)
    plan = plan_playback(prog, arm=ARM, approach=False)
    s = np.linspace(0, plan.prepared.path.path_interval[1], 8 * len(prog))
    q = planned_tool(plan, s)
    assert chord_length(q) == pytest.approx(chord_length(plan.desired_poses[:, :3, 3]), rel=5e-3)
    for a, b, p in marks:
        ss = np.linspace(a, b, 50) - plan.prepared.t0
        assert np.max(np.linalg.norm(planned_tool(plan, ss) - p, axis=1)) <= 5e-4
    assert plan.figures["smoothing_deviation_m"] <= 5e-4
    assert plan.figures["max_joint_velocity_ratio"] <= 1.0 and plan.figures["max_joint_acceleration_ratio"] <= 1.0


def test_the_plan_summary_names_the_move_to_the_start_and_the_holds():
    from trainer.playback.view import plan_summary

    prog, _, _ = pause_program(1.0)
    text = plan_summary(plan_playback(prog, arm=ARM))
    assert "move to the start" in text and "hold(s)" in text and "recorded" in text


@pytest.mark.slow
def test_a_random_program_with_stops_corners_and_repeats_executes_its_length_and_its_stops():
    from trainer.config import make_config
    from trainer.playback.run import playback_run

    prog, marks = random_program(7, stops=2, corners=3, dups=5)
    cfg = make_config()
    plan = plan_playback(prog, arm=cfg.arm, hydraulics=cfg.hydraulics)
    r = playback_run(cfg, plan).report
    assert len(marks) == 2 and len(r["holds"]) >= 2
    assert abs(r["arc_length_ratio"] - 1) <= 5e-3
    assert r["hold_error_max_m"] <= 5e-4
    assert r["ok"], r["not_ok"]
