"""The ``--help`` text of the node executables, without ROS: parameters (from the table of
:mod:`~drillstring_ros.runtime.options`, with units and ranges), topics, services, exit codes.

``drillstring-sim --help`` (or ``-h``, anywhere on the command line) prints it and exits 0
before rclpy is initialized: nothing is started.
"""

from __future__ import annotations

import textwrap
from collections.abc import Iterable, Sequence

from drillstring_ros.messages import schemas
from drillstring_ros.runtime.options import NOW, RESET, SPECS, ParamSpec

EXIT_OK, EXIT_STARTUP = 0, 2  # a controller's: shut down by a signal, a bad start-up

HELP_FLAGS = ('-h', '--help')
WIDTH = 99
WHEN = {NOW: 'applies at once', RESET: 'applies at the next ~/reset', 'start': 'read-only'}
# The topics the node subscribes to; it publishes the others of schemas.TOPICS.
SUBSCRIBED = (schemas.SPEED_CMD, schemas.WOB_CMD, schemas.BLOCK_CMD)
# The node's services beside rclpy's parameter services: name, type, what it does.
SERVICES = (
    ('~/reset', 'std_srvs/srv/Trigger', 'a new realization from the initial state'),
    ('~/pause', 'std_srvs/srv/SetBool', 'pause (true) or resume (false) the stepping'),
    ('~/step', 'drillstring_msgs/srv/Step', 'advance N control periods while paused'),
    ('~/get_simulator_features', 'simulation_interfaces/srv/GetSimulatorFeatures', 'features'),
    ('~/get_simulation_state', 'simulation_interfaces/srv/GetSimulationState', 'the state'),
    (
        '~/set_simulation_state',
        'simulation_interfaces/srv/SetSimulationState',
        'play, pause, stop, quit',
    ),
    ('~/step_simulation', 'simulation_interfaces/srv/StepSimulation', 'N control periods, paused'),
    ('~/reset_simulation', 'simulation_interfaces/srv/ResetSimulation', 'reset time and/or state'),
    (
        '~/simulate_steps',
        'simulation_interfaces/action/SimulateSteps',
        'the action: steps with feedback',
    ),
)


def wants_help(argv: Sequence[str]) -> bool:
    """Whether a command line (program name first) asks for the usage text."""
    return any(arg in HELP_FLAGS for arg in argv[1:])


def _wrapped(head: str, text: str) -> list[str]:
    head_lines = textwrap.wrap(head, WIDTH - 2, subsequent_indent='    ')
    body = textwrap.wrap(text, WIDTH - 6)
    return [f'  {line}' for line in head_lines] + [f'      {line}' for line in body]


def _range(spec: ParamSpec) -> str:
    if spec.choices:
        return 'one of ' + ', '.join(spec.choices)
    if spec.low is not None:
        return f'in [{spec.low:g}, {spec.high:g}]'
    return ''


def parameter_lines(specs: Iterable[ParamSpec]) -> list[str]:
    """One entry per parameter: name, type, default, range, when it applies, its text."""
    lines = []
    for spec in specs:
        default = 'from the configuration' if spec.default is None else repr(spec.default)
        facts = [spec.kind.__name__, f'default {default}', _range(spec), WHEN[spec.applies]]
        lines += _wrapped(f'{spec.name} ({", ".join(f for f in facts if f)})', spec.description)
    return lines


def topic_lines(topics: Iterable[schemas.Topic]) -> list[str]:
    """One line per topic: its name (relative to the namespace unless global) and type."""
    return [f'  {t.node_name:<24} {t.msgtype}' for t in topics]


def sim_usage() -> str:
    """The usage text of the simulator node (``drillstring-sim``, ``ros2 run drillstring_ros
    sim``)."""
    from drillstring_ros.recorders.output import EXIT_RECORDING
    from drillstring_ros.runtime.stepping import EXIT_SOLVER

    exit_codes = (
        (EXIT_OK, 'normal end (duration reached, SIGINT or SIGTERM)'),
        (EXIT_SOLVER, 'the solver failed'),
        (EXIT_STARTUP, 'a bad parameter, configuration or recording path at start-up'),
        (
            EXIT_RECORDING,
            'the run completed but a recording failed mid-run (disk full): the MCAP stays '
            'complete and readable up to shortly before the error',
        ),
    )
    published = [t for t in schemas.TOPICS if t not in SUBSCRIBED]
    lines = [
        'usage: drillstring-sim [-h] [--ros-args [-p NAME:=VALUE ...] [--params-file FILE] '
        '[-r __ns:=/NS]]',
        '       ros2 run drillstring_ros sim [-h] [--ros-args ...]',
        '',
        'The drill-string simulator as the ROS 2 node drillstring_sim: paced to wall time by '
        'real_time_factor,',
        'commanded on top_drive/speed_cmd and drawworks/wob_cmd, recorded to MCAP and rerun '
        'while it runs.',
        'A recording of a killed node is made complete by `drillstring recover FILE.mcap`.',
        '',
        'Parameters (--ros-args -p NAME:=VALUE; SI units):',
        *parameter_lines(SPECS),
        '',
        'Topics published (relative names follow the namespace):',
        *topic_lines(published),
        '',
        'Topics subscribed:',
        *topic_lines(SUBSCRIBED),
        '',
        'Services:',
        *(f'  {name:<24} {kind}: {text}' for name, kind, text in SERVICES),
        '',
        'Exit codes:',
        *(f'  {code}  {text}' for code, text in exit_codes),
    ]
    return '\n'.join(lines) + '\n'


def controller_usage(program: str, doc: str) -> str:
    """The usage text of a controller node ``program`` from its module docstring ``doc``
    (what it does, its topics and parameters)."""
    lines = [
        f'usage: {program} [-h] [--ros-args [-p NAME:=VALUE ...] [-r __ns:=/NS]]',
        '',
        textwrap.dedent(doc).strip(),
        '',
        'Exit codes: 0 shut down by SIGINT or SIGTERM, 2 a bad parameter or file at start-up.',
    ]
    return '\n'.join(lines) + '\n'
