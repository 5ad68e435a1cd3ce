"""The SCARA's URDFs, written from a :class:`Scara` so that the files and the model cannot drift.

``urdf/scara.urdf`` (package data of the ``urdf`` package) is ``urdf_text(Scara())`` and
``urdf/scara3d.urdf`` is ``urdf_text_3d(Scara())``; tests keep them equal; ``python -m scara.urdf``
regenerates both.
Inertia is exactly the point-mass model of :mod:`scara.dynamics`: ``m1`` at the tip of link 1,
``m2`` split between link 2 and the quill, both on the tip axis, all rotational inertias zero.

The version-1 file's geometry is visual only in spirit (it does not enter the dynamics and nothing
checks collisions with it). The version-2 file (:func:`urdf_text_3d`) carries the arm's bodies
(:class:`~scara.robot.ArmBodies`) as collision geometry, the quill's mass ``m3`` and the payload,
and joint 3's version-2 limits; see its docstring for the frames.
"""

from __future__ import annotations

import importlib.resources
import math
from pathlib import Path

from scara.robot import Scara

__all__ = [
    "QUILL_MASS_KG",
    "TOOL_FRAME",
    "URDF3D_NAME",
    "URDF_NAME",
    "default_urdf3d_path",
    "default_urdf_path",
    "urdf_text",
    "urdf_text_3d",
    "write_default_urdf",
    "write_default_urdf3d",
]

#: File name of the packaged robot description.
URDF_NAME = "scara.urdf"
#: File name of the packaged version-2 (3-D, collision geometry) robot description.
URDF3D_NAME = "scara3d.urdf"
#: Name of the frame at the tool tip in both URDFs.
TOOL_FRAME = "tool"

#: Part of ``m2`` carried by the quill and tool (the rest sits at the tip of link 2) [kg].
QUILL_MASS_KG = 0.5


def _packaged(name: str, *, must_exist: bool = True) -> Path:
    resource = importlib.resources.files("urdf").joinpath(name)
    path = Path(str(resource))
    if must_exist and not path.is_file():
        raise FileNotFoundError(f"the packaged robot description {name} is missing: {path}")
    return path


def default_urdf_path() -> Path:
    """Return the path of the packaged ``scara.urdf`` (package data of the ``urdf`` package).

    Found through :mod:`importlib.resources`, so a checkout, an editable install and a wheel all
    give the file that ships with this version of the toolkit.
    """
    return _packaged(URDF_NAME)


def default_urdf3d_path() -> Path:
    """Return the path of the packaged ``scara3d.urdf`` (see :func:`default_urdf_path`)."""
    return _packaged(URDF3D_NAME)


def _f(x: float) -> str:
    return repr(float(x))  # shortest text that parses back to the same double


_ZERO_INERTIA = 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'
_GREY, _BLUE, _ORANGE, _DARK = "0.6 0.6 0.62 1", "0.2 0.4 0.8 1", "0.95 0.55 0.1 1", "0.2 0.2 0.2 1"


def _xyz(xyz: tuple[float, float, float]) -> str:
    return f"{_f(xyz[0])} {_f(xyz[1])} {_f(xyz[2])}"


def _visual_collision(geom: str, xyz: tuple[float, float, float], rgba: str) -> str:
    origin = f'<origin xyz="{_xyz(xyz)}" rpy="0 0 0"/>'
    return (
        f"    <visual>{origin}{geom}"
        f'<material name="m{rgba.replace(" ", "_")}"><color rgba="{rgba}"/></material>'
        f"</visual>\n    <collision>{origin}{geom}</collision>\n"
    )


def _box(size: tuple[float, float, float], xyz: tuple[float, float, float], rgba: str) -> str:
    return _visual_collision(f'<geometry><box size="{_xyz(size)}"/></geometry>', xyz, rgba)


def _cyl(r: float, length: float, xyz: tuple[float, float, float], rgba: str) -> str:
    geom = f'<geometry><cylinder radius="{_f(r)}" length="{_f(length)}"/></geometry>'
    return _visual_collision(geom, xyz, rgba)


