"""The GUI "Analysis" tab (offscreen): a figure drawn from the models, stable/unstable in words."""
import pytest

import PySide6  # noqa: F401,E402  (declared dependencies: a broken install fails, it does not skip)
import control  # noqa: F401,E402

from trainer.config import make_config  # noqa: E402
from ui.analysis_tab import AnalysisTab  # noqa: E402

pytestmark = pytest.mark.gui


@pytest.fixture
def tab(qtbot):
    t = AnalysisTab(make_config())
    qtbot.addWidget(t)
    t.resize(1000, 700)
    t.show()
    yield t
    t.shutdown()


def test_tab_draws_and_says_stable_or_unstable(tab):
    assert tab.wait()
    assert tab.report["figure"] == "8.4" and tab.report["preset"] == "fb-pi"
    assert tab.stable is True and tab.verdict.text().startswith("STABLE")
    img = tab.image                                        # something was drawn, at the tab's size
    assert img is not None and abs(img.width() - tab.picture.width() * img.devicePixelRatio()) < 2
    dark = sum(img.pixelColor(x, y).lightness() < 128 for x in range(0, img.width(), 8)
               for y in range(0, img.height(), 8))
    assert dark > 50
    tab.preset_box.setCurrentText("6")                     # Table A4.1 preset 6 on the printed model
    assert tab.wait()
    assert tab.report["preset"] == "6"
    assert tab.stable is False and tab.verdict.text().startswith("UNSTABLE")
    assert "c62828" in tab.verdict.styleSheet()


def test_gain_slider_moves_the_picture(tab):
    tab.figure_box.setCurrentIndex(tab.figure_box.findData("8.1"))
    assert tab.wait()
    before = tab.report["configurations"][0]["max_real_part_per_s"]
    tab.kp_slider.setValue(210)                            # kp = 2.1 × 0.5 ωx > ωx: past the limit (5.7)
    assert tab.wait()
    assert tab.report["parameters"]["kp_scale"] == pytest.approx(2.1)
    assert tab.report["configurations"][0]["max_real_part_per_s"] > 0 > before
    assert tab.stable is False


def test_section_6_3_fields(tab):
    tab.figure_box.setCurrentIndex(tab.figure_box.findData("6.3"))
    assert not tab.preset_box.isEnabled() and tab.omega0.isEnabled()
    tab.omega0.setValue(12.0)                              # S0 = 15 1/s > ω0: c0 > 1
    assert tab.wait()
    assert tab.stable is False and "S0 UNSTABLE" in tab.verdict.text()


def test_dragging_the_gain_slider_never_stalls_the_window(tab, qtbot):
    """The picture is made in a worker process: the event loop stays free while the slider moves."""
    from ui.stall import StallMeter

    assert tab.wait()  # the worker is up and a first picture shown
    meter = StallMeter(5)
    meter.start()
    qtbot.wait(50)
    meter.reset()
    for v in range(100, 200, 4):                           # a drag: 25 values over ~0.75 s
        tab.kp_slider.setValue(v)
        qtbot.wait(30)
    qtbot.waitUntil(lambda: tab.report is not None and tab.report["parameters"]["kp_scale"] == pytest.approx(1.96),
                    timeout=60000)
    qtbot.wait(50)
    meter.stop()
    print(f"longest event-loop stall while dragging {meter.max_stall_s * 1e3:.0f} ms")
    assert meter.max_stall_s <= 0.050
    assert tab.verdict.isVisible() and tab.verdict.text().split()[0] in ("STABLE", "UNSTABLE")
