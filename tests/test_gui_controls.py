"""The window's run controls, menus and program library, driven by keys and clicks (offscreen)."""
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from PySide6 import QtCore  # noqa: E402

from trainer.app.model import RunState  # noqa: E402

pytestmark = pytest.mark.gui




def _program_file(path, n_s=1.0):
    from trainer.files.motion_file import save_program
    from trainer.files.program import MotionProgram
    from trainer.record.operators import make_operator

    op = make_operator("line", 1.0)
    t = np.arange(0.0, min(op.duration, n_s), 1 / 80)
    prog = MotionProgram.from_poses(t, [op.pose(x) for x in t])
    save_program(prog, str(path))
    return prog


def test_start_becomes_stop_and_space_pauses_escape_stops(window, qtbot):
    rp = window.record_panel
    window.model.set_rate(math.inf)
    assert rp.start.text() == "Start recording"
    qtbot.mouseClick(rp.start, QtCore.Qt.LeftButton)
    qtbot.waitUntil(lambda: window.model.state == RunState.RUNNING, timeout=30000)
    window.render()
    assert rp.start.text() == "Stop recording" and rp.start.isEnabled()
    assert not window.playback_panel.run.isEnabled()  # no playback while recording
    window.activateWindow()
    qtbot.keyClick(window.centre_tabs, QtCore.Qt.Key_Space)
    assert window.model.state == RunState.PAUSED
    window.render()
    assert window.pause_action.text() == "Resume"
    t_paused = window.model.session.t
    qtbot.wait(100)
    assert window.model.session.t == t_paused  # paused: the simulation does not advance
    qtbot.keyClick(window.centre_tabs, QtCore.Qt.Key_Space)
    assert window.model.state == RunState.RUNNING
    qtbot.keyClick(window.centre_tabs, QtCore.Qt.Key_Escape)
    assert window.model.state == RunState.FINISHED and len(window.model.programs) == 1
    window.render()
    assert rp.start.text() == "Start recording"
    # pressing Start while a run goes stops it (never silently starts another)
    qtbot.mouseClick(rp.start, QtCore.Qt.LeftButton)
    qtbot.waitUntil(lambda: window.model.state == RunState.RUNNING, timeout=30000)
    window.render()
    qtbot.mouseClick(rp.start, QtCore.Qt.LeftButton)
    assert window.model.state == RunState.FINISHED and len(window.model.programs) == 2


def test_holding_t_sprays_during_an_interactive_recording_and_is_recorded(window, qtbot):
    from PySide6 import QtWidgets

    rp, m = window.record_panel, window.model
    window.activateWindow()
    rp.operator.setFocus()
    rp.operator.setCurrentText("interactive (pad)")  # chosen in the box, which would eat a T ...
    qtbot.waitUntil(rp.pad.hasFocus, timeout=5000)    # ... so the pad takes the focus
    qtbot.keyPress(QtWidgets.QApplication.focusWidget(), QtCore.Qt.Key_T)
    assert rp.pad.spraying
    qtbot.keyRelease(QtWidgets.QApplication.focusWidget(), QtCore.Qt.Key_T)
    m.set_rate(math.inf)
    assert window.start_record()
    qtbot.waitUntil(lambda: m.state == RunState.RUNNING and m.session.t > 0.3, timeout=30000)
    window.activateWindow()
    qtbot.keyPress(window.centre_tabs, QtCore.Qt.Key_T)  # anywhere in the window, not only the pad
    assert rp.pad.spraying
    t_on = m.session.t
    img = rp.pad.grab().toImage()  # the cursor is the spray colour now
    assert any(img.pixelColor(x, y).red() > 200 and img.pixelColor(x, y).green() < 140
               for x in range(0, img.width(), 2) for y in range(0, img.height(), 2))
    qtbot.waitUntil(lambda: m.session.t > t_on + 0.4, timeout=30000)
    qtbot.keyRelease(window.centre_tabs, QtCore.Qt.Key_T)
    t_off = m.session.t
    assert not rp.pad.spraying
    qtbot.waitUntil(lambda: m.session.t > t_off + 0.3, timeout=30000)
    rp.spray_button.click()  # the button latches the trigger on
    assert rp.pad.spraying
    t_latch = m.session.t
    qtbot.waitUntil(lambda: m.session.t > t_latch + 0.2, timeout=30000)
    m.stop()
    prog = m.programs[-1].program
    t, spray = np.asarray(prog.t) - prog.t[0], np.asarray(prog.spray)
    edge = 0.05  # s: the samples next to a key event may fall either side of it
    assert (spray[t < t_on - edge] == 0).all() and (spray[(t > t_on + edge) & (t < t_off - edge)] == 1).all()
    assert (spray[(t > t_off + edge) & (t < t_latch - edge)] == 0).all() and (spray[t > t_latch + edge] == 1).all()
    assert ((t > t_on + edge) & (t < t_off - edge)).sum() > 20


