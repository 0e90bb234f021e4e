"""The forecast's message texts bundled for the recorders equal the interface files, and the
schema of the result on drillstring/forecast carries its band type."""

from pathlib import Path

from drillstring_ros.messages.definitions import MSG_TEXTS
from drillstring_ros.messages.schemas import DELIMITER, FORECAST, schema_text

ACTION = Path(__file__).resolve().parents[2] / 'msg_defs' / 'action' / 'Forecast.action'


def test_the_result_text_is_the_actions_middle_part():
    goal, result, feedback = ACTION.read_text().split('---\n')
    assert MSG_TEXTS[FORECAST.msgtype] == result
    assert 'float64 horizon' in goal and 'uint32 realizations_done' in feedback


def test_the_result_schema_includes_the_band():
    text = schema_text(FORECAST.msgtype)
    first, band = text.split(f'\n{DELIMITER}\nMSG: drillstring_msgs/ForecastBand\n')
    assert first == MSG_TEXTS[FORECAST.msgtype]
    assert band == MSG_TEXTS['drillstring_msgs/msg/ForecastBand']
