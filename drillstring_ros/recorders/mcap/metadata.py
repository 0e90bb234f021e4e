"""The run's metadata record in an MCAP recording (``METADATA_NAME``): the ``RunInfo`` of the
run written as strings (configuration as YAML, arrays as JSON) and read back."""

from __future__ import annotations

import json

import numpy as np
import yaml

from drillstring_ros.stream import RunInfo

METADATA_NAME = 'drillstring'


def run_metadata(info: RunInfo) -> dict[str, str]:
    """The MCAP metadata record of a run: configuration (YAML), seed, delta, version, geometry."""
    return {
        'config': yaml.safe_dump(info.config, sort_keys=False),
        'seed': str(info.seed),
        'delta': repr(float(info.delta)),
        'realization': str(info.realization),
        'version': info.version,
        'node_x': json.dumps([float(v) for v in info.node_x]),
        'gap': json.dumps([float(v) for v in info.gap]),
        'borehole_radius': repr(float(info.borehole_radius)),
        'publish_rate': repr(float(info.publish_rate)),
        'lateral_rate': repr(float(info.lateral_rate)),
        'topic_names': json.dumps(info.topic_names),
        'node_name': info.node_name,
        'stamp_origin': str(info.stamp_origin),
        'buckling_wob': repr(float(info.buckling_wob)),
    }


def run_info_from_metadata(data: dict[str, str]) -> RunInfo:
    """Inverse of :func:`run_metadata`."""
    return RunInfo(
        config=yaml.safe_load(data['config']) or {},
        seed=int(data['seed']),
        delta=float(data['delta']),
        realization=int(data['realization']),
        version=data['version'],
        node_x=np.array(json.loads(data['node_x']), dtype=float),
        gap=np.array(json.loads(data['gap']), dtype=float),
        borehole_radius=float(data['borehole_radius']),
        publish_rate=float(data['publish_rate']),
        lateral_rate=float(data['lateral_rate']),
        topic_names=json.loads(data.get('topic_names', '{}')),
        node_name=data.get('node_name', RunInfo.node_name),
        stamp_origin=int(data.get('stamp_origin', '0')),
        buckling_wob=float(data.get('buckling_wob', 'inf')),
    )