def test_menus_hold_the_file_commands_and_help(window):
    menus = {m.title().replace("&", ""): m for m in (a.menu() for a in window.menuBar().actions()) if m}
    assert set(menus) >= {"File", "Run", "View", "Help"}
    file_items = [a.text().replace("&", "") for a in menus["File"].actions() if a.text()]
    assert file_items == ["Open…", "Open Recent", "Save", "Save As…", "Export CSV…", "Quit"]
    assert window.save_action.shortcut().toString() == "Ctrl+S"
    assert window.open_action.shortcut().toString() == "Ctrl+O"
    from ui.dialogs import about_text, shortcuts_text

    about = about_text()
    assert "Dessen" in about and "1988" in about and "0." in about  # the version and the dissertation
    keys = shortcuts_text(window)
    assert "Space" in keys and "Esc" in keys and "Ctrl+S" in keys
    from ui.record_panel import PAD_KEYS

    assert "T (hold)" in shortcuts_text(window, PAD_KEYS)  # the pad's trigger is in Help too
    assert not any("stall" in w.text().lower() for w in window.findChildren(type(window.status_time)))


def test_library_one_selection_rename_delete_csv_and_drop(window, qtbot, tmp_path):
    from PySide6 import QtGui

    from trainer.files.motion_file import export_csv

    prog = _program_file(tmp_path / "a.motion.json")
    export_csv(prog, str(tmp_path / "b.csv"))
    assert window.open_program(str(tmp_path / "a.motion.json")) == 0
    # a CSV dropped on the window opens like a motion file
    md = QtCore.QMimeData()
    md.setUrls([QtCore.QUrl.fromLocalFile(str(tmp_path / "b.csv"))])
    drop = QtGui.QDropEvent(QtCore.QPointF(50, 50), QtCore.Qt.CopyAction, md, QtCore.Qt.LeftButton,
                            QtCore.Qt.NoModifier)
    window.dropEvent(drop)
    window.render()
    lib, tree = window.model.library, window.library.tree
    assert tree.topLevelItemCount() == 2 and lib.selected == 1
    row = [tree.topLevelItem(1).text(c) for c in range(7)]
    assert row[0] == "b.csv" and row[2] == str(len(prog)) and row[3] == "80 Hz" and row[6] == "saved"
    # one selection: the tree's row is the library's, the playback panel's and Save/Export's
    tree.setCurrentItem(tree.topLevelItem(0))
    assert lib.selected == 0 and window.playback_panel.program.text() == "a.motion.json"
    assert window.export_program(lib.selected, str(tmp_path / "out.csv"))
    assert "Exported" in window.statusBar().currentMessage()
    window._rename(0, "stroke A")
    window.render()
    assert lib.entries[0].name == "stroke A" and tree.topLevelItem(0).text(0) == "stroke A"
    asked = []
    window.ask_delete = lambda name, saved: asked.append(name) or False
    assert not window.delete_program(0) and len(lib.entries) == 2  # declined: kept
    window.ask_delete = lambda name, saved: True
    assert window.delete_program(0) and asked == ["stroke A"]
    window.render()
    assert [e.name for e in lib.entries] == ["b.csv"] and tree.topLevelItemCount() == 1
    assert (tmp_path / "a.motion.json").exists()  # the file on disk stays
    recent = window.settings.value("recent")
    assert str(tmp_path / "b.csv") in recent


def test_wrong_input_gets_the_right_words(window, tmp_path):
    rp = window.record_panel
    rp.gains.item(0, 0).setText("abc")
    assert not window.start_record()
    m = window.shown_messages[-1]
    assert m.title == "Invalid setting" and "servo 1" in m.text and "'abc' is not a number" in m.text
    _program_file(tmp_path / "a.motion.json")
    window.open_program(str(tmp_path / "a.motion.json"))
    assert window.save_program(0, str(tmp_path / "no such folder" / "x.motion.json")) is None
    m = window.shown_messages[-1]
    assert m.title.startswith("Cannot save") and "Unexpected" not in m.title
    window.model.library.select(None)
    window._save_clicked()
    assert window.shown_messages[-1].title == "Nothing to save"
    window._export_clicked()
    assert window.shown_messages[-1].title == "Nothing to export"


