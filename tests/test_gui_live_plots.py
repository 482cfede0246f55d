"""What keeps the live view cheap without changing what it shows: y-range hysteresis on the
plots, and one GL mesh per rigid body in the 3D view that still follows the simulated robot."""
import numpy as np
import pytest

import pytestqt  # noqa: F401,E402  (the test extra: a broken install fails, it does not skip)

from trainer.engine.scene import RobotScene, visual_mesh  # noqa: E402
from trainer.engine.sim import ArmSim  # noqa: E402
from trainer.engine.telemetry import Telemetry, cols  # noqa: E402

pytestmark = pytest.mark.gui


def test_hysteresis_keeps_the_range_for_data_inside_it():
    from ui.plots import y_range_with_hysteresis

    assert y_range_with_hysteresis((-10.0, 10.0), -4.0, 5.0) is None          # 45 % of the range
    assert y_range_with_hysteresis((-10.0, 10.0), -10.0, 10.0) is None        # exactly the range


def test_hysteresis_widens_for_data_outside_and_narrows_for_data_too_small():
    from ui.plots import y_range_with_hysteresis

    lo, hi = y_range_with_hysteresis((-10.0, 10.0), -4.0, 12.0, pad=0.1)      # leaves at the top
    assert lo == pytest.approx(-5.6) and hi == pytest.approx(13.6)
    lo, hi = y_range_with_hysteresis((-10.0, 10.0), -11.0, 0.0, pad=0.1)      # leaves at the bottom
    assert lo < -11.0 and hi > 0.0
    lo, hi = y_range_with_hysteresis((-10.0, 10.0), 1.0, 3.0, pad=0.1)        # 10 % of the range
    assert (lo, hi) == (pytest.approx(0.8), pytest.approx(3.2))
    assert y_range_with_hysteresis(None, 1.0, 3.0, pad=0.0) == (1.0, 3.0)     # no range yet


def _legend_clear_of_data(plot, legend):
    """The legend's scene rectangle and the plot's data area (its view box) do not overlap."""
    leg, data = legend.sceneBoundingRect(), plot.vb.sceneBoundingRect()
    assert legend.isVisible() and leg.width() > 20 and leg.height() > 5, leg
    assert not leg.intersects(data), (plot.titleLabel.text, leg, data)


def test_the_legends_are_outside_the_data_of_every_plot(qtbot):
    from ui.app import make_app
    from ui.plots import LivePlots, VelocityProfiles

    make_app()
    plots = LivePlots()
    qtbot.addWidget(plots)
    plots.resize(380, 900)  # the narrowest the plots get beside the 3D view
    plots.show()
    plots.refresh(_telemetry(400, np.radians(2.0)).snapshot(), 7e6)
    qtbot.wait(20)
    for p in (plots.dev, plots.pres, plots.err):
        _legend_clear_of_data(p, p.legend)
    plots.set_playback(True)
    qtbot.wait(20)
    _legend_clear_of_data(plots.path, plots.path.legend)
    prof = VelocityProfiles()
    qtbot.addWidget(prof)
    prof.resize(330, 360)
    prof.show()
    t = np.linspace(0.0, 2.0, 200)
    dq = np.column_stack([np.sin(t + k) for k in range(5)])
    prof.show_profiles((t, dq), (t * 0.5, 2.0 * dq))
    qtbot.wait(20)
    assert prof.legend.layout.count() == 10  # five joints, named once for both plots
    for p in prof.plots:
        _legend_clear_of_data(p, prof.legend)


def _telemetry(n: int, err_rad: float) -> Telemetry:
    tel = Telemetry(n + 10)
    for k in range(n):
        r = tel.row
        r[:] = 0.0
        r[0] = k * 5e-3
        r[cols("pa", 5)] = 4e6
        r[cols("pb", 5)] = 3e6
        r[cols("e", 5)] = err_rad * np.sin(np.arange(1, 6) + k / 30)
        tel.commit()
    return tel


