"""ROS 2 interop without ROS: the played-back joint trajectory and the tool poses as a ROS 2 bag
(``rosbags``), as JointTrajectory YAML and as a joint CSV; and a program read back from a bag.

Joints are the URDF's (``urdf --out``): ``joint1 … joint5`` with q = [θ1, θ2, θ3 − θ2, θ4, θ5]
(``trainer.engine.sim.theta_to_q``; rates and accelerations map the same way), rad, rad/s,
rad/s². Times: ``time_from_start`` and the bag's stamps are whole nanoseconds.

Topics written by :func:`write_bag`:

* ``/tr400/joint_trajectory`` — one ``trajectory_msgs/msg/JointTrajectory``: the retimed plan
  sampled at the program's rate (positions, velocities, accelerations, ``time_from_start``);
* ``/tr400/tool_poses`` — ``geometry_msgs/msg/PoseStamped`` per sample of the program (its poses
  C in frame ``tr400_base``, stamped with the sample time): reading this topic back gives the
  program's positions and quaternions bit for bit (:func:`read_program`);
* ``/tr400/planned_tool_poses`` — ``PoseStamped`` of the planned tool tip along the trajectory;
* ``/tr400/sample_times`` — ``std_msgs/msg/Float64MultiArray``: the program's sample times as
  float64 (stamps are whole ns; these make the round trip exact to the float).
"""
from __future__ import annotations

import numpy as np

from trainer.errors import ExchangeFileError
from trainer.exchange.cdr_batch import BASE_FRAME, ns as _ns

JOINT_NAMES = ("joint1", "joint2", "joint3", "joint4", "joint5")
FRAME_ID = BASE_FRAME
TRAJECTORY_TOPIC = "/tr400/joint_trajectory"
POSES_TOPIC = "/tr400/tool_poses"
PLANNED_POSES_TOPIC = "/tr400/planned_tool_poses"
TIMES_TOPIC = "/tr400/sample_times"
TIMES_TYPE = "std_msgs/msg/Float64MultiArray"
JT_TYPE = "trajectory_msgs/msg/JointTrajectory"
POSE_TYPE = "geometry_msgs/msg/PoseStamped"


def sample_plan(plan, rate_hz: float) -> dict:
    """The retimed plan at ``rate_hz`` (and its end): t (n,) s, q, q̇, q̈ (n, 5) in URDF joints,
    and the planned tool-tip poses (n, 4, 4) in the base frame."""
    from robot_models import tr400
    from trainer.engine.sim import Q_OF_THETA

    T = plan.duration
    t = np.arange(0.0, T, 1.0 / rate_hz)
    if len(t) == 0 or t[-1] < T:
        t = np.append(t, T)
    th, dth, ddth = (np.asarray(a, dtype=float) for a in plan.trajectory.sample(t))
    W = plan.frames.sensor_offset
    poses = np.array([tr400.sensor_pose(x, plan.limits.arm) @ W for x in th])
    return {"t": t, "q": th @ Q_OF_THETA.T, "dq": dth @ Q_OF_THETA.T, "ddq": ddth @ Q_OF_THETA.T, "poses": poses}


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def _time(ts, t):
    ns = _ns(t)
    return ts.types["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _header(ts, t):
    return ts.types["std_msgs/msg/Header"](stamp=_time(ts, t), frame_id=FRAME_ID)


def joint_trajectory_msg(ts, traj: dict):
    Point = ts.types["trajectory_msgs/msg/JointTrajectoryPoint"]
    Duration = ts.types["builtin_interfaces/msg/Duration"]
    pts = []
    for t, q, dq, ddq in zip(traj["t"], traj["q"], traj["dq"], traj["ddq"]):
        ns = _ns(t)
        pts.append(Point(positions=np.array(q, dtype=np.float64), velocities=np.array(dq, dtype=np.float64),
                         accelerations=np.array(ddq, dtype=np.float64), effort=np.zeros(0, dtype=np.float64),
                         time_from_start=Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)))
    return ts.types[JT_TYPE](header=_header(ts, 0.0), joint_names=list(JOINT_NAMES), points=pts)


def _pose_msg(ts, t, position, quat):
    T = ts.types
    p = T["geometry_msgs/msg/Point"](x=float(position[0]), y=float(position[1]), z=float(position[2]))
    q = T["geometry_msgs/msg/Quaternion"](x=float(quat[0]), y=float(quat[1]), z=float(quat[2]), w=float(quat[3]))
    return T[POSE_TYPE](header=_header(ts, t), pose=T["geometry_msgs/msg/Pose"](position=p, orientation=q))


