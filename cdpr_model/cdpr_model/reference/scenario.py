"""Everything one closed-loop run needs: robot, motion, rigid feed-forward, gains, plant, rest state.

Shared by the reference models, the offline experiment and the
ROS nodes so that they all start from the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cdpr_model.control.catenary_feedforward import catenary_feedforward
from cdpr_model.control.controller import PidGains
from cdpr_model.control.feedforward import RigidFeedforward, TorqueSetpoints, rigid_feedforward
from cdpr_model.mechanics.elastic import cable_tensions
from cdpr_model.mechanics.kinematics import cable_geometry
from cdpr_model.mechanics.robot import Robot
from cdpr_model.mechanics.trajectory import SampledTrajectory, point_to_point
from cdpr_model.simulation.closed_loop import LoopInputs
from cdpr_model.simulation.plant import (
    NEAR_DRY_VELOCITY,
    PlantModel,
    make_plant_model,
    plant_outputs,
    rest_state,
)
from cdpr_model.simulation.sensors import SensorSettings

__all__ = ['Scenario', 'SimSettings', 'build_scenario', 'check_same_machine', 'default_trajectory', 'rest_at']


@dataclass(frozen=True)
class SimSettings:
    """Simulation choices the paper leaves open (see docs/experiment.md)."""

    friction: str = 'literal'   # plant friction: 'literal' Eq. (9) as printed, or 'near_dry'
    model_friction: str = 'literal'   # friction the controller's model assumes (zeta_f, reference models)
    law: str = 'eq13'           # cable law: 'eq13' or 'linear'
    substeps: int = 0           # RK4 sub-steps per Delta t_a (0: the robot file's control.substeps)
    tension_method: str = 'auto'
    near_dry_velocity: float = NEAR_DRY_VELOCITY   # rad/s
    encoder_counts: int = 0     # the plant's encoders, counts per drum turn (0: exact angles)
    torque_noise: float = 0.0   # N m, std of the plant's published torque measurement (0: exact)
    noise_seed: int = 0         # of the torque noise

    def __post_init__(self) -> None:
        SensorSettings(self.encoder_counts, self.torque_noise, self.noise_seed)      # checked (ValueError)

    @property
    def sensors(self) -> SensorSettings:
        """The plant's measurement model."""
        return SensorSettings(self.encoder_counts, self.torque_noise, self.noise_seed)

    @property
    def model_friction_scale(self) -> float:
        """Eps of tanh(q'/eps) in the controller's friction compensation zeta_f."""
        return 1.0 if self.model_friction == 'literal' else self.near_dry_velocity