def test_startup_draws_the_robot_first_then_opens_the_main_window(qtbot, tmp_path, monkeypatch):
    from ui.app import make_app
    from ui.main_window import MainWindow
    from ui.startup import StartupWindow, open_main_window

    monkeypatch.setenv("TR400_AUTOSAVE_DIR", str(tmp_path / "autosave"))
    app = make_app()
    start = StartupWindow()
    qtbot.addWidget(start)
    got = []
    open_main_window(app, start, on_ready=got.append)
    qtbot.waitUntil(lambda: start.painted_at is not None, timeout=20000)
    img = start.view.grab().toImage()
    bg = img.pixelColor(2, 2)
    assert sum(img.pixelColor(x, y) != bg for x in range(0, img.width(), 9) for y in range(0, img.height(), 9)) > 100
    qtbot.waitUntil(lambda: bool(got), timeout=60000)
    win = got[0]
    assert isinstance(win, MainWindow) and win.isVisible() and not start.isVisible()
    assert win.record_panel.start.isEnabled()
    # the gains are computed behind the shown window, and come in
    assert "computing" in win.record_panel.gains.item(0, 0).text() or win.record_panel.gains.gains()
    qtbot.waitUntil(lambda: len(win.record_panel.gains.gains()) == 5, timeout=60000)
    assert "computing" not in win.record_panel.gains.toolTip()
    win.ask_unsaved = lambda n: "discard"
    win.close()


def test_the_main_window_imports_no_planner_optimiser_opengl_or_simulation():
    """What the window needs at start-up leaves toppra, scipy's optimisers, PyOpenGL and
    PyBullet to load behind it (``ui.startup``)."""
    code = ("import sys, ui.main_window; heavy = ('toppra', 'scipy.optimize', 'scipy.spatial', 'OpenGL.GL', "
            "'pyqtgraph.opengl', 'pybullet', 'matplotlib'); print([m for m in heavy if m in sys.modules])")
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120,
                       cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr[-2000:]


def test_the_parameter_set_is_chosen_in_the_record_panel(window):
    box = window.record_panel.params
    assert [box.itemText(i) for i in range(box.count())] == ["printed", "identified"]
    assert box.toolTip()
    box.setCurrentText("identified")
    assert window.model.run.params == "identified"
    assert window.model.run.run_config().sim.dt == 0.0005  # the identified set's hardware timing
    box.setCurrentText("printed")
    assert window.model.run.params == "printed"


def test_the_jog_panel_moves_the_idle_robot_within_its_limits_and_waits_during_runs(window, qtbot):
    jp, m, arm = window.jog_panel, window.model, window.model.cfg.arm
    jp.spins[0].setValue(30.0)
    assert m.run.robot_theta[0] == pytest.approx(math.radians(30.0))
    assert jp.sliders[0].value() == 300  # the slider follows the spin box
    jp.spins[1].setValue(999.0)  # beyond the limit: the box stops at it
    assert m.run.robot_theta[1] == pytest.approx(arm.theta_max[1])
    assert "…" in jp.spins[1].toolTip() and f"{math.degrees(arm.theta_max[1]):.1f}°" in jp.spins[1].toolTip()
    window.render()
    scene = window.scene
    want = scene.world_poses(scene.link_poses_from_theta(np.asarray(m.run.robot_theta)), None)
    if window.view3d.kind == "software":  # the view draws the robot where it was jogged to
        n = len(scene.robot_visuals)
        np.testing.assert_allclose(np.array(window.view3d._poses[:n]), np.array(want[:n]), atol=1e-12)
    m.set_rate(math.inf)
    assert window.start_record()
    qtbot.waitUntil(lambda: m.state == RunState.RUNNING, timeout=30000)
    window.render()
    assert not jp.isEnabled()  # no jogging while a run moves the robot
    m.stop()
    window.render()
    assert jp.isEnabled() and jp.spins[0].value() == pytest.approx(math.degrees(m.run.robot_theta[0]), abs=0.06)
    qtbot.mouseClick(jp.home, QtCore.Qt.LeftButton)
    assert m.run.robot_theta == list(arm.home)
    assert [s.value() for s in jp.spins] == pytest.approx([math.degrees(v) for v in arm.home], abs=0.06)


def test_a_jog_after_the_preview_makes_run_plan_again_from_the_jogged_pose(window, qtbot, tmp_path):
    m = window.model
    _program_file(tmp_path / "a.motion.json", n_s=0.5)
    window.open_program(str(tmp_path / "a.motion.json"))
    assert window.preview_playback()
    qtbot.waitUntil(lambda: window._plan is not None or bool(window.shown_messages), timeout=60000)
    previewed = window._plan
    assert previewed is not None, [x.text for x in window.shown_messages]
    np.testing.assert_allclose(previewed.approach.sample(0.0)[0], m.jog.theta, atol=1e-9)  # from home
    window.jog_joint(0, 0.3)
    m.set_rate(math.inf)
    assert window.run_playback()  # the preview's start is not where the robot is now: planned again
    qtbot.waitUntil(lambda: m.mode == "playback" and m.state == RunState.FINISHED
                    or bool(window.shown_messages), timeout=90000)
    assert not window.shown_messages, [x.text for x in window.shown_messages]
    assert m.run.plan is not previewed
    np.testing.assert_allclose(m.run.plan.approach.sample(0.0)[0][0], 0.3, atol=1e-9)
