"""What a slider change of the grid costs near the page's caps: a whole run (the algorithm to its tolerance, the
snapshots' rollouts, the recording) in a worker that has numba loaded, as the page's workers do.

    python benchmarks/page_caps.py

Rows: the pendulum's fuzzy Q-iteration (5 actions, to 1e-5) at its default grid and at grids around the page's
default cap (lab/ui/limits.py: 50 000 points), and the acrobot's 4-D value iteration (3 torques, to 0.01) at its
default grid and at its lesson's cap (40 000 points). Target (issue 19): under 1 s at the cap.
"""

import math
import tempfile

from lab.compiled import rollouts  # noqa: F401  (numba loaded, as in a worker after its first run)
from lab.lessons import resolve
from lab.runs.runner import run_lesson
from lab.ui.limits import Limits

ROWS = (("pendulum-fuzzy-q-iteration", [(41, 21), (201, 101), (201, 201), (223, 223), (301, 165)]),
        ("acrobot-reward-design", [(15, 15, 11, 11), (15, 15, 13, 13), (17, 15, 13, 11)]))


def main() -> None:
    print(f"page caps: server default {Limits().max_grid_points} points; a lesson may set fewer")
    print(f"{'lesson':28s} {'grid':16s} {'points':>7s} {'cap':>7s} {'sweeps':>6s} {'wall':>7s} {'algorithm':>9s} "
          f"{'evaluate':>8s} {'record':>7s}")
    for lesson_id, grids in ROWS:
        lesson = resolve(lesson_id)
        cap = min(lesson.page_max_grid_points, Limits().max_grid_points)
        run_lesson(lesson_id, lesson.experiment_config({"approximator.grid": [3] * len(grids[0])}),
                   tempfile.mkdtemp(), show_progress=False)  # the kernels' cache loaded
        for grid in grids:
            s = run_lesson(lesson_id, lesson.experiment_config({"approximator.grid": list(grid)}), tempfile.mkdtemp(),
                           show_progress=False).summary
            t = s["timing"]
            print(f"{lesson_id:28s} {'×'.join(map(str, grid)):16s} {math.prod(grid):7d} {cap:7d} {s['iterations']:6d} "
                  f"{s['wall_time_s']:6.2f}s {t['algorithm_s']:8.2f}s {t['evaluation_s']:7.2f}s {t['recording_s']:6.2f}s")


if __name__ == "__main__":
    main()
