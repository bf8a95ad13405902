import json
import subprocess
import sys


def test_core_packages_do_not_import_matplotlib():
    code = (
        "import sys, robosurvey.coverage.survey, robosurvey.coverage.planners, robosurvey.robot;"
        "import robosurvey.coverage.field, robosurvey.io.fields;"
        "import robosurvey.odometry;"
        "print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_command_line_imports_no_progress_bar_until_one_is_shown():
    # tqdm's import (with importlib.metadata) is 0.09 s of every command's start
    code = "import sys, robosurvey.cli; print(sorted(m for m in sys.modules if 'tqdm' in m))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


HEAVY = ("numpy", "polars", "pyarrow", "shapely", "pyproj", "matplotlib")
"""What a command pays for only when it runs (``benchmarks/startup.py``): the parser and
``--help`` of every command are built from :mod:`robosurvey.choices` and argparse alone."""


def _heavy_after(code: str) -> list[str]:
    """The heavy packages in ``sys.modules`` after ``code`` runs in a fresh interpreter."""
    script = f"{code}\nimport json, sys; print(json.dumps([m.split('.')[0] for m in sys.modules]))"
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    loaded = set(json.loads(done.stdout.strip().splitlines()[-1]))
    return sorted(loaded & set(HEAVY))


def test_building_the_whole_parser_imports_no_heavy_library():
    assert _heavy_after("import robosurvey.cli; robosurvey.cli.build_parser()") == []


def test_the_help_of_every_command_imports_no_heavy_library():
    code = """
import argparse, contextlib, io
from robosurvey.cli import build_parser, main

def leaves(parser, words):
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield words
    for action in subs:
        for name, child in action.choices.items():
            yield from leaves(child, [*words, name])

commands = list(leaves(build_parser(), []))
assert len(commands) > 10, commands
for words in [[], *commands]:
    with contextlib.redirect_stdout(io.StringIO()) as shown:
        assert main([*words, "--help"]) == 0, words
    assert "usage: robosurvey" in shown.getvalue(), words
"""
    assert _heavy_after(code) == []


def test_the_check_can_fail():
    # a command that runs imports what it needs: the check above sees it
    assert "numpy" in _heavy_after("from robosurvey.cli import main; main(['odometry', 'bound'])")


def test_the_choices_are_what_the_implementations_register():
    from robosurvey import choices
    from robosurvey.coverage.planners import registry
    from robosurvey.io.logs import COUNTERS
    from robosurvey.odometry.methods import METHODS
    from robosurvey.odometry.validation import VALIDATION_METHODS

    assert set(registry._REGISTRY) == set(choices.PLANNERS)
    assert tuple(METHODS) == choices.METHOD_NAMES
    assert tuple(VALIDATION_METHODS) == choices.VALIDATION_NAMES
    assert COUNTERS is choices.COUNTERS


def test_a_survey_and_a_path_written_as_json_import_no_polars(tmp_path):
    # polars (0.15-0.25 s of a process's start) only where a CSV is read or written
    path = tmp_path / "path.json"
    code = f"""
import contextlib, io
from robosurvey.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    assert main(["survey", "--rows", "3", "--cols", "4", "--quiet"]) == 0
    assert main(["plan", "--rows", "3", "--cols", "4", "--out", {str(path)!r}]) == 0
"""
    assert "polars" not in _heavy_after(code)
    assert path.read_text().startswith("{")
    csv = 'from robosurvey.cli import main; main(["plan", "--rows", "3", "--cols", "4"])'
    assert "polars" in _heavy_after(csv)  # the path's CSV writer is polars'
