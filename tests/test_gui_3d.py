"""The OpenGL 3D view under Xvfb (a subprocess: the Qt platform cannot change inside one process)."""
import os
import shutil
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.gui

SCRIPT = textwrap.dedent("""
    import sys, time, tempfile
    sys.path.insert(0, %r)
    from ui.app import make_app
    app = make_app()
    from ui.main_window import MainWindow
    from trainer.app.model import AppModel
    w = MainWindow(AppModel(autosave_dir=tempfile.mkdtemp()))
    w.show()
    end = time.perf_counter() + 2.0
    while time.perf_counter() < end:
        app.processEvents(); time.sleep(0.005)
    w.render(); app.processEvents()
    img = w.view3d.grab_image()
    bg = img.pixelColor(2, 2)
    n = sum(1 for x in range(0, img.width(), 7) for y in range(0, img.height(), 7)
            if img.pixelColor(x, y) != bg)
    print("KIND", w.view3d.kind, "SIZE", img.width(), img.height(), "DRAWN", n)
    w.close()
""")


@pytest.fixture
def xvfb():
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (apt-get install xvfb): the OpenGL view needs an X server")
    from ui.screenshots import start_xvfb

    proc, display = start_xvfb()
    yield display
    proc.terminate()
    proc.wait(5)


def test_opengl_view_draws_the_robot_under_xvfb(xvfb):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, DISPLAY=xvfb, QT_QPA_PLATFORM="xcb")
    r = subprocess.run([sys.executable, "-c", SCRIPT % root], env=env, capture_output=True, text=True,
                       timeout=120, cwd=root)
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("KIND")]
    assert r.returncode == 0 and line, r.stderr[-2000:]
    parts = line[0].split()
    assert parts[1] == "opengl"
    assert int(parts[3]) > 300 and int(parts[4]) > 300
    assert int(parts[6]) > 100  # the robot, the panel and the grid differ from the background
