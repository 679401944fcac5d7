"""A class on one server: N browser-less students, each changing a control every few seconds.

    python benchmarks/classroom.py [--students 40] [--minutes 10] [--period 10] [--workers N] [--json FILE]

The server is `server.py` in its own process, as a teacher starts it. Each student is a websocket client
speaking viser's protocol (what the page sends and receives, without a browser: a real browser per student does
not fit 2 cores). A student opens the lab, picks a lesson (round-robin over LESSONS), then every `--period` seconds
(±30 %) moves γ to a new value. Latency is measured from sending the change to the first page update that shows
the new run (its readout names the new γ and a new recording): the run's first iterate reaching the client.
Every `--vanish`-th change, the student's socket just closes mid-run and a new student takes its place.

Reported: p50/p95/max latency (DP lessons and the others), changes not answered within 60 s, internal errors
shown in a page or logged, the server's CPU (its process and its workers) and memory over time, the disk written,
and, once every student has left, the server's threads and memory against the start (nothing held by a gone tab;
the start is measured after a short warm-up class, when viser's and the workers' pools and caches have grown).
"""

import argparse
import asyncio
import json
import os
import random
import re
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import msgspec
import numpy as np
import viser
import websockets
import zstandard

ROOT = Path(__file__).resolve().parent.parent
DP = ["pendulum-fuzzy-q-iteration", "cleaning-robot-q-iteration", "aircraft-riccati", "scalar-lqr-discount"]
OTHERS = ["pendulum-lspi", "pendulum-fitted-q-iteration", "pendulum-q-learning", "pendulum-sarsa",
          "pendulum-actor-critic", "reinforce-lqr"]
