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
    w = MainWindow(AppModel(autosave_dir=tempfile.mkdtemp()), lazy=True)  # as the application starts
    first = w.view3d.kind
    w.show()
    end = time.perf_counter() + 60.0
    while time.perf_counter() < end and (w.view3d.kind != "opengl" or not w.record_panel.gains.gains()):
        app.processEvents(); time.sleep(0.005)
    w.render(); app.processEvents()
    print("FIRST", first, "ROWS", len(w.record_panel.gains.gains()))
    img = w.view3d.grab_image()
    bg = img.pixelColor(2, 2)
    n = sum(1 for x in range(0, img.width(), 7) for y in range(0, img.height(), 7)
            if img.pixelColor(x, y) != bg)
    print("KIND", w.view3d.kind, "SIZE", img.width(), img.height(), "DRAWN", n)
    def orange(img):  # the robot's links (lit), not the grey grid or the background
        return sum(1 for x in range(0, img.width(), 4) for y in range(0, img.height(), 4)
                   if (lambda c: c.red() > 120 and c.red() > 2 * c.blue() and c.green() < 0.8 * c.red())(img.pixelColor(x, y)))
    from ui.view3d import GLView3D
    second = GLView3D(w.scene)  # a second OpenGL window in the same process: its own context
    second.resize(500, 400); second.show()
    end = time.perf_counter() + 1.5
    while time.perf_counter() < end:
        app.processEvents(); time.sleep(0.005)
    links = w.scene.link_poses_from_theta(w._home)
    second.update_scene(links, None); app.processEvents()
    print("ORANGE", orange(img), orange(second.grab_image()))
    second.close()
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
    """The window starts with the software view and takes the OpenGL one once PyOpenGL is in."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, DISPLAY=xvfb, QT_QPA_PLATFORM="xcb")
    r = subprocess.run([sys.executable, "-c", SCRIPT % root], env=env, capture_output=True, text=True,
                       timeout=120, cwd=root)
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("KIND")]
    assert r.returncode == 0 and line, r.stderr[-2000:]
    first = [ln for ln in r.stdout.splitlines() if ln.startswith("FIRST")][0].split()
    assert first[1] == "software" and int(first[3]) > 0, first  # drawn at once; the gains came in behind
    parts = line[0].split()
    assert parts[1] == "opengl"
    assert int(parts[3]) > 300 and int(parts[4]) > 300
    assert int(parts[6]) > 100  # the robot, the panel and the grid differ from the background
    orange = [ln for ln in r.stdout.splitlines() if ln.startswith("ORANGE")][0].split()
    assert int(orange[1]) > 50 and int(orange[2]) > 50, orange  # the second window draws the robot too


BANNER_SCRIPT = textwrap.dedent("""
    import math, sys, time, tempfile
    sys.path.insert(0, %r)
    from ui.app import make_app
    app = make_app()
    from ui.main_window import MainWindow
    from trainer.app.model import AppModel
    w = MainWindow(AppModel(autosave_dir=tempfile.mkdtemp()))
    w.resize(1024, 700)
    w.show()
    rp = w.record_panel
    rp.operator.setCurrentText("zigzag")
    rp.preset.setCurrentText("1")   # a P-type preset: it loses the 0.3 m/s zigzag within a second
    w.model.set_rate(math.inf)
    w.start_record()
    end = time.perf_counter() + 90
    while time.perf_counter() < end and w.model.state != "finished":
        app.processEvents(); time.sleep(0.002)
    for _ in range(30):
        w.render(); app.processEvents(); time.sleep(0.01)
    shot = app.primaryScreen().grabWindow(0).toImage()
    b = w.banner
    tl = b.mapToGlobal(b.rect().topLeft())
    red = total = 0
    for x in range(tl.x() + 2, tl.x() + b.width() - 2, 5):
        for y in range(tl.y() + 2, tl.y() + b.height() - 2, 3):
            c = shot.pixelColor(x, y); total += 1
            red += c.red() > 150 and c.green() < 80 and c.blue() < 80
    v = w.view3d
    vtl = v.mapToGlobal(v.rect().topLeft())
    print("STOP", w.model.status().stop is not None, "VISIBLE", b.isVisible(), "RED", red, total,
          "ABOVE", tl.y() + b.height() <= vtl.y() + 1, "KIND", v.kind)
    print("CAUSE", b.cause.text())
    sb = w.status_safety
    print("STATUS", sb.text(), "|", sb.toolTip().replace(chr(10), " "))
    labels = (w.status_time, w.status_rtf, w.status_mode, sb)
    print("FITS", all(l.fontMetrics().horizontalAdvance(l.text()) <= l.width() for l in labels),
          "…" not in sb.text(), w.width())
    w.model.discard_unsaved()
    w.close()
""")


def test_stop_banner_is_on_the_screen_above_the_opengl_view(xvfb):
    """The banner's pixels on a *screen* grab (a widget grab would show a banner hidden under GL)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, DISPLAY=xvfb, QT_QPA_PLATFORM="xcb")
    r = subprocess.run([sys.executable, "-c", BANNER_SCRIPT % root], env=env, capture_output=True, text=True,
                       timeout=200, cwd=root)
    out = {ln.split()[0]: ln for ln in r.stdout.splitlines() if ln.split()}
    assert r.returncode == 0 and "STOP" in out, r.stderr[-2000:]
    p = out["STOP"].split()
    assert p[1] == "True" and p[3] == "True" and p[-1] == "opengl", out["STOP"]
    red, total = int(p[5]), int(p[6])
    assert total > 50 and red > 0.6 * total, out["STOP"]   # the screen shows the red banner …
    assert p[8] == "True"                                  # … above the 3D view, not over it
    assert "left the sensor's range" in out["CAUSE"] and "preset 1 follows at most" in out["CAUSE"]
    assert "STOP at" in out["STATUS"] and "fb-pi" in out["STATUS"]  # short text, the cause and fix in the tooltip
    assert out["FITS"].split()[1:] == ["True", "True", "1024"], out["FITS"]  # the status line fits at 1024 px
