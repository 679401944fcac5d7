"""A one-line progress display on stderr for runs that take more than a moment."""

import sys
import time


class Progress:
    """Shows `iteration k  delta d  t s` after `after_s`; redraws in place on a terminal, a line per `every_s` otherwise."""

    def __init__(self, label: str, stream=None, after_s: float = 0.5, every_s: float = 1.0, enabled: bool = True):
        stream = stream or sys.stderr
        self.label, self.stream, self.after_s, self.enabled = label, stream, after_s, enabled
        self.every_s = 0.1 if stream.isatty() else every_s
        self.t0 = time.monotonic()
        self.last = self.t0
        self.shown = False

    def update(self, k: int, delta: float) -> None:
        """Show iteration k and its δ, at most every `every_s` seconds and only once the run has taken `after_s`."""
        now = time.monotonic()
        if not self.enabled or now - self.t0 < self.after_s or now - self.last < self.every_s:
            return
        self.last = now
        line = f"{self.label}: iteration {k}  delta {delta:.3e}  {now - self.t0:.1f} s"
        if self.stream.isatty():
            self.stream.write("\r" + line.ljust(70))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        """End the progress line (on a terminal)."""
        if self.shown and self.stream.isatty():
            self.stream.write("\n")
            self.stream.flush()
