"""Bellman Lab: a teaching lab for approximate dynamic programming, RL and optimal control."""

from pathlib import Path

__version__ = "0.1.0"

ROOT = Path(__file__).resolve().parent.parent
LESSONS_DIR = ROOT / "lessons"
ASSETS_DIR = ROOT / "assets"
