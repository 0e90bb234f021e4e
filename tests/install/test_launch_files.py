"""launch/*.launch.py, read with ast (launch and launch_ros are not installable here): they parse,
start executables the package installs, set parameters of the node's parameter table with its
defaults and types, and use only launch arguments they (or the files they include) declare."""

from __future__ import annotations

import ast
from importlib import metadata

import pytest
import yaml
from conftest import REPO, VENV

LAUNCH = REPO / 'launch'
LAUNCH_FILES = ('sim.launch.py', 'sim_with_controller.launch.py', 'startup.launch.py')
PARAMS = yaml.safe_load((REPO / 'drillstring_ros' / 'params' / 'sim.yaml').read_text())
(SIM_NODE,) = PARAMS
SIM_PARAMETERS = PARAMS[SIM_NODE]['ros__parameters']
NODE_ARGUMENTS = {'config_file', 'mcap_path', 'rerun', 'rrd_path', 'real_time_factor', 'duration'}
CONTROLLER = 'softtorque'


def tree(name: str) -> ast.Module:
    return ast.parse((LAUNCH / name).read_text(), name)


def calls(module: ast.Module, function: str) -> list[ast.Call]:
    found = []
    for node in ast.walk(module):
        if isinstance(node, ast.Call):
            callee = node.func
            name = callee.attr if isinstance(callee, ast.Attribute) else getattr(callee, 'id', '')
            if name == function:
                found.append(node)
    return found


def keyword(call: ast.Call, name: str) -> object:
    value = next(k.value for k in call.keywords if k.arg == name)
    return ast.literal_eval(value)


def node_arguments(module: ast.Module) -> dict[str, tuple[str, str]]:
    """NODE_ARGUMENTS of sim.launch.py: name -> (default, name of the value type)."""
    for node in module.body:
        if isinstance(node, ast.Assign) and node.targets[0].id == 'NODE_ARGUMENTS':
            return {
                ast.literal_eval(k): (ast.literal_eval(v.elts[0]), v.elts[1].id)
                for k, v in zip(node.value.keys, node.value.values, strict=True)
            }
    return {}


def included(module: ast.Module) -> list[str]:
    """Launch files a file includes (the last path component of each source)."""
    names = []
    for call in calls(module, 'PythonLaunchDescriptionSource'):
        last = call.args[0].values[-1] if isinstance(call.args[0], ast.JoinedStr) else call.args[0]
        names.append(ast.literal_eval(last).rsplit('/', 1)[-1])
    return names


def declared(name: str) -> set[str]:
    module = tree(name)
    names = {
        ast.literal_eval(c.args[0])
        for c in calls(module, 'DeclareLaunchArgument')
        if isinstance(c.args[0], ast.Constant)
    }
    names |= set(node_arguments(module))
    for other in included(module):
        names |= declared(other)
    return names


def installed_executables() -> set[str]:
    """What `ros2 run drillstring_ros NAME` finds: lib/drillstring_ros and the console scripts
    (colcon installs those into lib/drillstring_ros too)."""
    scripts = metadata.distribution('drillstring_ros').entry_points
    names = {ep.name for ep in scripts if ep.group == 'console_scripts'}
    return names | {p.name for p in (VENV / 'lib' / 'drillstring_ros').iterdir()}


@pytest.mark.parametrize('name', LAUNCH_FILES)
def test_the_launch_file_parses_and_defines_generate_launch_description(name: str) -> None:
    functions = [n.name for n in tree(name).body if isinstance(n, ast.FunctionDef)]
    assert 'generate_launch_description' in functions


@pytest.mark.parametrize('name', LAUNCH_FILES)
def test_every_launch_configuration_is_a_declared_argument(name: str) -> None:
    used = {
        ast.literal_eval(c.args[0])
        for c in calls(tree(name), 'LaunchConfiguration')
        if isinstance(c.args[0], ast.Constant)
    }
    assert used and used <= declared(name), used - declared(name)


@pytest.mark.parametrize('name', LAUNCH_FILES)
def test_included_launch_files_exist(name: str) -> None:
    for other in included(tree(name)):
        assert (LAUNCH / other).is_file(), other


