"""One declaration per parameter: the generated docs, the shipped params file and the experiment's values."""

from pathlib import Path

import pytest
import yaml

from cdpr_bringup_scripts.parameters import NODES, STACK, check_params, check_params_file, node_params, render
from cdpr_bringup_scripts.ros_backend import node_params as run_node_params
from cdpr_model.control.events import Mode
from cdpr_model.control.feedforward import ReferenceModel
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.scenario import SimSettings, build_scenario

ROOT = Path(__file__).resolve().parents[1]


def test_docs_parameters_md_is_generated_from_the_declarations():
    assert (ROOT / 'docs' / 'parameters.md').read_text() == render(), 'stale: run make docs'


def test_every_declaration_is_documented_with_a_description_and_a_valid_default():
    for node in NODES:
        specs = node_params(node)
        assert len({p.name for p in specs}) == len(specs), node            # declared once
        for p in specs:
            assert p.description, (node, p.name)
            assert check_params(node, {p.name: p.default}) == [], (node, p.name)


def test_the_shipped_params_file_names_only_known_parameters_with_valid_values():
    data = yaml.safe_load((ROOT / 'cdpr_bringup_scripts' / 'config' / 'creator.yaml').read_text())
    assert check_params_file(data) == []
    assert {k.rsplit('/', 1)[-1] for k in data} == {n for _, n in STACK}


@pytest.mark.parametrize('values, expected', [
    ({'substeps': -1}, "parameter 'substeps' = -1 outside [0, 1000]"),
    ({'law': 'hooke'}, "parameter 'law' = 'hooke' is unknown; known: eq13, linear"),
    ({'substeps': 'ten'}, "parameter 'substeps' = 'ten' must be of type integer"),
    ({'end_time': float('nan')}, "parameter 'end_time' must be finite"),
    ({'subteps': 10}, "unknown parameter 'subteps'"),
])
def test_a_bad_params_file_entry_is_named(values, expected):
    problems = check_params_file({'/**/elastic_plant': {'ros__parameters': values}})
    assert len(problems) == 1 and expected in problems[0], problems


def test_a_params_file_section_for_an_unknown_node_is_named():
    assert 'no node of this stack' in check_params_file({'/**/pid_control': {'ros__parameters': {}}})[0]


@pytest.mark.parametrize('mode', list(Mode))
def test_the_experiment_passes_only_declared_parameters(mode):
    robot = load_robot('creator')
    sc = build_scenario(robot, SimSettings())
    for package, name in STACK:
        for model in ReferenceModel:
            assert check_params(name, run_node_params(sc, model, mode, package, name)) == [], (name, model)
