"""``urdf``: the TR400 arm as a URDF file (the one the simulation loads), and the scene.

The arm's file (``--out``) has the links turret … link5 and the sensor housing as a link on a
fixed joint (frame M, A1.20), in the dissertation's base frame (y up, z along the reach).
``--scene`` writes a second URDF: the paint panel (``trainer.engine.scene``) as a fixed body and
the tool marker as a floating body, both placed in the same base frame.
"""
from __future__ import annotations

from trainer.cli._options import add_common, check_args_outputs, config_from_args


def register(sub) -> None:
    p = sub.add_parser("urdf", help="write the TR400's URDF (for PyBullet, RViz, urdf_parser tools)")
    p.add_argument("--out", required=True, metavar="FILE", help="the arm's URDF, e.g. tr400.urdf")
    p.add_argument("--scene", default=None, metavar="FILE", help="also write the panel and the tool marker as a URDF")
    add_common(p, report=False)
    p.set_defaults(func=run)


def scene_urdf() -> str:
    """The paint panel (fixed, in the base frame) and the tool marker (a free body) as one URDF."""
    import re

    from robot_models.urdf import marker_urdf
    from trainer.engine.scene import PANEL_THICKNESS_M, PANEL_X_M, PANEL_Y_M, PANEL_Z_M

    sx, sy = PANEL_X_M[1] - PANEL_X_M[0], PANEL_Y_M[1] - PANEL_Y_M[0]
    cx, cy = 0.5 * (PANEL_X_M[0] + PANEL_X_M[1]), 0.5 * (PANEL_Y_M[0] + PANEL_Y_M[1])
    cz = PANEL_Z_M + 0.5 * PANEL_THICKNESS_M
    marker = marker_urdf()
    body = re.search(r"<robot[^>]*>(.*)</robot>", marker, re.S).group(1)
    first_link = re.search(r'<link name="([^"]+)"', body).group(1)
    return (
        '<?xml version="1.0"?>\n<robot name="tr400_scene">\n'
        '<material name="panel"><color rgba="0.85 0.85 0.80 1"/></material>\n'
        '<link name="tr400_base"/>\n'
        f'<link name="panel"><visual><origin xyz="{cx!r} {cy!r} {cz!r}" rpy="0 0 0"/>'
        f'<geometry><box size="{sx!r} {sy!r} {PANEL_THICKNESS_M!r}"/></geometry><material name="panel"/></visual>'
        f'<collision><origin xyz="{cx!r} {cy!r} {cz!r}" rpy="0 0 0"/>'
        f'<geometry><box size="{sx!r} {sy!r} {PANEL_THICKNESS_M!r}"/></geometry></collision></link>\n'
        '<joint name="panel_fixed" type="fixed"><parent link="tr400_base"/><child link="panel"/>'
        '<origin xyz="0 0 0" rpy="0 0 0"/></joint>\n'
        f'{body}\n'
        f'<joint name="marker_free" type="floating"><parent link="tr400_base"/><child link="{first_link}"/>'
        '<origin xyz="0 0 0" rpy="0 0 0"/></joint>\n'
        '</robot>\n')


def run(args) -> int:
    from robot_models.urdf import robot_urdf
    from trainer.files.atomic import atomic_write_bytes

    check_args_outputs(args, [("--out", args.out), ("--scene", args.scene)])
    cfg = config_from_args(args)
    atomic_write_bytes(args.out, robot_urdf(cfg.arm).encode())
    print(f"TR400 URDF written to {args.out} (base frame: y up, z along the reach; URDF joint 3 = θ3 − θ2)")
    if args.scene:
        atomic_write_bytes(args.scene, scene_urdf().encode())
        print(f"scene (panel, tool marker) written to {args.scene}")
    return 0
