"""The deposition model (robot_models.paint) and the coats of trainer.paint (issue 19)."""
from __future__ import annotations

import numpy as np
import pytest

from robot_models import _jit, paint
from robot_models.paint import PaintParams, PanelGrid, coat, film_rate
from trainer.paint.coat import LiveCoat, film_difference, film_figures, operator_coat, program_coat
from trainer.paint.panel import panel_pose
from trainer.files.program import MotionProgram
from trainer.playback.frames import frame_from_flag
from trainer.record.operators import make_operator

GRID = PanelGrid(1.2, 0.8, 0.002)


def _stroke(speed, rate=80.0, length=0.6, v=0.4, standoff=0.25, axis=(0.0, 0.0, -1.0)):
    """A straight lateral stroke in the panel frame at constant speed: t, nozzle, axis, spray."""
    t = np.arange(0.0, length / speed + 1e-9, 1.0 / rate)
    nozzle = np.column_stack([0.3 + speed * t, np.full(len(t), v), np.full(len(t), standoff)])
    a = np.tile(np.asarray(axis, float) / np.linalg.norm(axis), (len(t), 1))
    return t, nozzle, a, np.ones(len(t))


@pytest.mark.parametrize("standoff, axis", [(0.25, (0, 0, -1)), (0.2, (0.3, 0.0, -1)), (0.35, (0.2, -0.3, -1))])
def test_mass_balance_volume_on_the_panel_is_flow_times_efficiency_times_spray_time(standoff, axis):
    p = PaintParams()
    t, nozzle, a, spray = _stroke(0.3, standoff=standoff, axis=axis)
    film = coat(GRID, t, nozzle, a, spray, p)
    landed = film.sum() * GRID.cell_area
    assert landed == pytest.approx(p.flow * p.efficiency * t[-1], rel=0.02)


def test_paint_that_misses_the_panel_is_not_counted():
    p = PaintParams()
    t, nozzle, a, spray = _stroke(0.3)
    nozzle[:, 0] += 0.6  # half the stroke runs beyond the panel's edge at u = 1.2 m
    film = coat(GRID, t, nozzle, a, spray, p)
    assert film.sum() * GRID.cell_area < 0.8 * p.flow * p.efficiency * t[-1]


def test_twice_the_speed_leaves_half_the_film():
    p = PaintParams()
    slow = coat(GRID, *_stroke(0.3), p)
    fast = coat(GRID, *_stroke(0.6), p)
    area = slow >= 0.5 * np.median(slow[slow > 0])
    assert fast[area].mean() / slow[area].mean() == pytest.approx(0.5, rel=0.05)


@pytest.mark.parametrize("rate", [80.0, 10.0])
def test_a_stroke_leaves_no_stripes_between_samples(rate):
    # 0.3 m/s at 80 Hz is 3.75 mm between samples; at 10 Hz 30 mm, which only the sub-sampling fills
    p = PaintParams()
    film = coat(GRID, *_stroke(0.3, rate=rate), p)
    u, v = GRID.centres()
    along = (u > 0.45) & (u < 0.75)  # away from the stroke's ends
    for dv in (0.0, 0.03, 0.06):
        row = film[int((0.4 + dv) / GRID.cell), along]
        assert np.ptp(row) / row.mean() < 0.01


def test_the_coat_does_not_depend_on_the_sample_rate():
    # deposition points ≤ one sub-step apart along the path, whatever the rate: short intervals
    # are taken together, long ones cut
    p = PaintParams()
    films = [coat(GRID, *_stroke(0.3, rate=rate), p) for rate in (400.0, 80.0, 10.0)]
    area = films[0] >= 0.5 * np.median(films[0][films[0] > 0])
    for f in films[1:]:
        assert np.abs(f[area] - films[0][area]).max() / films[0][area].mean() < 0.005


def test_without_sub_sampling_a_slow_rate_would_stripe():
    p = PaintParams(substep=1.0)
    film = coat(GRID, *_stroke(0.3, rate=10.0), p)
    u, _ = GRID.centres()
    row = film[int(0.4 / GRID.cell), (u > 0.45) & (u < 0.75)]
    assert np.ptp(row) / row.mean() > 0.02


