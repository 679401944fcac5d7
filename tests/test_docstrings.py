"""Public functions, classes and methods have docstrings (a method inherits its base's, as help() shows it): the
grading package, the Python API and the CLI all of them, every other package at least its floor below, which only
rises. A floor that a package passes by more than 5 points is raised in the same change."""

import importlib
import inspect
import pkgutil

import pytest

import lab

FLOORS = {  # share of the public definitions with a docstring, per package (the top: the entry points)
    "grading": 1.0, "api": 1.0, "__main__": 1.0, "envs": 1.0, "compiled": 1.0, "compute": 1.0, "lessons": 1.0,
    "runs": 1.0, "approximators": 1.0, "charts": 1.0, "common": 1.0, "sim": 1.0, "package": 1.0,
    "spec": 0.97, "systems": 0.95, "experiments": 0.87, "algorithms": 0.85, "ui": 0.53,
}


def definitions(module) -> list[tuple[str, object, object]]:
    """(qualified name, object, its class or None) of every public function, class and method the module defines."""
    out = []
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isfunction(obj) or inspect.isclass(obj):
            out.append((f"{module.__name__}.{name}", obj, None))
        if inspect.isclass(obj):
            for attr, value in vars(obj).items():
                fn = value.fget if isinstance(value, property) else value
                if not attr.startswith("_") and inspect.isfunction(fn):
                    out.append((f"{module.__name__}.{name}.{attr}", fn, obj))
    return out


def documented(name: str, obj, owner) -> bool:
    if owner is None:
        return bool(obj.__doc__ and obj.__doc__.strip())
    attr = name.rsplit(".", 1)[1]
    for klass in owner.__mro__:
        value = vars(klass).get(attr)
        fn = value.fget if isinstance(value, property) else value
        if fn is not None and getattr(fn, "__doc__", None):
            return True
    return False


def coverage() -> dict[str, tuple[int, int, list[str]]]:
    """package → (documented, all, the undocumented names)."""
    out: dict[str, tuple[int, int, list[str]]] = {}
    for info in pkgutil.walk_packages(lab.__path__, "lab."):
        if ".assignments." in info.name or info.name.endswith(".confined"):  # reference answers; the sandbox's own
            continue
        module = importlib.import_module(info.name)
        package = info.name.split(".")[1]
        done, total, missing = out.get(package, (0, 0, []))
        for name, obj, owner in definitions(module):
            total += 1
            if documented(name, obj, owner):
                done += 1
            else:
                missing = [*missing, name]
        out[package] = (done, total, missing)
    return out


def test_every_package_documents_at_least_its_floor_and_the_floors_keep_up():
    found = coverage()
    assert set(found) <= set(FLOORS), f"a package without a floor: {sorted(set(found) - set(FLOORS))}"
    for package, (done, total, missing) in found.items():
        share = done / total if total else 1.0
        assert share >= FLOORS[package], f"{package}: {done} of {total} documented; e.g. {missing[:5]}"
        assert share < FLOORS[package] + 0.05 or FLOORS[package] == 1.0, \
            f"{package}: {share:.0%} documented, its floor {FLOORS[package]:.0%} is to be raised"


def test_the_counter_finds_an_undocumented_method_and_an_inherited_docstring():
    import types

    module = types.ModuleType("lab.fake")

    class Base:
        def step(self):
            """The base's own."""

    class Plant(Base):
        def step(self):
            return 1

        def other(self):
            return 2

    for klass in (Base, Plant):
        klass.__module__ = "lab.fake"
    module.Base, module.Plant = Base, Plant
    found = {name: documented(name, obj, owner) for name, obj, owner in definitions(module)}
    assert found == {"lab.fake.Base": False, "lab.fake.Base.step": True, "lab.fake.Plant": False,
                     "lab.fake.Plant.step": True, "lab.fake.Plant.other": False}


@pytest.mark.parametrize("package", ["grading", "api", "__main__"])
def test_the_grading_the_python_api_and_the_cli_document_everything_public(package):
    done, total, missing = coverage()[package]
    assert missing == [], missing
