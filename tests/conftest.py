import os
import tempfile

import numpy as np
import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
# the window's layout memory and recent files (QSettings) go to a file of the test run, not the user's
os.environ.setdefault("TR400_SETTINGS", os.path.join(tempfile.mkdtemp(prefix="tr400-settings-"), "gui.ini"))


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
