"""A run written as MCAP (record --mcap) reads back with mcap's own reader: the channels, one
telemetry message per row with the row's values, poses at the recording rate."""
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

from trainer.config import make_config
from trainer.engine.telemetry import N_COLUMNS
from trainer.exchange.mcap_log import JSON_SCHEMAS, TELEMETRY_FIELDS, TOPICS, McapRunLog
from trainer.record.operators import make_operator
from trainer.record.run import record_run
from trainer.cli import main


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    path = tmp_path_factory.mktemp("mcap") / "run.mcap"
    log = McapRunLog(path, batch_rows=256)
    # a run long enough for the writer's in-loop batches (its lag and batch here are 200 + 256 rows)
    res = record_run(make_config(), make_operator("circle"), duration=3.0, observers=[log])
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        msgs = {}
        for schema, channel, message in reader.iter_messages():
            msgs.setdefault(channel.topic, []).append((schema, channel, message))
    return res, summary, msgs, path


def test_record_mcap_has_the_channels_and_one_telemetry_message_per_row(recorded):
    res, summary, msgs, _ = recorded
    topics = {c.topic for c in summary.channels.values()}
    assert len(topics) >= 8
    assert {"/telemetry", "/tf", "/tf_static", "/program/path", "/log", "/safety", "/report",
            "/robot_description"} <= topics
    assert len(msgs["/telemetry"]) == res.telemetry.total_rows
    assert summary.statistics.channel_message_counts[
        next(k for k, c in summary.channels.items() if c.topic == "/telemetry")] == res.telemetry.total_rows


def test_telemetry_messages_carry_the_rows_exactly(recorded):
    res, _, msgs, _ = recorded
    snap = res.telemetry.snapshot()
    assert snap.total_rows == len(snap.data)  # the ring kept every row of this short run
    decoded = np.array([np.frombuffer(m.data[4:], dtype="<f8") for _, _, m in msgs["/telemetry"]])
    schema = msgs["/telemetry"][0][0]
    assert schema.encoding == "ros2msg" and schema.data.decode().split("\n")[0] == "float64 t_s"
    assert decoded.shape == (len(snap.data), len(TELEMETRY_FIELDS))
    np.testing.assert_array_equal(decoded[:, :N_COLUMNS], snap.data)
    pa, pb = snap.block("pa", 5), snap.block("pb", 5)
    np.testing.assert_array_equal(decoded[:, N_COLUMNS:], pa - pb)
    times = [m.log_time for _, _, m in msgs["/telemetry"]]
    assert times == [int(round(t * 1e9)) for t in snap["t"]]


def test_poses_come_at_the_recording_rate_and_match_the_program(recorded):
    res, _, msgs, _ = recorded
    ts = get_typestore(Stores.ROS2_HUMBLE)
    schema = msgs["/tf"][0][0]
    assert (schema.name, schema.encoding) == ("tf2_msgs/msg/TFMessage", "ros2msg")
    tf = [ts.deserialize_cdr(m.data, "tf2_msgs/msg/TFMessage") for _, _, m in msgs["/tf"]]
    assert len(tf) == len(res.program)
    dt = np.diff([m.log_time for _, _, m in msgs["/tf"]]) * 1e-9
    assert np.allclose(dt, 1.0 / res.program.sample_rate_hz, atol=1.5e-3)
    children = [[x.child_frame_id for x in m.transforms] for m in tf]
    assert sum(c == ["tool", "sensor", "marker"] for c in children) >= len(tf) - 2
    assert {x.header.frame_id for m in tf for x in m.transforms} == {"tr400_base"}
    k = len(tf) // 2
    tool = tf[k].transforms[0].transform
    assert [tool.translation.x, tool.translation.y, tool.translation.z] == res.program.position[k].tolist()
    q = np.array([tool.rotation.x, tool.rotation.y, tool.rotation.z, tool.rotation.w])
    assert abs(abs(q @ res.program.quaternion[k]) - 1.0) < 1e-12
    # the sensor at that sample is where the marker is held, within the tracking deviation
    sensor, marker = tf[k].transforms[1].transform.translation, tf[k].transforms[2].transform.translation
    assert np.hypot(sensor.x - marker.x, sensor.y - marker.y) < 0.05
    path = ts.deserialize_cdr(msgs["/program/path"][0][2].data, "geometry_msgs/msg/PoseArray")
    assert len(path.poses) == len(res.program)
    assert path.poses[k].position.z == res.program.position[k][2]


