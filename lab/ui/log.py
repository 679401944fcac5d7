"""The server's log of refusals: one short line per kind of refusal, repeats counted instead of repeated.

A day-long class server meets crafted messages, typos and buggy tabs; each refusal is told to the tab that sent
it (beside the control), and the log gets one line naming the control and the reason, with the value cut to a
few dozen characters (lab/common/text.py). The same refusal again within REPEAT_S is counted, not logged; the count
is said on the next line of that refusal.
"""

import sys
import threading
import time

from lab.common.text import cut

REPEAT_S = 60.0
MAX_KINDS = 1000  # kinds of refusal remembered; the oldest go first


class Refusals:
    def __init__(self, stream=None):
        self.stream = stream
        self.lock = threading.Lock()
        self.kinds: dict[tuple, list] = {}  # (source, control, reason) → [last line written at, repeats since]

    def note(self, source: str, control: str, reason: str, value=None) -> None:
        key = (source, control, reason[:80])
        now = time.monotonic()
        with self.lock:
            seen = self.kinds.get(key)
            if seen is not None and now - seen[0] < REPEAT_S:
                seen[1] += 1
                return
            repeats = seen[1] if seen is not None else 0
            self.kinds.pop(key, None)
            self.kinds[key] = [now, 0]
            while len(self.kinds) > MAX_KINDS:
                self.kinds.pop(next(iter(self.kinds)))
        got = "" if value is None else f" (got {cut(value)})"
        again = f" [and {repeats} more times in the last {REPEAT_S:g} s]" if repeats else ""
        print(f"[lab] refused: {source}: {control}: {cut(reason, 200)}{got}{again}",
              file=self.stream or sys.stderr, flush=True)


refusals = Refusals()
