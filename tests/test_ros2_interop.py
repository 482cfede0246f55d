"""ROS 2 interop: a program → bag → program round trip is exact, and the bag's JointTrajectory
reads back by rosbags as the retimed plan's trajectory."""
import shutil

import numpy as np
import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from trainer.cli import main
from trainer.exchange import ros2
from trainer.files.motion_file import load_program, save_program
from trainer.playback import plan_playback
from trainer.playback.synthetic import zigzag_program


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    d = tmp_path_factory.mktemp("ros2")
    prog = zigzag_program(duration=2.0)
    src = d / "p.motion.json"
    save_program(prog, src)
    prog = load_program(src)
    assert main(["export", str(src), "--format", "ros2-bag", "--out", str(d / "bag")]) == 0
    return d, prog


def test_program_to_bag_to_program_is_exact(exported, capsys):
    d, prog = exported
    assert main(["import", str(d / "bag"), "--out", str(d / "back.motion.json")]) == 0
    back = load_program(d / "back.motion.json")
    np.testing.assert_array_equal(back.position, prog.position)
    np.testing.assert_array_equal(back.quaternion, prog.quaternion)
    np.testing.assert_array_equal(back.t, prog.t)


def test_bag_joint_trajectory_reads_back_as_the_retimed_plan(exported):
    d, prog = exported
    plan = plan_playback(prog)
    want = ros2.sample_plan(plan, prog.sample_rate_hz)
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(d / "bag") as r:
        conns = [c for c in r.connections if c.topic == ros2.TRAJECTORY_TOPIC]
        assert conns and conns[0].msgtype == "trajectory_msgs/msg/JointTrajectory"
        (conn, _, raw), = list(r.messages(connections=conns))
        m = ts.deserialize_cdr(raw, conn.msgtype)
    assert list(m.joint_names) == list(ros2.JOINT_NAMES)
    np.testing.assert_array_equal(np.array([p.positions for p in m.points]), want["q"])
    np.testing.assert_array_equal(np.array([p.velocities for p in m.points]), want["dq"])
    np.testing.assert_array_equal(np.array([p.accelerations for p in m.points]), want["ddq"])
    t = np.array([p.time_from_start.sec * 1_000_000_000 + p.time_from_start.nanosec for p in m.points])
    np.testing.assert_array_equal(t, np.round(want["t"] * 1e9).astype(np.int64))
    assert want["t"][-1] == pytest.approx(plan.duration)
    # the URDF joints: joint3 = θ3 − θ2 of the plan
    th = np.asarray(plan.trajectory.sample(want["t"])[0])
    np.testing.assert_allclose(want["q"][:, 2], th[:, 2] - th[:, 1], atol=1e-15)


def test_import_of_the_joint_trajectory_and_bad_topics(exported, capsys):
    d, prog = exported
    out = d / "jt.motion.json"
    assert main(["import", str(d / "bag"), "--topic", ros2.TRAJECTORY_TOPIC, "--out", str(out)]) == 0
    jt = load_program(out)
    assert jt.joints.shape == (len(jt), 5)
    capsys.readouterr()
    assert main(["import", str(d / "bag"), "--topic", "/nope", "--out", str(d / "x.motion.json")]) == 2
    assert "no topic /nope" in capsys.readouterr().err
    assert main(["import", str(d / "bag"), "--out", str(out)]) == 2  # exists
    assert main(["import", str(d / "p.motion.json"), "--out", str(d / "y.motion.json")]) == 2
    assert "not a readable ROS 2 bag" in capsys.readouterr().err


def test_export_of_a_program_with_a_trigger_takes_playbacks_default_timing(tmp_path):
    prog = zigzag_program(duration=2.0)
    prog.spray = (np.arange(len(prog)) % 40 < 20).astype(float)  # the gun on and off along the path
    src = tmp_path / "p.motion.json"
    save_program(prog, src)
    prog = load_program(src)
    out = tmp_path / "j.csv"
    assert main(["export", str(src), "--format", "csv-joints", "--out", str(out)]) == 0
    plan = plan_playback(prog)  # as playback plans it: process timing for a program with a trigger
    assert plan.figures["timing"] == "process"
    assert out.read_text() == ros2.joints_csv(ros2.sample_plan(plan, prog.sample_rate_hz))
    slow = tmp_path / "slow.csv"  # --timing scaled takes its --time-factor, as playback does
    assert main(["export", str(src), "--format", "csv-joints", "--timing", "scaled", "--time-factor", "2",
                 "--out", str(slow)]) == 0
    plan = plan_playback(prog, timing="scaled", time_factor=2.0)
    assert plan.duration > 1.9 * prog.duration
    assert slow.read_text() == ros2.joints_csv(ros2.sample_plan(plan, prog.sample_rate_hz))


def test_export_to_a_bag_folder_replaces_only_a_bag_and_never_holds_its_input(exported, tmp_path, capsys):
    d, _ = exported
    src = d / "p.motion.json"
    note = tmp_path / "notes.txt"
    note.write_text("mine")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "a.txt").write_text("mine")
    cases = [([str(src), "--out", str(note)], "exists and is not a folder"),
             ([str(src), "--out", str(d / "bag")], "exists; not overwritten (use --force"),
             ([str(src), "--out", str(mine), "--force"], "not a ROS 2 bag; not replaced"),
             ([str(src), "--out", str(d), "--force"], "not a ROS 2 bag; not replaced")]
    for args, words in cases:
        assert main(["export", *args, "--format", "ros2-bag"]) == 2
        assert words in capsys.readouterr().err, args
    assert note.read_text() == "mine" and (mine / "a.txt").read_text() == "mine" and src.exists()
    bag = tmp_path / "bag"
    shutil.copytree(d / "bag", bag)
    shutil.copy(src, bag / "p.motion.json")  # a program kept in the bag it is exported over
    assert main(["export", str(bag / "p.motion.json"), "--out", str(bag), "--format", "ros2-bag", "--force"]) == 2
    assert "holds the input program" in capsys.readouterr().err and (bag / "p.motion.json").exists()
    inside = d / "bag" / "p.motion.json"
    assert main(["import", str(d / "bag"), "--out", str(inside)]) == 2
    assert "inside the input bag" in capsys.readouterr().err and not inside.exists()
