"""Campaign files: axes, ranges, constraints, keys and seeds, and the input they refuse."""

from pathlib import Path

import pytest

from robosurvey.campaign.spec import (
    DEFAULT_LIMIT,
    MAX_CASES,
    case_key,
    parse_campaign,
    seed_of,
)
from robosurvey.campaign.studies import STUDIES
from robosurvey.errors import InputError, UnknownNameError
from robosurvey.robot import PAPER_ROBOT, robot_to_toml


def parse(text: str, folder: Path = Path(".")):
    return parse_campaign(text, folder=folder, default_name="test")


SWEEP = """
[campaign]
study = "survey"
where = ["rows <= cols"]

[fixed]
trials = 0
cell = "30cm"

[axes]
rows = { from = 3, to = 6 }
cols = { from = 3, to = 6 }
planner = ["lawnmower", "probabilistic"]
"""


def test_axes_multiply_and_where_keeps_rows_at_most_cols():
    campaign = parse(SWEEP)
    assert campaign.name == "test" and campaign.study.name == "survey"
    assert campaign.combinations == 4 * 4 * 2
    cases = campaign.cases()
    # n (n + 1) / 2 grids with rows <= cols, for n = 4 sides, times 2 planners
    assert len(cases) == campaign.count() == 10 * 2
    assert all(c.params["rows"] <= c.params["cols"] for c in cases)
    assert {c.params["cell"] for c in cases} == {0.3}
    assert {c.params["sensor_range"] for c in cases} == {None}  # the library default
    # every parameter of the study is in every case, in the study's order
    assert list(cases[0].params) == [p.name for p in campaign.study.parameters]
    # the last axis varies fastest
    assert [c.params["planner"] for c in cases[:2]] == ["lawnmower", "probabilistic"]


def test_keys_are_unique_and_hash_canonical_values_and_the_version():
    cases = parse(SWEEP).cases()
    assert len({c.key for c in cases}) == len(cases)
    # "30cm" and 0.3 are the same case
    same = parse(SWEEP.replace('cell = "30cm"', "cell = 0.3")).cases()
    assert [c.key for c in same] == [c.key for c in cases]
    other = parse(SWEEP.replace('cell = "30cm"', 'cell = "31cm"')).cases()
    assert not {c.key for c in other} & {c.key for c in cases}
    newer = parse(SWEEP).cases(version="999.0")
    assert not {c.key for c in newer} & {c.key for c in cases}
    # the key is the documented hash, and the seed its first 63 bits
    first = cases[0]
    assert first.key == case_key("survey", dict(first.params))
    assert first.seed == int(first.key[:16], 16) >> 1 == seed_of(first.key)
    assert 0 <= first.seed < 2**63


def test_a_case_keeps_its_key_whatever_the_order_of_the_axes():
    reordered = """
[campaign]
study = "survey"
where = ["rows <= cols"]
[fixed]
cell = 0.3
[axes]
planner = ["probabilistic", "lawnmower"]
cols = [6, 5, 4, 3]
rows = [6, 5, 4, 3]
"""
    a, b = parse(SWEEP).cases(), parse(reordered).cases()
    assert {c.key: dict(c.params) for c in a} == {c.key: dict(c.params) for c in b}


def test_ranges_by_step_and_by_count():
    text = """
[campaign]
study = "umbmark"
[axes]
runs = { from = 2, to = 10, step = 4 }
ed = { from = 0.99, to = 1.01, count = 5 }
"""
    campaign = parse(text)
    axes = dict(campaign.axes)
    assert axes["runs"] == (2, 6, 10)
    assert axes["ed"] == (0.99, 0.995, 1.0, 1.005, 1.01)  # as typed, not 0.9949999999999999
    assert campaign.count() == 15