def test_plot_range_holds_for_small_changes_and_follows_a_large_one(qtbot):
    from ui.app import make_app
    from ui.plots import LivePlots

    make_app()
    plots = LivePlots()
    qtbot.addWidget(plots)
    plots.resize(600, 800)
    plots.refresh(_telemetry(400, np.radians(2.0)).snapshot(), 7e6)
    first = tuple(plots.err.viewRange()[1])
    assert first[0] < -1.9 and first[1] > 1.9                                 # deg
    plots.refresh(_telemetry(400, np.radians(1.5)).snapshot(), 7e6)           # inside, > 40 %
    assert tuple(plots.err.viewRange()[1]) == first
    plots.refresh(_telemetry(400, np.radians(5.0)).snapshot(), 7e6)           # outside: widens
    lo, hi = plots.err.viewRange()[1]
    assert lo < -4.9 and hi > 4.9
    x, y = plots.err_curves[0].getData()
    assert plots.err_curves[0].boundingRect().top() <= float(np.min(y))       # the given bounds hold the data
    assert plots.err_curves[0].boundingRect().bottom() >= float(np.max(y))


def test_merged_link_meshes_follow_the_simulated_robot(qtbot):
    """Every primitive of every rigid body lands where the simulation's link poses put it."""
    from ui.app import make_app
    from ui.view3d import GLView3D, rigid_groups

    make_app()
    scene = RobotScene()
    groups = rigid_groups(scene)
    assert sorted(i for g in groups for i in g) == list(range(len(scene.visuals)))
    assert len(groups) < len(scene.visuals)
    view = GLView3D(scene)
    qtbot.addWidget(view)
    assert len(view.items) == len(groups)
    theta = np.radians([25.0, -15.0, 30.0, 10.0, -35.0])
    with ArmSim(gravity=False) as sim:
        sim.set_theta(theta)
        links = [sim.link_pose(i) for i in range(scene.n_links)]
    C = np.eye(4)
    C[:3, 3] = [0.3, 0.2, 1.0]
    view.update_scene(links, C)
    want = scene.world_poses(links, C)
    for k, g in enumerate(groups):
        H = view.body_pose(k)
        for i in g:
            vis = scene.visuals[i]
            v, _ = visual_mesh(vis, 8)
            local = v @ vis.origin[:3, :3].T + vis.origin[:3, 3]              # as baked into the merged mesh
            expected = v @ want[i][:3, :3].T + want[i][:3, 3]
            assert np.allclose(local @ H[:3, :3].T + H[:3, 3], expected, atol=1e-5), (k, i)
    # another pose re-poses the moving bodies, and only them
    posed = [view.body_pose(k) for k in range(len(groups))]
    with ArmSim(gravity=False) as sim:
        sim.set_theta(np.zeros(5))
        view.update_scene([sim.link_pose(i) for i in range(scene.n_links)], None)
    moved = {scene.visuals[g[0]].link for k, g in enumerate(groups) if not np.allclose(view.body_pose(k), posed[k])}
    assert moved >= {1, 2, 3, 4, 5} and -1 not in moved
    marker = next(k for k, g in enumerate(groups) if scene.visuals[g[0]].link == -2)
    assert not view.items[marker].visible()                                  # no marker pose: hidden


def test_protective_stop_colours_only_the_housing_faces(qtbot):
    from ui.app import make_app
    from ui.view3d import HOUSING_STOP_RGBA, GLView3D

    make_app()
    view = GLView3D(RobotScene())
    qtbot.addWidget(view)
    (k, mask), = view._housing
    before = view.items[k].opts["meshdata"].faceColors().copy()
    view.set_stop("sensor range")
    after = view.items[k].opts["meshdata"].faceColors()
    assert np.allclose(after[mask], HOUSING_STOP_RGBA) and np.allclose(after[~mask], before[~mask])
    view.set_stop(None)
    assert np.allclose(view.items[k].opts["meshdata"].faceColors(), before)


def test_sim_slices_carry_what_the_control_step_left_over(qtbot, tmp_path):
    """Slices shorter than a control step (5 ms) still add up to real time: 300 slices of 3 ms
    advance 0.9 s, not 300 control steps (1.5 s) or none."""
    from ui.app import make_app
    from ui.main_window import MainWindow
    from trainer.app.model import AppModel

    make_app()
    w = MainWindow(AppModel(autosave_dir=str(tmp_path / "autosave")))
    qtbot.addWidget(w)
    w.sim_timer.stop()  # the test drives the simulation
    w.model.set_rate(1.0)
    assert w.start_record()
    qtbot.waitUntil(lambda: w._advance(0.0) or w.model.state == "running", timeout=60000)
    t0 = w.model.session.t
    for _ in range(300):
        w._advance(0.003)
    assert w.model.session.t - t0 == pytest.approx(0.9, abs=0.006)
    w.model.stop()
    w.model.discard_unsaved()
