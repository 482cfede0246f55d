"""The coat on the 3D view's panel (OpenGL under Xvfb, in a subprocess: one GL window per process)."""
import os
import shutil
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.gui

SCRIPT = textwrap.dedent("""
    import math, sys, time, tempfile
    sys.path.insert(0, %r)
    import numpy as np
    from ui.app import make_app
    app = make_app()
    from ui.main_window import MainWindow
    from trainer.app.model import AppModel
    w = MainWindow(AppModel(autosave_dir=tempfile.mkdtemp()))
    w.resize(1024, 700)
    w.show()
    tab = w.coat_tab

    def pump_until(cond, timeout=90):
        end = time.perf_counter() + timeout
        while time.perf_counter() < end and not cond():
            app.processEvents(); time.sleep(0.002)

    def teal_on_screen():
        # the coat's colours (viridis' greens and blues) in the 3D view as the screen shows it
        w.render(); app.processEvents()
        r = w.view3d.rect(); top_left = w.view3d.mapToGlobal(r.topLeft())
        img = app.primaryScreen().grabWindow(0, top_left.x(), top_left.y(), r.width(), r.height()).toImage()
        img = img.convertToFormat(img.Format.Format_RGB888)
        a = np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine())[:, :3 * img.width()]
        a = a.reshape(img.height(), img.width(), 3).astype(int)
        return int(np.sum((a[..., 1] > a[..., 0] + 40) & (a[..., 2] > 60)))

    pump_until(lambda: tab.book.warm_up().done(), 30)
    before = teal_on_screen()
    w.record_panel.operator.setCurrentText("zigzag")
    w.model.set_rate(math.inf)
    w.start_record()
    pump_until(lambda: w.model.session is not None and w.model.session.t >= 1.5)
    tex1, up1, teal1 = tab.layer.texture().copy(), tab.layer.uploads, teal_on_screen()
    pump_until(lambda: w.model.session.t >= 3.0)
    tex2, up2, teal2 = tab.layer.texture().copy(), tab.layer.uploads, teal_on_screen()
    painted = lambda t: int(np.sum(np.any(t[..., :3] != tex1[0, 0, :3], axis=-1)))
    print("KIND", w.view3d.kind, "UPLOADS", up1, up2, "PAINTED", painted(tex1), painted(tex2),
          "TEAL", before, teal1, teal2, "REFRESH_MAX_MS", round(tab.refresh_wall_max_s * 1e3, 1))
    w.model.stop(); w.model.discard_unsaved(); w.close()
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


def test_the_coat_grows_on_the_3d_panel_while_recording(xvfb):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, DISPLAY=xvfb, QT_QPA_PLATFORM="xcb")
    r = subprocess.run([sys.executable, "-c", SCRIPT % root], env=env, capture_output=True, text=True,
                       timeout=180, cwd=root)
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("KIND")]
    assert r.returncode == 0 and line, r.stderr[-2000:]
    p = line[0].split()
    assert p[1] == "opengl"
    up1, up2 = int(p[3]), int(p[4])
    assert 0 < up1 < up2, line  # the texture is uploaded again while the run goes
    painted1, painted2 = int(p[6]), int(p[7])
    assert 0 < painted1 < painted2, line  # and more of the panel is painted
    before, teal1, teal2 = int(p[9]), int(p[10]), int(p[11])
    assert before + 50 < teal1 < teal2 - 50, line  # the screen shows it growing (the marker is green too)
