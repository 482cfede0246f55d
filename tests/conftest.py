import os
import tempfile

import numpy as np
import pytest
from hypothesis import settings

# every property test draws the same examples on every run (the project seeds its random sources);
# a test's own @settings keeps this unless it says otherwise
settings.register_profile("seeded", derandomize=True, database=None)
settings.load_profile("seeded")

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
# the window's layout memory and recent files (QSettings) go to a file of the test run, not the user's
os.environ.setdefault("TR400_SETTINGS", os.path.join(tempfile.mkdtemp(prefix="tr400-settings-"), "gui.ini"))


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def window(qtbot, tmp_path):
    """The application's main window (offscreen), with autosave and settings in ``tmp_path``."""
    from PySide6 import QtCore

    from trainer.app.model import AppModel
    from ui.app import make_app
    from ui.main_window import MainWindow

    make_app()
    settings = QtCore.QSettings(str(tmp_path / "gui.ini"), QtCore.QSettings.IniFormat)
    w = MainWindow(AppModel(autosave_dir=str(tmp_path / "autosave")), settings=settings)
    qtbot.addWidget(w)
    w.ask_unsaved = lambda n: "discard"  # the close prompt of the test's own window
    w.show()
    yield w
    w.model.discard_unsaved()
    w.close()
