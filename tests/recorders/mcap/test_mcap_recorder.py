"""MCAP recorder: read back by readers we did not write (rosbags, rerun's MCAP CLI, mcap)."""

from __future__ import annotations

import dataclasses
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip('mcap')
pytest.importorskip('mcap_ros2')
rosbags = pytest.importorskip('rosbags')

import synthetic as syn  # noqa: E402
from mcap.reader import NonSeekingReader, make_reader  # noqa: E402
from msg_types import drillstring_typestore, stamp_of  # noqa: E402
from rosbags.rosbag2 import Reader as BagReader  # noqa: E402
from rosbags.rosbag2.metadata import parse_qos  # noqa: E402
from rosbags.rosbag2.storage_mcap import McapReader  # noqa: E402

from drillstring_ros.messages import schemas as sc  # noqa: E402
from drillstring_ros.messages.definitions import MSG_TEXTS  # noqa: E402
from drillstring_ros.recorders.mcap.sink import McapSink  # noqa: E402
from drillstring_ros.stream import Published, play  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]
MSG_DIR = ROOT / 'msg_defs' / 'msg'
DURATION = 4.0


def record(path: Path, duration: float = DURATION, **kwargs):
    """Write the synthetic stream to an MCAP; returns (sink, events)."""
    info = syn.run_info()
    events = list(syn.stream(info, duration))
    sink = McapSink(path, **kwargs)
    sink.start(info)
    play([sink], events)
    sink.close()
    return sink, events, info


def rosbags_messages(path: Path):
    """(topic, log time ns, decoded message) of every message, via rosbags."""
    store = drillstring_typestore()
    reader = McapReader(path)
    reader.open()
    try:
        return list(reader.connections), [
            (conn.topic, t, store.deserialize_cdr(raw, conn.msgtype))
            for conn, t, raw in reader.messages(reader.connections)
        ]
    finally:
        reader.close()


def test_bundled_msg_texts_equal_msg_defs():
    for path in sorted(MSG_DIR.glob('*.msg')):
        assert MSG_TEXTS[f'drillstring_msgs/msg/{path.stem}'] == path.read_text()
    prefixes = [Path(sys.prefix)] + [
        Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p
    ]
    checked = 0
    for name, text in MSG_TEXTS.items():
        if name.startswith('drillstring_msgs/'):
            continue
        for prefix in prefixes:
            file = prefix / 'share' / f'{name}.msg'
            if file.is_file():
                assert text == file.read_text(), name
                checked += 1
                break
    if checked == 0:
        pytest.skip('no ROS share/ directory with the standard .msg files to compare to')


def test_schema_texts_hold_every_dependency():
    text = sc.schema_text('diagnostic_msgs/msg/DiagnosticArray')
    blocks = text.split('\n' + '=' * 80 + '\n')
    names = [b.splitlines()[0] for b in blocks[1:]]
    assert names == [
        'MSG: diagnostic_msgs/DiagnosticStatus',
        'MSG: diagnostic_msgs/KeyValue',
        'MSG: std_msgs/Header',
        'MSG: builtin_interfaces/Time',
    ]
    lateral = sc.schema_text('drillstring_msgs/msg/LateralDisplacement')
    assert lateral.startswith(MSG_TEXTS['drillstring_msgs/msg/LateralDisplacement'])
    assert 'MSG: std_msgs/Header\n' in lateral and 'MSG: builtin_interfaces/Time\n' in lateral