def _inertial(mass: float, xyz: tuple[float, float, float]) -> str:
    return (
        f'    <inertial><origin xyz="{_xyz(xyz)}"/>'
        f'<mass value="{_f(mass)}"/><inertia {_ZERO_INERTIA}/></inertial>\n'
    )


def _limit(lo: float, hi: float, effort: float, velocity: float) -> str:
    return (
        f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" effort="{_f(effort)}" '
        f'velocity="{_f(velocity)}"/>\n'
    )


def _transmission(joint: str) -> str:
    return (
        f'  <transmission name="{joint}_trans">\n'
        "    <type>transmission_interface/SimpleTransmission</type>\n"
        f'    <joint name="{joint}">'
        "<hardwareInterface>EffortJointInterface</hardwareInterface></joint>\n"
        f'    <actuator name="{joint}_motor"><mechanicalReduction>1</mechanicalReduction>'
        "</actuator>\n  </transmission>\n"
    )


def urdf_text(robot: Scara) -> str:
    """Return the URDF of ``robot`` as a string (joint limits and effort limits included)."""
    l1, l2, d1 = robot.l1_m, robot.l2_m, robot.d1_m
    m_quill = min(QUILL_MASS_KG, 0.5 * robot.m2_kg)
    m_link2 = robot.m2_kg - m_quill
    width = 0.08
    thick = 0.05
    # Link 2 sits above link 1 as on most SCARAs; the quill passes through its tip.
    link2_z = thick
    quill_len = robot.d3_max_m + 0.10
    grey, blue, orange, dark = _GREY, _BLUE, _ORANGE, _DARK
    box, cyl, inertial, limit = _box, _cyl, _inertial, _limit
    d3_force = 50.0  # the vertical axis is not planned here; a nominal rating
    d3_speed = 0.5
    parts = [
        '<?xml version="1.0"?>\n',
        "<!-- Generated by scara.urdf.urdf_text(Scara()); edit the model, not this file. -->\n",
        '<robot name="scara">\n  <link name="base_link">\n'
        + cyl(0.07, d1, (0.0, 0.0, d1 / 2), grey)
        + "  </link>\n",
        f'  <joint name="joint1" type="revolute">\n    <parent link="base_link"/>'
        f'<child link="link1"/>\n    <origin xyz="0 0 {_f(d1)}" rpy="0 0 0"/>'
        '<axis xyz="0 0 1"/>\n'
        + limit(robot.q_min[0], robot.q_max[0], robot.torque[0], robot.velocity[0])
        + "  </joint>\n",
        '  <link name="link1">\n'
        + inertial(robot.m1_kg, (l1, 0.0, 0.0))
        + box((l1, width, thick), (l1 / 2, 0.0, thick / 2), blue)
        + cyl(width / 2, thick, (0.0, 0.0, thick / 2), blue)
        + cyl(width / 2, thick, (l1, 0.0, thick / 2), blue)
        + "  </link>\n",
        f'  <joint name="joint2" type="revolute">\n    <parent link="link1"/>'
        f'<child link="link2"/>\n    <origin xyz="{_f(l1)} 0 0" rpy="0 0 0"/>'
        '<axis xyz="0 0 1"/>\n'
        + limit(robot.q_min[1], robot.q_max[1], robot.torque[1], robot.velocity[1])
        + "  </joint>\n",
        '  <link name="link2">\n'
        + inertial(m_link2, (l2, 0.0, 0.0))
        + box((l2, width * 0.9, thick), (l2 / 2, 0.0, link2_z + thick / 2), orange)
        + cyl(width * 0.45, thick, (0.0, 0.0, link2_z + thick / 2), orange)
        + cyl(width * 0.45, thick, (l2, 0.0, link2_z + thick / 2), orange)
        + "  </link>\n",
        # D-H alpha2 = pi: joint 3 slides along the downward vertical.
        f'  <joint name="joint3" type="prismatic">\n    <parent link="link2"/>'
        f'<child link="quill"/>\n    <origin xyz="{_f(l2)} 0 0" rpy="{_f(math.pi)} 0 0"/>'
        '<axis xyz="0 0 1"/>\n' + limit(0.0, robot.d3_max_m, d3_force, d3_speed) + "  </joint>\n",
        '  <link name="quill">\n'
        + inertial(m_quill, (0.0, 0.0, 0.0))
        + cyl(0.012, quill_len, (0.0, 0.0, 0.04 - quill_len / 2), dark)
        + cyl(0.03, 0.04, (0.0, 0.0, 0.02), grey)
        + "  </link>\n",
        '  <joint name="tool_joint" type="fixed">\n    <parent link="quill"/>'
        '<child link="tool"/>\n    <origin xyz="0 0 0.04" rpy="0 0 0"/>\n  </joint>\n',
        '  <link name="tool"/>\n',
        _transmission("joint1"),
        _transmission("joint2"),
        _transmission("joint3"),
        "</robot>\n",
    ]
    return "".join(parts)


