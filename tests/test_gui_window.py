"""The desktop window, offscreen (software 3D view): plots, cross-section, record → save → reopen → playback."""
import math
import time

import numpy as np
import pytest

import pytestqt  # noqa: F401,E402  (the test extra: a broken install fails, it does not skip)


from trainer.engine.telemetry import Telemetry, col, cols  # noqa: E402

pytestmark = pytest.mark.gui




def test_plots_and_cross_section_draw_a_real_telemetry(window):
    tel = Telemetry(400)
    for k in range(300):
        r = tel.row
        r[:] = 0.0
        r[0] = k * 5e-3
        r[cols("p", 5)] = [0.011 * math.sin(k / 20), 0.002, -0.004, 0.001, 0.02]
        r[cols("pa", 5)] = 4e6
        r[cols("pb", 5)] = 3e6
        r[cols("e", 5)] = 1e-3
        r[col("path_err")] = 1e-3
        tel.commit()
    snap = tel.snapshot()
    window.plots.refresh(snap, supply_pa=7e6, playback=True)
    x, y = window.plots.dev_curves[0].getData()
    assert len(x) > 0 and np.nanmax(y) == pytest.approx(11.0, rel=0.01)  # mm
    _, yp = window.plots.pres_curves[0][2].getData()
    assert np.allclose(yp, 10.0)  # load pressure pa − pb in bar
    assert window.plots.supply_line.value() == pytest.approx(70.0)
    assert window.plots.dev.getAxis("left").labelText == "p (mm)"
    window.cross.set_deviation(snap.latest[1:6])
    assert window.cross.p_mm[0] == pytest.approx(snap.latest[1] * 1e3)
    img = window.cross.grab().toImage()
    assert img.width() > 100


def _ink(widget) -> int:
    """Pixels (sampled every 4th row and column) clearly darker than the white background."""
    img = widget.grab().toImage()
    return sum(1 for x in range(0, img.width(), 4) for y in range(0, img.height(), 4)
               if img.pixelColor(x, y).lightness() < 200)


def test_plots_stay_drawn_when_a_run_starts(window, qtbot):
    """Starting a run empties the curves but keeps the plots (axes, labels) on screen."""
    before = _ink(window.plots)
    assert before > 300
    window.model.set_rate(math.inf)
    assert window.start_record()
    qtbot.waitUntil(lambda: window.model.session is not None and window.model.session.t > 0.2, timeout=30000)
    window.render()
    assert window.plots.dev in window.plots.ci.items and window.plots.err in window.plots.ci.items
    assert _ink(window.plots) > 0.8 * before
    window.model.stop()


def test_record_save_reopen_and_play_back_with_a_frame_change(window, qtbot, tmp_path):
    from trainer.files.motion_file import load_program

    assert window.view3d.kind == "software"  # offscreen: no OpenGL context
    window.speed.setCurrentIndex(window.speed.count() - 1)  # max
    window.record_panel.operator.setCurrentText("zigzag")
    window.stall.reset()
    assert window.start_record()
    qtbot.waitUntil(lambda: window.model.session is not None and window.model.session.t >= 2.0, timeout=90000)
    window.stop_action.trigger()
    assert window.model.state == "finished"
    qtbot.wait(80)
    assert window.plots.refreshes > 0 and len(window.plots.dev_curves[0].getData()[0]) > 0
    tree = window.library.tree
    assert tree.topLevelItemCount() == 1 and "unsaved" in tree.topLevelItem(0).text(6)
    path = window.save_program(0, str(tmp_path / "zz.motion.json"))
    prog = load_program(path)
    assert len(prog) >= 160 and prog.duration >= 1.9  # 80 Hz × 2 s
    i = window.open_program(path)
    assert window.model.library.selected == i and window.library.current() == i  # one selection
    assert window.playback_panel.program.text() == "zz.motion.json"
    window.tabs.setCurrentIndex(1)
    window.playback_panel.frame.set_values([0.0, -50.0, 0.0, 0.0, 5.0, 0.0])
    assert window.playback_panel.plan_kwargs()["frame"] is not None
    assert window.run_playback()
    qtbot.waitUntil(lambda: window.model.mode == "playback" and window.model.state == "finished"
                    or bool(window.shown_messages), timeout=90000)
    assert not window.shown_messages, [m.text for m in window.shown_messages]
    window.render()
    _, dq = window.playback_panel.profiles.plots[1].listDataItems()[0].getData()
    assert len(dq) > 10  # retimed velocity profile shown
    x, err = window.plots.path_curve.getData()
    assert len(x) > 10 and np.all(np.isfinite(err))  # the tool path error received data (mm)
    rep = window.model.last_result.report
    assert rep["stop_reason"] is None
    # the run's path figures, as the headless playback reports them; the plot's points are among them
    assert 0 < rep["tool_path_error_rms_m"] <= rep["tool_path_error_max_m"] < 5e-3
    assert float(np.max(err)) <= rep["tool_path_error_max_m"] * 1e3 + 1e-9
    print(f"longest event-loop stall {window.stall.max_stall_s * 1e3:.0f} ms; "
          f"longest tick {window.model.max_tick_wall_s * 1e3:.0f} ms; render {window.render_wall_max_s * 1e3:.0f} ms")


