"""The Coat tab (offscreen): the taught coat after a recording, the played-back coat and their
difference after a playback in a moved frame, one click apart, equal to the Qt-free coats."""
import numpy as np
import pytest

from trainer.app.coats import Comparison, played_coat, taught_coat
from trainer.paint.coat import gun_in_panel

pytestmark = pytest.mark.gui


def _sprayed_cells(program, grid):
    """(row, column) of the cells the gun axis of each sample with the trigger on points at."""
    base = np.asarray(program.base_frame)
    nozzle, axis = gun_in_panel(np.einsum("ij,njk->nik", base, program.poses()), base)
    lam = -nozzle[:, 2] / axis[:, 2]
    hit = nozzle + lam[:, None] * axis
    on = np.asarray(program.spray) > 0
    on[-1] = False  # the trigger holds over the interval *from* a sample
    rows = np.floor(hit[on, 1] / grid.cell).astype(int)
    cols = np.floor(hit[on, 0] / grid.cell).astype(int)
    inside = (rows >= 0) & (rows < grid.shape[0]) & (cols >= 0) & (cols < grid.shape[1])
    return rows[inside], cols[inside]


def test_coat_tab_shows_the_recording_then_the_playback_and_its_difference(window, qtbot):
    tab, cmap = window.coat_tab, window.coat_tab.map
    assert window.centre_tabs.indexOf(tab) >= 0
    window.centre_tabs.setCurrentWidget(tab)
    window.speed.setCurrentIndex(window.speed.count() - 1)  # max
    window.record_panel.operator.setCurrentText("zigzag")
    assert window.start_record()
    qtbot.waitUntil(lambda: window.model.session is not None and window.model.session.t >= 1.5
                    and tab.live_updates > 0, timeout=90000)  # the first live redraw waits for the kernel
    assert tab.run_coat is not None and tab.run_coat.coat.film.max() > 0
    window.stop_action.trigger()
    program = window.model.library.current().program
    qtbot.waitUntil(lambda: tab.book.comparison(program) is not None and tab._shown is not None
                    and tab._shown[0] == id(program), timeout=30000)
    # the taught coat, as the Qt-free model computes it, non-zero where the program sprayed
    taught = taught_coat(program, window.model.cfg.paint)
    assert cmap.view == "taught"
    np.testing.assert_allclose(cmap.values, taught.film * 1e6, rtol=1e-9, atol=1e-9)
    rows, cols = _sprayed_cells(program, taught.grid)
    assert len(rows) > 50
    assert np.all(cmap.values[rows, cols] > 0.2 * np.median(cmap.values[rows, cols]))
    assert cmap.values[-5:, :].max() == 0.0  # the top of the panel is not painted
    assert not cmap.buttons["difference"].isEnabled()  # nothing played back yet
    # play it back in a moved frame
    window.tabs.setCurrentIndex(1)
    window.playback_panel.frame.set_values([0.0, -50.0, 0.0, 0.0, 5.0, 0.0])
    assert window.run_playback()
    qtbot.waitUntil(lambda: window.model.mode == "playback" and window.model.state == "finished"
                    or bool(window.shown_messages), timeout=90000)
    assert not window.shown_messages, [m.text for m in window.shown_messages]
    qtbot.waitUntil(lambda: tab.book.played(program) is not None and cmap.view == "played"
                    and isinstance(tab._shown, tuple) and len(tab._shown) == 4 and tab._shown[2] is not None, timeout=30000)
    assert cmap.buttons["difference"].isEnabled()
    plan = window.model.run.plan
    played, exe = played_coat(plan, program, window.model.last_result.program, window.model.cfg.paint)
    np.testing.assert_allclose(cmap.values, played.film * 1e6, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(exe.base_frame, plan.frames.B)
    # the live coat of the playback grew to the same film
    # the live coat grew to the played coat: coat() groups short intervals per batch, and where
    # the live batches end depends on the refresh timer (the load), so they differ cell by cell at
    # the footprints' edges; over the painted cells the RMS difference stays a small share
    live, ref = tab.run_coat.coat.film, played.film
    painted = ref > 0.5 * np.median(ref[ref > 0])
    rms = float(np.sqrt(np.mean((live[painted] - ref[painted]) ** 2)))
    assert rms <= 0.05 * float(ref[painted].mean()), rms
    assert abs(live.sum() - ref.sum()) <= 0.02 * ref.sum()
    cmap.buttons["difference"].click()  # one click
    assert cmap.view == "difference"
    want = Comparison(taught, played).difference_pct()
    np.testing.assert_allclose(cmap.values, want, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(cmap.image.image, want, rtol=1e-9, atol=1e-9)
    lo, hi = cmap.colour_bar.levels()
    assert lo == -hi and hi >= np.abs(want[taught.film > 0.5 * np.median(taught.film[taught.film > 0])]).max()
    assert "rms" in cmap.figures.text()
    cmap.buttons["taught"].click()
    np.testing.assert_allclose(cmap.values, taught.film * 1e6, rtol=1e-9, atol=1e-9)