LESSONS = [lesson for pair in zip(DP + DP[:2], OTHERS) for lesson in pair]  # half DP, half batch and online RL
ANSWER_S = 60.0
FIELD = r'id="{}"[^>]*>([^<]*)<'


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def decode(raw: bytes) -> list[dict]:
    """viser's wire format: [8 B size][8 B compressed size][zstd msgpack][binary buffers]."""
    n, c = int.from_bytes(raw[:8], "little"), int.from_bytes(raw[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(raw[16:16 + c], max_output_size=n)
    return msgspec.msgpack.decode(inner)["messages"]


class Page:
    """What a student's page holds: widgets by uuid (label, value, content, props)."""

    def __init__(self):
        self.widgets: dict[str, dict] = {}

    def take(self, m: dict) -> None:
        kind = m.get("type", "")
        if kind == "GuiRemoveMessage":
            self.widgets.pop(m["uuid"], None)
        elif kind == "GuiUpdateMessage":
            w = self.widgets.get(m["uuid"])
            if w is not None:
                w.update(m["updates"])
        elif kind.startswith("Gui") and "uuid" in m and "props" in m:
            self.widgets[m["uuid"]] = {"type": kind, "value": m.get("value"), **m["props"]}

    def find(self, label: str) -> tuple[str, dict] | None:
        hits = [(u, w) for u, w in self.widgets.items() if w.get("label") == label]
        return hits[-1] if hits else None

    @property
    def readout(self) -> dict[str, str]:
        for w in self.widgets.values():
            content = w.get("content") or ""
            if 'id="readout-state"' in content:
                return {name: (m.group(1) if (m := re.search(FIELD.format(f"readout-{name}"), content)) else "")
                        for name in ("state", "gamma", "recording", "k")}
        return {}

    def status(self) -> str:
        return " ".join(str(w.get("content") or "") for w in self.widgets.values() if w["type"] == "GuiMarkdownMessage")


class Student:
    def __init__(self, number: int, url: str, lesson: str, report: "Report", period: float, vanish: int,
                 rng: random.Random):
        self.number, self.url, self.lesson, self.report = number, url, lesson, report
        self.period, self.vanish, self.rng = period, vanish, rng
        self.page = Page()
        self.changed = asyncio.Event()

    async def _read(self, ws) -> None:
        async for raw in ws:
            for m in decode(raw):
                self.page.take(m)
            self.changed.set()

    async def until(self, predicate, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while not predicate():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            self.changed.clear()
            try:
                await asyncio.wait_for(self.changed.wait(), min(left, 1.0))
            except asyncio.TimeoutError:
                pass
        return True

    async def send(self, ws, uuid: str, value) -> None:
        await ws.send(msgspec.msgpack.encode({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}}))

    async def session(self, stop_at: float) -> bool:
        """One tab, until stop_at; True if it vanished (the next student takes its place)."""
        self.page = Page()
        async with websockets.connect(self.url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None,
                                      close_timeout=1, open_timeout=60) as ws:
            await ws.send(msgspec.msgpack.encode({
                "type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0], "position": [0.0, -3.0, 2.0],
                "fov": 1.0, "near": 0.01, "far": 100.0, "image_height": 900, "image_width": 1400,
                "look_at": [0.0, 0.0, 0.0], "up_direction": [0.0, 0.0, 1.0]}))
            reader = asyncio.create_task(self._read(ws))
            try:
                if not await self.until(lambda: self.page.find("lesson") and self.page.readout.get("recording"), 120):
                    self.report.error(f"student {self.number}: the page never showed its first run")
                    return False
                picker, _ = self.page.find("lesson")
                await self.send(ws, picker, self.lesson)
                if not await self.until(lambda: (g := self.page.find("γ (discount)")) is not None
                                        and self.lesson in self.page.readout.get("recording", ""), ANSWER_S):
                    self.report.error(f"student {self.number}: lesson {self.lesson} never started")
                    return False
                changes = 0
                while time.monotonic() < stop_at:
                    await asyncio.sleep(self.period * self.rng.uniform(0.7, 1.3))
                    if time.monotonic() >= stop_at:
                        break
                    changes += 1
                    if self.vanish and changes % self.vanish == 0:
                        uuid, g = self.page.find("γ (discount)")
                        await self.send(ws, uuid, self._new_gamma(g))
                        await asyncio.sleep(self.rng.uniform(0.0, 0.5))
                        ws.transport.abort()  # the tab just goes, mid-run
                        self.report.vanished += 1
                        return True
                    await self._change(ws)
                return False
            finally:
                reader.cancel()

    def _new_gamma(self, g: dict) -> float:
        """A value other than the widget's (viser ignores a message that does not change it, as the page would
        never send one): the page's state keeps what this student sent last."""
        low, high = float(g.get("min", 0.5)), float(g.get("max", 0.99))
        while True:
            value = round(self.rng.uniform(low + 0.3 * (high - low), high), 3)
            if value != g.get("value"):
                g["value"] = value
                return value

    async def _change(self, ws) -> None:
        uuid, g = self.page.find("γ (discount)")
        value = self._new_gamma(g)
        before = self.page.readout.get("recording")
        t0 = time.monotonic()
        await self.send(ws, uuid, value)

        def shown() -> bool:
            r = self.page.readout
            try:
                return r.get("recording") != before and abs(float(r.get("gamma", "nan")) - value) < 1e-6
            except ValueError:
                return False

        if await self.until(shown, ANSWER_S):
            self.report.latency(self.lesson, time.monotonic() - t0)
        else:
            r = self.page.readout
            self.report.error(f"student {self.number} ({self.lesson}): γ = {value} not answered in {ANSWER_S:g} s "
                              f"(the page shows γ = {r.get('gamma')}, state {r.get('state')}; "
                              f"{self.page.status()[:160]!r})")
        if "internal error" in self.page.status():
            self.report.error(f"student {self.number}: {self.page.status()[:200]}")

    async def live(self, stop_at: float) -> None:
        while time.monotonic() < stop_at:
            try:
                vanished = await self.session(stop_at)
            except (OSError, websockets.WebSocketException, asyncio.TimeoutError) as err:
                self.report.error(f"student {self.number}: {type(err).__name__}: {err}")
                vanished = False
            if not vanished:
                return


class Report:
    def __init__(self):
        self.latencies: dict[str, list[float]] = {"dp": [], "other": []}
        self.errors: list[str] = []
        self.vanished = 0

    def latency(self, lesson: str, seconds: float) -> None:
        self.latencies["dp" if lesson in DP else "other"].append(seconds)

    def error(self, text: str) -> None:
        self.errors.append(text)


def processes(pid: int) -> list[int]:
    """The server and its worker processes."""
    out = [pid]
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            out += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            pass
    return out


def cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def rss_mib(pid: int) -> float:
    return int(Path(f"/proc/{pid}/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


def threads(pid: int) -> int:
    return len(os.listdir(f"/proc/{pid}/task"))


def written_mib(pid: int) -> float:
    for line in Path(f"/proc/{pid}/io").read_text().splitlines():
        if line.startswith("write_bytes:"):
            return int(line.split()[1]) / 2 ** 20
    return 0.0


class Sampler(threading.Thread):
    """Server CPU (%, its process and workers together) and memory (MiB) once a second."""

    def __init__(self, pid: int):
        super().__init__(daemon=True)
        self.pid, self.samples, self.done = pid, [], threading.Event()
        self.written = 0.0

    def run(self) -> None:
        last = None
        while not self.done.wait(1.0):
            try:
                pids = processes(self.pid)
                cpu = sum(cpu_s(p) for p in pids)
                mem = sum(rss_mib(p) for p in pids)
                self.written = max(self.written, sum(written_mib(p) for p in pids))
            except OSError:
                continue
            now = time.monotonic()
            if last is not None:
                self.samples.append((now, 100 * (cpu - last[1]) / (now - last[0]), mem))
            last = (now, cpu)


def percentiles(values: list[float]) -> dict:
    if not values:
        return {"n": 0}
    v = np.array(values)
    return {"n": len(v), "p50_s": float(np.percentile(v, 50)), "p95_s": float(np.percentile(v, 95)),
            "max_s": float(v.max())}


def tracebacks(log: str) -> list[str]:
    """Each traceback in the server's log, as its last line (the exception) and where it was raised."""
    out, lines = [], log.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("Traceback"):
            j = i + 1
            while j < len(lines) and (lines[j].startswith(" ") or not lines[j].strip()):
                j += 1
            where = next((ln.strip() for ln in reversed(lines[i:j]) if ln.strip().startswith("File")), "")
            out.append(f"server: {lines[j] if j < len(lines) else '?'} ({where})")
    return out


def start_server(port: int, runs: Path, workers: int | None, students: int) -> subprocess.Popen:
    cmd = [sys.executable, str(ROOT / "server.py"), "--port", str(port), "--runs-dir", str(runs), "--no-animation",
           "--max-sessions", str(max(60, 2 * students))]
    if workers:
        cmd += ["--workers", str(workers)]
    log = open(runs.parent / f"{runs.name}-server.log", "w")
    server = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=log, text=True, cwd=ROOT)
    server.log_path = Path(log.name)  # type: ignore[attr-defined]
    for line in server.stdout:  # viser's own banner comes first
        if "Bellman Lab serving" in line:
            threading.Thread(target=server.stdout.read, daemon=True).start()  # drain
            return server
    server.kill()
    server.wait(10)
    raise RuntimeError(f"the server did not start: {server.log_path.read_text()}")


async def classroom(url: str, students: int, seconds: float, period: float, vanish: int, seed: int) -> Report:
    report = Report()
    rng = random.Random(seed)
    stop_at = time.monotonic() + seconds
    crowd = []
    for i in range(students):
        s = Student(i, url, LESSONS[i % len(LESSONS)], report, period, vanish, random.Random(rng.random()))
        crowd.append(asyncio.create_task(s.live(stop_at)))
        await asyncio.sleep(0.25)  # a class arrives over some seconds, not in one instant
    await asyncio.gather(*crowd)
    return report


def warm_up(url: str, students: int, seconds: float = 15.0) -> None:
    """A short class first (up to 10 students for `seconds`, tabs closing mid-run): the server's pools and caches
    grow to what a class needs, and what it holds after they leave is the baseline the end is compared with."""
    report = asyncio.run(classroom(url, min(students, 10), seconds, 3.0, 2, seed=1))
    if report.errors:
        raise RuntimeError(f"the warm-up class could not use the lab: {report.errors}")


def settle(pid: int, before: int, timeout: float = 30.0, steady_s: float = 10.0) -> int:
    """The server's thread count once it is back to `before`, or has not fallen for `steady_s` (what it keeps; the
    caller judges the margin), or after `timeout`."""
    deadline = time.monotonic() + timeout
    n, since = sum(threads(p) for p in processes(pid)), time.monotonic()
    while n > before and time.monotonic() < deadline and time.monotonic() - since < steady_s:
        time.sleep(0.5)
        now = sum(threads(p) for p in processes(pid))
        if now < n:
            since = time.monotonic()
        n = now
    return n


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--students", type=int, default=40)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--period", type=float, default=10.0, help="seconds between a student's changes (±30 %%)")
    ap.add_argument("--vanish", type=int, default=5, help="every N-th change, the tab closes mid-run (0: never)")
    ap.add_argument("--warm-up", type=float, default=15.0, help="seconds of the warm-up class before the measured one")
    ap.add_argument("--workers", type=int, help="the server's --workers (default: one per core)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, help="write the figures here too")
    args = ap.parse_args(argv)

    runs = Path(tempfile.mkdtemp(prefix="classroom-"))
    port = free_port()
    server = start_server(port, runs, args.workers, args.students)
    url = f"ws://127.0.0.1:{port}"
    try:
        warm_up(url, args.students, args.warm_up)
        time.sleep(3)
        pids = processes(server.pid)
        workers = len(pids) - 1
        threads0 = sum(threads(p) for p in pids)
        mem0_each = [round(rss_mib(p)) for p in pids]
        mem0 = sum(mem0_each)
        sampler = Sampler(server.pid)
        sampler.start()
        t0 = time.monotonic()
        report = asyncio.run(classroom(url, args.students, 60 * args.minutes, args.period, args.vanish, args.seed))
        elapsed = time.monotonic() - t0
        sampler.done.set()
        threads1 = settle(server.pid, threads0)
        time.sleep(1)
        pids1 = processes(server.pid)
        mem1 = sum(rss_mib(p) for p in pids1)
        cpu = [c for _, c, _ in sampler.samples]
        mem = [m for _, _, m in sampler.samples]
        disk = sum(f.stat().st_size for f in runs.rglob("*") if f.is_file()) / 2 ** 20
        figures = {
            "students": args.students, "minutes": args.minutes, "period_s": args.period, "workers": workers,
            "cores": os.cpu_count(), "elapsed_s": elapsed,
            "latency_dp": percentiles(report.latencies["dp"]), "latency_other": percentiles(report.latencies["other"]),
            "errors": report.errors, "vanished": report.vanished,
            "cpu_percent": {"mean": float(np.mean(cpu)) if cpu else 0.0, "max": float(max(cpu, default=0.0))},
            "memory_mib": {"start": mem0, "max": float(max(mem, default=mem0)), "after": mem1,
                           "series": [round(m) for m in mem[:: max(1, len(mem) // 60)]]},
            "disk_mib": {"written": sampler.written, "kept": disk},
            "threads": {"start": threads0, "after": threads1},
            "worker_processes": {"start": workers, "after": len(pids1) - 1},
            "memory_by_process_mib": {"start": mem0_each,
                                      "after": [round(rss_mib(p)) for p in pids1]},
        }
        figures["errors"] += tracebacks(server.log_path.read_text())
    finally:
        server.terminate()
        server.wait(60)
    print_figures(figures)
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2))
    return figures


def print_figures(f: dict) -> None:
    print(f"{f['students']} students, {f['minutes']:g} min, a change every {f['period_s']:g} s each; "
          f"{f['workers']} workers on {f['cores']} cores")
    for name in ("latency_dp", "latency_other"):
        lat = f[name]
        what = "DP lessons" if name == "latency_dp" else "other lessons"
        if lat["n"]:
            print(f"  change → first iterate, {what:13s}: p50 {lat['p50_s']:.2f} s, p95 {lat['p95_s']:.2f} s, "
                  f"max {lat['max_s']:.2f} s over {lat['n']} changes")
    print(f"  errors: {len(f['errors'])}" + "".join(f"\n    {e}" for e in f["errors"][:10]))
    print(f"  tabs closed mid-run: {f['vanished']}")
    print(f"  server CPU: mean {f['cpu_percent']['mean']:.0f} %, max {f['cpu_percent']['max']:.0f} % "
          f"(100 % = one core)")
    m = f["memory_mib"]
    print(f"  server memory: {m['start']:.0f} MiB at the start (after a warm-up class), max {m['max']:.0f} MiB, "
          f"{m['after']:.0f} MiB after every student left")
    print(f"  memory by process (server, workers): {f['memory_by_process_mib']['start']} MiB at the start, "
          f"{f['memory_by_process_mib']['after']} MiB after")
    print(f"  disk: {f['disk_mib']['written']:.0f} MiB written, {f['disk_mib']['kept']:.0f} MiB kept under the budget")
    print(f"  threads: {f['threads']['start']} before, {f['threads']['after']} after every student left; "
          f"worker processes: {f['worker_processes']['start']} → {f['worker_processes']['after']}")


if __name__ == "__main__":
    main()
