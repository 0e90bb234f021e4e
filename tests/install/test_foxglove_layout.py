"""The Foxglove layout shipped in share/drillstring_ros: valid JSON whose panels are all placed,
whose topics are topics of the node's interface and whose plotted fields exist in the messages."""

from __future__ import annotations

import json
import re
from pathlib import Path

from conftest import REPO, VENV

from drillstring_ros.messages import schemas

SOURCE = REPO / 'layouts' / 'foxglove_layout.json'
LAYOUT = json.loads(SOURCE.read_text())
TOPIC_TYPES = {t.name: t.msgtype for t in vars(schemas).values() if isinstance(t, schemas.Topic)}
# Named by the interface, published by a later version of the node: the string as a
# visualization_msgs/MarkerArray.
SHAPE = '/drillstring/shape'


def placed_panels(node: object) -> list[str]:
    """Panel ids in the layout tree, depth first."""
    if isinstance(node, str):
        return [node]
    return placed_panels(node['first']) + placed_panels(node['second'])


def plot_paths() -> list[str]:
    return [
        path['value']
        for panel, config in LAYOUT['configById'].items()
        if panel.startswith('Plot!')
        for path in config['paths']
    ]


def message_fields(message_type: str) -> set[str]:
    """Field names of a drillstring_msgs message, from its .msg file."""
    package, _, name = message_type.split('/')
    assert package == 'drillstring_msgs', message_type
    text = (REPO / 'msg_defs' / 'msg' / f'{name}.msg').read_text()
    lines = (line.split('#')[0].split() for line in text.splitlines())
    return {words[1] for words in lines if len(words) >= 2}


def test_every_panel_is_placed_once_and_configured() -> None:
    placed = placed_panels(LAYOUT['layout'])
    assert len(placed) == len(set(placed))
    assert set(placed) == set(LAYOUT['configById'])


def test_the_plots_show_bit_speed_rop_wob_and_the_top_drive() -> None:
    paths = plot_paths()
    for wanted in ('/bit/state.speed', '/bit/state.rop', '/bit/state.wob'):
        assert wanted in paths
    assert any(path.startswith('/top_drive/state.') for path in paths)


def test_every_plotted_field_exists_in_the_message_of_its_topic() -> None:
    for path in plot_paths():
        match = re.fullmatch(r'(/[a-z_/]+)\.([a-z_]+)', path)
        assert match, path
        topic, field = match.groups()
        assert topic in TOPIC_TYPES, path
        assert field in message_fields(TOPIC_TYPES[topic]), path


def test_the_3d_panel_shows_the_string_shape_and_the_other_panels_interface_topics() -> None:
    (three_d,) = (c for p, c in LAYOUT['configById'].items() if p.startswith('3D!'))
    assert set(three_d['topics']) == {SHAPE}
    assert three_d['followTf'] == 'rig'  # z up: the string hangs down
    for panel, config in LAYOUT['configById'].items():
        if panel.startswith('DiagnosticSummary!'):
            assert config['topicToRender'] in TOPIC_TYPES


def test_the_layout_is_installed_into_share() -> None:
    installed = VENV / 'share' / 'drillstring_ros' / SOURCE.name
    assert Path(installed).read_text() == SOURCE.read_text()
