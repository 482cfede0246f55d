"""The program library: every program with its figures, one selection, and what can be done to it.

A tree like RoboDK's station tree, one row per program: name, duration, samples, rate, mode,
preset and saved state. Its selection *is* the application's selection
(``ProgramLibrary.selected``): Save, Export, Playback all act on the highlighted row.
"""
from __future__ import annotations

from PySide6 import QtCore, QtWidgets

COLUMNS = ("program", "duration", "samples", "rate", "mode", "preset", "state")


def entry_row(info: dict, name: str) -> list[str]:
    """The texts of one row from ``ProgramEntry.info()``."""
    return [name, f"{info['duration_s']:.1f} s", str(info["samples"]), f"{info['rate_hz']:.0f} Hz",
            "hand" if info["mode"] == "hand-operated" else info["mode"], info["preset"] or "—",
            "saved" if info["saved"] else "● unsaved"]


class LibraryPanel(QtWidgets.QWidget):
    selected = QtCore.Signal(int)          # the row the person picked (-1: none)
    open_requested = QtCore.Signal()
    save_requested = QtCore.Signal()
    save_as_requested = QtCore.Signal()
    export_requested = QtCore.Signal()
    rename_requested = QtCore.Signal(int, str)
    delete_requested = QtCore.Signal(int)

    def __init__(self, parent=None):
        super().__init__(parent)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        self.tree = QtWidgets.QTreeWidget()
        self.tree.setColumnCount(len(COLUMNS))
        self.tree.setHeaderLabels(list(COLUMNS))
        self.tree.setRootIsDecorated(False)
        self.tree.setUniformRowHeights(True)
        self.tree.setSelectionMode(QtWidgets.QAbstractItemView.SingleSelection)
        self.tree.setEditTriggers(QtWidgets.QAbstractItemView.EditKeyPressed
                                  | QtWidgets.QAbstractItemView.DoubleClicked)
        self.tree.header().setStretchLastSection(False)
        self.tree.header().setSectionResizeMode(0, QtWidgets.QHeaderView.Interactive)
        self.tree.header().setMinimumSectionSize(36)
        self.tree.setColumnWidth(0, 150)
        for c in range(1, len(COLUMNS)):
            self.tree.header().setSectionResizeMode(c, QtWidgets.QHeaderView.ResizeToContents)
        self.tree.setToolTip("Recorded and opened programs. The highlighted one is what Save, Export "
                             "and Playback use. Double-click or F2 renames; Delete removes it from the list.")
        self.tree.setMinimumHeight(90)
        self.tree.currentItemChanged.connect(self._current_changed)
        self.tree.itemChanged.connect(self._item_changed)
        lay.addWidget(self.tree, 1)
        row = QtWidgets.QGridLayout()
        row.setSpacing(4)
        self.buttons = {}
        for key, text, tip, sig in (
                ("open", "Open…", "Open a motion file (*.motion.json) or a CSV of samples (Ctrl+O)", self.open_requested),
                ("save", "Save", "Save the highlighted program to its file, or choose one (Ctrl+S)", self.save_requested),
                ("save_as", "Save As…", "Save the highlighted program to a new file (Ctrl+Shift+S)",
                 self.save_as_requested),
                ("export", "Export CSV…", "Write the highlighted program's samples as CSV", self.export_requested),
                ("delete", "Delete", "Remove the highlighted program from the list (asks first)", None)):
            b = QtWidgets.QPushButton(text)
            b.setToolTip(tip)
            if sig is not None:
                b.clicked.connect(sig.emit)
            k = len(self.buttons)
            row.addWidget(b, k // 3, k % 3)
            self.buttons[key] = b
        self.buttons["delete"].clicked.connect(lambda: self.delete_requested.emit(self.current()))
        lay.addLayout(row)
        self._rows: list[list[str]] = []

    def current(self) -> int:
        it = self.tree.currentItem()
        return -1 if it is None else self.tree.indexOfTopLevelItem(it)

    def show_entries(self, rows: list[list[str]], selected: int | None) -> None:
        """Rows from :func:`entry_row`; ``selected`` the library's selection (None: none)."""
        sel = -1 if selected is None else selected
        if rows == self._rows and sel == self.current():
            return
        self.tree.blockSignals(True)
        if rows != self._rows:
            self.tree.clear()
            for r in rows:
                it = QtWidgets.QTreeWidgetItem(r)
                it.setFlags(it.flags() | QtCore.Qt.ItemIsEditable)
                it.setToolTip(0, r[0])
                self.tree.addTopLevelItem(it)
            self._rows = [list(r) for r in rows]
        self.tree.setCurrentItem(self.tree.topLevelItem(sel) if 0 <= sel < len(rows) else None)
        self.tree.blockSignals(False)
        has = 0 <= sel < len(rows)
        for k in ("save", "save_as", "export", "delete"):
            self.buttons[k].setEnabled(has)

    def _current_changed(self, cur, _prev) -> None:
        self.selected.emit(-1 if cur is None else self.tree.indexOfTopLevelItem(cur))

    def _item_changed(self, item, column: int) -> None:
        if column == 0:
            i = self.tree.indexOfTopLevelItem(item)
            if 0 <= i < len(self._rows) and item.text(0) != self._rows[i][0]:
                self.rename_requested.emit(i, item.text(0))

    def keyPressEvent(self, ev):
        if ev.key() == QtCore.Qt.Key_Delete and self.current() >= 0:
            self.delete_requested.emit(self.current())
            return
        super().keyPressEvent(ev)
