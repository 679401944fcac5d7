"""The code's layers: no import cycle in lab/, every package a layer that imports only the layers below it."""

import ast
from pathlib import Path

import pytest

import lab

PACKAGE = Path(lab.__file__).parent


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """Every lab module → the lab modules it imports, at the top or inside a function (a lazy import is an edge too).
    `from lab.a import b` is an edge to lab.a.b when that is a module, else to lab.a."""
    modules = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        edges = set()
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                edges |= {a.name for a in node.names if a.name in modules}
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else []))
                for a in node.names:
                    target = f"{base}.{a.name}"
                    edges.add(target if target in modules else base)
        graph[name] = {e for e in edges if e in modules and e != name}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_of_lab_has_no_cycle():
    graph = import_graph()
    assert len(graph) > 50 and "lab.spec.registry" in graph["lab.spec.config"]  # the graph was read
    assert cycles(graph) == []


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def reachable(graph, start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for w in graph[todo.pop()] - seen:
            seen.add(w)
            todo.append(w)
    return seen


# The layers, bottom first: a module imports only modules of its own layer or of the layers below. A module belongs
# to the layer of its longest prefix here (the update rules sit below the kernels that compile them); the entry
# layer holds modules by their exact names.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("common", ("lab.package", "lab.common")),
    ("charts", ("lab.charts",)),
    ("plants", ("lab.systems",)),
    ("bases", ("lab.approximators",)),
    ("update rules", ("lab.algorithms.update_rules",)),
    ("compiled", ("lab.compiled",)),
    ("algorithms", ("lab.algorithms",)),
    ("spec", ("lab.spec", "lab.lessons")),
    ("simulator", ("lab.sim",)),
    ("experiments", ("lab.experiments",)),
    ("runs", ("lab.runs",)),
    ("compute", ("lab.compute",)),
    ("grading", ("lab.grading", "lab.assignments")),
    ("page", ("lab.ui",)),
]
ENTRY = {"lab", "lab.api", "lab.__main__", "lab.envs"}


def layer_of(module: str) -> int:
    """The index of the module's layer in LAYERS (len(LAYERS) for the entry points); KeyError if it has none."""
    if module in ENTRY:
        return len(LAYERS)
    found = [(len(p), i) for i, (_, prefixes) in enumerate(LAYERS) for p in prefixes
             if module == p or module.startswith(p + ".")]
    if not found:
        raise KeyError(f"{module} is in no layer of tests/test_architecture.py")
    return max(found)[1]


def arrows_up(graph: dict[str, set[str]]) -> list[str]:
    """Every import from a layer to a layer above it, as 'a (layer) -> b (layer)'."""
    name = lambda i: LAYERS[i][0] if i < len(LAYERS) else "entry"  # noqa: E731
    return sorted(f"{a} ({name(layer_of(a))}) -> {b} ({name(layer_of(b))})"
                  for a, edges in graph.items() for b in edges if layer_of(b) > layer_of(a))


def test_every_module_is_in_a_layer_and_imports_only_its_layer_and_those_below():
    graph = import_graph()
    assert {m for m in graph if m.count(".") == 1 and (PACKAGE / f"{m.split('.')[1]}.py").exists()} == \
        {"lab.package", "lab.api", "lab.__main__", "lab.envs"}, "the top of lab/ holds the entry points only"
    for module in graph:
        layer_of(module)
    assert arrows_up(graph) == []


def test_an_arrow_up_is_found():
    """The check can fail: an algorithm importing the page, and the experiments importing the executor (the
    arrow issue 32 found in lab/experiments/wheeled.py), are reported."""
    graph = {**import_graph()}
    graph["lab.algorithms.lqr"] = graph["lab.algorithms.lqr"] | {"lab.ui.session"}
    graph["lab.experiments.wheeled"] = graph["lab.experiments.wheeled"] | {"lab.compute.executor"}
    assert arrows_up(graph) == [
        "lab.algorithms.lqr (algorithms) -> lab.ui.session (page)",
        "lab.experiments.wheeled (experiments) -> lab.compute.executor (compute)"]
    assert layer_of("lab.algorithms.update_rules") < layer_of("lab.compiled.online") < layer_of("lab.algorithms.lqr")
    with pytest.raises(KeyError, match="in no layer"):
        layer_of("lab.somewhere_new")


def test_a_headless_run_does_not_import_the_page():
    graph = import_graph()
    assert not {m for m in reachable(graph, "lab.runs.runner") if m.startswith("lab.ui")}


def test_the_cli_and_the_lesson_list_import_neither_the_page_nor_python_control():
    """`lab lessons` and a run's parser pay for what they use: viser (the page) and python-control (a second to
    import, needed by the LQR solves only) are imported when first needed."""
    import subprocess
    import sys

    probe = ("import sys; from lab.__main__ import build_parser, cmd_lessons; build_parser(); cmd_lessons(); "
             "print(sorted(m for m in ('viser', 'control', 'mujoco', 'rerun') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "[]"


def test_the_charts_and_the_reports_import_nothing_of_the_page():
    """The charts (lab/charts) are drawn by the page and by the sweep's and the grader's reports: those import
    no module of lab/ui (and so no viser), and the charts nothing of the lab but themselves."""
    graph = import_graph()
    for module in [m for m in graph if m.startswith(("lab.charts", "lab.compute.sweep", "lab.grading"))]:
        page = {m for m in reachable(graph, module) if m.startswith("lab.ui")}
        assert not page, f"{module} imports {sorted(page)}"
    assert all(m.startswith("lab.charts") for m in reachable(graph, "lab.charts.svg")), "the charts stand alone"
    assert "lab.charts.svg" in reachable(graph, "lab.ui.plots") and "lab.charts.svg" in reachable(graph, "lab.compute.sweep")


def test_every_folder_of_lab_is_a_package_git_keeps():
    """A folder of modules without an __init__.py is a namespace package, which the wheel leaves out; a file of
    lab/ that .gitignore matches is left out of every clone (`runs/` once hid lab/runs/__init__.py)."""
    import shutil
    import subprocess

    folders = {p.parent for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts}
    assert [str(f) for f in folders if not (f / "__init__.py").exists() and f.name != "reference"] == []
    if shutil.which("git") is None or not (PACKAGE.parent / ".git").exists():
        pytest.skip("not a git checkout")
    ignored = subprocess.run(["git", "ls-files", "--others", "--ignored", "--exclude-standard", "lab"],
                             cwd=PACKAGE.parent, capture_output=True, text=True, check=True).stdout.split()
    assert [f for f in ignored if "__pycache__" not in f and not f.endswith((".pyc", ".nbi", ".nbc"))] == []
