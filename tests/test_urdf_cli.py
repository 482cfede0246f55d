"""``urdf --out`` writes a URDF that PyBullet loads with the kinematics of robot_models.tr400.

The file's joint chain, read back in double precision, gives the model's forward kinematics to
1e-9 m; PyBullet (the PyPI build computes link frames in single precision) to 1e-6.
"""
import numpy as np
import pybullet as pb
import pytest

from robot_models import tr400
from trainer.cli import main
from trainer.engine.scene import parse_joints, urdf_link_poses
from trainer.engine.sim import LINK_FRAME5, LINK_SENSOR, theta_to_q


def test_urdf_file_loads_in_pybullet_and_its_forward_kinematics_match_the_model(tmp_path, capsys):
    out, scene = tmp_path / "tr400.urdf", tmp_path / "scene.urdf"
    assert main(["urdf", "--out", str(out), "--scene", str(scene)]) == 0
    c = pb.connect(pb.DIRECT)
    try:
        robot = pb.loadURDF(str(out), [0, 0, 0], [0, 0, 0, 1], useFixedBase=True, physicsClientId=c)
        assert pb.getNumJoints(robot, physicsClientId=c) == 6
        assert pb.loadURDF(str(scene), physicsClientId=c) >= 0
        rng = np.random.default_rng(22)
        p = tr400.TR400Params()
        joints = parse_joints(out.read_text())
        worst_file = worst_pb = 0.0
        for _ in range(50):
            theta = rng.uniform(p.theta_min, p.theta_max)
            q = theta_to_q(theta)
            for j, qj in enumerate(q):
                pb.resetJointState(robot, j, float(qj), physicsClientId=c)
            from_file = urdf_link_poses(joints, q)
            for link, want in ((LINK_SENSOR, tr400.sensor_pose(theta)), (LINK_FRAME5, tr400.wrist_pose(theta))):
                pos, quat = pb.getLinkState(robot, link, computeForwardKinematics=True, physicsClientId=c)[4:6]
                R = np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)
                worst_pb = max(worst_pb, float(np.max(np.abs(np.array(pos) - want[:3, 3]))))
                np.testing.assert_allclose(R, want[:3, :3], atol=1e-6)
                H = from_file[link]
                worst_file = max(worst_file, float(np.max(np.abs(H[:3, 3] - want[:3, 3]))))
                np.testing.assert_allclose(H[:3, :3], want[:3, :3], atol=1e-12)
        assert worst_file < 1e-9
        assert worst_pb < 1e-6
    finally:
        pb.disconnect(c)


def test_urdf_refuses_to_overwrite_without_force(tmp_path, capsys):
    out = tmp_path / "tr400.urdf"
    out.write_text("mine")
    assert main(["urdf", "--out", str(out)]) == 2
    assert out.read_text() == "mine" and "--force" in capsys.readouterr().err
    assert main(["urdf", "--out", str(out), "--force"]) == 0
    assert out.read_text().startswith("<")


def test_version_flag_prints_the_package_version(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"tr400 {version('tr400-trainer')}"