def test_footprint_radius_grows_with_the_standoff():
    p = PaintParams()
    u, v = GRID.centres()
    for h in (0.2, 0.25, 0.4):
        f = film_rate(GRID, [0.6, 0.4, h], [0, 0, -1], p)
        row = f[int(0.4 / GRID.cell)]
        reached = u[row > 0]
        radius = 0.5 * (reached.max() - reached.min())
        assert radius == pytest.approx(p.footprint_radius * h / p.standoff, abs=2 * GRID.cell)


def test_a_tilted_gun_stretches_the_footprint_and_keeps_the_volume():
    p = PaintParams()
    normal = film_rate(GRID, [0.6, 0.4, 0.25], [0, 0, -1], p)
    a = np.array([np.sin(0.5), 0.0, -np.cos(0.5)])  # 0.5 rad towards +u
    tilted = film_rate(GRID, [0.6, 0.4, 0.25], a, p)
    assert tilted.sum() == pytest.approx(normal.sum(), rel=1e-3)
    width = lambda f: np.count_nonzero(f[int(0.4 / GRID.cell)])  # noqa: E731
    assert width(tilted) > 1.2 * width(normal)
    assert tilted.max() < normal.max()


def test_a_gun_behind_the_panel_or_pointing_away_paints_nothing():
    p = PaintParams()
    assert film_rate(GRID, [0.6, 0.4, -0.25], [0, 0, 1], p).sum() == 0
    assert film_rate(GRID, [0.6, 0.4, 0.25], [0, 0, 1], p).sum() == 0


@pytest.mark.skipif(not _jit.ENABLED, reason="compiled kernels off (TR400_JIT=0)")
@pytest.mark.parametrize("beta", [1.0, 2.0, 2.5])
def test_the_deposition_compiled_and_run_by_numpy_agree(beta, monkeypatch):
    """One source (robot_models.paint.deposit_boxes), two executions: Numba's loops and numpy's
    array expressions give the same film."""
    p = PaintParams(beta=beta)
    t, nozzle, a, spray = _stroke(0.4, standoff=0.3, axis=(0.2, 0.1, -1))
    t, nozzle, a, spray = t[:40], nozzle[:40], a[:40], spray[:40]
    compiled = coat(GRID, t, nozzle, a, spray, p)
    monkeypatch.setattr(paint, "deposit_boxes", paint.deposit_boxes.py_func)
    interpreted = coat(GRID, t, nozzle, a, spray, p)
    assert compiled.sum() > 0
    np.testing.assert_allclose(compiled, interpreted, rtol=1e-12, atol=1e-14 * interpreted.max())


def test_params_validate_rejects_nonsense():
    with pytest.raises(ValueError, match="efficiency"):
        PaintParams(efficiency=1.5).validate()
    with pytest.raises(ValueError, match="beta"):
        PaintParams(beta=0.5).validate()


def test_zigzag_trigger_is_on_across_the_panel_and_off_in_the_turns():
    op = make_operator("zigzag")
    t = np.arange(0.0, op.duration, 0.01)
    spray = np.array([op.spray(x) for x in t])
    u = np.array([op.position(x)[0] for x in t]) - 0.17
    assert spray.any() and not spray.all()
    # on: only on the straight strokes (|u| ≤ 0.45 m); the turns reach out to 0.5 m
    assert np.abs(u[spray > 0]).max() <= 0.451
    assert (spray[np.abs(u) > 0.46] == 0).all()
    assert make_operator("hold").spray(1.0) == 0.0
    assert make_operator("zigzag", 2.0).spray(1.0) == op.spray(2.0)


def _program_of(op, rate=80.0, duration=None):
    t = np.arange(0.0, op.duration if duration is None else duration, 1.0 / rate)
    poses = np.array([op.pose(x) for x in t])
    prog = MotionProgram.from_poses(t, poses)
    prog.spray = np.array([op.spray(x) for x in t])
    return prog


