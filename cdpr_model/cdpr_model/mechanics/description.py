"""The robot for ros2_control: a URDF with a ``<ros2_control>`` block, and the controller_manager YAML."""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from cdpr_model.mechanics.robot import Robot

BASE_LINK = 'cdpr_base'                 # the frame every pose of the stack is in (REP-103)
HARDWARE_PLUGIN = 'mock_components/GenericSystem'   # a stand-in: replace it by the robot's driver
EFFORT_CONTROLLER, BRAKE_CONTROLLER = 'effort_controller', 'brake_controller'
BROADCASTER = 'joint_state_broadcaster'


def _f(value: float) -> str:
    return f'{value:.9g}'


def urdf(robot: Robot, plugin: str = HARDWARE_PLUGIN) -> str:
    """The robot as URDF: ``cdpr_base`` and a drum link per winch on a continuous joint ``cables[].joint``.

    Each drum sits at its cable's exit point b_i (base frame, m), turning about z; its inertia is the
    actuator's I at the drum (kg m^2, Eq. (7)), its effort limit ``torque_max`` (N m). The platform is
    not a link: cables are not joints URDF can describe. The ``<ros2_control>`` system gives each joint
    the command interfaces ``effort`` (N m, within +-torque_max) and ``brake`` (1.0 engage, 0.0
    release), and the state interfaces ``position`` (rad), ``velocity`` (rad/s) and ``effort`` (N m).

    Args:
        robot: the robot.
        plugin: the hardware plugin of the ``<ros2_control>`` block.
    """
    a = robot.actuator
    lines = ['<?xml version="1.0"?>', f'<robot name={quoteattr(robot.name)}>',
             f'  <link name="{BASE_LINK}"/>']
    for cable in robot.cables:
        x, y, z = (_f(v) for v in cable.exit_point)
        i = _f(a.inertia)
        lines += [
            f'  <link name={quoteattr(cable.joint + "_drum")}>',
            '    <inertial>',
            '      <mass value="1"/>',
            f'      <inertia ixx="{i}" ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{i}"/>',
            '    </inertial>',
            '  </link>',
            f'  <joint name={quoteattr(cable.joint)} type="continuous">',
            f'    <parent link="{BASE_LINK}"/>',
            f'    <child link={quoteattr(cable.joint + "_drum")}/>',
            f'    <origin xyz="{x} {y} {z}" rpy="0 0 0"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit effort="{_f(a.torque_max)}" velocity="1000"/>',
            '  </joint>',
        ]
    lines += [f'  <ros2_control name={quoteattr(robot.name)} type="system">',
              '    <hardware>', f'      <plugin>{plugin}</plugin>', '    </hardware>']
    for cable in robot.cables:
        lines += [
            f'    <joint name={quoteattr(cable.joint)}>',
            '      <command_interface name="effort">',
            f'        <param name="min">{_f(-a.torque_max)}</param>',
            f'        <param name="max">{_f(a.torque_max)}</param>',
            '      </command_interface>',
            '      <command_interface name="brake"/>',
            '      <state_interface name="position"/>',
            '      <state_interface name="velocity"/>',
            '      <state_interface name="effort"/>',
            '    </joint>',
        ]
    lines += ['  </ros2_control>', '</robot>', '']
    return '\n'.join(lines)


def controllers_yaml(robot: Robot) -> str:
    """controller_manager parameters for :func:`urdf`: the broadcaster, effort and brake forward controllers.

    ``update_rate`` is 1 / Delta t_a (Hz). The controller node's defaults match the topics:
    ``effort_controller/commands`` and ``brake_controller/commands``, ``joint_names`` the robot file's order.
    """
    rate = round(1.0 / robot.control.dt_feedback)
    joints = ''.join(f'\n      - {j}' for j in robot.joint_names)
    return (
        f'# controller_manager for robot {robot.name} (cdpr-urdf): spawn {BROADCASTER}, {EFFORT_CONTROLLER}'
        f' and {BRAKE_CONTROLLER}\n'
        'controller_manager:\n'
        '  ros__parameters:\n'
        f'    update_rate: {rate}  # Hz, 1 / control.dt_feedback\n'
        f'    {BROADCASTER}:\n'
        '      type: joint_state_broadcaster/JointStateBroadcaster\n'
        f'    {EFFORT_CONTROLLER}:\n'
        '      type: forward_command_controller/ForwardCommandController\n'
        f'    {BRAKE_CONTROLLER}:\n'
        '      type: forward_command_controller/ForwardCommandController\n'
        f'{EFFORT_CONTROLLER}:\n'
        '  ros__parameters:\n'
        f'    joints:{joints}\n'
        '    interface_name: effort  # N m\n'
        f'{BRAKE_CONTROLLER}:\n'
        '  ros__parameters:\n'
        f'    joints:{joints}\n'
        '    interface_name: brake  # 1.0 engage, 0.0 release\n'
    )
