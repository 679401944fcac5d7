"""What the teacher sets for the whole class, shared by every tab: the preset (a lesson, its parameters) and the
controls it locks. Tabs read it; only the teacher's console (lab/ui/console.py) changes it."""

import threading
from dataclasses import dataclass, field

LESSON = "lesson"  # the key that locks the lesson picker


@dataclass(frozen=True)
class Preset:
    lesson: str
    overrides: dict
    locked: frozenset[str] = frozenset()  # control keys of the lesson (and LESSON) the students cannot change
    number: int = 0  # how many presets the teacher has pushed, this one included

    def locks(self, lesson_id: str, key: str) -> bool:
        return key in self.locked and (key == LESSON or lesson_id == self.lesson)


@dataclass
class Classroom:
    preset: Preset | None = None
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def push(self, lesson: str, overrides: dict, locked: frozenset[str]) -> Preset:
        with self._lock:
            number = self.preset.number + 1 if self.preset else 1
            self.preset = Preset(lesson, dict(overrides), frozenset(locked), number)
            return self.preset

    def locks(self, lesson_id: str, key: str) -> bool:
        preset = self.preset
        return preset is not None and preset.locks(lesson_id, key)
