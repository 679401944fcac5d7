"""The package's version and where its files are (the lessons and the MuJoCo models ship inside it)."""

from pathlib import Path

__version__ = "0.1.0"

PACKAGE_DIR = Path(__file__).resolve().parent
LESSONS_DIR = PACKAGE_DIR / "lessons"  # NN-slug.toml + NN-slug.md, shipped as package data
ASSETS_DIR = PACKAGE_DIR / "assets"  # mjcf/NAME.xml, one per plant the page animates
