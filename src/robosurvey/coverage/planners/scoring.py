"""What planners minimise: the exact expected detection time, in steps or in seconds."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.blocks import BlockModel, block_model, block_model_support
from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.metrics import expected_value, step_times
from robosurvey.coverage.planners.registry import PlanRequest

__all__ = ["ExpectedTime", "expected_time"]

_KNOWN = 2
"""Walks whose step probabilities an :class:`ExpectedTime` keeps: the one tries are made
from and the last try (which becomes the one tries are made from when it is kept)."""


def expected_time(cells: NDArray[np.int64], request: PlanRequest) -> float:
    """Exact expected detection time of a path given detection: steps, or seconds when the
    request has a robot (:func:`~robosurvey.coverage.metrics.step_times`). Computed with the
    block model where it applies (equal to the exact model, and faster), else the exact
    model."""
    return ExpectedTime(request)(cells)


class ExpectedTime:
    """:func:`expected_time` of one request's walks, scoring only the steps a walk does not
    share with one scored before (:meth:`changed`).

    An improvement step tries many walks that each differ from the current one only after
    some step: they share its first cells, and the probability that a step detects the
    object depends only on the path up to that step (:mod:`robosurvey.coverage.blocks`,
    :func:`~robosurvey.coverage.exact.detection_probabilities`, ``from_step``). The shared
    steps' probabilities are taken from the current walk and only the rest is computed;
    the expected value is then formed from the whole array exactly as for a walk scored
    whole, so :meth:`changed` returns the same number as :meth:`__call__`, bit for bit
    (tested).
    """

    def __init__(self, request: PlanRequest) -> None:
        self.request = request
        grid, target, r = request.grid, request.target, request.sensor_range
        self._model: BlockModel | None = (
            block_model(grid, target, r) if block_model_support(grid, target, r) is None else None
        )
        self._known: list[tuple[NDArray[np.int64], NDArray[np.float64]]] = []

    def probabilities(
        self, cells: NDArray[np.int64], *, from_step: int = 0
    ) -> NDArray[np.float64]:
        """``(K,)`` detection probability of each step from ``from_step`` on (see the
        models' ``from_step``)."""
        if self._model is not None:
            return self._model.probabilities(cells, from_step=from_step)
        request = self.request
        return detection_probabilities(
            cells,
            request.grid,
            request.target,
            sensor_range=request.sensor_range,
            from_step=from_step,
        )

    def __call__(self, cells: NDArray[np.int64]) -> float:
        """The expected detection time of ``cells`` ``(K, 2)``, every step computed."""
        return self._value(cells, self.probabilities(cells))

    def changed(self, cells: NDArray[np.int64], base: NDArray[np.int64], shared: int) -> float:
        """The expected detection time of ``cells``, whose first ``shared`` cells are those of
        ``base`` (checked): the probabilities of those steps are ``base``'s (computed now
        unless ``base`` is one of the last walks scored), the rest computed.

        Raises
        ------
        ValueError
            ``cells`` and ``base`` differ within their first ``shared`` cells.
        """
        if shared > min(len(cells), len(base)) or not np.array_equal(
            cells[:shared], base[:shared]
        ):
            raise ValueError(f"the walks do not share their first {shared} cells")
        known = next((p for walk, p in self._known if walk is base), None)
        if known is None:
            known = self.probabilities(base)
        self._remember(base, known)
        p = self.probabilities(cells, from_step=shared)
        p[:shared] = known[:shared]
        return self._value(cells, p)

    def _value(self, cells: NDArray[np.int64], p: NDArray[np.float64]) -> float:
        self._remember(cells, p)
        request = self.request
        if request.robot is None:
            values = np.arange(len(cells), dtype=np.float64)
        else:
            values = step_times(cells, request.grid, request.robot, turn=request.turn)
        return expected_value(p, values)

    def _remember(self, cells: NDArray[np.int64], p: NDArray[np.float64]) -> None:
        self._known = [*(k for k in self._known if k[0] is not cells), (cells, p)][-_KNOWN:]