def test_robot_files_travel_as_their_toml_text(tmp_path):
    (tmp_path / "fast.toml").write_text(
        robot_to_toml(PAPER_ROBOT).replace('name = "paper"', 'name = "fast"')
    )
    text = '[campaign]\nstudy = "umbmark"\n[axes]\nrobot = ["paper", "fast.toml"]\n'
    campaign = parse(text, tmp_path)
    values = dict(campaign.axes)["robot"]
    assert [v["robot"] for v in values] == ["paper", "fast.toml"]
    assert 'name = "fast"' in values[1]["spec"]
    cases = campaign.cases()
    assert [campaign.column_values(c)["robot"] for c in cases] == ["paper", "fast.toml"]
    # a changed file makes a new case
    (tmp_path / "fast.toml").write_text(
        robot_to_toml(PAPER_ROBOT).replace('name = "paper"', 'name = "faster"')
    )
    again = parse(text, tmp_path).cases()
    assert again[0].key == cases[0].key and again[1].key != cases[1].key


def test_a_campaign_robot_without_speed_is_refused_before_any_case(tmp_path):
    """A robot file may leave out speed and interval (integrating timed logs needs neither),
    but every study simulates or plans: the campaign is refused as it is read."""
    text = robot_to_toml(PAPER_ROBOT)
    (tmp_path / "slow.toml").write_text(
        "\n".join(line for line in text.splitlines() if not line.startswith("speed"))
    )
    with pytest.raises(
        InputError, match=r"a campaign's robot needs the robot's speed .*slow\.toml"
    ):
        parse('[campaign]\nstudy = "umbmark"\n[axes]\nrobot = ["slow.toml"]\n', tmp_path)


def test_every_study_lists_distinct_parameters_with_readable_defaults():
    for study in STUDIES.values():
        names = [p.name for p in study.parameters]
        assert len(names) == len(set(names))
        assert study.headline and set(study.headline) <= set(study.metrics)
        for p in study.parameters:
            p.canonical(p.default, Path("."))  # every default passes its own check


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[campaign]\n[axes]\nrows = [1]\n", "needs study"),
        ('[campaign]\nstudy = "surveys"\n[axes]\nrows = [1]\n', "unknown study 'surveys'"),
        ('[campaign]\nstudy = "survey"\n[axes]\nrow = [4]\n', "has no parameter 'row'"),
        ('[campaign]\nstudy = "survey"\n[fixed]\nspeed = 1\n[axes]\nrows = [4]\n', "'speed'"),
        ('[campaign]\nstudy = "survey"\n[axes]\nrows = []\n', "axis rows is empty"),
        ('[campaign]\nstudy = "survey"\n[axes]\nrows = 4\n', "must be a list or a range"),
        ('[campaign]\nstudy = "survey"\n', "has no [axes]"),
        ('[campaign]\nstudy = "survey"\n[axes]\nrows = [4, 4]\n', "repeats a value"),
        ('[campaign]\nstudy = "survey"\n[axes]\ncell = ["30cm", 0.3]\n', "repeats a value"),
        ('[campaign]\nstudy = "survey"\n[axes]\nrows = [0]\n', "rows = 0: must be at least 1"),
        ('[campaign]\nstudy = "survey"\n[axes]\nrows = [4.5]\n', "must be a whole number"),
        ('[campaign]\nstudy = "survey"\n[axes]\ncell = ["-1cm"]\n', "positive length"),
        ('[campaign]\nstudy = "survey"\n[axes]\nplanner = ["spiral"]\n', "must be one of"),
        ('[campaign]\nstudy = "survey"\n[axes]\nobject = ["1by1"]\n', "must look like"),
        ('[campaign]\nstudy = "survey"\n[axes]\nrobot = ["nope"]\n', "robot = 'nope'"),
        ('[campaign]\nstudy = "mission"\n[axes]\nslip = [0.7]\n', "slip = 0.7: must be in [0"),
        ('[campaign]\nstudy = "mission"\n[axes]\ned = [nan]\n', "ed = nan"),
        ('[campaign]\nstudy = "calibrate"\n[axes]\ndata = ["nowhere"]\n', "neither a shipped"),
        (
            '[campaign]\nstudy = "survey"\n[fixed]\nrows = 4\n[axes]\nrows = [4]\n',
            "both in [fixed] and in [axes]",
        ),
        ('[campaign]\nstudy = "survey"\n[axes]\nrows = { from = 1 }\n', "a range is"),
        ('[campaign]\nstudy = "survey"\n[axes]\nrows = { from = 6, to = 3 }\n', "is empty"),
        ('[campaign]\nstudy = "survey"\n[axes]\nrows = { from = 1, to = 3.5 }\n', "whole"),
        ('[campaign]\nstudy = "survey"\nlimit = 0\n[axes]\nrows = [4]\n', "limit must be"),
        ('[campaign]\nstudy = "survey"\nseeds = 3\n[axes]\nrows = [4]\n', "unknown key(s) seeds"),
        ('[campaign]\nstudy = "survey"\n[axis]\nrows = [4]\n', "unknown table(s) axis"),
        ('[campaign]\nstudy = "survey"\nwhere = ["rows < = cols"]\n[axes]\nrows = [4]\n', "OP"),
        ('[campaign]\nstudy = "survey"\nwhere = ["planner < 3"]\n[axes]\nrows = [4]\n', "not a"),
        ('[campaign]\nstudy = "survey"\nwhere = ["row < 3"]\n[axes]\nrows = [4]\n', "'row'"),
        ('[campaign]\nstudy = "survey"\nwhere = ["rows < nan"]\n[axes]\nrows = [4]\n', "finite"),
        ("[campaign\nstudy = 1", "not valid TOML"),
    ],
)
def test_bad_campaign_files_are_refused_naming_the_problem(text, message):
    with pytest.raises(InputError) as info:
        parse(text)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_an_unknown_study_is_an_unknown_name():
    with pytest.raises(UnknownNameError, match="choose from survey, mission, umbmark, calibrate"):
        parse('[campaign]\nstudy = "x"\n[axes]\nrows = [1]\n')


