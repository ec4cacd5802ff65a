"""The ros2_control joint interface's rules, offline: names, orders, stamps, ticks, unnamed commands."""

import numpy as np
import pytest

from cdpr_model.control.events import Event, Mode
from cdpr_model.control.joint_interface import (
    JointEvent,
    JointNamesError,
    JointOrder,
    JointReading,
    JointStateReader,
    effort_command,
)
from cdpr_model.control.plant_supervisor import ForeignCommands, PlantSettings, PlantSupervisor
from cdpr_model.mechanics.robot import RobotFileError, load_robot, robot_from_dict

ROBOT = ('winch_1', 'winch_2', 'winch_3')


def test_joint_names_default_to_the_papers_numbering_and_can_be_set_per_cable():
    assert load_robot('creator').joint_names == ROBOT
    assert load_robot('spatial8').joint_names == tuple(f'winch_{i}' for i in range(1, 9))
    import yaml
    data = yaml.safe_load(open(load_robot('creator').source))
    data['cables'][1]['joint'] = 'north'
    assert robot_from_dict(data).joint_names == ('winch_1', 'north', 'winch_3')
    data['cables'][2]['joint'] = 'north'
    with pytest.raises(RobotFileError, match=r"cables\[2\].joint: joint name 'north' is used by another"):
        robot_from_dict(data)
    data['cables'][2]['joint'] = ' '
    with pytest.raises(RobotFileError, match=r'cables\[2\].joint must be a non-empty name'):
        robot_from_dict(data)


def test_an_order_maps_both_ways_and_names_what_is_wrong():
    order = JointOrder.of(ROBOT, ['winch_3', 'winch_1', 'winch_2'])
    assert order.to_robot([30.0, 10.0, 20.0]).tolist() == [10.0, 20.0, 30.0]
    assert order.from_robot(np.array([10.0, 20.0, 30.0])) == [30.0, 10.0, 20.0]
    assert JointOrder.of(ROBOT, []).names == ROBOT
    for names, text in ((['winch_1', 'winch_2'], "missing ['winch_3']"),
                        (['winch_1', 'winch_2', 'winch_3', 'gripper'], "unknown ['gripper']"),
                        (['winch_1', 'winch_2', 'winch_3', 'winch_3'], "repeated ['winch_3']")):
        with pytest.raises(JointNamesError, match=text.replace('[', r'\[').replace(']', r'\]')):
            JointOrder.of(ROBOT, names)


def _read(reader, names, stamp, now, engaged=True, values=(1.0, 2.0, 3.0)):
    n = len(names)
    return reader.read(names, list(values)[:n], [0.1] * n, [0.5] * n, stamp, now, engaged)


def test_joint_states_are_matched_by_name_and_numbered_from_their_stamps():
    r = JointStateReader(ROBOT, 0.001, 0.1)
    got = _read(r, ['winch_3', 'winch_1', 'winch_2'], 100.0, 100.001, engaged=False, values=(3.0, 1.0, 2.0))
    assert isinstance(got, JointReading) and got.tick == 0
    assert got.arrays == {'position': [1.0, 2.0, 3.0], 'velocity': [0.1] * 3, 'applied_torque': [0.5] * 3}
    # until the controller engages every state is tick 0, then ticks count from the last of them
    assert _read(r, list(ROBOT), 100.5, 100.5, engaged=False).tick == 0
    assert _read(r, list(ROBOT), 100.5011, 100.502).tick == 1
    assert _read(r, list(ROBOT), 100.5034, 100.504).tick == 3           # a lost state: a gap of ticks
    assert _read(r, list(ROBOT), 100.5036, 100.504).tick == 4           # jitter: at least one tick ahead
    assert _read(r, list(ROBOT), 100.5050, 100.506).tick == 5           # and back on the grid, no drift


def test_a_missing_unknown_or_repeated_joint_a_short_array_and_a_bad_stamp_are_refused_by_name():
    r = JointStateReader(ROBOT, 0.001, 0.1)                          # every rejection reported
    assert _read(r, list(ROBOT), 10.0, 10.0).tick == 0
    cases = [
        (['winch_1', 'winch_2'], 10.01, 10.01, JointEvent.JOINT_MISSING, "lacks joints ['winch_3']"),
        (['winch_1', 'winch_2', 'winch_2'], 10.01, 10.01, JointEvent.JOINT_MISSING,
         "repeats joints ['winch_2']"),
        (['winch_1', 'winch_2', 'winch_3', 'gripper'], 10.01, 10.01, JointEvent.JOINT_UNKNOWN, "['gripper']"),
        (list(ROBOT), 9.5, 10.01, JointEvent.STATE_TOO_OLD, '0.510 s old'),
        (list(ROBOT), 10.5, 10.01, JointEvent.STATE_TOO_OLD, 'ahead of this node'),
        (list(ROBOT), 10.0, 10.01, JointEvent.STATE_TOO_OLD, 'not newer'),
    ]
    for names, stamp, now, event, text in cases:
        got = r.read(names, [1.0] * len(names), [0.0] * len(names), [0.0] * len(names), stamp, now)
        assert isinstance(got, list) and len(got) == 1 and got[0].event is event and text in got[0].message
    got = r.read(list(ROBOT), [1.0, 2.0, 3.0], [0.0] * 3, [0.0, 0.0], 10.01, 10.01)
    assert got[0].event is Event.INPUT_REJECTED and 'effort has 2 values for 3 names' in got[0].message
    got = r.read(list(ROBOT), [1.0, 2.0], [0.0] * 3, [0.0] * 3, 10.01, 10.01)
    assert got[0].event is Event.INPUT_REJECTED and 'position has 2 values for 3 names' in got[0].message
    got = r.read(['winch_3', 'winch_1', 'winch_2'], [3.0, float('nan'), 2.0], [], [], 10.01, 10.01)
    assert got[0].event is Event.INPUT_REJECTED and "position of ['winch_1'] is not finite" in got[0].message
    assert r.tick == 0 and r.rejected == 9                              # nothing taken


