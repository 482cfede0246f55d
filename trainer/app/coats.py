"""The coats the window shows (issue 19, item 6): the taught coat of a program, the coat of its
last playback, their difference, and the coat of the run that goes, growing sample by sample.

Qt-free; ``ui.coat_view`` and ``ui.coat3d`` only draw what this computes. All maps are wet film
(m) on the grid of the panel's own frame (``trainer.paint.panel``), row = v (up), column = u.

- :func:`taught_coat`: the program's coat with its gun, as ``python main.py film PROGRAM`` draws it;
- :func:`played_coat`: the coat of a playback run: its executed program referred back to the
  program's frame (base_frame B, the panel moved with the work piece) with the trigger of the
  path position it played, as ``film PROGRAM --executed EXEC`` measures it;
- :class:`Comparison`: both, their figures (``film_figures``, ``film_difference``) and the
  difference map in % of the taught coat's mean over its painted area;
- :class:`RunCoat`: the coat of the running session, from its recorder's samples (the program
  being recorded, or the executed one being played) through a :class:`LiveCoat`;
- :class:`CoatBook`: the coats per program, computed in a worker thread (off the UI thread;
  the first in a process loads the compiled kernel);
- :func:`map_rgba`: a map as an RGBA texture through a colour lookup table.
"""
from __future__ import annotations

import concurrent.futures
import math
from dataclasses import dataclass

import numpy as np

from trainer.paint.coat import (Coat, LiveCoat, film_difference, film_figures, painted_area, painted_threshold,
                                program_coat)
from trainer.paint.report import executed_spray, give_trigger, gun_for

#: share of the colour scale below which a film fades into the bare panel's colour (3D texture)
FADE_SHARE = 0.08
PANEL_RGB = (204, 207, 212)  # the bare panel in the 3D view (the scene's panel grey, lit)


def taught_coat(program, cfg_paint) -> Coat:
    """The coat the program's samples describe, with its gun (its ``process``, else ``cfg_paint``)."""
    return program_coat(program, gun_for(program, cfg_paint))


def played_coat(plan, program, recorded, cfg_paint) -> tuple[Coat, object]:
    """The robot's coat of a playback of ``program`` by ``plan``: (coat, executed program).

    ``recorded``: the playback session's own samples (base frame, ``Session.result().program``);
    they are referred back to the program's frame (``executed_program``) and given the trigger
    of the path position played (``give_trigger``); the panel is at B·P (``program_coat`` of the
    executed program, whose base_frame is B).
    """
    from trainer.playback.run import executed_program

    exe = executed_program(recorded, plan)
    if exe is None or len(exe) < 2:
        raise ValueError("the playback executed fewer than two samples: no coat")
    give_trigger(plan, program, exe)
    return program_coat(exe, gun_for(program, cfg_paint)), exe


@dataclass
class Comparison:
    """The taught coat, the played-back one (or None before a playback) and their figures."""

    taught: Coat
    played: Coat | None = None

    @property
    def taught_figures(self) -> dict:
        return film_figures(self.taught)

    @property
    def played_figures(self) -> dict | None:
        """The played coat over the taught coat's painted area, with the difference RMS/max."""
        if self.played is None:
            return None
        threshold = painted_threshold(self.taught)  # one median of the taught coat for both
        out = film_figures(self.played, self.taught, threshold)
        out.update(film_difference(self.played, self.taught, threshold))
        return out

    def difference_pct(self) -> np.ndarray | None:
        """(played − taught) per cell in % of the taught mean over its painted area (the
        reference of ``film_difference``), on the whole grid; None without a playback."""
        if self.played is None or self.played.film.shape != self.taught.film.shape:
            return None
        ref = film_difference(self.played, self.taught)["film_program_mean_m"]
        if not ref:
            return None
        return (self.played.film - self.taught.film) / ref * 100.0

    def difference_limit(self) -> float:
        """A symmetric colour limit (%) for :meth:`difference_pct`: the largest |difference| over
        the taught painted area, rounded up to 1, 2 or 5 × 10ⁿ (at least 1 %)."""
        d = self.difference_pct()
        if d is None:
            return 1.0
        area = painted_area(self.taught)
        m = float(np.abs(d[area]).max()) if area.any() else float(np.abs(d).max())
        return nice_ceiling(max(m, 1.0))


def nice_ceiling(x: float) -> float:
    """The smallest of 1, 2, 5 × 10ⁿ that is ≥ x (x > 0)."""
    e = 10.0 ** math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * e >= x * (1 - 1e-12):
            return m * e
    return 10.0 * e


def map_rgba(values: np.ndarray, lo: float, hi: float, lut: np.ndarray, fade: bool = False) -> np.ndarray:
    """RGBA uint8 (rows, cols, 4) of ``values`` through ``lut`` ((n, 3) uint8) over [lo, hi].

    ``fade``: values near ``lo`` (below :data:`FADE_SHARE` of the range) blend into the bare
    panel's colour :data:`PANEL_RGB`, so an unpainted cell looks like the panel. The colours
    are a table of ``len(lut)`` entries indexed once per cell (cheap enough for a live view).
    """
    table = rgba_table(lut, fade)
    n = len(table)
    span = (hi - lo) or 1.0
    x = (np.asarray(values, dtype=np.float32) - np.float32(lo)) * np.float32((n - 1) / span) + np.float32(0.5)
    np.clip(x, 0, n - 1, out=x)
    return table[x.astype(np.intp)]


