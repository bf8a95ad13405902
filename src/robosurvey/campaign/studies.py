"""The studies a campaign can run on each combination of its axes.

Each study is one registered :class:`Study`: its parameters (the axes a campaign may sweep,
with the command line's defaults), the figures it measures, and a function of one case that
calls the same library functions as the matching command (``survey``, ``mission``,
``umbmark simulate``, ``umbmark calibrate`` / ``calibrate lsq``). A case function is pure:
its canonical parameters and its seed determine its figures, wherever it runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, Literal

from robosurvey.campaign.parameters import (
    ColumnType,
    Parameter,
    choice,
    data_label,
    data_set,
    field_file,
    file_label,
    length,
    object_sides,
    real,
    robot,
    robot_label,
    start_cell,
    whole,
)
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.planners import PLANNERS, Start
from robosurvey.errors import InputError, UnknownNameError
from robosurvey.odometry.methods import METHODS
from robosurvey.odometry.simulator import ERROR_RATIO_RANGE, RobotErrors
from robosurvey.robot import TURN_KINDS, RobotSpec, robot_from_toml

__all__ = ["STUDIES", "Study", "StudyName", "get_study"]

StudyName = Literal["survey", "mission", "umbmark", "calibrate"]

CaseFunction = Callable[[Mapping[str, Any], int], dict[str, Any]]
"""``(canonical parameters, seed) -> measured figures``."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Study:
    """A kind of experiment a campaign runs once per case.

    Attributes
    ----------
    name
        As written in a campaign file (``study = "survey"``).
    help
        One line on what a case is.
    parameters
        Every parameter, in column order.
    metrics
        The figures a case measures and their column types (missing values are null).
    headline
        The figures the summary tabulates, most important first.
    run
        The case function.
    """

    name: str
    help: str
    parameters: tuple[Parameter, ...]
    metrics: Mapping[str, ColumnType]
    headline: tuple[str, ...]
    run: CaseFunction

    def parameter(self, name: str) -> Parameter:
        """The parameter called ``name``.

        Raises
        ------
        UnknownNameError
            Naming the study's parameters.
        """
        for p in self.parameters:
            if p.name == name:
                return p
        raise UnknownNameError(
            f"study {self.name!r} has no parameter {name!r}; its parameters are "
            f"{', '.join(p.name for p in self.parameters)}"
        )


# --- shared parameters ------------------------------------------------------------------------


def _area(field: bool = False) -> tuple[Parameter, ...]:
    """The area's parameters; with ``field``, also the files of an irregular field (then
    ``rows`` and ``cols`` default to 8 only without an ``area`` file)."""
    default = None if field else 8
    note = " (default 8, not with area)" if field else ""
    files = (
        Parameter(
            name=name,
            column="str",
            default=None,
            read=field_file,
            label=file_label,
            help=what,
        )
        for name, what in (
            ("area", "a polygon (GeoJSON, WKT) or free-cell mask (CSV, .npy) file"),
            ("obstacles", "obstacle polygons, in the area's frame"),
            ("prior", "the object's prior per cell (CSV, .npy) or as weighted polygons"),
        )
    )
    return (
        Parameter(
            name="rows", column="int", default=default, read=whole(1), help="cells along y" + note
        ),
        Parameter(
            name="cols", column="int", default=default, read=whole(1), help="cells along x" + note
        ),
        *(files if field else ()),
        Parameter(name="cell", column="float", default=0.3, read=length, help="cell side [m]"),
        Parameter(
            name="object",
            column="str",
            default="0.5x0.25",
            read=object_sides,
            help="object sides DXxDY, in cells when unitless",
        ),
        Parameter(
            name="sensor_range",
            column="float",
            default=None,
            read=length,
            help="sensor range [m] (default: half a cell)",
        ),
    )


def _robot(default: str = "paper") -> Parameter:
    return Parameter(
        name="robot",
        column="str",
        default=default,
        read=robot,
        label=robot_label,
        help="a preset (paper) or a robot TOML file, relative to the campaign file",
    )


_PLANNER = Parameter(
    name="planner",
    column="str",
    default="probabilistic",
    read=choice(tuple(PLANNERS)),
    help=f"one of {', '.join(PLANNERS)}",
)

