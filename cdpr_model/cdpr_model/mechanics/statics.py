"""Robot-level statics: tensions at rest, elasto-static compensation and static deflection."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdpr_model.mechanics.dynamics import gravity_wrench
from cdpr_model.mechanics.elastic import static_equilibrium, unstrained_lengths_for
from cdpr_model.mechanics.kinematics import cable_geometry
from cdpr_model.mechanics.robot import Robot
from cdpr_model.mechanics.tension_distribution import TensionDistribution, TensionResult

__all__ = ['RestAnalysis', 'rest_tensions', 'static_deflection']


def rest_tensions(
    robot: Robot, x: np.ndarray, method: str = 'auto', solver: str | None = None
) -> TensionResult:
    """Tensions holding the platform at rest at x (Eq. 5 with w_ex = w_g).

    Args:
        robot: the robot.
        x: pose.
        method: tension distribution method.
        solver: QP backend when method is 'qp'.

    Returns:
        The tension distribution result.
    """
    g = cable_geometry(robot, x)
    distribution = TensionDistribution(robot.tension_min, robot.tension_max, method, solver)
    return distribution.solve(g.wrench_matrix, gravity_wrench(robot))


@dataclass(frozen=True)
class RestAnalysis:
    """Static deflection of the platform at a pose for the two unstrained-length choices."""

    rigid: np.ndarray           # equilibrium minus desired pose with l0 = l(x), m (and rad)
    elasto_static: np.ndarray   # the same with l0 = l(x) - dl_es (Sec. 3.2.2), m (and rad)


def static_deflection(robot: Robot, x: np.ndarray, tensions: np.ndarray, law: str = 'eq13') -> RestAnalysis:
    """Static deflection with rigid and with elasto-statically compensated unstrained lengths.

    Args:
        robot: the robot.
        x: desired pose.
        tensions: tensions balancing gravity at x, N.
        law: cable law.

    Returns:
        The two deflections (equilibrium pose minus x).
    """
    x = np.asarray(x, dtype=float)
    rigid_l0 = cable_geometry(robot, x).lengths
    eq_rigid = static_equilibrium(robot, rigid_l0, x, law)
    eq_es = static_equilibrium(robot, unstrained_lengths_for(robot, x, tensions, law), x, law)
    return RestAnalysis(eq_rigid.pose - x, eq_es.pose - x)
