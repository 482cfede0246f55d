"""A protective stop in plain words: what happened, when, and what to do about it.

The window's safety banner and status line show these (Qt-free, tested without a display).
The cause names the preset's following speed where it is the likely culprit: a P-type servo
follows a steady motion with a lag of the sensor range E at v_P = E·kp (5.16, Section 8.3),
so a marker moving faster than the slowest main servo's v_P leaves the range.
"""
from __future__ import annotations

from dataclasses import dataclass

FAST_PRESET = "fb-pi"   # the preset the advice suggests: it follows the fastest strokes (Section 8.4)


@dataclass(frozen=True)
class StopText:
    """``headline`` (a few words), ``cause`` and ``fix`` (sentences), ``short`` for a status line."""

    headline: str
    cause: str
    fix: str
    short: str


_FOLLOW: dict = {}


def preset_follow_speed(cfg, preset: str) -> float:
    """m/s: the slowest v_P = E·kp (5.16) of servos 1–3 of ``preset`` — the marker speed it can follow."""
    from trainer.engine.control import ServoController

    key = (str(preset), repr(cfg.hydraulics), repr(cfg.arm), repr(cfg.control))
    if key not in _FOLLOW:
        d = ServoController.from_preset(str(preset), cfg.hydraulics, cfg.arm, params=cfg.control).describe()
        _FOLLOW[key] = float(min(s["v_P"] for s in d["servos"][:3]))
    return _FOLLOW[key]


def _speed_words(v_mps: float) -> str:
    return f"≈ {v_mps * 100:.0f} cm/s" if v_mps < 0.995 else f"≈ {v_mps:.1f} m/s"


def explain_stop(stop, mode: str = "record", preset: str | None = None,
                 follow_mps: float | None = None) -> StopText:
    """Plain words for a ``trainer.engine.safety.StopEvent`` (``time_s``, ``reason``, ``kind``)."""
    t = f"{stop.time_s:.2f} s"
    kind = getattr(stop, "kind", "")
    if kind == "sensor-range":
        cause = f"The tool left the sensor's range at {t}"
        if mode == "record" and preset is not None and follow_mps is not None:
            cause += f": preset {preset} follows at most {_speed_words(follow_mps)}"
            fix = f"Choose {FAST_PRESET} or slow down (a lower operator speed), then record again."
        elif mode == "playback":
            fix = "Lower the velocity scale or choose the 'optimal' timing, then play back again."
        else:
            fix = f"Move the tool more slowly or choose {FAST_PRESET}, then record again."
        return StopText("Tool left the sensor", cause + ".", fix, f"STOP at {t}: tool left the sensor")
    table = {
        "joint-limit": ("Joint limit", f"A joint reached its limit at {t}.",
                        "Keep the motion inside the robot's reach (move the program or the frame), then start again."),
        "singularity": ("Arm stretched out", f"The arm came too close to a singular pose at {t} "
                        "(fully stretched or folded).",
                        "Keep the tool away from the edge of the reach, or change the frame, then start again."),
        "pressure": ("Servo overloaded", f"A servo's pressure stayed at its limit at {t}: it cannot "
                     "push any harder.", "Slow down or choose a preset with a gentler response, then start again."),
        "non-finite": ("Simulation unstable", f"The simulation became unstable at {t} (usually gains "
                       "set too high).", "Restore the preset's gains or lower them, then start again."),
        "valve": ("Valve fault", f"A valve stopped following its command at {t}.",
                  "Clear the injected fault, then start again."),
        "pressure-sensor": ("Pressure sensor fault", f"A pressure sensor gave an impossible reading at {t}.",
                            "Clear the injected fault, then start again."),
    }
    head, cause, fix = table.get(kind, ("Protective stop", f"The robot stopped itself at {t}.",
                                        "Read the details, correct the cause, then start again."))
    return StopText(head, cause, fix, f"STOP at {t}: {head.lower()}")