def test_rosbags_reads_every_message(tmp_path):
    path = tmp_path / 'run.mcap'
    sink, events, info = record(path)
    assert sink.error is None
    samples = [e for e in events if isinstance(e, Published)]
    n, n_lat = len(samples), sum(e.lateral for e in samples)
    expected = {
        '/bit/state': n,
        '/top_drive/state': n,
        '/clock': n,
        '/drillstring/lateral': n_lat,
        '/top_drive/speed_cmd': 2,
        '/top_drive/setpoint': 2,
        '/drawworks/wob_cmd': 2,
        '/drawworks/block_cmd': 2,
        '/drawworks/state': n,
        '/rig/surface': n,
        '/rig/mwd': int(DURATION) - 1,  # 1 s windows, 0.5 s late: the last is not yet received
        '/drillstring/metrics': int(DURATION),
        '/diagnostics': int(DURATION),
        '/drillstring/shape': n_lat,
        '/tf_static': 1,
        '/tf': n_lat,
        '/drillstring/forecast': 0,  # recorded from the node's forecasts
    }
    connections, messages = rosbags_messages(path)
    assert {c.topic: c.msgtype for c in connections} == {t.name: t.msgtype for t in sc.TOPICS}
    counts = {}
    for topic, _, _ in messages:
        counts[topic] = counts.get(topic, 0) + 1
    assert counts == {k: v for k, v in expected.items() if v} and expected == sink.counts
    by_topic: dict[str, list] = {}
    for topic, t, msg in messages:
        by_topic.setdefault(topic, []).append((t, msg))
    for topic, items in by_topic.items():
        times = np.array([t for t, _ in items])
        assert np.all(np.diff(times) >= 0), topic
        for t, msg in items:
            sent = topic in ('/drawworks/wob_cmd', '/drawworks/block_cmd')
            if sent and msg.header.frame_id == syn.SENT_WOB.frame_id:
                continue  # the sender's stamp
            stamp = stamp_of(topic, msg)
            late = 500_000_000 if topic == '/rig/mwd' else 0  # received 0.5 s after the window
            assert stamp.sec * 10**9 + stamp.nanosec + late == t, topic
    bits = by_topic['/bit/state']
    assert np.all(np.diff([t for t, _ in bits]) > 0)
    for (t, msg), event in zip(bits, samples, strict=True):
        s = event.sample
        assert t == round(s.time * 1e9)
        assert (msg.speed, msg.rop, msg.wob, msg.torque, msg.depth, msg.on_bottom) == (
            s.bit_speed,
            s.rop,
            s.wob,
            s.torque,
            s.depth,
            s.on_bottom,
        )
    laterals = [e.sample for e in samples if e.lateral]
    for (_, msg), s in zip(by_topic['/drillstring/lateral'], laterals, strict=True):
        np.testing.assert_array_equal(msg.x, info.node_x)
        np.testing.assert_array_equal(msg.y, s.lateral_y)
        np.testing.assert_array_equal(msg.radial, s.radial)
        np.testing.assert_array_equal(msg.contact, s.contact)
    commands = by_topic['/top_drive/speed_cmd']
    assert commands[0][1].speed == pytest.approx(1.2 * syn.TOP_SPEED)
    assert commands[0][1].header.frame_id == sc.FRAME_TOP_DRIVE
    assert np.isnan(commands[1][1].speed) and commands[1][1].header.frame_id == sc.FRAME_REJECTED
    status = by_topic['/diagnostics'][0][1].status[0]
    assert (status.name, status.hardware_id) == ('drillstring_sim: simulation', 'drillstring_sim')
    assert {kv.key: kv.value for kv in status.values}['logging'] == 'ok'
    # WOB commands as received: the sender's header; a scripted refused one in its frame
    (t_wob, sent), (_, refused) = by_topic['/drawworks/wob_cmd']
    assert (sent.header.stamp.sec, sent.header.stamp.nanosec, sent.header.frame_id) == (
        syn.SENT_WOB.sec,
        syn.SENT_WOB.nanosec,
        syn.SENT_WOB.frame_id,
    )
    assert (sent.wob, refused.wob, refused.header.frame_id) == (1.5e5, -1.0, 'drawworks/rejected')
    assert t_wob == commands[0][0]
    # the rig: the block commands as received, the exact sensors (no noise configured)
    (_, block), (_, fast) = by_topic['/drawworks/block_cmd']
    assert (block.velocity, block.header.frame_id) == (0.01, syn.SENT_WOB.frame_id)
    assert (fast.velocity, fast.header.frame_id) == (math.inf, 'drawworks/rejected')
    rig = zip(by_topic['/rig/surface'], by_topic['/drawworks/state'], samples, strict=True)
    for (t, surface), (t_drawworks, drawworks), event in rig:
        s = event.sample
        assert t == t_drawworks == round(s.time * 1e9)
        assert (surface.hook_load, surface.surface_torque, surface.top_drive_speed) == (
            s.hook_load,
            s.top_torque,
            s.top_speed,
        )
        assert surface.bit_depth == syn.LENGTH + s.block_position
        assert (drawworks.hook_load, drawworks.block_position) == (s.hook_load, s.block_position)
    check_views(by_topic, info)
    check_moving_frames(by_topic['/tf'], [e.sample for e in samples])


