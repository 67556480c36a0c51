"""Where the files shipped with PCBL are: the controllers written in PCBL.

In a source checkout they are the repository's ``controllers/`` folder; an installed
wheel carries a copy inside the package (``pcbl/controllers``, see pyproject.toml),
so ``pcbl experiment ...`` and ``pcbl bench genghis`` work after a plain
``pip install .`` from any directory.
"""
from __future__ import annotations

import importlib.resources
from pathlib import Path


def controllers_dir() -> Path:
    """The folder holding ``genghis/`` and ``examples/`` controllers."""
    packaged = Path(str(importlib.resources.files("pcbl").joinpath("controllers")))
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parent.parent / "controllers"


def controller(*parts: str) -> Path:
    """A shipped controller file, e.g. ``controller("genghis", "genghis.pcbl")``."""
    return controllers_dir().joinpath(*parts)
