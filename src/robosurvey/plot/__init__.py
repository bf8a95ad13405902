"""Figures. The only package that imports matplotlib; every drawing function takes ``ax`` first.

Figures are built as :class:`matplotlib.figure.Figure` objects, never through ``pyplot``, so
nothing here touches a global figure state or needs a display.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from robosurvey.io.atomic import atomic_open

__all__ = ["save_figure"]


def save_figure(fig: Figure, path: str | Path, *, dpi: int = 130) -> None:
    """Save ``fig`` as PNG (or the format the suffix names) atomically."""
    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    with atomic_open(path, "wb") as handle:
        fig.savefig(handle, format=fmt, dpi=dpi, bbox_inches="tight")
