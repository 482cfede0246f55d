"""The desktop application's Qt-free parts: scene geometry, decimation, interactive operator, app model."""
import math
import os

import numpy as np
import pytest

from robot_models import tr400
from trainer.app.model import AppModel, apply_gains, explain
from trainer.app.decimate import peak_decimate
from trainer.errors import ConfigError, MotionFileError, PlaybackError
from trainer.record.operator_interactive import InteractiveLimits, InteractiveOperator
from trainer.engine.scene import GL_FROM_BASE, RobotScene, box_mesh, cylinder_mesh, triangles


def test_scene_chain_matches_pybullet_link_poses():
    from trainer.engine.sim import ArmSim

    scene = RobotScene()
    theta = tr400.home_theta() + np.array([0.3, -0.1, 0.2, 0.4, -0.3])
    with ArmSim() as sim:
        sim.set_theta(theta)
        mine = scene.link_poses_from_theta(theta)
        for i in range(scene.n_links):
            assert np.allclose(mine[i], sim.link_pose(i), atol=1e-6)


def test_scene_has_every_urdf_visual_and_the_panel():
    from robot_models.urdf import robot_urdf

    scene = RobotScene()
    assert len(scene.robot_visuals) == robot_urdf().count("<visual>")
    assert [v.link for v in scene.robot_visuals if v.link == 5]  # the housing staves
    tri, rgba = triangles(scene, scene.world_poses(scene.link_poses_from_theta(tr400.home_theta()), np.eye(4)))
    assert tri.shape[1:] == (3, 3) and len(rgba) == len(tri)
    # panel at z ≈ 1.95 m in the base frame, and GL_FROM_BASE puts base y (up) on view z
    assert abs(scene.panel.origin[2, 3] - 1.955) < 1e-9
    assert np.allclose(GL_FROM_BASE[:3, :3] @ [0, 1, 0], [0, 0, 1])


@pytest.mark.parametrize("mesh", [box_mesh((0.1, 0.2, 0.3)), cylinder_mesh(0.05, 0.4, 12)])
def test_meshes_are_closed_and_wound_outwards(mesh):
    v, f = mesh
    t = v[f]
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    assert np.all(np.einsum("ij,ij->i", n, t.mean(axis=1)) > 0)
    # closed: every edge is shared by exactly two faces
    edges = {}
    for a, b, c in f:
        for e in ((a, b), (b, c), (c, a)):
            k = tuple(sorted(e))
            edges[k] = edges.get(k, 0) + 1
    assert set(edges.values()) == {2}


def test_peak_decimate_keeps_every_extreme(rng):
    t = np.arange(10000) * 1e-3
    y = rng.normal(size=(10000, 3))
    y[4321, 1] = 50.0   # a spike must survive
    td, yd = peak_decimate(t, y, 200)
    assert len(td) <= 2 * 200 + 50
    assert yd[:, 1].max() == 50.0
    assert np.allclose(yd.min(axis=0), y.min(axis=0)) and np.allclose(yd.max(axis=0), y.max(axis=0))
    assert np.all(np.diff(td) >= 0)
    short_t, short_y = peak_decimate(t[:100], y[:100], 200)
    assert short_t is not None and len(short_t) == 100


def test_interactive_operator_is_rate_limited_and_converges():
    lim = InteractiveLimits()
    op = InteractiveOperator(lim)
    p0 = op.pose(0.0)[:3, 3].copy()
    op.set_target(u=0.5, v=-0.3, tilt_x=0.3)
    dt = 0.005
    prev, vmax, t = p0, 0.0, 0.0
    for _ in range(2000):
        t += dt
        p = op.pose(t)[:3, 3]
        vmax = max(vmax, np.linalg.norm(p - prev) / dt)
        prev = p.copy()
    assert vmax <= lim.speed_mps * 1.001
    assert np.allclose(op.pose(t), op.target_pose(), atol=1e-4)
    op.set_target(u=99.0)  # clamped to the limits
    assert op.target[0] == lim.u_m
    assert np.allclose(op.pose(t), op.pose(t - 1.0))  # time going back: the pose holds


def test_explain_never_shows_a_traceback_and_says_what_to_do():
    for exc in (MotionFileError("x.json: samples.t[3]: not increasing"), PlaybackError("sample 4 unreachable"),
                ConfigError("bad"), OSError("disk full"), ImportError("no module"), ZeroDivisionError()):
        m = explain(exc, "doing it")
        assert "Traceback" not in m.text and m.advice and m.title
        assert "doing it" in m.text


@pytest.fixture
def model(tmp_path):
    m = AppModel(autosave_dir=str(tmp_path / "autosave"))
    yield m
    m.shutdown()