def urdf_text_3d(robot: Scara) -> str:
    """Return the version-2 URDF of ``robot``: the whole arm in 3-D with collision geometry.

    Frames: the world's (z up, table top z = 0, joint 1's axis the z axis). ``base_link`` is the
    world frame; joints 1 and 2 have their origins at z = 0, so every link frame sits at table
    height and each solid's ``z_range_m`` is its geometry's z offset. Joint 3 is prismatic with
    its origin on the quill axis at the tool tip's height with the quill fully up
    (``bodies.tip_height_m`` = 0.22 m) and axis ``-z``: +d3 moves the quill down, and the
    ``tool`` frame (at the quill frame's origin) sits at ``z_tip = 0.22 - d3``.

    Geometry (visual and collision, identical):

    - ``base_link``: a cylinder over ``bodies.base`` (r 0.10, z [0, 0.44]);
    - ``link1``, ``link2``: the stadium as one box (length ``l``, width ``2 r``) plus a cylinder of
      radius ``r`` at each joint axis, over the body's z range;
    - ``quill``: a cylinder of radius ``bodies.quill.radius_m`` whose bottom is the tool tip, a
      rigid rod of length ``(top - tip_height_m) + d3_max_m`` (0.30 m), so that it still reaches
      the quill's top (z = 0.32) with the quill fully down. The real quill spans
      ``[z_tip, 0.32]``, shorter than the rod when ``d3 < d3_max_m``, but their distances to every
      obstacle are equal: obstacles are prisms from z = 0 up to their height, so the vertical
      gap between a body spanning ``[zb, zt]`` and a prism is ``max(0, zb - h)`` for any
      ``zt >= zb`` - only the body's bottom matters (and the horizontal gap does not depend on
      the height at all). The same holds for the signed distances of :mod:`scara.bodies`, which
      ignore the downward escape through the table.

    Inertia (point masses, zero rotational inertia, as :mod:`scara.dynamics` version 2): ``m1``
    at the tip of link 1, ``m2 - m3`` at the tip of link 2, ``m3`` on the quill at the tool tip,
    and ``payload_kg`` (when > 0) on the ``tool`` link at the tool tip. Joint limits: theta1,
    theta2 as in version 1; d3 in ``[0, d3_max_m]`` with velocity ``d3_velocity`` and effort
    ``d3_force``. All three joints have transmissions (actuators in Drake).
    """
    l1, l2 = robot.l1_m, robot.l2_m
    bodies = robot.bodies
    tip0 = bodies.tip_height_m
    rod = (bodies.quill.z_range_m[1] - tip0) + robot.d3_max_m

    def span(z: tuple[float, float]) -> tuple[float, float]:
        return (z[1] - z[0], 0.5 * (z[0] + z[1]))

    base_len, base_z = span(bodies.base.z_range_m)
    t1, z1 = span(bodies.link1.z_range_m)
    t2, z2 = span(bodies.link2.z_range_m)
    r1, r2 = bodies.link1.radius_m, bodies.link2.radius_m

    def stadium(length: float, r: float, thick: float, z: float, rgba: str) -> str:
        return (
            _box((length, 2.0 * r, thick), (length / 2, 0.0, z), rgba)
            + _cyl(r, thick, (0.0, 0.0, z), rgba)
            + _cyl(r, thick, (length, 0.0, z), rgba)
        )

    tool = (
        '  <link name="tool">\n' + _inertial(robot.payload_kg, (0.0, 0.0, 0.0)) + "  </link>\n"
        if robot.payload_kg > 0
        else '  <link name="tool"/>\n'
    )
    parts = [
        '<?xml version="1.0"?>\n',
        "<!-- Generated by scara.urdf.urdf_text_3d(Scara()); edit the model, not this file. -->\n",
        '<robot name="scara3d">\n  <link name="base_link">\n'
        + _cyl(bodies.base.radius_m, base_len, (0.0, 0.0, base_z), _GREY)
        + "  </link>\n",
        '  <joint name="joint1" type="revolute">\n    <parent link="base_link"/>'
        '<child link="link1"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>\n'
        + _limit(robot.q_min[0], robot.q_max[0], robot.torque[0], robot.velocity[0])
        + "  </joint>\n",
        '  <link name="link1">\n'
        + _inertial(robot.m1_kg, (l1, 0.0, z1))
        + stadium(l1, r1, t1, z1, _BLUE)
        + "  </link>\n",
        f'  <joint name="joint2" type="revolute">\n    <parent link="link1"/>'
        f'<child link="link2"/>\n    <origin xyz="{_f(l1)} 0 0" rpy="0 0 0"/>'
        '<axis xyz="0 0 1"/>\n'
        + _limit(robot.q_min[1], robot.q_max[1], robot.torque[1], robot.velocity[1])
        + "  </joint>\n",
        '  <link name="link2">\n'
        + _inertial(robot.m2_kg - robot.m3_kg, (l2, 0.0, z2))
        + stadium(l2, r2, t2, z2, _ORANGE)
        + "  </link>\n",
        # The axis points down, so +d3 lowers the quill (d3 = 0: fully up).
        f'  <joint name="joint3" type="prismatic">\n    <parent link="link2"/>'
        f'<child link="quill"/>\n    <origin xyz="{_f(l2)} 0 {_f(tip0)}" rpy="0 0 0"/>'
        '<axis xyz="0 0 -1"/>\n'
        + _limit(0.0, robot.d3_max_m, robot.d3_force, robot.d3_velocity)
        + "  </joint>\n",
        '  <link name="quill">\n'
        + _inertial(robot.m3_kg, (0.0, 0.0, 0.0))
        + _cyl(bodies.quill.radius_m, rod, (0.0, 0.0, rod / 2), _DARK)
        + "  </link>\n",
        '  <joint name="tool_joint" type="fixed">\n    <parent link="quill"/>'
        '<child link="tool"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/>\n  </joint>\n',
        tool,
        _transmission("joint1"),
        _transmission("joint2"),
        _transmission("joint3"),
        "</robot>\n",
    ]
    return "".join(parts)


def write_default_urdf(path: Path) -> None:
    """Write ``urdf_text(Scara())`` to ``path`` (used to regenerate ``urdf/scara.urdf``)."""
    path.write_text(urdf_text(Scara()))


def write_default_urdf3d(path: Path) -> None:
    """Write ``urdf_text_3d(Scara())`` to ``path`` (used to regenerate ``urdf/scara3d.urdf``)."""
    path.write_text(urdf_text_3d(Scara()))


if __name__ == "__main__":  # pragma: no cover - maintenance entry point
    write_default_urdf(default_urdf_path())
    write_default_urdf3d(_packaged(URDF3D_NAME, must_exist=False))
