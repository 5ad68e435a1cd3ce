"""``python -m scara``: print the robot's figures and move it along a sample joint path."""

from __future__ import annotations

import numpy as np

from scara import Scara, fk, inverse_dynamics, mechanical_energy_j
from scara.drake_model import DrakeInverseDynamics, load_plant


def main() -> None:
    robot = Scara()
    plant = load_plant(robot)
    print(f"SCARA: l1 = {robot.l1_m} m, l2 = {robot.l2_m} m, d1 = {robot.d1_m} m")
    print(f"reach: {robot.r_min_m:.4f} m to {robot.r_max_m:.4f} m")
    print(f"Drake plant: {plant.num_positions} positions, {plant.plant.num_actuators()} actuators")
    t = np.linspace(0.0, 2.0, 201)
    s = 0.5 - 0.5 * np.cos(np.pi * t / 2.0)
    sd = 0.25 * np.pi * np.sin(np.pi * t / 2.0)
    sdd = 0.125 * np.pi**2 * np.cos(np.pi * t / 2.0)
    q0, q1 = np.array([0.2, 1.6]), np.array([1.1, 0.7])
    q = q0 + np.outer(s, q1 - q0)
    qd = np.outer(sd, q1 - q0)
    qdd = np.outer(sdd, q1 - q0)
    tau = DrakeInverseDynamics(plant)(q, qd, qdd)
    gap = np.max(np.abs(tau - inverse_dynamics(robot, q, qd, qdd)))
    ee = fk(robot, q)
    print(
        f"sample move: ({ee[0, 0]:.3f}, {ee[0, 1]:.3f}) m -> ({ee[-1, 0]:.3f}, {ee[-1, 1]:.3f}) m"
    )
    print(f"peak |tau| = {np.max(np.abs(tau[:, 0])):.3f}, {np.max(np.abs(tau[:, 1])):.3f} N m")
    print(f"Drake vs analytic torque gap: {gap:.2e} N m")
    print(f"energy: {mechanical_energy_j(t, tau, qd):.4f} J")


if __name__ == "__main__":
    main()
