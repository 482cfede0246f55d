"""Motion files and CSV: exact round trips, strict validation with useful messages, files left untouched."""
import copy
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from trainer.files import motion_file as mf
from trainer.errors import MotionFileError
from trainer.files.program import MotionProgram

ROOT = Path(__file__).resolve().parents[1]


def make_program(n=50, joints=True, seed=0, mode="hand-operated"):
    rng = np.random.default_rng(seed)
    R = Rotation.random(3, random_state=seed).as_matrix()
    frames = []
    for k in range(3):
        H = np.eye(4)
        H[:3, :3] = R[k]
        H[:3, 3] = rng.normal(size=3)
        frames.append(H)
    return MotionProgram(
        t=np.cumsum(rng.uniform(0.001, 0.02, n)), position=rng.normal(size=(n, 3)),
        quaternion=Rotation.random(n, random_state=seed + 1).as_quat(),
        joints=rng.normal(size=(n, 5)) if joints else None, mode=mode, sample_rate_hz=80.0,
        base_frame=frames[0], tool=frames[1], sensor_mount=frames[2], meta={"operator": "zigzag", "k": [1, 2.5]})


def bits_equal(a, b):
    if a is None or b is None:
        return a is None and b is None
    return a.shape == b.shape and np.asarray(a, float).tobytes() == np.asarray(b, float).tobytes()


def assert_same(p, q):
    for k in ("t", "position", "quaternion", "joints", "base_frame", "tool", "sensor_mount"):
        assert bits_equal(getattr(p, k), getattr(q, k)), k
    assert p.mode == q.mode and p.sample_rate_hz == q.sample_rate_hz


# ----------------------------------------------------------------------------- round trips

def test_save_load_round_trip_exact(tmp_path):
    p = make_program()
    path = tmp_path / "a.motion.json"
    mf.save_program(p, path)
    q = mf.load_program(path)
    assert_same(p, q)
    assert q.meta == {"operator": "zigzag", "k": [1, 2.5]}
    doc = json.loads(path.read_text())
    assert doc["format"] == "tr400-motion" and doc["version"] == 1
    assert len(doc["samples"]["position"]) == 50
    assert not list(tmp_path.glob("*.tmp"))  # no temporary file left


def test_program_without_joints_round_trips(tmp_path):
    p = make_program(joints=False, mode="assisted")
    mf.save_program(p, tmp_path / "b.motion.json")
    q = mf.load_program(tmp_path / "b.motion.json")
    assert q.joints is None and q.mode == "assisted"
    assert_same(p, q)


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


def _wild(rng, shape):
    """Floats over the whole double range (signs, tiny, huge, subnormal-ish, round numbers)."""
    x = rng.standard_normal(shape) * 10.0 ** rng.uniform(-300, 300, shape)
    x[rng.random(shape) < 0.1] = 0.0
    return x


@st.composite
def programs(draw):
    """Random programs: numpy from a drawn seed (cheap), plus a few drawn edge-case floats."""
    n = draw(st.integers(1, 10))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    t = np.cumsum(rng.uniform(1e-6, 1.0, n)) * 10.0 ** rng.uniform(-3, 6) + rng.uniform(-1e3, 1e3)
    if len(np.unique(t)) != n:
        t = np.arange(n, dtype=float)
    pos = _wild(rng, (n, 3))
    edge = draw(st.lists(finite, max_size=3))
    pos.flat[rng.integers(0, 3 * n, len(edge))] = edge
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    joints = _wild(rng, (n, 5)) if rng.random() < 0.5 else None
    meta = draw(st.dictionaries(st.text(max_size=5), st.one_of(finite, st.integers(), st.text(max_size=8),
                                                               st.booleans(), st.none()), max_size=3))
    H = np.eye(4)
    H[:3, :3] = Rotation.from_quat(q[0]).as_matrix()
    H[:3, 3] = rng.normal(size=3)
    return MotionProgram(t=t, position=pos, quaternion=q, joints=joints,
                         mode=draw(st.sampled_from(["hand-operated", "assisted"])),
                         sample_rate_hz=_consistent_rate(rng, t), tool=H, meta=meta)


