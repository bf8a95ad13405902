"""The report's last section: the references it cites, and what made it (date, versions)."""

from __future__ import annotations

import datetime
import html
import platform
from importlib import metadata
from typing import Final

from robosurvey import __version__
from robosurvey.report.build import Report

__all__ = ["DEPENDENCIES", "REFERENCES", "colophon_section", "versions"]

REFERENCES: Final[tuple[str, ...]] = (
    "Kulkarni, Shirwaikar, Desai and Narvekar. Cumulative Probability based Surveying and "
    "Absolute Positioning System for Mobile Robots. (The paper this report regenerates.)",
    "Borenstein, J. and Feng, L. (1995). UMBmark: a benchmark test for measuring odometry "
    "errors in mobile robots. Proc. SPIE 2591, Mobile Robots X.",
    "Borenstein, J. and Feng, L. (1996). Measurement and correction of systematic odometry "
    "errors in mobile robots. IEEE Trans. Robotics and Automation 12(6):869-880.",
    "Crowley, J. L. and Reignier, P. (1992). Asynchronous control of rotation and translation "
    "for a robot vehicle. Robotics and Autonomous Systems 10(4):243-251.",
    "Koopman, B. O. (1946). Search and Screening. OEG Report 56, Washington.",
    "Washburn, A. R. (2002). Search and Detection, 4th ed. INFORMS.",
    "Antonelli, G., Chiaverini, S. and Fusco, G. (2005). A calibration method for odometry of "
    "mobile robots based on the least-squares technique. IEEE Trans. Robotics 21(5):994-1004.",
    "Chong, K. S. and Kleeman, L. (1997). Accurate odometry and error modelling for a mobile "
    "robot. Proc. IEEE ICRA, 2783-2788.",
    "Sousa, R. B. et al. (2022). OptiOdom: a generic approach for odometry calibration of "
    "wheeled mobile robots. Journal of Intelligent and Robotic Systems 105:39 (the real runs, "
    "MIT licence).",
    "Umeyama, S. (1991). Least-squares estimation of transformation parameters between two "
    "point patterns. IEEE Trans. PAMI 13(4):376-380 (trajectory alignment for APE).",
    "Sturm, J. et al. (2012). A benchmark for the evaluation of RGB-D SLAM systems. Proc. IROS "
    "(the TUM trajectory format).",
)
"""The works the report's sections cite, by author and year."""

DEPENDENCIES: Final[tuple[str, ...]] = (
    "numpy",
    "matplotlib",
    "shapely",
    "pyproj",
    "pandas",
    "polars",
    "pyarrow",
    "tqdm",
)
"""The packages whose versions the report records (robosurvey's own dependencies)."""


def versions() -> dict[str, str]:
    """Python's and every dependency's installed version (``"not installed"`` if missing)."""
    found = {"python": platform.python_version(), "robosurvey": __version__}
    for name in DEPENDENCIES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


def colophon_section(report: Report) -> None:
    """References, then the date, the versions and the options the report was made with."""
    page = report.page
    page.section("references", "References")
    page.raw("<ol>" + "".join(f"<li>{html.escape(r)}</li>" for r in REFERENCES) + "</ol>")
    page.section("made", "How this report was made")
    now = datetime.datetime.now(datetime.UTC).replace(microsecond=0)
    found = versions()
    opts = report.options
    page.text(
        f"Generated {now.isoformat().replace('+00:00', ' UTC')} by robosurvey "
        f"{html.escape(__version__)} on Python {html.escape(found['python'])} "
        f"({html.escape(platform.platform(terse=True))}), seed {opts.seed}"
        f"{', quick mode' if opts.quick else ''}. Dependencies: "
        + ", ".join(
            f"{html.escape(k)} {html.escape(v)}" for k, v in found.items() if k in DEPENDENCIES
        )
        + "."
    )
    report.results.setdefault("meta", {}).update(
        {"generated_utc": now.isoformat(), "versions": found}
    )
