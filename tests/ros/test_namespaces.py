"""Two rigs side by side: the node in two namespaces under two names, each a process with its own
topics, services, diagnostics and recording."""

from __future__ import annotations

import signal

import pytest
import yaml

pytest.importorskip('rclpy')
pytest.importorskip('drillstring_msgs')

from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from node_harness import PARAMS_FILE, Peer, SimProcess, sim_command  # noqa: E402

RIGS = (('/rig1', 'sim_a'), ('/rig2', 'sim_b'))
NODE_TOPICS = (
    'bit/state',
    'top_drive/state',
    'top_drive/speed_cmd',
    'drillstring/lateral',
    'drawworks/wob_cmd',
    'drillstring/metrics',
    'drillstring/shape',
)


def recorded(path) -> tuple[set[str], set[tuple[str, str]]]:
    """The channel names of a recording and the (name, hardware_id) of its statuses."""
    with path.open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        topics = {c.topic for c in reader.get_summary().channels.values()}
        statuses = {
            (status.name, status.hardware_id)
            for _, _, _, msg in reader.iter_decoded_messages(topics=['/diagnostics'])
            for status in msg.status
        }
    return topics, statuses


def test_two_namespaced_rigs_have_their_own_topics_services_diagnostics_and_recordings(
    tmp_path, ros_env, installed_package
):
    sims, peers = [], []
    try:
        for namespace, name in RIGS:
            sims.append(
                SimProcess(
                    sim_command(installed_package),
                    ros_env,
                    'real_time_factor:=2.0',
                    'publish_clock:=false',  # one /clock per graph
                    f'mcap_path:={tmp_path / name}.mcap',
                    remaps=(f'__ns:={namespace}', f'__node:={name}'),
                )
            )
            peers.append(Peer(ros_env, namespace, name))
        for peer in peers:
            peer.wait_sim(0.5, timeout=120.0)
            assert peer.diagnostic('sim_time', timeout=30.0)
        one, two = peers
        # each peer saw only its rig's diagnostics (both statuses, named by the rig)
        for peer, (namespace, name) in zip(peers, RIGS, strict=True):
            label = f'{namespace[1:]}/{name}'
            assert f'{label}: simulation/message' in peer.diag[-1]
            assert f'{label}: recording/message' in peer.diag[-1]
        # the services are the rig's own: pausing rig1 leaves rig2 running
        assert one.pause(True).success
        assert one.wait_until(
            lambda: one.diag[-1].get('rig1/sim_a: simulation/paused') == 'True', 10
        )
        t_paused, t_other = one.sim_time(), two.sim_time()
        two.wait_sim(t_other + 0.5)
        assert one.sim_time() == t_paused
        names = {n for n, _ in one.node.get_topic_names_and_types()}
        for namespace, _ in RIGS:
            assert {f'{namespace}/{t}' for t in NODE_TOPICS} <= names
    finally:
        for peer in peers:
            peer.close()
        for sim in sims:
            sim.proc.send_signal(signal.SIGINT)
        outcomes = [sim.finish(timeout=30.0) for sim in sims]
        for sim in sims:
            sim.kill()
    for (code, out, err), (namespace, name) in zip(outcomes, RIGS, strict=True):
        assert code == 0, err
        assert f'{namespace}/{name} summary' in out
        topics, statuses = recorded(tmp_path / f'{name}.mcap')
        label = f'{namespace[1:]}/{name}'
        assert {f'{namespace}/{t}' for t in NODE_TOPICS} <= topics
        assert not any(t.startswith('/bit') or t.startswith('/top_drive') for t in topics)
        assert {hardware for _, hardware in statuses} == {label}
        assert all(status.startswith(label) for status, _ in statuses)


def test_the_shipped_params_file_applies_to_the_node_in_a_namespace(
    tmp_path, ros_env, installed_package
):
    data = yaml.safe_load(PARAMS_FILE.read_text())
    ((key, section),) = data.items()
    path = tmp_path / 'run.mcap'
    changed = {
        'duration': 0.3,
        'real_time_factor': 0.0,
        'publish_rate': 50.0,
        'seed': 7,
        'mcap_path': str(path),
    }
    section['ros__parameters'].update(changed)
    params = tmp_path / 'sim.yaml'
    params.write_text(yaml.safe_dump({key: section}, sort_keys=False))
    sim = SimProcess(
        sim_command(installed_package), ros_env, params_file=params, remaps=('__ns:=/rig1',)
    )
    try:
        code, out, err = sim.finish(timeout=120.0)
    finally:
        sim.kill()
    assert code == 0, err
    assert '/rig1/drillstring_sim summary: 0.300 s simulated' in out
    assert 'real_time_factor asked: 0\n' in out
    with path.open('rb') as f:
        reader = make_reader(f)
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}['drillstring']
        counts = reader.get_summary().statistics.channel_message_counts
        channels = reader.get_summary().channels
    assert (metadata['seed'], metadata['publish_rate']) == ('7', '50.0')
    bits = {channels[c].topic: n for c, n in counts.items()}['/rig1/bit/state']
    assert bits == 0.3 * 50 + 1  # the start and every period at 50 Hz
