"""The coats the window shows, without Qt: the live coat of a run is the coat of its result,
the played-back coat is what the film command measures, the difference map is the report's."""
import numpy as np
import pytest

from trainer.app.coats import CoatBook, Comparison, RunCoat, map_rgba, nice_ceiling, played_coat, taught_coat
from trainer.config import make_config
from trainer.paint.coat import LiveCoat, film_difference, painted_area, program_coat
from trainer.paint.report import paint_playback
from trainer.playback import frame_from_flag, plan_playback
from trainer.playback.run import build_playback_session, executed_program
from trainer.record.operators import Zigzag
from trainer.record.recorder import _SampleStore
from trainer.record.run import build_record_session


def _run(session, duration, coat=None):
    """Run ``session`` to ``duration`` in GUI-sized slices, growing ``coat`` after each."""
    while session.t < duration - 0.5 * session.dt and session.stop is None:
        session.tick(0.05, rate=float("inf"), budget_s=0.02, end_time=duration)
        if coat is not None:
            coat.update()
    res = session.result()
    session.close()
    return res


@pytest.fixture(scope="module")
def runs():
    """A short zigzag recorded with its live coat, and played back in a moved frame with its own."""
    cfg = make_config()
    op = Zigzag(width=0.6, height=0.3, strokes=2)
    s = build_record_session(cfg, op)
    live_rec = RunCoat(s, cfg.paint)
    rec = _run(s, op.duration, live_rec)
    plan = plan_playback(rec.program, frame=frame_from_flag("0.05,0.05,0,0,0,5"), arm=cfg.arm,
                         hydraulics=cfg.hydraulics)
    ps = build_playback_session(cfg, plan)
    live_pb = RunCoat(ps, cfg.paint, plan=plan, program=rec.program)
    pb = _run(ps, ps.reference.duration, live_pb)
    return cfg, rec, live_rec, plan, pb, live_pb


def test_the_live_coat_of_a_recording_is_the_coat_of_the_recorded_program(runs):
    cfg, rec, live, *_ = runs
    assert live.samples == len(rec.program)
    want = taught_coat(rec.program, cfg.paint)
    assert want.film.max() > 0
    np.testing.assert_allclose(live.coat.film, want.film, rtol=0, atol=1e-6)  # 1 µm of ~60: coat() groups short intervals per batch
    assert live.coat.spray_on_s == pytest.approx(want.spray_on_s, rel=1e-9)


def test_the_live_coat_of_a_playback_is_the_executed_programs_in_frame_b(runs):
    cfg, rec, _, plan, pb, live = runs
    played, exe = played_coat(plan, rec.program, pb.program, cfg.paint)
    np.testing.assert_allclose(exe.base_frame, plan.frames.B)
    np.testing.assert_allclose(live.coat.film, played.film, rtol=0, atol=1e-6)  # 1 µm of ~60: coat() groups short intervals per batch
    # the figures are the playback report's (trainer.paint.report), not a second implementation
    class Res:
        program = executed_program(pb.program, plan)
    rep = paint_playback(plan, rec.program, Res, cfg.paint)
    figs = Comparison(taught_coat(rec.program, cfg.paint), played).played_figures
    for k in ("film_mean_m", "film_coverage", "film_diff_rms_rel", "film_diff_max_rel", "spray_on_s"):
        assert figs[k] == pytest.approx(rep[k], rel=1e-9), k
    assert 0 < figs["film_diff_rms_rel"] < 0.1


def test_the_difference_map_is_relative_to_the_taught_mean_and_its_rms_is_the_reports(runs):
    cfg, rec, _, plan, pb, _ = runs
    taught = taught_coat(rec.program, cfg.paint)
    played, _ = played_coat(plan, rec.program, pb.program, cfg.paint)
    comp = Comparison(taught, played)
    d = comp.difference_pct()
    area = painted_area(taught)
    rep = film_difference(played, taught)
    assert np.sqrt(np.mean(d[area] ** 2)) / 100 == pytest.approx(rep["film_diff_rms_rel"], rel=1e-9)
    assert np.abs(d[area]).max() / 100 == pytest.approx(rep["film_diff_max_rel"], rel=1e-9)
    lim = comp.difference_limit()
    assert np.abs(d[area]).max() <= lim < 2.5 * np.abs(d[area]).max()
    assert Comparison(taught).difference_pct() is None and Comparison(taught).played_figures is None