def test_the_sim_node_gets_its_launch_arguments_with_the_table_defaults_and_types() -> None:
    arguments = node_arguments(tree('sim.launch.py'))
    assert set(arguments) == NODE_ARGUMENTS
    for parameter, (default, type_name) in arguments.items():
        value = SIM_PARAMETERS[parameter]
        assert type(value).__name__ == type_name, parameter
        assert type(value)(default) == value, parameter
    (sim,) = calls(tree('sim.launch.py'), 'Node')
    assert keyword(sim, 'executable') == 'sim'
    assert SIM_NODE == f'/**/{keyword(sim, "name")}'  # the file applies in any namespace


def test_the_default_params_file_is_the_installed_parameter_table() -> None:
    params_file = next(
        c
        for c in calls(tree('sim.launch.py'), 'DeclareLaunchArgument')
        if ast.literal_eval(c.args[0]) == 'params_file'
    )
    default = next(k.value for k in params_file.keywords if k.arg == 'default_value')
    assert ast.literal_eval(default.values[-1]) == '/config/sim.yaml'
    assert (VENV / 'share' / 'drillstring_ros' / 'config' / 'sim.yaml').is_file()


def test_the_controller_can_be_turned_off() -> None:
    module = tree('sim_with_controller.launch.py')
    nodes = {keyword(n, 'executable'): n for n in calls(module, 'Node')}
    assert set(nodes) == {CONTROLLER} and included(module) == ['sim.launch.py']
    condition = next(k.value for k in nodes[CONTROLLER].keywords if k.arg == 'condition')
    (argument,) = calls(condition, 'LaunchConfiguration')
    assert ast.literal_eval(argument.args[0]) == 'controller'


def test_the_controller_runs_on_sim_time_with_the_sims_configuration_file() -> None:
    (node,) = calls(tree('sim_with_controller.launch.py'), 'Node')
    (parameters,) = next(k.value for k in node.keywords if k.arg == 'parameters').elts
    given = dict(
        zip((ast.literal_eval(k) for k in parameters.keys), parameters.values, strict=True)
    )
    assert set(given) == {'use_sim_time', 'config'}
    assert ast.literal_eval(given['use_sim_time']) is True
    (argument,) = calls(given['config'], 'LaunchConfiguration')
    assert ast.literal_eval(argument.args[0]) == 'config_file'
    source = ast.parse((REPO / 'drillstring_ros' / 'ros' / 'softtorque.py').read_text())
    assert 'config' in {ast.literal_eval(c.args[0]) for c in calls(source, 'declare_parameter')}


@pytest.mark.parametrize('name', LAUNCH_FILES)
def test_the_launched_executables_are_installed(name: str) -> None:
    installed = installed_executables()
    for node in calls(tree(name), 'Node'):
        executable = keyword(node, 'executable')
        assert executable in installed, executable


@pytest.mark.parametrize('name', LAUNCH_FILES)
def test_the_launch_files_are_installed_into_share(name: str) -> None:
    installed = VENV / 'share' / 'drillstring_ros' / 'launch' / name
    assert installed.read_text() == (LAUNCH / name).read_text()


def test_the_startup_sequence_runs_the_driller_and_the_autodriller_on_its_files() -> None:
    module = tree('startup.launch.py')
    nodes = {keyword(n, 'executable'): n for n in calls(module, 'Node')}
    assert set(nodes) == {'driller', 'autodriller'} and included(module) == ['sim.launch.py']
    for name in ('startup_config.yaml', 'startup_schedule.yaml'):
        assert (REPO / 'drillstring_ros' / 'params' / name).is_file(), name
        assert (VENV / 'share' / 'drillstring_ros' / 'config' / name).is_file(), name


def test_the_startup_configuration_loads() -> None:
    from drillstring_ros.config import default_dict, load_config

    if 'hoisting' not in default_dict():
        pytest.skip('hoisting, operation.start and formation come with the rig dynamics')
    cfg = load_config(REPO / 'drillstring_ros' / 'params' / 'startup_config.yaml')
    assert cfg.hoisting.model == 'block' and cfg.operation.start == 'off_bottom'
    assert cfg.operation.off_bottom_clearance == 1.0
    (layer,) = cfg.formation.layers
    assert (layer.a1, layer.a2, layer.a3) == (
        cfg.bit_rock.a1 / 2.0,
        cfg.bit_rock.a2 / 2.0,
        cfg.bit_rock.a3 / 2.0,
    )