def _consistent_rate(rng, t):
    """A sample rate the times t agree with (the loader refuses others): 1 / median interval within
    the slack, any rate for a single sample."""
    if len(t) < 2:
        return float(10.0 ** rng.uniform(-3, 6))
    return float(mf.estimate_rate(t) * (1 + rng.uniform(-0.5, 0.5) * mf.RATE_SLACK))


@settings(max_examples=150, deadline=None, derandomize=True, database=None)
@given(programs())
def test_json_round_trip_is_exact_property(p):
    text = mf.dumps_program(p)
    q = mf.parse_program_bytes(text.encode())
    assert_same(p, q)
    assert q.meta == p.meta


@settings(max_examples=60, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(p=programs())
def test_save_and_csv_round_trip_property(tmp_path, p):
    mf.save_program(p, tmp_path / "p.motion.json")
    assert_same(p, mf.load_program(tmp_path / "p.motion.json"))
    if len(p) >= 1:
        mf.export_csv(p, tmp_path / "p.csv")
        c = mf.import_csv(tmp_path / "p.csv")
        for k in ("t", "position", "quaternion"):
            assert bits_equal(getattr(p, k), getattr(c, k)), k


def test_csv_round_trip_and_header(tmp_path):
    p = make_program(n=200)
    mf.export_csv(p, tmp_path / "a.csv")
    lines = (tmp_path / "a.csv").read_text().splitlines()
    assert lines[0] == "t,x,y,z,qx,qy,qz,qw" and len(lines) == 201
    c = mf.import_csv(tmp_path / "a.csv", mode="assisted")
    for k in ("t", "position", "quaternion"):
        assert bits_equal(getattr(p, k), getattr(c, k)), k
    assert c.mode == "assisted" and c.joints is None


def test_csv_of_another_tool_low_precision_and_crlf(tmp_path):
    """Few printed digits (|q| off by 1e-4) are accepted and renormalised; CRLF, BOM, blank lines."""
    text = "\ufefft, x, y, z, qx, qy, qz, qw\r\n0,0.1,0.2,0.3,0,0,0.7071,0.7071\r\n\r\n.5,0.1,0.2,0.3,0,0,0,1\r\n"
    (tmp_path / "o.csv").write_text(text, encoding="utf-8")
    p = mf.load_operator_file(tmp_path / "o.csv")
    assert len(p) == 2 and p.t[1] == 0.5
    assert np.allclose(np.linalg.norm(p.quaternion, axis=1), 1, atol=1e-15)
    assert p.sample_rate_hz == 2.0


def test_operator_file_accepts_a_motion_file(tmp_path):
    p = make_program()
    mf.save_program(p, tmp_path / "op.motion.json")
    assert_same(p, mf.load_operator_file(tmp_path / "op.motion.json"))


def test_save_refuses_an_invalid_program_and_leaves_the_old_file(tmp_path):
    path = tmp_path / "a.motion.json"
    mf.save_program(make_program(), path)
    before = path.read_bytes()
    bad = make_program()
    bad.quaternion[3] *= 1.1
    with pytest.raises(MotionFileError, match=r"samples\.quaternion\[3\].*unit"):
        mf.save_program(bad, path)
    bad = make_program()
    bad.meta = {"x": float("nan")}
    with pytest.raises(MotionFileError, match="meta"):
        mf.save_program(bad, path)
    assert path.read_bytes() == before


def test_load_is_fast(tmp_path):
    """60 s x 100 Hz, with joints: ~20-25 ms on the idle 2-core dev machine (target: well under
    50 ms). Measured as process CPU time, so that a machine busy with other tests does not
    fail it; the bound is 80 ms."""
    n = 6000
    p = make_program(n=n)
    p.t = np.arange(n) / 100.0
    p.sample_rate_hz = 100.0
    mf.save_program(p, tmp_path / "big.motion.json")
    mf.export_csv(p, tmp_path / "big.csv")
    best, best_csv = math.inf, math.inf
    for _ in range(5):
        t0 = time.process_time()
        mf.load_program(tmp_path / "big.motion.json")
        t1 = time.process_time()
        mf.import_csv(tmp_path / "big.csv")
        best, best_csv = min(best, t1 - t0), min(best_csv, time.process_time() - t1)
    print(f"load 6000 samples (CPU time): motion file {best * 1e3:.1f} ms, csv {best_csv * 1e3:.1f} ms")
    assert best < 0.08 and best_csv < 0.08


# ----------------------------------------------------------------------------- the malformed corpus

def _doc():
    return mf.program_to_json(make_program(n=10))


def _set(path, value):
    def f(d):
        o = d
        for k in path[:-1]:
            o = o[k]
        o[path[-1]] = value
        return d
    return f


def _del(path):
    def f(d):
        o = d
        for k in path[:-1]:
            o = o[k]
        del o[path[-1]]
        return d
    return f


def _edit(fn):
    def f(d):
        fn(d)
        return d
    return f


def _text(fn):
    """A case given as a function of the valid document's text."""
    return ("text", fn)


def _first_position(text, value):
    """The motion-file text with its first position number replaced by ``value``."""
    head = '"position": [\n      ['
    first = text.split(head)[1].split(",")[0]
    return text.replace(head + first, head + value, 1)


def _swap_t(d):
    d["samples"]["t"][4] = d["samples"]["t"][3]


def _skew_frame(d):
    d["tool"][0][1] += 1e-3


def _mirror_frame(d):
    d["sensor_mount"][0] = [-v for v in d["sensor_mount"][0][:3]] + [d["sensor_mount"][0][3]]


CORPUS = {
    # name: (mutation of the parsed document, or ("text", f(text) -> str|bytes)), words the message must hold
    "missing format": (_del(["format"]), "format: missing"),
    "wrong format": (_set(["format"], "tr400-motion-x"), "format: expected 'tr400-motion'"),
    "wrong version": (_set(["version"], 3), "version: expected 1 or 2"),
    "version as text": (_set(["version"], "1"), "version: expected 1 or 2"),
    "wrong robot": (_set(["robot"], "TR-2000"), "robot"),
    "bad mode": (_set(["mode"], "teleported"), "mode: expected one of"),
    "missing samples": (_del(["samples"]), "samples: missing"),
    "missing t": (_del(["samples", "t"]), "samples.t: missing"),
    "missing quaternion": (_del(["samples", "quaternion"]), "samples.quaternion: missing"),
    "unknown key": (_set(["colour"], "red"), "colour: unknown key"),
    "unknown sample key": (_set(["samples", "speed"], []), "samples.speed: unknown key"),
    "rate negative": (_set(["sample_rate_hz"], -80), "sample_rate_hz: must be positive"),
    "rate as text": (_set(["sample_rate_hz"], "80"), "sample_rate_hz: expected a number, got str"),
    "rate as bool": (_set(["sample_rate_hz"], True), "sample_rate_hz: expected a number, got bool"),
    "t not a list": (_set(["samples", "t"], 3.0), "samples.t: expected a list"),
    "t text value": (_set(["samples", "t", 5], "0.5"), "samples.t[5]: expected a number, got str"),
    "t bool value": (_set(["samples", "t", 2], True), "samples.t[2]: expected a number, got bool"),
    "t null value": (_set(["samples", "t", 7], None), "samples.t[7]: expected a number, got NoneType"),
    "t not increasing": (_edit(_swap_t), "samples.t[4]: time not strictly increasing"),
    "t huge integer": (_set(["samples", "t", 9], 10 ** 400), "samples.t[9]"),
    "position short row": (_set(["samples", "position", 3], [0.1, 0.2]), "samples.position[3]: expected 3 numbers, got 2"),
    "position row is number": (_set(["samples", "position", 6], 1.0), "samples.position[6]: expected a list of 3"),
    "position string": (_set(["samples", "position", 2, 1], "x"), "samples.position[2]: expected a number, got str"),
    "position too few rows": (_edit(lambda d: d["samples"]["position"].pop()), "samples.position: 9 samples, but samples.t has 10"),
    "quaternion not unit": (_set(["samples", "quaternion", 7], [0, 0, 0, 1.01]), "samples.quaternion[7]: not a unit quaternion"),
    "quaternion zero": (_set(["samples", "quaternion", 0], [0, 0, 0, 0]), "samples.quaternion[0]: not a unit quaternion"),
    "quaternion 3 values": (_set(["samples", "quaternion", 1], [0, 0, 1]), "samples.quaternion[1]: expected 4 numbers"),
    "joints 4 values": (_set(["samples", "joints", 8], [0, 0, 0, 0]), "samples.joints[8]: expected 5 numbers"),
    "frame 3x4": (_edit(lambda d: d["base_frame"].pop()), "base_frame: expected a 4x4 matrix"),
    "frame not orthonormal": (_edit(_skew_frame), "tool: rotation part not orthonormal"),
    "frame reflection": (_edit(_mirror_frame), "sensor_mount: rotation part is a reflection"),
    "frame bottom row": (_set(["tool", 3], [0, 0, 1, 1]), "tool: bottom row must be"),
    "frame text": (_set(["base_frame", 1, 1], "one"), "base_frame[1]: expected a number, got str"),
    "meta not object": (_set(["meta"], [1, 2]), "meta: expected an object"),
    "top level array": (lambda d: [d], "not a motion file (top level is a JSON list"),
    "no samples": (_edit(lambda d: d["samples"].update(t=[], position=[], quaternion=[], joints=[])), "samples.t: no samples"),
    "NaN literal": (_text(lambda s: _first_position(s, "NaN")), "non-finite number NaN"),
    "Infinity literal": (_text(lambda s: s.replace('"sample_rate_hz": 80.0', '"sample_rate_hz": Infinity')),
                         "non-finite number Infinity"),
    "overflowing float": (_text(lambda s: s.replace('"sample_rate_hz": 80.0', '"sample_rate_hz": 1e999')),
                          "sample_rate_hz: non-finite number inf"),
    "1e999 in samples": (_text(lambda s: _first_position(s, "1e999")), "samples.position[0]: non-finite number"),
    "duplicated key": (_text(lambda s: s.replace('"mode": "hand-operated",', '"mode": "hand-operated", "mode": "assisted",')),
                       "duplicated key 'mode'"),
    "duplicated sample key": (_text(lambda s: s.replace('"t": [', '"t": [0.5], "t": [', 1)), "duplicated key 't'"),
    "truncated": (_text(lambda s: s[: len(s) // 2]), "not valid JSON"),
    "truncated at end": (_text(lambda s: s.rstrip()[:-1]), "not valid JSON"),
    "empty": (_text(lambda s: ""), "empty file"),
    "whitespace only": (_text(lambda s: "  \n\t\n"), "empty file"),
    "invalid utf-8": (_text(lambda s: s.encode().replace(b"zigzag", b"zig\xffzag")), "not valid UTF-8"),
    "latin-1 text": (_text(lambda s: s.replace("zigzag", "zigzäg").encode("latin-1")), "not valid UTF-8"),
    "binary garbage": (_text(lambda s: bytes(range(256)) * 4), "not valid UTF-8"),
    "NUL bytes": (_text(lambda s: s[:100] + "\x00\x00" + s[100:]), "binary data (NUL byte"),
    "deep nesting": (_text(lambda s: "[" * 100000 + "]" * 100000), "bad.motion.json: "),
    "deep nesting in a field": (_text(lambda s: s.replace('"t": [', '"t": [' + "[" * 100000 + "]" * 100000 + ",", 1)),
                                "nested too deeply"),
    "deep nesting, unbalanced": (_text(lambda s: s.replace('"t": [', '"t": [' + "[" * 100000, 1)), "nested too deeply"),
    "deep meta": (_text(lambda s: s.replace('"meta": {', '"meta": {"x": ' + "[" * 80 + "]" * 80 + ",", 1)), "meta"),
    "csv given as motion": (_text(lambda s: "t,x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,0,1\n"), "not valid JSON"),
    "javascript comment": (_text(lambda s: "// program\n" + s), "not valid JSON"),
}


def _case_bytes(mutation):
    if isinstance(mutation, tuple) and mutation[0] == "text":
        out = mutation[1](mf.dumps_program(make_program(n=10)))
        return out if isinstance(out, bytes) else out.encode("utf-8")
    return json.dumps(mutation(copy.deepcopy(_doc()))).encode()


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_malformed_corpus_named_error_and_file_untouched(tmp_path, name):
    mutation, words = CORPUS[name]
    data = _case_bytes(mutation)
    path = tmp_path / "bad.motion.json"
    path.write_bytes(data)
    mtime = path.stat().st_mtime_ns
    with pytest.raises(MotionFileError) as err:
        mf.load_program(path)
    msg = str(err.value)
    assert str(path) in msg
    assert words in msg, msg
    assert "internal error" not in msg
    assert "\n" not in msg
    assert path.read_bytes() == data and path.stat().st_mtime_ns == mtime


def test_valid_document_of_the_corpus_loads():
    """The corpus mutates a valid document: without a mutation it loads (the cases test what they say)."""
    assert len(mf.parse_program_bytes(json.dumps(_doc()).encode())) == 10
    assert len(mf.parse_program_bytes(mf.dumps_program(make_program(n=10)).encode())) == 10


def test_oversized_file_refused_before_reading(tmp_path):
    import tracemalloc

    path = tmp_path / "huge.motion.json"
    with open(path, "wb") as fh:  # sparse: no disk space used
        fh.truncate(mf.MAX_FILE_BYTES + 1)
    tracemalloc.start()
    for loader in (mf.load_program, mf.import_csv, mf.load_operator_file):
        with pytest.raises(MotionFileError, match=rf"too large \({mf.MAX_FILE_BYTES + 1} bytes; "
                                                  rf"the limit is {mf.MAX_FILE_BYTES} bytes\)"):
            loader(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 1_000_000


@pytest.mark.parametrize("case,words", [
    ("missing", "cannot read motion file: No such file or directory"),
    ("folder", "not a regular motion file"),
])
def test_missing_file_and_folder(tmp_path, case, words):
    path = tmp_path / "nope.motion.json"
    if case == "folder":
        path.mkdir()
    with pytest.raises(MotionFileError, match=words):
        mf.load_program(path)


CSV_CORPUS = {
    "wrong header": ("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n", "line 1: header must be"),
    "no header": ("0,0,0,0,0,0,0,1\n", "line 1: header must be"),
    "header only": ("t,x,y,z,qx,qy,qz,qw\n", "no samples"),
    "short row": ("t,x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,0,1\n1,0,0,0,0,0,1\n", "line 3 (sample 1): expected 8 values, got 7"),
    "text value": ("t,x,y,z,qx,qy,qz,qw\n0,0,0,abc,0,0,0,1\n", "line 2 (sample 0): column z: not a number: 'abc'"),
    "empty value": ("t,x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,,1\n", "column qz: not a number"),
    "nan": ("t,x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,0,1\n1,nan,0,0,0,0,0,1\n", "samples.position[1]: non-finite number"),
    "inf time": ("t,x,y,z,qx,qy,qz,qw\ninf,0,0,0,0,0,0,1\n", "samples.t[0]: non-finite"),
    "time backwards": ("t,x,y,z,qx,qy,qz,qw\n1,0,0,0,0,0,0,1\n0.5,0,0,0,0,0,0,1\n", "samples.t[1]: time not strictly increasing"),
    "not unit": ("t,x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,0,1\n1,0,0,0,0,0,0,1.1\n", "samples.quaternion[1]: not a unit quaternion"),
    "underscore number": ("t,x,y,z,qx,qy,qz,qw\n0,1_000,0,0,0,0,0,1\n", "column x: not a number"),
    "semicolons": ("t;x;y;z;qx;qy;qz;qw\n0;0;0;0;0;0;0;1\n", "header must be"),
    "binary": (bytes(range(256)), "not valid UTF-8"),
    "nul": ("t,x,y,z,qx,qy,qz,qw\n0,0,0,0,0\x00,0,0,1\n", "binary data"),
    "json array injection": ("t,x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,0,1],[1,0,0,0,0,0,0,1\n", "line 2 (sample 0): expected 8 values"),
}


@pytest.mark.parametrize("name", sorted(CSV_CORPUS))
def test_malformed_csv_named_error_and_file_untouched(tmp_path, name):
    text, words = CSV_CORPUS[name]
    data = text if isinstance(text, bytes) else text.encode()
    path = tmp_path / "op.csv"
    path.write_bytes(data)
    for loader in (mf.import_csv, mf.load_operator_file):
        with pytest.raises(MotionFileError) as err:
            loader(path)
        msg = str(err.value)
        assert str(path) in msg and words in msg, msg
        assert "internal error" not in msg
    assert path.read_bytes() == data


# ----------------------------------------------------------------------------- without the accelerator

@pytest.mark.parametrize("name", ["duplicated key", "NaN literal", "truncated", "t text value", "deep nesting in a field",
                                  "quaternion not unit", "invalid utf-8", "t huge integer", "position string"])
def test_same_errors_without_orjson(monkeypatch, name):
    """orjson only accelerates: the reference parser gives the same verdicts and messages."""
    data = _case_bytes(CORPUS[name][0])
    with pytest.raises(MotionFileError) as fast:
        mf.parse_program_bytes(data, "f")
    monkeypatch.setattr(mf, "_orjson", None)
    with pytest.raises(MotionFileError) as slow:
        mf.parse_program_bytes(data, "f")
    assert CORPUS[name][1] in str(slow.value)
    assert str(fast.value) == str(slow.value)


def test_round_trips_without_orjson(monkeypatch, tmp_path):
    import trainer.files.journal as journal

    monkeypatch.setattr(mf, "_orjson", None)
    monkeypatch.setattr(journal, "_orjson", None)
    p = make_program()
    mf.save_program(p, tmp_path / "a.motion.json")
    assert_same(p, mf.load_program(tmp_path / "a.motion.json"))
    mf.export_csv(p, tmp_path / "a.csv")
    assert bits_equal(mf.import_csv(tmp_path / "a.csv").position, p.position)
    w = journal.JournalWriter(tmp_path / "b.motion.json", {})
    for k in range(len(p)):
        w.append(p.t[k], p.position[k], p.quaternion[k], p.joints[k])
    w.close(final=False)
    r = journal.recover_journal(w.path)
    assert bits_equal(r.position, p.position) and bits_equal(r.joints, p.joints)


def test_meta_big_integers_kept_exact():
    """orjson would turn integers beyond 64 bits into floats; such documents take the reference path."""
    p = make_program(n=3)
    p.meta = {"id": 2**70 + 1, "neg": -(2**64) - 3}
    q = mf.parse_program_bytes(mf.dumps_program(p).encode())
    assert q.meta == p.meta and type(q.meta["id"]) is int


# ----------------------------------------------------------------------------- the sample rate

def _rate_file(tmp_path, t, rate):
    p = make_program(n=len(t))
    p.t, p.sample_rate_hz = np.asarray(t, float), rate
    obj = json.loads(mf.dumps_program(p))  # dumps does not check the rate: a file another tool wrote
    path = tmp_path / "r.motion.json"
    path.write_text(json.dumps(obj))
    return path


@pytest.mark.parametrize("t, rate", [
    (np.arange(100) / 80.0, 80.0),
    (np.floor(np.arange(100) * 12.5 + 0.999) / 1000.0, 80.0),   # on a 1 ms physics step: 12 and 13 ms
    (np.floor(np.arange(900) * 1000 / 900 + 0.999) / 1000.0, 900.0),  # mostly 1 ms, every ninth 2 ms
    (np.r_[np.arange(50), 60 + np.arange(50)] / 80.0, 80.0),  # a pause in the samples
    ([0.0], 12.0),                                             # one sample: no rate to compare
    ([0.0, 0.0125], 80.0),
])
def test_a_rate_the_sample_times_agree_with_loads(tmp_path, t, rate):
    assert mf.load_program(_rate_file(tmp_path, t, rate)).sample_rate_hz == rate


def test_a_rate_the_sample_times_disagree_with_is_refused_naming_both(tmp_path):
    path = _rate_file(tmp_path, np.arange(100) / 40.0, 80.0)
    with pytest.raises(MotionFileError) as e:
        mf.load_program(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}: sample_rate_hz: declares 80 Hz") and "give 40 Hz" in msg and "\n" not in msg
    res = subprocess.run([sys.executable, "main.py", "film", str(path)], cwd=ROOT,
                         capture_output=True, text=True)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "sample_rate_hz" in res.stderr, res.stderr
