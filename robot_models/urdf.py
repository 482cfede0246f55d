"""URDF of the TR400 arm and of the tool-marker body, generated from :class:`TR400Params`.

The URDF is written in the dissertation's base frame (y up, z along the reach, x lateral);
the simulation loads it rotated into PyBullet's z-up world (``trainer.engine.sim``).

Serial joints of the URDF and the dissertation's angles (θ3 is absolute through the
parallelogram, so the URDF's elbow joint carries θ3 − θ2):

    q = [θ1, θ2, θ3 − θ2, θ4, θ5]      (see ``trainer.engine.sim.theta_to_q``)

Masses (A2.2): link 2 (13 kg, cg 0.34 m, 2 kg m² about the cg → 3.5 kg m² about joint 2);
link 3 (28.5 kg) with the mass distribution of (A2.2), its tip lump of 10 kg shared with
the wrist links and sensor housing (assumption: the tip lump *is* the wrist assembly), so
the rigid-link inertia terms of (7.16) come out as (A2.3).

Sensor housing (A5.1): a short hollow cylinder, inner radius a1 = 17 mm, length ≈ b,
its axis the z axis of the sensor frame M (A1.20). Tool marker: a spray gun whose 5 mm
radius marker rod lies along the z axis of the marker frame.
"""
from __future__ import annotations

import math

from .tr400 import TR400Params

# Sensor housing dimensions used for the drawing (A5.1); the measurement model has its own.
HOUSING_INNER_RADIUS_M = 0.017  # m, a1 (A5.1)
HOUSING_LENGTH_M = 0.066        # m, ≈ b (A5.1)
HOUSING_WALL_M = 0.008          # m, wall thickness (assumption, drawing only)
MARKER_RADIUS_M = 0.005         # m, a2 (A5.1)
PEDESTAL_HEIGHT_M = 1.0         # m, shoulder (joint 2) above the floor (assumption)

ROBOT_LINKS = ("turret", "link2", "link3", "link4", "link5", "sensor")
ROBOT_JOINTS = ("joint1", "joint2", "joint3", "joint4", "joint5", "sensor_mount")


def _inertial(mass, com, ixx, iyy, izz):
    return (
        f'<inertial><origin xyz="{com[0]:.9g} {com[1]:.9g} {com[2]:.9g}" rpy="0 0 0"/>'
        f'<mass value="{mass:.9g}"/>'
        f'<inertia ixx="{ixx:.9g}" iyy="{iyy:.9g}" izz="{izz:.9g}" ixy="0" ixz="0" iyz="0"/></inertial>'
    )


def _visual(shape: str, xyz=(0, 0, 0), rpy=(0, 0, 0), color="orange"):
    return (
        f'<visual><origin xyz="{xyz[0]:.9g} {xyz[1]:.9g} {xyz[2]:.9g}" rpy="{rpy[0]:.9g} {rpy[1]:.9g} {rpy[2]:.9g}"/>'
        f'<geometry>{shape}</geometry><material name="{color}"/></visual>'
    )


def _box(x, y, z):
    return f'<box size="{x:.9g} {y:.9g} {z:.9g}"/>'


def _cyl(r, length):
    return f'<cylinder radius="{r:.9g}" length="{length:.9g}"/>'


_MATERIALS = (
    '<material name="orange"><color rgba="0.93 0.45 0.10 1"/></material>'
    '<material name="grey"><color rgba="0.35 0.36 0.38 1"/></material>'
    '<material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>'
    '<material name="steel"><color rgba="0.70 0.72 0.75 1"/></material>'
    '<material name="blue"><color rgba="0.15 0.35 0.85 1"/></material>'
)


def link_masses(p: TR400Params) -> dict:
    """Mass, centre of mass (link frame, m) and inertia about the cm (kg m²) of each URDF link."""
    m3, first, second = p.link3_moments()
    c3 = first / m3
    I3 = second - m3 * c3**2           # about the cm, for bending about x (and y, a beam)
    # The tip lump (10 kg) includes wrist links and sensor housing: take them out of link 3
    # (they sit on the wrist point, which is the tip up to the lateral offset D).
    m_out = p.m_wrist + p.m_sensor
    m3_urdf = m3 - m_out
    c3_urdf = (first - m_out * p.a3) / m3_urdf
    I3_urdf = (second - m_out * p.a3**2) - m3_urdf * c3_urdf**2
    mw = 0.5 * p.m_wrist
    return {
        "turret": (p.m1, (0.0, 0.0, 0.0), (p.J1_turret, p.J1_turret, p.J1_turret)),
        "link2": (p.m2, (0.0, p.r2, 0.0), (p.J2_cg, 0.2, p.J2_cg)),
        "link3": (m3_urdf, (0.0, 0.0, c3_urdf), (I3_urdf, I3_urdf, 0.05)),
        "link4": (mw, (0.0, 0.0, 0.0), (p.J_wrist,) * 3),
        "link5": (mw + p.m_sensor, (0.0, 0.0, 0.0), (p.J_wrist,) * 3),
        # the housing's own link carries a token mass on the wrist point (its mass is in link5)
        "sensor": (1e-4, (0.0, p.B, 0.0), (1e-7,) * 3),
        "_I3_rigid": I3,
    }


