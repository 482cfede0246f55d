"""Playback planning: frames (round trip, flags), the fast IK against tr400, joint-path checks."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from robot_models import tr400
from trainer.errors import ConfigError, PlaybackError
from trainer.playback import ik
from trainer.playback.frames import ProgramFrames, frame_from_flag, pose_from_xyz_rpy, refer, tool_from_flag
from trainer.playback.joint_path import (UnplayableSamplesError, check_joint_path, compress_ranges,
                                         solve_joint_path, tool_error)
from trainer.playback.synthetic import zigzag_program

ARM = tr400.TR400Params()
angles = st.floats(-math.pi, math.pi)
offs = st.floats(-1.0, 1.0)


@settings(max_examples=40, deadline=None)
@given(offs, offs, offs, angles, angles, angles)
def test_frame_round_trip_is_identity(dx, dy, dz, rx, ry, rz):
    B = pose_from_xyz_rpy(dx, dy, dz, rx, ry, rz)
    C = zigzag_program(0.5, 20).poses()
    back = refer(refer(C, B), tr400.invert_pose(B))
    assert np.allclose(back, C, atol=1e-12)


def test_frame_flag_order_and_units():
    B = frame_from_flag("0.1,0.05,-0.1,0,10,0")
    assert np.allclose(B[:3, 3], [0.1, 0.05, -0.1])
    assert np.allclose(B[:3, :3], tr400.rot_y(math.radians(10)))
    # x first, then y, then z about the base axes: R = Rz·Ry·Rx
    B2 = frame_from_flag("0,0,0,90,90,0")
    assert np.allclose(B2[:3, :3], tr400.rot_y(math.pi / 2) @ tr400.rot_x(math.pi / 2))
    assert np.allclose(tool_from_flag("0,0,0.2")[:3, 3], [0, 0, 0.2])


@pytest.mark.parametrize("text", ["1,2,3", "a,0,0,0,0,0", "0,0,0,0,0,nan", "", "1,2,3,4,5,6,7"])
def test_frame_flag_bad_text(text):
    with pytest.raises(ConfigError):
        frame_from_flag(text)


def test_executed_path_maps_back_to_the_program():
    prog = zigzag_program(2.0, 40)
    fr = ProgramFrames.for_program(prog, frame=frame_from_flag("0.1,0.05,-0.1,0,10,0"),
                                   tool=tool_from_flag("0,0,0.1"), arm=ARM)
    P = fr.desired_tool_poses(prog.poses())
    jp = solve_joint_path(P, fr.wrist_to_tool, ARM)
    T = np.stack([tr400.wrist_pose(th, ARM) for th in jp.theta])
    C_back = fr.to_program(T)
    # position and tool axis of the marker (roll is free for a 5-joint arm)
    assert np.allclose(C_back[:, :3, 3], prog.position, atol=1e-8)
    assert np.allclose(C_back[:, :3, 2], prog.poses()[:, :3, 2], atol=1e-8)


def test_default_frames_make_the_sensor_follow_the_marker():
    prog = zigzag_program(1.0, 40)
    fr = ProgramFrames.for_program(prog, arm=ARM)
    jp = solve_joint_path(fr.desired_tool_poses(prog.poses()), fr.wrist_to_tool, ARM)
    S = np.stack([tr400.sensor_pose(th, ARM) for th in jp.theta])
    assert np.allclose(S[:, :3, 3], prog.position, atol=1e-8)
    assert np.allclose(S[:, :3, 2], [0, 0, 1], atol=1e-8)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-0.25, 0.25), min_size=5, max_size=5), st.floats(-0.1, 0.1), st.floats(0.0, 0.2))
def test_fast_ik_agrees_with_tr400(dtheta, tx, tz):
    """The plain-float and batched Newton give tr400.inverse_kinematics' answer (with an offset)."""
    th_true = tr400.home_theta(ARM) + np.asarray(dtheta)
    F = tool_from_flag(f"{tx},0,{tz}")
    fr = ProgramFrames(F=F)
    target = tr400.sensor_pose(th_true, ARM) @ fr.sensor_offset
    guess = th_true + 0.05
    ref = tr400.inverse_kinematics(target[:3, 3], target[:3, 2], guess, ARM, offset=fr.sensor_offset)
    s, ok, _ = ik.ScalarIK(fr.wrist_to_tool, ARM).solve(list(guess), tuple(target[:3, 3]), tuple(target[:3, 2]))
    b, conv, _ = ik.solve_batch(guess[None], target[None, :3, 3], target[None, :3, 2], fr.wrist_to_tool, ARM)
    assert ok and conv[0]
    assert np.allclose(s, ref, atol=1e-8) and np.allclose(b[0], ref, atol=1e-8)