def _run(model, sim_s):
    while model.state in ("running", "starting") and (model.session is None or model.session.t < sim_s):
        model.tick(0.02)


def test_record_tick_budget_autosave_save_and_state_machine(model, tmp_path):
    from trainer.files.motion_file import load_program

    model.set_rate(math.inf)
    model.start_record("zigzag", background=True)
    assert model.state == "starting"
    _run(model, 1.0)
    assert model.state == "running" and model.session.t >= 1.0
    journals = [p for p in os.listdir(model.autosave_dir) if p.endswith(".journal")]
    assert len(journals) == 1  # crash safety while recording
    model.pause()
    t = model.session.t
    assert model.tick(0.05) == 0.0 and model.session.t == t
    model.resume()
    model.stop()
    assert model.state == "finished"
    assert len(model.programs) == 1 and not model.programs[0].saved
    e = model.programs[0]
    assert e.committing is not None  # Stop does not save on the UI thread: the journal's commit runs in the worker
    e.settle()
    assert os.path.exists(e.autosave_path)
    assert not [p for p in os.listdir(model.autosave_dir) if p.endswith(".journal")]
    assert len(load_program(e.autosave_path)) == len(e.program) > 70  # 80 Hz × ≥ 1 s
    path = model.save(0, tmp_path / "mine")
    assert path.endswith(".motion.json") and e.saved and e.autosave_path is None
    assert len(load_program(path)) == len(e.program)
    assert model.recoverable() == []


def test_tick_respects_the_rate(model):
    model.start_record("hold")
    model.set_rate(0.5)
    adv = sum(model.tick(0.01) for _ in range(20))
    assert adv == pytest.approx(0.1, abs=0.006)  # 0.5 × 0.2 s of wall time
    with pytest.raises(ConfigError):
        model.set_rate(0.0)


def test_a_left_over_journal_is_recovered(model, tmp_path):
    model.set_rate(math.inf)
    model.start_record("zigzag")
    _run(model, 0.6)
    model.session.recorder.journal.flush()
    # a crash: the process dies with the journal open; a new model finds it
    other = AppModel(autosave_dir=model.autosave_dir)
    found = other.recoverable()
    assert len(found) == 1 and found[0].endswith(".journal")
    i = other.recover(found[0])
    assert len(other.programs[i].program) >= 40 and not other.programs[i].saved
    assert other.recoverable() == []
    other.shutdown()


def test_edited_gains_reach_the_controller_and_bad_ones_are_refused(model):
    from trainer.app.model import preset_gain_table

    rows = preset_gain_table(model.cfg, "fb-pi")
    assert len(rows) == 5 and rows[0]["kind"] == "fb"
    rows[1]["kp"] = 12.5
    model.start_record("hold", gains=rows)
    assert model.session.ctrl.gains[1].kp == 12.5
    with pytest.raises(ConfigError, match="servo 1"):
        apply_gains(model.session, {0: {"kp": -1.0}})
    with pytest.raises(ConfigError, match="does not apply"):
        apply_gains(model.session, {0: {"cp": 1.0}})


def test_the_journal_is_written_and_fsynced_off_the_ui_thread(model, monkeypatch):
    """The session runs on the UI thread; the journal's flush + fsync must not."""
    import threading

    from trainer.files import journal as journal_mod

    ui = threading.get_ident()
    fsync_threads = []
    real_fsync = os.fsync

    def spy(fd):
        fsync_threads.append(threading.get_ident())
        return real_fsync(fd)

    model.set_rate(math.inf)
    model.start_record("zigzag")
    j = model.session.recorder.journal
    j.writer.flush_interval_s = 0.0  # every append is past the deadline: the writer flushes each time
    monkeypatch.setattr(journal_mod.os, "fsync", spy)
    _run(model, 0.3)
    j.flush()
    monkeypatch.undo()
    assert fsync_threads and ui not in fsync_threads[:-1]  # the explicit flush above is the only one here
    assert j.samples >= 0.3 * 80 - 1
    model.stop()
    assert len(model.programs) == 1 and len(model.programs[0].program) == j.samples


def test_the_first_step_runs_in_the_worker(model):
    """Starting in the background also runs the run's first (slow, lazily initialising) step there."""
    model.start_record("hold", background=True)
    model._pending.result(timeout=60)
    model.tick(0.0)
    assert model.state == "running" and model.session.t > 0


