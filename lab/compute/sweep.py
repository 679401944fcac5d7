"""`lab sweep`: the cross product of settings, one recorded run each, computed in parallel by the executor.

    lab sweep LESSON --set gamma=0.9,0.95,0.99 --set approximator.grid=[11,7],[41,21] [--workers N] [--out DIR]

Writes, under DIR (default runs/<time>-<lesson>-sweep/): one run folder per combination (summary.json, params.npz,
run.rrd, as `lab run` writes them), sweep.csv (one row per run: the settings and the outcome) and sweep.svg (the
return against the first swept key, one line per value of the second).
"""

import csv
import itertools
import math
import re
import sys
import threading
import time
from pathlib import Path

import numpy as np

from lab.compute.cluster import open_executor
from lab.compute.executor import Failure, Finished, RunHandle, RunRequest
from lab.spec.config import ConfigError, ExperimentConfig, parse_value

MAX_RUNS = 256
COLUMNS = ("iterations", "converged", "return", "success", "time_to_goal_s", "wall_time_s", "stopped", "folder")


def split_values(text: str) -> list[str]:
    """'0.9,0.95' → ['0.9', '0.95']; '[11,7],[41,21]' → ['[11,7]', '[41,21]'] (commas inside brackets stay)."""
    out, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        depth += ch in "[{"
        depth -= ch in "]}"
        if ch == "," and depth == 0:
            out.append(text[start:i])
            start = i + 1
    out.append(text[start:])
    return [v.strip() for v in out if v.strip()]


def parse_sweep(pairs: list[str]) -> dict[str, list]:
    """--set key=v1,v2,... (each) → {key: [values]}."""
    axes: dict[str, list] = {}
    for pair in pairs:
        key, sep, values = pair.partition("=")
        if not sep or not key.strip() or not values.strip():
            raise ConfigError(f"--set takes key=value[,value...], got {pair!r}")
        axes[key.strip()] = [parse_value(v) for v in split_values(values)]
    return axes


def combinations(lesson, axes: dict[str, list], base: dict) -> list[tuple[dict, ExperimentConfig]]:
    """Every combination's overrides and validated config, checked before any run starts."""
    names = list(axes)
    combos = [dict(zip(names, values)) for values in itertools.product(*axes.values())] or [{}]
    if len(combos) > MAX_RUNS:
        raise ConfigError(f"the sweep has {len(combos)} runs; at most {MAX_RUNS} (sweep fewer values)")
    out = []
    for combo in combos:
        overrides = {**base, **combo}
        try:
            out.append((combo, lesson.experiment_config(overrides)))
        except ConfigError as err:
            shown = ", ".join(f"{k}={v}" for k, v in combo.items())
            raise ConfigError(f"{err} (in the combination {shown})") from None
    return out


def folder_name(i: int, combo: dict) -> str:
    """The run folder of combination i: its number and its settings, made safe for a file name."""
    text = "-".join(f"{k.split('.')[-1]}{v}" for k, v in combo.items())
    return f"{i:03d}-" + re.sub(r"[^A-Za-z0-9.=_-]+", "_", text).strip("_")[:80]


def run_sweep(lesson, axes: dict[str, list], base: dict, out: Path, workers: int | None = None,
              show_progress: bool = True, executor: str | None = None) -> list[dict]:
    """Run every combination in parallel (local worker processes, or the Dask cluster at the address `executor`);
    returns one row per run (the settings, then COLUMNS)."""
    todo = combinations(lesson, axes, base)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = [{} for _ in todo]
    done = threading.Semaphore(0)
    pool = open_executor(executor, min(workers or len(todo), len(todo)))
    handles: list[RunHandle] = []
    gate = threading.Semaphore(2 * pool.size)  # runs in flight: the rest wait here, not as open recordings

    def submit_all() -> None:
        for i, (combo, config) in enumerate(todo):
            folder = out / folder_name(i + 1, combo)
            rows[i] = {**combo, "folder": folder.name, "stopped": ""}

            def on_event(event, row=rows[i]) -> None:
                if isinstance(event, Failure):
                    row["stopped"] = event.reason
                elif isinstance(event, Finished):
                    s = event.summary
                    if s is not None:
                        ev = s["evaluation"]
                        row.update(iterations=s["iterations"], converged=s["converged"], wall_time_s=s["wall_time_s"],
                                   **{"return": ev.get("return"), "success": ev.get("success"),
                                      "time_to_goal_s": ev.get("time_to_goal_s")})
                    if event.error:
                        row["stopped"] = event.error
                    gate.release()
                    done.release()

            gate.acquire()
            if stopping.is_set():
                return
            try:
                handles.append(pool.submit(RunRequest(lesson.id, config, folder, acks=False, source=tuple(lesson.source)), on_event))
            except Exception as err:  # the executor went away: the run is reported, the sweep ends
                rows[i]["stopped"] = f"could not be submitted: {err}"
                done.release()

    stopping = threading.Event()
    submitter = threading.Thread(target=submit_all, name="lab-sweep-submit", daemon=True)
    try:
        submitter.start()
        t0 = time.perf_counter()
        for n in range(1, len(todo) + 1):
            while not done.acquire(timeout=0.5):
                pass
            if show_progress:
                print(f"\rsweep {lesson.id}: {n}/{len(todo)} runs done, {time.perf_counter() - t0:.1f} s",
                      end="", file=sys.stderr, flush=True)
        if show_progress:
            print(file=sys.stderr)
    except KeyboardInterrupt:
        stopping.set()
        gate.release()
        submitter.join(10)
        for h in handles:
            h.cancel()
        for h in handles:
            h.wait(30)
        raise
    finally:
        pool.close()
    write_table(out / "sweep.csv", list(axes), rows)
    (out / "sweep.svg").write_text(sweep_plot(lesson.id, list(axes), rows))
    return rows


def write_table(path: Path, keys: list[str], rows: list[dict]) -> None:
    """sweep.csv: one row per run, the swept keys then COLUMNS."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys + list(COLUMNS), extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow({k: _cell(row.get(k)) for k in keys + list(COLUMNS)})


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def sweep_plot(lesson_id: str, keys: list[str], rows: list[dict]) -> str:
    """The return against the first swept key (if it is numeric), one line per value of the second."""
    from lab.charts.svg import Chart, Line

    palette = ["#3b6fd4", "#c0392b", "#27ae60", "#8e44ad", "#e67e22", "#16a085", "#7f8c8d"]
    x_key = keys[0] if keys else None
    numeric = x_key is not None and all(isinstance(r.get(x_key), (int, float)) for r in rows)
    groups: dict[str, list[dict]] = {}
    for r in rows:
        groups.setdefault(", ".join(f"{k}={r.get(k)}" for k in keys[1:]) or "return", []).append(r)
    lines = []
    for color, (label, group) in zip(itertools.cycle(palette), groups.items()):
        pts = [(float(r[x_key]) if numeric else i, r.get("return")) for i, r in enumerate(group)]
        pts = sorted((x, y) for x, y in pts if y is not None and math.isfinite(y))
        if pts:
            lines.append(Line(np.array([p[0] for p in pts]), np.array([p[1] for p in pts]), color, label, width=2.0))
    return Chart(title=f"{lesson_id}: return of the final policy", xlabel=x_key if numeric else "run",
                 ylabel="return", lines=lines, id="sweep-chart", empty_text="no run has a return").svg()
