"""Hostile input: over the motion-file loader and the operator CSV loader only MotionFileError escapes.

Loader-level hypothesis tests (10 500 examples in all, seeded with ``derandomize``),
every prefix of a valid file, and a corpus of hostile files on disk (truncated, mistyped,
huge, NaN-filled, unicode-mangled, duplicated keys). A loaded program, when a mutation
happens to leave the file valid, must itself be valid.
"""
import json
import random
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from trainer.files import motion_file as mf
from trainer.errors import MotionFileError
from trainer.files.program import MotionProgram

FUZZ = dict(deadline=None, derandomize=True, database=None)


def _program(n=3, joints=True):
    rng = np.random.default_rng(7)
    return MotionProgram(t=np.arange(n) * 0.0125, position=rng.normal(size=(n, 3)),
                         quaternion=Rotation.random(n, random_state=7).as_quat(),
                         joints=rng.normal(size=(n, 5)) if joints else None, meta={"operator": "zigzag"})


VALID_JSON = mf.dumps_program(_program()).encode()
VALID_DOC = json.loads(VALID_JSON)
VALID_CSV = ("t,x,y,z,qx,qy,qz,qw\n" + "".join(
    ",".join(map(repr, [float(t), *p, *q])) + "\n"
    for t, p, q in zip(_program().t, _program().position.tolist(), _program().quaternion.tolist()))).encode()


def _check(parse, data: bytes, source: str):
    """``parse`` the bytes: a valid program, or None after a MotionFileError with a real message."""
    try:
        program = parse(data, source)
    except MotionFileError as exc:
        msg = str(exc)
        assert msg.startswith(f"{source}: ") and "internal error" not in msg, msg
        return None
    mf.validate_program(program)
    return program


def check_json(data: bytes):
    """Parse as a motion file."""
    return _check(mf.parse_program_bytes, data, "fuzz.motion.json")


def check_csv(data: bytes):
    """Parse as a CSV."""
    return _check(mf.parse_csv_bytes, data, "fuzz.csv")


INTERESTING = list(b'[]{}",:.-+eE0129 \n\\tfnuNI') + [0, 0xFF, 0xC3, 0xE2, 0x80]


def mutate(data: bytes, seed: int) -> bytes:
    """1-4 random edits (replace, delete, insert, truncate) at random places, from ``seed``."""
    rng = random.Random(seed)
    buf = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        if not buf:
            break
        i = rng.randrange(len(buf))
        op = rng.random()
        byte = rng.choice(INTERESTING) if rng.random() < 0.8 else rng.randrange(256)
        if op < 0.4:
            buf[i] = byte
        elif op < 0.7:
            del buf[i: i + rng.choice((1, 1, 2, 8))]
        elif op < 0.95:
            buf[i:i] = bytes([byte]) * rng.choice((1, 1, 2, 3))
        else:
            del buf[i:]
    return bytes(buf)


# ----------------------------------------------------------------------------- hypothesis (10 500 examples)
# Hypothesis costs ~2 ms per example on the 2-core machine (it saves and reseeds the random
# generators around each), so the bulk tests draw one seed each and derive the hostile input
# from it; two tests draw structured values directly. The whole file: ~30 s of CPU.

seeds = st.integers(0, 2**64 - 1)


@pytest.mark.slow  # the bulk of the 10 500 examples; runs in CI
@settings(max_examples=1500, **FUZZ)
@given(seeds)
def test_fuzz_random_bytes(seed):
    rng = random.Random(seed)
    data = rng.randbytes(rng.randrange(300))
    assert check_json(data) is None
    assert check_csv(data) is None


@pytest.mark.slow  # the bulk of the 10 500 examples; runs in CI
@settings(max_examples=3000, **FUZZ)
@given(seeds)
def test_fuzz_mutated_motion_file(seed):
    check_json(mutate(VALID_JSON, seed))


@pytest.mark.slow  # the bulk of the 10 500 examples; runs in CI
@settings(max_examples=2500, **FUZZ)
@given(seeds)
def test_fuzz_mutated_csv(seed):
    data = mutate(VALID_CSV, seed)
    check_csv(data)
    try:  # the operator loader tells CSV from JSON by content: the same bytes through it
        mf.parse_operator_bytes(data, "fuzz.csv")
    except MotionFileError as exc:
        assert "internal error" not in str(exc)


