"""The desktop application (PySide6 + pyqtgraph). Imports ``trainer``; ``trainer`` never imports this."""