@dataclass(frozen=True)
class Scenario:
    """A prepared run."""

    robot: Robot
    settings: SimSettings
    rigid: RigidFeedforward
    gains: PidGains
    plant: PlantModel           # the controller's nominal model of the plant (model_friction)
    y0: np.ndarray              # the model's rest state at the first tick (l0 = l_rg(start), sagged)
    zeta0: np.ndarray           # torque holding y0 at rest, N m (the simulated start: true_rest)
    ratio: int                  # Delta t_a / Delta t_b
    truth: Robot | None = None  # the simulated robot, when it is not the controller's model (``plant_robot``)
    memo: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)  # derived, cached by users

    @property
    def plant_robot(self) -> Robot:
        """The robot the plant simulates: ``truth``, or the controller's own."""
        return self.truth if self.truth is not None else self.robot

    def true_plant(self) -> PlantModel:
        """The simulated robot: :attr:`plant_robot` with the plant friction of the settings."""
        s = self.settings
        if self.truth is None and s.friction == s.model_friction:
            return self.plant
        made: PlantModel | None = self.memo.get('true_plant')
        if made is None:
            made = make_plant_model(self.plant_robot, s.friction, s.law, s.substeps, s.near_dry_velocity)
            self.memo['true_plant'] = made
        return made

    @property
    def trajectory(self) -> SampledTrajectory:
        """The desired motion."""
        return self.rigid.trajectory

    @property
    def tick_time(self) -> np.ndarray:
        """Times of the feedback ticks, s."""
        return self.trajectory.time[:: self.ratio]

    def reference_samples(self, q_ref: np.ndarray, setpoints: TorqueSetpoints | None = None) -> LoopInputs:
        """Everything the feedback loop reads, at every Delta t_b sample (as the feed-forward node publishes).

        Args:
            q_ref: (N, n) reference, rad.
            setpoints: the torque set-point terms, if not the rigid ones (Eq. 6, 8, 9).

        Returns:
            Per-sample inputs; q'_ref is the second-order finite difference of q_ref.
        """
        r = self.rigid
        qd_ref = np.gradient(q_ref, self.trajectory.dt, axis=0, edge_order=2)
        if setpoints is not None:
            return LoopInputs(self.trajectory.time.copy(), q_ref, qd_ref, setpoints.qdd, setpoints.zeta_rg,
                              setpoints.zeta_f)
        return LoopInputs(self.trajectory.time.copy(), q_ref, qd_ref, r.qdd_rg, r.zeta_rg, r.zeta_f)

    def loop_inputs(self, q_ref: np.ndarray, setpoints: TorqueSetpoints | None = None) -> LoopInputs:
        """Per-tick loop inputs: the samples of :meth:`reference_samples` held per feedback tick (Sec. 3.1.3).

        Args:
            q_ref: (N, n) reference, rad.
            setpoints: as for :meth:`reference_samples`.

        Returns:
            The inputs at the Delta t_a ticks.
        """
        full = self.reference_samples(q_ref, setpoints)
        s = slice(None, None, self.ratio)
        return LoopInputs(*(np.ascontiguousarray(getattr(full, f)[s]) for f in
                            ('time', 'q_ref', 'qd_ref', 'qdd_rg', 'zeta_rg', 'zeta_f')))

    def rest_of(self, plant: PlantModel) -> tuple[np.ndarray, np.ndarray]:
        """Rest state and holding torque of a (possibly perturbed) plant at the start pose.

        Args:
            plant: the plant model (the controller's robot's geometry).

        Returns:
            (y0, zeta0), see :func:`rest_at`.
        """
        return rest_at(self.robot, plant, self.trajectory.pose[0])

    def true_rest(self) -> tuple[np.ndarray, np.ndarray]:
        """Rest state and holding torque of :meth:`true_plant` at the start pose (as the simulator starts).

        The node rests at ``initial_pose`` with its own robot file: :attr:`plant_robot`'s geometry.
        ``y0`` and ``zeta0`` stay the controller's model's (the reference models simulate from them).
        """
        if self.truth is None:
            return self.y0, self.zeta0
        return rest_at(self.truth, self.true_plant(), self.trajectory.pose[0])

    @property
    def delay_ticks(self) -> int:
        """j_beta of the simulated loop: the plant applies each command this many ticks late."""
        return self.plant_robot.control.delay_ticks