def check_moving_frames(tf: list, samples: list) -> None:
    """/tf at each lateral sample: the rotors turned by the speeds' integral (numpy's
    trapezoids over the samples so far), the bit's moved down by the depth drilled."""
    times = np.array([s.time for s in samples])
    bit = np.concatenate(
        [
            [0.0],
            np.cumsum(
                np.diff(times)
                * 0.5
                * np.convolve([s.bit_speed for s in samples], [1.0, 1.0], 'valid')
            ),
        ]
    )
    top = np.concatenate(
        [
            [0.0],
            np.cumsum(
                np.diff(times)
                * 0.5
                * np.convolve([s.top_speed for s in samples], [1.0, 1.0], 'valid')
            ),
        ]
    )
    by_time = {round(s.time * 1e9): i for i, s in enumerate(samples)}
    for t, msg in tf:
        i = by_time[t]
        rotor_top, rotor_bit = msg.transforms
        assert (rotor_top.header.frame_id, rotor_top.child_frame_id) == (
            'top_drive',
            'top_drive_rotor',
        )
        assert (rotor_bit.header.frame_id, rotor_bit.child_frame_id) == ('bit', 'bit_rotor')
        assert rotor_bit.transform.translation.x == samples[i].depth
        for frame, angle in ((rotor_top, top[i]), (rotor_bit, bit[i])):
            q = frame.transform.rotation
            turned = 2.0 * math.atan2(q.x, q.w)
            assert math.remainder(turned - angle, 2.0 * math.pi) == pytest.approx(0.0, abs=1e-9)


def check_views(by_topic: dict[str, list], info) -> None:
    """/tf_static once at time 0 and a MarkerArray with each lateral profile, field for field
    (decoded by rosbags from its own Jazzy definitions)."""
    half = math.sqrt(0.5)
    ((t_tf, tf),) = by_topic['/tf_static']
    assert t_tf == 0
    frames = [
        (
            f.header.frame_id,
            f.child_frame_id,
            (f.transform.translation.x, f.transform.translation.y, f.transform.translation.z),
            (f.transform.rotation.x, f.transform.rotation.y, f.transform.rotation.z),
            f.transform.rotation.w,
            f.header.stamp.sec + f.header.stamp.nanosec,
        )
        for f in tf.transforms
    ]
    assert frames == [
        ('rig', 'drillstring', (0.0, 0.0, 0.0), (0.0, pytest.approx(half), 0.0), half, 0),
        ('drillstring', 'top_drive', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0, 0),
        ('drillstring', 'bit', (info.node_x[-1], 0.0, 0.0), (0.0, 0.0, 0.0), 1.0, 0),
    ]
    shapes, laterals = by_topic['/drillstring/shape'], by_topic['/drillstring/lateral']
    length, diameter = info.node_x[-1], 2.0 * info.borehole_radius
    for (t, shape), (t_lateral, lateral) in zip(shapes, laterals, strict=True):
        assert t == t_lateral
        string, hole = shape.markers
        for m, ns, kind in ((string, 'drillstring', 4), (hole, 'borehole', 3)):
            assert (m.ns, m.id, m.type, m.action, m.header.frame_id) == (
                ns,
                0,
                kind,
                0,
                'drillstring',
            )
            assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == t
            assert (m.frame_locked, m.text, m.mesh_resource, len(m.colors)) == (False, '', '', 0)
        points = np.array([[p.x, p.y, p.z] for p in string.points])
        np.testing.assert_array_equal(points, np.column_stack([lateral.x, lateral.y, lateral.z]))
        assert (string.scale.x, string.pose.position.x, string.pose.orientation.w) == (0.1, 0, 1)
        assert (string.color.r, string.color.a) == (np.float32(0.9), 1.0)
        assert (hole.scale.x, hole.scale.y, hole.scale.z) == (diameter, diameter, length)
        assert (hole.pose.position.x, hole.pose.orientation.y) == (length / 2, pytest.approx(half))
        assert (hole.color.a, len(hole.points)) == (np.float32(0.25), 0)