def test_mcap_info_lists_channels_and_refuses_to_overwrite(recorded, tmp_path, capsys):
    _, summary, msgs, path = recorded
    assert main(["mcap-info", "--json", str(path)]) == 0
    listed = {c["topic"]: c["messages"] for c in json.loads(capsys.readouterr().out)}
    assert listed == {t: len(m) for t, m in msgs.items()}
    out = tmp_path / "r.mcap"
    out.write_bytes(b"keep")
    assert main(["record", "--operator", "hold", "--duration", "0.1", "--mcap", str(out)]) == 2
    assert out.read_bytes() == b"keep"
    assert "--mcap" in capsys.readouterr().err
    assert main(["mcap-info", str(out)]) == 2
    assert "not a readable MCAP" in capsys.readouterr().err


def _read(path):
    with open(path, "rb") as fh:
        out = {}
        for schema, channel, message in make_reader(fh).iter_messages():
            out.setdefault(channel.topic, []).append(message)
    return out


def test_a_protective_stop_is_logged_with_its_reason(tmp_path):
    from trainer.engine.faults import parse_fault

    path = tmp_path / "stop.mcap"
    res = record_run(make_config(), make_operator("circle"), duration=1.0, faults=[parse_fault("supply-loss@0.2")],
                     observers=[McapRunLog(path)])
    assert res.stop is not None
    msgs = _read(path)
    states = [json.loads(m.data) for m in msgs["/safety"]]
    assert [s["state"] for s in states] == ["running", "protective-stop"]
    assert states[1]["reason"] == res.stop.reason
    errors = [json.loads(m.data) for m in msgs["/log"] if json.loads(m.data)["level"] == 4]
    assert len(errors) == 1 and res.stop.reason in errors[0]["message"]
    assert msgs["/safety"][1].log_time == int(round(res.stop.time_s * 1e9))


def test_playback_mcap_has_the_desired_and_executed_paths(tmp_path):
    from trainer.playback import plan_playback
    from trainer.playback.run import playback_run
    from trainer.playback.synthetic import zigzag_program

    plan = plan_playback(zigzag_program(duration=1.0))
    path = tmp_path / "pb.mcap"
    # batches of 32 rows: the writer encodes rows in the loop, 200 rows behind it (their path error comes later)
    res = playback_run(make_config(), plan, observers=[McapRunLog(path, program_path=plan.desired_poses, batch_rows=32)])
    msgs = _read(path)
    ts = get_typestore(Stores.ROS2_HUMBLE)
    desired = ts.deserialize_cdr(msgs["/program/path"][0].data, "geometry_msgs/msg/PoseArray")
    executed = ts.deserialize_cdr(msgs["/executed/path"][0].data, "geometry_msgs/msg/PoseArray")
    assert len(desired.poses) == len(plan.desired_poses) and len(executed.poses) == len(res.program)
    assert desired.poses[-1].position.z == plan.desired_poses[-1, 2, 3]
    assert len(msgs["/telemetry"]) == res.telemetry.total_rows
    # the path error measured for a row after it was committed is in the file as the ring has it
    decoded = np.array([np.frombuffer(m.data[4:], dtype="<f8") for m in msgs["/telemetry"]])
    snap = res.telemetry.snapshot()
    assert snap.total_rows == len(snap.data) and np.any(snap["path_err"] > 0)
    np.testing.assert_array_equal(decoded[:, :N_COLUMNS], snap.data)
    tf = [ts.deserialize_cdr(m.data, "tf2_msgs/msg/TFMessage") for m in msgs["/tf"]]
    assert {tuple(x.child_frame_id for x in m.transforms) for m in tf} <= {("tool",), ("tool", "sensor")}


def test_log_messages_are_valid_foxglove_logs(recorded):
    import jsonschema

    _, _, msgs, _ = recorded
    schema = json.loads(msgs["/log"][0][0].data)
    assert schema == JSON_SCHEMAS["foxglove.Log"]
    jsonschema.Draft202012Validator.check_schema(schema)
    for _, _, m in msgs["/log"]:
        jsonschema.validate(json.loads(m.data), schema)
    with pytest.raises(jsonschema.ValidationError):  # the schema does refuse what Foxglove would not show
        jsonschema.validate({"timestamp": {"sec": 0, "nsec": 0}, "level": 7, "message": "", "name": "", "file": "",
                             "line": 0}, schema)


