"""The code's layers: no import cycle in lab/, the bottom layers import no UI, recording or simulator."""

import ast
from pathlib import Path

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
    assert len(graph) > 50 and "lab.registry" in graph["lab.config"]  # the graph was read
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


def test_plants_bases_and_algorithms_import_no_ui_recording_or_simulator():
    graph = import_graph()
    bottom = [m for m in graph if m.startswith(("lab.systems", "lab.approximators", "lab.algorithms"))]
    for module in bottom:
        above = {m for m in reachable(graph, module) if m.startswith(("lab.ui", "lab.recording", "lab.sim",
                                                                       "lab.runner", "lab.experiments"))}
        assert not above, f"{module} imports {sorted(above)}"


def test_a_headless_run_does_not_import_the_page():
    graph = import_graph()
    assert not {m for m in reachable(graph, "lab.runner") if m.startswith("lab.ui")}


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
    for module in [m for m in graph if m.startswith(("lab.charts", "lab.sweep", "lab.grading"))]:
        page = {m for m in reachable(graph, module) if m.startswith("lab.ui")}
        assert not page, f"{module} imports {sorted(page)}"
    assert all(m.startswith("lab.charts") for m in reachable(graph, "lab.charts.svg")), "the charts stand alone"
    assert "lab.charts.svg" in reachable(graph, "lab.ui.plots") and "lab.charts.svg" in reachable(graph, "lab.sweep")