_ERROR_MODEL = (
    Parameter(
        name="ed",
        column="float",
        default=1.0,
        read=real(*ERROR_RATIO_RANGE, high_open=False),  # RobotErrors' own range
        help="true D_R / D_L",
    ),
    Parameter(
        name="eb",
        column="float",
        default=1.0,
        read=real(*ERROR_RATIO_RANGE, high_open=False),
        help="true / nominal wheelbase",
    ),
    Parameter(
        name="slip",
        column="float",
        default=0.0,
        read=real(0, 0.5),
        help="std of each wheel's relative slip per interval",
    ),
)
"""The true robot's systematic errors and slip (:class:`RobotErrors`), as the commands take
them (``--ed``, ``--eb``, ``--slip``)."""


def _turns(default: str, help: str) -> Parameter:
    return Parameter(
        name="turns", column="str", default=default, read=choice(TURN_KINDS), help=help
    )


_REPLICATE = Parameter(
    name="replicate",
    column="int",
    default=0,
    read=whole(0),
    help="replicate number: cases that differ only in it draw independent random numbers",
)


def _grid_and_target(p: Mapping[str, Any]) -> tuple[Grid, Target]:
    if p.get("area") or p.get("obstacles") or p.get("prior"):
        from robosurvey.io.fields import load_field

        def path(name: str) -> str | None:
            return p[name]["path"] if p.get(name) else None

        area = path("area")
        rows, cols = (p["rows"], p["cols"]) if area else (p["rows"] or 8, p["cols"] or 8)
        grid = load_field(
            cell_size=p["cell"],
            area=area,
            rows=rows,
            cols=cols,
            obstacles=path("obstacles"),
            prior=path("prior"),
        ).grid
    else:
        grid = Grid(rows=p["rows"] or 8, cols=p["cols"] or 8, cell_size=p["cell"])
    target = Target.from_text(p["object"], cell_size=grid.cell_size)
    target.check_fits(grid)
    return grid, target


def _start(text: str | None) -> Start | None:
    if text is None:
        return None
    if text == "auto":
        return "auto"
    row, col = text.split(",")
    return int(row), int(col)


def _spec(canonical: Mapping[str, str]) -> RobotSpec:
    return robot_from_toml(canonical["spec"], source=canonical["robot"])


# --- survey -----------------------------------------------------------------------------------