def test_channel_metadata_is_rosbag2_qos(tmp_path):
    path = tmp_path / 'run.mcap'
    record(path, duration=1.0)
    with path.open('rb') as f:
        summary = make_reader(f).get_summary()
    assert {c.message_encoding for c in summary.channels.values()} == {'cdr'}
    assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
    for channel in summary.channels.values():
        text = channel.metadata['offered_qos_profiles']
        (profile,) = yaml.safe_load(text)
        assert list(profile) == [
            'history',
            'depth',
            'reliability',
            'durability',
            'deadline',
            'lifespan',
            'liveliness',
            'liveliness_lease_duration',
            'avoid_ros_namespace_conventions',
        ]
        (qos,) = parse_qos(text)
        assert qos.reliability.name == 'RELIABLE'
        latched = channel.topic in ('/tf_static', '/drillstring/shape')
        assert qos.durability.name == ('TRANSIENT_LOCAL' if latched else 'VOLATILE')
        assert qos.liveliness.name == 'AUTOMATIC'
        assert (qos.deadline.sec, qos.deadline.nsec) == (9223372036, 854775807)


def test_metadata_records_hold_the_run(tmp_path):
    path = tmp_path / 'run.mcap'
    sink, _, info = record(path, duration=1.0)
    with path.open('rb') as f:
        reader = make_reader(f)
        header = reader.get_header()
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert header.profile == 'ros2'
    run = metadata['drillstring']
    assert yaml.safe_load(run['config']) == info.config
    assert (int(run['seed']), float(run['delta']), run['version']) == (
        info.seed,
        info.delta,
        info.version,
    )
    # The rosbag2 record is a valid bag metadata.yaml: rosbags opens the bag directory with it.
    bag = tmp_path / 'bag'
    bag.mkdir()
    shutil.copy(path, bag / path.name)
    (bag / 'metadata.yaml').write_text(metadata['rosbag2']['serialized_metadata'])
    with BagReader(bag) as reader:
        assert reader.message_count == sum(sink.counts.values())
        assert {c.topic: c.msgcount for c in reader.connections} == sink.counts
        assert reader.duration == round(1.0 * 1e9) + 1  # from /tf_static at time 0


def rerun_cli() -> list[str] | None:
    """The rerun command line of this environment, if installed."""
    exe = Path(sys.executable).with_name('rerun')
    if exe.is_file():
        return [str(exe)]
    found = shutil.which('rerun')
    return [found] if found else None


def rerun_env(tmp_path: Path) -> dict[str, str]:
    """An environment for the rerun CLI that keeps its config and analytics in tmp_path."""
    env = dict(os.environ, HOME=str(tmp_path), XDG_CONFIG_HOME=str(tmp_path / '.config'))
    cli = rerun_cli()
    if cli:
        subprocess.run(cli + ['analytics', 'disable'], env=env, capture_output=True, timeout=60)
    return env


