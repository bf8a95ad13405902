"""Fixtures shared by the tests: the command line, figures, the shipped field, the stored
optima."""

import csv
import os
from collections.abc import Callable
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from hypothesis import settings

from robosurvey.cli import main
from robosurvey.coverage.field import Field
from robosurvey.data import FIELDS_DIR
from robosurvey.io.fields import load_field

# Property tests draw fresh examples on every local run (that is how they find new failures);
# CI (.ci/run) sets HYPOTHESIS_PROFILE=ci so that its verdict depends on the commit alone. A
# failure prints the blob that replays it (@reproduce_failure).
settings.register_profile("default", print_blob=True)
settings.register_profile("ci", derandomize=True, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@pytest.fixture
def cli(capsys: pytest.CaptureFixture[str]) -> Callable[..., tuple[int, str, str]]:
    """Run ``robosurvey`` in this process: ``cli(*argv) -> (exit status, stdout, stderr)``."""

    def run(*argv: str) -> tuple[int, str, str]:
        status = main(list(argv))
        out, err = capsys.readouterr()
        return status, out, err

    return run


@pytest.fixture
def assert_figure() -> Callable[[Path], None]:
    """Check that a file is a PNG that decodes to a picture with something drawn on it."""

    def check(path: Path) -> None:
        image = matplotlib.image.imread(path)
        assert image.ndim == 3 and min(image.shape[:2]) >= 200, image.shape
        assert np.ptp(image[..., :3]) > 0.5, "the figure is blank"

    return check


@pytest.fixture
def shipped_l_field() -> Callable[..., Field]:
    """The shipped L-field with its pond and prior at 5 m cells: ``shipped_l_field(angle)``
    (``"auto"`` along the field, as the report has it; default 0, the map's axes)."""

    def load(angle: float | str = 0.0) -> Field:
        return load_field(
            cell_size=5.0,
            area=FIELDS_DIR / "l-field.geojson",
            obstacles=FIELDS_DIR / "l-field-pond.geojson",
            prior=FIELDS_DIR / "l-field-prior.geojson",
            angle=angle,  # type: ignore[arg-type]
        )

    return load


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """Print the bad-input suite's counts (rows run, rows that ended cleanly) and the docs
    examples' times and opt-outs."""
    import sys

    module = sys.modules.get("test_bad_input") or sys.modules.get("tests.test_bad_input")
    if module is not None and module.TALLY["cases"]:
        tally = module.TALLY
        terminalreporter.write_line(
            f"bad-input suite: {tally['cases']} cases, {tally['clean']} clean "
            f"(exit 2, one line naming the bad value, no traceback, no file changed)"
        )
    docs = sys.modules.get("test_docs_examples") or sys.modules.get("tests.test_docs_examples")
    if docs is not None and docs.TIMINGS:
        slowest = sorted(docs.TIMINGS, key=lambda x: -x[1])[:5]
        terminalreporter.write_line(
            f"docs examples: {len(docs.TIMINGS)} run in {sum(t for _, t in docs.TIMINGS):.1f} s; "
            "slowest: " + "; ".join(f"{name[:60]} {t:.1f} s" for name, t in slowest)
        )
        terminalreporter.write_line(f"docs examples not run: {len(docs.OPTED_OUT)}")
        for example in docs.OPTED_OUT:
            terminalreporter.write_line(f"  {example.name}: {example.skip}")


@pytest.fixture(scope="session")
def stored_optima() -> dict[tuple[int, int, float, float], float]:
    """The stored exact optima (every walk, corner start) of every grid 4x4 .. 5x6 and object
    of the targets, by (rows, cols, dx, dy)."""
    path = Path(__file__).parent / "data" / "optimum_small_grids.csv"
    lines = path.read_text().splitlines()
    rows = csv.DictReader(line for line in lines if not line.startswith("#"))
    return {
        (int(r["rows"]), int(r["cols"]), float(r["dx"]), float(r["dy"])): float(r["optimum"])
        for r in rows
    }
