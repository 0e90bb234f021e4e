"""The rerun layout: every series visible on the viewer's dark background, the speeds plot's
axis, the 3D eye framing the whole string (checked against the blueprint and the geometry;
no viewer runs here)."""

from __future__ import annotations

import dataclasses
import math

import pytest

pytest.importorskip('rerun')

import synthetic as syn  # noqa: E402

from drillstring_ros.config import config_to_dict, load_config  # noqa: E402
from drillstring_ros.recorders.rerun.layout import default_blueprint  # noqa: E402
from drillstring_ros.recorders.rerun.loader import import_rerun  # noqa: E402
from drillstring_ros.recorders.rerun.sink import LATERAL_SERIES, METRIC_SERIES, SERIES  # noqa: E402

DARK = 0.2  # relative luminance of rerun's dark theme background is about 0.005


def luminance(rgb) -> float:
    r, g, b = (c / 255.0 for c in rgb)
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


def test_every_series_is_visible_on_a_dark_background():
    colours = [c for _, _, c in SERIES.values()]
    colours += [c for _, c in METRIC_SERIES.values()] + [c for _, c in LATERAL_SERIES.values()]
    for colour in colours:
        assert luminance(colour) > DARK, colour


def views(container):
    for child in getattr(container, 'contents', []):
        if hasattr(child, 'contents') and not hasattr(child, 'origin'):
            yield from views(child)
        else:
            yield child


def test_speeds_axis_and_3d_eye_frame_the_run():
    rr = import_rerun()
    info = dataclasses.replace(syn.run_info(), config=config_to_dict(load_config()))
    blueprint = default_blueprint(rr.blueprint, info, 100.0)
    found = {view.name: view for view in views(blueprint.root_container)}
    speeds = found['Speeds (rad/s)']
    low, high = speeds.properties['ScalarAxis'].range.as_arrow_array().to_pylist()[0]
    top = info.config['operation']['top_speed']
    assert low < 0.0 < top < high
    scene = next(v for name, v in found.items() if name.startswith('String in the borehole'))
    eye = scene.properties['EyeControls3D']
    position = eye.position.as_arrow_array().to_pylist()[0]
    target = eye.look_target.as_arrow_array().to_pylist()[0]
    length = float(info.node_x[-1] - info.node_x[0])
    distance = math.dist(position, target)
    # a 45 degree field of view (rerun's default) holds the string's length at this distance
    assert 2.0 * distance * math.tan(math.radians(22.5)) >= length
    assert target[2] == pytest.approx(-length / 2.0)
