"""Rerun recordings of runs: the ONLY module that imports rerun.

One `.rrd` per run. Properties `config` and `versions` hold the resolved config and
package versions; scalars per iterate go to the `iteration` timeline (buffered, sent
with `send_columns`); V and the greedy policy as images every few iterates; the
final rollout on the `sim_time` timeline. `close()` flushes and finalizes the file;
use the recorder as a context manager so that this also happens on exceptions and Ctrl-C.

A server makes thousands of recordings a day, so a recording gives back what it took.
rerun-sdk 0.41 keeps two native threads alive for every stream created with its default
`send_properties=True` and for every blueprint stream that `save(default_blueprint=...)`
makes; neither is released by `disconnect()` or by dropping the stream. The recorder
therefore opens its streams without the automatic properties (it sends the name, the start
time and its own properties itself), draws each kind of blueprint from one long-lived
blueprint stream (`blueprint_kind`: a handful for the process), and sweeps the dropped stream with the SDK's orphan cleanup.
The file is written as `run.rrd.part` and renamed to `run.rrd` once finalized, so a
`run.rrd` is always complete; a write failure (a full disk) raises `RecordingError`.
"""

import json
import shutil
import sys
import threading
import time
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
import rerun_bindings
from rerun.recording_stream import RecordingStream

from lab.experiments import viewer
from lab.experiments.viewer import Split

FLUSH_EVERY_S = 0.25
FULL_DISK_CLOSE_S = 3.0  # the SDK's time to finish a recording on a disk the run found full
CLOSE_TIMEOUT_S = 120.0  # the SDK's flush waits forever by default; a stuck file writer must not hang the run
LOG_DIAGNOSTICS = ("error", "gain_error", "error_pi")  # errors that fall over decades: also recorded as log₁₀
APPLICATION_ID = "bellman-lab"
# the rollout charts' colours, a state or input each (Tableau's ten: told apart, and none of them the viewer's grey)
PATH_COLOR = (231, 76, 60)  # the path a recorded plant leaves
SIGNAL_COLORS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
                 (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)]


class RecordingError(OSError):
    """The recording could not be written (e.g. the disk is full); the partial file has been removed."""


_blueprint_streams: dict[tuple, RecordingStream] = {}
_blueprint_lock = threading.Lock()


def blueprint_kind(layout: Split, eye: tuple | None, timeline: str, signals: tuple = ()) -> tuple:
    """What a default blueprint depends on: the family's layout, the plant's eye (`Plant.recording_eye`) only
    where the layout has a 3-D plant view, the run's timeline, and the rollout's signals ((name, unit) of each
    state and input) for its charts."""
    framed = any(v.kind == "plant" for v in viewer.views(layout))
    return layout, (eye if framed else None), timeline, tuple(signals)


def _blueprint_storage(layout: Split, eye: tuple | None = None, timeline: str = "iteration", signals: tuple = ()):
    """The layout's default blueprint as in-memory storage, drawn from one long-lived blueprint stream per kind of
    blueprint (`blueprint_kind`). A handful of such streams (2 native threads each) for the life of the process."""
    kind = blueprint_kind(layout, eye, timeline, signals)
    with _blueprint_lock:
        stream = _blueprint_streams.get(kind)
        if stream is None:
            stream = RecordingStream._from_native(rerun_bindings.new_blueprint(
                application_id=APPLICATION_ID, make_default=False, make_thread_default=False, default_enabled=True))
            _blueprint_streams[kind] = stream
        memory = stream.memory_recording()
        stream.set_time("blueprint", sequence=0)
        default_blueprint(*kind)._log_to_stream(stream)
        return memory.storage


