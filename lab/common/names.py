"""The mechanism behind the lab's registries (PLANTS, ALGORITHMS, VIEWS): names → entries, each added once."""

from typing import Any


class Registry(dict[str, Any]):
    """A dict of entries by their `name`; `add` refuses a name twice, `remove` forgets one (tests, plug-ins)."""

    def __init__(self, what: str):
        super().__init__()
        self.what = what

    def add(self, entry, name: str | None = None):
        """Register an entry under its `name` (or `name`); a name registered twice is refused. Returns the entry."""
        name = entry.name if name is None else name
        if name in self:
            raise ValueError(f"{self.what} {name!r} is registered twice")
        self[name] = entry
        return entry

    def remove(self, name: str) -> None:
        """Forget an entry (tests and plug-ins); no error if it was not there."""
        self.pop(name, None)