def test_a_run_paced_by_tick_reaches_its_end_and_finishes():
    # The session's tick stops within half a control period of a wall-clock target, but a run's
    # end is always reached, so a recording that is left to run finishes by itself.
    from trainer.config import make_config
    from trainer.record.operators import Step
    from trainer.record.run import build_record_session

    op = Step(duration=0.2371)  # an end that is not on the 5 ms grid
    s = build_record_session(make_config(), op)
    try:
        for _ in range(200):
            s.tick(0.01, rate=1.0, budget_s=1.0, end_time=op.duration)
        assert s.t >= op.duration - 0.5 * s.dt
    finally:
        s.close()


def test_a_broken_planner_pool_is_replaced(model):
    """The planner's worker process dies: that plan fails, the next one gets a new worker."""
    import os
    import signal
    from concurrent.futures.process import BrokenProcessPool

    from trainer.files.program import MotionProgram
    from trainer.record.operators import make_operator

    op = make_operator("line", 1.0)
    t = np.arange(0.0, op.duration, 1 / 80)
    prog = MotionProgram.from_poses(t, [op.pose(x) for x in t])
    assert model.request_plan(prog).result(timeout=120).duration > 0
    for pid in list(model._planner._processes):
        os.kill(pid, signal.SIGKILL)
    import time

    end = time.monotonic() + 30
    while not model._planner._broken and time.monotonic() < end:  # the pool notices the death
        time.sleep(0.05)
    with pytest.raises(BrokenProcessPool):
        model._planner.submit(int, "1")  # the old pool refuses every job from now on …
    assert model.request_plan(prog).result(timeout=120).duration > 0  # … the model starts a new one


def test_a_stop_is_explained_in_words_with_the_presets_following_speed():
    from trainer.app.safety_text import explain_stop, preset_follow_speed
    from trainer.config import make_config
    from trainer.engine.safety import StopEvent

    cfg = make_config()
    slow, fast = preset_follow_speed(cfg, "1"), preset_follow_speed(cfg, "fb-pi")
    assert 0.02 < slow < 0.05 < 0.3 < fast  # v_P = E·kp (5.16): preset 1 ≈ 3.3 cm/s (Section 8.3)
    words = explain_stop(StopEvent(0.221, "marker left the sensor range: p1 = 12.1 mm", "sensor-range"),
                         "record", "1", slow)
    assert words.cause == "The tool left the sensor's range at 0.22 s: preset 1 follows at most ≈ 3 cm/s."
    assert "fb-pi" in words.fix and "0.22 s" in words.short
    for kind in ("joint-limit", "singularity", "pressure", "non-finite", "valve", "something new"):
        w = explain_stop(StopEvent(1.5, "engine words", kind))
        assert "1.50 s" in w.cause and w.fix and "engine words" not in w.cause


def test_the_library_keeps_one_selection_through_add_rename_and_delete(tmp_path):
    from trainer.app.library import ProgramEntry, ProgramLibrary
    from trainer.errors import ConfigError
    from trainer.files.program import MotionProgram

    lib = ProgramLibrary(str(tmp_path / "autosave"))
    t = np.arange(0.0, 1.0, 0.0125)
    progs = [MotionProgram.from_poses(t, np.tile(np.eye(4), (len(t), 1, 1)), sample_rate_hz=80.0) for _ in range(3)]
    for k, p in enumerate(progs):
        lib.add(ProgramEntry(f"p{k}", p, preset="fb-pi"))
    assert lib.selected == 2 and lib.current().name == "p2"  # the newest is selected
    lib.select(0)
    info = lib.current().info()
    assert info == {"duration_s": pytest.approx(0.9875), "samples": 80, "rate_hz": 80.0, "mode": "hand-operated",
                    "preset": "fb-pi", "saved": False, "path": None}
    lib.rename(0, "  stroke A ")
    assert lib.entries[0].name == "stroke A"
    with pytest.raises(ConfigError):
        lib.rename(0, "   ")
    lib.autosave()
    auto = lib.entries[1].autosave_path
    lib.select(2)
    lib.delete(1)  # below the selection: the selection follows its program
    assert lib.current().name == "p2" and not os.path.exists(auto)
    lib.delete(1)  # the selected one: the selection moves to a neighbour
    assert lib.selected == 0 and lib.current().name == "stroke A"
    lib.delete(0)
    assert lib.selected is None
    with pytest.raises(ConfigError, match="no program selected"):
        lib.current()


def test_the_window_view_is_read_only(model):
    model.start_record("zigzag")
    model.tick(0.02)
    v = model.view
    assert v.active and v.t > 0.0 and v.stop is None and v.supply_pressure > 0
    assert len(v.link_poses(6)) == 6 and v.marker_pose().shape == (4, 4)
    with pytest.raises(AttributeError):
        v.t = 1.0
    with pytest.raises(AttributeError):
        v.session  # noqa: B018  (the view does not hand out the session)
    model.stop()


