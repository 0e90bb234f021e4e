"""The package's layers, read from the sources and from docs/architecture.md: what each folder
may import, that the page names every module and states these rules, and file sizes.

A layer imports only from the layers below it: version, stream and config at the bottom, then
model, analysis, dynamics, studies and recorders, and runtime, ros, commands and the CLI on top.
Nothing outside ros/ imports rclpy or a ROS message package, and every module of ros/ does; the
physics core never imports rerun, mcap, matplotlib or dask. No function takes more
than 12 parameters (the compiled kernels take named records instead).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / 'drillstring_ros'
ARCHITECTURE = PACKAGE.parent / 'docs' / 'architecture.md'
MAX_LINES = 400
MAX_PARAMETERS = 12  # of a function or method, self and cls included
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
    'simulation_interfaces',
    'action_msgs',
}
RECORDING_AND_PLOTTING = {'rerun', 'mcap', 'mcap_ros2', 'matplotlib', 'dask', 'distributed'}
# The package's own layers each folder may import (besides itself), bottom to top.
_CORE = {'version', 'config', 'stream'}
ALLOWED = {
    'version': set(),
    'stream': set(),
    'config': {'stream'},  # the setpoint acceptance rules, checked at load
    'model': {'config'},
    'analysis': _CORE | {'model'},
    'messages': _CORE,
    'dynamics': _CORE | {'model', 'analysis'},
    'controllers': _CORE | {'model', 'analysis'},
    'studies': _CORE | {'model', 'analysis', 'dynamics', 'controllers'},
    'recorders': _CORE | {'messages'},
    'runtime': _CORE | {'model', 'analysis', 'dynamics', 'controllers', 'messages', 'recorders'},
    'ros': _CORE
    | {'model', 'analysis', 'dynamics', 'controllers', 'studies', 'messages', 'recorders'}
    | {'runtime'},
    'commands': _CORE
    | {'model', 'analysis', 'dynamics', 'studies', 'messages', 'recorders', 'runtime'},
    'envs': _CORE | {'model', 'analysis', 'dynamics', 'controllers'},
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
    assert len(entries) <= 17, entries
    for folder in (
        'model',
        'analysis',
        'dynamics',
        'controllers',
        'studies',
        'messages',
        'recorders',
        'runtime',
        'ros',
        'commands',
        'envs',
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


ROS_FOLDER = sorted(p for p in (PACKAGE / 'ros').glob('*.py') if p.name != '__init__.py')


@pytest.mark.parametrize('path', ROS_FOLDER, ids=lambda p: p.name)
def test_each_module_of_ros_imports_ros(path: Path) -> None:
    roots = {module.split('.')[0] for module, _ in imports(path)}
    assert roots & ROS_MODULES, f'ros/{path.name} imports nothing of ROS: it belongs elsewhere'


def architecture_sections() -> tuple[str, str]:
    """(folder table, module list) of docs/architecture.md."""
    text = ARCHITECTURE.read_text(encoding='utf-8')
    table = text.split('## Folders and their import rules', 1)[1].split('\n## ', 1)[0]
    modules = text.split('\n## Modules', 1)[1].split('\n## ', 1)[0]
    return table, modules


def test_the_architecture_page_states_the_folder_rules() -> None:
    table, _ = architecture_sections()
    rules = {}
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip().strip('|').split('|')]
        if len(cells) == 3 and cells[0].startswith('`'):
            folder = cells[0].strip('`').removesuffix('/').removesuffix('.py')
            rules[folder] = set(re.findall(r'`([a-z_]+)`', cells[2]))
    assert rules == ALLOWED


def test_the_architecture_page_names_every_module_by_its_path() -> None:
    _, modules = architecture_sections()
    named = set(re.findall(r'^- `([a-z_/]+\.py)`:', modules, flags=re.MULTILINE))
    present = {
        str(p.relative_to(PACKAGE)) for p in sources() if p.name != '__init__.py'
    } | {'__init__.py'}
    assert sorted(present - named) == [], 'modules without a line in docs/architecture.md'
    assert sorted(named - present) == [], 'lines of docs/architecture.md naming no module'


def parameter_count(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """The parameters a function declares: positional, keyword-only, *args and **kwargs."""
    a = node.args
    named = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
    return named + (a.vararg is not None) + (a.kwarg is not None)


def test_parameter_count_counts_every_kind() -> None:
    tree = ast.parse('def f(a, /, b, *c, d, e=1, **g): pass')
    assert parameter_count(tree.body[0]) == 6


@pytest.mark.parametrize('path', sources(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_function_takes_more_than_12_parameters(path: Path) -> None:
    tree = ast.parse(path.read_text(encoding='utf-8'))
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            count = parameter_count(node)
            assert count <= MAX_PARAMETERS, f'{path.name}:{node.lineno} {node.name}: {count}'
