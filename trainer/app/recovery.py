"""Crash safety: the journal written while recording, and recovery of what a crash left behind.

While a recording runs, its samples go to a journal (``trainer.files.journal``) next to the
autosave it will become; a crash leaves the journal, a close without saving leaves the
autosave. :class:`Recovery` finds both at the next start and brings them back into the
library, unsaved.
"""
from __future__ import annotations

import os
from pathlib import Path

from trainer.app.library import ProgramEntry, ProgramLibrary


class Recovery:
    """Journals of the running recording, and what earlier runs left in the autosave folder."""

    def __init__(self, library: ProgramLibrary):
        self.library = library
        self.journal = None
        self.journal_target: str | None = None

    def open_journal(self, header: dict):
        try:
            from trainer.files.journal import JournalWriter
        except ImportError:
            return None
        os.makedirs(self.library.autosave_dir, exist_ok=True)
        self.journal_target = self.library.new_autosave_path()
        self.journal = _JournalOffThread(JournalWriter(self.journal_target, header))
        return self.journal

    def take_journal(self):
        """The running journal and its target, handed over (to commit them); None, None if none."""
        j, t = self.journal, self.journal_target
        self.journal, self.journal_target = None, None
        return j, t

    def close_journal(self, remove: bool) -> None:
        """Close the journal; ``remove``: nothing worth keeping was recorded (else keep it to recover)."""
        j = self.journal
        self.journal = None
        if j is None:
            return
        try:
            j.close(final=False)
        finally:
            if remove and os.path.exists(j.path):
                os.remove(j.path)
            self.journal_target = None

    def recoverable(self) -> list[str]:
        """Journals and autosaves left in the autosave folder (a crash, or a close without saving)."""
        d = Path(self.library.autosave_dir)
        if not d.is_dir():
            return []
        entries = self.library.entries
        live = {self.journal_target, None if self.journal_target is None else self.journal_target + ".journal"}
        live |= {e.autosave_path for e in entries}
        live |= {e.autosave_path + ".journal" for e in entries if e.committing is not None and e.autosave_path}
        found = [str(p) for p in list(d.glob("*.journal")) + list(d.glob("autosave-*.motion.json"))]
        return sorted(p for p in found if p not in live)

    def recover(self, path: str) -> int:
        """Bring a journal or an autosave back into the program list (unsaved); returns its index."""
        if path.endswith(".journal"):
            from trainer.files.journal import recover_journal

            program = recover_journal(path)
            program = getattr(program, "program", program)
            name = f"recovered {Path(path).stem}"
        else:
            from trainer.files.motion_file import load_program

            program = load_program(path)
            name = f"recovered {Path(path).name}"
        e = ProgramEntry(name, program, saved=False)
        i = self.library.add(e)
        self.library.autosave_entry(e)
        if os.path.exists(path) and path != e.autosave_path:
            os.remove(path)
        return i

    @staticmethod
    def forget(paths) -> None:
        for p in paths:
            if os.path.exists(p):
                os.remove(p)


class _JournalOffThread:
    """A :class:`trainer.files.journal.JournalWriter` fed from its own thread.

    The session runs on the UI thread (in :meth:`AppModel.tick` slices) and the writer's
    ``append`` flushes and fsyncs the journal there when its deadline has passed (~20 ms, more
    on a busy disk: a stall of the window). Here ``append`` only queues the sample; a thread
    hands it to the writer, so the flush and the fsync happen off the UI thread. Samples wait
    in the queue for microseconds, so the writer's crash guarantee is unchanged. A sample the
    writer refused raises its MotionFileError at the next ``append`` (or at ``flush``/``commit``/
    ``close``), as the writer itself does for write errors.
    """

    def __init__(self, writer):
        import queue
        import threading

        self.writer = writer
        self.path = writer.path
        self.target = writer.target
        self._q = queue.SimpleQueue()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name=f"journal feed {writer.path.name}", daemon=True)
        self._thread.start()

    @property
    def samples(self) -> int:
        return self.writer.samples

    def append(self, t, position, quaternion, joints=None, spray=None) -> None:
        if self._error is not None:
            raise self._error
        self._q.put((t, list(position), list(quaternion), None if joints is None else list(joints), spray))

    def _run(self) -> None:
        while True:
            item = self._q.get()
            if item is None:
                return
            if hasattr(item, "set"):  # a barrier: everything before it is with the writer
                item.set()
                continue
            if self._error is None:
                try:
                    self.writer.append(*item)
                except Exception as exc:  # kept for the appending side
                    self._error = exc

    def _drain(self) -> None:
        if self._thread.is_alive():
            self._q.put(None)
            self._thread.join()
        if self._error is not None:
            raise self._error

    def flush(self) -> None:
        """Hand every queued sample to the writer, then flush and fsync it."""
        import threading

        if self._thread.is_alive():
            done = threading.Event()
            self._q.put(done)
            done.wait()
        if self._error is not None:
            raise self._error
        self.writer.flush()

    def commit(self, program) -> None:
        self._drain()
        self.writer.commit(program)

    def close(self, final: bool = True) -> None:
        try:
            self._drain()
        finally:
            self.writer.close(final=final)
