"""Figures for plots (the optional ``plot`` extra): matplotlib's object API on the Agg
canvas, so no display and no global pyplot state.  :func:`save_figure` is the one place
a figure is written: PNG, SVG or PDF by the file's suffix, the same bytes from the same
data (no dates or random ids in SVG and PDF).  matplotlib is imported only when a
figure is made.
"""
from __future__ import annotations

from pathlib import Path

FORMATS = ("png", "svg", "pdf")
"""The formats a figure is written in, chosen by the suffix of its file name."""

_STABLE = {"png": {}, "svg": {"Date": None}, "pdf": {"CreationDate": None, "ModDate": None}}
"""Metadata that keeps each format's bytes the same from run to run (matplotlib would
write the time of saving)."""


def figure_format(path: str | Path) -> str:
    """The format ``path`` names by its suffix (case-insensitive): one of :data:`FORMATS`;
    ValueError naming the allowed suffixes otherwise."""
    suffix = Path(path).suffix.lower().removeprefix(".")
    if suffix not in FORMATS:
        given = f"unknown figure format '.{suffix}'" if suffix else "no figure format"
        raise ValueError(f"{given} in {Path(path).name}; use .png, .svg or .pdf")
    return suffix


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


def save_figure(figure, path: str | Path, *, crop: bool = False, layout: bool = True) -> Path:
    """Write ``figure`` to ``path`` in the format its suffix names (:func:`figure_format`).

    With ``layout`` the subplots are laid out first (``tight_layout``; a figure whose
    axes are placed by hand passes False); with ``crop`` the image is the box of
    everything drawn (text placed beside the axes included), not the figure's size.
    """
    from matplotlib import rc_context

    path = Path(path)
    kind = figure_format(path)
    if layout:
        figure.tight_layout()
    with rc_context({"svg.hashsalt": "pcbl"}):       # SVG ids from a fixed salt, not random
        figure.savefig(path, format=kind, metadata=_STABLE[kind],
                       bbox_inches="tight" if crop else None)
    return path
