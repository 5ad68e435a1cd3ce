"""Every tolerance of the toolkit, in one place: its unit, and why it has that value.

The problem's hard limits, the file format's checks, the planner's buffer and the certificate's
checks are named here and mean the same in every problem (the plane, the whole arm, the legs of a
cycle); ``docs/formats.md`` ("What certified means") lists the certificate's. Small numerical
guards inside one algorithm (a repeated point, a division by zero) stay where they are used.
"""

from __future__ import annotations

__all__ = [
    "CELLS_RTOL",
    "ENDPOINT_TOL",
    "GEOMETRIC_TOL_M",
    "HARD_TOL_M",
    "JOINT_TOL",
    "PLAN_BUFFER_M",
    "RATE_RTOL",
    "REST_TOL",
    "SAME_POINT_TOL_M",
    "STROKE_TOL_M",
    "VERTICAL_TOL_M",
]

# The problem -----------------------------------------------------------------------------------
#: The map rectangle and the reachable workspace are hard limits, to this much [m]: the documented
#: tolerance of "free" (``docs/formats.md``), so that a point written with rounding on the boundary
#: counts as inside.
HARD_TOL_M = 1e-6
#: Points closer than this are one point (start and goal; consecutive stations of a cycle) [m].
SAME_POINT_TOL_M = 1e-6
#: ``map.size / map.resolution`` must be a whole number of cells to this relative tolerance.
CELLS_RTOL = 1e-9
#: Slack on the quill's stroke for tool-tip heights written with rounding [m].
STROKE_TOL_M = 1e-12

# The planner -----------------------------------------------------------------------------------
#: The whole arm's planner keeps this much more than the safety margin [m]: a path that touches
#: the margin exactly could not be certified by bounds between samples.
PLAN_BUFFER_M = 1e-5

# The certificate (docs/formats.md, "What certified means") -------------------------------------
#: Velocity, acceleration, jerk and effort may reach their limit times ``1 + RATE_RTOL``: the
#: motions are rescaled to ``1 - 1e-4`` of their binding limit, so this only absorbs rounding.
RATE_RTOL = 1e-9
#: Clearance (against the safety margin), the map rectangle, the reach annulus and the corridor
#: may be missed by this much [m]: the hard limits' own tolerance, :data:`HARD_TOL_M`.
GEOMETRIC_TOL_M = HARD_TOL_M
#: Joint positions may leave their box by this much [rad for joints 1-2, m for joint 3]: the
#: kinematics' own tolerance on the joint limits (:data:`scara.kinematics.LIMIT_TOL`).
JOINT_TOL = 1e-9
#: Start and goal must be reached to this much [m for the tool point, rad or m for a joint].
ENDPOINT_TOL = 1e-6
#: At both ends every joint velocity and acceleration is at most this [rad/s, rad/s^2; m/s,
#: m/s^2]: the motions end on exact rest (pinned control points, time laws from rest to rest).
REST_TOL = 1e-9
#: During a cycle's vertical depart and approach the tool tip may move this much in plan view
#: [m].
VERTICAL_TOL_M = 1e-6
