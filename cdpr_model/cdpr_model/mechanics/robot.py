"""Robot description files: loading, validation and the shipped robots.

A robot file is YAML in SI units (documented key by key in ``cdpr_model/README.md``). Loading
validates every key and fails with :class:`RobotFileError` naming the offending key, so a typo never
turns into a silently wrong robot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any, overload

import numpy as np
import yaml

from cdpr_model.mechanics.actuation import pid_gains_from_motor, winding_ratio

__all__ = [
    'Actuator',
    'Cable',
    'Control',
    'Robot',
    'RobotFileError',
    'TrajectorySpec',
    'list_robots',
    'load_robot',
    'robot_from_dict',
]


class RobotFileError(ValueError):
    """A robot file is missing a key, has a wrong shape, or holds a non-physical value."""


CABLE_MODELS = ('straight', 'elastic_catenary')


@dataclass(frozen=True)
class Cable:
    """One cable: exit point on the base, anchor on the platform, elastic and tension limits."""

    exit_point: np.ndarray      # b_i, base frame, m
    anchor_point: np.ndarray    # a_i, platform frame, m
    axial_rigidity: float       # E*S, N
    tension_min: float          # N
    tension_max: float          # N
    length_min: float = 0.0     # m, shortest unstrained length the winch can wind in to (its end stop)
    length_max: float = math.inf     # m, longest it can pay out (the end of the cable on the drum)
    joint: str = ''             # its winch's joint name (ros2_control interface); default winch_<i+1>
    damping: float = 0.0        # N s, force per unit strain rate (Kelvin-Voigt; scales with length like E*S)
    linear_mass: float = 0.0    # kg/m, the cable's mass per unstrained length (its weight: linear_mass * g)
    cable_model: str = 'straight'   # 'straight' (a massless spring) or 'elastic_catenary' (Irvine's)


@dataclass(frozen=True)
class Actuator:
    """Winch + motor + reducer, all seen at the drum (Eq. 7 and Eq. 9)."""

    inertia: float              # I, kg m^2 at the drum, Eq. (7)
    dry_friction: float         # zeta_d, N m, Eq. (9)
    viscous_friction: float     # zeta_v, N m s/rad, Eq. (9)
    torque_max: float           # |zeta_m| limit at the drum, N m
    drum_radius: float          # m
    pitch: float                # m per turn
    chi: float                  # winding ratio, m/rad, Eq. (2)


# RK4 sub-steps per feedback tick when a robot file gives no control.substeps (docs/experiment.md)
SUBSTEPS = 5


@dataclass(frozen=True)
class Control:
    """Discrete-time control settings (Sec. 3.1), PID gains (Eq. 17) and the plant's integration step."""

    dt_feedback: float          # Delta t_a, s
    dt_feedforward: float       # Delta t_b, s
    delay_ticks: int            # j_beta
    kp: float                   # 1/s^2
    kd: float                   # 1/s
    ki: float                   # 1/s^3
    substeps: int = SUBSTEPS    # RK4 sub-steps per Delta t_a the elastic plant needs (its stiffness)


@dataclass(frozen=True)
class TrajectorySpec:
    """The robot's default experiment motion: quintic point-to-point (Eq. 18-19), then a pause."""

    start: np.ndarray           # pose, m (and rad)
    goal: np.ndarray            # pose, m (and rad)
    duration: float             # t_f, s
    pause: float                # s at the goal
    settle: float               # s before t = 0 for the smooth static-deflection compensation


class _PerCable:
    """A read-only attribute of :class:`Robot`: one field of every cable, stacked into an array."""

    def __init__(self, key: str, doc: str) -> None:
        self.key = key
        self.__doc__ = doc

    @overload
    def __get__(self, robot: None, owner: type) -> _PerCable: ...

    @overload
    def __get__(self, robot: Robot, owner: type | None = None) -> np.ndarray: ...

    def __get__(self, robot: Robot | None, owner: type | None = None) -> np.ndarray | _PerCable:
        """The array of ``robot`` (this descriptor itself on the class, as ``property`` does)."""
        if robot is None:
            return self
        return np.array([getattr(c, self.key) for c in robot.cables])