def _survey(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
    from robosurvey.coverage.survey import compare_planners

    grid, target = _grid_and_target(p)
    comparison = compare_planners(
        grid,
        target,
        planners=[p["planner"]],
        sensor_range=p["sensor_range"],
        robot=_spec(p["robot"]),
        turn=p["turns"],
        trials=p["trials"],
        rng=seed,
        start=_start(p["start"]),
    )
    e = comparison.evaluations[0]
    mc = e.montecarlo
    return {
        "free_cells": comparison.grid.n_free,
        "steps": e.shape.steps,
        "length_m": e.shape.length,
        "turns_made": e.shape.turns,
        "revisits": e.shape.revisits,
        "coverage": e.coverage,
        "detection_probability": e.detection_probability,
        "expected_steps": e.expected_steps,
        "expected_s": e.expected_s,
        "efficiency": e.efficiency,
        "efficiency_time": e.efficiency_time,
        "limit_steps": comparison.limit_steps,
        "limit_s": comparison.limit_s,
        "mc_expected_steps": mc.expected_steps if mc else None,
        "mc_ci95_low": mc.ci95_steps[0] if mc else None,
        "mc_ci95_high": mc.ci95_steps[1] if mc else None,
        "mc_detected_fraction": mc.detected_fraction if mc else None,
    }


SURVEY: Final = Study(
    name="survey",
    help="one planner's path on one area, judged by its exact detection curve (robosurvey survey)",
    parameters=(
        *_area(field=True),
        _PLANNER,
        Parameter(
            name="start",
            column="str",
            default=None,
            read=start_cell,
            help='start cell "ROW,COL", or "auto" (default: 0,0, or the first free cell)',
        ),
        _robot(),
        _turns("pivot", "turn kind for the time model"),
        Parameter(
            name="trials",
            column="int",
            default=0,
            read=whole(0),
            help="Monte Carlo objects (0: the exact model only)",
        ),
        _REPLICATE,
    ),
    metrics={
        "free_cells": "int",
        "steps": "int",
        "length_m": "float",
        "turns_made": "int",
        "revisits": "int",
        "coverage": "float",
        "detection_probability": "float",
        "expected_steps": "float",
        "expected_s": "float",
        "efficiency": "float",
        "efficiency_time": "float",
        "limit_steps": "float",
        "limit_s": "float",
        "mc_expected_steps": "float",
        "mc_ci95_low": "float",
        "mc_ci95_high": "float",
        "mc_detected_fraction": "float",
    },
    headline=("expected_steps", "expected_s", "efficiency"),
    run=_survey,
)


# --- mission ----------------------------------------------------------------------------------


def _errors(p: Mapping[str, Any]) -> RobotErrors:
    return RobotErrors(
        ed=p["ed"],
        eb=p["eb"],
        slip=p["slip"],
        bump_rate=p.get("bump_rate", 0.0),
        bump_heading=p.get("bump_heading", 0.0),
    )


def _mission(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
    from robosurvey.mission import run_mission

    grid, target = _grid_and_target(p)
    result = run_mission(
        grid,
        _spec(p["robot"]),
        truth=_spec(p["built"]) if p["built"] is not None else None,
        planner=p["planner"],
        target=target,
        sensor_range=p["sensor_range"],
        turns=p["turns"],
        errors=_errors(p),
        method=p["method"],
        objects=p["objects"],
        rng=seed,
    )
    doc = result.to_dict()
    found = sum(o["detected"] for o in doc["objects"])
    return {
        "duration_s": doc["duration_s"],
        "found": found,
        "found_fraction": found / len(doc["objects"]) if doc["objects"] else math.nan,
        "reporting_error_mean_m": doc["reporting_error_m"]["mean"],
        "reporting_error_max_m": doc["reporting_error_m"]["max"],
        "drift_final_m": doc["drift"]["final_m"],
        "drift_max_m": doc["drift"]["max_m"],
        "explored_fraction": doc["explored"]["true_fraction"],
        "planned_fraction": doc["explored"]["plan_fraction"],
        "missed_cells": len(doc["explored"]["missed_cells"]),
    }


MISSION: Final = Study(
    name="mission",
    help="a surveying mission on the ground-truth simulator (robosurvey mission)",
    parameters=(
        *_area(),
        _PLANNER,
        _robot(),
        Parameter(
            name="built",
            column="str",
            default=None,
            read=robot,
            label=robot_label,
            help="the robot as built (default: robot without its calibration multipliers)",
        ),
        _turns("pivot", "turn kind"),
        Parameter(
            name="method",
            column="str",
            default="exact",
            read=choice(tuple(METHODS)),
            help=f"odometry method, one of {', '.join(METHODS)}",
        ),
        *_ERROR_MODEL,
        Parameter(
            name="bump_rate",
            column="float",
            default=0.0,
            read=real(0, 1, high_open=False),
            help="bumps per interval",
        ),
        Parameter(
            name="bump_heading",
            column="float",
            default=0.0,
            read=real(0, math.pi, high_open=False),  # RobotErrors' own range
            help="bump heading std [rad]",
        ),
        Parameter(name="objects", column="int", default=10, read=whole(0), help="hidden objects"),
        _REPLICATE,
    ),
    metrics={
        "duration_s": "float",
        "found": "int",
        "found_fraction": "float",
        "reporting_error_mean_m": "float",
        "reporting_error_max_m": "float",
        "drift_final_m": "float",
        "drift_max_m": "float",
        "explored_fraction": "float",
        "planned_fraction": "float",
        "missed_cells": "int",
    },
    headline=("found_fraction", "reporting_error_mean_m", "drift_final_m"),
    run=_mission,
)


# --- umbmark ----------------------------------------------------------------------------------


def _umbmark(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
    from robosurvey.odometry.umbmark import calibrate_simulated

    spec = _spec(p["robot"])
    result = calibrate_simulated(
        spec,
        errors=_errors(p),
        side=p["side"],
        runs=p["runs"],
        turns=p["turns"],
        iterations=p["iterations"],
        rng=seed,
    )
    estimate = result.estimate.to_dict(spec)
    return {
        "emax_syst_before_m": result.before.emax_syst,
        "emax_syst_after_m": result.after.emax_syst,
        "improvement": result.improvement,
        "ed_found": estimate["ed"],
        "eb_found": estimate["eb"],
        "iterations_run": len(result.history) - 1,
    }


UMBMARK: Final = Study(
    name="umbmark",
    help="UMBmark on the simulator, calibrate, UMBmark again (robosurvey umbmark simulate)",
    parameters=(
        _robot(),
        Parameter(name="side", column="float", default=4.0, read=length, help="square side [m]"),
        Parameter(name="runs", column="int", default=5, read=whole(1), help="runs per direction"),
        *_ERROR_MODEL,
        _turns("spin", "spin (on the spot, Borenstein) or pivot (on one wheel, the paper)"),
        Parameter(
            name="iterations",
            column="int",
            default=1,
            read=whole(1),
            help="calibrate up to this many times while E_max,syst improves",
        ),
        _REPLICATE,
    ),
    metrics={
        "emax_syst_before_m": "float",
        "emax_syst_after_m": "float",
        "improvement": "float",
        "ed_found": "float",
        "eb_found": "float",
        "iterations_run": "int",
    },
    headline=("emax_syst_before_m", "emax_syst_after_m", "improvement"),
    run=_umbmark,
)


# --- calibrate --------------------------------------------------------------------------------

CALIBRATION_METHODS: Final = ("umbmark", "lsq")


def _run_files(canonical: Mapping[str, str]) -> list[Path]:
    from robosurvey.data import optiodom_runs

    if "set" in canonical:
        return optiodom_runs(canonical["set"])
    files = sorted(Path(canonical["folder"]).glob("*_run-*.csv"))
    if not files:
        raise InputError(f"no *_run-*.csv files in {canonical['folder']}")
    return files


def _calibrate(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
    from robosurvey.io.optiodom import read_optiodom
    from robosurvey.odometry.umbmark import calibrate_recorded, improvement, umbmark_from_runs

    spec, side, runs = read_optiodom(_run_files(p["data"]))
    side = p["side"] if p["side"] is not None else side
    if side is None:
        raise InputError("the data set does not state the square side: give side")
    if p["method"] == "umbmark":
        result = calibrate_recorded(runs, spec, side=side, iterations=p["iterations"])
        before, after, corrected = result.before, result.after, result.corrected
    else:
        from robosurvey.odometry.calibration import calibrate_lsq

        pieces = [piece for run in runs for piece in run.pieces(p["pieces"])]
        corrected = calibrate_lsq(pieces, spec).corrected
        before = umbmark_from_runs(runs, spec, side=side)
        after = umbmark_from_runs(runs, corrected, side=side)
    left, right = corrected.wheel_diameters
    return {
        "runs_used": len(runs),
        "emax_syst_before_m": before.emax_syst,
        "emax_syst_after_m": after.emax_syst,
        "improvement": improvement(before.emax_syst, after.emax_syst),
        "ed_found": corrected.right_scale / corrected.left_scale,
        "eb_found": corrected.wheel_separation / spec.wheel_separation,
        "left_diameter_m": left,
        "right_diameter_m": right,
        "wheelbase_m": corrected.wheel_separation,
    }


CALIBRATE: Final = Study(
    name="calibrate",
    help="calibrate from recorded runs with ground truth, UMBmark before and after "
    "(robosurvey umbmark calibrate, calibrate lsq)",
    parameters=(
        Parameter(
            name="data",
            column="str",
            default="square-230620202317",
            read=data_set,
            label=data_label,
            help="a shipped OptiOdom set or a folder of OptiOdom files",
        ),
        Parameter(
            name="method",
            column="str",
            default="umbmark",
            read=choice(CALIBRATION_METHODS),
            help=f"one of {', '.join(CALIBRATION_METHODS)}",
        ),
        Parameter(
            name="side",
            column="float",
            default=None,
            read=length,
            help="square side [m] (default: from the data set)",
        ),
        Parameter(
            name="iterations",
            column="int",
            default=1,
            read=whole(1),
            help="UMBmark: calibrate up to this many times while E_max,syst improves",
        ),
        Parameter(
            name="pieces",
            column="int",
            default=4,
            read=whole(1),
            help="lsq: cut each run into this many pieces",
        ),
    ),
    metrics={
        "runs_used": "int",
        "emax_syst_before_m": "float",
        "emax_syst_after_m": "float",
        "improvement": "float",
        "ed_found": "float",
        "eb_found": "float",
        "left_diameter_m": "float",
        "right_diameter_m": "float",
        "wheelbase_m": "float",
    },
    headline=("emax_syst_after_m", "improvement"),
    run=_calibrate,
)


STUDIES: Final[dict[str, Study]] = {s.name: s for s in (SURVEY, MISSION, UMBMARK, CALIBRATE)}
"""Every study by name."""


def get_study(name: str) -> Study:
    """The study called ``name``.

    Raises
    ------
    UnknownNameError
        Naming the studies there are.
    """
    if name not in STUDIES:
        raise UnknownNameError(f"unknown study {name!r}; choose from {', '.join(STUDIES)}")
    return STUDIES[name]
