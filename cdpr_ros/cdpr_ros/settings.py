"""Parameters shared by several nodes (one declaration, one validation)."""

from __future__ import annotations

from cdpr_model.mechanics.elastic import CableLaw
from cdpr_model.mechanics.tension_distribution import TensionMethod
from cdpr_model.reference.scenario import SimSettings
from cdpr_model.simulation.plant import Friction
from cdpr_ros.params import Param

MODEL_PARAMS = [
    Param('law', 'eq13', 'cable law of the elastic model', choices=tuple(CableLaw)),
    Param('substeps', 0, "RK4 sub-steps per feedback tick (0: the robot file's control.substeps)",
          low=0, high=1000),
    Param('tension_method', 'auto', 'tension distribution method (Eq. 5)', choices=tuple(TensionMethod)),
    Param(
        'model_friction',
        'literal',
        "friction law the controller's model assumes (Eq. 9)",
        choices=tuple(Friction),
    ),
]


def sim_settings(values: dict) -> SimSettings:
    """SimSettings from declared parameter values."""
    return SimSettings(
        friction=values['model_friction'],
        model_friction=values['model_friction'],
        law=values['law'],
        substeps=int(values['substeps']),
        tension_method=values['tension_method'],
    )
