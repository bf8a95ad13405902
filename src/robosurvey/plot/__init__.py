"""Figures. The only package that imports matplotlib; every drawing function takes ``ax`` first.

Figures are built as :class:`matplotlib.figure.Figure` objects, never through ``pyplot``, so
nothing here touches a global figure state or needs a display. They are rendered to bytes
(:func:`figure_bytes`) and written by the caller: the command line's output writer
(:mod:`robosurvey.cli.outputs`) or the report.
"""

from __future__ import annotations

import io

from matplotlib.figure import Figure

__all__ = ["figure_bytes"]


def figure_bytes(fig: Figure, fmt: str = "png", *, dpi: int = 130) -> bytes:
    """Render ``fig`` as ``fmt`` (``png``, ``svg`` or ``pdf``) and return the file's bytes."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt, dpi=dpi, bbox_inches="tight")
    return buffer.getvalue()