def test_bad_file_gives_a_dialog_not_a_traceback(window, tmp_path):
    bad = tmp_path / "bad.motion.json"
    bad.write_text('{"format": "tr400-motion", "version": 1}')
    assert window.open_program(str(bad)) is None
    m = window.shown_messages[-1]
    assert m.title == "Cannot read the motion file" and "Traceback" not in m.text and m.advice


def test_close_with_unsaved_recording_asks_and_autosaves(window, qtbot):
    window.model.set_rate(math.inf)
    window.start_record()
    qtbot.waitUntil(lambda: window.model.session is not None and window.model.session.t > 0.3, timeout=20000)
    asked = []
    window.ask_unsaved = lambda n: asked.append(n) or "cancel"
    window.close()
    assert asked == [1] and window.isVisible()  # cancelled: still open
    assert window.model.recoverable() == [] and window.model.programs[0].autosave_path  # autosaved
    window.ask_unsaved = lambda n: "discard"
    window.close()
    assert not window.isVisible()


def test_interactive_operator_driven_by_dragging_the_pad(window, qtbot):
    """Record with the interactive operator: a mouse drag on the 2D pad moves the marker, the robot follows."""
    from PySide6 import QtCore

    from trainer.record.operator_interactive import InteractiveOperator
    from ui.record_panel import INTERACTIVE

    rp = window.record_panel
    rp.operator.setCurrentText(INTERACTIVE)
    assert rp.pad_box.isVisibleTo(window)
    window.model.set_rate(math.inf)
    assert window.start_record()
    qtbot.waitUntil(lambda: window.model.state == "running", timeout=30000)
    op = window.model.operator
    assert isinstance(op, InteractiveOperator)
    start = op.pose(window.model.session.t)[:3, 3].copy()
    snap0 = window.model.snapshot(0.1)
    tool0 = np.array([snap0.latest[col(c)] for c in ("tool_x", "tool_y", "tool_z")])

    pad = rp.pad
    pad.resize(max(pad.width(), 240), max(pad.height(), 200))
    r = pad.plane_rect()  # the stroke plane as drawn, in its true proportions
    assert r.width() / r.height() == pytest.approx(op.lim.u_m / op.lim.v_m, rel=0.01)
    cx, cy, w, h = r.center().x(), r.center().y(), r.width(), r.height()

    # press at the centre, drag in steps to 3/4 width (right) and 1/4 height (up), release
    qtbot.mousePress(pad, QtCore.Qt.LeftButton, pos=QtCore.QPoint(round(cx), round(cy)))
    for k in range(1, 11):
        qtbot.mouseMove(pad, QtCore.QPoint(round(cx + k * w / 40), round(cy - k * h / 40)))
        qtbot.wait(5)
    qtbot.mouseRelease(pad, QtCore.Qt.LeftButton, pos=QtCore.QPoint(round(cx + w / 4), round(cy - h / 4)))
    u, v = op.target[:2]
    assert u == pytest.approx(0.5 * op.lim.u_m, rel=0.05) and v == pytest.approx(0.5 * op.lim.v_m, rel=0.05)
    t_drag = window.model.session.t
    qtbot.waitUntil(lambda: window.model.session.t > t_drag + 2.5, timeout=60000)
    assert window.model.state == "running", [m.text for m in window.shown_messages]
    goal = op.target_pose()[:3, 3]
    now = op.pose(window.model.session.t)[:3, 3]
    assert np.linalg.norm(now - start) > 0.2  # the marker moved (0.5 · 0.55 m right, 0.5 · 0.4 m up)
    assert np.linalg.norm(now - goal) < 0.01  # … and reached the dragged-to target
    snap = window.model.snapshot(0.1)
    tool = np.array([snap.latest[col(c)] for c in ("tool_x", "tool_y", "tool_z")])
    marker = np.array([snap.latest[col(c)] for c in ("marker_x", "marker_y", "marker_z")])
    assert np.linalg.norm(tool - tool0) > 0.2  # the robot followed the marker …
    assert np.linalg.norm(tool - marker) < 0.012  # … within the sensor's radial range (12 mm)
    window.stop_action.trigger()
    assert window.model.state == "finished" and len(window.model.programs) == 1


def test_stall_meter_and_sampler_catch_a_blocked_event_loop(qtbot):
    """A slot that blocks the loop 150 ms: the meter measures it, the sampler names the function."""
    from PySide6 import QtCore

    from ui.app import make_app
    from ui.stall import StallMeter, StallSampler

    make_app()
    # windows of earlier tests are deleted later; let that happen before measuring
    import gc

    QtCore.QCoreApplication.sendPostedEvents(None, QtCore.QEvent.DeferredDelete)
    gc.collect()
    qtbot.wait(100)
    meter = StallMeter(5)
    meter.start()
    sampler = StallSampler(meter, threshold_s=0.03).start()
    qtbot.wait(60)

    def blocking_slot():
        end = time.perf_counter() + 0.15
        while time.perf_counter() < end:
            sum(range(1000))

    QtCore.QTimer.singleShot(0, blocking_slot)
    qtbot.wait(120)
    qtbot.waitUntil(lambda: bool(sampler.episodes), timeout=2000)
    sampler.stop()
    meter.stop()
    assert 0.13 < meter.max_stall_s < 1.0
    _, length, stacks = sampler.worst(1)[0]
    assert length > 0.1 and "blocking_slot" in stacks[0][1]
