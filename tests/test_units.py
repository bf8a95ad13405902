import math

import pytest

from robosurvey.errors import UnitError
from robosurvey.units import (
    RPM,
    format_length,
    parse_angle,
    parse_angular_speed,
    parse_length,
    parse_time,
)


@pytest.mark.parametrize(
    ("text", "metres"),
    [("15cm", 0.15), ("0.3m", 0.3), ("0.3", 0.3), ("84mm", 0.084), ("1e2 cm", 1.0), (2, 2.0)],
)
def test_lengths_convert_to_metres(text, metres):
    assert parse_length(text) == pytest.approx(metres, rel=1e-15)


def test_other_kinds_convert_to_si():
    assert parse_angular_speed("60rpm") == pytest.approx(2 * math.pi)
    assert pytest.approx(2 * math.pi / 60) == RPM
    assert parse_time("250ms") == pytest.approx(0.25)
    assert parse_angle("90deg") == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("text", ["15 parsecs", "cm", "", "fifteen", "1.2.3m", "15rpm"])
def test_unreadable_lengths_name_the_text(text):
    with pytest.raises(UnitError, match="length"):
        parse_length(text)


def test_required_unit_is_enforced_and_error_is_a_value_error():
    with pytest.raises(ValueError, match="needs a unit"):
        parse_length("15", default_unit=None)


def test_format_length_picks_a_readable_unit():
    assert format_length(0.3) == "30cm"
    assert format_length(4.0) == "4m"
