"""Bellman Lab: a teaching lab for approximate dynamic programming, RL and optimal control."""

from lab.package import ASSETS_DIR, LESSONS_DIR, PACKAGE_DIR, __version__  # noqa: F401  (the package's own)

API = ("run", "sweep", "load_result", "plant", "Result", "Sweep")  # the lab from Python (lab/api.py), imported when first used


def __getattr__(name: str):
    if name == "lessons":  # lab.lessons() lists the lessons: the package is callable (lab/lessons/__init__.py)
        import importlib

        return importlib.import_module("lab.lessons")
    if name in API:
        from lab import api

        return getattr(api, name)
    raise AttributeError(f"module 'lab' has no attribute {name!r}")