def write_bag(path, program, traj: dict) -> None:
    """A ROS 2 bag (folder ``path``, sqlite3, as ``ros2 bag record`` writes) with the topics above."""
    import os

    from rosbags.rosbag2 import Writer
    from scipy.spatial.transform import Rotation

    ts = _typestore()
    if os.path.exists(path):
        import shutil

        shutil.rmtree(path)  # the caller checked --force; rosbags refuses an existing folder
    with Writer(path, version=8) as w:
        cj = w.add_connection(TRAJECTORY_TOPIC, JT_TYPE, typestore=ts)
        cp = w.add_connection(POSES_TOPIC, POSE_TYPE, typestore=ts)
        cq = w.add_connection(PLANNED_POSES_TOPIC, POSE_TYPE, typestore=ts)
        ct = w.add_connection(TIMES_TOPIC, TIMES_TYPE, typestore=ts)
        layout = ts.types["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
        w.write(ct, 0, ts.serialize_cdr(ts.types[TIMES_TYPE](layout=layout, data=np.asarray(program.t, dtype=np.float64)),
                                        TIMES_TYPE))
        w.write(cj, 0, ts.serialize_cdr(joint_trajectory_msg(ts, traj), JT_TYPE))
        for t, p, q in zip(program.t.tolist(), program.position, program.quaternion):
            w.write(cp, _ns(t), ts.serialize_cdr(_pose_msg(ts, t, p, q), POSE_TYPE))
        qp = Rotation.from_matrix(traj["poses"][:, :3, :3]).as_quat()
        for t, H, q in zip(traj["t"].tolist(), traj["poses"], qp):
            w.write(cq, _ns(t), ts.serialize_cdr(_pose_msg(ts, t, H[:3, 3], q), POSE_TYPE))


def _open_reader(path):
    from rosbags.rosbag2 import Reader

    try:
        r = Reader(path)
        r.open()
    except Exception as exc:
        raise ExchangeFileError(f"{path}: not a readable ROS 2 bag ({type(exc).__name__}: {exc})") from None
    return r


def bag_topics(path) -> dict:
    """{topic: (message type, message count)} of a bag."""
    r = _open_reader(path)
    try:
        return {c.topic: (c.msgtype, c.msgcount) for c in r.connections}
    finally:
        r.close()


def read_joint_trajectory(path, topic: str = TRAJECTORY_TOPIC) -> dict:
    """The first JointTrajectory on ``topic``: joint names, t (s), q, q̇, q̈ (n, 5)."""
    ts = _typestore()
    r = _open_reader(path)
    try:
        conns = [c for c in r.connections if c.topic == topic]
        _check_topic(path, topic, conns, JT_TYPE, r)
        for conn, _, raw in r.messages(connections=conns):
            m = ts.deserialize_cdr(raw, conn.msgtype)
            pts = m.points
            if not pts:
                raise ExchangeFileError(f"{path}: topic {topic}: the JointTrajectory has no points")
            return {"joint_names": list(m.joint_names),
                    "t": np.array([(p.time_from_start.sec * 1_000_000_000 + p.time_from_start.nanosec) / 1e9
                                   for p in pts]),
                    "q": np.array([p.positions for p in pts], dtype=float),
                    "dq": np.array([p.velocities for p in pts], dtype=float),
                    "ddq": np.array([p.accelerations for p in pts], dtype=float)}
    finally:
        r.close()
    raise ExchangeFileError(f"{path}: topic {topic} has no messages")


def _check_topic(path, topic, conns, want, reader) -> None:
    if not conns:
        have = ", ".join(f"{c.topic} ({c.msgtype})" for c in reader.connections) or "none"
        raise ExchangeFileError(f"{path}: no topic {topic} (topics: {have})")
    if conns[0].msgtype != want:
        raise ExchangeFileError(f"{path}: topic {topic} is {conns[0].msgtype}, expected {want}")


def read_program(path, topic: str | None = None):
    """A :class:`MotionProgram` from a bag topic: ``PoseStamped`` (the poses as recorded, frame
    ``tr400_base``) or ``JointTrajectory`` (the URDF joints; poses by the model's forward
    kinematics, the tool at the sensor frame M). ``topic`` default: the tool poses if present,
    else the joint trajectory."""
    from trainer.files.program import MotionProgram

    topics = bag_topics(path)
    if topic is None:
        topic = POSES_TOPIC if POSES_TOPIC in topics else TRAJECTORY_TOPIC
    if topic not in topics:
        have = ", ".join(f"{k} ({v[0]})" for k, v in topics.items()) or "none"
        raise ExchangeFileError(f"{path}: no topic {topic} (topics: {have})")
    msgtype = topics[topic][0]
    if msgtype == JT_TYPE:
        return _program_from_trajectory(read_joint_trajectory(path, topic), path, topic)
    if msgtype != POSE_TYPE:
        raise ExchangeFileError(f"{path}: topic {topic} is {msgtype}; import reads {POSE_TYPE} or {JT_TYPE}")
    ts = _typestore()
    r = _open_reader(path)
    t, pos, quat = [], [], []
    try:
        conns = [c for c in r.connections if c.topic == topic]
        for i, (conn, _, raw) in enumerate(r.messages(connections=conns)):
            m = ts.deserialize_cdr(raw, conn.msgtype)
            if m.header.frame_id not in (FRAME_ID, ""):
                raise ExchangeFileError(f"{path}: topic {topic} message {i}: frame_id {m.header.frame_id!r}, "
                                        f"expected {FRAME_ID!r}")
            t.append((m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec) / 1e9)
            p, q = m.pose.position, m.pose.orientation
            pos.append([p.x, p.y, p.z])
            quat.append([q.x, q.y, q.z, q.w])
        exact = _exact_times(ts, r, t) if topic == POSES_TOPIC else None
    finally:
        r.close()
    if exact is not None:
        t = exact
    if len(t) < 2:
        raise ExchangeFileError(f"{path}: topic {topic} has {len(t)} poses; a program needs at least 2")
    t = np.array(t)
    if not np.all(np.diff(t) > 0):
        k = int(np.argmin(np.diff(t))) + 1
        raise ExchangeFileError(f"{path}: topic {topic} message {k}: stamps not strictly increasing")
    quat = np.array(quat)
    n = np.linalg.norm(quat, axis=1)
    if not np.all(np.abs(n - 1.0) < 1e-6):
        k = int(np.argmax(np.abs(n - 1.0)))
        raise ExchangeFileError(f"{path}: topic {topic} message {k}: quaternion not of unit length ({n[k]:.6g})")
    rate = 1.0 / float(np.median(np.diff(t)))
    return MotionProgram(t=t, position=np.array(pos), quaternion=quat, mode="assisted", sample_rate_hz=rate,
                         meta={"imported_from": str(path), "topic": topic})


def _exact_times(ts, reader, t_ns: list):
    """The float64 sample times of :data:`TIMES_TOPIC` if the bag has them and they round to the
    poses' stamps (a bag edited elsewhere keeps its stamps), else None."""
    conns = [c for c in reader.connections if c.topic == TIMES_TOPIC and c.msgtype == TIMES_TYPE]
    for conn, _, raw in reader.messages(connections=conns):
        exact = np.asarray(ts.deserialize_cdr(raw, conn.msgtype).data, dtype=float)
        if len(exact) == len(t_ns) and all(_ns(a) == _ns(b) for a, b in zip(exact, t_ns)):
            return exact.tolist()
    return None


def _program_from_trajectory(jt: dict, path, topic):
    from robot_models import tr400
    from trainer.engine.sim import q_to_theta
    from trainer.files.program import MotionProgram

    if jt["q"].ndim != 2 or jt["q"].shape[1] != 5:
        raise ExchangeFileError(f"{path}: topic {topic}: positions must have 5 joints "
                                f"({', '.join(JOINT_NAMES)}), got shape {jt['q'].shape}")
    if list(jt["joint_names"]) not in (list(JOINT_NAMES), []):
        raise ExchangeFileError(f"{path}: topic {topic}: joint_names {jt['joint_names']}, expected {list(JOINT_NAMES)}")
    th = np.array([q_to_theta(q) for q in jt["q"]])
    M = tr400.sensor_mount()
    poses = np.array([tr400.sensor_pose(x) for x in th])
    t = jt["t"]
    if len(t) < 2 or not np.all(np.diff(t) > 0):
        raise ExchangeFileError(f"{path}: topic {topic}: time_from_start must increase over at least 2 points")
    rate = 1.0 / float(np.median(np.diff(t)))
    return MotionProgram.from_poses(t, poses, joints=th, mode="assisted", sample_rate_hz=rate, tool=M,
                                    sensor_mount=M, meta={"imported_from": str(path), "topic": topic})


def trajectory_yaml(traj: dict) -> str:
    """The JointTrajectory as YAML, in the layout ``ros2 topic echo`` prints (floats as repr: exact)."""
    lines = ["header:", "  stamp:", "    sec: 0", "    nanosec: 0", f"  frame_id: {FRAME_ID}", "joint_names:"]
    lines += [f"- {n}" for n in JOINT_NAMES]
    lines.append("points:")

    def seq(v):
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"

    for t, q, dq, ddq in zip(traj["t"], traj["q"], traj["dq"], traj["ddq"]):
        ns = _ns(t)
        lines += [f"- positions: {seq(q)}", f"  velocities: {seq(dq)}", f"  accelerations: {seq(ddq)}",
                  "  effort: []", "  time_from_start:", f"    sec: {ns // 1_000_000_000}",
                  f"    nanosec: {ns % 1_000_000_000}"]
    return "\n".join(lines) + "\n"


def joints_csv(traj: dict) -> str:
    """t_s, joint1..5 (rad), joint1_vel..5 (rad/s), joint1_acc..5 (rad/s²) — one row per point."""
    head = ["t_s", *JOINT_NAMES, *(f"{n}_vel" for n in JOINT_NAMES), *(f"{n}_acc" for n in JOINT_NAMES)]
    rows = [",".join(head)]
    for t, q, dq, ddq in zip(traj["t"], traj["q"], traj["dq"], traj["ddq"]):
        rows.append(",".join(repr(float(x)) for x in (t, *q, *dq, *ddq)))
    return "\n".join(rows) + "\n"