def rgba_table(lut: np.ndarray, fade: bool = False) -> np.ndarray:
    """(n, 4) uint8: ``lut``'s colours, opaque; with ``fade`` the low end blends into :data:`PANEL_RGB`."""
    lut = np.asarray(lut, dtype=np.float64)[:, :3]
    if fade:
        a = np.clip(np.linspace(0.0, 1.0, len(lut)) / FADE_SHARE, 0.0, 1.0)[:, None]
        lut = np.asarray(PANEL_RGB, dtype=np.float64) * (1.0 - a) + lut * a
    out = np.full((len(lut), 4), 255, dtype=np.uint8)
    out[:, :3] = np.clip(np.rint(lut), 0, 255)
    return out


class RunCoat:
    """The coat of a running session, grown from its recorder's samples (:meth:`update`).

    Recording: the program's samples with the recorded trigger, the panel where it is taught.
    Playback (``plan`` and ``program`` given): the executed tool's samples after the approach,
    the trigger of the path position they play (:func:`executed_spray`), the panel at B·P —
    sample for sample what :func:`played_coat` computes from the run's result.
    """

    def __init__(self, session, cfg_paint, plan=None, program=None):
        self.session = session
        self.plan, self.program = plan, program
        params = cfg_paint if program is None else gun_for(program, cfg_paint)
        self.live = LiveCoat(params, None if plan is None else plan.frames.B)
        self.samples = 0   # recorder samples taken so far
        self._t0 = None    # playback: time of the first executed sample (after the approach)

    @property
    def coat(self) -> Coat:
        return self.live.coat

    def update(self) -> bool:
        """Deposit the samples recorded since the last call; True if the film changed."""
        rec = self.session.recorder
        n = len(rec)
        if n <= self.samples:
            return False
        t, H, spray = rec.samples_from(self.samples)
        self.samples = n
        if self.plan is not None:
            keep = t >= self.plan.approach_s - 1e-9
            t, H = t[keep], H[keep]
            if not len(t):
                return False
            if self._t0 is None:
                self._t0 = float(t[0])
            spray = executed_spray(self.plan, self.program, t - self._t0, rec.rate_hz)
        before = self.live.spray_on_s
        self.live.extend(t, H, spray)
        return self.live.spray_on_s > before


class CoatBook:
    """The coats of the programs the window holds, computed in one worker thread.

    :meth:`taught` and :meth:`playback_finished` return futures; :meth:`comparison` gives what
    is ready (None while the taught coat is being computed). Programs are told apart by
    identity (a program does not change once recorded or opened).
    """

    def __init__(self, cfg_paint, executor: concurrent.futures.Executor | None = None):
        self.cfg_paint = cfg_paint
        self._own = executor is None
        self.executor = executor or concurrent.futures.ThreadPoolExecutor(max_workers=1,
                                                                           thread_name_prefix="coats")
        self._taught: dict[int, tuple[object, concurrent.futures.Future]] = {}
        self._played: dict[int, tuple[object, concurrent.futures.Future]] = {}
        self._warm: concurrent.futures.Future | None = None

    def warm_up(self) -> concurrent.futures.Future:
        """Load the compiled deposition kernel in the worker (a first coat on the UI thread would
        freeze it while Numba loads); once per book, the same future after that."""
        if self._warm is not None:
            return self._warm

        def go():
            lc = LiveCoat(self.cfg_paint)
            H = np.eye(4)
            H[:3, 3] = (0.17, 0.4, 1.7)
            lc.extend([0.0, 0.01], [H, H], [1.0, 1.0])
        self._warm = self.executor.submit(go)
        return self._warm

    def taught(self, program) -> concurrent.futures.Future:
        got = self._taught.get(id(program))
        if got is None or got[0] is not program:
            got = (program, self.executor.submit(taught_coat, program, self.cfg_paint))
            self._taught[id(program)] = got
        return got[1]

    def playback_finished(self, program, plan, recorded) -> concurrent.futures.Future:
        """The coat of a playback of ``program`` just run (its recorded samples): now its played
        coat. The future gives (coat, frame B)."""
        def go():
            coat, exe = played_coat(plan, program, recorded, self.cfg_paint)
            return coat, np.asarray(exe.base_frame, dtype=float)

        fut = self.executor.submit(go)
        self._played[id(program)] = (program, fut)
        return fut

    def has_playback(self, program) -> bool:
        got = self._played.get(id(program))
        return got is not None and got[0] is program

    @staticmethod
    def _ready(entry, program):
        if entry is None or entry[0] is not program or not entry[1].done() or entry[1].exception() is not None:
            return None
        return entry[1].result()

    def played(self, program) -> Coat | None:
        got = self._ready(self._played.get(id(program)), program)
        return None if got is None else got[0]

    def played_frame(self, program) -> np.ndarray | None:
        """Where the panel was in the last playback of ``program``: the frame B (base frame, 4×4)."""
        got = self._ready(self._played.get(id(program)), program)
        return None if got is None else got[1]

    def error(self, program) -> BaseException | None:
        """Why the taught or played coat of ``program`` could not be computed, if it failed."""
        for d in (self._taught, self._played):
            e = d.get(id(program))
            if e is not None and e[0] is program and e[1].done() and e[1].exception() is not None:
                return e[1].exception()
        return None

    def comparison(self, program) -> Comparison | None:
        """The taught coat (asked for if not yet) and the last playback's, when computed."""
        taught = self.taught(program)
        if not taught.done() or taught.exception() is not None:
            return None
        return Comparison(taught.result(), self.played(program))

    def shutdown(self) -> None:
        if self._own:
            self.executor.shutdown(wait=False, cancel_futures=True)
