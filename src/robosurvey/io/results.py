"""Results as JSON: numpy values converted, non-finite numbers written as ``null``."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

__all__ = ["dumps", "json_ready"]


def json_ready(value: Any) -> Any:
    """A copy of ``value`` that :func:`json.dumps` accepts with ``allow_nan=False``.

    numpy scalars and arrays become Python numbers and lists; NaN and infinities (an undefined
    efficiency, a missing confidence interval) become ``None``.
    """
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, np.generic):
        return json_ready(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value: Any) -> str:
    """Indented JSON text of ``value`` (see :func:`json_ready`), ending with a newline.

    >>> dumps({"efficiency": float("nan"), "ci95": (1.0, 2.0)})
    '{\\n "efficiency": null,\\n "ci95": [\\n  1.0,\\n  2.0\\n ]\\n}\\n'
    """
    return json.dumps(json_ready(value), indent=1, allow_nan=False) + "\n"
