"""Where the files shipped with PCBL are: the grammar and the controllers written in PCBL.

In a source checkout they are the repository's ``grammar/pcbl.lark`` and
``controllers/``; an installed wheel carries copies inside the package
(``pcbl/pcbl.lark``, ``pcbl/controllers``, see pyproject.toml), so the parser,
``pcbl experiment ...`` and ``pcbl bench genghis`` work after a plain
``pip install .`` from any directory.
"""
from __future__ import annotations

import importlib.resources
from pathlib import Path

#: The source checkout's root (pcbl/core/resources.py -> the repository).
_CHECKOUT = Path(__file__).resolve().parents[2]


def grammar_text() -> str:
    """The grammar: package data in an installed wheel, else the repository's file."""
    packaged = importlib.resources.files("pcbl").joinpath("pcbl.lark")
    if packaged.is_file():
        return packaged.read_text(encoding="utf-8")
    return (_CHECKOUT / "grammar" / "pcbl.lark").read_text(encoding="utf-8")


def controllers_dir() -> Path:
    """The folder holding ``genghis/`` and ``examples/`` controllers."""
    packaged = Path(str(importlib.resources.files("pcbl").joinpath("controllers")))
    if packaged.is_dir():
        return packaged
    return _CHECKOUT / "controllers"


def controller(*parts: str) -> Path:
    """A shipped controller file, e.g. ``controller("genghis", "genghis.pcbl")``."""
    return controllers_dir().joinpath(*parts)
