"""Run a suite of scenarios, judge them, compare with the baseline.

``run_suite`` runs the scenarios through a backend (:mod:`trainer.studies.regress.backends`) in two
waves — first every scenario that plays nothing back, then the playbacks of another
scenario's recording, handed its program as motion-file text — and judges each report
against the scenario's expectations. A run that fails (an engine error, a dead worker) fails
its scenario with the reason; the others are judged as usual.

The baseline (``scenarios/baseline.json``) holds, per scenario, the values of its metrics
(expected and tracked) at the time it was last updated on purpose (``--update-baseline``);
each check shows its change since then. Changes inform, expectations decide.
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field

from trainer.files.atomic import write_json
from trainer.errors import ConfigError
from trainer.studies.regress.runner import execute
from trainer.studies.regress.scenario import Scenario, _fmt, _is_number

BASELINE_FORMAT = "tr400-regress-baseline"


@dataclass
class Check:
    """One row of the table: a metric of a scenario, what was expected, what came out."""

    metric: str
    expected: str            # e.g. "<= 0.006"; "(tracked)" for metrics kept only in the baseline
    got: object
    passed: bool | None      # None: tracked, not judged
    baseline: object = None
    has_baseline: bool = False

    @property
    def change(self) -> str:
        return change_text(self.baseline, self.got, self.has_baseline)


@dataclass
class Outcome:
    """A scenario's run and verdict. ``status``: pass | fail | error (the run itself failed)."""

    scenario: Scenario
    answer: dict
    checks: list[Check] = field(default_factory=list)

    @property
    def status(self) -> str:
        if self.answer.get("status") != "ok":
            return "error"
        return "pass" if all(c.passed is not False for c in self.checks) else "fail"

    @property
    def error(self) -> str | None:
        return self.answer.get("error")


@dataclass
class SuiteResult:
    outcomes: list[Outcome]
    wall_s: float
    backend: dict
    overrides: list[str]

    @property
    def passed(self) -> bool:
        return all(o.status == "pass" for o in self.outcomes)

    def counts(self) -> dict:
        c = {"scenarios": len(self.outcomes), "passed": 0, "failed": 0, "errors": 0}
        for o in self.outcomes:
            c[{"pass": "passed", "fail": "failed", "error": "errors"}[o.status]] += 1
        return c


def change_text(base, got, has_base: bool) -> str:
    """How ``got`` differs from the baseline value: ``=``, ``+1.2%``, ``+3e-05`` (base 0), ``was X``."""
    if not has_base:
        return "new"
    if _is_number(base) and _is_number(got):
        b, g = float(base), float(got)
        if b == g or abs(g - b) <= 1e-12 * max(abs(b), abs(g)):
            return "="
        if b != 0:
            return f"{100.0 * (g - b) / abs(b):+.3g}%"
        return f"{g - b:+.3g}"
    if base == got and type(base) is type(got):
        return "="
    return f"was {_fmt(base)}"


def judge(sc: Scenario, answer: dict, baseline: dict | None) -> list[Check]:
    rep = answer.get("report", {}) if answer.get("status") == "ok" else {}
    base = (baseline or {}).get(sc.name, {})
    checks = []
    for e in sc.expect:
        got = rep.get(e.metric, _Missing)
        ok = (got is not _Missing) and e.check(got) if answer.get("status") == "ok" else False
        checks.append(Check(e.metric, e.expected_text(), None if got is _Missing else got, ok,
                            base.get(e.metric), e.metric in base))
    for m in sc.track:
        if m in [c.metric for c in checks]:
            continue
        got = rep.get(m)
        checks.append(Check(m, "(tracked)", got, None, base.get(m), m in base))
    return checks


class _MissingType:
    def __repr__(self):
        return "(missing)"


_Missing = _MissingType()


def _payload(sc: Scenario, overrides, seed, program_text=None, want_program=False) -> dict:
    return {"spec": sc.spec, "overrides": list(overrides), "seed": seed, "program_text": program_text,
            "want_program": want_program}


