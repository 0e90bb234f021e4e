"""The package's layers, read from the sources: what each folder may import, and file sizes.

A layer imports only from the layers below it (docs/architecture.md): config and stream at the
bottom, then model, dynamics, studies and recorders, and ros, commands and the CLI on top.
Nothing outside ros/ imports rclpy or a ROS message package; the physics core (model/,
dynamics/) never imports rerun, mcap, matplotlib or dask.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / 'drillstring_ros'
MAX_LINES = 400
ROS_MODULES = {
    'rclpy',
    'rcl_interfaces',
    'builtin_interfaces',
    'std_msgs',
    'std_srvs',
    'diagnostic_msgs',
    'rosgraph_msgs',
    'drillstring_msgs',
    'geometry_msgs',
    'visualization_msgs',
    'nav_msgs',
    'tf2_msgs',
}
RECORDING_AND_PLOTTING = {'rerun', 'mcap', 'mcap_ros2', 'matplotlib', 'dask', 'distributed'}
# The package's own layers each folder may import (besides itself), bottom to top.
_CORE = {'version', 'config', 'stream'}
ALLOWED = {
    'version': set(),
    'config': set(),
    'stream': set(),
    'model': {'config'},
    'analysis': _CORE | {'model'},
    'messages': _CORE,
    'dynamics': _CORE | {'model', 'analysis'},
    'controllers': _CORE | {'model', 'analysis'},
    'studies': _CORE | {'model', 'analysis', 'dynamics', 'controllers'},
    'recorders': _CORE | {'messages'},
    'runtime': _CORE
    | {'model', 'analysis', 'dynamics', 'controllers', 'messages', 'recorders'},
    'ros': _CORE
    | {'model', 'analysis', 'dynamics', 'controllers', 'studies', 'messages', 'recorders'}
    | {'runtime'},
    'commands': _CORE
    | {'model', 'analysis', 'dynamics', 'studies', 'messages', 'recorders', 'runtime'},
    'cli': _CORE | {'commands'},
}
TOP_LEVEL: set[str] = set()  # names any layer may import from the package root: none


def layer_of(path: Path) -> str:
    parts = path.relative_to(PACKAGE).with_suffix('').parts
    return parts[0]


def sources() -> list[Path]:
    return sorted(
        p for p in PACKAGE.rglob('*.py') if p.name != '__init__.py' or p.parent != PACKAGE
    )


def imports(path: Path) -> list[tuple[str, list[str]]]:
    """(module, imported names) of every import statement of a file."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
        if isinstance(node, ast.Import):
            out.extend((alias.name, []) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.append((node.module, [alias.name for alias in node.names]))
    return out


def package_layers(module: str, names: list[str]) -> set[str]:
    """The package layers an import reaches (empty for third-party modules)."""
    parts = module.split('.')
    if parts[0] != 'drillstring_ros':
        return set()
    if len(parts) > 1:
        return {parts[1]}
    return {n for n in names if n not in TOP_LEVEL}


def test_the_package_has_about_ten_entries_each_a_concept() -> None:
    entries = sorted(
        p.name for p in PACKAGE.iterdir() if p.name not in ('__pycache__', '__init__.py')
    )
    assert len(entries) <= 16, entries
    for folder in (
        'model', 'analysis', 'dynamics', 'controllers', 'studies', 'messages', 'recorders',
        'runtime', 'ros', 'commands',
    ):
        assert (PACKAGE / folder / '__init__.py').is_file(), folder


@pytest.mark.parametrize('path', sources(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_each_module_imports_only_from_the_layers_below(path: Path) -> None:
    layer = layer_of(path)
    allowed = ALLOWED.get(layer)
    assert allowed is not None, f'{layer}: a folder without a rule in docs/architecture.md'
    for module, names in imports(path):
        root = module.split('.')[0]
        if layer != 'ros':
            assert root not in ROS_MODULES, f'{module} imported outside ros/'
        if layer in ('model', 'analysis', 'dynamics', 'controllers', 'config', 'stream'):
            assert root not in RECORDING_AND_PLOTTING, f'{module} imported by the core'
        reached = package_layers(module, names) - {layer}
        assert reached <= allowed, f'{layer} imports {sorted(reached - allowed)} via {module}'


@pytest.mark.parametrize('path', sources(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_is_longer_than_400_lines(path: Path) -> None:
    lines = len(path.read_text(encoding='utf-8').splitlines())
    assert lines <= MAX_LINES, f'{path.name}: {lines} lines'