def test_extend_lays_the_same_film_as_sample_by_sample(runs):
    cfg, rec, *_ = runs
    prog = rec.program
    H = prog.poses()
    one, many = LiveCoat(cfg.paint), LiveCoat(cfg.paint)
    for k in range(len(prog)):
        one.add(prog.t[k], H[k], prog.spray[k])
    for a, b in ((0, 7), (7, 8), (8, 100), (100, len(prog))):  # batches of any size, one sample too
        many.extend(prog.t[a:b], H[a:b], prog.spray[a:b])
    np.testing.assert_allclose(many.film, one.film, rtol=0, atol=1e-6)  # 1 µm of ~60: coat() groups short intervals per batch
    np.testing.assert_allclose(many.film, program_coat(prog, cfg.paint).film, rtol=0, atol=1e-6)  # 1 µm of ~60: coat() groups short intervals per batch
    assert many.spray_on_s == pytest.approx(one.spray_on_s)


def test_the_recorders_samples_so_far_are_the_programs_samples_across_storage_blocks(rng):
    from scipy.spatial.transform import Rotation

    store = _SampleStore(block=5)
    R = Rotation.random(13, random_state=7).as_matrix()
    rows = [[0.1 * k, *rng.normal(size=3), *R[k].ravel(), *rng.normal(size=5)] for k in range(13)]
    for r in rows:
        store.append(r)
    for start in (0, 3, 5, 9, 12, 13):
        t, H = store.poses_from(start)
        assert len(t) == 13 - start
        np.testing.assert_allclose(t, [r[0] for r in rows[start:]])
        np.testing.assert_allclose(H[:, :3, 3], np.reshape([r[1:4] for r in rows[start:]], (-1, 3)), atol=1e-12)
        np.testing.assert_allclose(H[:, :3, :3], R[start:], atol=1e-12)
        assert np.all(H[:, 3, 3] == 1.0)


def test_colour_maps_fade_into_the_panel_and_scales_round_up():
    lut = np.stack([np.arange(256)] * 3, axis=1).astype(np.uint8)
    v = np.array([[0.0, 0.5, 1.0, 2.0]])
    out = map_rgba(v, 0.0, 1.0, lut)
    assert out.shape == (1, 4, 4) and out.dtype == np.uint8
    assert list(out[0, :, 0]) == [0, 128, 255, 255] and np.all(out[..., 3] == 255)
    faded = map_rgba(v, 0.0, 1.0, lut, fade=True)
    from trainer.app.coats import PANEL_RGB

    assert tuple(faded[0, 0, :3]) == PANEL_RGB and faded[0, 2, 0] == 255
    assert [nice_ceiling(x) for x in (0.7, 1.0, 1.3, 3.0, 7.0, 62.9)] == [1.0, 1.0, 2.0, 5.0, 10.0, 100.0]


def test_the_book_computes_coats_in_its_worker_and_keeps_the_last_playback(runs):
    cfg, rec, _, plan, pb, _ = runs
    book = CoatBook(cfg.paint)
    try:
        assert book.taught(rec.program).result(60).film.shape == (400, 600)
        assert book.comparison(rec.program).played is None and not book.has_playback(rec.program)
        book.playback_finished(rec.program, plan, pb.program).result(60)
        comp = book.comparison(rec.program)
        assert comp.played is not None and book.error(rec.program) is None
        np.testing.assert_allclose(book.played_frame(rec.program), plan.frames.B)
        other = executed_program(pb.program, plan)  # another program: nothing played
        assert book.played(other) is None
    finally:
        book.shutdown()