def test_playback_approaches_from_where_the_last_run_left_the_robot(model):
    # Issue 17 item 7: the approach starts at the robot's pose after the previous run, not at home.
    model.set_rate(math.inf)
    model.start_record("zigzag")
    _run(model, 0.6)
    model.stop()
    left = np.array(model.run.robot_theta)
    assert np.abs(left - np.asarray(model.cfg.arm.home)).max() > 1e-3  # the zigzag moved it
    program = model.programs[0].program
    plan = model.plan_playback(program)
    assert plan.approach is not None
    np.testing.assert_allclose(plan.approach.sample(0.0)[0], left, atol=1e-9)
    home_plan = model.plan_playback(program, start=list(model.cfg.arm.home))
    assert abs(plan.approach_s - home_plan.approach_s) > 1e-3  # a different move, measured apart


def test_the_parameter_set_reaches_every_run(model):
    # Issue 21: --params in the GUI: the identified set's overrides are in the next run's config.
    from trainer.parameter_sets import overrides

    from trainer.config import apply_override, clone

    printed = model.run.run_config()
    model.set_params("identified")
    ident = model.run.run_config(preset="5")
    changed = overrides("identified")
    assert changed, "the identified set overrides something"

    def value(cfg, path):
        for name in path.split("."):
            cfg = getattr(cfg, name)
        return cfg

    for o in changed:  # each of the set's values is in the run's configuration, and differs from printed
        path = o.split("=", 1)[0]
        want = value(apply_override(clone(printed), o), path)
        assert value(ident, path) == want != value(printed, path), o
    assert ident.control.preset == "5"
    with pytest.raises(ConfigError, match="unknown parameter set"):
        model.set_params("nope")
    assert model.run.params == "identified"


def test_the_window_lists_the_planners_timings_without_importing_it():
    from trainer.app.planner import TIMING_HELP, TIMING_MODES
    from trainer.playback.retime import TIMINGS

    assert TIMING_MODES == TIMINGS
    assert all(TIMING_HELP[m].startswith(m + ":") for m in TIMING_MODES)


def test_what_loads_behind_the_window_runs_on_the_engine_worker_and_a_start_waits_for_it(model):
    import threading

    from trainer.app.gains import preset_gain_table
    from trainer.app.safety_text import preset_follow_speed

    warm = model.warm_up()
    fig = model.request_preset_figures("zn-p")
    assert warm.result(timeout=120) is None  # the kernels and the simulation loaded, no error
    rows, follow = fig.result(timeout=120)
    assert rows == preset_gain_table(model.cfg, "zn-p") and follow == preset_follow_speed(model.cfg, "zn-p")
    # a Start queues behind what the worker does (never beside it); a warm-up not begun is dropped
    gate = threading.Event()
    model.run.worker().submit(gate.wait, 60)
    warm = model.warm_up()
    model.start_record("hold", background=True)
    assert warm.cancelled() and not model.run._pending.done()
    gate.set()
    model.run._pending.result(timeout=120)
    model.tick(0.01)
    assert model.state == "running"
    model.stop()


def test_a_jogged_robot_is_where_the_next_playback_starts_within_its_limits(model, tmp_path):
    jog, arm = model.jog, model.cfg.arm
    assert jog.theta == list(arm.home) and not jog.active
    r = jog.ranges()
    assert [(x.lo_rad, x.hi_rad) for x in r] == list(zip(arm.theta_min, arm.theta_max))
    assert jog.set_joint(0, 99.0) == arm.theta_max[0]  # clamped to the limit
    assert jog.set_joint(1, 0.5) == 0.5 and jog.active
    with pytest.raises(ConfigError):
        jog.set_joint(7, 0.0)
    wanted = [0.4, 0.5, 0.1, 0.2, -0.2]
    jog.set_theta(wanted)
    from trainer.files.program import MotionProgram
    from trainer.record.operators import make_operator

    t = np.arange(0.0, 0.5, 1 / 80)
    op = make_operator("line", 1.0)

    plan = model.plan_playback(MotionProgram.from_poses(t, [op.pose(x) for x in t]))
    np.testing.assert_allclose(plan.approach.sample(0.0)[0], wanted, atol=1e-9)  # the approach starts there
    model.start_record("hold")
    assert not jog.active  # a run: the robot is the run's
    with pytest.raises(ConfigError, match="stop it first"):
        jog.go_home()
    model.stop()
    assert jog.go_home() == list(arm.home) and model.run.robot_theta == list(arm.home)
