"""Figures for plots (the optional ``plot`` extra): matplotlib's object API on the Agg
canvas, so no display, no global pyplot state and the same PNG from the same data.
matplotlib is imported only when a figure is made.
"""
from __future__ import annotations

from pathlib import Path


def new_figure(width: float = 8.0, height: float = 4.0):
    """An empty matplotlib Figure of ``width`` x ``height`` inches at 100 dpi."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("plots need matplotlib: pip install 'pcbl[plot]'") from None
    figure = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(figure)
    return figure


def save_png(figure, path: str | Path, *, crop: bool = False) -> Path:
    """Lay ``figure`` out and write it to ``path`` as PNG; with ``crop`` the image is
    the box of everything drawn (text placed beside the axes included), not the
    figure's size."""
    path = Path(path)
    figure.tight_layout()
    figure.savefig(path, format="png", bbox_inches="tight" if crop else None)
    return path
