"""What planners minimise: the exact expected detection time, in steps or in seconds."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.blocks import block_model, block_model_support
from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.metrics import expected_value, step_times
from robosurvey.coverage.planners.registry import PlanRequest

__all__ = ["expected_time"]


def expected_time(cells: NDArray[np.int64], request: PlanRequest) -> float:
    """Exact expected detection time of a path given detection: steps, or seconds when the
    request has a robot (:func:`~robosurvey.coverage.metrics.step_times`). Computed with the
    block model where it applies (equal to the exact model, and faster), else the exact
    model."""
    grid, target, r = request.grid, request.target, request.sensor_range
    if block_model_support(grid, target, r) is None:
        p = block_model(grid, target, r).probabilities(cells)
    else:
        p = detection_probabilities(cells, grid, target, sensor_range=r)
    if request.robot is None:
        values = np.arange(len(cells), dtype=np.float64)
    else:
        values = step_times(cells, request.grid, request.robot, turn=request.turn)
    return expected_value(p, values)
