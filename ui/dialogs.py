"""Small dialogs and texts: About, keyboard shortcuts, and the developer diagnostics."""
from __future__ import annotations

from PySide6 import QtWidgets

DISSERTATION = ("F. Dessen, <i>Direct training of robots using a positional deviation sensor</i>, "
                "doctoral dissertation, NTH (Norwegian Institute of Technology), Trondheim, 1988")


def version() -> str:
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as v

    try:
        return v("tr400-trainer")
    except PackageNotFoundError:
        return "unknown (not installed)"


def about_text() -> str:
    return (f"<b>tr400-trainer</b> {version()}<br><br>"
            "Simulates direct training of a hydraulic Trallfa TR400 paint-spraying robot with a "
            "contact-free positional deviation sensor: the operator moves a marker, the robot "
            "tracks it and records the motion; the program is played back, retimed and moved to "
            f"new frames.<br><br>Built from: {DISSERTATION}.")


def shortcuts_text(window, extra=()) -> str:
    """Every action of ``window`` that has a shortcut, one line each, then ``extra`` (key, what)."""
    rows = []
    for a in window.actions():
        seq = a.shortcut().toString()
        if seq:
            rows.append(f"{seq:<14} {a.text().replace('&', '')}")
    if extra:
        rows.append("")
        rows.append("Interactive operator (pad):")
        rows += [f"{k:<14} {what}" for k, what in extra]
    return "\n".join(rows)


class DiagnosticsDialog(QtWidgets.QDialog):
    """Developer figures (event-loop stalls, engine slices, drawing times), updated while open."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setWindowTitle("Diagnostics")
        self.form = QtWidgets.QFormLayout(self)
        self.labels: dict[str, QtWidgets.QLabel] = {}

    def show_figures(self, figures: dict) -> None:
        for k, v in figures.items():
            if k not in self.labels:
                self.labels[k] = QtWidgets.QLabel()
                self.form.addRow(k, self.labels[k])
            self.labels[k].setText(f"{v:.0f}" if isinstance(v, float) else str(v))

    def showEvent(self, ev):
        super().showEvent(ev)
        p = self.parent()
        if p is not None and hasattr(p, "diagnostic_figures"):
            self.show_figures(p.diagnostic_figures())
