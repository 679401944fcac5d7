"""What the Rerun viewer shows first when it opens a run's recording, as data: each family declares its views
(`Experiment.layout`), and lab/runs/recording.py, the only module that imports rerun, turns them into the
recording's default blueprint. A new family writes its layout here and its entities with the recorder's
primitives (`scalar`, `image`, `tensor`, `document`, `points2d`, `lines2d`), touching neither the recorder nor
the page.

A view names its entity (`origin`) and says in words what it shows (`name`, with the timeline it lives on where
that is not the run's own); views nest in rows and columns. Layouts are frozen and hashable: the recorder keeps
one blueprint stream per kind of layout.
"""

from dataclasses import dataclass

KINDS = ("series", "log_series", "tensor", "picture", "text", "plant", "rollout")


@dataclass(frozen=True)
class View:
    """One view: `series` (a time series), `log_series` (the series' base-10 log, named "log₁₀ <name>"),
    `tensor` (a matrix), `picture` (a 2-D image with its overlays), `text` (a markdown document), `plant` (the
    3-D plant and its path, from the camera that suits the plant) or `rollout` (the final rollout's states and
    inputs, each as a chart against t, and all of them on `sim_time`)."""

    kind: str
    origin: str
    name: str

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"a view's kind is one of {', '.join(KINDS)}, not {self.kind!r}")


@dataclass(frozen=True)
class Split:
    """Views side by side (`horizontal`) or one above the other, with their relative sizes (`shares`) if given."""

    horizontal: bool
    children: tuple["View | Split", ...]
    shares: tuple[float, ...] | None = None


def row(*children: "View | Split") -> Split:
    """Views side by side."""
    return Split(True, children)


def column(*children: "View | Split", shares: tuple[float, ...] | None = None) -> Split:
    """Views one above the other, with their relative heights if given."""
    return Split(False, children, shares)


def series(origin: str, name: str) -> View:
    """A time series on the run's timeline (or sim_time, as its entity is logged)."""
    return View("series", origin, name)


def log_series(origin: str, name: str) -> View:
    """A series recorded as its base-10 log, named 'log₁₀ <name>'."""
    return View("log_series", origin, name)


def tensor(origin: str, name: str) -> View:
    """A matrix (P, K, a Q-table)."""
    return View("tensor", origin, name)


def picture(origin: str, name: str) -> View:
    """A 2-D image with its overlays (maps, eigenvalues in the complex plane)."""
    return View("picture", origin, name)


def text(origin: str, name: str) -> View:
    """A markdown document (a legend, a table of results)."""
    return View("text", origin, name)


def plant(name: str) -> View:
    """The 3-D plant moving along the final rollout, from the camera that suits the plant."""
    return View("plant", "/rollout/plant", name)


def rollout(title: str) -> View:
    """The final rollout's states and inputs, each as a chart against t, and all on sim_time."""
    return View("rollout", "/rollout", title)


def views(layout: "View | Split") -> list[View]:
    """The layout's views, in reading order."""
    if isinstance(layout, View):
        return [layout]
    return [v for child in layout.children for v in views(child)]
