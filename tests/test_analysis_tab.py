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
    t.resize(700, 800)
    t.show()
    yield t
    t.shutdown()


def test_tab_draws_and_says_stable_or_unstable(tab):
    assert tab.wait()
    assert tab.report["figure"] == "8.4" and tab.report["preset"] == "fb-pi"
    assert tab.stable is True and tab.verdict.text().startswith("STABLE")
    assert tab.fig.axes                                    # something was drawn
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