def test_joint_path_is_continuous_and_exact():
    prog = zigzag_program(10.0, 80)
    fr = ProgramFrames.for_program(prog, arm=ARM)
    P = fr.desired_tool_poses(prog.poses())
    jp = solve_joint_path(P, fr.wrist_to_tool, ARM)
    dp, da = tool_error(jp.theta, P, fr.wrist_to_tool, ARM)
    assert dp.max() < 1e-9 and da.max() < 1e-9
    # continuity: the joint step per sample is bounded by the tool speed (0.3 m/s, 80 Hz)
    assert np.max(np.abs(np.diff(jp.theta, axis=0))) < 0.01
    # nearest branch: the same as sequential tr400 IK warm-started from the previous sample
    prev = tr400.home_theta(ARM)
    for k in range(0, len(P), 97):
        prev = tr400.inverse_kinematics(P[k, :3, 3], P[k, :3, 2], prev if k == 0 else jp.theta[k - 1], ARM,
                                        offset=fr.sensor_offset)
        assert np.allclose(prev, jp.theta[k], atol=1e-7)


def test_unreachable_samples_are_all_listed_before_anything_moves():
    prog = zigzag_program(10.0, 40)
    # shifted 0.9 m sideways: the strokes' far ends need θ2 beyond its limit
    frame = frame_from_flag("0.9,0,0,0,0,0")
    fr = ProgramFrames.for_program(prog, frame=frame, arm=ARM)
    with pytest.raises(UnplayableSamplesError) as exc:
        solve_joint_path(fr.desired_tool_poses(prog.poses()), fr.wrist_to_tool, ARM)
    err = exc.value
    assert isinstance(err, PlaybackError) and err.exit_code == 3
    assert 0 < len(err.samples) < len(prog)
    assert compress_ranges(err.samples).split(",")[0] in str(err)
    assert "θ" in str(err) and "limit" in str(err)
    # far out of reach: every sample, and why
    fr2 = ProgramFrames.for_program(prog, frame=frame_from_flag("0,0,1.5,0,0,0"), arm=ARM)
    with pytest.raises(UnplayableSamplesError) as exc2:
        solve_joint_path(fr2.desired_tool_poses(prog.poses()), fr2.wrist_to_tool, ARM)
    assert len(exc2.value.samples) == len(prog) and "out of reach" in str(exc2.value)


def test_singular_samples_are_refused():
    prog = zigzag_program(2.0, 40)
    fr = ProgramFrames.for_program(prog, arm=ARM)
    th = solve_joint_path(fr.desired_tool_poses(prog.poses()), fr.wrist_to_tool, ARM).theta
    th_bad = th.copy()
    th_bad[5:9, 4] = math.pi / 2 - 0.005   # |cos θ5| < SINGULAR_WRIST
    probs = check_joint_path(th_bad, np.ones(len(th), bool), ARM, 10.0)
    assert any("wrist singularity" in why and idx == [5, 6, 7, 8] for why, idx in probs)
    assert check_joint_path(th, np.ones(len(th), bool), ARM, 0.1) == []


def test_compress_ranges():
    assert compress_ranges([9, 1, 2, 3, 7, 7]) == "1–3, 7, 9"
