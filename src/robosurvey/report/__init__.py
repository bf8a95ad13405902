"""The report: one self-contained HTML page, ``results.json`` and the figures as PNG.

This package arranges results the library computes; it computes nothing itself.
:data:`SECTIONS` lists the sections in the order they run; the claims section runs last (it
reads the others' numbers) and places itself first on the page.
"""

from __future__ import annotations

from robosurvey.report.build import Section
from robosurvey.report.calibration import umbmark_sections
from robosurvey.report.claims import claims_section
from robosurvey.report.colophon import colophon_section
from robosurvey.report.fields import irregular_field
from robosurvey.report.held_out import held_out_section
from robosurvey.report.mission import mission_section
from robosurvey.report.optimum import optimum_section
from robosurvey.report.positioning import odometry_sections
from robosurvey.report.surveying import model_figures, paper_areas, planner_sweep

__all__ = ["SECTIONS"]

SECTIONS: list[Section] = [
    paper_areas,
    model_figures,
    planner_sweep,
    optimum_section,
    irregular_field,
    odometry_sections,
    umbmark_sections,
    held_out_section,
    mission_section,
    claims_section,
    colophon_section,
]
