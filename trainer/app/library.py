"""The program library: recordings and opened files, one selection, saved/unsaved, autosaves.

Every program the application holds is a :class:`ProgramEntry`; the library keeps *one*
selection (``selected``) that Save, Export, Playback and the views all act on. Saving and
opening go through ``trainer.files.motion_file`` (motion files and CSV alike); every unsaved
recording is autosaved in ``autosave_dir`` (written once: a program does not change).
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from trainer.errors import ConfigError


@dataclass
class ProgramEntry:
    """A program in the list: ``name``; ``program`` (MotionProgram); ``path`` once saved/opened."""

    name: str
    program: object
    path: str | None = None
    saved: bool = False
    autosave_path: str | None = None
    report: dict = field(default_factory=dict)
    preset: str | None = None  # the controller preset it was recorded with (None: opened from a file)
    committing: object = field(default=None, repr=False)  # Future of the journal's commit (autosave)

    def settle(self) -> None:
        """Wait for the journal's commit of this recording (the autosave), if one is running."""
        fut, self.committing = self.committing, None
        if fut is not None:
            fut.result()

    def info(self) -> dict:
        """What the list shows: duration_s, samples, rate_hz, mode, preset, saved, path."""
        p = self.program
        preset = self.preset or (getattr(p, "meta", None) or {}).get("preset")
        return {"duration_s": float(p.duration), "samples": len(p), "rate_hz": float(p.sample_rate_hz),
                "mode": p.mode, "preset": preset, "saved": self.saved, "path": self.path}


def default_autosave_dir() -> str:
    base = os.environ.get("TR400_AUTOSAVE_DIR")
    if base:
        return base
    root = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return os.path.join(root, "tr400-trainer", "autosave")


class ProgramLibrary:
    """The programs, the selection, saving/opening/renaming/deleting, autosaves."""

    def __init__(self, autosave_dir: str | None = None):
        self.autosave_dir = autosave_dir or default_autosave_dir()
        self.entries: list[ProgramEntry] = []
        self.selected: int | None = None

    # ---- the list and its selection ----
    def add(self, entry: ProgramEntry, select: bool = True) -> int:
        self.entries.append(entry)
        if select:
            self.selected = len(self.entries) - 1
        return len(self.entries) - 1

    def select(self, index: int | None) -> None:
        if index is not None and not 0 <= index < len(self.entries):
            raise ConfigError(f"no program {index}: the list has {len(self.entries)}")
        self.selected = index

    def current(self) -> ProgramEntry:
        """The selected entry (raises ConfigError in words when there is none)."""
        if self.selected is None or not 0 <= self.selected < len(self.entries):
            raise ConfigError("no program selected: record one or open a motion file first")
        return self.entries[self.selected]

    def rename(self, index: int, name: str) -> None:
        name = str(name).strip()
        if not name:
            raise ConfigError("a program's name cannot be empty")
        self.entries[index].name = name

    def delete(self, index: int) -> None:
        """Drop a program from the list (and its autosave); a saved file on disk stays."""
        e = self.entries.pop(index)
        e.settle()
        self._remove_autosave(e)
        if self.selected is not None:
            if self.selected == index:
                self.selected = min(index, len(self.entries) - 1) if self.entries else None
            elif self.selected > index:
                self.selected -= 1

    def unsaved(self) -> list[ProgramEntry]:
        return [e for e in self.entries if not e.saved]

    def settle_all(self) -> None:
        for e in self.entries:
            e.settle()

    # ---- files ----
    def save(self, index: int, path) -> str:
        from trainer.files.motion_file import save_program

        path = str(path)
        if not path.endswith(".json"):
            path += ".motion.json"
        e = self.entries[index]
        e.settle()
        save_program(e.program, path)
        e.path, e.saved = path, True
        e.name = Path(path).name
        self._remove_autosave(e)
        return path

    def open(self, path) -> int:
        """A motion file or a CSV (told apart by content, as an operator file is) into the list, selected."""
        from trainer.files.motion_file import parse_operator_bytes, read_limited

        program = parse_operator_bytes(read_limited(str(path), "program file"), str(path))
        return self.add(ProgramEntry(Path(path).name, program, path=str(path), saved=True))

    def export_csv(self, index: int, path) -> str:
        from trainer.files.motion_file import export_csv

        export_csv(self.entries[index].program, str(path))
        return str(path)

    # ---- autosaves ----
    def discard_unsaved(self) -> None:
        """The person chose not to keep the unsaved recordings: drop them and their autosaves."""
        for e in self.unsaved():
            e.settle()
            self._remove_autosave(e)
        self.entries = [e for e in self.entries if e.saved]
        self.selected = (len(self.entries) - 1) if self.entries else None

    def autosave(self) -> list[str]:
        """Write every unsaved program to the autosave folder; returns the paths."""
        return [self.autosave_entry(e) for e in self.unsaved()]

    def autosave_entry(self, e: ProgramEntry) -> str:
        from trainer.files.motion_file import save_program

        e.settle()
        if e.autosave_path is not None and os.path.exists(e.autosave_path):
            return e.autosave_path  # a program does not change once recorded: written once is enough
        if e.autosave_path is None:
            os.makedirs(self.autosave_dir, exist_ok=True)
            e.autosave_path = self.new_autosave_path()
        save_program(e.program, e.autosave_path)
        return e.autosave_path

    def new_autosave_path(self) -> str:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        k = 0
        while True:
            p = os.path.join(self.autosave_dir, f"autosave-{stamp}-{k}.motion.json")
            if not os.path.exists(p) and not os.path.exists(p + ".journal"):
                return p
            k += 1

    @staticmethod
    def _remove_autosave(e: ProgramEntry) -> None:
        if e.autosave_path and os.path.exists(e.autosave_path):
            os.remove(e.autosave_path)
        e.autosave_path = None