def robot_urdf(p: TR400Params | None = None) -> str:
    """URDF text of the arm in the base frame (y up)."""
    p = p or TR400Params()
    ms = link_masses(p)
    lo, hi = p.theta_min, p.theta_max
    # URDF limits on q3 = θ3 − θ2 are only a guard: the θ limits are enforced by the engine.
    big = 3.0

    def link(name, visuals):
        m, com, I = ms[name]
        return f'<link name="{name}">{_inertial(m, com, *I)}{"".join(visuals)}</link>'

    def joint(name, parent, child, xyz, axis, lower, upper, jtype="revolute"):
        lim = f'<limit lower="{lower:.9g}" upper="{upper:.9g}" effort="1e6" velocity="100"/>' if jtype == "revolute" else ""
        return (
            f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz[0]:.9g} {xyz[1]:.9g} {xyz[2]:.9g}" rpy="0 0 0"/>'
            f'<axis xyz="{axis[0]} {axis[1]} {axis[2]}"/>{lim}<dynamics damping="0" friction="0"/></joint>'
        )

    half_pi = math.pi / 2
    h = PEDESTAL_HEIGHT_M
    ri, wall, L = HOUSING_INNER_RADIUS_M, HOUSING_WALL_M, HOUSING_LENGTH_M
    # A hollow housing drawn as 8 staves around the axis (URDF has no tube primitive).
    staves = []
    for k in range(8):
        a = 2 * math.pi * k / 8
        rmid = ri + wall / 2
        staves.append(_visual(_box(wall, 2 * (ri + wall) * math.tan(math.pi / 8), L),
                              (rmid * math.cos(a), rmid * math.sin(a), 0.0), (0.0, 0.0, a), "blue"))
    parts = [
        f'<robot name="tr400">{_MATERIALS}',
        '<link name="base">'
        + _inertial(0.0, (0, 0, 0), 0, 0, 0)
        + _visual(_cyl(0.28, 0.08), (0, -h + 0.04, 0), (half_pi, 0, 0), "dark")
        + _visual(_cyl(0.16, h - 0.25), (0, -h / 2 - 0.1, 0), (half_pi, 0, 0), "grey")
        + "</link>",
        link("turret", [_visual(_box(0.36, 0.22, 0.40), (0, -0.12, 0), color="orange"),
                        _visual(_cyl(0.09, 0.42), (0, 0, 0), (0, half_pi, 0), "grey")]),
        link("link2", [_visual(_box(0.11, p.a2, 0.13), (0.0, p.a2 / 2, 0.0), color="orange"),
                       _visual(_cyl(0.07, 0.16), (0, p.a2, 0), (0, half_pi, 0), "grey")]),
        link("link3", [_visual(_box(0.12, 0.14, p.a3 * 0.55), (0, 0, p.a3 * 0.27), color="orange"),
                       _visual(_box(0.09, 0.09, p.a3 * 0.47), (0, 0, p.a3 * 0.76), color="orange"),
                       _visual(_box(p.D + 0.05, 0.06, 0.06), (p.D / 2, 0, p.a3), color="grey"),
                       _visual(_box(0.10, 0.16, 0.20), (0, -0.05, -0.08), color="grey")]),
        link("link4", [_visual(_cyl(0.045, 0.10), (0, 0, 0), (0, half_pi, 0), "grey")]),
        link("link5", [_visual(_cyl(0.04, 0.09), (0, 0, 0), (half_pi, 0, 0), "steel"),
                       _visual(_box(0.03, p.B - ri, 0.04), (0, -(p.B - ri) / 2, 0), color="steel")]),
        link("sensor", staves),
        joint("joint1", "base", "turret", (0, 0, 0), (0, 1, 0), lo[0], hi[0]),
        joint("joint2", "turret", "link2", (0, 0, 0), (1, 0, 0), lo[1], hi[1]),
        joint("joint3", "link2", "link3", (0, p.a2, 0), (1, 0, 0), -big, big),
        joint("joint4", "link3", "link4", (p.D, 0, p.a3), (1, 0, 0), lo[3], hi[3]),
        joint("joint5", "link4", "link5", (0, 0, 0), (0, 1, 0), lo[4], hi[4]),
        joint("sensor_mount", "link5", "sensor", (0, -p.B, 0), (0, 0, 1), 0, 0, jtype="fixed"),
        "</robot>",
    ]
    return "\n".join(parts)


def marker_urdf() -> str:
    """URDF of the tool-marker body: a spray gun with its 5 mm marker rod along +z.

    The marker frame's origin is the marker's reference point, the middle of the rod,
    which sits at the sensor frame's origin when the deviation is zero.
    """
    r = MARKER_RADIUS_M
    rod = 0.09
    return "\n".join([
        f'<robot name="tool_marker">{_MATERIALS}',
        '<link name="gun">' + _inertial(0.5, (0, 0, 0), 1e-3, 1e-3, 1e-3)
        + _visual(_cyl(r, rod), (0, 0, 0), (0, 0, 0), "steel")
        + _visual(_cyl(0.022, 0.16), (0, 0, rod / 2 + 0.08), (0, 0, 0), "dark")
        + _visual(_cyl(0.006, 0.05), (0, 0, rod / 2 + 0.185), (0, 0, 0), "steel")
        + _visual(_box(0.03, 0.13, 0.04), (0, -0.075, rod / 2 + 0.05), (0.25, 0, 0), "dark")
        + "</link>",
        "</robot>",
    ])