@pytest.mark.parametrize('missing', ['nan', 'empty'])
def test_velocities_the_hardware_does_not_export_are_estimated_from_the_positions_and_said_once(missing):
    # joint_state_broadcaster publishes NaN for an interface the hardware lacks; newer ones may send none
    r = JointStateReader(ROBOT, 0.001, 0.1)
    none = [float('nan')] * 3 if missing == 'nan' else []
    first = r.read(ROBOT, [1.0, 2.0, 3.0], none, [0.5] * 3, 10.0, 10.0)
    assert isinstance(first, JointReading) and first.arrays['velocity'] == [0.0, 0.0, 0.0]
    assert [x.event for x in first.reports] == [JointEvent.VELOCITY_ESTIMATED]
    assert 'backward difference' in first.reports[0].message and '0.0005 s' in first.reports[0].message
    second = r.read(ROBOT, [1.002, 1.999, 3.0], none, [0.5] * 3, 10.002, 10.002)
    assert np.allclose(second.arrays['velocity'], [1.0, -0.5, 0.0]) and second.reports == ()   # said once
    # one joint only: its velocity estimated, the others taken as sent; the change said
    third = r.read(ROBOT, [1.003, 1.999, 3.0], [7.0, float('nan'), 9.0], [0.5] * 3, 10.003, 10.003)
    assert np.allclose(third.arrays['velocity'], [7.0, 0.0, 9.0])
    assert "['winch_2']" in third.reports[0].message
    assert r.read(ROBOT, [1.0] * 3, [0.0] * 3, [0.5] * 3, 10.004, 10.004).reports == ()    # back: nothing


@pytest.mark.parametrize('missing', ['nan', 'empty', 'one nan'])
def test_efforts_the_hardware_does_not_export_leave_the_applied_torque_to_the_supervisor_said_once(missing):
    r = JointStateReader(ROBOT, 0.001, 0.1)
    none = {'nan': [float('nan')] * 3, 'empty': [], 'one nan': [0.5, float('nan'), 0.5]}[missing]
    first = r.read(ROBOT, [1.0, 2.0, 3.0], [0.0] * 3, none, 10.0, 10.0)
    assert first.arrays['applied_torque'] is None
    assert [x.event for x in first.reports] == [JointEvent.EFFORT_UNAVAILABLE]
    assert r.read(ROBOT, [1.0, 2.0, 3.0], [0.0] * 3, none, 10.001, 10.001).reports == ()
    back = r.read(ROBOT, [1.0, 2.0, 3.0], [0.0] * 3, [0.5] * 3, 10.002, 10.002)
    assert back.arrays['applied_torque'] == [0.5] * 3 and back.reports == ()


def test_effort_commands_are_reordered_and_a_wrong_length_is_refused():
    order = JointOrder.of(ROBOT, ['winch_2', 'winch_3', 'winch_1'])
    assert effort_command([2.0, 3.0, 1.0], order, 7).tolist() == [1.0, 2.0, 3.0]
    bad = effort_command([1.0, 2.0], order, 7)
    assert bad.event is Event.COMMAND_REJECTED and "2 values for the 3 joints ['winch_2'" in bad.message


def _plant(foreign=ForeignCommands.IGNORE):
    s = PlantSettings(Mode.FREE_RUN, 3, 1, 0.001, controller='/c', foreign_commands=foreign,
                      named_commands=False)
    return PlantSupervisor(s, np.zeros(3), 0.0)


def test_unnamed_commands_apply_from_the_next_tick_the_newest_winning():
    sup = _plant()
    sup.on_command(None, [1.0, 1.0, 1.0], False, 0.0, None)
    sup.start(0.0)
    assert sup.tick(0.0).torque.tolist() == [0.0, 0.0, 0.0]             # tick 0: the start torque
    sup.on_command(None, [2.0, 2.0, 2.0], False, 0.001, None)
    sup.on_command(None, [3.0, 3.0, 3.0], False, 0.0015, None)
    assert sup.tick(0.002).torque.tolist() == [3.0, 3.0, 3.0] and sup.late == 0
    assert sup.tick(0.003).torque.tolist() == [3.0, 3.0, 3.0] and sup.late == 1   # none came: held, late