@dataclass(frozen=True)
class Robot:
    """A validated CDPR description."""

    name: str
    dof: int                    # 3 (point mass) or 6 (rigid body)
    gravity: np.ndarray         # m/s^2, base frame
    mass: float                 # kg
    inertia: np.ndarray         # kg m^2 about P, platform frame (3x3; zeros for a point mass)
    cables: tuple[Cable, ...]
    actuator: Actuator
    control: Control
    # the default experiment motion (optional: a robot file describes the robot)
    trajectory: TrajectorySpec | None
    source: str = ''            # path the robot was loaded from
    notes: Mapping[str, Any] = field(default_factory=dict)
    floor_z: float = -math.inf  # m, workspace.floor_z: the platform's point P rests on a floor at this height

    @property
    def n_cables(self) -> int:
        """Number of cables n."""
        return len(self.cables)

    exit_points = _PerCable('exit_point', 'b_i as an (n, 3) array, base frame, m.')
    anchor_points = _PerCable('anchor_point', 'a_i as an (n, 3) array, platform frame, m.')
    axial_rigidity = _PerCable('axial_rigidity', 'E*S per cable, N.')
    tension_min = _PerCable('tension_min', 'Lower tension bound per cable, N.')
    tension_max = _PerCable('tension_max', 'Upper tension bound per cable, N.')
    damping = _PerCable('damping', 'Cable damping per cable, N s (force per unit strain rate).')
    linear_mass = _PerCable('linear_mass', 'Mass per unstrained length per cable, kg/m.')

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The winches' joint names in cable order (``cables[].joint``; default winch_1 ... winch_n)."""
        return tuple(c.joint for c in self.cables)

    def with_changes(
        self,
        axial_rigidity_scale: float = 1.0,
        mass_scale: float = 1.0,
        friction_scale: float = 1.0,
    ) -> Robot:
        """Return a copy with scaled E*S, mass/inertia and friction (for Monte Carlo plants).

        Args:
            axial_rigidity_scale: factor on every cable's E*S.
            mass_scale: factor on the platform mass and inertia.
            friction_scale: factor on dry and viscous friction.

        Returns:
            The perturbed robot.
        """
        cables = tuple(
            replace(c, axial_rigidity=c.axial_rigidity * axial_rigidity_scale) for c in self.cables
        )
        act = replace(
            self.actuator,
            dry_friction=self.actuator.dry_friction * friction_scale,
            viscous_friction=self.actuator.viscous_friction * friction_scale,
        )
        return replace(
            self,
            cables=cables,
            actuator=act,
            mass=self.mass * mass_scale,
            inertia=self.inertia * mass_scale,
        )


def _robots_dir() -> Path:
    return Path(str(resources.files('cdpr_model') / 'robots'))


def list_robots() -> list[str]:
    """Names of the robot files shipped with cdpr_model (also installed to share/cdpr_model/robots).

    Returns:
        Sorted robot names, usable with :func:`load_robot`.
    """
    return sorted(p.stem for p in _robots_dir().glob('*.yaml'))


def load_robot(name_or_path: str | Path) -> Robot:
    """Load and validate a robot file.

    Args:
        name_or_path: a shipped robot name (see :func:`list_robots`) or a path to a YAML file.

    Returns:
        The validated robot.

    Raises:
        RobotFileError: unknown name, unreadable file, or invalid content (the message names the key).
    """
    text = str(name_or_path)
    path = Path(text)
    if not (text.endswith(('.yaml', '.yml')) or path.exists()):
        candidate = _robots_dir() / f'{text}.yaml'
        if not candidate.exists():
            raise RobotFileError(
                f'unknown robot {text!r}: not a file, and not one of the shipped robots '
                f'{", ".join(list_robots())}'
            )
        path = candidate
    try:
        data = yaml.safe_load(path.read_text(encoding='utf-8'))
    except OSError as exc:
        raise RobotFileError(f'cannot read robot file {path}: {exc}') from exc
    except yaml.YAMLError as exc:
        raise RobotFileError(f'robot file {path} is not valid YAML: {exc}') from exc
    if not isinstance(data, dict):
        raise RobotFileError(f'robot file {path}: the top level must be a mapping')
    try:
        return robot_from_dict(data, source=str(path))
    except RobotFileError as exc:
        raise RobotFileError(f'robot file {path}: {exc}') from exc


