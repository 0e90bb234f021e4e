"""A rosbags type store built from the package's own .msg files (msg_defs/msg), independent of
the schema texts the recorders bundle: the reader the MCAP tests check our recordings with; the
stamp of a message of any recorded topic."""

from __future__ import annotations

from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

MSG_DIR = Path(__file__).resolve().parents[1] / 'msg_defs' / 'msg'


def drillstring_typestore():
    """The Jazzy type store with every drillstring_msgs message registered."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for p in sorted(MSG_DIR.glob('*.msg')):
        types.update(get_types_from_msg(p.read_text(), f'drillstring_msgs/msg/{p.stem}'))
    store.register(types)
    return store


def stamp_of(topic: str, msg):
    """The stamp of a recorded or received message (the first element's for the arrays of the
    standard views)."""
    if topic == '/clock':
        return msg.clock
    if topic in ('/tf_static', '/tf'):
        return msg.transforms[0].header.stamp
    if topic == '/drillstring/shape':
        return msg.markers[0].header.stamp
    return msg.header.stamp
