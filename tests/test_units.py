import math

import pytest

from robosurvey.errors import UnitError
from robosurvey.units import (
    RPM,
    format_length,
    parse_angle,
    parse_angular_speed,
    parse_integer,
    parse_length,
    parse_number,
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


@pytest.mark.parametrize(
    ("text", "value"),
    [("0.5", 0.5), ("-2e-3", -2e-3), (".5", 0.5), (" +3 ", 3.0), ("\u22121", -1)],
)
def test_plain_numbers_read_as_float_does(text, value):
    assert parse_number(text) == value


@pytest.mark.parametrize("text", ["1_0", "1_000.5", "0x10", "\u0661", "\uff11", "1e", "", "two"])
def test_what_float_takes_but_nobody_means_is_refused(text):
    float_takes = text in ("1_0", "1_000.5", "\u0661", "\uff11")
    assert float_takes == _float_reads(text)  # the cases below are float()'s, not a guess
    with pytest.raises(UnitError, match="expected a number written plainly"):
        parse_number(text)


@pytest.mark.parametrize("text", ["inf", "-Infinity", "nan", "1e400"])
def test_non_finite_numbers_are_refused(text):
    with pytest.raises(UnitError, match="must be finite"):
        parse_number(text)


def test_whole_numbers_refuse_underscores_and_other_digits():
    assert parse_integer(" -12 ") == -12
    for text in ("1_0", "\u0663", "1.0", "1e3", ""):
        with pytest.raises(UnitError, match="expected a whole number"):
            parse_integer(text)
    assert int("1_0") == 10  # what int() would have read


@pytest.mark.parametrize("text", ["1_0cm", "\uff11\uff15cm", "1_5 s"])
def test_quantities_refuse_underscores_and_other_digits(text):
    with pytest.raises(UnitError, match="cannot read"):
        parse_length(text) if "cm" in text else parse_time(text)


def _float_reads(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


@pytest.mark.parametrize("text", ["nan", "inf s", "-Infinity ms", "+infmin"])
def test_non_finite_quantities_say_so(text):
    with pytest.raises(UnitError, match="time must be finite"):
        parse_time(text)
    with pytest.raises(UnitError, match="cannot read time 'information'"):
        parse_time("information")  # a word, not infinity with a unit