def run_suite(scenarios: list[Scenario], backend, overrides=(), seed: int | None = None,
              baseline: dict | None = None, on_done=None, keep_programs: bool = False) -> SuiteResult:
    """Run ``scenarios`` on ``backend`` (entered), judge them; ``on_done(outcome)`` as each ends."""
    from trainer.studies.regress.backends import run_all

    t0 = time.perf_counter()
    producers = {s.depends_on for s in scenarios if s.depends_on}
    first = [s for s in scenarios if not s.depends_on]
    second = [s for s in scenarios if s.depends_on]
    answers: dict[str, dict] = {}

    def done_cb(group):
        def cb(i, ans):
            sc = group[i]
            answers[sc.name] = ans
            if on_done is not None:
                on_done(Outcome(sc, ans, judge(sc, ans, baseline)))
        return cb

    run_all(execute, [_payload(s, overrides, seed, want_program=keep_programs or s.name in producers)
                      for s in first], backend, on_done=done_cb(first))
    runnable, payloads = [], []
    for s in second:
        src = answers.get(s.depends_on, {})
        if src.get("status") == "ok" and src.get("program_text"):
            runnable.append(s)
            payloads.append(_payload(s, overrides, seed, program_text=src["program_text"]))
        else:
            why = src.get("error") or "it recorded no samples"
            ans = {"status": "error", "report": {}, "program_text": None, "attempts": 0, "wall_s": None,
                   "error": f"not run: its program's scenario {s.depends_on!r} failed ({why.splitlines()[0]})"}
            done_cb([s])(0, ans)
    if runnable:
        run_all(execute, payloads, backend, on_done=done_cb(runnable))
    outcomes = [Outcome(s, answers[s.name], judge(s, answers[s.name], baseline)) for s in scenarios]
    return SuiteResult(outcomes, time.perf_counter() - t0, backend.describe(), list(overrides))


# ---- baseline ----

def load_baseline(path) -> dict:
    """``{scenario: {metric: value}}`` from a baseline file; {} if the file does not exist."""
    if path is None or not os.path.exists(path):
        return {}
    try:
        with open(path, encoding="utf-8") as fh:
            obj = json.load(fh)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{path}: not a readable baseline ({exc})") from None
    if not isinstance(obj, dict) or obj.get("format") != BASELINE_FORMAT or not isinstance(obj.get("scenarios"), dict):
        raise ConfigError(f"{path}: not a baseline file (format {BASELINE_FORMAT!r} with 'scenarios')")
    return obj["scenarios"]


def update_baseline(path, result: SuiteResult) -> list[str]:
    """Store the metrics of every scenario that ran; keeps other scenarios' entries. Returns names."""
    data = load_baseline(path)
    names = []
    for o in result.outcomes:
        if o.answer.get("status") != "ok":
            continue
        data[o.scenario.name] = {c.metric: c.got for c in o.checks}
        names.append(o.scenario.name)
    write_json(path, {"format": BASELINE_FORMAT, "version": 1,
                      "note": "metric values of each scenario at its last deliberate update "
                              "(python main.py regress --update-baseline)",
                      "overrides": result.overrides, "scenarios": dict(sorted(data.items()))})
    return names


# ---- output ----

def _cell(v) -> str:
    if isinstance(v, str):
        return v if len(v) <= 48 else v[:45] + "..."
    return _fmt(v)


def table_rows(result: SuiteResult) -> list[list[str]]:
    rows = []
    for o in result.outcomes:
        if o.status == "error":
            first = (o.error or "failed").strip().splitlines()[0]
            rows.append([o.scenario.name, "(run)", "completes", first, "ERROR", ""])
        for c in o.checks:
            verdict = "-" if c.passed is None else ("pass" if c.passed else "FAIL")
            if o.status == "error":
                continue
            rows.append([o.scenario.name, c.metric, c.expected, _cell(c.got), verdict, _cell(c.change)])
    return rows


