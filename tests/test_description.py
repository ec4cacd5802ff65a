"""``cdpr-urdf``: a URDF library parses the robot description, and its names match the robot file and YAML."""

import xml.etree.ElementTree as ET

import pytest
import yaml
from urdf_parser_py.urdf import URDF

from cdpr_bringup_scripts.urdf_cli import main
from cdpr_model.mechanics.robot import load_robot


@pytest.mark.parametrize('name', ['creator', 'suspended4', 'spatial8'])
def test_cdpr_urdf_writes_a_urdf_and_controllers_whose_joints_are_the_robot_files(name, tmp_path, capsys):
    robot = load_robot(name)
    assert main([name, '--out-dir', str(tmp_path)]) == 0
    text = (tmp_path / f'{robot.name}.urdf').read_text()
    model = URDF.from_xml_string(text)                       # urdf_parser_py, from PyPI
    joints = tuple(j.name for j in model.joints)
    assert joints == robot.joint_names and {j.type for j in model.joints} == {'continuous'}
    assert model.get_root() == 'cdpr_base'
    for joint, cable in zip(model.joints, robot.cables, strict=True):
        assert joint.origin.xyz == pytest.approx(list(cable.exit_point))
        assert joint.limit.effort == pytest.approx(robot.actuator.torque_max)
    # the <ros2_control> block: effort and brake commands, position, velocity and effort states per joint
    block = ET.fromstring(text).find('ros2_control')
    assert block.get('type') == 'system' and block.find('hardware/plugin').text
    for joint in block.findall('joint'):
        assert [c.get('name') for c in joint.findall('command_interface')] == ['effort', 'brake']
        assert [s.get('name') for s in joint.findall('state_interface')] == ['position', 'velocity', 'effort']
    assert tuple(j.get('name') for j in block.findall('joint')) == robot.joint_names
    config = yaml.safe_load((tmp_path / f'{robot.name}_controllers.yaml').read_text())
    manager = config['controller_manager']['ros__parameters']
    assert manager['update_rate'] == round(1.0 / robot.control.dt_feedback)
    assert manager['joint_state_broadcaster']['type'] == 'joint_state_broadcaster/JointStateBroadcaster'
    for controller, interface in (('effort_controller', 'effort'), ('brake_controller', 'brake')):
        assert manager[controller]['type'] == 'forward_command_controller/ForwardCommandController'
        params = config[controller]['ros__parameters']
        assert tuple(params['joints']) == robot.joint_names and params['interface_name'] == interface
    assert capsys.readouterr().out.split() == [str(tmp_path / f'{robot.name}.urdf'),
                                               str(tmp_path / f'{robot.name}_controllers.yaml')]


def test_an_unknown_robot_is_a_clear_error(tmp_path, capsys):
    assert main(['no_such_robot', '--out-dir', str(tmp_path)]) == 2
    assert 'cdpr-urdf: error:' in capsys.readouterr().err and not list(tmp_path.iterdir())