def test_a_second_publisher_of_unnamed_commands_is_an_error_and_brakes_if_asked():
    sup = _plant()
    [r] = sup.check_publishers(['/c', '/rogue'])
    assert r.event is Event.MULTIPLE_COMMAND_PUBLISHERS and 'all are applied' in r.message
    assert not sup.estopped
    sup = _plant(ForeignCommands.BRAKE)
    reports = sup.check_publishers(['/c', '/rogue'])
    assert [r.event for r in reports] == [Event.MULTIPLE_COMMAND_PUBLISHERS, Event.ESTOP] and sup.estopped


# ------------------------------------------------------------- the loop over ros2_control, simulated time

def test_over_ros2_control_topics_the_loop_tracks_the_motion_whatever_the_joint_orders():
    # The foreign-robot process test checks the wiring; how closely the loop follows the motion through
    # joint_states and unnamed efforts is judged here, where no scheduler decides which tick is late.
    from test_supervision import DELAY, DT, INPUTS, PLANT, SC  # CREATOR, elasto-static

    from cdpr_model.control.controller_io import ControllerSettings
    from cdpr_model.study.outage import Faults, simulate_supervised

    def loop(state_order, command_order):
        orders = (JointOrder.of(ROBOT, state_order), JointOrder.of(ROBOT, command_order))
        unnamed = PlantSettings(Mode.FREE_RUN, 3, DELAY, DT, named_commands=False)
        return simulate_supervised(SC, PLANT, INPUTS, SC.y0, SC.zeta0, unnamed,
                                   ControllerSettings(Mode.FREE_RUN), Faults(), joint_orders=orders)

    straight = loop(ROBOT, ROBOT)
    mixed = loop(['winch_3', 'winch_1', 'winch_2'], ['winch_2', 'winch_3', 'winch_1'])
    assert straight.reports == [] and mixed.reports == []
    assert np.array_equal(mixed.states, straight.states)          # the orders change nothing at all
    cdpr = simulate_supervised(SC, PLANT, INPUTS, SC.y0, SC.zeta0, PlantSettings(Mode.FREE_RUN, 3, DELAY, DT),
                               ControllerSettings(Mode.FREE_RUN), Faults())
    poses = slice(2 * PLANT.n, 2 * PLANT.n + PLANT.dof)              # the platform's pose in a state
    apart = np.linalg.norm(mixed.states[:, poses] - cdpr.states[:, poses], axis=1)
    end = np.linalg.norm(mixed.states[-1, poses] - SC.trajectory.pose[-1])
    print(f'ros2_control against cdpr: {apart.max() * 1e6:.1f} um apart at most, end {end * 1e6:.3f} um off')
    # measured 8.3 um: unnamed efforts apply from the next tick on, the cdpr commands j_beta ticks later
    assert apart.max() < 20e-6 and end < 1e-6 and mixed.slack_ticks.size == 0 and not mixed.braked.any()


_LOOPS: dict = {}        # unexported -> its supervised loop


@pytest.mark.parametrize('unexported', [('effort',), ('velocity',), ('velocity', 'effort')])
def test_hardware_that_exports_no_effort_or_no_velocity_is_driven_through_the_motion(unexported):
    # joint_state_broadcaster's NaN for what the hardware lacks: the commands stand in for the efforts,
    # a backward difference of the positions for the velocities
    from test_supervision import DELAY, DT, INPUTS, PLANT, SC  # CREATOR, elasto-static

    from cdpr_model.control.controller_io import ControllerSettings
    from cdpr_model.study.outage import Faults, simulate_supervised

    orders = (JointOrder.of(ROBOT, ['winch_3', 'winch_1', 'winch_2']), JointOrder.of(ROBOT, ROBOT))
    unnamed = PlantSettings(Mode.FREE_RUN, 3, DELAY, DT, named_commands=False)

    def loop(missing):
        if missing not in _LOOPS:             # the full interface: once for the three cases
            _LOOPS[missing] = simulate_supervised(SC, PLANT, INPUTS, SC.y0, SC.zeta0, unnamed,
                                                  ControllerSettings(Mode.FREE_RUN), Faults(),
                                                  joint_orders=orders, unexported=missing)
        return _LOOPS[missing]

    full, log = loop(()), loop(unexported)
    said = {'effort': JointEvent.EFFORT_UNAVAILABLE, 'velocity': JointEvent.VELOCITY_ESTIMATED}
    assert sorted(r.event for _, r in log.reports) == sorted(said[u] for u in unexported)     # once each
    poses = slice(2 * PLANT.n, 2 * PLANT.n + PLANT.dof)
    apart = np.linalg.norm(log.states[:, poses] - full.states[:, poses], axis=1).max()
    end = np.linalg.norm(log.states[-1, poses] - SC.trajectory.pose[-1])
    print(f'{unexported}: {apart * 1e6:.2f} um from the full interface, end {end * 1e6:.4f} um off')
    # measured 5.6 um (effort), 6.7 um (velocity, both): the estimate lags half a tick
    assert apart < 20e-6 and end < 1e-6 and log.slack_ticks.size == 0 and log.tensions.min() > 0.0
