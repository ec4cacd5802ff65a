"""A calibrated robot file (cdpr_model.mechanics.robot_edit): the values changed, everything else kept."""

from pathlib import Path

import pytest

from cdpr_model.mechanics.robot import load_robot
from cdpr_model.mechanics.robot_edit import Change, edit_robot_text
from cdpr_model.study.identify import nominal_values


@pytest.mark.parametrize('name', ['creator', 'suspended4', 'spatial8'])
def test_every_calibrated_value_is_written_and_the_rest_of_the_file_is_kept(name, tmp_path):
    robot = load_robot(name)
    text = Path(robot.source).read_text(encoding='utf-8')
    new = {'axial_rigidity': 1234.5, 'damping': 2.5, 'inertia': 0.0042, 'dry_friction': 0.21,
           'viscous_friction': 0.004, 'mass': 1.5}
    changes = {k: Change(v, f'fitted: stderr {k}') for k, v in new.items()}
    changes['delay_ticks'] = Change(3, 'ticks, fitted')
    out = edit_robot_text(text, changes)
    path = tmp_path / 'identified.yaml'
    path.write_text(out, encoding='utf-8')
    back = load_robot(str(path))
    assert nominal_values(back) == new and back.control.delay_ticks == 3
    # the other values and every comment line are still there; the changed lines carry their comment
    assert back.exit_points.tolist() == robot.exit_points.tolist() and back.control.kp == robot.control.kp
    kept = [line for line in text.splitlines() if line.lstrip().startswith('#')]
    assert all(line in out.splitlines() for line in kept)
    assert '  mass: 1.5  # fitted: stderr mass' in out.splitlines()
    assert sum(line.lstrip().startswith('damping:') for line in out.splitlines()) == 1


def test_an_unknown_name_or_a_cable_with_its_own_value_is_refused():
    text = ('cables:\n  - exit_point: [0, 0, 1]\n    axial_rigidity: 10.0\n'
            'cable_defaults:\n  axial_rigidity: 5.0\n')
    with pytest.raises(ValueError, match='no robot-file key'):
        edit_robot_text(text, {'stiffness': Change(1.0, '')})
    with pytest.raises(ValueError, match='has its own axial_rigidity'):
        edit_robot_text(text, {'axial_rigidity': Change(1.0, '')})
    assert 'damping: 1.0' in edit_robot_text(text, {'damping': Change(1.0, 'x')})   # no cable has one
