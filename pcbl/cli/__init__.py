"""TODO"""
from pcbl.cli.commands import main

__all__ = ["main"]