def flatten(d: dict, prefix: str = "") -> dict[str, object]:
    """Nested config as dotted keys; lists become JSON text (one value per property)."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        elif isinstance(v, (list, tuple)):
            out[key] = json.dumps(v)
        else:
            out[key] = v
    return out


def _rollout_view(title: str, signals: tuple) -> rrb.Tabs:
    """The final rollout, on whatever timeline the viewer shows: each state and input against t (s) as a static
    bar chart of its own (its unit on its own axis; Rerun 0.41 has one timeline for all views, and the run's is
    `iteration`), and all of them on `sim_time`, where the plant replays them."""
    charts = [rrb.BarChartView(origin=f"/rollout/chart/{name}", name=f"{title}: {name} ({unit}) against t (s)")
              for name, unit in signals]
    return rrb.Tabs(*charts, rrb.TimeSeriesView(origin="/rollout/signals", name=f"{title} (timeline sim_time)"))


def _view(v: viewer.View, eye: tuple | None, signals: tuple):
    """One view of a layout as Rerun's (a log-scale series is its base-10 log: Rerun's plots have linear axes)."""
    if v.kind == "rollout":
        return _rollout_view(v.name, signals)
    if v.kind == "plant":
        return rrb.Spatial3DView(origin=v.origin, name=v.name, eye_controls=rrb.EyeControls3D(
            position=eye[0], look_target=eye[1], eye_up=(0, 0, 1)) if eye else None)
    name = f"log₁₀ {v.name}" if v.kind == "log_series" else v.name
    kind = {"series": rrb.TimeSeriesView, "log_series": rrb.TimeSeriesView, "tensor": rrb.TensorView,
            "picture": rrb.Spatial2DView, "text": rrb.TextDocumentView}[v.kind]
    return kind(origin=v.origin, name=name)


def _part(node: "viewer.View | Split", eye: tuple | None, signals: tuple):
    if isinstance(node, viewer.View):
        return _view(node, eye, signals)
    parts = [_part(child, eye, signals) for child in node.children]
    if node.horizontal:
        return rrb.Horizontal(*parts, column_shares=list(node.shares) if node.shares else None)
    return rrb.Vertical(*parts, row_shares=list(node.shares) if node.shares else None)


def default_blueprint(layout: Split, eye: tuple | None = None, timeline: str = "iteration",
                      signals: tuple = ()) -> rrb.Blueprint:
    """The viewer's first layout: the family's views (lab/experiments/viewer.py) above a time panel on the run's
    timeline (`iteration`, `episode` for the online learners), where the convergence plots, the surfaces and the
    matrices live; the final rollout and the plant are on `sim_time` (their view names say so), the rollout also
    as static charts against t that every timeline shows."""
    time_panel = rrb.TimePanel(timeline=timeline, state="expanded", play_state="following")  # shows the whole run
    return rrb.Blueprint(_part(layout, eye, signals), time_panel, collapse_panels=True)


class RunRecorder:
    """One run's Rerun recording: its config and versions as properties, the family's layout as its default blueprint,
    scalars and pictures per iterate, the final rollout; written as run.rrd.part and renamed run.rrd once
    finalized."""
    def __init__(self, path: Path, *, name: str, config: dict, versions: dict[str, str], layout: Split,
                 timeline: str = "iteration", eye: tuple | None = None, signals: tuple = ()):
        self.path = Path(path)
        self.part = self.path.with_name(self.path.name + ".part")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec = RecordingStream(APPLICATION_ID, recording_id=f"{name}-{time.time_ns()}", send_properties=False)
        rerun_bindings.save(path=str(self.part), default_blueprint=_blueprint_storage(layout, eye, timeline, signals),
                            recording=self.rec.to_native(), write_footer=True)
        self.rec.send_recording_name(name)
        self.rec.send_recording_start_time_nanos(time.time_ns())
        self.rec.send_property("config", rr.AnyValues(**flatten(config)))  # type: ignore[arg-type]
        self.rec.send_property("versions", rr.AnyValues(**versions))  # type: ignore[arg-type]
        self.timeline = timeline  # "episode" for the online learners
        self._series: dict[str, tuple[list[int], list[float]]] = {}
        self._images: dict[str, tuple[list[int], list[bytes], list]] = {}  # entity → iterates, RGB bytes, formats
        self._texts: dict[str, tuple[list[int], list[str]]] = {}  # entity → iterates, markdown
        self._static_logged: set[str] = set()
        self._last_flush = time.monotonic()
        self.closed = False

    # -- per-iterate scalars --------------------------------------------------------
    def scalar(self, name: str, k: int, value: float | None) -> None:
        """value at iterate k (None: no value there, e.g. a settling time never reached)."""
        if value is None:
            return
        ks, vs = self._series.setdefault(name, ([], []))
        ks.append(int(k))
        vs.append(float(value))
        if time.monotonic() - self._last_flush > FLUSH_EVERY_S:
            self.flush()

    def log_iterate(self, it) -> None:
        """δ of an iterate (and log₁₀ δ) and its diagnostics (the errors that fall over decades also as log₁₀)."""
        self.scalar("convergence/delta", it.k, it.delta)
        if it.delta > 0:
            self.scalar("convergence/log10_delta", it.k, np.log10(it.delta))
        for name, value in it.diagnostics.items():
            self.scalar(f"diagnostics/{name}", it.k, value)
            if name in LOG_DIAGNOSTICS and value is not None and value > 0:
                self.scalar(f"diagnostics/log10_{name}", it.k, np.log10(value))

    def image(self, name: str, k: int, rgb: np.ndarray) -> None:
        """An RGB uint8 image (h, w, 3) at iterate k, buffered like the scalars (one send_columns per entity)."""
        ks, buffers, formats = self._images.setdefault(name, ([], [], []))
        ks.append(int(k))
        buffers.append(np.ascontiguousarray(rgb, np.uint8).tobytes())
        formats.append(rr.components.ImageFormat(width=rgb.shape[1], height=rgb.shape[0], color_model="RGB",
                                                 channel_datatype="U8"))

    def flush(self) -> None:
        """Send the buffered scalars, images and texts, one column per entity."""
        for name, (ks, vs) in self._series.items():
            if ks:
                self.rec.send_columns(name, indexes=[rr.TimeColumn(self.timeline, sequence=ks)],
                                      columns=rr.Scalars.columns(scalars=vs))
                ks.clear()
                vs.clear()
        for name, (ks, buffers, formats) in self._images.items():
            if ks:
                self.rec.send_columns(name, indexes=[rr.TimeColumn(self.timeline, sequence=ks)],
                                      columns=rr.Image.columns(buffer=buffers, format=formats))
                for column in (ks, buffers, formats):
                    column.clear()
        for name, (ks, texts) in self._texts.items():
            if ks:
                self.rec.send_columns(name, indexes=[rr.TimeColumn(self.timeline, sequence=ks)],
                                      columns=rr.TextDocument.columns(text=texts, media_type=[rr.MediaType.MARKDOWN] * len(ks)))
                ks.clear()
                texts.clear()
        self._last_flush = time.monotonic()

    # -- what a family records, in Rerun's archetypes ------------------------------------------------------------
    # k is the iterate on the run's timeline; k=None logs the entity once, static (every timeline shows it).
    def first(self, entity: str) -> bool:
        """True the first time it is asked for `entity`: for what a run logs once (an image's axes, a legend)."""
        if entity in self._static_logged:
            return False
        self._static_logged.add(entity)
        return True

    def _at(self, k: int | None, entity: str, archetype) -> None:
        if k is None:
            self.rec.log(entity, archetype, static=True)
            return
        self.rec.set_time(self.timeline, sequence=int(k))
        self.rec.log(entity, archetype)
        self.rec.reset_time()

    def document(self, entity: str, k: int | None, markdown: str) -> None:
        """A markdown text at iterate k (buffered like the scalars)."""
        if k is None:
            self.rec.log(entity, rr.TextDocument(markdown, media_type=rr.MediaType.MARKDOWN), static=True)
            return
        ks, texts = self._texts.setdefault(entity, ([], []))
        ks.append(int(k))
        texts.append(markdown)

    def tensor(self, entity: str, k: int | None, values: np.ndarray, dim_names: list[str]) -> None:
        """A matrix (or any array) with its dimensions named."""
        self._at(k, entity, rr.Tensor(np.asarray(values), dim_names=dim_names))

    def points2d(self, entity: str, k: int | None, positions: np.ndarray, colors, radii: float = 0.0,
                 labels: list[str] | None = None) -> None:
        """Points in a picture's frame, RGB colours, with their labels shown where given."""
        self._at(k, entity, rr.Points2D(np.asarray(positions, float), radii=radii, colors=colors, labels=labels,
                                        show_labels=labels is not None))

    def lines2d(self, entity: str, k: int | None, strips: list[np.ndarray]) -> None:
        """Polylines in a picture's frame."""
        self._at(k, entity, rr.LineStrips2D(strips))

    def picture(self, entity: str, rgb: np.ndarray) -> None:
        """An RGB uint8 image (h, w, 3), once, static (a per-iterate image is `image`)."""
        self.rec.log(entity, rr.Image(np.ascontiguousarray(rgb, np.uint8)), static=True)

    # -- rollouts -------------------------------------------------------------------
    def log_rollout(self, rollout, state_names, input_names, drawing=None) -> None:
        """The final rollout: each state, input and the reward on sim_time (the states and inputs also as static charts
        against t), and the plant moving along it where it has a `drawing` (lab/systems/base.py: `Plant.drawing`)."""
        for i, name in enumerate(state_names):
            self.log_signal(f"rollout/signals/{name}", rollout.t, rollout.x[:, i], chart=i)
        for i, name in enumerate(input_names):
            self.log_signal(f"rollout/signals/{name}", rollout.t[:-1], rollout.u[:, i], chart=len(state_names) + i)
        self.log_signal("rollout/signals/reward", rollout.t[:-1], rollout.r)
        if drawing is not None:
            self._log_drawing(drawing, [rr.TimeColumn("sim_time", duration=rollout.t)])

    def log_signal(self, name: str, t: np.ndarray, values: np.ndarray, chart: int | None = None) -> None:
        """One more series of a rollout on its sim_time timeline; with `chart` (its colour's index), also as a
        static bar chart against t, which the viewer shows on every timeline."""
        values = np.asarray(values, float)
        self.rec.send_columns(name, indexes=[rr.TimeColumn("sim_time", duration=t)],
                              columns=rr.Scalars.columns(scalars=values))
        if chart is not None:
            color = SIGNAL_COLORS[chart % len(SIGNAL_COLORS)]
            self.rec.log(name.replace("rollout/signals/", "rollout/chart/", 1),
                         rr.BarChart(values, abscissa=np.asarray(t, float)[:len(values)], color=color), static=True)

    def _log_drawing(self, drawing, times) -> None:
        """A plant's `Drawing` (lab/systems/base.py): its shapes once, its body's pose on sim_time, its path."""
        for shape in drawing.shapes:
            archetype = {"strips": lambda: rr.LineStrips3D(np.asarray(shape.data[0], float), radii=shape.radius),
                         "points": lambda: rr.Points3D(shape.data[0], radii=shape.radius),
                         "boxes": lambda: rr.Boxes3D(mins=shape.data[0], sizes=shape.data[1])}[shape.kind]()
            self.rec.log(f"rollout/plant/{shape.entity}", archetype, static=True)
        pose = (rr.Transform3D.columns(quaternion=drawing.quaternions) if drawing.quaternions is not None
                else rr.Transform3D.columns(translation=drawing.translations))
        self.rec.send_columns(f"rollout/plant/{drawing.body}", indexes=times, columns=pose)
        self.rec.log("rollout/plant/path", rr.LineStrips3D([drawing.path], radii=drawing.path_radius,
                                                           colors=[PATH_COLOR]), static=True)

    def log_evaluation(self, k: int, rollout) -> None:
        """The greedy policy's discounted return at iterate k."""
        self.scalar("convergence/return", k, rollout.discounted_return)

    # -- lifetime -------------------------------------------------------------------
    def close(self, timeout: float = CLOSE_TIMEOUT_S) -> None:
        """Flush, finalize and rename the file; release the stream's threads. Raises RecordingError if the
        file could not be written (its partial file is removed). Idempotent. `timeout`: how long the SDK may take
        (short once the disk is known to be full: its file writer may have died, and then it never answers)."""
        if self.closed:
            return
        self.closed = True
        error = None
        try:
            self.flush()
            self.rec.flush(timeout_sec=timeout)
        except Exception as err:  # the SDK's file writer died, e.g. "File-writer thread shut down prematurely"
            error = err
        finally:
            rec, self.rec = self.rec, None
            if error is not None:
                # Its file writer died (ENOSPC): the SDK's disconnect, and its sweep of orphaned streams when this
                # one is freed, would wait for ever, holding a lock that every later recording of the process
                # waits for. The stream is kept, never disconnected nor finalized, and the SDK's exit flush off.
                rec.__class__ = _DeadStream
                _dead_streams.append(rec)
                rr.unregister_shutdown()
            elif not _released(rec, timeout):
                error = TimeoutError("the recording's file writer did not stop")
        try:
            if error is None and rerun_bindings.check_for_rrd_footer(str(self.part)):
                self.part.replace(self.path)
                return
        except Exception as err:
            error = error or err
        self.part.unlink(missing_ok=True)
        raise RecordingError(f"could not write the recording {self.path}: {_reason(error, self.path.parent)}")

    def discard(self) -> None:
        """Close and delete the recording (a run that never started)."""
        try:
            self.close()
        except RecordingError:
            pass
        self.path.unlink(missing_ok=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _reason(error: Exception | None, folder: Path) -> str:
    try:
        if shutil.disk_usage(folder).free < 1 << 20:
            return "no space left on the device"
    except OSError:
        pass
    return str(error) if error else "the file is incomplete"


def read_recording(path: Path) -> dict[str, list]:
    """Entity path → list of pyarrow RecordBatches, read with Rerun's own reader (for tests and grading)."""
    from rerun.chunk import RrdReader

    out: dict[str, list] = {}
    for chunk in RrdReader(str(path)).stream().to_chunks():
        out.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return out


def read_blueprint(path: Path) -> dict[str, dict[str, object]]:
    """The recording's default blueprint: entity (/time_panel, /view/<id>, …) → {component: value}, read with
    Rerun's own reader (for tests: which timeline the viewer opens on, which views it shows)."""
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    out: dict[str, dict[str, object]] = {}
    for store in reader.blueprints():
        for chunk in reader.stream(store=store).to_chunks():
            batch = chunk.to_record_batch()
            row = out.setdefault(chunk.entity_path, {})
            for name in batch.schema.names:
                if ":" in name:  # components ("ViewBlueprint:display_name"), not the row id and times
                    row[name] = batch.column(name).to_pylist()[-1][0]
    return out


def read_tensors(path: Path, entity: str, timeline: str = "iteration") -> dict[int, np.ndarray]:
    """A tensor entity of a recording (e.g. /snapshots/theta) as time → array, read with Rerun's own reader."""
    out = {}
    for batch in read_recording(path).get(entity, []):
        for k, cell in zip(batch.column(timeline).cast("int64").to_pylist(), batch.column("Tensor:data")):
            tensor = cell.values[0]
            shape = [int(n) for n in tensor["shape"].as_py()]
            out[k] = np.asarray(tensor["buffer"].value.values.to_numpy(zero_copy_only=False)).reshape(shape)
    return out


class _DeadStream(RecordingStream):
    """A stream whose file writer died: finalizing it would sweep the SDK's orphaned streams, which waits for it."""

    def __del__(self) -> None:
        pass


_dead_streams: list = []  # kept for the life of the process (one per full disk met)


def _released(rec, timeout: float) -> bool:
    """Disconnect a stream and release the SDK's orphaned recordings, within `timeout` seconds. A file writer
    that died mid-write (ENOSPC) leaves the SDK's flush and disconnect waiting for ever: then this thread is left
    behind (one, blocked in the SDK), the run goes on, and the SDK's own flush at exit is taken off, so that the
    process can still end (every recording of the lab is closed by the lab before that)."""
    done = threading.Event()

    def release() -> None:
        try:
            rec.disconnect()
            rerun_bindings.flush_and_cleanup_orphaned_recordings()
        except Exception:
            pass
        finally:
            done.set()

    threading.Thread(target=release, name="lab-recording-release", daemon=True).start()
    if done.wait(timeout):
        return True
    rr.unregister_shutdown()
    return False


def rerun_command() -> str:
    """The `rerun` viewer of the pinned SDK (installed beside this interpreter, else on PATH)."""
    beside = Path(sys.executable).with_name("rerun")
    found = str(beside) if beside.exists() else shutil.which("rerun")
    if found is None:
        raise FileNotFoundError("the `rerun` command of rerun-sdk is not installed (pip install -e .)")
    return found


def web_viewer(path: Path, web_port: int, grpc_port: int, host: str = "127.0.0.1"):
    """Serve one recording to Rerun's web viewer: (the process, the address that opens on the recording).

    The viewer's own page opens on its welcome screen; the address names the recording's gRPC proxy in `?url=`,
    so that a browser opens on the run. Both ports listen on `host` only (Rerun's default is every interface)."""
    import subprocess
    from urllib.parse import quote

    command = [rerun_command(), "--serve-web", "--bind", host, "--web-viewer-port", str(web_port),
               "--port", str(grpc_port), "--hide-welcome-screen", str(path)]
    process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, start_new_session=True)
    url = f"http://{host}:{web_port}/?url={quote(f'rerun+http://{host}:{grpc_port}/proxy', safe='')}"
    return process, url
