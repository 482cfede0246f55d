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


def _run_window(display, script, timeout=120):
    """Run ``script`` (a window under Xvfb on ``display``); its stdout lines, once it printed ``KIND``."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, DISPLAY=display, QT_QPA_PLATFORM="xcb")
    r = subprocess.run([sys.executable, "-c", script % root], env=env, capture_output=True, text=True,
                       timeout=timeout, cwd=root)
    out = r.stdout.splitlines()
    assert r.returncode == 0 and any(ln.startswith("KIND") for ln in out), r.stderr[-2000:]
    return out


def _line(out, tag):
    return [ln for ln in out if ln.startswith(tag)][0].split()


def test_opengl_view_draws_the_robot_under_xvfb(xvfb):
    """The window starts with the software view and takes the OpenGL one once PyOpenGL is in."""
    out = _run_window(xvfb, SCRIPT)
    first = _line(out, "FIRST")
    assert first[1] == "software" and int(first[3]) > 0, first  # drawn at once; the gains came in behind
    parts = _line(out, "KIND")
    assert parts[1] == "opengl"
    assert int(parts[3]) > 300 and int(parts[4]) > 300
    assert int(parts[6]) > 100  # the robot, the panel and the grid differ from the background
    orange = _line(out, "ORANGE")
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


# the coat on the 3D view's panel (ui.coat3d), growing while a run records
COAT_SCRIPT = BANNER_SCRIPT.split("rp = w.record_panel")[0] + textwrap.dedent("""
    import numpy as np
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


def test_the_coat_grows_on_the_3d_panel_while_recording(xvfb):
    p = line = _line(_run_window(xvfb, COAT_SCRIPT, 180), "KIND")
    assert p[1] == "opengl"
    up1, up2 = int(p[3]), int(p[4])
    assert 0 < up1 < up2, line  # the texture is uploaded again while the run goes
    painted1, painted2 = int(p[6]), int(p[7])
    assert 0 < painted1 < painted2, line  # and more of the panel is painted
    before, teal1, teal2 = int(p[9]), int(p[10]), int(p[11])
    assert before + 50 < teal1 < teal2 - 50, line  # the screen shows it growing (the marker is green too)
