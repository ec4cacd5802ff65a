"""Streamed set-points (``desired_sample``): a reference for each, or the last good one held."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from std_msgs.msg import Header

from cdpr_model.control.feedforward import InfeasibleTrajectoryError, sample_feedforward
from cdpr_model.mechanics.robot import Robot
from cdpr_msgs.msg import EndEffectorSample, FeedforwardReference, Status
from cdpr_ros import intra
from cdpr_ros.status import NodeEvent

if TYPE_CHECKING:
    from cdpr_feedforward.feedforward_node import FeedforwardNode

__all__ = ['held_reference', 'on_sample', 'sample_reference']


def sample_reference(robot: Robot, msg: EndEffectorSample, model: str, prev: FeedforwardReference | None,
                     friction_scale: float) -> FeedforwardReference:
    """The reference of one set-point (rigid and elasto-static models); q'_ref by a backward difference.

    Raises:
        InfeasibleTrajectoryError, ValueError: the sample is refused (checked like a trajectory's).
    """
    dt = robot.control.dt_feedforward
    r = sample_feedforward(robot, msg.pose, msg.twist, msg.acceleration, model,
                           None if prev is None else np.array(prev.qd_rg), dt, friction_scale)
    qd_ref = np.zeros_like(r.q_ref) if prev is None else (r.q_ref - np.array(prev.q_ref)) / dt
    m = FeedforwardReference(
        tick=msg.tick, reference_model=model, q_ref=r.q_ref.tolist(), qd_ref=qd_ref.tolist(),
        q_rg=r.q_rg.tolist(), qd_rg=r.qd_rg.tolist(), qdd_rg=r.qdd_rg.tolist(), zeta_rg=r.zeta_rg.tolist(),
        zeta_f=r.zeta_f.tolist(), tensions=r.tensions.tolist(), feasible=True,
    )
    m.header.stamp = msg.header.stamp
    return m


def held_reference(prev: FeedforwardReference, msg: EndEffectorSample) -> FeedforwardReference:
    """The last good reference again for a refused sample's tick, at rest (its speeds and accelerations 0)."""
    held = FeedforwardReference(**{f: getattr(prev, f) for f in prev.get_fields_and_field_types()})
    held.tick = msg.tick
    held.qd_ref = [0.0] * len(prev.q_ref)
    held.qdd_rg = [0.0] * len(prev.q_ref)
    held.header = Header(stamp=msg.header.stamp)     # a new one: prev was sent already
    return held


def on_sample(node: FeedforwardNode, msg: EndEffectorSample) -> None:
    """A streamed set-point: checked like a trajectory; a bad one is dropped and the last good held.

    Nothing while a whole trajectory is streamed (it has priority) or while the node is inactive.
    """
    if node.motion is not None or not node.active:
        return
    try:
        m = sample_reference(node.robot, msg, node.model, node.last_good, node.settings.model_friction_scale)
    except (InfeasibleTrajectoryError, ValueError) as exc:
        node.status.report(Status.WARN, NodeEvent.SAMPLE_REJECTED, f'sample tick {msg.tick}: {exc}',
                           int(msg.tick))
        if node.last_good is not None:
            intra.publish(node.pub, held_reference(node.last_good, msg))
        return
    intra.publish(node.pub, m)
    node.last_good = m
