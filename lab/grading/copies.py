"""The same code handed in by more than one student, which no sandbox can stop: found by the code's shape.

Two files are the same when their syntax trees are, after every name a student chose (variables, arguments,
functions, classes, imports' aliases) is renamed in order of first use and docstrings, comments and layout are
dropped. Renaming the variables, reformatting or rewriting the comments of a classmate's file does not hide it;
a different computation (another operator, another constant, another library call) does not look the same.
"""

import ast
import hashlib
from pathlib import Path

from lab.grading import handed_in
from lab.grading.handed_in import NotHandedIn


class _Renamer(ast.NodeTransformer):
    def __init__(self):
        self.names: dict[str, str] = {}

    def _name(self, name: str) -> str:
        return self.names.setdefault(name, f"v{len(self.names)}")

    def visit_Name(self, node):
        node.id = self._name(node.id)
        return node

    def visit_arg(self, node):
        node.arg, node.annotation = self._name(node.arg), None
        return node

    def visit_Global(self, node):
        node.names = [self._name(n) for n in node.names]
        return node

    visit_Nonlocal = visit_Global

    def visit_alias(self, node):
        if node.asname:
            node.asname = self._name(node.asname)
        return node

    def _body(self, node):
        node.name = self._name(node.name)
        if node.body and isinstance(node.body[0], ast.Expr) and isinstance(getattr(node.body[0], "value", None),
                                                                           ast.Constant) and isinstance(
                node.body[0].value.value, str):
            node.body = node.body[1:] or [ast.Pass()]
        self.generic_visit(node)
        return node

    visit_FunctionDef = visit_AsyncFunctionDef = visit_ClassDef = _body


def normalized(source: bytes) -> str | None:
    """The code's shape as text, or None when it does not parse (or is too deep to)."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return None
    if tree.body and isinstance(tree.body[0], ast.Expr) and isinstance(tree.body[0].value, ast.Constant):
        tree.body = tree.body[1:]  # the module's docstring
    try:
        return ast.dump(_Renamer().visit(tree), annotate_fields=False)
    except RecursionError:
        return None


def same_code(submissions: Path, students: list[str], files: list[tuple[str, str]]) -> list[dict]:
    """For each code task (`files`: (task id, file name)), the groups of at least two students whose files have
    the same shape: [{"task", "file", "students"}], in the order of the tasks, then of the first student."""
    groups = []
    for task, file in files:
        by_shape: dict[str, list[str]] = {}
        for student in students:
            try:
                shape = normalized(handed_in.read(submissions, student, file))
            except NotHandedIn:
                continue
            if shape is not None and shape.strip() != "Module([], [])":
                by_shape.setdefault(hashlib.sha256(shape.encode()).hexdigest(), []).append(student)
        groups += [{"task": task, "file": file, "students": names} for names in by_shape.values() if len(names) > 1]
    return groups
