"""Playback preview in the window: a refused plan names its samples, draws them red, and the next works."""
import numpy as np
import pytest



pytestmark = pytest.mark.gui




def _line_program(path):
    from trainer.files.motion_file import save_program
    from trainer.files.program import MotionProgram
    from trainer.record.operators import make_operator

    op = make_operator("line", 1.0)
    t = np.arange(0.0, op.duration, 1 / 80)
    save_program(MotionProgram.from_poses(t, [op.pose(x) for x in t]), str(path))
    return len(t)


def _preview(window, qtbot):
    assert window.preview_playback()
    qtbot.waitUntil(lambda: window._plan_future is None, timeout=120000)


def test_dz_1000_mm_preview_names_the_samples_and_the_next_preview_works(window, qtbot, tmp_path):
    n = _line_program(tmp_path / "line.motion.json")
    assert window.open_program(str(tmp_path / "line.motion.json")) == 0
    panel = window.playback_panel
    window.tabs.setCurrentIndex(1)
    _preview(window, qtbot)  # a valid plan first: its ghost and profiles must go when the next fails
    assert window._plan is not None and window.view3d._ghost is not None
    planned = np.asarray(window.view3d._ghost)

    panel.frame.set_values([0.0, 0.0, 1000.0, 0.0, 0.0, 0.0])
    _preview(window, qtbot)
    assert window._plan is None
    text = panel.problems.text()
    assert panel.problems.isVisibleTo(window) and f"samples 0–{n - 1}: out of reach" in text, text
    assert f"{n} of {n} samples" in panel.summary.text()
    bad = window.view3d.ghost_bad
    assert bad is not None and bad.sum() == n  # the wanted path, every sample red
    wanted = np.asarray(window.view3d._ghost)
    assert wanted.mean(axis=0) - planned.mean(axis=0) == pytest.approx([0, 0, 1.0], abs=0.01)  # moved by dz
    assert all(len(c.getData()[0] or []) == 0 for c in panel.profiles.curves[1])  # old profiles cleared
    assert not any("Unexpected" in m.title for m in window.shown_messages)

    panel.frame.set_values([0.0, -50.0, 0.0, 0.0, 0.0, 0.0])
    _preview(window, qtbot)
    assert window._plan is not None, [m.text for m in window.shown_messages]
    assert not panel.problems.isVisibleTo(window) and "samples" in panel.summary.text()
    assert window.view3d.ghost_bad is None


def test_the_default_timing_is_process_for_a_sprayed_program_and_recorded_without(window, qtbot, tmp_path):
    from trainer.files.motion_file import save_program
    from trainer.files.program import MotionProgram
    from trainer.record.operators import make_operator

    op = make_operator("line", 1.0)
    t = np.arange(0.0, op.duration, 1 / 80)
    poses = [op.pose(x) for x in t]
    save_program(MotionProgram.from_poses(t, poses), str(tmp_path / "dry.motion.json"))
    sprayed = MotionProgram.from_poses(t, poses)
    sprayed.spray = (t > 0.3).astype(float)
    save_program(sprayed, str(tmp_path / "wet.motion.json"))
    window.tabs.setCurrentIndex(1)
    assert window.playback_panel.plan_kwargs()["timing"] is None  # the window leaves it to the planner
    for name, expected in (("wet", "process"), ("dry", "recorded")):
        assert window.open_program(str(tmp_path / f"{name}.motion.json")) is not None
        _preview(window, qtbot)
        assert window._plan.figures["timing"] == expected, name
