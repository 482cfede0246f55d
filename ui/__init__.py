"""The desktop application (PySide6 + pyqtgraph). Imports ``trainer``; ``trainer`` never imports this.

PyOpenGL's per-call error checking is switched off here, before anything imports ``OpenGL.GL``
(``ui.view3d`` imports ``pyqtgraph.opengl`` lazily, after this package): with it on, every GL
call from Python is followed by a ``glGetError`` round trip and Python-side logging wrappers —
about 78 000 ``glCheckError`` calls in 6 s of the 3D view (Python overhead; measured, the frame
rate gained little from this alone, most of it came from drawing fewer GL items, ``ui.view3d``). ``TR400_GL_CHECKS=1`` turns it back on (errors then raise at the failing
call), for debugging the 3D view.
"""
import os as _os

if not _os.environ.get("TR400_GL_CHECKS"):
    import OpenGL as _OpenGL  # the package only: the flags must be set before OpenGL.GL is imported

    _OpenGL.ERROR_CHECKING = False
    _OpenGL.ERROR_LOGGING = False
