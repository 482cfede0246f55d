"""The window's layout from 1024×700 to 2560×1440, checked by widget geometry (offscreen)."""
import pytest

from PySide6 import QtCore, QtWidgets  # noqa: E402

from trainer.app.model import AppModel  # noqa: E402

pytestmark = pytest.mark.gui




def _plot_items(window):
    """Every visible pyqtgraph PlotItem of the window with the view it is drawn in."""
    import pyqtgraph as pg

    out = []
    for view in window.findChildren(pg.GraphicsView):
        if not view.isVisible():
            continue
        for item in view.scene().items():
            # (a colour bar is a PlotItem too, narrow by design)
            if isinstance(item, pg.PlotItem) and not isinstance(item, pg.ColorBarItem) and item.isVisible():
                out.append((view, item))
    return out


def _check_plots(window, min_width):
    items = _plot_items(window)
    for view, p in items:
        w = p.geometry().width()
        title = p.titleLabel.text
        assert w >= min_width, (title, w)
        text_w = p.titleLabel.item.boundingRect().width()
        assert text_w <= w, f"title {title!r} ({text_w:.0f} px) clipped in a {w:.0f} px plot"
        assert p.geometry().right() <= view.width() + 1  # inside its view
    return len(items)


def _show_each_tab(window, qtbot, fn):
    """Run ``fn`` with each central tab and each control tab shown."""
    for i in range(window.centre_tabs.count()):
        window.centre_tabs.setCurrentIndex(i)
        for j in range(window.tabs.count()):
            window.tabs.setCurrentIndex(j)
            qtbot.wait(30)
            fn()


@pytest.mark.parametrize("size", [(1024, 700), (1280, 800), (1920, 1080), (2560, 1440)])
def test_no_plot_is_squeezed_and_no_title_is_clipped(window, qtbot, size):
    window.resize(*size)
    qtbot.wait(80)
    assert (window.width(), window.height()) == size  # the window fits the screen's size
    assert window.narrow == (size[0] < 1280)
    seen = []
    _show_each_tab(window, qtbot, lambda: seen.append(_check_plots(window, 300)))
    assert max(seen) >= 3
    # the status line fits: nothing cut
    for lab in (window.status_time, window.status_rtf, window.status_mode, window.status_safety):
        assert lab.fontMetrics().horizontalAdvance(lab.text()) <= lab.width() + 1, lab.text()
    # every gain is readable in its cell
    g = window.record_panel.gains
    for i in range(g.rowCount()):
        for j in range(g.columnCount()):
            it = g.item(i, j)
            assert g.fontMetrics().horizontalAdvance(it.text()) + 6 <= g.columnWidth(j), (it.text(), g.columnWidth(j))


def test_the_window_remembers_its_layout(window, qtbot, tmp_path):
    from ui.main_window import MainWindow

    window.resize(1300, 820)
    window.live_split.setSizes([500, 700])
    qtbot.wait(50)
    sizes = window.live_split.sizes()
    window.save_layout()
    again = MainWindow(AppModel(autosave_dir=str(tmp_path / "autosave2")), settings=window.settings)
    qtbot.addWidget(again)
    again.show()
    qtbot.wait(50)
    assert (again.width(), again.height()) == (1300, 820)
    assert abs(again.live_split.sizes()[0] - sizes[0]) <= 2
    again.close()


def test_every_control_has_a_tooltip(window):
    """Buttons, spin boxes, combo boxes, sliders and text fields, on every tab, each say what
    they do (Qt's own parts of a control — a spin box's text field, scroll arrows — excepted)."""
    from PySide6 import QtWidgets

    qt_parts = {"qt_spinbox_lineedit", "qt_toolbar_ext_button", "qt_menubar_ext_button",
                "qt_tableview_cornerbutton", "qt_dockwidget_closebutton"}
    kinds = (QtWidgets.QAbstractButton, QtWidgets.QAbstractSpinBox, QtWidgets.QComboBox, QtWidgets.QSlider,
             QtWidgets.QLineEdit)
    seen, bare = 0, []
    for kind in kinds:
        for w in window.findChildren(kind):
            if w.objectName() in qt_parts or isinstance(w.parent(), QtWidgets.QTabBar):
                continue
            seen += 1
            if not w.toolTip().strip():
                bare.append(f"{type(w).__name__} {getattr(w, 'text', lambda: '')()!r} in {type(w.parent()).__name__}")
    assert seen > 40 and not bare, bare
