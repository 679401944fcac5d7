"""How fast a tab's run computes: as fast as its worker can, paused, or at the chosen iterates a second.

The page earns credit with the wall time of its frames (`speed` iterates a second) and grants its worker the
iterates earned; a paused run is granted one iterate per *Step*. The worker computes nothing it was not granted.
"""

import math

FRAME_S = 0.05  # the page's frame period, s
SPEEDS = ["1", "2", "5", "20", "100", "500", "max"]  # the speed dropdown's choices, iterations/s


class Pacing:
    """The tab's play/pause state, its speed and the iterates it has earned but not granted yet."""

    def __init__(self):
        self.playing = True
        self.speed: float | None = None  # iterates a second; None: as fast as the worker can
        self.credit = 0.0

    @property
    def mode(self) -> str:
        """paused, max (no pacing) or paced."""
        return "paused" if not self.playing else "max" if self.speed is None else "paced"

    def set_speed(self, value: str) -> None:
        """One of SPEEDS (the dropdown's value, checked by the page's guard)."""
        self.speed = None if value == "max" else float(value)

    def earn(self, dt: float) -> None:
        """A frame of `dt` seconds went by while the run computes: `speed · dt` more iterates earned (at most what
        two frames earn, so that a stalled page does not release a burst)."""
        if self.speed is not None:
            self.credit = min(self.credit + dt * self.speed, max(2.0, self.speed * FRAME_S * 2))

    def pace(self, run) -> None:
        """Tell the run's worker how far it may compute: freely (max), not at all (paused), or the iterates the
        chosen speed has earned since the last frame (paced)."""
        if run is None or run.stopped or run.handle is None:
            return
        mode = self.mode
        if mode != run.mode:
            run.handle.limit(math.inf if mode == "max" else 0)
            run.mode, run.granted = mode, run.received
        if mode == "paced" and self.credit >= 1.0 and run.granted - run.received < max(2.0, 2 * self.speed * FRAME_S):
            n = int(self.credit)
            run.handle.grant(n)
            run.granted += n
            self.credit -= n

    def step(self, run) -> None:
        """Pause, then let the worker compute one iterate."""
        self.playing = False
        if run is not None and not run.stopped and run.handle is not None:
            self.pace(run)  # the worker is told to pause first, then given one iterate
            run.handle.grant(1)
            run.granted += 1
