"""Scenario files (``scenarios/*.json``): one headless run and what its report must show.

Schema (docs/scenarios.md has the full description)::

    {"name": "fbpi-holds-0.3mps",            # optional; default: the file name without .json
     "description": "...", "claim": "DESIGN.md 6: ...", "tags": ["fast"],
     "mode": "record" | "playback" | "step",
     "preset": "fb-pi",                      # control.preset (applied before "set")
     "set": ["hydraulics.beta=5e8"],         # --set overrides, in order
     "params": "identified",                 # parameter set (trainer.parameter_sets), before "set"
     "seed": 0,                              # sim.seed (optional)
     "faults": ["marker-jump@1.5"],          # --fault texts (record, playback)
     "duration": 3.0,                        # simulated s (record: default the whole motion;
                                             #  step: default 1; playback: the plan's own)
     "record":   {"operator": "line", "speed": 1.0, "mode": "hand-operated", "rate_hz": 80},
     "playback": {"program": {"scenario": NAME} | {"file": PATH} | {"synthetic": {...}},
                  "frame": "dx,dy,dz,rx,ry,rz", "tool": "dx,dy,dz", "timing": "optimal",
                  "velocity_scale": 1.0, "time_factor": 1.0},
     "step":     {"servo": 3, "size_mm": 10},
     "expect": ["max_radial_deviation_m <= 0.006", "stop_reason == null", ...],
     "track":  ["rms_radial_deviation_m"]}   # extra metrics kept in the baseline, not judged

An expectation is ``METRIC OP VALUE`` with OP one of ``<= < >= > == !=`` and VALUE a JSON
literal (number, ``null``, ``true``, ``false``, ``"text"``), or ``METRIC ~= V ± TOL`` (also
``+-``): |got − V| ≤ TOL. Every problem raises :class:`trainer.errors.ConfigError` naming the
file and the field.
"""
from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from trainer.errors import ConfigError

MODES = ("record", "playback", "step")
BASELINE_NAME = "baseline.json"  # a suite folder's baseline file; never read as a scenario
_TOP = {"name", "description", "claim", "tags", "mode", "preset", "set", "params", "seed", "faults", "duration",
        "record", "playback", "step", "expect", "track"}
_RECORD = {"operator", "speed", "mode", "rate_hz"}
_PLAYBACK = {"program", "frame", "tool", "timing", "velocity_scale", "time_factor"}
_STEP = {"servo", "size_mm"}
_SYNTH = {"duration", "rate_hz", "speed", "half_width", "y_lo", "y_hi", "z0", "ramp_s", "center_x"}
OPS = ("<=", ">=", "==", "!=", "~=", "<", ">")
_EXPECT_RE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_.]*)\s*(<=|>=|==|!=|~=|<|>)\s*(.+?)\s*$")


@dataclass(frozen=True)
class Expectation:
    """``metric op value`` (``tol`` only for ``~=``); ``text`` is the source string."""

    metric: str
    op: str
    value: object
    tol: float | None = None
    text: str = ""

    def check(self, got) -> bool:
        """Whether ``got`` (a report value, possibly None/bool/str) meets the expectation."""
        if self.op == "==":
            return _equal(got, self.value)
        if self.op == "!=":
            return not _equal(got, self.value)
        if not _is_number(got):
            return False
        g = float(got)
        if not math.isfinite(g):
            return False
        v = float(self.value)
        return {"<=": g <= v, "<": g < v, ">=": g >= v, ">": g > v,
                "~=": abs(g - v) <= (self.tol or 0.0)}[self.op]

    def expected_text(self) -> str:
        if self.op == "~=":
            return f"{_fmt(self.value)} ± {_fmt(self.tol)}"
        return f"{self.op} {_fmt(self.value)}"


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _equal(a, b) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if _is_number(a) and _is_number(b):
        return float(a) == float(b)
    return a == b


def _fmt(v) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def parse_expectation(text, where: str) -> Expectation:
    """``"metric op value"`` → :class:`Expectation`; ConfigError naming ``where`` otherwise."""
    if not isinstance(text, str):
        raise ConfigError(f"{where}: an expectation is a string like 'max_radial_deviation_m <= 0.006', "
                          f"got {text!r}")
    m = _EXPECT_RE.match(text)
    if not m:
        raise ConfigError(f"{where}: {text!r} is not 'METRIC OP VALUE' (OP one of {' '.join(OPS)})")
    metric, op, rhs = m.groups()
    tol = None
    if op == "~=":
        parts = re.split(r"±|\+-", rhs)
        if len(parts) != 2:
            raise ConfigError(f"{where}: {text!r}: '~=' needs 'VALUE ± TOL' (or 'VALUE +- TOL')")
        value, tol = _literal(parts[0], text, where), _literal(parts[1], text, where)
        if not _is_number(value) or not _is_number(tol) or tol < 0:
            raise ConfigError(f"{where}: {text!r}: VALUE and TOL must be numbers, TOL >= 0")
        tol = float(tol)
    else:
        value = _literal(rhs, text, where)
        if op in ("<=", "<", ">=", ">") and not _is_number(value):
            raise ConfigError(f"{where}: {text!r}: {op} needs a number")
    return Expectation(metric, op, value, tol, text.strip())


