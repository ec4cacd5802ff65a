"""cdpr_model's layers import only the layers before them, and no ROS."""

import ast
from pathlib import Path

LAYERS = ['mechanics', 'control', 'simulation', 'reference', 'study']     # each may import the ones before it
ROOT = Path(__file__).parents[1] / 'cdpr_model' / 'cdpr_model'      # the source tree


def _imports(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield node.module


def test_every_module_is_in_a_layer_and_imports_only_the_layers_before_it():
    found = 0
    for i, layer in enumerate(LAYERS):
        allowed = set(LAYERS[:i + 1])
        for path in sorted((ROOT / layer).glob('*.py')):
            found += 1
            for name in _imports(path):
                assert not name.startswith(('rclpy', 'cdpr_ros', 'cdpr_msgs')), (path.name, name)
                if name.startswith('cdpr_model.'):
                    target = name.split('.')[1]
                    assert target in allowed, f'{layer}/{path.name} imports {name}'
    assert found >= 20
    assert sorted(p.name for p in ROOT.glob('*.py')) == ['__init__.py']       # no module outside a layer
