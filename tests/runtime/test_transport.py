"""The node's DDS transport settings (drillstring_ros/runtime/transport.py): UDPv4 only, unless the
user configured Fast DDS or chose another rmw. The node tests run the node with them."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from drillstring_ros.runtime.transport import LOCALHOST_PROFILE, OPT_OUT, udp_only

NS = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def test_localhost_becomes_the_udp_profile() -> None:
    env = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    assert udp_only(env)
    assert env == {
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SYSTEM_DEFAULT',
        'FASTRTPS_DEFAULT_PROFILES_FILE': str(LOCALHOST_PROFILE),
    }


@pytest.mark.parametrize('scope', [None, '', 'SUBNET'])
def test_subnet_keeps_the_builtin_udp_transport_only(scope: str | None) -> None:
    env = {} if scope is None else {'ROS_AUTOMATIC_DISCOVERY_RANGE': scope}
    assert udp_only(env)
    assert env.pop('FASTDDS_BUILTIN_TRANSPORTS') == 'UDPv4'
    assert env == ({} if scope is None else {'ROS_AUTOMATIC_DISCOVERY_RANGE': scope})


@pytest.mark.parametrize(
    'env',
    [
        {'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'},
        {OPT_OUT: '1'},
        {'FASTRTPS_DEFAULT_PROFILES_FILE': '/etc/mine.xml'},
        {'FASTDDS_BUILTIN_TRANSPORTS': 'SHM'},
        {'ROS_LOCALHOST_ONLY': '1'},
        {'ROS_STATIC_PEERS': '192.168.0.2'},
        {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SYSTEM_DEFAULT'},
        {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'OFF'},
    ],
)
def test_left_alone(env: dict[str, str]) -> None:
    scoped = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'} | env
    before = dict(scoped)
    assert udp_only(scoped) == ''
    assert scoped == before


def test_profile_is_udp_only_without_multicast() -> None:
    root = ET.parse(LOCALHOST_PROFILE).getroot()
    kinds = [t.text for t in root.findall('.//f:transport_descriptor/f:type', NS)]
    assert kinds == ['UDPv4']
    rtps = root.find('.//f:participant[@is_default_profile="true"]/f:rtps', NS)
    assert rtps.find('f:useBuiltinTransports', NS).text == 'false'
    builtin = rtps.find('f:builtin', NS)
    assert builtin.find('f:metatrafficMulticastLocatorList', NS) is None
    assert builtin.find('f:metatrafficUnicastLocatorList/f:locator/f:udpv4', NS) is not None
    peers = builtin.findall('f:initialPeersList/f:locator/f:udpv4/f:address', NS)
    assert [p.text for p in peers] == ['127.0.0.1']