def _literal(s: str, text: str, where: str):
    try:
        v = json.loads(s.strip())
    except ValueError:
        raise ConfigError(f"{where}: {text!r}: {s.strip()!r} is not a JSON value "
                          "(a number, null, true, false or a \"quoted string\")") from None
    if isinstance(v, (list, dict)) or (isinstance(v, float) and not math.isfinite(v)):
        raise ConfigError(f"{where}: {text!r}: the value must be a finite number, null, true, false or a string")
    return v


@dataclass
class Scenario:
    """A validated scenario. ``spec`` is the run's JSON-able description (what a worker runs,
    see :func:`trainer.studies.regress.runner.execute`); ``source`` the file it came from."""

    name: str
    mode: str
    spec: dict
    expect: list[Expectation] = field(default_factory=list)
    track: list[str] = field(default_factory=list)
    tags: list[str] = field(default_factory=list)
    description: str = ""
    claim: str = ""
    source: str = ""

    @property
    def depends_on(self) -> str | None:
        """The record scenario whose program this playback scenario plays, if any."""
        prog = self.spec.get("playback", {}).get("program", {})
        return prog.get("scenario") if isinstance(prog, dict) else None

    @property
    def metrics(self) -> list[str]:
        """Every metric named by the scenario (judged first, then tracked), without repeats."""
        out: list[str] = []
        for m in [e.metric for e in self.expect] + list(self.track):
            if m not in out:
                out.append(m)
        return out


def _field(where: str, key: str) -> str:
    """``"file: record"`` + ``"speed"`` → ``"file: record.speed"``; ``"file:"`` + ``"seed"`` → ``"file: seed"``."""
    return f"{where} {key}" if where.endswith(":") else f"{where}.{key}"


def _need(cond: bool, where: str, msg: str) -> None:
    if not cond:
        raise ConfigError(f"{where}: {msg}")


def _number(obj: dict, key: str, where: str, positive: bool = True, integer: bool = False):
    v = obj.get(key)
    if v is None:
        return None
    _need(_is_number(v) and math.isfinite(float(v)), _field(where, key), f"must be a number, got {v!r}")
    if integer:
        _need(float(v) == int(v), _field(where, key), f"must be a whole number, got {v!r}")
    if positive:
        _need(v > 0, _field(where, key), f"must be positive, got {v!r}")
    return v


def _strings(obj: dict, key: str, where: str) -> list[str]:
    v = obj.get(key, [])
    _need(isinstance(v, list) and all(isinstance(s, str) for s in v), _field(where, key),
          f"must be a list of strings, got {v!r}")
    return list(v)


def _section(obj: dict, key: str, allowed: set, where: str) -> dict:
    v = obj.get(key, {})
    _need(isinstance(v, dict), _field(where, key), f"must be an object, got {type(v).__name__}")
    extra = sorted(set(v) - allowed)
    _need(not extra, _field(where, key), f"unknown field(s) {', '.join(extra)} (known: {', '.join(sorted(allowed))})")
    return v