def _paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj[:3]):
            yield from _paths(v, prefix + (i,))


PATHS = list(_paths(VALID_DOC))[1:]
POOL = [None, True, False, 0, -1, 1, 2**53 + 1, 2**70, -(10**30), 10**400, 0.0, -0.0, 1e-320, 1e308, -1e308,
        float("nan"), float("inf"), float("-inf"), "", "1.0", "NaN", "tr400-motion", "hand-operated", "\u0000",
        "\ud800", [], [[]], [None], [1, 2, 3], [[0.0] * 3] * 3, [[0.0] * 4] * 3, [[0, 0, 0, 1]] * 3, ["a"] * 3,
        [[1.0, 0.0, 0.0, 0.0]] * 4, [[float("nan")] * 4] * 4, {}, {"t": []}, {"a": {"b": [1]}}, [[[0.0]]],
        list(range(10)), [0.0, 0.0], [1.0] * 5]


@pytest.mark.slow  # the bulk of the 10 500 examples; runs in CI
@settings(max_examples=2500, **FUZZ)
@given(seeds)
def test_fuzz_mistyped_values(seed):
    rng = random.Random(seed)
    doc = json.loads(VALID_JSON)
    for _ in range(rng.randint(1, 2)):
        path = rng.choice(PATHS)
        o = doc
        try:
            for k in path[:-1]:
                o = o[k]
            if rng.random() < 0.15:
                del o[path[-1]]
            else:
                o[path[-1]] = rng.choice(POOL)
        except (KeyError, IndexError, TypeError):  # the first edit removed this path
            pass
    check_json(json.dumps(doc).encode())  # NaN/Infinity written as literals: must be refused


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=6),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=4), inner, max_size=3),
    max_leaves=8)


@settings(max_examples=300, **FUZZ)
@given(st.sampled_from(PATHS), json_values)
def test_fuzz_structured_values(path, value):
    doc = json.loads(VALID_JSON)
    o = doc
    for k in path[:-1]:
        o = o[k]
    o[path[-1]] = value
    check_json(json.dumps(doc).encode())


@settings(max_examples=700, **FUZZ)
@given(st.text(alphabet=st.characters(codec="utf-8"), max_size=40), st.integers(0, 1 << 16))
def test_fuzz_unicode_inserted(text, pos):
    for valid, check in ((VALID_JSON, check_json), (VALID_CSV, check_csv)):
        i = pos % len(valid)
        check(valid[:i] + text.encode("utf-8", "surrogatepass") + valid[i:])


# ----------------------------------------------------------------------------- exhaustive prefixes

def test_every_prefix_of_a_valid_file_is_refused_cleanly():
    ok_json = [n for n in range(len(VALID_JSON)) if check_json(VALID_JSON[:n]) is not None]
    assert ok_json in ([], [len(VALID_JSON) - 1])  # only the whole document, at most less its final newline
    full = check_csv(VALID_CSV)
    accepted = {n: check_csv(VALID_CSV[:n]) for n in range(len(VALID_CSV))}
    accepted = {n: p for n, p in accepted.items() if p is not None}
    line_ends = [i + 1 for i, ch in enumerate(VALID_CSV) if ch == ord("\n")]
    # a CSV cut at a line end is a valid shorter program: the whole samples before the cut
    for n in line_ends[1:-1]:
        k = line_ends.index(n)  # samples before the cut (the first line is the header)
        p = accepted.get(n)
        if k >= 2:
            assert p is not None, f"cut after {k} whole samples refused"
        if p is not None:
            assert len(p) == k and np.array_equal(p.position, full.position[:k])
    # a cut inside the last number may still parse as a number: every sample before it is
    # the file's own, only the cut one may differ
    for n, p in accepted.items():
        k = len(p)
        assert np.array_equal(p.position[:k - 1], full.position[:k - 1]), n


# ----------------------------------------------------------------------------- corpus of hostile files

def _big_valid(n=2000):
    return mf.dumps_program(_program(n))


def _nan_filled():
    doc = json.loads(VALID_JSON)
    doc["samples"]["position"] = [[float("nan")] * 3 for _ in doc["samples"]["t"]]
    return json.dumps(doc).encode()  # json writes NaN literals