def rest_at(robot: Robot, plant: PlantModel, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The paper's start (Sec. 6.1): winches at the rigid angles of ``pose``, the platform at rest below.

    The platform hangs at its elastic equilibrium.

    Args:
        robot: the robot.
        plant: the plant model.
        pose: the desired start pose.

    Returns:
        (y0, zeta0): the rest state and the motor torque that holds it, N m.
    """
    q0 = cable_geometry(robot, pose).lengths / plant.chi
    y0 = rest_state(robot, plant, q0, pose)
    if np.any(plant.weight_per_length > 0.0):             # catenaries: the drums hold their exit ends
        return y0, -plant.chi * plant_outputs(plant, y0).tensions_exit
    geom = cable_geometry(robot, y0[2 * plant.n:2 * plant.n + plant.dof])
    tau = cable_tensions(geom.lengths, plant.chi * y0[:plant.n], plant.es, plant.law)
    return y0, -plant.chi * tau


MIN_SAMPLES = 3                 # a second-order finite difference needs three samples


def default_trajectory(robot: Robot) -> SampledTrajectory:
    """The robot file's experiment motion, sampled at Delta t_b with the settle time before t = 0.

    Raises:
        ValueError: the robot file has no ``trajectory`` section.
    """
    spec = robot.trajectory
    if spec is None:
        raise ValueError(
            f'robot {robot.name!r} ({robot.source or "no file"}) has no trajectory section: give a motion '
            '(cdpr-experiment --trajectory FILE; trajectory_publisher parameter trajectory_file)'
        )
    return point_to_point(
        spec.start, spec.goal, spec.duration, spec.pause, robot.control.dt_feedforward, spec.settle
    )


def build_scenario(
    robot: Robot, settings: SimSettings | None = None, trajectory: SampledTrajectory | None = None,
    at_rest: bool = True, plant_robot: Robot | None = None,
) -> Scenario:
    """Prepare a run of ``robot`` along ``trajectory`` (default: the robot file's motion).

    Args:
        robot: the robot (the controller's nominal model).
        settings: simulation settings.
        trajectory: desired motion sampled at Delta t_b, starting at rest.
        at_rest: compute the rest state at the first pose (False: a window of a motion in progress,
            whose state is carried from before; ``y0`` and ``zeta0`` are then empty).
        plant_robot: the robot the plant simulates, if not ``robot`` (a model mismatch on purpose: the
            controller and the feed-forward keep ``robot``); it must have the same joints and periods.

    Returns:
        The scenario.

    Raises:
        InfeasibleTrajectoryError: tensions out of bounds somewhere along the motion.
        ValueError: a trajectory too short or at another period, or a ``plant_robot`` that is not
            the same machine (joints, degrees of freedom, periods).
    """
    settings = settings or SimSettings()
    if plant_robot is not None:
        check_same_machine(robot, plant_robot)
    traj = trajectory if trajectory is not None else default_trajectory(robot)
    ctl = robot.control
    if len(traj) < MIN_SAMPLES:
        raise ValueError(f'trajectory has {len(traj)} samples: at least {MIN_SAMPLES} are needed (speeds and '
                         'accelerations of the reference are second-order finite differences)')
    if abs(traj.dt - ctl.dt_feedforward) > 1e-12:
        raise ValueError(
            f'sample_period {traj.dt} s must equal the robot\'s control.dt_feedforward, '
            f'{ctl.dt_feedforward} s'
        )
    rigid = rigid_feedforward(
        robot, traj, settings.tension_method, friction_velocity_scale=settings.model_friction_scale
    )
    rigid = catenary_feedforward(robot, rigid, settings.law, settings.tension_method)   # sagging cables only
    gains = PidGains.of_robot(robot)
    plant = make_plant_model(
        robot, settings.model_friction, settings.law, settings.substeps, settings.near_dry_velocity
    )
    ratio = int(round(ctl.dt_feedback / ctl.dt_feedforward))
    scenario = Scenario(robot, settings, rigid, gains, plant, np.zeros(0), np.zeros(0), ratio, plant_robot)
    if not at_rest:
        return scenario
    y0, zeta0 = scenario.rest_of(plant)
    return Scenario(robot, settings, rigid, gains, plant, y0, zeta0, ratio, plant_robot)


def check_same_machine(robot: Robot, plant_robot: Robot) -> None:
    """A plant robot must be the controller's machine with other numbers: the same joints and periods.

    Raises:
        ValueError: naming the first difference.
    """
    mine, theirs = robot.control, plant_robot.control
    pairs = {
        'dof': (robot.dof, plant_robot.dof),
        'joint names': (tuple(robot.joint_names), tuple(plant_robot.joint_names)),
        'control.dt_feedback (s)': (mine.dt_feedback, theirs.dt_feedback),
        'control.dt_feedforward (s)': (mine.dt_feedforward, theirs.dt_feedforward),
    }
    for what, (a, b) in pairs.items():
        if a != b:
            raise ValueError(f'the plant robot {plant_robot.name!r} differs from the controller\'s '
                             f'{robot.name!r} in {what}: {b} against {a}')