def rerun_mcap(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    """``rerun mcap ARGS`` with a private home; skips when the CLI is missing."""
    cli = rerun_cli()
    if cli is None:
        pytest.skip('rerun CLI not installed')
    return subprocess.run(
        cli + ['mcap', *args],
        env=rerun_env(tmp_path),
        capture_output=True,
        text=True,
        timeout=120,
    )


def checked_topics(stdout: str) -> int:
    """Channels `rerun mcap check` reports ok."""
    return len(re.findall(r'^ok\s', stdout, re.MULTILINE))


def readable(path: Path) -> list:
    """(topic, log time ns) of every message read sequentially up to a cut-off tail."""
    found = []
    with path.open('rb') as f:
        try:
            for _, channel, message in NonSeekingReader(f).iter_messages(log_time_order=False):
                found.append((channel.topic, message.log_time))
        except Exception:  # noqa: BLE001 (the truncated tail)
            pass
    return found


def test_rerun_mcap_check_and_info(tmp_path):
    path = tmp_path / 'run.mcap'
    sink, _, _ = record(path, duration=2.0)
    check = rerun_mcap(tmp_path, 'check', '--full', str(path))
    assert check.returncode == 0, check.stdout + check.stderr
    # the channels with messages: all but the node's forecasts
    assert checked_topics(check.stdout) == len(sc.TOPICS) - 1
    assert 'WARN' not in check.stderr and 'ERROR' not in check.stderr, check.stderr
    info = rerun_mcap(tmp_path, 'info', str(path))
    assert info.returncode == 0, info.stderr
    assert 'ros2' in info.stdout
    total = sum(sink.counts.values())
    assert any(line.split()[-1:] == [str(total)] for line in info.stdout.splitlines())


WRITER = textwrap.dedent(
    """
    import sys, time
    import synthetic as syn
    from drillstring_ros.stream import Published
    from drillstring_ros.recorders.mcap.sink import McapSink

    info = syn.run_info()
    sink = McapSink(sys.argv[1], flush_interval=0.5)
    if sys.argv[2] == 'term':
        import signal
        def stop(signum, frame):
            sink.close()
            sys.exit(0)
        signal.signal(signal.SIGTERM, stop)
    sink.start(info)
    t0 = time.monotonic()
    for event in syn.stream(info, 60.0):
        if isinstance(event, Published):
            delay = event.sample.time - (time.monotonic() - t0)
            if delay > 0:
                time.sleep(delay)
            sink.write(event.sample, event.lateral)
            print(repr(event.sample.time), flush=True)
    """
)


def start_writer(tmp_path: Path, mode: str):
    path = tmp_path / f'{mode}.mcap'
    env = dict(
        os.environ, PYTHONPATH=str(ROOT / 'tests') + os.pathsep + os.environ.get('PYTHONPATH', '')
    )
    proc = subprocess.Popen(
        [sys.executable, '-c', WRITER, str(path), mode], stdout=subprocess.PIPE, text=True, env=env
    )
    last = 0.0
    while last < 3.0:
        line = proc.stdout.readline()
        assert line, 'writer died'
        last = float(line)
    return proc, path, last


def test_sigkill_loses_at_most_about_a_second(tmp_path):
    proc, path, _ = start_writer(tmp_path, 'kill')
    proc.send_signal(signal.SIGKILL)
    rest = proc.stdout.read().split()
    proc.wait(timeout=30)
    proc.stdout.close()
    written = float(rest[-1]) if rest else 3.0
    with path.open('rb') as f:
        with pytest.raises(Exception):  # noqa: B017 (no footer: the seeking reader refuses it)
            make_reader(f).get_summary()
    messages = readable(path)
    stamps = [t * 1e-9 for topic, t in messages if topic == '/bit/state']
    assert stamps, 'nothing readable'
    assert np.all(np.diff(stamps) > 0)
    assert stamps[0] == pytest.approx(0.01)
    assert len(stamps) == round(stamps[-1] * 100)
    assert stamps[-1] >= written - 1.0, (stamps[-1], written)
    with path.open('rb') as f:
        assert next(NonSeekingReader(f).iter_metadata()).name == 'drillstring'
    # rerun's own MCAP reader recovers the same messages.
    check = rerun_mcap(tmp_path, 'check', '--recover', str(path))
    assert check.returncode == 0, check.stdout + check.stderr
    assert checked_topics(check.stdout) >= 3
    info = rerun_mcap(tmp_path, 'info', '--recover', str(path))
    assert info.returncode == 0, info.stderr
    recovered = re.search(r'^\s*Messages\s+(\d+)\s*$', info.stdout, re.MULTILINE)
    assert recovered and int(recovered.group(1)) == len(messages)


def test_sigterm_close_gives_a_complete_file(tmp_path):
    proc, path, _ = start_writer(tmp_path, 'term')
    proc.send_signal(signal.SIGTERM)
    rest = proc.stdout.read().split()
    assert proc.wait(timeout=30) == 0
    proc.stdout.close()
    written = float(rest[-1]) if rest else 3.0
    with path.open('rb') as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None
    _, messages = rosbags_messages(path)
    stamps = [t * 1e-9 for topic, t, _ in messages if topic == '/bit/state']
    assert stamps[-1] == pytest.approx(written)
    assert len(stamps) == round(written * 100)
    assert summary.statistics.message_count == len(messages)


def test_full_disk_sets_error_without_raising_and_a_bad_path_is_refused(tmp_path):
    info = syn.run_info()
    full = McapSink('/dev/full', overwrite=True)  # /dev/full exists: written only if allowed
    full.start(info)
    play([full], syn.stream(info, 1.0))
    full.close()
    full.close()
    assert full.error is not None and 'No space left' in full.error
    assert full.counts['/bit/state'] == 0
    bad = McapSink(tmp_path / 'missing' / 'run.mcap')
    with pytest.raises(FileNotFoundError):
        bad.start(info)
    bad.close()
    assert not (tmp_path / 'missing').exists()


FILLER = textwrap.dedent(
    """
    import resource, signal, sys
    import synthetic as syn
    from drillstring_ros.stream import Published
    from drillstring_ros.recorders.mcap.sink import McapSink

    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (150_000, 150_000))
    info = syn.run_info()
    sink = McapSink(sys.argv[1], chunk_size=16_000)
    sink.start(info)
    written = 0
    for event in syn.stream(info, 60.0):
        if isinstance(event, Published):
            sink.write(event.sample, event.lateral)
            if sink.error:
                break
            written += 1
    sink.close()
    print(written, sink.error)
    """
)


def test_disk_full_mid_run_keeps_what_was_written(tmp_path):
    path = tmp_path / 'full.mcap'
    env = dict(
        os.environ, PYTHONPATH=str(ROOT / 'tests') + os.pathsep + os.environ.get('PYTHONPATH', '')
    )
    out = subprocess.run(
        [sys.executable, '-c', FILLER, str(path)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    written, error = out.stdout.split(' ', 1)
    assert 'File too large' in error
    assert path.stat().st_size <= 150_000
    with path.open('rb') as f:  # cut back to whole records, then summary and footer
        summary = make_reader(f).get_summary()
    stamps = [t for topic, t in readable(path) if topic == '/bit/state']
    assert summary.statistics.channel_message_counts[1] == len(stamps)
    # Contiguous from the start; lost: the failed chunk and the last chunks given back to make
    # room for the summary (its schemas alone are 26 kB of the 150 kB).
    assert len(stamps) == round(stamps[-1] * 1e-7)
    print(f'{written} samples written before the error, {len(stamps)} in the complete file')
    assert int(written) // 2 <= len(stamps) <= int(written)


def test_close_requested_inside_a_write_runs_after_it(tmp_path):
    """A signal handler closing the sink during write(): the close happens when write returns."""
    path = tmp_path / 'reentrant.mcap'
    info = syn.run_info()
    sink = McapSink(path)
    sink.start(info)
    sample = syn.sample_at(0.01, info, syn.TOP_SPEED)
    original = sink._put

    def put_then_close(*args):
        original(*args)
        sink.close()  # as a handler would, between two messages of one sample

    sink._put = put_then_close
    sink.write(sample, True)
    assert sink.error is None
    sink.write(syn.sample_at(0.02, info, syn.TOP_SPEED), True)
    _, messages = rosbags_messages(path)
    assert sorted({topic for topic, _, _ in messages}) == sorted(
        [
            '/tf_static',
            '/tf',
            '/bit/state',
            '/top_drive/state',
            '/drawworks/state',
            '/rig/surface',
            '/drillstring/lateral',
            '/drillstring/shape',
            '/top_drive/setpoint',
            '/clock',
        ]
    )
    assert len(messages) == 10


def string_markers(stamp, sample, node_x: np.ndarray, borehole_radius: float):
    """The string's shape as rclpy message objects (what RViz reads), built field by field from
    :func:`~drillstring_ros.messages.views.string_shapes`."""
    from geometry_msgs.msg import Point
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker, MarkerArray

    from drillstring_ros.messages.views import string_shapes

    markers = []
    for shape in string_shapes(node_x, sample.lateral_y, sample.lateral_z, borehole_radius):
        m = Marker(ns=shape.ns, id=0, type=shape.type, action=Marker.ADD)
        m.header.stamp, m.header.frame_id = stamp, sc.FRAME_STRING
        m.pose.position.x = shape.position_x
        q = m.pose.orientation
        q.x, q.y, q.z, q.w = shape.orientation
        m.scale.x, m.scale.y, m.scale.z = shape.scale
        m.color = ColorRGBA(r=shape.color[0], g=shape.color[1], b=shape.color[2], a=shape.color[3])
        m.points = [Point(x=x, y=y, z=z) for x, y, z in shape.points.tolist()]
        markers.append(m)
    return MarkerArray(markers=markers)


def test_rclpy_deserializes_every_message(tmp_path):
    """The CDR bytes are what ROS 2 itself reads (rclpy + the built drillstring_msgs)."""
    import importlib

    serialization = pytest.importorskip('rclpy.serialization')
    pytest.importorskip('drillstring_msgs.msg')
    path = tmp_path / 'run.mcap'
    sink, events, info = record(path, duration=1.0)
    published = [e for e in events if isinstance(e, Published)]
    samples = [e.sample for e in published]
    decoded: dict[str, list] = {}
    with path.open('rb') as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            package, _, name = schema.name.split('/')
            cls = getattr(importlib.import_module(f'{package}.msg'), name)
            msg = serialization.deserialize_message(message.data, cls)
            decoded.setdefault(channel.topic, []).append(msg)
    assert {k: len(v) for k, v in decoded.items()} == {k: n for k, n in sink.counts.items() if n}
    assert [m.speed for m in decoded['/bit/state']] == [s.bit_speed for s in samples]
    assert [m.hook_load for m in decoded['/top_drive/state']] == [s.hook_load for s in samples]
    lateral = decoded['/drillstring/lateral'][0]
    assert list(lateral.contact) == [bool(c) for c in samples[9].contact]
    assert decoded['/clock'][-1].clock.sec == 1
    assert decoded['/diagnostics'][0].status[0].name == 'drillstring_sim: simulation'
    # the standard views are the messages the node builds, as a subscriber receives them
    # (through rclpy's serialization: colours are float32 on the wire)
    from drillstring_ros.ros.messages import stamp
    from drillstring_ros.ros.views import static_transforms

    tf2 = pytest.importorskip('tf2_msgs.msg', reason='make setup builds tf2_msgs (interfaces/)')

    def received(msg):
        return serialization.deserialize_message(serialization.serialize_message(msg), type(msg))

    tf = tf2.TFMessage(transforms=static_transforms(stamp(0.0), info.node_x[-1]))
    assert decoded['/tf_static'] == [received(tf)]
    laterals = [e.sample for e in published if e.lateral]
    assert decoded['/drillstring/shape'] == [
        received(string_markers(stamp(s.time), s, info.node_x, info.borehole_radius))
        for s in laterals
    ]


def test_replayed_wob_commands_are_accepted_by_the_node_rule(tmp_path):
    """Received WOB commands keep the sender's header; the replay tells the refused ones by the
    recorded bounds (operation.max_wob and the buckling load in the metadata)."""
    from drillstring_ros.recorders.mcap.source import McapSource
    from drillstring_ros.stream import Header, WobCommand, wob_refusal

    info = dataclasses.replace(
        syn.run_info(), config={'operation': {'max_wob': 2.5e5}}, buckling_wob=2.0e5
    )
    sent = Header(3, 4, 'driller')
    wobs = [
        WobCommand(0.02, 1.5e5, True, sent),
        WobCommand(0.02, 2.0e5, False, sent),  # at the buckling load
        WobCommand(0.02, 3.0e5, False, sent),  # above max_wob
        WobCommand(0.02, math.nan, False, sent),
        WobCommand(0.02, -1.0, False),  # scripted: recorded in frame drawworks/rejected
    ]
    assert [not wob_refusal(w.wob, 2.5e5, 2.0e5) for w in wobs] == [w.accepted for w in wobs]
    samples = [Published(syn.sample_at(t, info, syn.TOP_SPEED), False) for t in (0.01, 0.02)]
    path = tmp_path / 'wob.mcap'
    sink = McapSink(path)
    sink.start(info)
    play([sink], [samples[0], *wobs, samples[1]])
    sink.close()
    source = McapSource(path)
    assert source.info.buckling_wob == 2.0e5
    replayed = [e for e in source.events() if isinstance(e, WobCommand)]
    assert [(e.stamp, e.accepted) for e in replayed] == [(w.stamp, w.accepted) for w in wobs]
    assert [e.wob for e in replayed[:3]] + [e.wob for e in replayed[4:]] == [
        1.5e5,
        2.0e5,
        3.0e5,
        -1.0,
    ]
    assert math.isnan(replayed[3].wob)
    assert [e.header for e in replayed[:4]] == [sent] * 4
    assert replayed[4].header == Header(0, 20_000_000, sc.FRAME_WOB_REJECTED)