def validate_scenario(obj, source: str, default_name: str = "scenario") -> Scenario:
    """Check a scenario object (parsed JSON) and build a :class:`Scenario`.

    Checks field names and types, mode-specific sections, ``--set`` paths and values (against a
    default Config), fault texts, and the expectations; ConfigError names ``source`` and field.
    """
    _need(isinstance(obj, dict), source, "a scenario is a JSON object")
    extra = sorted(set(obj) - _TOP)
    _need(not extra, source, f"unknown field(s) {', '.join(extra)} (known: {', '.join(sorted(_TOP))})")
    name = obj.get("name", default_name)
    _need(isinstance(name, str) and re.fullmatch(r"[A-Za-z0-9_.\-]+", name or "") is not None, f"{source}: name",
          f"must be letters, digits, '.', '_' or '-', got {name!r}")
    where = f"{source}: "
    mode = obj.get("mode")
    _need(mode in MODES, f"{where}mode", f"must be one of {', '.join(MODES)}, got {mode!r}")
    for k in ("description", "claim"):
        _need(isinstance(obj.get(k, ""), str), f"{where}{k}", "must be a string")
    tags = _strings(obj, "tags", where.rstrip())
    sets = _strings(obj, "set", where.rstrip())
    from trainer import parameter_sets

    params = obj.get("params", "printed")
    _need(params in parameter_sets.NAMES, f"{where}params",
          f"must be one of {', '.join(parameter_sets.NAMES)}, got {params!r}")
    sets = parameter_sets.overrides(params) + sets
    faults = _strings(obj, "faults", where.rstrip())
    preset = obj.get("preset")
    _need(preset is None or isinstance(preset, (str, int)) and not isinstance(preset, bool), f"{where}preset",
          f"must be a preset name, got {preset!r}")
    seed = _number(obj, "seed", where.rstrip(), positive=False, integer=True)
    duration = _number(obj, "duration", where.rstrip())
    _check_overrides(preset, sets, faults, where)
    rec = _section(obj, "record", _RECORD, where.rstrip())
    pb = _section(obj, "playback", _PLAYBACK, where.rstrip())
    st = _section(obj, "step", _STEP, where.rstrip())
    for sec, present in (("record", rec), ("playback", pb), ("step", st)):
        _need(not present or sec == mode, f"{where}{sec}", f"given, but mode is {mode!r}")
    _check_mode_section(mode, rec, pb, st, faults, where)
    raw_expect = obj.get("expect", [])
    _need(isinstance(raw_expect, list), f"{where}expect", "must be a list of strings")
    expect = [parse_expectation(e, f"{where}expect[{i}]") for i, e in enumerate(raw_expect)]
    track = _strings(obj, "track", where.rstrip())
    spec = {"name": name, "mode": mode, "preset": None if preset is None else str(preset), "set": sets,
            "seed": seed, "faults": faults, "duration": duration,
            "record": dict(rec), "playback": json.loads(json.dumps(pb)), "step": dict(st)}
    _resolve_paths(spec, mode, source)
    return Scenario(name=name, mode=mode, spec=spec, expect=expect, track=track, tags=tags,
                    description=obj.get("description", ""), claim=obj.get("claim", ""), source=source)


def _check_overrides(preset, sets: list, faults: list, where: str) -> None:
    """The preset and ``--set`` overrides against a default Config, and the fault texts."""
    from trainer.config import apply_override, make_config
    from trainer.engine.faults import parse_fault

    cfg = make_config()
    for i, a in enumerate(([f"control.preset={preset}"] if preset is not None else []) + sets):
        try:
            apply_override(cfg, a)
        except ConfigError as exc:
            field_ = "preset" if preset is not None and i == 0 else f"set[{i - (preset is not None)}]"
            raise ConfigError(f"{where}{field_}: {exc}") from None
    for i, f in enumerate(faults):
        try:
            parse_fault(f)
        except ConfigError as exc:
            raise ConfigError(f"{where}faults[{i}]: {exc}") from None


def _check_mode_section(mode: str, rec: dict, pb: dict, st: dict, faults: list, where: str) -> None:
    """The section of the scenario's mode: record, step or playback."""
    if mode == "record":
        _check_record(rec, where)
    elif mode == "step":
        _check_step(st, faults, where)
    else:
        _check_playback(pb, where)


def _check_record(rec: dict, where: str) -> None:
    op = rec.get("operator", "zigzag")
    _need(isinstance(op, str) and op, f"{where}record.operator", "must be a motion name or a file path")
    _number(rec, "speed", f"{where}record")
    _number(rec, "rate_hz", f"{where}record")
    _need(rec.get("mode", "hand-operated") in ("hand-operated", "assisted"), f"{where}record.mode",
          "must be hand-operated or assisted")


def _check_step(st: dict, faults: list, where: str) -> None:
    _need(not faults, f"{where}faults", "the step experiment takes no faults")
    servo = _number(st, "servo", f"{where}step", integer=True)
    _need(servo is None or 1 <= servo <= 5, f"{where}step.servo", f"must be 1..5, got {servo}")
    size = _number(st, "size_mm", f"{where}step", positive=False)
    _need(size is None or 0 < abs(size) < 12, f"{where}step.size_mm", "must be within (0, 12) mm in size")