def test_zigzag_coat_mass_balance_and_painted_area_figures():
    from trainer.record.operators import Zigzag

    speed, height, strokes = 0.3, 0.6, 7
    op = Zigzag(speed_mps=speed, height=height, strokes=strokes)
    prog = _program_of(op)
    p = PaintParams()
    c = program_coat(prog, p)
    fig = film_figures(c)
    assert fig["deposited_volume_m3"] == pytest.approx(p.flow * p.efficiency * fig["spray_on_s"], rel=0.02)
    assert fig["spray_on_s"] < 0.95 * op.duration  # off in the turns
    assert 0 < fig["film_min_m"] < fig["film_mean_m"] < fig["film_max_m"]
    # the film of overlapping strokes: Q·η / (v · stroke spacing); the painted area (cells ≥ 50 % of
    # the median) takes in the ramps at its edges, 4–5 % thinner
    assert fig["film_mean_m"] == pytest.approx(p.flow * p.efficiency / (speed * height / (strokes - 1)), rel=0.06)
    assert fig["spray_assumed"] is False


def test_the_painters_coat_equals_the_programs_for_an_exact_recording():
    op = make_operator("zigzag")
    prog = _program_of(op)
    p = PaintParams()
    d = film_difference(operator_coat(op, prog.t, p), program_coat(prog, p))
    assert d["film_diff_rms_rel"] < 1e-9


def test_a_program_moved_with_its_panel_paints_the_same_cells():
    op = make_operator("zigzag")
    prog = _program_of(op)
    p = PaintParams()
    B = frame_from_flag("0.1,-0.05,0.05,0,0,8")
    moved = MotionProgram.from_poses(prog.t, np.einsum("ij,njk->nik", B, prog.poses()))
    moved.spray = prog.spray
    ref = program_coat(prog, p)
    same = program_coat(moved, p, work_frame=B)
    assert film_difference(same, ref)["film_diff_rms_rel"] < 1e-6
    # the panel left where it was: a different coat
    assert film_difference(program_coat(moved, p), ref)["film_diff_rms_rel"] > 0.1


def test_program_without_trigger_is_assumed_on():
    op = make_operator("line")
    prog = _program_of(op)
    prog.spray = None
    c = program_coat(prog, PaintParams())
    assert c.spray_assumed and c.spray_on_s == pytest.approx(prog.t[-1] - prog.t[0])


def test_panel_frame_is_right_handed_and_faces_the_gun():
    P = panel_pose()
    R = P[:3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3))
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert R[2, 2] == -1.0  # w points from the panel towards the robot (−z of the base)


def test_a_live_coat_grown_sample_by_sample_equals_the_programs():
    # 40 Hz at 0.9 m/s and 80 Hz at 0.3 m/s: intervals longer (cut) and shorter (taken together)
    # than the sub-step
    for speed, rate in ((3.0, 40.0), (1.0, 80.0)):
        _live_equals_whole(make_operator("zigzag", speed), rate)


def _live_equals_whole(op, rate):
    prog = _program_of(op, rate=rate, duration=6.0)
    p = PaintParams()
    live = LiveCoat(p)
    for t, H, s in zip(prog.t, prog.poses(), prog.spray):
        live.add(t, H, s)
    whole = program_coat(prog, p)
    np.testing.assert_allclose(live.coat.film, whole.film, rtol=1e-9, atol=1e-12 * whole.film.max())
    assert live.coat.spray_on_s == pytest.approx(whole.spray_on_s)


@pytest.mark.parametrize("name, speed", [("zigzag", 1.0), ("circle", 2.0), ("line", 1.0)])
def test_an_operators_poses_at_once_are_its_pose_at_each_time(name, speed):
    # the painter's coat evaluates the operator's path at every sample time at once
    op = make_operator(name, speed)
    t = np.linspace(-0.5, op.duration + 1.0, 2001)  # before the start and after the end too
    np.testing.assert_allclose(op.poses(t), np.array([op.pose(x) for x in t]), rtol=0, atol=1e-12)
