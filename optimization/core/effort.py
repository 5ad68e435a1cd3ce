"""Joint-torque bounds for Drake KTO, vectorised over all sampled times in one constraint.

Drake's ``AddEffortBoundsAtNormalizedTimes`` adds one constraint per time, each running the
plant's inverse dynamics in AutoDiff over *all* control points: ~230 us per evaluation here, so
40 samples cost ~9 ms per SNOPT function call, most of a solve. This module evaluates the same
rigid-body model (:func:`scara.inverse_dynamics`, equal to Drake's ``CalcInverseDynamics`` of the
plant to rounding; a test checks it) at every sample at once with numpy and returns its exact
gradient: ~0.1 ms per call for 40 samples. :func:`optimization.plane.refine.refine` uses it by
default and Drake's own constraint on request (``refine(..., effort=Effort.DRAKE)``); the
certificate always takes the torque from Drake.

With ``q(s) = sum_i B_i(s) P_i`` over the normalised time ``s`` and duration ``T``,
``qd = sum B_i'(s) P_i / T`` and ``qdd = sum B_i''(s) P_i / T^2``, and

    tau1 = (a + 2 b c2) qdd1 + (d + b c2) qdd2 - b s2 (2 qd1 qd2 + qd2^2)
    tau2 = (d + b c2) qdd1 + d qdd2 + b s2 qd1^2

with ``a = m1 l1^2 + m2 (l1^2 + l2^2)``, ``b = m2 l1 l2``, ``d = m2 l2^2``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline

from scara import Scara

__all__ = ["TorqueSamples"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class TorqueSamples:
    """Torques of a clamped joint B-spline at fixed normalised times, and their gradient.

    The variables are ``z = [P_1 (n), P_2 (n), T]``: the control points of theta1, then of
    theta2, then the duration.
    """

    robot: Scara
    b0: Array  # (S, n) basis values
    b1: Array  # (S, n) first derivatives (per unit normalised time)
    b2: Array  # (S, n) second derivatives

    @classmethod
    def build(
        cls, robot: Scara, num_control_points: int, order: int, s: ArrayLike
    ) -> TorqueSamples:
        """Precompute the basis at normalised times ``s`` in ``[0, 1]``."""
        from optimization.core.paths import clamped_uniform_knots

        n = int(num_control_points)
        knots = clamped_uniform_knots(n, order, 0.0, 1.0)
        basis = BSpline(knots, np.eye(n), order - 1)
        ss = np.asarray(s, dtype=float)
        return cls(
            robot=robot,
            b0=np.asarray(basis(ss, nu=0)),
            b1=np.asarray(basis(ss, nu=1)),
            b2=np.asarray(basis(ss, nu=2)),
        )

    @property
    def num_control_points(self) -> int:
        return int(self.b0.shape[1])

    def torques(self, z: Array) -> Array:
        """Return ``tau`` stacked as ``[tau1(s_1..s_S), tau2(s_1..s_S)]`` [N m]."""
        return self._evaluate(z, gradient=False)[0]

    def torques_and_jacobian(self, z: Array) -> tuple[Array, Array]:
        """Return :meth:`torques` and its Jacobian ``d tau / d z``, shape ``(2 S, 2 n + 1)``."""
        y, jac = self._evaluate(z, gradient=True)
        return y, jac

    def _evaluate(self, z: Array, *, gradient: bool) -> tuple[Array, Array]:
        r = self.robot
        n = self.num_control_points
        p1, p2, duration = z[:n], z[n : 2 * n], float(z[2 * n])
        a = r.m1_kg * r.l1_m**2 + r.m2_kg * (r.l1_m**2 + r.l2_m**2)
        b = r.m2_kg * r.l1_m * r.l2_m
        d = r.m2_kg * r.l2_m**2
        th2 = self.b0 @ p2
        inv_t = 1.0 / duration
        w1, w2 = (self.b1 @ p1) * inv_t, (self.b1 @ p2) * inv_t
        a1, a2 = (self.b2 @ p1) * inv_t**2, (self.b2 @ p2) * inv_t**2
        c, s = np.cos(th2), np.sin(th2)
        m11, m12 = a + 2.0 * b * c, d + b * c
        tau1 = m11 * a1 + m12 * a2 - b * s * (2.0 * w1 * w2 + w2**2)
        tau2 = m12 * a1 + d * a2 + b * s * w1**2
        y = np.concatenate([tau1, tau2])
        if not gradient:
            return y, np.empty((0, 0))
        # Partial derivatives per sample.
        t1_th = -2.0 * b * s * a1 - b * s * a2 - b * c * (2.0 * w1 * w2 + w2**2)
        t2_th = -b * s * a1 + b * c * w1**2
        t1_w1, t1_w2 = -2.0 * b * s * w2, -2.0 * b * s * (w1 + w2)
        t2_w1 = 2.0 * b * s * w1
        t1_a1, t1_a2, t2_a1, t2_a2 = m11, m12, m12, np.full_like(m12, d)
        b1t, b2t = self.b1 * inv_t, self.b2 * inv_t**2
        jac = np.empty((2 * th2.size, 2 * n + 1))
        k = th2.size
        jac[:k, :n] = t1_w1[:, None] * b1t + t1_a1[:, None] * b2t
        jac[:k, n : 2 * n] = t1_th[:, None] * self.b0 + t1_w2[:, None] * b1t + t1_a2[:, None] * b2t
        jac[k:, :n] = t2_w1[:, None] * b1t + t2_a1[:, None] * b2t
        jac[k:, n : 2 * n] = t2_th[:, None] * self.b0 + t2_a2[:, None] * b2t
        jac[:k, 2 * n] = (-(t1_w1 * w1 + t1_w2 * w2) - 2.0 * (t1_a1 * a1 + t1_a2 * a2)) * inv_t
        jac[k:, 2 * n] = (-(t2_w1 * w1) - 2.0 * (t2_a1 * a1 + t2_a2 * a2)) * inv_t
        return y, jac

    def constraint_function(self) -> Any:
        """Return ``f(z)`` for ``MathematicalProgram.AddConstraint`` (float or AutoDiffXd)."""
        from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

        def f(z: Any) -> Any:
            if z.dtype == object:
                value = np.asarray(ExtractValue(z), dtype=float).reshape(-1)
                dz = np.asarray(ExtractGradient(z), dtype=float)
                y, jac = self.torques_and_jacobian(value)
                grad: Any = jac @ dz
                value_y: Any = y
                return InitializeAutoDiff(value_y, grad).reshape(-1)
            return self.torques(np.asarray(z, dtype=float))

        return f