def _check_playback(pb: dict, where: str) -> None:
    prog = pb.get("program")
    _need(isinstance(prog, dict) and len(prog) == 1 and set(prog) <= {"scenario", "file", "synthetic"},
          f"{where}playback.program", "must be one of {\"scenario\": NAME}, {\"file\": PATH}, "
          "{\"synthetic\": {...}}")
    if "scenario" in prog or "file" in prog:
        v = prog.get("scenario", prog.get("file"))
        _need(isinstance(v, str) and v, f"{where}playback.program", "needs a name or a path")
    else:
        syn = _section(prog, "synthetic", _SYNTH, f"{where}playback.program")
        for k in _SYNTH:
            _number(syn, k, f"{where}playback.program.synthetic", positive=k not in ("center_x", "y_lo"))
    _need(pb.get("timing", "optimal") in ("optimal", "recorded", "scaled", "process"), f"{where}playback.timing",
          "must be optimal, recorded, scaled or process")
    for k in ("frame", "tool"):
        _need(pb.get(k) is None or isinstance(pb.get(k), str), f"{where}playback.{k}",
              "must be a string like '0.1,0,0,0,10,0'")
    if isinstance(pb.get("frame"), str):
        from trainer.playback import frame_from_flag

        try:
            frame_from_flag(pb["frame"])
        except ConfigError as exc:
            raise ConfigError(f"{where}playback.frame: {exc}") from None
    vs = _number(pb, "velocity_scale", f"{where}playback")
    _need(vs is None or vs <= 1, f"{where}playback.velocity_scale", "must be in (0, 1]")
    _number(pb, "time_factor", f"{where}playback")


def _resolve_paths(spec: dict, mode: str, source: str) -> None:
    """Operator and program files named relative to the scenario file, made relative to here."""
    pb = spec["playback"]
    base = os.path.dirname(source) if source else ""
    if mode == "record" and base:  # an operator file is relative to the scenario file
        from trainer.record.operators import BUILTINS

        op = spec["record"].get("operator")
        if op and op not in BUILTINS and not os.path.isabs(op):
            spec["record"]["operator"] = os.path.join(base, op)
    if mode == "playback" and "file" in pb.get("program", {}):  # relative to the scenario file
        path = pb["program"]["file"]
        if not os.path.isabs(path) and source and os.path.dirname(source):
            spec["playback"]["program"]["file"] = os.path.join(os.path.dirname(source), path)


def load_scenario(path) -> Scenario:
    """Read and validate one scenario file."""
    path = str(path)
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte {exc.start}); a scenario is a JSON file") from None
    try:
        obj = json.loads(text)
    except ValueError as exc:
        raise ConfigError(f"{path}: not valid JSON ({exc})") from None
    return validate_scenario(obj, path, default_name=Path(path).name.removesuffix(".json"))


def discover(paths) -> list[Scenario]:
    """Scenarios of the given files and folders (a folder: its ``*.json`` but ``baseline.json``),
    sorted by name within each folder; names must be unique and referenced scenarios present."""
    out: list[Scenario] = []
    for p in paths:
        p = str(p)
        if os.path.isdir(p):
            files = sorted(f for f in os.listdir(p) if f.endswith(".json") and f != BASELINE_NAME)
            _need(bool(files), p, "no scenario files (*.json) in this folder")
            out.extend(load_scenario(os.path.join(p, f)) for f in files)
        elif os.path.isfile(p):
            out.append(load_scenario(p))
        else:
            raise ConfigError(f"{p}: no such scenario file or folder")
    seen: dict[str, str] = {}
    for s in out:
        _need(s.name not in seen, s.source, f"name {s.name!r} is also used by {seen.get(s.name)}")
        seen[s.name] = s.source
    by_name = {s.name: s for s in out}
    for s in out:
        dep = s.depends_on
        if dep is not None:
            _need(dep in by_name, f"{s.source}: playback.program.scenario",
                  f"no scenario {dep!r} in this suite (a playback program must come from a scenario run with it)")
            _need(by_name[dep].mode == "record", f"{s.source}: playback.program.scenario",
                  f"{dep!r} is a {by_name[dep].mode} scenario, not a record one")
    return out


def select(scenarios: list[Scenario], tags=(), names=()) -> list[Scenario]:
    """The scenarios with any of ``tags`` (all if none) and one of ``names`` (all if none), plus
    the record scenarios they play back."""
    chosen = [s for s in scenarios if (not tags or set(tags) & set(s.tags)) and (not names or s.name in names)]
    by_name = {s.name: s for s in scenarios}
    names_in = {s.name for s in chosen}
    for s in list(chosen):
        if s.depends_on and s.depends_on not in names_in:
            chosen.append(by_name[s.depends_on])
            names_in.add(s.depends_on)
    order = {s.name: i for i, s in enumerate(scenarios)}
    return sorted(chosen, key=lambda s: order[s.name])