def format_table(result: SuiteResult) -> str:
    head = ["scenario", "metric", "expected", "got", "result", "vs baseline"]
    rows = table_rows(result)
    w = [max(len(head[i]), *(len(r[i]) for r in rows)) if rows else len(head[i]) for i in range(len(head))]
    w[3] = min(w[3], 48)
    line = lambda r: "  ".join(str(x).ljust(w[i]) if i < len(r) - 1 else str(x) for i, x in enumerate(r))  # noqa: E731
    out = [line(head), "  ".join("-" * x for x in w)]
    out += [line(r) for r in rows]
    c = result.counts()
    out.append("")
    out.append(f"{c['scenarios']} scenarios: {c['passed']} passed, {c['failed']} failed, {c['errors']} errors "
               f"in {result.wall_s:.1f} s on {result.backend.get('name', result.backend.get('backend'))}"
               + (f" with --set {' --set '.join(result.overrides)}" if result.overrides else ""))
    for o in result.outcomes:
        if o.status == "fail":
            bad = [c for c in o.checks if c.passed is False]
            out.append(f"FAILED {o.scenario.name}: " + "; ".join(
                f"{c.metric} = {_cell(c.got)}, expected {c.expected}" for c in bad)
                + (f"  [{o.scenario.claim}]" if o.scenario.claim else ""))
        elif o.status == "error":
            out.append(f"ERROR  {o.scenario.name}: {(o.error or '').strip().splitlines()[0]}")
    return "\n".join(out)


def summary(result: SuiteResult) -> dict:
    """The JSON summary (``--json``)."""
    return {
        "format": "tr400-regress-summary", "version": 1, "passed": result.passed, "counts": result.counts(),
        "wall_s": result.wall_s, "backend": result.backend, "overrides": result.overrides,
        "scenarios": [{
            "name": o.scenario.name, "source": o.scenario.source, "mode": o.scenario.mode, "status": o.status,
            "claim": o.scenario.claim, "error": o.error, "attempts": o.answer.get("attempts"),
            "wall_s": o.answer.get("wall_s"),
            "checks": [{"metric": c.metric, "expected": c.expected, "got": c.got, "passed": c.passed,
                        "baseline": c.baseline, "change": c.change} for c in o.checks],
            "report": o.answer.get("report", {}),
        } for o in result.outcomes],
    }


def write_junit(path, result: SuiteResult, suite_name: str = "regress") -> None:
    """JUnit XML: one testcase per scenario; a failed expectation is a <failure>, a failed run an <error>."""
    import xml.etree.ElementTree as ET

    from trainer.files.atomic import atomic_write_bytes

    c = result.counts()
    root = ET.Element("testsuites", name="tr400-regress", tests=str(c["scenarios"]), failures=str(c["failed"]),
                      errors=str(c["errors"]), time=f"{result.wall_s:.3f}")
    ts = ET.SubElement(root, "testsuite", name=suite_name, tests=str(c["scenarios"]), failures=str(c["failed"]),
                       errors=str(c["errors"]), skipped="0", time=f"{result.wall_s:.3f}")
    props = ET.SubElement(ts, "properties")
    for k, v in sorted(result.backend.items()):
        ET.SubElement(props, "property", name=f"backend.{k}", value=str(v))
    for i, ov in enumerate(result.overrides):
        ET.SubElement(props, "property", name=f"set.{i}", value=ov)
    for o in result.outcomes:
        wall = o.answer.get("wall_s")
        tc = ET.SubElement(ts, "testcase", classname=f"{suite_name}.{o.scenario.mode}", name=o.scenario.name,
                           time=f"{wall:.3f}" if isinstance(wall, (int, float)) and math.isfinite(wall) else "0")
        lines = [f"{c.metric}: expected {c.expected}, got {_cell(c.got)}, "
                 f"{'-' if c.passed is None else ('pass' if c.passed else 'FAIL')}, vs baseline {c.change}"
                 for c in o.checks]
        if o.status == "error":
            el = ET.SubElement(tc, "error", message=(o.error or "failed").strip().splitlines()[0],
                               type="RunError")
            el.text = o.error or ""
        elif o.status == "fail":
            bad = [c for c in o.checks if c.passed is False]
            el = ET.SubElement(tc, "failure", type="ExpectationFailed", message="; ".join(
                f"{c.metric} = {_cell(c.got)}, expected {c.expected}" for c in bad))
            el.text = "\n".join(lines)
        ET.SubElement(tc, "system-out").text = "\n".join(lines)
    ET.indent(root)
    atomic_write_bytes(path, ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n")
