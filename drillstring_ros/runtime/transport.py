"""The node's DDS transport: UDPv4 only, without Fast DDS shared memory.

With Fast DDS (rmw_fastrtps_cpp, Jazzy's default) every participant listens on shared-memory
ports. A participant opens a port of another one when it first sends to it and checks first
that the port's listener is alive; when that listener has been idle since the last pass of the
port's watchdog, the check fails once and the opening thread sleeps a third of the port's
healthy-check timeout (333 ms by default) before it looks again. Fast DDS opens the port from
its discovery thread while it holds the local writer or reader being matched with a new remote
endpoint, so a client that joins the graph can stop the node's publishing and command taking
for a third of a second (docs/node.md, under load). Over UDP there is no port to open.

:func:`udp_only` sets the environment of this process before ``rclpy.init``, unless the user
configured Fast DDS (a profiles file, ``FASTDDS_BUILTIN_TRANSPORTS``), chose another rmw, or
set ``DRILLSTRING_SIM_SHM=1``.
"""

from __future__ import annotations

from collections.abc import MutableMapping
from pathlib import Path

OPT_OUT = 'DRILLSTRING_SIM_SHM'  # '1': keep Fast DDS' shared-memory transport
LOCALHOST_PROFILE = Path(__file__).with_name('fastdds_localhost_udp.xml')
USER_SETTINGS = (
    'FASTRTPS_DEFAULT_PROFILES_FILE',
    'FASTDDS_DEFAULT_PROFILES_FILE',
    'FASTDDS_BUILTIN_TRANSPORTS',
)


def udp_only(environ: MutableMapping[str, str]) -> str:
    """Make the Fast DDS participant of this process use UDPv4 only, by ``environ`` (read by
    rcl and Fast DDS at ``rclpy.init``); returns what was set ('' when nothing was)."""
    if environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') != 'rmw_fastrtps_cpp':
        return ''
    if environ.get(OPT_OUT) == '1' or any(environ.get(key) for key in USER_SETTINGS):
        return ''
    if environ.get('ROS_LOCALHOST_ONLY') == '1':  # rcl then forces rmw's localhost transports
        return ''
    scope = environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '')
    if scope in ('', 'SUBNET'):  # rmw leaves Fast DDS' builtin transports (UDPv4 and SHM)
        environ['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'
        return 'FASTDDS_BUILTIN_TRANSPORTS=UDPv4'
    if scope == 'LOCALHOST' and not environ.get('ROS_STATIC_PEERS'):
        # rmw adds a shared-memory transport of its own for LOCALHOST: the same participant
        # from a profile instead, which rmw leaves as it is under SYSTEM_DEFAULT
        environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT'
        environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(LOCALHOST_PROFILE)
        return f'FASTRTPS_DEFAULT_PROFILES_FILE={LOCALHOST_PROFILE}'
    return ''