def _number(value: Any, key: str, *, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RobotFileError(f'{key} must be a number, got {value!r}')
    x = float(value)
    if not math.isfinite(x):
        raise RobotFileError(f'{key} must be finite, got {value!r}')
    if positive and x <= 0.0:
        raise RobotFileError(f'{key} must be > 0, got {x}')
    if nonneg and x < 0.0:
        raise RobotFileError(f'{key} must be >= 0, got {x}')
    return x


def _vector(value: Any, key: str, size: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RobotFileError(f'{key} must be a list of {size} numbers, got {value!r}') from exc
    if arr.shape != (size,):
        raise RobotFileError(f'{key} must have {size} entries, got shape {arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise RobotFileError(f'{key} must be finite, got {value!r}')
    return arr


_REQUIRED: Any = object()


@dataclass(frozen=True)
class _Section:
    """One mapping of a robot file, read key by key; every error names the full key."""

    data: Mapping[str, Any]
    where: str = ''                     # the mapping's own key ('' at the top level)

    def path(self, key: str) -> str:
        return f'{self.where}.{key}' if self.where else key

    def get(self, key: str, default: Any = _REQUIRED) -> Any:
        if key in self.data:
            return self.data[key]
        if default is _REQUIRED:
            raise RobotFileError(f'missing key {self.path(key)}')
        return default

    def section(self, key: str, optional: bool = False) -> _Section:
        value = self.get(key, {} if optional else _REQUIRED)
        value = {} if value is None and optional else value
        if not isinstance(value, Mapping):
            raise RobotFileError(f'{self.path(key)} must be a mapping')
        return _Section(value, self.path(key))

    def number(self, key: str, default: Any = _REQUIRED, *, positive: bool = False,
               nonneg: bool = False) -> float:
        return _number(self.get(key, default), self.path(key), positive=positive, nonneg=nonneg)

    def vector(self, key: str, size: int, default: Any = _REQUIRED) -> np.ndarray:
        return _vector(self.get(key, default), self.path(key), size)


def robot_from_dict(data: Mapping[str, Any], source: str = '') -> Robot:
    """Validate a parsed robot file.

    Args:
        data: the parsed YAML mapping.
        source: where it came from, kept in :attr:`Robot.source`.

    Returns:
        The validated robot.

    Raises:
        RobotFileError: the message names the offending key.
    """
    top = _Section(data)
    name = top.get('name')
    if not isinstance(name, str) or not name:
        raise RobotFileError('name must be a non-empty string')
    dof = top.get('dof')
    if dof not in (3, 6):
        raise RobotFileError(f'dof must be 3 (point mass) or 6 (rigid body), got {dof!r}')
    gravity = top.vector('gravity', 3)

    platform = top.section('platform')
    mass = platform.number('mass', positive=True)
    if dof == 6:
        inertia = np.asarray(platform.get('inertia'), dtype=float)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise RobotFileError('platform.inertia must be a finite 3x3 matrix (kg m^2)')
        if not np.allclose(inertia, inertia.T) or np.min(np.linalg.eigvalsh(inertia)) <= 0.0:
            raise RobotFileError('platform.inertia must be symmetric positive definite')
    else:
        inertia = np.zeros((3, 3))

    defaults = top.section('cable_defaults', optional=True).data
    raw_cables = top.get('cables')
    if not isinstance(raw_cables, list) or len(raw_cables) < dof:
        raise RobotFileError(f'cables must be a list of at least dof = {dof} entries')
    cables: list[Cable] = []
    for i, raw in enumerate(raw_cables):
        if not isinstance(raw, Mapping):
            raise RobotFileError(f'cables[{i}] must be a mapping')
        c = _Section({**defaults, **raw}, f'cables[{i}]')
        exit_point = c.vector('exit_point', 3)
        anchor = c.vector('anchor_point', 3, [0.0, 0.0, 0.0])
        if dof == 3 and np.any(anchor != 0.0):
            raise RobotFileError(f'{c.path("anchor_point")} must be zero for a point mass (dof 3)')
        es = c.number('axial_rigidity', positive=True)
        tmin = c.number('tension_min', nonneg=True)
        tmax = c.number('tension_max', positive=True)
        if tmax <= tmin:
            raise RobotFileError(f'{c.path("tension_max")} ({tmax}) must exceed tension_min ({tmin})')
        lmin = c.number('length_min', 0.0, nonneg=True)
        lmax = c.number('length_max', positive=True) if 'length_max' in c.data else math.inf
        if lmax <= lmin:
            raise RobotFileError(f'{c.path("length_max")} ({lmax}) must exceed length_min ({lmin})')
        joint = raw.get('joint', f'winch_{i + 1}')     # numbered like the paper's B1..Bn
        if not isinstance(joint, str) or not joint.strip() or joint != joint.strip():
            raise RobotFileError(f'{c.path("joint")} must be a non-empty name without spaces around it, '
                                 f'got {joint!r}')
        if joint in (k.joint for k in cables):
            raise RobotFileError(f'{c.path("joint")}: joint name {joint!r} is used by another cable')
        damping = c.number('damping', 0.0, nonneg=True)
        linear_mass = c.number('linear_mass', 0.0, nonneg=True)
        model = c.data.get('cable_model', 'straight')
        if model not in CABLE_MODELS:
            raise RobotFileError(f'{c.path("cable_model")} must be one of {list(CABLE_MODELS)}, '
                                 f'got {model!r}')
        cables.append(Cable(exit_point, anchor, es, tmin, tmax, lmin, lmax, joint, damping, linear_mass,
                            model))

    winch = top.section('winch')
    radius = winch.number('drum_radius', positive=True)
    pitch = winch.number('pitch', nonneg=True)
    act = top.section('actuator')
    actuator = Actuator(
        inertia=act.number('inertia', positive=True),
        dry_friction=act.number('dry_friction', nonneg=True),
        viscous_friction=act.number('viscous_friction', nonneg=True),
        torque_max=act.number('torque_max', positive=True),
        drum_radius=radius,
        pitch=pitch,
        chi=winding_ratio(radius, pitch),
    )

    ctl = top.section('control')
    dt_a = ctl.number('dt_feedback', positive=True)
    dt_b = ctl.number('dt_feedforward', positive=True)
    if dt_b > dt_a * (1 + 1e-12):
        raise RobotFileError('control.dt_feedforward must be <= control.dt_feedback (Sec. 3.1)')
    ratio = dt_a / dt_b
    if abs(ratio - round(ratio)) > 1e-9:
        raise RobotFileError('control.dt_feedback must be an integer multiple of control.dt_feedforward')
    delay = ctl.get('delay_ticks')
    if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
        raise RobotFileError(f'control.delay_ticks must be an integer >= 0, got {delay!r}')
    if 'gains' in ctl.data:
        gains = ctl.section('gains')
        kp = gains.number('kp', positive=True)
        kd = gains.number('kd', positive=True)
        ki = gains.number('ki', nonneg=True)
    elif 'motor' in data:
        motor = top.section('motor')
        kp, kd, ki = pid_gains_from_motor(
            torque_constant=motor.number('torque_constant', positive=True),
            back_emf_constant=motor.number('back_emf_constant', positive=True),
            resistance=motor.number('resistance', positive=True),
            inertia=actuator.inertia,
        )
    else:
        raise RobotFileError('missing key control.gains (or a motor section to derive them, Eq. 17)')
    substeps = ctl.get('substeps', SUBSTEPS)
    if isinstance(substeps, bool) or not isinstance(substeps, int) or not 1 <= substeps <= 1000:
        raise RobotFileError(f'control.substeps must be an integer in 1 .. 1000, got {substeps!r}')
    control = Control(dt_a, dt_b, delay, kp, kd, ki, substeps)

    trajectory = None
    if data.get('trajectory') is not None:
        traj = top.section('trajectory')
        trajectory = TrajectorySpec(
            start=traj.vector('start', dof),
            goal=traj.vector('goal', dof),
            duration=traj.number('duration', positive=True),
            pause=traj.number('pause', 0.0, nonneg=True),
            settle=traj.number('settle', 2.0, nonneg=True),
        )
    workspace = top.section('workspace', optional=True)
    floor_z = workspace.number('floor_z') if 'floor_z' in workspace.data else -math.inf
    notes = data.get('notes', {}) or {}
    return Robot(
        name=name,
        dof=int(dof),
        gravity=gravity,
        mass=mass,
        inertia=inertia,
        cables=tuple(cables),
        actuator=actuator,
        control=control,
        trajectory=trajectory,
        source=source,
        notes=notes if isinstance(notes, Mapping) else {'text': str(notes)},
        floor_z=floor_z,
    )