def test_more_cases_than_the_limit_need_yes():
    campaign = parse(SWEEP.replace('study = "survey"', 'study = "survey"\nlimit = 19'))
    with pytest.raises(InputError, match="20 cases, more than its limit of 19: pass --yes"):
        campaign.check_size(yes=False)
    assert campaign.check_size(yes=True) == 20
    assert parse(SWEEP).limit == DEFAULT_LIMIT
    assert parse(SWEEP).check_size(yes=False) == 20


def test_a_campaign_too_large_to_enumerate_is_refused_even_with_yes():
    text = (
        '[campaign]\nstudy = "survey"\n[axes]\nrows = { from = 1, to = 1000 }\n'
        "cols = { from = 1, to = 1001 }\n"
    )
    campaign = parse(text)
    assert campaign.combinations == 1000 * 1001 > MAX_CASES
    with pytest.raises(InputError, match="1,001,000 combinations; one run enumerates at most"):
        campaign.check_size(yes=True)


def test_constraints_that_exclude_everything_are_refused():
    campaign = parse(SWEEP.replace('["rows <= cols"]', '["rows > cols", "rows < cols"]'))
    with pytest.raises(InputError, match="no cases"):
        campaign.check_size(yes=True)


def test_start_cells_read_as_text_or_arrays():
    text = '[campaign]\nstudy = "survey"\n[axes]\nstart = ["1,2", [0, 3], "auto"]\n'
    assert dict(parse(text).axes)["start"] == ("1,2", "0,3", "auto")
    with pytest.raises(InputError, match="start = 'middle': must be ROW,COL"):
        parse(text.replace('"auto"', '"middle"'))
    with pytest.raises(InputError, match=r"start = \[-1, 0\]"):
        parse(text.replace('"auto"', "[-1, 0]"))
    with pytest.raises(InputError, match="start = '1_0,2': must be ROW,COL"):  # int() reads 10
        parse(text.replace('"auto"', '"1_0,2"'))
