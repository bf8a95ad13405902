"""What planners minimise: the exact expected detection time, in steps or in seconds."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.metrics import expected_value, step_times
from robosurvey.coverage.planners.registry import PlanRequest

__all__ = ["expected_time"]


def expected_time(cells: NDArray[np.int64], request: PlanRequest) -> float:
    """Exact expected detection time of a path given detection: steps, or seconds when the
    request has a robot (:func:`~robosurvey.coverage.metrics.step_times`)."""
    p = detection_probabilities(
        cells, request.grid, request.target, sensor_range=request.sensor_range
    )
    if request.robot is None:
        values = np.arange(len(cells), dtype=np.float64)
    else:
        values = step_times(cells, request.grid, request.robot, turn=request.turn)
    return expected_value(p, values)