def _dup_everywhere(level):
    text = VALID_JSON.decode()
    if level == "top":
        return text.replace('"version": 1,', '"version": 1, "version": 1,').encode()
    if level == "samples":
        return text.replace('"samples": {', '"samples": {"joints": null, ', 1).encode()
    return text.replace('"meta": {', '"meta": {"operator": "x", ', 1).encode()


HOSTILE = {
    "truncated half": VALID_JSON[: len(VALID_JSON) // 2],
    "truncated big": _big_valid().encode()[:-5000],
    "mistyped samples": VALID_JSON.replace(b'"t": [', b'"t": "', 1),
    "nan filled": _nan_filled(),
    "nan text csv": b"t,x,y,z,qx,qy,qz,qw\n" + b"NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN\n" * 100,
    "inf csv": b"t,x,y,z,qx,qy,qz,qw\n0,inf,-inf,0,0,0,0,1\n",
    "unicode digits": VALID_JSON.replace(b"0.0125", "０.０１２５".encode()),
    "unicode line separators csv": VALID_CSV.replace(b"\n", "\u2028".encode(), 3),
    "rtl marks": VALID_JSON.replace(b'"mode"', '"\u202emode"'.encode()),
    "lone surrogate escape": VALID_JSON.replace(b'"zigzag"', b'"zig\\ud800zag"'),
    "utf-16 encoded": VALID_JSON.decode().encode("utf-16"),
    "dup top": _dup_everywhere("top"),
    "dup samples": _dup_everywhere("samples"),
    "dup meta": _dup_everywhere("meta"),
    "deep brackets 2M": b"[" * 2_000_000 + b"]" * 2_000_000,
    "deep brackets csv": b"t,x,y,z,qx,qy,qz,qw\n" + b"[" * 2_000_000,
    "long number": b'{"format": ' + b"9" * 100_000 + b"}",
    "long string": b'{"format": "' + b"x" * 5_000_000 + b'"}',
    "many keys": ("{" + ",".join(f'"k{i}": {i}' for i in range(100_000)) + "}").encode(),
    "long garbage line csv": b"t,x,y,z,qx,qy,qz,qw\n" + b"1," * 1_000_000,
    "zeros": b"\x00" * 100_000,
    "random binary": np.random.default_rng(3).integers(0, 256, 100_000, dtype=np.uint8).tobytes(),
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_corpus_on_disk(tmp_path, name):
    data = HOSTILE[name]
    path = tmp_path / ("f.csv" if "csv" in name else "f.motion.json")
    path.write_bytes(data)
    loaders = (mf.load_operator_file, mf.import_csv) if "csv" in name else (mf.load_program, mf.load_operator_file)
    for loader in loaders:
        try:
            program = loader(path)
        except MotionFileError as exc:
            assert str(path) in str(exc) and "internal error" not in str(exc), str(exc)
        else:  # only a mangling that leaves a valid file may load
            assert name in ("lone surrogate escape",) or name.startswith("unicode line"), name
            mf.validate_program(program)
    assert path.read_bytes() == data


def test_duplicated_keys_refused_at_every_level(tmp_path):
    for level in ("top", "samples", "meta"):
        with pytest.raises(MotionFileError, match="duplicated key"):
            mf.parse_program_bytes(_dup_everywhere(level))


def test_huge_file_memory_stays_bounded(tmp_path):
    """Over the limit: refused before reading. Under it: a 4 MB hostile file is refused in bounded memory."""
    huge = tmp_path / "huge.motion.json"
    with open(huge, "wb") as fh:
        fh.truncate(10 * mf.MAX_FILE_BYTES)  # 2 GB, sparse
    tracemalloc.start()
    for loader in (mf.load_program, mf.load_operator_file, mf.import_csv):
        with pytest.raises(MotionFileError, match="too large"):
            loader(huge)
    assert tracemalloc.get_traced_memory()[1] < 1_000_000
    tracemalloc.stop()
    big = tmp_path / "big.csv"
    big.write_bytes(b"t,x,y,z,qx,qy,qz,qw\n" + b"0.5," * 1_000_000 + b"\n")
    tracemalloc.start()
    with pytest.raises(MotionFileError):
        mf.load_operator_file(big)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 5 * big.stat().st_size  # a small multiple of the (limited) file size