def test_the_foxglove_layout_names_only_channels_and_fields_the_file_has():
    layout = json.loads((Path(__file__).parents[1] / "docs" / "foxglove_layout.json").read_text())
    paths = [p["value"] for panel in layout["configById"].values() for p in panel.get("paths", [])]
    topics = [panel[k] for panel in layout["configById"].values() for k in ("topicToRender", "topicPath") if k in panel]
    topics += [t for panel in layout["configById"].values() for t in panel.get("topics", {})]
    assert paths and all(p.split(".", 1)[0] == "/telemetry" and p.split(".", 1)[1] in TELEMETRY_FIELDS for p in paths)
    assert topics and set(topics) <= set(TOPICS)


_FOXGLOVE = Path(__file__).parent / "foxglove"


def _read_as_foxglove(path, picks: str) -> dict:
    """The file as Foxglove's own libraries read it (tests/foxglove/check_mcap.js)."""
    if shutil.which("node") is None or not (_FOXGLOVE / "node_modules" / "@mcap" / "core").is_dir():
        pytest.skip("Foxglove's readers are not installed (npm ci --prefix tests/foxglove)")
    out = subprocess.run(["node", str(_FOXGLOVE / "check_mcap.js"), str(path), picks], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_foxglove_reads_the_file_with_its_own_libraries(recorded):
    """@mcap/core's indexed reader (Foxglove's), @foxglove/rosmsg2-serialization for the CDR,
    the official foxglove.Log schema from @foxglove/schemas."""
    import jsonschema

    res, _, msgs, path = recorded
    k = len(msgs["/telemetry"]) // 2
    fox = _read_as_foxglove(path, f"0,{k},-1")
    topics = fox["topics"]
    assert {t: v["count"] for t, v in topics.items()} == {t: len(m) for t, m in msgs.items()}
    assert all(v["in_order"] for v in topics.values())
    assert {t: (v["schema"], v["message_encoding"]) for t, v in topics.items()} == \
        {t: (m[0][0].name, m[0][1].message_encoding) for t, m in msgs.items()}
    snap = res.telemetry.snapshot()
    picked = topics["/telemetry"]["messages"]
    assert [m["index"] for m in picked] == [0, k, len(snap.data) - 1]
    for m in picked:
        assert list(m["decoded"]) == TELEMETRY_FIELDS
        assert [m["decoded"][f] for f in TELEMETRY_FIELDS[:N_COLUMNS]] == snap.data[m["index"]].tolist()
        assert int(m["log_time_ns"]) == int(round(snap.data[m["index"], 0] * 1e9))
    last = topics["/tf"]["messages"][-1]
    assert last["index"] == len(res.program) - 1
    tool = last["decoded"]["transforms"][0]
    assert tool["child_frame_id"] == "tool" and tool["header"]["frame_id"] == "tr400_base"
    assert [tool["transform"]["translation"][a] for a in "xyz"] == res.program.position[-1].tolist()
    path_msg = topics["/program/path"]["messages"][0]["decoded"]
    assert len(path_msg["poses"]) == len(res.program)
    log = fox["official_schemas"]["foxglove.Log"]
    assert log["in_file"] == log["official"]
    for m in topics["/log"]["messages"]:
        jsonschema.validate(m["decoded"], log["official"])


def test_the_file_appears_only_when_the_run_is_written_and_an_abandoned_one_leaves_nothing(tmp_path):
    import gc

    from trainer.record.run import build_record_session

    path = tmp_path / "run.mcap"
    for finished in (True, False):
        s = build_record_session(make_config(), make_operator("circle"))
        log = McapRunLog(path)
        log.attach(s)
        try:
            s.run(0.5)
            # while the run goes on the file is being written beside its name, not at it
            assert not path.exists() and len(list(tmp_path.glob(".run.mcap.tr400-*.tmp"))) == 1
            if finished:
                log.finish(s.result())
        finally:
            s.close()
        if finished:
            assert [p.name for p in tmp_path.iterdir()] == ["run.mcap"]
            assert len(_read(path)["/telemetry"]) == s.telemetry.total_rows
            path.unlink()
    del log, s  # the run given up: its session and its log dropped
    gc.collect()
    assert list(tmp_path.iterdir()) == []
